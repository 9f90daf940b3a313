"""The flexspline tooth root: its geometry, measured on the generated profile, and its stress concentration.

Geometry (:func:`root_geometry`) is measured on the actual flexspline tooth
(:class:`~gearcad.geometry.curves.Profile`, whatever generated it): the root
and tip circles, the smallest radius of curvature of the root region (the
fillet the hob's rounded tip cuts, :mod:`gearcad.geometry.roots`), and the
ISO 6336-3 critical section where the fillet's tangent makes 30 degrees with
the tooth axis (chord ``s_F`` and height).

Two factors:

* **Rim bending** (the wave generator's deformation), :func:`rim_root_factor`: the
  peak root stress over the plain rim's bending stress at the root circle under the
  same imposed curvature (what multiplies the thin-ring stress). A calibrated
  model, the product of

  - a notch factor ``K_n = 1 + a (h_f/r)^b (1 + c tan(alpha))``: ``h_f`` the root's
    depth below the (shifted) pitch circle, ``r`` the smallest radius of curvature of
    the root region, ``alpha`` the hob's pressure angle (the form of Neuber's shallow
    notch, ``K = 1 + 2 (h/r)^(1/2)`` in tension, with the exponent and the flank's
    effect fitted), and
  - a stiffening factor ``K_s = 1 / mean((t / (t + lambda y))^3)`` over one pitch:
    the rim of thickness ``t`` bent to an imposed curvature, the tooth outline at
    height ``y(s)`` above the root circle adding ``lambda y`` to the beam's depth
    (curvature concentrates where the section is thinnest, in the tooth space;
    ``lambda`` is the teeth's participation in the rim's bending).

  ``a, b, c, lambda`` are fitted (least squares on ``log K``) to the finite-element
  factor of the toothed rim (``tests/fe_models.py``, scikit-fem P2, the generated
  outline) on eight geometries and checked on thirteen others that the fit did not
  see, all within 6 % (``tests/fe_calibrate_root.py`` re-runs both;
  ``tests/test_rating_fe.py`` holds the check). Peterson's one-sided notch
  (Pilkey & Pilkey) missed the FE by -58 % to +2 % on the same set: the teeth's
  share of the rim's bending is not a notch in a solid beam.
* **Fatigue** (:func:`notch_sensitivity`): a notch this small hurts fatigue strength less than its
  elastic factor says: ``K_f = 1 + q (K_t - 1)`` (Shigley's Mechanical Engineering Design,
  10th ed., eq. 6-32) with Neuber's ``q = 1 / (1 + sqrt(a / r))`` and Kuhn-Hardrath's
  characteristic length for steels in bending, ``sqrt(a) = 0.246 - 3.08e-3 S + 1.51e-5 S^2 -
  2.67e-8 S^3`` (sqrt(in), ``S`` the ultimate strength in kpsi, 50 to 250 kpsi; eq. 6-35a). For
  other materials (polymers, or metals outside that range) ``q = 1``: the elastic factor, on the
  safe side. Yield is rated with ``K_t``.
* **Tooth bending** (the tooth load): Dolan & Broghamer (1942), as given in
  Shigley's Mechanical Engineering Design and AGMA 908: ``K_f = H + (s_F/r)^L
  (s_F/l)^M`` with ``H = 0.34 - 0.458366 phi``, ``L = 0.316 - 0.458366 phi``,
  ``M = 0.290 + 0.458366 phi`` (``phi`` the pressure angle in rad, ``l`` the load
  height above the critical section, ``r`` the fillet radius).

Units: mm, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearcad.geometry.curves import Profile, curvature
from gearcad.geometry.roots import root_curvature

__all__ = ["ROOT_FACTOR_FIT", "ROOT_FACTOR_RANGE", "RootFactor", "RootGeometry", "dolan_broghamer",
           "notch_sensitivity", "rim_root_factor", "root_geometry", "sample_curvature", "tooth_height_over_pitch"]


def sample_curvature(segment, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points, outward normals and exact signed curvature (1/mm; convex > 0) at ``samples`` parameters of a segment."""
    u = np.linspace(0.0, 1.0, samples)
    p, n = segment.evaluate(u)
    return p, n, curvature(segment, u)


