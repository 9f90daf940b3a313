"""Benchmark of `gearcad profiles` (issue 12: the whole process <= 1.0 s) and of the 2D profile chain.

Run:  .venv/bin/python benchmarks/bench_profiles.py [--runs 5] [--before REV ...] [--no-chain]

For each tree (this one, and each ``--before`` git revision, exported to a temporary folder) it runs
``python -m gearcad.cli profiles templates/default.toml`` ``--runs`` times as a user would (a fresh process) and
prints the median wall time, the median CPU of the process with its forked children (``os.wait4``), and the CPU
of each stage as report.json's ``timings.cpu`` gives it (a stage run in a forked child appears twice: by its name
and as the child's total). Then the chain alone in this process, three sizes. The machine's load is printed: quote CPU
seconds when it is not idle.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = "templates/default.toml"


def export_tree(rev: str, into: Path) -> Path:
    """The files of git revision ``rev`` in ``into`` (``git archive``)."""
    into.mkdir(parents=True, exist_ok=True)
    archive = into / "tree.tar"
    with archive.open("wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", rev], stdout=f, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into / "tree", filter="data")
    return into / "tree"


def run_once(tree: Path, out: Path) -> dict[str, float]:
    """One `gearcad profiles` process: wall, its own CPU and its children's (from the kernel), the stages' CPU."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "gearcad.cli", "profiles", str(tree / TEMPLATE), "--out", str(out),
                             "-q", "--force"], cwd=tree, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"gearcad profiles failed in {tree} (exit {proc.returncode})")
    cpu = json.loads((out / "report.json").read_text(encoding="utf-8"))["timings"]["cpu"]
    # wait4: the process's CPU with that of the children it waited for (its forked plot child)
    total = usage.ru_utime + usage.ru_stime
    stages = {f"stage CPU s: {k}": v for k, v in cpu.items() if k not in ("note", "process", "children")
              and ": start" not in k}
    return {"wall s": wall, "CPU s, process + children": total,
            "CPU s, process, at report.json": cpu["process"], "CPU s, children, at report.json": cpu["children"],
            **stages}


def measure(tree: Path, runs: int) -> dict[str, float]:
    rows: list[dict[str, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            rows.append(run_once(tree, Path(tmp) / f"o{k}"))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return {k: statistics.median(r.get(k, 0.0) for r in rows) for k in keys}


def time_chain(z_f: int, z_c: int, points: int, repeat: int = 5) -> tuple[float, int]:
    sys.path.insert(0, str(ROOT))
    from gearcad.design import DriveDesign, DriveInputs, SamplingInputs
    from gearcad.geometry.chain import compute_profiles

    design = DriveDesign(drive=DriveInputs(flexspline_teeth=z_f, rigid_teeth=z_c),
                         sampling=SamplingInputs(points_per_flank=points))
    runs = []
    for _ in range(repeat):
        c0 = time.process_time()
        ps = compute_profiles(design)
        # include sampling every output profile at the requested density
        n = min(len(getattr(ps, k).sample(2 * points))
                for k in ("flexspline", "rigid_theoretical", "rigid_fitted", "cutter")) // 2
        runs.append(time.process_time() - c0)
    return statistics.median(runs), n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="processes per tree (medians)")
    ap.add_argument("--before", nargs="*", default=[], help="git revisions to measure as well")
    ap.add_argument("--no-chain", action="store_true", help="skip the chain-only rows")
    args = ap.parse_args()
    print(f"load average at the start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)")
    results: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rev in args.before:
            results[rev] = measure(export_tree(rev, Path(tmp) / rev.replace("/", "_")), args.runs)
        results["this tree"] = measure(ROOT, args.runs)
    keys = list(dict.fromkeys(k for r in results.values() for k in r))
    print(f"\n`gearcad profiles {TEMPLATE}`, median of {args.runs} processes (target: wall <= 1.0 s)")
    print(f"| {'':<48} | " + " | ".join(f"{name:>12}" for name in results) + " |")
    print(f"|{'-' * 50}|" + "|".join("-" * 14 for _ in results) + "|")
    for k in keys:
        print(f"| {k:<48} | " + " | ".join(f"{r[k]:>12.3f}" if k in r else f"{'':>12}" for r in results.values())
              + " |")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    if args.no_chain:
        return
    print(f"\n{'profile chain alone (this process)':<40}{'median CPU s':>14}{'target s':>10}")
    for z_f, z_c in ((100, 102), (200, 202), (320, 322)):
        t, n = time_chain(z_f, z_c, 600)
        target = "0.3" if z_f == 200 else "-"
        print(f"{f'chain {z_f}/{z_c}, {n} pts/flank':<40}{t:>14.3f}{target:>10}")


if __name__ == "__main__":
    main()
