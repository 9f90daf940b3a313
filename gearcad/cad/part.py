"""The result of a part builder: the solid(s), what they should be, and their 2D outline."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from build123d import Color, Shape

from gearcad.cad.sketch import Arc2D, Curve2D, ToothSketch
from gearcad.errors import GeometryError

__all__ = ["PART_NAMES", "DrivePart"]

# File stems of the four parts (output layout `step/<name>.step`, ...).
PART_NAMES = ("flexspline", "rigid_spline", "pinion_cutter", "wave_generator")


@dataclass(kw_only=True)
class DrivePart:
    """One part of the drive (named so that it does not shadow build123d's ``Part``).

    Attributes:
        name: file stem, one of :data:`PART_NAMES` (or ``flexspline_deformed``).
        shape: the build123d solid (or compound of solids), at its nominal place on the drive axis (Z).
        expected_solids: how many solids ``shape`` must contain.
        color: display colour (RGB 0..1) for STEP and the assembly.
        sketch: the toothed pitch for toothed parts, else None.
        section_z: height of the checked section through the toothed rim (mid face width).
        z_range: axial extent of the solid (mm), rear to front.
        loops: the closed planar loops of the part's main section by name (DXF), each a list of chained
            curves; the toothed loop is ``"toothed"``.
        sketch_deviation: largest distance of the sketch curves from their profile (mm).
        info: resolved dimensions and derived figures for the report (``dimensions`` in report.json).
        ruled_sections: for a solid that is not a prism (the wave generator's coned outer race): its
            rear and front sections ``(z, loops)``, ruled between them curve by curve.
        layers: the DXF layer of a loop by name, where it is not ``OUTLINE`` (the wave generator's ball plane:
            GROOVES, BALLS, CAGE).
    """

    name: str
    shape: Shape
    expected_solids: int
    color: tuple[float, float, float]
    sketch: ToothSketch | None
    section_z: float
    z_range: tuple[float, float]
    loops: dict[str, Sequence[Curve2D]]
    sketch_deviation: float
    info: dict[str, Any] = field(default_factory=dict)
    ruled_sections: list[tuple[float, list[Sequence[Curve2D]]]] = field(default_factory=list)
    layers: dict[str, str] = field(default_factory=dict)

    @property
    def outline(self) -> list[Sequence[Curve2D]]:
        """Every loop, in order (the DXF file's entities)."""
        return list(self.loops.values())

    def circles(self) -> list[Arc2D]:
        """The outline's loops that are one full circle (bores, outer rims, bolt holes), in outline order (layer
        OUTLINE: not the balls of the wave generator's ball plane)."""
        return [c for name, loop in self.loops.items() if len(loop) == 1 and name not in self.layers
                for c in loop if isinstance(c, Arc2D) and c.is_full_circle]

    def require_sketch(self) -> ToothSketch:
        """The toothed pitch (a toothed part's)."""
        if self.sketch is None:
            raise GeometryError(f"{self.name} has no toothed sketch")
        return self.sketch

    def labelled(self) -> Shape:
        """The shape with its label and colour set (as written to STEP)."""
        self.shape.label = self.name
        self.shape.color = Color(*self.color)
        return self.shape
