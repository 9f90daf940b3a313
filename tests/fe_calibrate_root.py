"""Calibration of the rim's root stress concentration (gearcad.rating.root.rim_root_factor) against the FE oracle.

``python -m tests.fe_calibrate_root`` (from the repository root) computes the finite-element factor of the toothed
rim (tests/fe_models.toothed_sector_kt, plane stress, the generated outline) for every geometry below, fits the
model's four constants on CALIBRATION only (least squares on log K) and prints, for every geometry, the FE
factor, the model with the fitted and with the shipped constants (ROOT_FACTOR_FIT) and Peterson's one-sided
notch, with the errors. VALIDATION geometries are never seen by the fit; tests/test_rating_fe.py checks some of
them against the FE with the shipped constants. About 40 s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from gearcad.config import load_config, template_path
from gearcad.design import DriveDesign
from gearcad.geometry.chain import conjugate_pair
from gearcad.rating.root import ROOT_FACTOR_FIT, RootFactor, rim_root_factor, root_geometry, tooth_height_over_pitch
from tests.fe_models import toothed_sector_kt

E, NU = 205000.0, 0.29


def _vary(**sections: dict) -> Callable[[], DriveDesign]:
    def make() -> DriveDesign:
        base = DriveDesign()
        return replace(base, **{name: replace(getattr(base, name), **values) for name, values in sections.items()})

    return make


def _template(name: str) -> Callable[[], DriveDesign]:
    return lambda: load_config(template_path(name))[0]


_PA30 = {"hob": {"pressure_angle": 30.0, "addendum": 0.75, "dedendum": 0.8}, "rigid": {"addendum": 0.6}}
_PA25 = {"hob": {"pressure_angle": 25.0, "addendum": 0.8, "dedendum": 0.85}}
_M1 = {"module": 1.0, "flexspline_teeth": 100, "rigid_teeth": 102}

CALIBRATION: dict[str, Callable[[], DriveDesign]] = {
    "default": _vary(),
    "tip edge 0.15 m": _vary(hob={"tip_edge_radius": 0.15}),
    "tip edge 0.5 m": _vary(hob={"tip_edge_radius": 0.5}),
    "rim 1.2 mm": _vary(flexspline={"rim_thickness": 1.2}),
    "50/52 m 1, rim 0.5": _vary(drive={"module": 1.0, "flexspline_teeth": 50, "rigid_teeth": 52}),
    "hob addendum 0.8": _vary(hob={"addendum": 0.8}, flexspline={"addendum": 0.7}),
    "30 deg": _vary(hob=_PA30["hob"], rigid=_PA30["rigid"], flexspline={"addendum": 0.65}),
    "15 deg": _vary(hob={"pressure_angle": 15.0}),
}
VALIDATION: dict[str, Callable[[], DriveDesign]] = {
    "rim 0.6 mm": _vary(flexspline={"rim_thickness": 0.6}),
    "rim 1.6 mm": _vary(flexspline={"rim_thickness": 1.6}),
    "100/102 m 1": _vary(drive=_M1),
    "200/202 m 0.4": _vary(drive={"module": 0.4, "flexspline_teeth": 200, "rigid_teeth": 202}),
    "flexspline addendum 0.6": _vary(flexspline={"addendum": 0.6}),
    "25 deg": _vary(hob=_PA25["hob"], flexspline={"addendum": 0.65}),
    "25 deg, 100/102 m 1": _vary(drive=_M1, hob=_PA25["hob"], flexspline={"addendum": 0.65}),
    "30 deg, rim 0.6": _vary(hob=_PA30["hob"], rigid=_PA30["rigid"],
                             flexspline={"addendum": 0.65, "rim_thickness": 0.6}),
    "30 deg, tip edge 0.42 m": _vary(hob={**_PA30["hob"], "tip_edge_radius": 0.42}, rigid=_PA30["rigid"],
                                     flexspline={"addendum": 0.65}),
    "template fifty": _template("fifty"),
    "template industrial_100": _template("industrial_100"),
    "template printable": _template("printable"),
    "template source_hob": _template("source_hob"),
}


@dataclass(frozen=True)
class RootCase:
    """One geometry: the FE factor, the shipped model, and the model's inputs (for refitting)."""

    name: str
    fe: float
    model: RootFactor
    depth_to_radius: float
    pressure_angle: float
    rim: float
    heights: np.ndarray  # tooth_height_over_pitch


def root_case(name: str, design: DriveDesign) -> RootCase:
    """The FE factor and the shipped model's factor of one design's flexspline rim."""
    tooth = conjugate_pair(design).flexspline
    fd = design.dimensions.flexspline
    pitch = design.flexspline_pitch_radius + design.shift
    g = root_geometry(tooth, pitch)
    alpha = float(design.rack.pressure_angle)
    model = rim_root_factor(tooth, g, fd.rim_thickness, pitch, alpha)
    fe = toothed_sector_kt(tooth, design.z_f, fd.rim_bore_radius, fd.root_radius, E, NU).kt
    return RootCase(name, fe, model, model.root_depth / g.min_fillet_radius, alpha, fd.rim_thickness,
                    tooth_height_over_pitch(tooth, g.root_radius))


def model_kt(constants, case: RootCase) -> float:
    """rim_root_factor's formula with other constants (same inputs)."""
    a, b, c, lam = constants
    notch = 1.0 + a * case.depth_to_radius**b * (1.0 + c * np.tan(case.pressure_angle))
    return float(notch / np.mean((case.rim / (case.rim + lam * np.maximum(case.heights, 0.0))) ** 3))


def fit(cases: list[RootCase]) -> np.ndarray:
    def residuals(x):
        return [np.log(model_kt(x, c) / c.fe) for c in cases]

    return least_squares(residuals, [1.0, 0.4, 0.1, 0.1]).x


def main() -> None:
    cal = [root_case(n, make()) for n, make in CALIBRATION.items()]
    val = [root_case(n, make()) for n, make in VALIDATION.items()]
    x = fit(cal)
    print("fitted a, b, c, lambda:", ", ".join(f"{v:.4f}" for v in x), "  shipped:", ROOT_FACTOR_FIT)
    print(f"{'geometry':28s} set  {'FE':>6s} {'fitted':>7s} {'shipped':>7s} {'error':>7s}")
    for c in cal + val:
        mark = "cal" if c in cal else "val"
        print(f"{c.name:28s} {mark}  {c.fe:6.3f} {model_kt(x, c):7.3f} {c.model.kt:7.3f} {c.model.kt / c.fe - 1:+7.1%}")
    print("max validation error (shipped):", f"{max(abs(c.model.kt / c.fe - 1) for c in val):.1%}")


if __name__ == "__main__":
    main()