@dataclass(frozen=True)
class RootGeometry:
    """Measured flexspline root (mm, rad).

    Attributes:
        root_radius, tip_radius: smallest and largest radius of the tooth outline.
        tooth_height: ``tip_radius - root_radius``.
        min_fillet_radius: smallest radius of curvature of the root region (below the pitch circle).
        min_fillet_radius_at: radius (from the gear centre) where it occurs.
        critical_chord: ISO 30-degree tangent chord ``s_F``.
        critical_height: radius of the 30-degree tangent point.
        critical_fillet_radius: fillet radius of curvature at that point.
    """

    root_radius: float
    tip_radius: float
    tooth_height: float
    min_fillet_radius: float
    min_fillet_radius_at: float
    critical_chord: float
    critical_height: float
    critical_fillet_radius: float

    def report(self) -> dict[str, float]:
        return {"root_radius_mm": self.root_radius, "tip_radius_mm": self.tip_radius,
                "tooth_height_mm": self.tooth_height, "min_fillet_radius_mm": self.min_fillet_radius,
                "min_fillet_radius_at_radius_mm": self.min_fillet_radius_at,
                "critical_section_chord_mm": self.critical_chord,
                "critical_section_radius_mm": self.critical_height,
                "critical_section_fillet_radius_mm": self.critical_fillet_radius}


