"""The roller wave generator: standard deep-groove bearings on the pins of a carrier, pressing the flexspline bore.

``[wave_generator] type = "rollers"``: ``rollers`` bearings of one ISO 15 size
(``bearings.toml`` beside this module: bore, outer diameter, width) turn on
pins of a carrier; ``rollers / waves`` of them on every lobe, symmetric about
its major axis, ``roller_spacing`` apart. Their outer rings press the
flexspline bore directly, or through a thin printed ring
(``ring_thickness``).

Where the rollers sit. All roller centres lie on one circle. The flexspline
takes the shape of a thin inextensible ring on the rollers
(:mod:`gearcad.geometry.ring`), and the centre radius is solved so that this
shape has the design's radial deformation at the major axis:

* the **model** (``model_center_radius``): ``w(0) = w0``, the nominal
  deformation of the 2D analysis at the cup's open end;
* **as built** (``center_radius``): the bearings are rigid prisms while the
  cup cones (deformation ``z / L`` of nominal at height ``z``, the meshing
  analysis's law), so they touch the bore along their rear edge ``z0``:
  ``w(0) = w0 z0 / L`` there, and the bore clears the roller towards the open
  end.

Impossible layouts are :class:`~gearcad.errors.DesignError` naming the keys:
an unknown designation, a count that is not a multiple of the lobes,
bearings wider than the toothed rim, rollers that do not fit inside the bore,
that touch each other, that leave no carrier wall around the hub bore, or
that do not reach the bore (a roller lifted off by its neighbours).

Units: mm, rad; angles from the major axis (+y), counter-clockwise.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import cache, lru_cache
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from gearcad.errors import DesignError
from gearcad.geometry.ring import RingContact, center_radius_for, center_radius_touching, ring_on_rollers

if TYPE_CHECKING:  # pragma: no cover
    from gearcad.design import DriveDesign

__all__ = ["BearingSize", "RollerLayout", "bearing_size", "bearing_table", "roller_angles", "roller_layout"]

# Gap (mm) a roller may keep from the bore and still count as pressing it (the ring model's solution
# touches to ~1e-7 mm; a roller lifted off by its neighbours clears it by far more).
REACH_TOLERANCE = 1e-4
# Least clearance between neighbouring rollers' outer rings, and the carrier wall around the hub bore and
# around each pin, as fractions of the flexspline pitch diameter (as the ball bearing's hub wall, 0.02 d).
ROLLER_CLEARANCE_RATIO = 0.005
CARRIER_WALL_RATIO = 0.02


@dataclass(frozen=True)
class BearingSize:
    """Boundary dimensions of a deep-groove ball bearing (mm)."""

    designation: str
    bore: float
    outer_diameter: float
    width: float


@cache
def bearing_table() -> dict[str, BearingSize]:
    """The built-in ISO 15 table (``bearings.toml``), by designation."""
    text = (resources.files("gearcad.geometry") / "bearings.toml").read_text(encoding="utf-8")
    return {name: BearingSize(name, float(e["bore_mm"]), float(e["outer_diameter_mm"]), float(e["width_mm"]))
            for name, e in tomllib.loads(text).items()}


def bearing_size(designation: str, key: str = "wave_generator.roller_bearing") -> BearingSize:
    """The bearing of that designation; unknown: a DesignError naming ``key``."""
    table = bearing_table()
    if designation not in table:
        raise DesignError(key, f"unknown bearing {designation!r}; the table (ISO 15) has "
                               f"{', '.join(sorted(table, key=lambda n: (len(n), n)))}")
    return table[designation]


@dataclass(frozen=True)
class RollerLayout:
    """The roller wave generator of a design (mm, rad).

    Attributes:
        designation: ISO 15 bearing designation (every roller the same).
        count: number of rollers.
        bore, outer_diameter, width: of each bearing (``width``: ``roller_width`` if given).
        pin_diameter: carrier pin, the bearing bore.
        center_radius: roller centres from the axis, as built: touching, at ``z_range[0]``, the model's
            shape scaled to that height (the coned bore of the 2D analysis and the 3D check).
        model_center_radius: the same for the nominal deformation ``w0`` of the deformation model.
        angles: polar angles of the roller centres from the major axis, counter-clockwise.
        ring_thickness: the thin printed ring between rollers and bore (0: none).
        z_range: axial extent of the bearings (centred on the toothed rim).
        neutral_radius: the flexspline's neutral line (undeformed).
        contact_offset: roller surface to neutral line: half the rim plus the printed ring.
        contact: the ring's equilibrium on the model's rollers (gaps, contact arcs, amplitudes).
        carrier_radius, carrier_thickness: the carrier plate in front of the bearings (pins' circle plus one
            pin diameter; half the bearing width, at least 2 mm).
    """

    designation: str
    count: int
    bore: float
    outer_diameter: float
    width: float
    pin_diameter: float
    center_radius: float
    model_center_radius: float
    angles: tuple[float, ...]
    ring_thickness: float
    z_range: tuple[float, float]
    neutral_radius: float
    contact_offset: float
    contact: RingContact
    carrier_radius: float
    carrier_thickness: float

    @property
    def roller_radius(self) -> float:
        return self.outer_diameter / 2.0

    def centers(self, model: bool = False) -> np.ndarray:
        """Roller centres ``(count, 2)`` in the wave-generator frame (major axis on +y)."""
        r = self.model_center_radius if model else self.center_radius
        a = np.asarray(self.angles)
        return r * np.stack([-np.sin(a), np.cos(a)], axis=-1)

    def describe(self) -> dict:
        """Report figures (``_mm``, ``_deg`` keys)."""
        return {"bearing": self.designation, "count": self.count, "bore_mm": self.bore,
                "outer_diameter_mm": self.outer_diameter, "width_mm": self.width, "pin_diameter_mm": self.pin_diameter,
                "center_radius_mm": self.center_radius, "model_center_radius_mm": self.model_center_radius,
                "angles_deg": [math.degrees(a) for a in self.angles], "ring_thickness_mm": self.ring_thickness,
                "z_range_mm": list(self.z_range),
                "contact_arc_deg": [math.degrees(a) for a in self.contact.contact_arcs],
                "carrier_outer_diameter_mm": 2 * self.carrier_radius, "carrier_thickness_mm": self.carrier_thickness,
                "contact": "arc" if float(np.max(self.contact.contact_arcs)) > 0 else "point"}


def roller_angles(count: int, waves: int, spacing: float) -> tuple[float, ...]:
    """Polar angles (rad) of ``count`` rollers: ``count / waves`` per lobe, ``spacing`` apart, symmetric."""
    per_lobe = count // waves
    lobe = 2.0 * math.pi / waves
    return tuple(k * lobe + (i - (per_lobe - 1) / 2.0) * spacing for k in range(waves) for i in range(per_lobe))


def roller_layout(design: DriveDesign) -> RollerLayout:
    """The roller layout of a ``type = "rollers"`` design, checked for fit (DesignError naming the keys)."""
    g = design.wave_generator
    if g.type != "rollers":
        raise DesignError("wave_generator.type", f"is {g.type!r}: no roller layout (set it to 'rollers')")
    size = bearing_size(g.roller_bearing)
    waves = design.drive.waves
    if g.rollers % waves:
        raise DesignError(("wave_generator.rollers", "drive.waves"),
                          f"{g.rollers} rollers cannot be shared equally by {waves} lobes")
    flex = design.dimensions.flexspline
    d = 2.0 * design.flexspline_pitch_radius
    width = float(g.roller_width) if g.roller_width is not None else size.width
    if width > flex.face_width:
        raise DesignError(("wave_generator.roller_bearing", "wave_generator.roller_width", "flexspline.face_width"),
                          f"the bearings ({width:.3f} mm wide) do not fit under the toothed rim "
                          f"({flex.face_width:.3f} mm)")
    per_lobe = g.rollers // waves
    spacing = math.radians(g.roller_spacing)
    if per_lobe > 1 and not (per_lobe - 1) * spacing < 2.0 * math.pi / waves:
        raise DesignError(("wave_generator.roller_spacing", "wave_generator.rollers"),
                          f"{per_lobe} rollers {g.roller_spacing} deg apart overrun their lobe")
    r_m, roller = flex.neutral_radius, size.outer_diameter / 2.0
    offset = flex.rim_thickness / 2.0 + g.ring_thickness
    if not r_m - roller - offset > roller:
        raise DesignError(("wave_generator.roller_bearing", "wave_generator.ring_thickness"),
                          f"a {size.outer_diameter:.1f} mm roller does not fit inside the flexspline bore "
                          f"({2 * flex.rim_bore_radius:.3f} mm) with its centre off the axis")
    angles = roller_angles(g.rollers, waves, spacing)
    z_mid = flex.length - flex.face_width / 2.0
    z0, z1 = z_mid - width / 2.0, z_mid + width / 2.0
    model_c, built_c, contact = _solved(r_m, angles, roller, offset, waves, design.w0, z0 / flex.length)
    _check_spacing(angles, built_c, roller, ROLLER_CLEARANCE_RATIO * d)
    pin = size.bore
    hub = design.dimensions.wave_generator.hub_bore_diameter
    wall = CARRIER_WALL_RATIO * d
    if not built_c - pin / 2.0 - wall > hub / 2.0:
        raise DesignError(("wave_generator.roller_bearing", "wave_generator.hub_bore_diameter"),
                          f"the pins ({pin:.1f} mm on a {2 * built_c:.3f} mm circle) leave no {wall:.3f} mm carrier "
                          f"wall around the hub bore ({hub:.3f} mm)")
    lifted = [k for k, gap in enumerate(contact.gaps) if gap > REACH_TOLERANCE]
    if lifted:
        raise DesignError(("wave_generator.rollers", "wave_generator.roller_spacing"),
                          f"roller(s) {lifted} do not reach the bore: their neighbours lift the flexspline "
                          f"{1000 * float(np.max(contact.gaps)):.1f} um off them")
    carrier_r, carrier_t = built_c + pin, max(2.0, 0.5 * width)
    bore_min = flex.rim_bore_radius + float(np.min(contact.w(np.linspace(0.0, 2 * math.pi, 3601))))
    if not carrier_r + ROLLER_CLEARANCE_RATIO * d < bore_min:
        raise DesignError(("wave_generator.roller_bearing", "wave_generator.rollers"),
                          f"the carrier plate (pins' circle plus a pin, {2 * carrier_r:.3f} mm) reaches the deformed "
                          f"bore ({2 * bore_min:.3f} mm at the minor axis)")
    return RollerLayout(size.designation, g.rollers, size.bore, size.outer_diameter, width, pin, built_c, model_c,
                        angles, float(g.ring_thickness), (z0, z1), r_m, offset, contact, carrier_r, carrier_t)


@lru_cache(maxsize=64)
def _solved(r_m: float, angles: tuple[float, ...], roller: float, offset: float, waves: int, w0: float,
            scale: float) -> tuple[float, float, RingContact]:
    """Model and as-built centre radii and the ring's contact solution (cached: every model of a design asks)."""
    model_c = center_radius_for(r_m, np.asarray(angles), roller, offset, waves, w0)
    contact = ring_on_rollers(r_m, np.asarray(angles), model_c, roller, offset, waves)
    # as built: touching the model's shape scaled to the rollers' rear edge (exact for the field the 3D
    # check applies; within ~0.2 % of the ring solved on rollers of that reach); by the layout's symmetry
    # the rollers of half a lobe give every distinct radius
    lobe = 2 * math.pi / waves
    half = np.unique(np.round(np.abs(np.mod(np.asarray(angles) + lobe / 2, lobe) - lobe / 2), 12))
    built_c = min(center_radius_touching(r_m, contact.orders, contact.amplitudes * scale, float(a), roller + offset)
                  for a in half)
    return model_c, built_c, contact


def _check_spacing(angles: tuple[float, ...], center_radius: float, roller: float, clearance: float) -> None:
    a = np.sort(np.mod(np.asarray(angles), 2 * math.pi))
    steps = np.diff(np.concatenate([a, [a[0] + 2 * math.pi]]))
    gap = 2.0 * center_radius * math.sin(float(np.min(steps)) / 2.0) - 2.0 * roller
    if gap < clearance:
        raise DesignError(("wave_generator.rollers", "wave_generator.roller_spacing", "wave_generator.roller_bearing"),
                          f"neighbouring rollers come {gap:.3f} mm apart (outer rings of {2 * roller:.1f} mm on a "
                          f"{2 * center_radius:.3f} mm circle); they need {clearance:.3f} mm")
