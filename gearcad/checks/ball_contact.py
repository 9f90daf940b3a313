"""3D check of the ball bearing: every ball touches both raceways and overlaps neither, at every analysed angle.

Part of the 3D check (:func:`gearcad.checks.interference_3d.interference_3d`). It reads the built B-rep:

* the balls: every child solid named ``ball_NN``, its centre and radius from its spherical face;
* the raceways: the groove faces of ``inner_race`` and ``outer_race`` (the rational faces of each ring).

At the wave generator's zero position the balls are measured where they were built. At every other analysed
angle ``omega`` the balls have rolled along the ball track with the cage (the wave-generator frame, in which the
races stand still): each ball is moved to the track point of its material angle advanced by
``BallBearingLayout.cage_advance * omega`` (the track of the deformation model the 3D check uses, at the ball
plane's scale), keeping its built radius. For each ball and race the distance from the ball's centre to the
groove surface is found as the foot of the perpendicular on the B-rep's own groove surfaces (OCC's local
extremum search, seeded by the nearest of the surfaces' sample points); ``distance - radius`` is the gap
(negative: the ball overlaps the race).

Verdicts per angle: **interference** where a ball overlaps a race by more than the raceways' measured curve
deviation (the surfaces are fits of the exact offsets within ``DrivePart.sketch_deviation``); **contact** when
every ball's gap to both raceways is at most the contact gap (``meshing.contact_tolerance``, the tolerance of
the other contact verdicts); neighbouring balls must not overlap each other either. The control (a test): a ball
0.05 mm too large overlaps each race by 25 um and is flagged.

Units: mm; ``_um`` keys in micrometres.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.Extrema import Extrema_GenLocateExtPS
from OCP.GeomAbs import GeomAbs_BSplineSurface, GeomAbs_Sphere
from OCP.GeomAdaptor import GeomAdaptor_Surface
from OCP.gp import gp_Pnt
from OCP.TopAbs import TopAbs_FACE
from scipy.spatial import cKDTree

from gearcad.checks import require
from gearcad.geometry.ball_bearing import normal_offsets
from gearcad.geometry.kinematics import Deformation
from gearcad.occ import sub_shapes

__all__ = ["RACES", "ball_contacts", "ball_findings", "built_balls", "groove_surfaces"]

RACES = ("inner_race", "outer_race")
SAMPLES = 24  # samples along each groove face (times 5 across) seeding the search
CANDIDATES = 3  # nearest samples a search starts from


def built_balls(part) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names, centres (n, 3) and radii (n,) of the ball solids of the wave generator's B-rep."""
    names, centres, radii = [], [], []
    for child in part.shape.children:
        if not child.label.startswith("ball_"):
            continue
        faces = sub_shapes(child.wrapped, TopAbs_FACE)
        surf = BRepAdaptor_Surface(faces[0])
        require(len(faces) == 1 and surf.GetType() == GeomAbs_Sphere, f"{child.label}: not one spherical face")
        sphere = surf.Sphere()
        c = sphere.Location()
        names.append(child.label)
        centres.append((c.X(), c.Y(), c.Z()))
        radii.append(sphere.Radius())
    return names, np.array(centres, dtype=float).reshape(-1, 3), np.array(radii, dtype=float)


def groove_surfaces(part, race: str) -> list:
    """The groove faces' surfaces of ``race`` in the B-rep (its B-spline faces of degree 2 across the track)."""
    solid = next(c for c in part.shape.children if c.label == race)
    out = []
    for face in sub_shapes(solid.wrapped, TopAbs_FACE):
        adaptor = BRepAdaptor_Surface(face)
        if adaptor.GetType() == GeomAbs_BSplineSurface and adaptor.VDegree() == 2:  # the rational arc across
            out.append(BRep_Tool.Surface_s(face))
    require(bool(out), f"wave generator {race}: no groove face in the B-rep")
    return out


class _Grooves:
    """Distance from points to one race's groove surfaces: the nearest surface samples seed a local search for
    the foot of the perpendicular (OCC ``Extrema_GenLocateExtPS``) on the few surfaces they belong to."""

    def __init__(self, surfaces: list):
        self.adaptors = [GeomAdaptor_Surface(s) for s in surfaces]  # the locators keep no reference to them
        self.locators = [Extrema_GenLocateExtPS(a) for a in self.adaptors]
        pts, seeds = [], []
        for k, s in enumerate(surfaces):
            u0, u1, v0, v1 = s.Bounds()
            for u in np.linspace(u0, u1, SAMPLES):
                for v in np.linspace(v0, v1, 5):
                    p = s.Value(float(u), float(v))
                    pts.append((p.X(), p.Y(), p.Z()))
                    seeds.append((k, float(u), float(v)))
        self.tree, self.seeds = cKDTree(np.array(pts)), seeds

    def distance(self, point: np.ndarray) -> float:
        _, idx = self.tree.query(point, k=CANDIDATES)
        best = math.inf
        p = gp_Pnt(*map(float, point))
        for i in np.atleast_1d(idx):
            k, u, v = self.seeds[int(i)]
            loc = self.locators[k]
            loc.Perform(p, u, v)
            if loc.IsDone():
                best = min(best, math.sqrt(loc.SquareDistance()))
        return best