def root_geometry(tooth: Profile, pitch_radius: float, samples: int = 801) -> RootGeometry:
    """Measure the root of a whole flexspline tooth (gear frame, tooth on +y; left half first).

    Args:
        tooth: the whole tooth outline.
        pitch_radius: the (shifted) pitch radius; the root region is the outline below it
            (:func:`gearcad.geometry.roots.root_curvature`, exact curvature, 0 at a corner).
        samples: samples per segment for the critical section.
    """
    half = [seg for seg in tooth.segments[: len(tooth.segments) // 2] if seg.length() > 0.0]
    pts, nrm, kap = [], [], []
    for seg in half:
        p, n, k = sample_curvature(seg, samples)
        pts.append(p)
        nrm.append(n)
        kap.append(k)
    p, n, k = np.vstack(pts), np.vstack(nrm), np.concatenate(kap)
    r = np.hypot(p[:, 0], p[:, 1])
    r_root, r_tip = float(r.min()), float(r.max())
    h = r_tip - r_root
    fillet = root_curvature(Profile(tooth.name, half), (r_root, pitch_radius))  # the tooth is symmetric
    # 30-degree tangent: the tangent (normal turned by 90 deg) makes 30 deg with the local tooth axis (radius)
    radial = p / r[:, None]
    tangent = np.stack([-n[:, 1], n[:, 0]], axis=1)
    incl = np.degrees(np.arccos(np.clip(np.abs(np.sum(tangent * radial, axis=1)), 0.0, 1.0)))
    # on the concave root fillet (ISO's section is a fillet tangent); where the fillet never turns to 30 degrees,
    # its point nearest to it (its top): a point on the straight flank would have no fillet radius at all
    fillet_zone = (r > r_root + 1e-9) & (r < r_root + 0.8 * h) & (k < 0.0)
    if not fillet_zone.any():
        fillet_zone = (r > r_root + 1e-9) & (r < r_root + 0.8 * h)
    j = np.nonzero(fillet_zone)[0][np.argmin(np.abs(incl[fillet_zone] - 30.0))]
    chord = float(2.0 * abs(p[j, 0]))
    rho_crit = float(-1.0 / k[j]) if k[j] < 0 else float("inf")
    return RootGeometry(r_root, r_tip, h, float(fillet.radius), float(np.hypot(*fillet.point)), chord, float(r[j]),
                        rho_crit)


# fitted by tests/fe_calibrate_root.py (module notes): notch a, b, c; tooth participation lambda
ROOT_FACTOR_FIT = (0.5229, 0.4020, 1.6249, 0.1227)
# the calibrated ranges: h_f / r, t / h_f, pressure angle (rad); outside them the factor is an extrapolation
ROOT_FACTOR_RANGE = {"depth_to_radius": (1.7, 6.0), "rim_to_depth": (0.5, 4.0),
                     "pressure_angle": (np.radians(15.0), np.radians(30.0))}
_CORNER_DEPTH_TO_RADIUS = 20.0  # a corner (r = 0) is evaluated here and flagged: a lower bound


@dataclass(frozen=True)
class RootFactor:
    """The rim's root stress concentration (module notes) and its two parts."""

    kt: float
    notch: float
    stiffening: float
    root_depth: float  # h_f, mm
    in_range: bool

    def report(self) -> dict[str, float | bool]:
        return {"rim_stress_concentration": self.kt, "notch_factor": self.notch, "tooth_stiffening_factor":
                self.stiffening, "root_depth_mm": self.root_depth, "in_calibrated_range": self.in_range}


def tooth_height_over_pitch(tooth: Profile, root_radius: float, samples: int = 1001) -> np.ndarray:
    """Height of the outline above the root circle (mm) at ``samples`` equal polar steps over the tooth's pitch."""
    pts = tooth.sample(samples).points
    polar = np.arctan2(-pts[:, 0], pts[:, 1])
    order = np.argsort(polar)
    grid = np.linspace(polar.min(), polar.max(), samples)
    return np.interp(grid, polar[order], np.hypot(pts[order, 0], pts[order, 1])) - root_radius


def rim_root_factor(tooth: Profile, root: RootGeometry, rim_thickness: float, pitch_radius: float,
                    pressure_angle: float) -> RootFactor:
    """The calibrated root stress concentration of the rim in bending (module notes).

    Args:
        tooth: the whole flexspline tooth; ``root`` its :func:`root_geometry`.
        rim_thickness: root circle to bore (mm).
        pitch_radius: the (shifted) pitch radius (mm): ``h_f = pitch_radius - root_radius``.
        pressure_angle: the hob's (rad).
    """
    a, b, c, lam = ROOT_FACTOR_FIT
    depth = pitch_radius - root.root_radius
    ratio = depth / root.min_fillet_radius if root.min_fillet_radius > 0 else float("inf")
    notch = 1.0 + a * min(ratio, _CORNER_DEPTH_TO_RADIUS) ** b * (1.0 + c * np.tan(pressure_angle))
    y = tooth_height_over_pitch(tooth, root.root_radius)
    stiffening = 1.0 / float(np.mean((rim_thickness / (rim_thickness + lam * np.maximum(y, 0.0))) ** 3))
    rng = ROOT_FACTOR_RANGE
    in_range = bool(rng["depth_to_radius"][0] <= ratio <= rng["depth_to_radius"][1]
                    and rng["rim_to_depth"][0] <= rim_thickness / depth <= rng["rim_to_depth"][1]
                    and rng["pressure_angle"][0] - 1e-9 <= pressure_angle <= rng["pressure_angle"][1] + 1e-9)
    return RootFactor(float(notch * stiffening), float(notch), stiffening, float(depth), in_range)


_KPSI = 6.894757  # MPa per kpsi
_STEEL_MODULUS_MIN = 150000.0  # MPa: steels (and ductile iron, on the safe side) for the Kuhn-Hardrath fit


def notch_sensitivity(ultimate: float, youngs_modulus: float, notch_radius: float) -> float:
    """Neuber's notch sensitivity ``q`` of a notch of radius ``notch_radius`` (mm), see the module notes.

    Args:
        ultimate: the material's ultimate strength (MPa); youngs_modulus (MPa).
    """
    s = ultimate / _KPSI
    if youngs_modulus < _STEEL_MODULUS_MIN or not 50.0 <= s <= 250.0 or notch_radius <= 0.0:
        return 1.0
    sqrt_a = 0.246 - 3.08e-3 * s + 1.51e-5 * s**2 - 2.67e-8 * s**3
    return float(1.0 / (1.0 + sqrt_a / np.sqrt(notch_radius / 25.4)))


def dolan_broghamer(chord: float, fillet_radius: float, load_height, pressure_angle: float):
    """Dolan–Broghamer fillet stress-correction factor ``K_f``.

    Args:
        chord, fillet_radius: critical-section chord and fillet radius (mm).
        load_height: height of the load above the critical section (mm; scalar or array).
        pressure_angle: rad.
    """
    h = 0.34 - 0.458366 * pressure_angle
    ll = 0.316 - 0.458366 * pressure_angle
    m = 0.290 + 0.458366 * pressure_angle
    return h + (chord / fillet_radius) ** ll * (chord / np.maximum(load_height, 1e-9)) ** m
