"""DXF re-import with ezdxf: entity counts, units and total outline length."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import ezdxf
import numpy as np

from gearcad.cad.part import DrivePart
from gearcad.cad.sketch import Arc2D, Line2D, curve_points
from gearcad.checks import require

__all__ = ["check_dxf", "outline_length"]


def outline_length(part: DrivePart) -> float:
    """Total length of the part's section loops, from the sketch curves (mm)."""
    curves = [c for loop in part.outline for c in loop]
    sampled = [c for c in curves if not isinstance(c, Arc2D)]
    points = dict(zip(map(id, sampled), curve_points(  # every B-spline evaluated at once
        sampled, [np.linspace(0.0, 1.0, 2 if isinstance(c, Line2D) else 200) for c in sampled]), strict=True))
    total = 0.0
    for c in curves:
        if isinstance(c, Arc2D):
            total += abs(c.a1 - c.a0) * c.radius
        else:
            total += float(np.sum(np.linalg.norm(np.diff(points[id(c)], axis=0), axis=1)))
    return total


def _entity_length(e) -> float:
    kind = e.dxftype()
    if kind == "LINE":
        return math.dist(e.dxf.start, e.dxf.end)
    if kind == "CIRCLE":
        return 2 * math.pi * e.dxf.radius
    if kind == "ARC":
        span = (e.dxf.end_angle - e.dxf.start_angle) % 360.0
        return math.radians(span) * e.dxf.radius
    pts = np.array([tuple(p) for p in e.construction_tool().points(np.linspace(0, e.construction_tool().max_t, 200))])
    return float(np.sum(np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1)))


def check_dxf(path: Path, counts: dict[str, int], length: float) -> dict[str, Any]:
    """Re-read a DXF file: same entity counts, millimetres, same total length (rel 1e-6)."""
    doc = ezdxf.readfile(str(path))
    got: dict[str, int] = {}
    total = 0.0
    for e in doc.modelspace():
        got[e.dxftype()] = got.get(e.dxftype(), 0) + 1
        total += _entity_length(e)
    require(got == counts, f"{path.name}: entities {got}, expected {counts}")
    require(doc.units == ezdxf.units.MM, f"{path.name}: units are not millimetres")
    require(math.isclose(total, length, rel_tol=1e-6), f"{path.name}: outline length {total:.6f} != {length:.6f} mm")
    return {"entities": got, "length_mm": total}
