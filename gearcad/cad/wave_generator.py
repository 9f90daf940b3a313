"""Wave generator: cam, flexible bearing (inner and outer race) and hub, as mounted in the coned cup.

The deformation is a :class:`~gearcad.geometry.kinematics.Deformation` of the
flexspline's neutral line (radius ``r_m``), by default the design's
``wave_generator.deformation`` model with ``w0`` at the open end of the cup.
A point of the neutral line at material angle ``phi`` goes to radius
``rho(phi)`` at polar angle ``theta(phi)`` (inextensible line), and the section
normal there is turned by ``mu(phi)`` from the radius; every bearing contour is
a normal offset of that deformed neutral line (sections keep their thickness):
the outer race's outside is the flexspline bore, each race is
``race_thickness`` thick, the inner race's bore is the cam contour.

Cup coning. The cup is held round by its diaphragm, so at height ``z`` (from
the diaphragm) its deformation is the model scaled by ``s = z / L`` (``L`` the
cup length) -- the law of the meshing analysis and of the 3D interference
check. The bearing follows it as a real one does:

* the cam, the inner race and the hub are rigid prisms; the cam pushes the
  balls in the bearing's mid-plane (the ball plane ``z_b``), so their contours
  are the ball-plane section, scale ``s_b = z_b / L``;
* the outer race is thin and tilts with the cup: a ruled ring between its rear
  and front sections (scale ``z / L`` at each), so its outside is the coned
  bore over the whole bearing width. The ball track therefore differs from the
  inner race's by up to ``w0 width / (2 L)`` at the race edges; the ball gap
  takes it up (checked).

Balls are not modelled. The three solids are returned as one compound at
their mounted position, centred on the toothed rim, each a named and coloured
child (``hub``, ``inner_race``, ``outer_race``: sub-assemblies in STEP).
``DrivePart.loops`` holds the ball-plane section (DXF), ``DrivePart.ruled_sections``
the outer race's rear and front loops (the 3D check meshes those).

Units: mm, rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from build123d import Color, Compound

from gearcad.cad.part import DrivePart
from gearcad.cad.sketch import (
    Curve2D,
    circle_curve,
    closed_wire,
    curve_deviation,
    loop_splines,
    planar_face,
    signed_area,
)
from gearcad.cad.solids import extrude, ruled_ring
from gearcad.design import DriveDesign
from gearcad.errors import GeometryError
from gearcad.geometry.kinematics import Deformation, deformation_for_design

__all__ = ["bearing_contours", "build_wave_generator"]

COLOR = (0.25, 0.45, 0.75)
# the cam/hub in the part colour, the bearing races in two steel greys
CHILD_COLORS = {"hub": COLOR, "inner_race": (0.62, 0.64, 0.68), "outer_race": (0.52, 0.54, 0.58)}
GRID = 4096  # samples of the closed contours (at least)
PIECES = 8  # B-spline pieces per contour
# The contour samples' chords stay within this fraction of the sketch tolerance of the true contour: the
# deviation is measured against the sample polyline, so its chord error counts against the tolerance.
CHORD_SHARE = 0.5


def contour_samples(radius: float, tol: float) -> int:
    """Samples of a closed contour of up to ``radius`` (mm) whose chords' sagitta R (2 pi / n)^2 / 8 stays within
    CHORD_SHARE of ``tol`` (mm): GRID, or more for a large bore at a fine tolerance (R 115 mm at 4.7e-5 mm: the
    4096 chords' 3.4e-5 mm sagitta left the B-splines 4.8e-5 mm off the polyline)."""
    need = 2 * math.pi * math.sqrt(radius / (8 * CHORD_SHARE * tol))
    return max(GRID, PIECES * math.ceil(need / PIECES))


def bearing_contours(deformation: Deformation, scale: float, offsets: dict[str, float],
                     samples: int = GRID) -> dict[str, np.ndarray]:
    """Closed counter-clockwise contours at normal ``offsets`` (mm, negative inwards) from the deformed neutral line.

    Args:
        deformation: the neutral-line model (wave-generator frame, major axis on +y).
        scale: coning scale ``s`` of every displacement (1: the model as given).
        offsets: name -> signed distance from the neutral line along its normal.
        samples: points per contour, at equally spaced material angles from the major axis.
    """
    model = deformation if scale == 1.0 else deformation.scaled(scale)
    state = model.state(np.linspace(0.0, 2 * math.pi, samples, endpoint=False))
    a = state.theta + state.mu  # direction of the section normal, from +y
    normal = np.stack([-np.sin(a), np.cos(a)], axis=-1)
    return {k: state.points + h * normal for k, h in offsets.items()}


def _loop(points: np.ndarray, tol: float, label: str) -> tuple[list[Curve2D], float]:
    """A closed point loop as PIECES approximating B-splines (sharing end points) and its deviation."""
    pieces = loop_splines(points, PIECES, tol, label)
    return [c for c, _ in pieces], max(curve_deviation(c, pts) for c, pts in pieces)


def _axes(contour: np.ndarray) -> tuple[float, float]:
    r = np.linalg.norm(contour, axis=1)
    return float(2 * r.max()), float(2 * r.min())


def build_wave_generator(design: DriveDesign, deformation: Deformation | None = None, coning: bool = True) -> DrivePart:
    """The wave generator for ``design``.

    Args:
        design: the DriveDesign.
        deformation: neutral-line model; default ``deformation_for_design(design,
            design.wave_generator.deformation)`` (nominal ``w0`` at the cup's open end).
        coning: False builds every section at the model's full deformation (a prism; for a
            flexspline deformed uniformly along its axis).
    """
    g = design.dimensions.wave_generator
    flex = design.dimensions.flexspline
    tol = design.export.sketch_tolerance * design.module
    model = deformation or deformation_for_design(design, design.wave_generator.deformation)
    r_m = model.r_m
    z0 = flex.length - flex.face_width / 2 - g.width / 2
    z1, z_ball = z0 + g.width, z0 + g.width / 2

    def scale(z: float) -> float:
        return z / flex.length if coning else 1.0

    s_bore = g.bearing_outer_radius - r_m  # offsets from the neutral line (negative: inwards)
    race = {"outer_race_outside": s_bore, "outer_race_bore": s_bore - g.race_thickness}
    offsets = race | {"inner_race_outside": s_bore - g.bearing_section + g.race_thickness,
                      "cam": s_bore - g.bearing_section}
    samples = contour_samples(g.bearing_outer_radius + model.w0, tol)
    ball = bearing_contours(model, scale(z_ball), offsets, samples)
    ends = [bearing_contours(model, scale(z), race, samples) for z in (z0, z1)]
    # the ball gap must absorb the outer race's tilt relative to the prismatic inner race
    gap = np.min([np.linalg.norm(e["outer_race_bore"] - ball["inner_race_outside"], axis=1) for e in ends])
    if not gap > 0.1 * (g.bearing_section - 2 * g.race_thickness):
        raise GeometryError(f"wave generator: the coned outer race comes within {gap:.4f} mm of the inner race "
                            f"(bearing section {g.bearing_section:.3f} mm, races {g.race_thickness:.3f} mm)")

    loops: dict[str, Sequence[Curve2D]] = {}
    dev = 0.0
    for key, pts in ball.items():
        loops[key], dk = _loop(pts, tol, key)
        dev = max(dev, dk)
    end_loops: list[tuple[float, list[Sequence[Curve2D]]]] = []
    for e, z in zip(ends, (z0, z1), strict=True):
        (outside, d_o), (bore, d_b) = (_loop(e[k], tol, f"{k}_{z:.3f}") for k in race)
        end_loops.append((z, [outside, bore]))
        dev = max(dev, d_o, d_b)
    hub_bore = circle_curve(g.hub_bore_diameter / 2, label="hub_bore")
    loops["hub_bore"] = [hub_bore]

    def prism(outer: str, inner: str):  # own wires per solid: the solids touch but share no edges
        return extrude(planar_face(closed_wire(loops[outer]), signed_area(loops[outer]) > 0,
                                   [(closed_wire(loops[inner]), signed_area(loops[inner]) > 0)]), z0, g.width)

    (_, (o0, b0)), (_, (o1, b1)) = end_loops
    outer = ruled_ring(o0, b0, o1, b1, z0, z1, "wave generator outer race")
    inner, hub = prism("inner_race_outside", "cam"), prism("cam", "hub_bore")
    for solid, name in ((hub, "hub"), (inner, "inner_race"), (outer, "outer_race")):
        solid.label, solid.color = name, Color(*CHILD_COLORS[name])
    shape = Compound(children=[hub, inner, outer])
    cam_major, cam_minor = _axes(ball["cam"])
    bore_rear, bore_front = (_axes(e["outer_race_outside"]) for e in ends)
    info = {"deformation": design.wave_generator.deformation if deformation is None else model.name,
            "w0_mm": model.w0, "neutral_radius_mm": r_m,
            "bearing_outer_diameter_mm": 2 * g.bearing_outer_radius, "bearing_section_mm": g.bearing_section,
            "race_thickness_mm": g.race_thickness, "width_mm": g.width, "hub_bore_diameter_mm": g.hub_bore_diameter,
            "coning": coning, "ball_plane_z_mm": z_ball,
            "deformation_scale": {"rear": scale(z0), "ball_plane": scale(z_ball), "front": scale(z1)},
            "cam_major_axis_mm": cam_major, "cam_minor_axis_mm": cam_minor,
            "outer_race_major_axis_mm": {"rear": bore_rear[0], "front": bore_front[0]},
            "outer_race_minor_axis_mm": {"rear": bore_rear[1], "front": bore_front[1]},
            "ball_gap_min_mm": float(gap), "z_range_mm": [z0, z1]}
    named = {k: loops[k] for k in ("outer_race_outside", "outer_race_bore", "inner_race_outside", "cam", "hub_bore")}
    return DrivePart(name="wave_generator", shape=shape, expected_solids=3, color=COLOR, sketch=None, section_z=z_ball,
                     z_range=(z0, z1), loops=named, sketch_deviation=dev, info=info, ruled_sections=end_loops)
