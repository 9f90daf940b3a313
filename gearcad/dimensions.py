"""Part dimensions of the drive: defaults from common harmonic-drive proportions, and their fit.

Every dimension left unset (``None``) in the configuration is derived from a
pitch diameter: ``d`` of the flexspline, ``d_c`` of the rigid spline, ``d_0``
of the cutter. The proportions are the usual rules of thumb for cup-type
flexsplines (e.g. Ivanov, *Harmonic gear drives*; Harmonic Drive catalogues):

* flexspline: face width ``b = 0.15 d`` (0.1 .. 0.2 d), rim under the teeth
  ``0.01 d`` (0.01 .. 0.015 d), wall ``t = 0.8 rim``, cup length ``0.8 d``
  (0.8 .. 1.0 d; less for short cups), diaphragm ``1.5 t``, wall/diaphragm
  fillet ``0.03 d``, boss diameter ``0.4 d``, boss thickness ``0.05 d``, bore
  ``0.15 d``, 8 bolt holes of ``0.035 d`` midway across the boss. Hat type:
  flange of ``1.3 d`` with a ``0.1 d`` wide bolt ring (holes ``0.04 d``).
* rigid spline: outer diameter ``1.3 d_c``, width ``b``, 12 holes of
  ``0.03 d_c`` midway between root and outer circle.
* cutter: face width ``0.2 d_0``, bore ``0.4 d_0`` (a 75 mm disc shaper has a
  31.75 mm bore), never closer than ``0.1 d_0`` to the root circle.
* wave generator: flexible bearing of section ``H = 0.08 d`` whose outer race
  fits the flexspline bore, each race ``0.25 H`` thick (the balls take the
  middle half), width ``b``, hub bore ``0.2 d``.

Everything here is plain arithmetic (mm); combinations that cannot be built
raise :class:`~gearcad.errors.DesignError` naming the keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from gearcad.errors import DesignError

# Radial width of a hat flexspline's flange ring (the thick ring carrying the bolt holes), in flexspline pitch
# diameters: the solid (gearcad.cad.flexspline) and gearcad check's volume (gearcad.checks.folder) share it.
HAT_FLANGE_RING_WIDTH = 0.1

if TYPE_CHECKING:  # pragma: no cover
    from gearcad.design import DriveDesign

__all__ = [
    "CutterDims",
    "Dimensions",
    "FlexsplineDims",
    "RigidDims",
    "WaveGeneratorDims",
    "resolve_dimensions",
]


@dataclass(frozen=True)
class FlexsplineDims:
    """Resolved flexspline dimensions (mm). z = 0 is the diaphragm's outer face, the rim ends at z = length."""

    type: str
    face_width: float
    rim_thickness: float
    wall_thickness: float
    length: float
    diaphragm_thickness: float
    diaphragm_fillet: float
    boss_diameter: float
    boss_thickness: float
    bore_diameter: float
    bolt_holes: int
    bolt_hole_diameter: float
    bolt_circle_diameter: float
    print_clearance: float
    root_radius: float
    rim_bore_radius: float
    neutral_radius: float

    @property
    def wall_outer_radius(self) -> float:
        return self.rim_bore_radius + self.wall_thickness


@dataclass(frozen=True)
class RigidDims:
    """Resolved rigid-spline dimensions (mm)."""

    profile: str
    outer_diameter: float
    width: float
    bolt_holes: int
    bolt_hole_diameter: float
    bolt_circle_diameter: float
    print_clearance: float


@dataclass(frozen=True)
class CutterDims:
    """Resolved pinion-cutter dimensions (mm)."""

    face_width: float
    bore_diameter: float
    print_clearance: float


@dataclass(frozen=True)
class WaveGeneratorDims:
    """Resolved wave-generator dimensions (mm); radii are those of the undeformed (round) bearing."""

    bearing_outer_radius: float
    bearing_section: float
    race_thickness: float
    width: float
    hub_bore_diameter: float
    neutral_radius: float
    w0: float

    @property
    def cam_radius(self) -> float:
        """Mean radius of the cam contour (the inner race bore)."""
        return self.bearing_outer_radius - self.bearing_section


