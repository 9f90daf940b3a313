"""STEP re-import: volume, solid count and names read back from the written files.

Reading STEP is slow (seconds per 200-tooth part), so :func:`reimport_all`
spreads the files over worker processes: fresh interpreters running
``python -m gearcad.checks.step FILE...`` (no fork of a process holding
OpenCASCADE's thread pools, no ``__main__`` guard needed by callers).
"""

from __future__ import annotations

import math
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from gearcad.checks import require

__all__ = ["check_step", "reimport_all", "step_summary"]

REL_VOLUME = 1e-6


def step_summary(path: str) -> dict[str, Any]:
    """Volume, solid count, validity and top-level names of a STEP file (runs in a worker)."""
    from build123d import import_step

    from gearcad.cad.solids import count_solids, is_valid, volume

    shape = import_step(path)
    children = list(shape.children) if shape.children else []
    return {"volume_mm3": volume(shape), "solids": count_solids(shape), "valid": is_valid(shape),
            "label": shape.label, "children": [c.label for c in children]}


def reimport_all(paths: list[Path], workers: int) -> dict[str, dict[str, Any]]:
    """:func:`step_summary` of every file in ``workers`` worker processes (0: in this process)."""
    if workers <= 0:
        return {str(p): step_summary(str(p)) for p in paths}
    groups: list[list[str]] = [[] for _ in range(min(workers, len(paths)))]
    loads = [0] * len(groups)
    for p in sorted(paths, key=lambda p: -p.stat().st_size):  # largest first onto the least loaded worker
        k = loads.index(min(loads))
        groups[k].append(str(p))
        loads[k] += p.stat().st_size
    procs = [subprocess.Popen([sys.executable, "-m", "gearcad.checks.step", *g], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for g in groups]
    out: dict[str, dict[str, Any]] = {}
    for proc in procs:
        stdout, stderr = proc.communicate()
        require(proc.returncode == 0, f"STEP re-import worker failed: {stderr.strip()[-500:]}")
        out.update(json.loads(stdout))
    return out


def check_step(name: str, summary: dict[str, Any], volume: float, solids: int, label: str | None = None,
               children: list[str] | None = None) -> None:
    """Compare a re-imported STEP file with the solid that was written."""
    require(summary["valid"], f"{name}: the re-imported STEP shape is not valid")
    require(summary["solids"] == solids, f"{name}: STEP holds {summary['solids']} solids, expected {solids}")
    require(math.isclose(summary["volume_mm3"], volume, rel_tol=REL_VOLUME),
            f"{name}: STEP volume {summary['volume_mm3']:.6f} != {volume:.6f} mm^3")
    if label is not None:
        require(summary["label"] == label, f"{name}: STEP name {summary['label']!r}, expected {label!r}")
    if children is not None:
        require(sorted(summary["children"]) == sorted(children),
                f"{name}: STEP parts {summary['children']}, expected {children}")


if __name__ == "__main__":  # worker: python -m gearcad.checks.step FILE... -> JSON on stdout
    print(json.dumps({p: step_summary(p) for p in sys.argv[1:]}))
