"""build123d solids of the drive: sketches, parts, assembly and exports.

Entry point: :func:`build_drive` turns a :class:`~gearcad.geometry.chain.ProfileSet`
into the four parts.
"""

from __future__ import annotations

from dataclasses import dataclass

from gearcad.cad.part import PART_NAMES, Part
from gearcad.geometry.chain import ProfileSet

__all__ = ["DriveParts", "PART_NAMES", "Part", "build_drive"]


@dataclass
class DriveParts:
    """The four parts of a drive, in :data:`PART_NAMES` order."""

    flexspline: Part
    rigid_spline: Part
    pinion_cutter: Part
    wave_generator: Part

    def __iter__(self):
        return iter((self.flexspline, self.rigid_spline, self.pinion_cutter, self.wave_generator))

    def __getitem__(self, name: str) -> Part:
        return getattr(self, name)


def build_drive(ps: ProfileSet, deformation=None) -> DriveParts:
    """All four parts from the profile chain.

    Args:
        ps: the 2D chain (``compute_profiles(design)``).
        deformation: optional ``w(phi)`` callable for the wave generator; default the design's
            ``wave_generator.deformation`` model (:mod:`gearcad.geometry.kinematics`).
    """
    from gearcad.geometry.kinematics import deformation_for_design

    from gearcad.cad.cutter import build_cutter
    from gearcad.cad.flexspline import build_flexspline
    from gearcad.cad.rigid_spline import build_rigid_spline
    from gearcad.cad.wave_generator import build_wave_generator

    d = ps.design
    return DriveParts(
        flexspline=build_flexspline(d, ps.flexspline),
        rigid_spline=build_rigid_spline(d, ps),
        pinion_cutter=build_cutter(d, ps.cutter),
        wave_generator=(build_wave_generator(d, deformation) if deformation is not None
                        else _wave_generator_from_model(d, deformation_for_design(d, d.wave_generator.deformation))),
    )


def _wave_generator_from_model(design, model) -> Part:
    """The wave generator whose neutral line is ``model``'s (radial and tangential displacement)."""
    from gearcad.cad.wave_generator import build_wave_generator

    if model.name == "cosine":
        return build_wave_generator(design)  # the closed form
    return build_wave_generator(design, lambda phi: model.state(phi).w, lambda phi: model.state(phi).v)
