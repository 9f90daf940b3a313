"""What the ball-bearing wave generator (balls, grooves) costs the build of the default drive.

Two tables:

* in this process, the wave generator's own work: its solids (grooved races by sewing, each ball its own
  sphere), its STEP and STL files, the per-solid mesh checks (races and hub), the balls' closed-form STL check
  and their 3D contact check, for the default drive (39 balls) -- each the median of 5 after a cold call (the
  cage: one call);
* with ``--before REV``, ``gearcad build templates/default.toml`` of this tree against the same build of
  revision REV (exported with ``git archive``, e.g. the commit before the balls), each in a fresh process
  (``bench_build.run``), wall and CPU and every stage's CPU (the fastest of ``--repeat`` by CPU).

    python benchmarks/bench_ball_bearing.py [--before bb2ec69] [--repeat 1] [--no-parts]

Target (issue 14): a wave generator with 30-40 balls adds <= 2 s to ``gearcad build`` of the default drive.
The machine is shared: the load is printed with the figures.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def part_table() -> None:
    from benchmarks.run_all import _median_seconds
    from gearcad.cad.export import write_step, write_stl
    from gearcad.cad.wave_generator import build_wave_generator
    from gearcad.checks.ball_contact import ball_contacts
    from gearcad.checks.ball_files import check_ball_meshes
    from gearcad.checks.mesh import solid_meshes
    from gearcad.design import DriveDesign, WaveGeneratorInputs
    from gearcad.geometry.kinematics import deformation_for_design

    d = DriveDesign()
    lay = d.ball_bearing
    print(f"default drive: {lay.ball_count} balls of {lay.ball_name}, conformity {lay.groove_conformity}")
    part = build_wave_generator(d)
    cycle = 360.0 / d.z_c
    angles = [0.0, cycle / 3, 2 * cycle / 3, 45.0]
    model = deformation_for_design(d)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [
            ("wave generator solids (no cage)", _median_seconds(lambda: build_wave_generator(d))),
            ("  ... with the cage", _median_seconds(lambda: build_wave_generator(
                DriveDesign(wave_generator=WaveGeneratorInputs(cage=True))), repeat=1)),
            ("wave generator STEP file", _median_seconds(lambda: write_step(part.labelled(), Path(tmp) / "wg.step"))),
            ("wave generator STL file", _median_seconds(lambda: write_stl(part.shape, Path(tmp) / "wg.stl",
                                                                  d.export.stl_linear_tolerance,
                                                                  math.radians(d.export.stl_angular_tolerance)))),
            ("per-solid mesh checks (meshes only)", _median_seconds(lambda: solid_meshes(part.shape, spheres=False))),
            ("balls' closed-form STL check", _median_seconds(lambda: check_ball_meshes(
                Path(tmp) / "wg.stl", part, d.export.stl_linear_tolerance))),
            ("balls' 3D contact check (4 angles)",
             _median_seconds(lambda: ball_contacts(d, part, angles, model, 5e-3))),
        ]
        size = (Path(tmp) / "wg.step").stat().st_size
    for label, seconds in rows:
        print(f"{label:<40}{seconds:>8.2f} s")
    print(f"{'wave generator STEP bytes':<40}{size:>8d}")


def build_table(before: str, repeat: int) -> None:
    from benchmarks.bench_build import _row, run

    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "before"
        old.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", before], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
        res = {}
        for label, tree in (("before", old), ("balls", ROOT)):
            res[label] = min((run(tree, "build", "default") for _ in range(repeat)), key=lambda r: r["cpu"])
    print(f"\ngearcad build templates/default.toml: {before} (before) against this tree, CPU seconds "
          "(report.json timings.cpu: this process's stages and each forked child)")
    print(f"{'':<34}{'before':>12}{'this tree':>12}{'change':>12}")
    b, a = res["before"], res["balls"]
    print(_row("whole process (wall)", [b["wall"], a["wall"], a["wall"] - b["wall"]]))
    print(_row("CPU (process + children)", [b["cpu"], a["cpu"], a["cpu"] - b["cpu"]]))
    for name in dict.fromkeys([*b["stage_cpu"], *a["stage_cpu"]]):
        x, y = b["stage_cpu"].get(name), a["stage_cpu"].get(name)
        print(_row(f"  {name}", [x, y, None if x is None or y is None else y - x]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", help="a git revision to compare the whole build with (e.g. the commit before balls)")
    ap.add_argument("--repeat", type=int, default=1, help="builds per tree (the fastest is shown)")
    ap.add_argument("--no-parts", action="store_true", help="skip the in-process table of the wave generator's work")
    args = ap.parse_args()
    print(f"load: {os.getloadavg()[0]:.1f} (1-min average on {os.cpu_count()} cores)")
    if not args.no_parts:
        part_table()
    if args.before:
        build_table(args.before, args.repeat)


if __name__ == "__main__":
    main()
