"""CAD benchmark: four parts, assembly, STEP and STL of a 200/202-tooth drive (m = 0.5 mm).

Prints wall times (build + export, and the checks separately), peak memory
(ru_maxrss of this process, of the forked STEP writers and, separately, of
the STEP re-import workers)
and the STEP file sizes. Targets: build + export <= 10 s, peak <= 1.5 GB,
each part's STEP <= 5 MB.

    python benchmarks/bench_cad.py [--teeth 200] [--no-checks]
"""

from __future__ import annotations

import argparse
import math
import resource
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--teeth", type=int, default=200)
    ap.add_argument("--no-checks", action="store_true")
    ap.add_argument("--serial", action="store_true", help="STEP and STL one after the other in this process")
    args = ap.parse_args()

    from gearcad.cad import build_drive
    from gearcad.cad.export import export_drive
    from gearcad.checks.brep import check_brep
    from gearcad.checks.step import check_step, reimport_all
    from gearcad.design import DriveDesign, DriveInputs
    from gearcad.geometry.chain import compute_profiles

    z = args.teeth
    design = DriveDesign(drive=DriveInputs(module=0.5, flexspline_teeth=z, rigid_teeth=z + 2))
    out = Path(tempfile.mkdtemp(prefix="bench_cad_"))
    t = {}
    t0 = time.perf_counter()
    ps = compute_profiles(design)
    t["profiles"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    parts = list(build_drive(ps))
    t["solids"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    tris = export_drive(parts, out, 0.01, math.radians(11.5), parallel=not args.serial)
    t["step + stl" + (" (serial)" if args.serial else " (2 STEP children)")] = time.perf_counter() - t1
    total = time.perf_counter() - t0
    peak_build = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    peak_writers = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"gearcad CAD benchmark: {z}/{z + 2} teeth, m = 0.5 mm, output {out}")
    print(f"{'stage':<28}{'seconds':>10}")
    for k, v in t.items():
        print(f"{k:<28}{v:>10.2f}")
    print(f"{'build + export (total)':<28}{total:>10.2f}   target <= 10 s")
    print(f"{'peak memory (MB)':<28}{peak_build:>10.0f}   target <= 1536 MB")
    print(f"{'STEP writer peak (MB)':<28}{peak_writers:>10.0f}   (forked: shares the parent's pages)")
    print(f"\n{'part':<16}{'STEP bytes':>12}{'STL tris':>10}{'sketch dev mm':>15}")
    for p in parts:
        print(f"{p.name:<16}{(out / 'step' / f'{p.name}.step').stat().st_size:>12}{tris[p.name]:>10}"
              f"{p.sketch_deviation:>15.2e}")
    print(f"{'assembly':<16}{(out / 'step' / 'assembly.step').stat().st_size:>12}")
    if args.no_checks:
        return
    c0 = time.perf_counter()
    vols = {p.name: check_brep(p) for p in parts}
    t_brep = time.perf_counter() - c0
    c1 = time.perf_counter()
    back = reimport_all([out / "step" / f"{p.name}.step" for p in parts], workers=2)
    for p in parts:
        check_step(p.name, back[str(out / "step" / f"{p.name}.step")], vols[p.name]["volume_mm3"], p.expected_solids)
    t_step = time.perf_counter() - c1
    print(f"\nchecks (separate): BRepCheck {t_brep:.2f} s, STEP re-import of the parts on 2 workers {t_step:.2f} s")


if __name__ == "__main__":
    main()
