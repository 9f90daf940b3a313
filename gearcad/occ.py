"""OpenCASCADE helpers that need OCP only (no build123d): sub-shapes, validity, solid count, volume.

The STEP re-import workers use them without importing build123d (about 3 s of
CPU per worker process); :mod:`gearcad.cad.solids` re-exports them for the CAD
layer. Each takes a ``TopoDS_Shape`` or anything that wraps one (``.wrapped``,
e.g. a build123d ``Shape``).
"""

from __future__ import annotations

from typing import Any

from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_ShapeEnum, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

__all__ = ["count_solids", "is_valid", "sub_shapes", "volume"]

_DOWNCAST = {TopAbs_SOLID: TopoDS.Solid_s, TopAbs_SHELL: TopoDS.Shell_s, TopAbs_FACE: TopoDS.Face_s,
             TopAbs_EDGE: TopoDS.Edge_s}


def _topo(shape: Any) -> TopoDS_Shape:
    return shape.wrapped if hasattr(shape, "wrapped") else shape


def sub_shapes(shape: Any, kind: TopAbs_ShapeEnum) -> list:
    """Every sub-shape of ``kind`` (solid, shell, face or edge) of ``shape``, downcast, in explorer order."""
    cast, out, exp = _DOWNCAST[kind], [], TopExp_Explorer(_topo(shape), kind)
    while exp.More():
        out.append(cast(exp.Current()))
        exp.Next()
    return out


def count_solids(shape: Any) -> int:
    return len(sub_shapes(shape, TopAbs_SOLID))


def is_valid(shape: Any) -> bool:
    """BRepCheck_Analyzer on the whole shape."""
    return bool(BRepCheck_Analyzer(_topo(shape)).IsValid())


def volume(shape: Any) -> float:
    """Volume (mm^3) by Gauss integration over the B-rep."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(_topo(shape), props)
    return float(props.Mass())