@dataclass(frozen=True)
class Dimensions:
    flexspline: FlexsplineDims
    rigid: RigidDims
    cutter: CutterDims
    wave_generator: WaveGeneratorDims


def _or(value: float | None, default: float) -> float:
    return float(default if value is None else value)


def _holes_fit(n: int, hole_d: float, circle_d: float, r_in: float, r_out: float, keys: tuple[str, ...]) -> None:
    if n == 0:
        return
    r = circle_d / 2
    if not (r - hole_d / 2 > r_in and r + hole_d / 2 < r_out):
        raise DesignError(keys, f"bolt holes of {hole_d:.3f} mm on a {circle_d:.3f} mm circle must lie between "
                                f"r = {r_in:.3f} and {r_out:.3f} mm")
    if n > 1 and 2 * r * math.sin(math.pi / n) <= hole_d:
        raise DesignError(keys, f"{n} holes of {hole_d:.3f} mm overlap on a {circle_d:.3f} mm circle")


def _flexspline(design: DriveDesign) -> FlexsplineDims:
    f = design.flexspline
    d = 2 * design.flexspline_pitch_radius
    root = design.flexspline_root_radius
    b = _or(f.face_width, 0.15 * d)
    rim = _or(f.rim_thickness, 0.01 * d)
    t = _or(f.wall_thickness, 0.8 * rim)
    length = _or(f.length, 0.8 * d)
    td = _or(f.diaphragm_thickness, 1.5 * t)
    fillet = _or(f.diaphragm_fillet, 0.03 * d)
    hat = f.type == "hat"
    boss_d = _or(f.boss_diameter, (1.3 if hat else 0.4) * d)
    boss_t = _or(f.boss_thickness, 0.05 * d)
    rb = root - rim
    if rb <= 0:
        raise DesignError("flexspline.rim_thickness", f"must be smaller than the root radius {root:.3f} mm")
    if t > rim:
        raise DesignError(("flexspline.wall_thickness", "flexspline.rim_thickness"),
                          f"the wall ({t:.3f} mm) must not be thicker than the rim under the teeth ({rim:.3f} mm)")
    if not length > b + max(td, boss_t) + fillet:
        raise DesignError(("flexspline.length", "flexspline.face_width"),
                          f"cup length {length:.3f} mm leaves no wall between the rim (b = {b:.3f} mm) and the "
                          f"diaphragm/boss ({max(td, boss_t):.3f} mm) with its fillet ({fillet:.3f} mm)")
    if boss_t < td:
        raise DesignError(("flexspline.boss_thickness", "flexspline.diaphragm_thickness"),
                          "the boss must be at least as thick as the diaphragm")
    if hat:
        ro = rb + t
        ring = 0.1 * d
        if not boss_d / 2 - ring > ro + fillet:
            raise DesignError("flexspline.boss_diameter",
                              f"the hat flange ({boss_d:.3f} mm) must reach beyond the wall ({2 * ro:.3f} mm) "
                              f"by the fillet and the {ring:.3f} mm bolt ring")
        bore = 2 * rb
        hole = _or(f.bolt_hole_diameter, 0.04 * d)
        circle = _or(f.bolt_circle_diameter, boss_d - ring)
        _holes_fit(f.bolt_holes, hole, circle, boss_d / 2 - ring, boss_d / 2,
                   ("flexspline.bolt_hole_diameter", "flexspline.bolt_circle_diameter", "flexspline.boss_diameter"))
    else:
        bore = _or(f.bore_diameter, 0.15 * d)
        if not bore < boss_d:
            raise DesignError(("flexspline.bore_diameter", "flexspline.boss_diameter"),
                              "the bore must be smaller than the boss")
        if not boss_d / 2 + fillet < rb:
            raise DesignError(("flexspline.boss_diameter", "flexspline.diaphragm_fillet"),
                              f"boss ({boss_d:.3f} mm) and fillet ({fillet:.3f} mm) must fit inside the bore "
                              f"of the wall ({2 * rb:.3f} mm)")
        hole = _or(f.bolt_hole_diameter, 0.035 * d)
        circle = _or(f.bolt_circle_diameter, (boss_d + bore) / 2)
        _holes_fit(f.bolt_holes, hole, circle, bore / 2, boss_d / 2,
                   ("flexspline.bolt_hole_diameter", "flexspline.bolt_circle_diameter", "flexspline.bore_diameter"))
    if f.print_clearance >= 0.25 * design.module * math.pi:
        raise DesignError("flexspline.print_clearance", "must be well below a quarter of the circular pitch")
    return FlexsplineDims(f.type, b, rim, t, length, td, fillet, boss_d, boss_t, bore, f.bolt_holes, hole, circle,
                          f.print_clearance, root, rb, rb + rim / 2)


