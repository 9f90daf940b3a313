"""`gearcad build` and `gearcad profiles` as a user runs them, per stage, for one or two source trees.

Each command runs in a fresh process (``python -m gearcad.cli ...`` with the
tree first on PYTHONPATH); the table shows the whole process's wall time, its
peak memory (largest ru_maxrss of the process and its children: forked STEP
writers, re-import workers), the CPU seconds of all of them, and every stage's
wall time from report.json's ``timings``. With ``--before TREE`` the same runs
are made for that tree (e.g. an export of main before a change) and both are
shown side by side.

    python benchmarks/bench_build.py [--template default] [--before /tmp/main-export] [--repeat 1]

After the tables: the build's timeline (report.json ``timings.timeline``: every stage of the main process and of
the forked children, re-import workers included, with its start and end) and its critical path, the chain of
stages and children the build's end waited for, traced back from the end.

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
    timeline = [tuple(item) for item in timings.get("timeline", [])]
    stage_cpu = {k: float(v) for k, v in timings.get("cpu", {}).items() if isinstance(v, (int, float))}
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    # ru_maxrss of children is the largest of any child so far (KiB): measure the big command last
    return {"wall": wall, "cpu": cpu, "peak_mb": after.ru_maxrss / 1024, "stages": stages, "stage_cpu": stage_cpu,
            "timeline": timeline}


def critical_path(timeline: list[tuple]) -> list[tuple]:
    """The chain the build's end waited for, traced back from the end: the main-process stage running then, or,
    where that stage takes a forked child's result (the child's key is the stage's name; ``check step
    (re-import)`` takes the re-import workers') and the child ended after the stage began (the stage waited),
    the child, and then what ran before the child's start in the main process."""
    main = sorted((s for s in timeline if s[3] == "main"), key=lambda s: s[1])
    children = [s for s in timeline if s[3] != "main" and (s[0].endswith(": in the child") or s[0].startswith("re-"))]
    if not main:
        return []
    path, t = [], main[-1][2] + 1e-9
    while True:
        before = [s for s in main if s[2] <= t and s[1] < t]
        if not before:
            return path
        stage = before[-1]
        waited = [c for c in children if c[2] > stage[1] and c[1] < stage[1]
                  and (c[3] == stage[0] or (stage[0] == "check step (re-import)" and c[0].startswith("re-")))]
        if waited:
            child = max(waited, key=lambda c: c[2])
            path.append(("main", stage[0], round(stage[2] - child[2], 2), "after the wait"))
            inner = [c for c in children if c is not child and c[3] == child[3] and c[0].startswith("re-")]
            for c in [*sorted(inner, key=lambda c: -c[2]), child]:  # the child's own re-import workers first
                path.append((c[3], c[0], round(c[2] - c[1], 2), f"{c[1]:.1f}-{c[2]:.1f} s"))
            t = child[1]
        else:
            path.append(("main", stage[0], round(stage[2] - stage[1], 2), f"{stage[1]:.1f}-{stage[2]:.1f} s"))
            t = stage[1]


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
    last = results["build", heads[-1]]
    if last["timeline"]:
        print(f"\ntimeline of the build ({heads[-1]}): start, end (wall s from the job's start), where it ran")
        for name, t0, t1, where in sorted(last["timeline"], key=lambda s: (s[1], s[2])):
            print(f"  {t0:>8.2f} {t1:>8.2f}  {where:<16} {name}")
        cpus = last["cpu"] / max(last["wall"], 1e-9)
        print(f"cores busy on average: {cpus:.2f} of {os.cpu_count()} (CPU / wall)")
        print("critical path (from the end back):")
        for where, name, seconds, note in critical_path(last["timeline"]):
            print(f"  {seconds:>8.2f} s  {where:<16} {name}  ({note})")


if __name__ == "__main__":
    main()