def ball_contacts(design, part, angles_deg: list[float], deformation: Deformation,
                  contact_gap: float) -> dict[str, Any]:
    """Balls against both raceways at each wave-generator angle (the ``balls`` entry of the 3D check).

    Args:
        design: the DriveDesign (its ball layout gives the count, the phases and the cage's advance).
        part: the wave generator DrivePart (B-rep with ``ball_NN``, ``inner_race``, ``outer_race`` children).
        angles_deg: wave-generator angles relative to the rigid spline.
        deformation: the neutral-line model of the 3D check (scaled here to the ball plane, as built).
        contact_gap: a ball touches a raceway when its gap is at most this (mm).
    """
    layout = design.ball_bearing
    names, centres, radii = built_balls(part)
    require(len(names) == layout.ball_count, f"wave generator: {len(names)} ball solids, expected {layout.ball_count}")
    info = part.info["ball_bearing"]
    model = deformation.scaled(part.info["deformation_scale"]["ball_plane"])
    track, z_ball = info["ball_track_offset_mm"], part.info["ball_plane_z_mm"]
    placed = np.column_stack([normal_offsets(model, layout.ball_phases(0.0), track), np.full(len(names), z_ball)])
    grooves = {race: _Grooves(groove_surfaces(part, race)) for race in RACES}
    overlap_floor = float(part.sketch_deviation) + 1e-7
    res: dict[str, Any] = {
        "count": len(names), "diameter_mm": float(2 * radii.mean()) if len(radii) else None,
        "diameter_range_mm": [float(2 * radii.min()), float(2 * radii.max())] if len(radii) else None,
        "placement_error_mm": float(np.linalg.norm(centres - placed, axis=1).max()) if len(names) else 0.0,
        "angles_deg": list(angles_deg), "contact_gap_mm": contact_gap, "overlap_floor_mm": overlap_floor,
        "cage_advance": layout.cage_advance,
        "max_overlap_um": {r: [] for r in RACES}, "max_gap_um": {r: [] for r in RACES},
        "ball_ball_min_clearance_mm": [], "interference": [], "contact": [], "worst": [],
    }
    for ang in angles_deg:
        om = math.radians(ang)
        at = centres if ang == 0.0 else np.column_stack(
            [normal_offsets(model, layout.ball_phases(om), track), np.full(len(names), z_ball)])
        worst: dict[str, Any] | None = None
        bad = False
        touching = True
        for race in RACES:
            gaps = np.array([grooves[race].distance(c) for c in at]) - radii
            res["max_overlap_um"][race].append(max(0.0, float(-gaps.min())) * 1000.0)
            res["max_gap_um"][race].append(float(gaps.max()) * 1000.0)
            i = int(np.argmin(gaps))
            if -gaps[i] > overlap_floor:
                bad = True
                worst = worst or {"ball": names[i], "race": race, "overlap_um": float(-gaps[i]) * 1000.0}
            j = int(np.argmax(gaps))
            if gaps[j] > contact_gap:
                touching = False
                worst = worst or {"ball": names[j], "race": race, "gap_um": float(gaps[j]) * 1000.0}
        nxt = np.roll(np.arange(len(at)), -1)
        clear = np.linalg.norm(at - at[nxt], axis=1) - radii - radii[nxt]
        res["ball_ball_min_clearance_mm"].append(float(clear.min()))
        if clear.min() < -overlap_floor:
            bad = True
            worst = worst or {"ball": names[int(np.argmin(clear))], "race": "next ball",
                              "overlap_um": float(-clear.min()) * 1000.0}
        res["interference"].append(bad)
        res["contact"].append(touching)
        res["worst"].append(worst)
    return res


def ball_findings(balls: dict[str, Any]) -> list[str]:
    """What is wrong with the balls at each angle (overlap or a ball that does not touch a raceway)."""
    out = []
    for i, ang in enumerate(balls["angles_deg"]):
        w = balls["worst"][i]
        if balls["interference"][i] and w:
            out.append(f"ball {w['ball']} overlaps the {w['race'].replace('_', ' ')} by {w['overlap_um']:.2f} um "
                       f"at {ang:.3f} deg (> {balls['overlap_floor_mm'] * 1000:.3f} um curve deviation)")
        elif not balls["contact"][i] and w:
            out.append(f"ball {w['ball']} is {w['gap_um']:.2f} um from the {w['race'].replace('_', ' ')} at "
                       f"{ang:.3f} deg (touching: <= {balls['contact_gap_mm'] * 1000:.2f} um)")
    return out
