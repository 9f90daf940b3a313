"""Kernel helpers shared by the part builders: extrusion, glue fusion, validity and volume."""

from __future__ import annotations

import math

from OCP.BOPAlgo import BOPAlgo_GlueEnum
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopTools import TopTools_ListOfShape

from build123d import Compound, Face, Location, Shape, Solid, Wire

from gearcad.errors import GeometryError

__all__ = ["circle_wire", "count_solids", "cut_all", "extrude", "glue_fuse", "hole_circles", "is_valid", "volume"]


def extrude(face: Face, z0: float, height: float) -> Solid:
    """``face`` (in the XY plane) extruded once from ``z = z0`` to ``z0 + height``."""
    solid = Solid.extrude(face, (0.0, 0.0, height))
    return solid.moved(Location((0.0, 0.0, z0))) if z0 else solid


def volume(shape: Shape) -> float:
    """Volume (mm^3) by Gauss integration over the B-rep."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape.wrapped, props)
    return float(props.Mass())


def count_solids(shape: Shape) -> int:
    exp = TopExp_Explorer(shape.wrapped, TopAbs_SOLID)
    n = 0
    while exp.More():
        n += 1
        exp.Next()
    return n


def is_valid(shape: Shape) -> bool:
    """BRepCheck_Analyzer on the whole shape."""
    return bool(BRepCheck_Analyzer(shape.wrapped).IsValid())


def _args(*shapes: Shape) -> TopTools_ListOfShape:
    out = TopTools_ListOfShape()
    for s in shapes:
        out.Append(s.wrapped)
    return out


def glue_fuse(a: Solid, b: Solid, what: str) -> Solid:
    """Fuse two solids that only touch (shared faces, no common volume) in glue mode.

    Glue mode is several times faster than a general fuse but silently returns
    garbage for overlapping arguments, so the result's solid count and volume
    are checked against the sum of the parts.
    """
    op = BRepAlgoAPI_Fuse()
    op.SetArguments(_args(a))
    op.SetTools(_args(b))
    op.SetGlue(BOPAlgo_GlueEnum.BOPAlgo_GlueShift)
    op.SetRunParallel(True)
    op.Build()
    if not op.IsDone():
        raise GeometryError(f"{what}: fuse failed")
    result = Compound(op.Shape())
    solids = result.solids()
    expected = volume(a) + volume(b)
    if len(solids) != 1:
        raise GeometryError(f"{what}: fuse gave {len(solids)} solids instead of 1")
    got = volume(solids[0])
    if not math.isclose(got, expected, rel_tol=1e-7):
        raise GeometryError(f"{what}: fused volume {got:.6f} != {expected:.6f} mm^3 (the parts overlap?)")
    return solids[0]


def cut_all(base: Solid, tools: list[Solid], what: str) -> Solid:
    """One boolean cut of ``base`` by all ``tools`` at once."""
    if not tools:
        return base
    op = BRepAlgoAPI_Cut()
    op.SetArguments(_args(base))
    op.SetTools(_args(*tools))
    op.SetRunParallel(True)
    op.Build()
    if not op.IsDone():
        raise GeometryError(f"{what}: cut failed")
    solids = Compound(op.Shape()).solids()
    if len(solids) != 1:
        raise GeometryError(f"{what}: cut gave {len(solids)} solids instead of 1")
    return solids[0]


def hole_circles(count: int, circle_diameter: float, hole_diameter: float, phase: float = 0.0) -> list[tuple[float, float, float]]:
    """(x, y, radius) of ``count`` holes equally spaced on a circle, the first at angle ``phase`` from +x."""
    r = circle_diameter / 2
    return [(r * math.cos(phase + 2 * math.pi * k / count), r * math.sin(phase + 2 * math.pi * k / count),
             hole_diameter / 2) for k in range(count)]


def circle_wire(radius: float, x: float = 0.0, y: float = 0.0) -> Wire:
    return Wire.make_circle(radius).moved(Location((x, y, 0.0))) if (x or y) else Wire.make_circle(radius)
