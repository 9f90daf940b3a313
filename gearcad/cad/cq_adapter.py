"""gearcad parts as cadquery objects, for CadQuery and CQ-editor users.

build123d and cadquery share the OpenCASCADE kernel (both on OCP 7.9.3 with
the pinned ranges), so a part crosses over as the same ``TopoDS_Shape``: no
export, no tolerance, same volumes. Requires ``pip install "gearcad[cadquery]"``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from gearcad.cad.part import Part

__all__ = ["drive_assembly", "part_workplane"]


def _cq() -> Any:
    try:
        import cadquery
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError('the cadquery adapter needs cadquery: pip install "gearcad[cadquery]"') from exc
    return cadquery


def part_workplane(part: Part) -> Any:
    """One part as a ``cadquery.Workplane`` holding its solid(s)."""
    cq = _cq()
    return cq.Workplane("XY").add(cq.Shape.cast(part.shape.wrapped))


def drive_assembly(parts: Iterable[Part], name: str = "harmonic_drive") -> Any:
    """The parts as a ``cadquery.Assembly``: same names and colours as gearcad's build123d assembly.

    The parts already sit at their nominal places on the drive axis, so each
    enters the assembly with the identity location, exactly as in the
    build123d compound.
    """
    cq = _cq()
    asm = cq.Assembly(name=name)
    for part in parts:
        asm.add(part_workplane(part), name=part.name, color=cq.Color(*part.color, 1.0), loc=cq.Location())
    return asm
