"""The smallest radius of curvature in each part's root region, and the check on it.

A tool corner that is not rounded traces a trochoid of a few micrometres' radius of curvature into
the part it generates (the hob's tip edge into the flexspline root: ~5 um on the default drive, a
stress concentration of ~6.5). The radius comes from the exact segments
(:func:`gearcad.geometry.curves.curvature`: arcs, lines and generated segments with derivatives
carried through the conjugation maps), not from samples.

*Root region* of a part: its tooth outline between the root circle and the pitch circle -- the
dedendum, where the root fillet and the root land lie (external gears, flexspline and cutter:
``r <= pitch radius``; the internal rigid spline: ``r >= pitch radius``). Where two segments meet
there at an angle (a kink of more than :data:`KINK_ANGLE`) the radius is 0.

Units: mm and rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from gearcad.errors import DesignError
from gearcad.geometry.chain import ProfileSet
from gearcad.geometry.curves import Profile, Segment, cross2, curvature

__all__ = ["KINK_ANGLE", "MIN_ROOT_CURVATURE_RADIUS_MODULES", "RootCurvature", "check_root_curvature",
           "root_curvature", "root_curvatures", "tip_curvatures"]

# The build fails when a part's root has a smaller radius of curvature than this (modules). A sharp
# tool corner leaves ~0.01 m (160 teeth; ~0.03 m at 50 teeth), the default roundings 0.3 m.
MIN_ROOT_CURVATURE_RADIUS_MODULES = 0.1

# Consecutive segments whose normals differ by more than this (rad) meet in a corner.
KINK_ANGLE = 1e-3

_SAMPLES = 801


@dataclass(frozen=True)
class RootCurvature:
    """The smallest radius of curvature (mm) of one part's root region and where it is."""

    part: str
    profile: str  # the Profile analysed (e.g. "rigid_fitted")
    radius: float  # 0 at a corner
    point: np.ndarray  # gear frame (mm)
    centre: np.ndarray  # its centre of curvature
    label: str  # segment label there
    region: tuple[float, float]  # radial band (mm) of the root region
    key: str  # the config key whose rounding sets it

    def as_dict(self) -> dict:
        return {"profile": self.profile, "min_curvature_radius_mm": self.radius,
                "at_radius_mm": float(np.hypot(*self.point)), "at_point_mm": [float(v) for v in self.point],
                "segment": self.label, "region_radii_mm": [float(v) for v in self.region], "set_by": self.key}


def _in_region(p: np.ndarray, region: tuple[float, float]) -> np.ndarray:
    r = np.hypot(p[..., 0], p[..., 1])
    return (r >= region[0] - 1e-12) & (r <= region[1] + 1e-12)


def _segment_minimum(seg: Segment, region: tuple[float, float]) -> tuple[float, np.ndarray, np.ndarray] | None:
    """Smallest radius of curvature of ``seg`` inside the radial band (refined between samples), its point and
    centre of curvature."""
    u = np.linspace(0.0, 1.0, _SAMPLES)
    p, _ = seg.evaluate(u)
    inside = _in_region(p, region) & np.all(np.isfinite(p), axis=1)
    if not inside.any():
        return None
    k = np.abs(curvature(seg, u))
    k[~inside] = -1.0
    i = int(np.argmax(k))
    if np.isinf(k[i]):
        return 0.0, p[i], p[i]
    lo, hi = u[max(i - 1, 0)], u[min(i + 1, len(u) - 1)]
    best_u, best_k = u[i], k[i]
    if hi > lo:
        res = minimize_scalar(lambda t: -abs(float(curvature(seg, np.array([t]))[0])), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-12})
        q = seg.evaluate(np.array([res.x]))[0]
        if -res.fun > best_k and _in_region(q, region)[0]:
            best_u, best_k = float(res.x), -float(res.fun)
    q, n = seg.evaluate(np.array([best_u]))
    signed = float(curvature(seg, np.array([best_u]))[0])
    centre = q[0] - n[0] / signed if signed != 0.0 else np.full(2, np.nan)
    return (1.0 / best_k if best_k > 0 else float("inf")), q[0], centre


