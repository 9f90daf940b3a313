"""Printing benchmark: what a printed design adds to a build, and the clearance coupons.

Rows (wall seconds, median of --repeat runs after a cold one, imports excluded):

* printer checks of the ``printable`` template (lands, walls, screws, strain): target with the
  as-printed meshing <= 1 s;
* the as-printed meshes of the 3D check: ``build_meshes`` with the print over-size minus without it
  (``--meshing``; builds the solids first, about a minute);
* ``gearcad coupons``: profiles + every coupon STL + the gaps (target <= 10 s).

    python benchmarks/bench_print.py [--template printable] [--repeat 3] [--meshing]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.run_all import _median_seconds as _timed  # noqa: E402 - after the tree is put first on the path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--template", default="printable")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--meshing", action="store_true", help="also time the as-printed meshes (builds the solids)")
    args = ap.parse_args()

    from gearcad.config import load_config, template_path
    from gearcad.geometry.chain import compute_profiles
    from gearcad.printing.checks import built_rigid, printer_checks
    from gearcad.printing.coupons import run_coupons

    design, meta = load_config(template_path(args.template))
    ps = compute_profiles(design)
    rows = [("printer checks", _timed(lambda: printer_checks(design, ps.flexspline, built_rigid(ps)), args.repeat),
             "<= 1 (with the as-printed meshes)")]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "c"
        rows.append(("gearcad coupons (profiles + STL + gaps)",
                     _timed(lambda: run_coupons(design, meta, out, force=True), args.repeat), "<= 10"))
    if args.meshing:
        from gearcad.cad import build_drive
        from gearcad.checks.interference_3d import MeshSettings, build_meshes, print_oversize
        from gearcad.geometry.kinematics import field_for_design

        parts = build_drive(ps)
        settings, field = MeshSettings(), field_for_design(design)
        grow = print_oversize(design)
        printed = _timed(lambda: build_meshes(design, parts, settings, field, grow), args.repeat)
        drawn = _timed(lambda: build_meshes(design, parts, settings, field), args.repeat)
        rows.append(("3D check meshes: as printed - as drawn", printed - drawn, "<= 1 (with the printer checks)"))
    print(f"{'task':<44} {'seconds':>8}  target (s)")
    for name, seconds, target in rows:
        print(f"{name:<44} {seconds:8.3f}  {target}")


if __name__ == "__main__":
    main()
