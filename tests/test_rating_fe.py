"""The rating's rim stresses against the finite-element oracles of tests/fe_models.py (scikit-fem, P2).

* Rim bending (no teeth): gearcad.rating.deformation.rim_stress, plane stress, against the quarter ring with the
  wave generator's displacement imposed at the bore: within 5 % at the peaks, two rim thicknesses.
* Root stress concentration: gearcad.rating.root.rim_root_factor (calibrated on the FE of the CALIBRATION
  geometries of tests/fe_calibrate_root.py) against the FE toothed sector of geometries the calibration did not
  see, within 10 % (measured: within 6 % on all 13 VALIDATION geometries, `python -m tests.fe_calibrate_root`).
  Controls: the same model without the teeth's stiffening of the rim (lambda = 0) misses the thin-rim case by more
  than 10 %, and so does Peterson's one-sided notch (the previous model) on the default rim.
"""

from __future__ import annotations

import numpy as np
import pytest

from gearcad.design import DriveDesign
from gearcad.geometry.chain import conjugate_pair
from gearcad.geometry.kinematics import CosineDeformation, neutral_radius
from gearcad.rating.deformation import rim_stress
from gearcad.rating.root import ROOT_FACTOR_FIT, root_geometry
from tests.fe_calibrate_root import CALIBRATION, VALIDATION, model_kt, root_case
from tests.fe_models import ring_bending

E, NU = 205000.0, 0.29


@pytest.mark.parametrize("rim", [0.8, 1.6])
def test_rim_bending_within_5_percent_of_fe(default_design, rim):
    root = default_design.flexspline_root_radius
    w0 = default_design.w0
    fe = ring_bending(root - rim, root, w0, E, NU, plane="stress")
    rs = rim_stress(CosineDeformation(neutral_radius(root, rim), w0), rim, E, NU,
                    np.linspace(-np.pi, np.pi, 721), plane_strain=False)
    assert np.abs(rs.bore).max() == pytest.approx(fe.peak_bore_mpa, rel=0.05)
    assert np.abs(rs.root).max() == pytest.approx(fe.peak_outer_mpa, rel=0.05)


@pytest.fixture(scope="module")
def validation_cases():
    names = ["rim 0.6 mm", "100/102 m 1", "25 deg", "30 deg, tip edge 0.42 m", "template source_hob"]
    return {n: root_case(n, VALIDATION[n]()) for n in names}


def test_root_factor_within_10_percent_of_fe_on_unseen_geometries(validation_cases):
    assert not set(validation_cases) & set(CALIBRATION)
    for name, case in validation_cases.items():
        assert case.model.in_range, name
        assert case.model.kt == pytest.approx(case.fe, rel=0.10), name


def test_root_factor_controls(validation_cases):
    """The check catches a model without the teeth's share of the rim's bending, and the old Peterson notch."""
    thin = validation_cases["rim 0.6 mm"]
    a, b, c, _ = ROOT_FACTOR_FIT
    no_stiffening = model_kt((a, b, c, 0.0), thin)
    assert abs(no_stiffening / thin.fe - 1.0) > 0.10
    default = root_case("default", CALIBRATION["default"]())
    g = root_geometry(conjugate_pair(DriveDesign()).flexspline, DriveDesign().flexspline_pitch_radius)
    assert peterson_one_sided_notch(DriveDesign().dimensions.flexspline.rim_thickness, g.tooth_height,
                                    g.min_fillet_radius) < 0.9 * default.fe


def peterson_one_sided_notch(rim: float, depth: float, radius: float) -> float:
    """The previous model (Pilkey & Pilkey, thin beam with a notch on one side in bending, curve fit), as a control."""
    coeffs = {"low": ((1.795, 1.481, -0.211), (-3.544, -3.677, 0.578), (5.459, 3.691, -0.565),
                      (-2.678, -1.531, 0.205)),
              "high": ((2.966, 0.502, -0.009), (-6.475, -1.126, 0.019), (8.023, 1.253, -0.020),
                       (-3.572, -0.634, 0.010))}
    x = float(np.clip(depth / radius, 0.5, 20.0))
    cs = [a + b * x + cc * x * x for a, b, cc in coeffs["low" if x <= 2.0 else "high"]]
    q = depth / (rim + depth)
    return cs[0] + cs[1] * q + cs[2] * q**2 + cs[3] * q**3
