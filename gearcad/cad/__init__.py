"""build123d solids of the drive: sketches, parts, assembly and exports.

Entry point: :func:`build_drive` turns a :class:`~gearcad.geometry.chain.ProfileSet`
into the four parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import gearcad.lazy_sklearn  # noqa: F401 - first: build123d (imported below) finds the scikit-learn stand-in

# isort: split

from gearcad.cad.cutter import build_cutter
from gearcad.cad.flexspline import build_flexspline
from gearcad.cad.part import PART_NAMES, DrivePart
from gearcad.cad.rigid_spline import build_rigid_spline
from gearcad.cad.roller_wave_generator import build_roller_wave_generator
from gearcad.cad.wave_generator import build_wave_generator
from gearcad.geometry.chain import ProfileSet

__all__ = ["DriveParts", "PART_NAMES", "DrivePart", "build_drive"]


@dataclass
class DriveParts:
    """The four parts of a drive, in :data:`PART_NAMES` order."""

    flexspline: DrivePart
    rigid_spline: DrivePart
    pinion_cutter: DrivePart
    wave_generator: DrivePart

    def __iter__(self):
        return iter((self.flexspline, self.rigid_spline, self.pinion_cutter, self.wave_generator))

    def __getitem__(self, name: str) -> DrivePart:
        return getattr(self, name)


def build_drive(ps: ProfileSet, deformation=None) -> DriveParts:
    """All four parts from the profile chain.

    Args:
        ps: the 2D chain (``compute_profiles(design)``).
        deformation: optional :class:`~gearcad.geometry.kinematics.Deformation` for the wave generator;
            default the design's model (``wave_generator.deformation``, or the roller model for
            ``wave_generator.type = "rollers"``).
    """
    d = ps.design
    if d.wave_generator.type == "rollers":
        wave_generator = build_roller_wave_generator(d, deformation)
    else:
        wave_generator = build_wave_generator(d, deformation)
    return DriveParts(
        flexspline=build_flexspline(d, ps.flexspline),
        rigid_spline=build_rigid_spline(d, ps),
        pinion_cutter=build_cutter(d, ps.cutter),
        wave_generator=wave_generator,
    )
