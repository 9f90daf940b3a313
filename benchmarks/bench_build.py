"""`gearcad build` and `gearcad profiles` as a user runs them, per stage, for one or two source trees.

Each command runs in a fresh process (``python -m gearcad.cli ...`` with the
tree first on PYTHONPATH); the table shows the whole process's wall time, its
peak memory (largest ru_maxrss of the process and its children: forked STEP
writers, re-import workers), the CPU seconds of all of them, and every stage's
wall time from report.json's ``timings``. With ``--before TREE`` the same runs
are made for that tree (e.g. an export of main before a change) and both are
shown side by side.

    python benchmarks/bench_build.py [--template default] [--before /tmp/main-export] [--repeat 1]

Targets (issue 12): build of templates/default.toml <= 25 s wall, profiles <= 1.0 s, peak <= 1.5 GB.
The machine is shared: quote the load (``uptime``) with the figures; the CPU seconds (whole process tree, and
per stage where report.json records them) depend far less on the load than the wall times.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(tree: Path, command: str, template: str, keep: Path | None = None) -> dict:
    """One ``gearcad COMMAND templates/TEMPLATE.toml`` in a fresh process: wall, CPU, peak memory, stage timings."""
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "gearcad.cli", command, str(tree / "templates" / f"{template}.toml"),
                            "--out", f"{tmp}/out", "-q"], capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(tree)}, cwd=tmp)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            raise SystemExit(f"{tree}: gearcad {command} failed: {r.stderr.strip()[-500:]}")
        timings = json.loads((Path(tmp) / "out" / "report.json").read_text()).get("timings", {})
        if keep is not None:  # the output folder, e.g. to compare two trees' files
            shutil.rmtree(keep, ignore_errors=True)
            shutil.copytree(Path(tmp) / "out", keep)
    stages = {k: float(v) for k, v in timings.items() if isinstance(v, (int, float))}
    stage_cpu = {k: float(v) for k, v in timings.get("cpu", {}).items() if isinstance(v, (int, float))}
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    # ru_maxrss of children is the largest of any child so far (KiB): measure the big command last
    return {"wall": wall, "cpu": cpu, "peak_mb": after.ru_maxrss / 1024, "stages": stages, "stage_cpu": stage_cpu}


def _row(label: str, values: list[float | None], unit: str = "s") -> str:
    cells = "".join(f"{v:>12.2f}" if v is not None else f"{'-':>12}" for v in values)
    return f"{label:<34}{cells}  {unit}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--template", default="default")
    ap.add_argument("--before", type=Path, help="a second source tree to compare with (shown first)")
    ap.add_argument("--tree", type=Path, default=ROOT, help="the source tree to measure [this one]")
    ap.add_argument("--repeat", type=int, default=1, help="runs per tree and command (the fastest is shown)")
    ap.add_argument("--keep", type=Path, help="keep each build's folder as KEEP/<before|after>")
    args = ap.parse_args()
    trees = ([("before", args.before)] if args.before else []) + [("after" if args.before else "this tree", args.tree)]
    print(f"load: {os.getloadavg()[0]:.1f} (1-min average on {os.cpu_count()} cores)")
    results = {}
    for command in ("profiles", "build"):
        for label, tree in trees:
            keep = args.keep / label if args.keep and command == "build" else None
            runs = [run(tree.resolve(), command, args.template, keep) for _ in range(args.repeat)]
            results[command, label] = min(runs, key=lambda r: r["wall"])
    heads = [label for label, _ in trees]
    for command in ("profiles", "build"):
        print(f"\ngearcad {command} templates/{args.template}.toml")
        print(f"{'':<34}" + "".join(f"{h:>12}" for h in heads))
        res = [results[command, h] for h in heads]
        print(_row("whole process (wall)", [r["wall"] for r in res]))
        print(_row("CPU (process + children)", [r["cpu"] for r in res]))
        print(_row("peak memory (largest process)", [r["peak_mb"] for r in res], "MB"))
        names = list(dict.fromkeys(k for r in res for k in r["stages"]))
        print("wall per stage (forked work shows as 'start' and its wait, its own time 'in the child')")
        for name in names:
            print(_row(f"  {name}", [r["stages"].get(name) for r in res]))
        cpu_names = list(dict.fromkeys(k for r in res for k in r["stage_cpu"]))
        if cpu_names:
            print("CPU per stage (report.json timings.cpu; '-' where a tree does not record it)")
            for name in cpu_names:
                print(_row(f"  {name}", [r["stage_cpu"].get(name) for r in res]))


if __name__ == "__main__":
    main()
