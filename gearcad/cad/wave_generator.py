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

The flexible ball bearing (:mod:`gearcad.geometry.ball_bearing` for its layout,
:mod:`gearcad.cad.raceway` for its B-rep): each race carries a circular-arc
groove of radius ``r_g = f D`` (``wave_generator.groove_conformity``), centred on
the ball plane and following the ball track (the normal offset of the deformed
neutral line through the middle of the race gap, at the ball plane's scale);
the inner race's groove is in its prism, the outer race's in its coned
bore, in the ball plane's section (see :mod:`gearcad.cad.raceway`).
``ball_count`` balls of diameter ``D`` sit on the track, each touching both
groove bottoms; the optional cage is a ring on the track with a
pocket per ball. The balls rotate with the cage in the wave-generator frame;
they are built at the wave generator's zero position.

The solids are returned as one compound at their mounted position, centred on
the toothed rim, each a named and coloured child (``hub``, ``inner_race``,
``outer_race``, ``ball_01`` ... ``ball_NN``, ``cage``: sub-assemblies in STEP).
``DrivePart.loops`` holds the ball-plane section (DXF layer OUTLINE: the race
lands beside the grooves, cam and hub bore; layer GROOVES: the two groove
bottoms; BALLS: one circle per ball, its equator; CAGE: the cage's walls),
``DrivePart.ruled_sections`` the outer race's rear and front loops (the 3D
check meshes those). The build re-reads the ball plane from the drawing
(:mod:`gearcad.checks.ball_files`).

Units: mm, rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from build123d import Color, Compound

from gearcad.cad.part import DrivePart
from gearcad.cad.raceway import ball_solids, cage_solid, fit_offsets, groove_band, ring_solid, ruled_band
from gearcad.cad.sketch import Curve2D, circle_curve, closed_wire, planar_face, signed_area
from gearcad.cad.solids import extrude
from gearcad.design import DriveDesign
from gearcad.errors import GeometryError
from gearcad.geometry.ball_bearing import normal_offsets
from gearcad.geometry.kinematics import Deformation, deformation_for_design

__all__ = ["bearing_contours", "build_wave_generator"]

COLOR = (0.25, 0.45, 0.75)
# the cam/hub in the part colour, the bearing races in two steel greys, balls bright steel, the cage brass
CHILD_COLORS = {"hub": COLOR, "inner_race": (0.62, 0.64, 0.68), "outer_race": (0.52, 0.54, 0.58),
                "ball": (0.80, 0.81, 0.83), "cage": (0.80, 0.62, 0.25)}
GRID = 4096  # samples of the closed contours (gap check)
GROOVE_LOOPS = ("inner_groove_bottom", "outer_groove_bottom")  # DXF layer GROOVES: the groove bottoms in the ball plane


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
    phi = np.linspace(0.0, 2 * math.pi, samples, endpoint=False)
    return {k: normal_offsets(model, phi, h) for k, h in offsets.items()}


def _axes(contour: np.ndarray) -> tuple[float, float]:
    r = np.linalg.norm(contour, axis=1)
    return float(2 * r.max()), float(2 * r.min())


def build_wave_generator(design: DriveDesign, deformation: Deformation | None = None, coning: bool = True) -> DrivePart:
    """The wave generator for ``design``: hub, grooved races, balls and (optionally) the cage.

    Args:
        design: the DriveDesign.
        deformation: neutral-line model; default ``deformation_for_design(design,
            design.wave_generator.deformation)`` (nominal ``w0`` at the cup's open end).
        coning: False builds every section at the model's full deformation (a prism; for a
            flexspline deformed uniformly along its axis).
    """
    g = design.dimensions.wave_generator
    flex = design.dimensions.flexspline
    balls = design.ball_bearing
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
    track = s_bore - g.bearing_section / 2
    ends = [bearing_contours(model, scale(z), race) for z in (z0, z1)]
    inner_outside = bearing_contours(model, scale(z_ball), {"inner_race_outside": offsets["inner_race_outside"]})
    # the ball gap must absorb the outer race's tilt relative to the prismatic inner race
    gap = np.min([np.linalg.norm(e["outer_race_bore"] - inner_outside["inner_race_outside"], axis=1) for e in ends])
    if not gap > 0.1 * (g.bearing_section - 2 * g.race_thickness):
        raise GeometryError(f"wave generator: the coned outer race comes within {gap:.4f} mm of the inner race "
                            f"(bearing section {g.bearing_section:.3f} mm, races {g.race_thickness:.3f} mm)")

    ball_plane = model.scaled(scale(z_ball))
    cage = balls.cage
    cage_offsets = [track + cage.thickness / 2, track - cage.thickness / 2] if cage else []
    # the groove bottoms are offsets of the ball plane's section too: their deviation is measured with the rest
    bottoms = [offsets["inner_race_outside"] - balls.groove_depth, race["outer_race_bore"] + balls.groove_depth]
    (mid, rear, front), dev = fit_offsets([(ball_plane, [*offsets.values(), *bottoms, *cage_offsets]),
                                           (model.scaled(scale(z0)), list(race.values())),
                                           (model.scaled(scale(z1)), list(race.values()))], tol)
    knots = mid.knots
    loops: dict[str, Sequence[Curve2D]] = {k: mid.curves(h, k) for k, h in offsets.items()}
    loops["hub_bore"] = [circle_curve(g.hub_bore_diameter / 2, label="hub_bore")]
    layers: dict[str, str] = {}
    for key, h in zip(GROOVE_LOOPS, bottoms, strict=True):  # the drawing's ball plane: groove bottoms, balls, cage
        loops[key], layers[key] = mid.curves(h, key), "GROOVES"
    end_loops: list[tuple[float, list[Sequence[Curve2D]]]] = [
        (z, [e.curves(h, f"{k}_{z:.3f}") for k, h in race.items()]) for e, z in ((rear, z0), (front, z1))]

    r_g, depth, a = balls.groove_radius, balls.groove_depth, balls.groove_half_width
    o_rear, o_front = rear.poles(race["outer_race_outside"]), front.poles(race["outer_race_outside"])
    b_rear, b_front = rear.poles(race["outer_race_bore"]), front.poles(race["outer_race_bore"])
    land = mid.poles(offsets["inner_race_outside"])
    cam = mid.poles(offsets["cam"])

    def grooved(rear_p, mid_p, front_p, side: int):
        return [ruled_band(rear_p, z0, mid_p, z_ball - a),
                groove_band(mid_p, mid.normal, z_ball, r_g, depth, side),
                ruled_band(mid_p, z_ball + a, front_p, z1)]

    bore = mid.poles(race["outer_race_bore"])
    outer = ring_solid([ruled_band(o_rear, z0, o_front, z1)], grooved(b_rear, bore, b_front, +1), knots,
                       "wave generator outer race")
    inner = ring_solid(grooved(land, land, land, -1), [ruled_band(cam, z0, cam, z1)], knots,
                       "wave generator inner race")
    cam_curves = loops["cam"]
    hub = extrude(planar_face(closed_wire(cam_curves), signed_area(cam_curves) > 0,
                              [(closed_wire(loops["hub_bore"]), signed_area(loops["hub_bore"]) > 0)]), z0, g.width)
    phases = balls.ball_phases(0.0)
    centres = np.column_stack([normal_offsets(ball_plane, phases, track), np.full(len(phases), z_ball)])
    children = [hub, inner, outer]
    for solid, name in ((hub, "hub"), (inner, "inner_race"), (outer, "outer_race")):
        solid.label, solid.color = name, Color(*CHILD_COLORS[name])
    for i, ball in enumerate(ball_solids(centres, balls.ball_diameter)):
        ball.label, ball.color = f"ball_{i + 1:02d}", Color(*CHILD_COLORS["ball"])
        children.append(ball)
        loops[ball.label] = [circle_curve(balls.ball_diameter / 2, tuple(centres[i, :2]), ball.label)]
        layers[ball.label] = "BALLS"
    if cage:
        for key, h in (("cage_outside", cage_offsets[0]), ("cage_bore", cage_offsets[1])):
            loops[key], layers[key] = mid.curves(h, key), "CAGE"  # the drawing's and the 3D check's cage walls
        ring = cage_solid(mid, track, cage.thickness, z_ball, cage.width, centres, phases, cage.pocket_diameter / 2)
        ring.label, ring.color = "cage", Color(*CHILD_COLORS["cage"])
        children.append(ring)
    shape = Compound(children=children)
    cam_pts = bearing_contours(model, scale(z_ball), {"cam": offsets["cam"]})["cam"]
    cam_major, cam_minor = _axes(cam_pts)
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
            "ball_gap_min_mm": float(gap), "z_range_mm": [z0, z1],
            "ball_bearing": balls.summary() | {"ball_track_offset_mm": track,
                                               "ball_centers_mm": np.round(centres, 9).tolist()}}
    return DrivePart(name="wave_generator", shape=shape, expected_solids=len(children), color=COLOR, sketch=None,
                     section_z=z_ball, z_range=(z0, z1), loops=loops, sketch_deviation=dev, info=info,
                     ruled_sections=end_loops, layers=layers)