def root_curvature(profile: Profile, region: tuple[float, float], part: str = "", key: str = "") -> RootCurvature:
    """The smallest radius of curvature of ``profile`` within the radial band ``region`` (mm)."""
    best = (float("inf"), np.full(2, np.nan), np.full(2, np.nan), "")
    segments = [s for s in profile.segments if s.length() > 0.0]
    for k, seg in enumerate(segments):
        found = _segment_minimum(seg, region)
        if found is not None and found[0] < best[0]:
            best = (*found, seg.label)
        if k:
            p, n0 = segments[k - 1].evaluate(np.array([1.0]))
            _, n1 = seg.evaluate(np.array([0.0]))
            turn = abs(float(np.arctan2(cross2(n0[0], n1[0]), n0[0] @ n1[0])))
            if turn > KINK_ANGLE and _in_region(p, region)[0]:
                best = (0.0, p[0], p[0], f"{segments[k - 1].label}/{seg.label} corner")
    return RootCurvature(part, profile.name, best[0], best[1], best[2], best[3], region, key)


def root_curvatures(ps: ProfileSet) -> dict[str, RootCurvature]:
    """The root curvature of the flexspline, the rigid spline (the profile its solid uses) and the cutter."""
    d = ps.design
    fitted = d.rigid.profile == "fitted"
    rigid = ps.rigid_fitted if fitted else ps.rigid_theoretical
    return {
        "flexspline": root_curvature(ps.flexspline, (d.flexspline_root_radius, d.flexspline_pitch_radius + d.shift),
                                     "flexspline", "hob.tip_edge_radius" if d.flexspline.profile == "hob"
                                     else "flexspline_ctc.root_edge_radius"),
        "rigid": root_curvature(rigid, (d.rigid_pitch_radius, d.rigid_root_radius), "rigid",
                                "cutter.tip_edge_radius" if fitted else "rigid.root_edge_radius"),
        "cutter": root_curvature(ps.cutter,
                                 (d.rigid_tip_radius - d.cutter.clearance * d.module - d.cutter_center_distance,
                                  d.cutter_pitch_radius), "cutter", "cutter.root_edge_radius"),
    }


def tip_curvatures(ps: ProfileSet) -> dict[str, RootCurvature]:
    """The smallest radius of curvature of each part's *tip* region (pitch circle to tip circle), where the tip
    edge roundings are (``flexspline.tip_edge_radius``, ``rigid.tip_edge_radius``, ``cutter.tip_edge_radius``):
    0 where an edge is left sharp. Reported, not checked (a sharp tip edge is a choice, rated as an edge
    contact)."""
    d = ps.design
    rigid = ps.rigid_fitted if d.rigid.profile == "fitted" else ps.rigid_theoretical
    return {
        "flexspline": root_curvature(ps.flexspline, (d.flexspline_pitch_radius + d.shift, d.flexspline_tip_radius),
                                     "flexspline", "flexspline.tip_edge_radius"),
        "rigid": root_curvature(rigid, (d.rigid_tip_radius, d.rigid_pitch_radius), "rigid", "rigid.tip_edge_radius"),
        "cutter": root_curvature(ps.cutter, (d.cutter_pitch_radius, d.rigid_root_radius - d.cutter_center_distance),
                                 "cutter", "cutter.tip_edge_radius"),
    }


def check_root_curvature(ps: ProfileSet, found: dict[str, RootCurvature] | None = None) -> None:
    """Raise a DesignError naming the rounding key of every part whose root is sharper than the minimum."""
    found = root_curvatures(ps) if found is None else found
    m = ps.design.module
    limit = MIN_ROOT_CURVATURE_RADIUS_MODULES * m
    bad = [rc for rc in found.values() if rc.radius < limit]
    if bad:
        what = "; ".join(f"{rc.part} root {rc.radius * 1000:.2f} um at r = {np.hypot(*rc.point):.4f} mm ({rc.label})"
                         for rc in bad)
        raise DesignError(tuple(rc.key for rc in bad),
                          f"sharp root: smallest radius of curvature {what}, below the minimum "
                          f"{MIN_ROOT_CURVATURE_RADIUS_MODULES} m = {limit * 1000:.1f} um; round the tool edge that "
                          "traces it (a stress concentration)")
