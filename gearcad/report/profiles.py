"""The 2D part of report.json and the profile CSV files (the documented output contract)."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from gearcad.geometry.chain import ProfileSet
from gearcad.geometry.curves import ProfilePoints
from gearcad.geometry.roots import MIN_ROOT_CURVATURE_RADIUS_MODULES, RootCurvature, root_curvatures, tip_curvatures

__all__ = ["PROFILE_FILES", "profile_report", "sampled_profiles", "write_profile_csvs"]

PROFILE_FILES = ("hob", "flexspline", "rigid_theoretical", "rigid_fitted", "cutter")


def _arc(center: np.ndarray, radius: float) -> dict[str, Any]:
    return {"radius_mm": float(radius), "center_mm": [float(center[0]), float(center[1])]}


def _pt(p: np.ndarray) -> list[float]:
    return [float(p[0]), float(p[1])]


def _line_pressure_angle(p0: np.ndarray, p1: np.ndarray, radius: float) -> float:
    """Angle (rad) between a line and the radius where it crosses a circle about the origin."""
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    # |p0 + t d| = radius
    b, c = float(p0 @ d), float(p0 @ p0 - radius**2)
    disc = b * b - c
    if disc < 0:
        return float("nan")
    ts = [-b + math.sqrt(disc), -b - math.sqrt(disc)]
    t = min(ts, key=abs)
    x = p0 + t * d
    return float(np.arccos(min(1.0, abs(float(d @ (x / np.linalg.norm(x)))))))


def sampled_profiles(ps: ProfileSet) -> dict[str, ProfilePoints]:
    """Sampled points of every output profile (about points_per_flank per half)."""
    n = ps.design.sampling.points_per_flank
    return {name: getattr(ps, name).sample(2 * n) for name in PROFILE_FILES}


def write_profile_csvs(ps: ProfileSet, folder: Path) -> dict[str, Path]:
    """Write ``folder/<name>.csv`` with header ``x_mm,y_mm,segment`` for every profile."""
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, s in sampled_profiles(ps).items():
        path = folder / f"{name}.csv"
        with path.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["x_mm", "y_mm", "segment"])
            for (x, y), lab in zip(s.points, s.labels, strict=True):
                w.writerow([f"{x:.12f}", f"{y:.12f}", lab])
        out[name] = path
    return out


def _inputs(ps: ProfileSet) -> dict[str, Any]:
    out = asdict(ps.design)
    if ps.flank_allowance is not None and ps.flank_allowance.automatic:
        out["rigid"]["flank_allowance"] = "auto"  # as given; the value found is in report.meshing.flank_allowance
    return out


def profile_report(ps: ProfileSet, roots: dict[str, RootCurvature] | None = None) -> dict[str, Any]:
    """The report sections of the profile chain (mm, degrees where the key says ``_deg``).

    ``roots``: the parts' root curvature (:func:`gearcad.geometry.roots.root_curvatures`), computed here if None.
    """
    roots = root_curvatures(ps) if roots is None else roots
    tips = tip_curvatures(ps)
    d, rack, fit = ps.design, ps.design.rack, ps.rigid_fit
    m = d.module
    s1 = np.array([1.0, -1.0])
    curve = fit.curve
    offset = ps.fit_offset
    fitted_pa = _line_pressure_angle(curve.point_b + offset, curve.point_c + offset, d.rigid_pitch_radius)
    theo = ps.theoretical
    comparison = [
        {"parameter": "tip arc radius (modules)", "hob": rack.tip_radius / m,
         "theoretical": theo["tip_radius"] / m, "fitted": curve.tip_radius / m},
        {"parameter": "root arc radius (modules)", "hob": rack.root_radius / m,
         "theoretical": theo["root_radius"] / m, "fitted": curve.root_radius / m},
        {"parameter": "pressure angle (deg)", "hob": math.degrees(rack.pressure_angle),
         "theoretical": math.degrees(theo["pressure_angle"]), "fitted": math.degrees(fitted_pa)},
        {"parameter": "profile type", "hob": "CTC", "theoretical": "conjugate curve", "fitted": "CTC"},
        {"parameter": "fit error RMS (modules)", "hob": None, "theoretical": None, "fitted": fit.rms / m},
    ]
    base_radius = d.flexspline_pitch_radius * math.cos(rack.pressure_angle)
    return {
        "inputs": _inputs(ps),
        "drive": d.summary(),
        "hob": {
            "frame": "hob frame S1: x1 on the datum line, y1 away from the gear centre, tooth centred on x1 = 0; "
                     "values for the right flank",
            "pressure_angle_deg": math.degrees(rack.pressure_angle),
            "profile_shift_coefficient": d.hob.profile_shift,
            "k": rack.k,
            "b_mm": rack.b,
            "tip_arc": _arc(rack.tip_center * s1, rack.tip_radius),
            "root_arc": _arc(rack.root_center * s1, rack.root_radius),
            "tangent_point_b_mm": _pt(rack.point_b * s1),
            "tangent_point_c_mm": _pt(rack.point_c * s1),
            "tooth_thickness_mm": rack.thickness,
            "addendum_mm": rack.addendum,
            "dedendum_mm": rack.dedendum,
            "tip_land_half_width_mm": float(rack.right_flank()[0].end[0]),  # the flat, up to the edge's rounding
            "tip_edge_radius_mm": rack.tip_edge_radius,
            "root_land_half_width_mm": float(rack.pitch / 2 - rack.point_d[0]),
            "source_parameters_mm": rack.source_parameters,
        },
        "flexspline": {
            "pitch_radius_mm": d.flexspline_pitch_radius,
            "tip_radius_mm": d.flexspline_tip_radius,
            "root_radius_mm": d.flexspline_root_radius,
            "generating_tip_radius_mm": d.flexspline_generating_tip_radius,
            "involute_base_radius_mm": base_radius,
            "undercut": [u.as_dict() for u in ps.undercuts.get("flexspline", [])],
            "root_min_curvature_radius_mm": roots["flexspline"].radius,
            "tip_min_curvature_radius_mm": tips["flexspline"].radius,
        },
        "rigid": {
            "pitch_radius_mm": d.rigid_pitch_radius,
            "tip_radius_mm": d.rigid_tip_radius,
            "root_radius_mm": d.rigid_root_radius,
            "rolling_radii_mm": list(d.rolling_radii),
            "undercut": [u.as_dict() for u in ps.undercuts.get("rigid_theoretical", [])],
            "root_min_curvature_radius_mm": roots["rigid"].radius,
            "tip_min_curvature_radius_mm": tips["rigid"].radius,
        },
        "rigid_theoretical": {
            "tip_radius_mm": theo["tip_radius"],
            "root_radius_mm": theo["root_radius"],
            "pressure_angle_deg": math.degrees(theo["pressure_angle"]),
            "note": "radii of circles fitted to the conjugates of the hob's tip and root arcs; "
                    "pressure angle at the rigid pitch circle",
        },
        "rigid_fit": {
            "frame": "hob-like frame of the rigid spline: origin at rigid-frame point "
                     f"({offset[0]:.6f}, {offset[1]:.6f}) mm, y radially outwards; tooth near x = 0, space at pi*m/2",
            "frame_origin_mm": _pt(offset),
            "tip_arc": _arc(curve.tip_center, curve.tip_radius),
            "root_arc": _arc(curve.root_center, curve.root_radius),
            "tangent_point_b_mm": _pt(curve.point_b),
            "tangent_point_c_mm": _pt(curve.point_c),
            "k": curve.k,
            "b_mm": curve.b,
            "pressure_angle_deg": math.degrees(fitted_pa),
            "rms_mm": fit.rms,
            "max_mm": fit.max,
            "points": int(len(ps.rigid_fit_points)),
            "function_evaluations": fit.iterations,
            "source_parameters_mm": curve.parameters,
            "tangency_error_mm": max(curve.tangency_errors().values()),
        },
        "cutter": {
            "teeth": d.cutter_teeth,
            "pitch_radius_mm": d.cutter_pitch_radius,
            "center_distance_mm": d.cutter_center_distance,
            "tip_radius_mm": d.rigid_root_radius - d.cutter_center_distance,
            "root_radius_mm": d.rigid_tip_radius - d.cutter.clearance * m - d.cutter_center_distance,
            "roundtrip_max_mm": ps.roundtrip_max,
            "undercut": [u.as_dict() for u in ps.undercuts.get("cutter", [])],
            "root_min_curvature_radius_mm": roots["cutter"].radius,
            "tip_min_curvature_radius_mm": tips["cutter"].radius,
        },
        "root_curvature": {
            "region": "each part's tooth outline between its root circle and its pitch circle (the dedendum); "
                      "a corner there counts as radius 0",
            "minimum_radius_mm": MIN_ROOT_CURVATURE_RADIUS_MODULES * m,
            **{part: rc.as_dict() for part, rc in roots.items()},
        },
        "comparison": comparison,
    }
