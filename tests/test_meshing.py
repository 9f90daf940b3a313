"""2D meshing analysis: self-consistency, pulled-apart and overlapping assemblies, the backlash definition."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest
import shapely

from gearcad.design import DriveDesign, DriveInputs
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.curves import rotate
from gearcad.geometry.envelope import ToothMotion, kinematic_rigid_profile
from gearcad.geometry.kinematics import Deformation, deformation_for_design, tooth_poses
from gearcad.geometry.meshing import CupSections, MeshingModel, analyse_meshing, meshing_report, summarise

TOL, ITOL = 1e-3, 5e-5  # mm: contact, interference (m = 0.5)


@pytest.fixture(scope="module")
def drive():
    d = DriveDesign(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102))
    ps = compute_profiles(d)
    dm = deformation_for_design(d, "cosine")
    kin, _ = kinematic_rigid_profile(ps.flexspline_generating_half, ToothMotion(dm, d.z_f, d.z_c), d.rigid_tip_radius)
    return d, ps, dm, kin


def _omegas(d, n=24):
    return np.arange(n) * (2 * np.pi / d.z_c) / n


def _model(d, ps, dm, rigid, z_f=None):
    return MeshingModel(ps.flexspline, rigid, dm, z_f or d.z_f, d.z_c, d.rigid_pitch_radius)


def test_against_its_own_envelope_is_in_contact_without_interference(drive):
    d, ps, dm, kin = drive
    res = analyse_meshing(_model(d, ps, dm, kin), _omegas(d), TOL, ITOL)
    s = summarise(res, d.z_f)
    assert s["max_interference_mm2"] == 0.0
    assert -ITOL < s["min_backlash_mm"] < 1e-4  # touches, within the measurement's resolution
    assert s["teeth_in_contact"] >= 2  # at least one tooth at each major axis
    # contact only near the major axes
    ang = np.degrees(np.abs(res.from_major_axis[res.in_contact]))
    assert ang.max() < 20.0


@dataclass(frozen=True)
class _PulledIn(Deformation):
    """The same deformation with the whole rim pulled in radially by ``depth``."""

    base: Deformation
    depth: float
    name: str = "pulled-in"

    @property
    def r_m(self):
        return self.base.r_m

    def state(self, phi):
        st = self.base.state(phi)
        return replace(st, rho=st.rho - self.depth)


def test_pulled_apart_reports_no_contact(drive):
    d, ps, dm, _ = drive
    # 0.2 mm in: the tips still reach 0.4 mm past the rigid tip circle, but the flanks stand off
    res = analyse_meshing(_model(d, ps, _PulledIn(dm, 0.2), ps.rigid_fitted), _omegas(d), TOL, ITOL)
    s = summarise(res, d.z_f)
    assert np.isfinite(res.backlash).sum() > 20 * len(res.omega)  # many teeth in reach ...
    assert s["teeth_in_contact_max"] == 0 and s["max_interference_mm2"] == 0.0  # ... none touching
    assert s["min_backlash_mm"] > 10 * TOL
    assert not s["conjugate_zones_deg"]
    # shrinking the deformation instead is no pull-apart: the round parts clash away from the major axis
    clash = summarise(analyse_meshing(_model(d, ps, dm.scaled(0.3), ps.rigid_fitted), _omegas(d, 4), TOL, ITOL), d.z_f)
    assert clash["max_interference_mm2"] > 1e-3


def test_too_large_deformation_is_flagged_with_the_amount(drive):
    """w0 x 1.6: the flexspline tip runs 0.6 w0 - clearance into the rigid root at the major axis."""
    d, ps, dm, _ = drive
    big = dm.scaled(1.6)
    m = _model(d, ps, big, ps.rigid_fitted)
    res = analyse_meshing(m, _omegas(d), TOL, ITOL)
    s = summarise(res, d.z_f)
    expected_tip = d.rigid.clearance * d.module - 0.6 * d.w0
    assert s["min_tip_clearance_mm"] == pytest.approx(expected_tip, abs=2e-3)
    assert s["interfering_teeth_max"] >= 2
    # the area agrees with a dense, independent polygon overlap of the worst tooth
    w = s["worst_interference"]
    a = int(np.argmin(np.abs(np.degrees(res.omega) - w["wave_generator_deg"])))
    phi = res.phase[a, w["tooth"]]
    P = tooth_poses(big, np.array([phi]), np.array([res.omega[a]]), 0.0)
    tooth = ps.flexspline.sample(6000).points
    poly = np.vstack([tooth, tooth[-1:] * 0.97, tooth[:1] * 0.97])
    placed = P.apply(poly)[0]
    axis = P.apply(np.array([[0.0, big.r_m]]))[0, 0]
    k = np.round(np.arctan2(-axis[0], axis[1]) / (2 * np.pi / d.z_c))
    placed = rotate(placed, -k * 2 * np.pi / d.z_c)
    ring = ps.rigid_fitted.sample(6000).points
    chain = np.vstack([rotate(ring, j * 2 * np.pi / d.z_c) for j in (1, 0, -1)])
    outer = chain[[-1, 0]] * 1.05
    dense = shapely.Polygon(placed).intersection(shapely.Polygon(np.vstack([chain, outer]))).area
    assert w["area_mm2"] == pytest.approx(dense, rel=0.02)
    # order of magnitude: the tooth pushed 0.6 w0 deeper sweeps that depth times the space's opening width
    opening = 2 * d.rigid_tip_radius * m.rigid_theta[0]
    assert 0.5 < w["area_mm2"] / (0.6 * d.w0 * opening) < 2


def test_wrong_tooth_count_is_flagged(drive):
    """A 98-tooth flexspline in the 102-tooth ring with the wave generator of a two-tooth difference."""
    d, ps, dm, _ = drive
    res = analyse_meshing(_model(d, ps, dm, ps.rigid_fitted, z_f=d.z_f - 2), _omegas(d, 6), TOL, ITOL)
    s = summarise(res, d.z_f - 2)
    assert s["max_interference_mm2"] > 1e-3
    assert s["min_backlash_mm"] < -0.05


def test_backlash_is_the_rotation_to_contact(drive):
    """Independent check of the definition: turning the posed tooth polygon by backlash / r_c closes the gap."""
    d, ps, dm, _ = drive
    m = _model(d, ps, dm, ps.rigid_fitted)
    res = analyse_meshing(m, np.array([0.0]), TOL, ITOL)
    b = res.backlash_left[0]
    j = int(np.nanargmin(np.where((b > 0.005) & (b < 0.05), b, np.nan)))
    P = tooth_poses(dm, res.phase[0, j:j + 1], np.zeros(1), 0.0)
    tooth = ps.flexspline.sample(8000).points
    poly = P.apply(np.vstack([tooth, tooth[-1:] * 0.97, tooth[:1] * 0.97]))[0]
    axis = P.apply(np.array([[0.0, dm.r_m]]))[0, 0]
    k = np.round(np.arctan2(-axis[0], axis[1]) / (2 * np.pi / d.z_c))
    poly = rotate(poly, -k * 2 * np.pi / d.z_c)
    rigid = m.rigid_material()
    turn = b[j] / d.rigid_pitch_radius  # counter-clockwise closes the left flank
    assert shapely.Polygon(rotate(poly, 0.97 * turn)).intersection(rigid).area == 0.0
    assert shapely.Polygon(rotate(poly, 1.03 * turn)).intersection(rigid).area > 0.0


def test_mirror_symmetry_of_the_teeth(drive):
    d, ps, dm, _ = drive
    res = analyse_meshing(_model(d, ps, dm, ps.rigid_fitted), np.array([0.0]), TOL, ITOL)
    j = np.arange(1, d.z_f)
    left, right = res.backlash_left[0, j], res.backlash_right[0, d.z_f - j]
    ok = np.isfinite(left)
    assert ok.sum() > 20
    assert left[ok] == pytest.approx(right[ok], abs=1e-9)


def test_report_sections_and_coning(drive):
    d, ps, dm, _ = drive
    cup = CupSections.default(2 * d.flexspline_pitch_radius)
    rep, sweeps = meshing_report(_model(d, ps, dm, ps.rigid_fitted), cup, angles=12)
    assert {"model", "max_interference_mm2", "min_backlash_mm", "teeth_in_contact", "contact_fraction", "sections"} <= set(rep)
    names = [s["name"] for s in rep["sections"]]
    assert names == ["rear", "middle", "front"]
    scales = [s["deformation_scale"] for s in rep["sections"]]
    assert scales[0] < scales[1] < scales[2] == 1.0
    tip = [s["min_tip_clearance_mm"] for s in rep["sections"]]
    assert tip[0] > tip[1] > tip[2]  # the front runs deepest
    assert tip[0] - tip[2] == pytest.approx((1 - scales[0]) * d.w0, rel=1e-3)
    # (backlash is not monotonic along the face: with the neutral line at mid-rim the rear section,
    # less deformed, meets the rigid flank far from the major axis; see the meshing report)
    curve = rep["backlash_curve"]
    assert len(curve["angle_from_major_axis_deg"]) == len(curve["left_mm"]) > 10
    assert 0 <= rep["contact_fraction"] <= 1