def _rigid(design: DriveDesign, b_flex: float) -> RigidDims:
    r = design.rigid
    dc = 2 * design.rigid_pitch_radius
    od = _or(r.outer_diameter, 1.3 * dc)
    width = _or(r.width, b_flex)
    root = design.rigid_root_radius
    if not od / 2 > root + 0.5 * design.module:
        raise DesignError("rigid.outer_diameter", f"must clearly exceed the root diameter {2 * root:.3f} mm")
    hole = _or(r.bolt_hole_diameter, 0.03 * dc)
    circle = _or(r.bolt_circle_diameter, root + od / 2)
    _holes_fit(r.bolt_holes, hole, circle, root, od / 2,
               ("rigid.bolt_hole_diameter", "rigid.bolt_circle_diameter", "rigid.outer_diameter"))
    if r.print_clearance >= 0.25 * design.module * math.pi:
        raise DesignError("rigid.print_clearance", "must be well below a quarter of the circular pitch")
    return RigidDims(r.profile, od, width, r.bolt_holes, hole, circle, r.print_clearance)


def _cutter(design: DriveDesign) -> CutterDims:
    c = design.cutter
    d0 = 2 * design.cutter_pitch_radius
    # cutter root circle: the rigid tip circle lowered by the cutter clearance, seen from the cutter centre
    root = design.rigid_tip_radius - c.clearance * design.module - design.cutter_center_distance
    bore = _or(c.bore_diameter, min(0.4 * d0, 2 * root - 0.2 * d0))
    if not bore / 2 < root - 0.5 * design.module:
        raise DesignError("cutter.bore_diameter",
                          f"must stay clearly inside the cutter root circle ({2 * root:.3f} mm)")
    if c.print_clearance >= 0.25 * design.module * math.pi:
        raise DesignError("cutter.print_clearance", "must be well below a quarter of the circular pitch")
    return CutterDims(_or(c.face_width, 0.2 * d0), bore, c.print_clearance)


def _wave_generator(design: DriveDesign, flex: FlexsplineDims) -> WaveGeneratorDims:
    g = design.wave_generator
    d = 2 * design.flexspline_pitch_radius
    h = _or(g.bearing_section, 0.08 * d)
    race = _or(g.race_thickness, 0.25 * h)
    hub = _or(g.hub_bore_diameter, 0.2 * d)
    if not 2 * race < h:
        raise DesignError(("wave_generator.race_thickness", "wave_generator.bearing_section"),
                          "two races must leave room for the balls inside the bearing section")
    cam = flex.rim_bore_radius - h
    w0 = design.w0
    if not hub / 2 + 0.02 * d < cam - w0:
        raise DesignError(("wave_generator.hub_bore_diameter", "wave_generator.bearing_section"),
                          f"the hub bore ({hub:.3f} mm) must leave a wall of 0.02 d inside the cam's minor axis "
                          f"({2 * (cam - w0):.3f} mm)")
    return WaveGeneratorDims(flex.rim_bore_radius, h, race, _or(g.width, flex.face_width), hub, flex.neutral_radius, w0)


def resolve_dimensions(design: DriveDesign) -> Dimensions:
    """All part dimensions of a design (mm), defaults filled in and checked for fit."""
    flex = _flexspline(design)
    return Dimensions(flex, _rigid(design, flex.face_width), _cutter(design), _wave_generator(design, flex))
