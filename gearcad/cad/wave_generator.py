"""Wave generator: cam, flexible bearing (inner and outer race rings) and hub, as mounted.

The deformation is a callable ``w(phi)``: radial displacement of the
flexspline's neutral line (radius ``r_m``) at the undeformed angle ``phi``
from the major axis (+y), default ``w0 cos 2 phi``. The neutral line is
inextensible, so the tangential displacement is ``v = -int_0^phi w`` (for
the cosine ``v = -(w0/2) sin 2 phi``); a point goes to radius ``r_m + w`` at
polar angle ``phi + v / r_m``.

Every bearing surface is a normal offset of that deformed neutral line
(sections keep their thickness and stay normal to it): the outer race's
outside is the flexspline bore, each race is ``race_thickness`` thick, the
inner race's bore is the cam contour. Balls are not modelled. The hub is the
cam plug with its bore; the three solids are returned as one compound at
their mounted position, centred on the toothed rim, each a named and
coloured child (``hub``, ``inner_race``, ``outer_race``: sub-assemblies in STEP).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from build123d import Color, Compound

from gearcad.cad.part import Part
from gearcad.cad.sketch import (Curve2D, approximate_points, circle_curve, closed_wire, curve_deviation, planar_face,
                                signed_area)
from gearcad.cad.solids import extrude
from gearcad.design import DriveDesign
from gearcad.errors import GeometryError

__all__ = ["build_wave_generator", "deformed_contour", "neutral_line"]

COLOR = (0.25, 0.45, 0.75)
# the cam/hub in the part colour, the bearing races in two steel greys
CHILD_COLORS = {"hub": COLOR, "inner_race": (0.62, 0.64, 0.68), "outer_race": (0.52, 0.54, 0.58)}
GRID = 4096  # samples of the closed contours
PIECES = 8  # B-spline pieces per contour


def neutral_line(r_m: float, w: Callable[[np.ndarray], np.ndarray], v: Callable[[np.ndarray], np.ndarray] | None,
                 phi: np.ndarray) -> np.ndarray:
    """Deformed neutral-line points at material angles ``phi`` (a periodic grid over [0, 2 pi))."""
    wv = np.asarray(w(phi), dtype=float)
    if v is None:
        # v' = -w, trapezoid on the periodic grid; the contour only closes if w has zero mean
        h = phi[1] - phi[0]
        vv = -np.concatenate([[0.0], np.cumsum(0.5 * h * (wv[1:] + wv[:-1]))])
        closing = -(vv[-1] - 0.5 * h * (wv[-1] + wv[0]))
        if abs(closing) > 1e-9 * r_m:
            raise GeometryError(f"the deformation w(phi) has a non-zero mean: the neutral line would stretch "
                                f"by {closing:.3e} mm")
    else:
        vv = np.asarray(v(phi), dtype=float)
    theta = phi + vv / r_m
    rho = r_m + wv
    return rho[:, None] * np.stack([-np.sin(theta), np.cos(theta)], axis=-1)


def deformed_contour(line: np.ndarray, offset: float) -> np.ndarray:
    """Normal offset of a closed counter-clockwise point loop (positive: outwards)."""
    tangent = np.roll(line, -1, axis=0) - np.roll(line, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=-1)
    return line + offset * normal


def _loop(points: np.ndarray, tol: float, label: str) -> tuple[list[Curve2D], float]:
    """A closed point loop as PIECES approximating B-splines (sharing end points) and its deviation."""
    n = len(points)
    step = n // PIECES
    curves, dev = [], 0.0
    for k in range(PIECES):
        idx = np.arange(k * step, (k + 1) * step + 1) % n
        pts = points[idx]
        c = approximate_points(pts, tol, label)
        curves.append(c)
        dev = max(dev, curve_deviation(c, pts))
    return curves, dev


def build_wave_generator(design: DriveDesign, w: Callable[[np.ndarray], np.ndarray] | None = None,
                         v: Callable[[np.ndarray], np.ndarray] | None = None) -> Part:
    """The wave generator for ``design``; ``w``/``v`` override the cosine deformation (mm, of phi in rad)."""
    g = design.dimensions.wave_generator
    flex = design.dimensions.flexspline
    tol = design.export.sketch_tolerance * design.module
    r_m, w0 = g.neutral_radius, g.w0
    if w is None:
        w = lambda phi: w0 * np.cos(2 * phi)  # noqa: E731
        v = lambda phi: -0.5 * w0 * np.sin(2 * phi)  # noqa: E731
    phi = np.linspace(0.0, 2 * math.pi, GRID, endpoint=False)
    line = neutral_line(r_m, w, v, phi)
    s_bore = g.bearing_outer_radius - r_m  # offsets from the neutral line (negative: inwards)
    offsets = {"outer_race_outside": s_bore, "outer_race_bore": s_bore - g.race_thickness,
               "inner_race_outside": s_bore - g.bearing_section + g.race_thickness,
               "cam": s_bore - g.bearing_section}
    loops, dev = {}, 0.0
    for key, s in offsets.items():
        loops[key], dk = _loop(deformed_contour(line, s), tol, key)
        dev = max(dev, dk)
    bore = circle_curve(g.hub_bore_diameter / 2, label="hub_bore")
    z0 = flex.length - flex.face_width / 2 - g.width / 2
    loops["hub_bore"] = [bore]

    def ring(outer: str, inner: str):  # own wires per solid: the solids touch but share no edges
        return extrude(planar_face(closed_wire(loops[outer]), signed_area(loops[outer]) > 0,
                                   [(closed_wire(loops[inner]), signed_area(loops[inner]) > 0)]), z0, g.width)

    outer, inner, hub = ring("outer_race_outside", "outer_race_bore"), ring("inner_race_outside", "cam"), \
        ring("cam", "hub_bore")
    for solid, name in ((hub, "hub"), (inner, "inner_race"), (outer, "outer_race")):
        solid.label, solid.color = name, Color(*CHILD_COLORS[name])
    shape = Compound(children=[hub, inner, outer])
    info = {"deformation": design.wave_generator.deformation, "w0_mm": w0, "neutral_radius_mm": r_m,
            "bearing_outer_diameter_mm": 2 * g.bearing_outer_radius, "bearing_section_mm": g.bearing_section,
            "race_thickness_mm": g.race_thickness, "width_mm": g.width, "hub_bore_diameter_mm": g.hub_bore_diameter,
            "cam_major_axis_mm": float(2 * np.max(np.linalg.norm(deformed_contour(line, offsets["cam"]), axis=1))),
            "cam_minor_axis_mm": float(2 * np.min(np.linalg.norm(deformed_contour(line, offsets["cam"]), axis=1))),
            "z_range_mm": [z0, z0 + g.width]}
    outline = [loops["outer_race_outside"], loops["outer_race_bore"], loops["inner_race_outside"], loops["cam"], [bore]]
    return Part("wave_generator", shape, 3, COLOR, None, z0 + g.width / 2, outline, dev, info)
