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
from gearcad.geometry.meshing import CupSections, MeshingModel, analyse_meshing, analyse_sections, summarise
from gearcad.report.meshing_section import meshing_report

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
    assert s.max_interference == 0.0
    assert -ITOL < s.min_backlash < 1e-4  # touches, within the measurement's resolution
    assert s.teeth_in_contact >= 2  # at least one tooth at each major axis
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
    assert s.teeth_in_contact_max == 0 and s.max_interference == 0.0  # ... none touching
    assert s.min_backlash > 10 * TOL
    assert not s.conjugate_zones
    # shrinking the deformation instead is no pull-apart: the round parts clash away from the major axis
    clash = summarise(analyse_meshing(_model(d, ps, dm.scaled(0.3), ps.rigid_fitted), _omegas(d, 4), TOL, ITOL), d.z_f)
    assert clash.max_interference > 1e-3


def test_too_large_deformation_is_flagged_with_the_amount(drive):
    """w0 x 1.6: the flexspline tip runs 0.6 w0 - clearance into the rigid root at the major axis."""
    d, ps, dm, _ = drive
    big = dm.scaled(1.6)
    m = _model(d, ps, big, ps.rigid_fitted)
    res = analyse_meshing(m, _omegas(d), TOL, ITOL)
    s = summarise(res, d.z_f)
    expected_tip = d.rigid.clearance * d.module - 0.6 * d.w0
    assert s.min_tip_clearance == pytest.approx(expected_tip, abs=2e-3)
    assert s.interfering_teeth_max >= 2
    # the area agrees with a dense, independent polygon overlap of the worst tooth
    w = s.worst_interference
    a = int(np.argmin(np.abs(res.omega - w.at.omega)))
    phi = res.phase[a, w.at.tooth]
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
    assert w.area == pytest.approx(dense, rel=0.02)
    # order of magnitude: the tooth pushed 0.6 w0 deeper sweeps that depth times the space's opening width
    opening = 2 * d.rigid_tip_radius * m.rigid_theta[0]
    assert 0.5 < w.area / (0.6 * d.w0 * opening) < 2


def test_wrong_tooth_count_is_flagged(drive):
    """A 98-tooth flexspline in the 102-tooth ring with the wave generator of a two-tooth difference."""
    d, ps, dm, _ = drive
    res = analyse_meshing(_model(d, ps, dm, ps.rigid_fitted, z_f=d.z_f - 2), _omegas(d, 6), TOL, ITOL)
    s = summarise(res, d.z_f - 2)
    assert s.max_interference > 1e-3
    assert s.min_backlash < -0.05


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
    an = analyse_sections(_model(d, ps, dm, ps.rigid_fitted), cup, 12, 0.002 * d.module, 1e-4 * d.module)
    assert [s.section.name for s in an.sections] == ["rear", "middle", "front"]
    scales = [s.section.scale for s in an.sections]
    assert scales[0] < scales[1] < scales[2] == 1.0
    tip = [s.min_tip_clearance for s in an.sections]
    assert tip[0] > tip[1] > tip[2]  # the front runs deepest
    assert tip[0] - tip[2] == pytest.approx((1 - scales[0]) * d.w0, rel=1e-3)
    # (backlash is not monotonic along the face: with the neutral line at mid-rim the rear section,
    # less deformed, meets the rigid flank far from the major axis; see the meshing report)
    assert an.min_backlash == min(s.min_backlash for s in an.sections)
    per_angle = an.teeth_in_contact_per_angle
    assert per_angle.shape == (12,) and an.teeth_in_contact == per_angle.min()
    assert np.all(per_angle >= max(an.sweeps[s.section.name].in_contact.sum(axis=1).min() for s in an.sections))
    assert 0 <= an.contact_fraction <= 1
    rep = meshing_report(an)
    assert {"model", "max_interference_mm2", "min_backlash_mm", "teeth_in_contact", "contact_fraction",
            "sections"} <= set(rep)
    assert [s["name"] for s in rep["sections"]] == ["rear", "middle", "front"]
    assert rep["teeth_in_contact"] == an.teeth_in_contact
    curve = rep["backlash_curve"]
    assert len(curve["angle_from_major_axis_deg"]) == len(curve["left_mm"]) > 10


def _brute_force_backlash(d, ps, deformation, omega, phase, side, rigid_turn=0.0):
    """Backlash of one flank by brute force: dense samples, the full pose, no coarse pass, no mirroring."""
    tooth = ps.flexspline.sample(6000).points
    r_tooth = np.hypot(*tooth.T)
    flank = tooth[(tooth[:, 0] < 0) & (r_tooth > r_tooth.min() + 1e-9) & (r_tooth < r_tooth.max() - 1e-9)]
    ring = ps.rigid_fitted.sample(20000).points
    r_ring = np.hypot(*ring.T)
    rt, rr = r_ring.min(), r_ring.max()
    keep = (ring[:, 0] < 0) & (r_ring > rt + 1e-9) & (r_ring < rr - 1e-9)
    order = np.argsort(r_ring[keep])
    table_r = r_ring[keep][order]
    table_theta = np.arctan2(-ring[keep][order, 0], ring[keep][order, 1]) + rigid_turn
    P = tooth_poses(deformation, np.array([phase]), np.array([omega]), 0.0)
    axis = P.apply(np.array([[0.0, deformation.r_m]]))[0, 0]
    k = np.round(np.arctan2(-axis[0], axis[1]) / (2 * np.pi / d.z_c))
    X = rotate(P.apply(flank * np.array([side, 1.0]))[0], -k * 2 * np.pi / d.z_c)
    r = np.hypot(*X.T)
    th = side * np.arctan2(-X[:, 0], X[:, 1])
    inside = (r >= rt) & (r <= rr)
    if not inside.any():
        return np.nan
    return float(np.min(np.interp(r[inside], table_r, table_theta) - th[inside]) * d.rigid_pitch_radius)


def test_fast_backlash_agrees_with_brute_force(drive):
    """Independent check of the fast evaluation (coarse pass, refined dips, mirrored right flanks) on two angles:
    every tooth near contact, both flanks, against dense samples and the full pose; a rigid spline turned by
    2e-4 rad (0.5 % of a pitch) is the control the comparison must catch."""
    d, ps, dm, _ = drive
    omegas = np.array([0.0, 0.37 * 2 * np.pi / d.z_c])
    res = analyse_meshing(_model(d, ps, dm, ps.rigid_fitted), omegas, TOL, ITOL)
    worst, worst_control, checked = 0.0, np.inf, 0
    for a in range(len(omegas)):
        for t in np.nonzero(np.fmin(res.backlash_left[a], res.backlash_right[a]) < 0.02)[0]:
            for side, fast in ((1.0, res.backlash_left[a, t]), (-1.0, res.backlash_right[a, t])):
                brute = _brute_force_backlash(d, ps, dm, omegas[a], res.phase[a, t], side)
                control = _brute_force_backlash(d, ps, dm, omegas[a], res.phase[a, t], side, rigid_turn=2e-4)
                worst = max(worst, abs(fast - brute))
                worst_control = min(worst_control, abs(fast - control))
                checked += 1
    assert checked >= 20
    assert worst < 2e-5  # mm: the sampling of 165 flank and 644 rigid points
    assert worst_control > 5e-3  # the turned ring is 2e-4 rad * r_c = 0.0051 mm off


def test_mirrored_right_flanks_equal_direct_ones(drive, monkeypatch):
    """The right flank at phase phi is taken from the left flank at -phi; measured directly it is the same."""
    from gearcad.geometry import meshing

    d, ps, dm, _ = drive
    model = _model(d, ps, dm, ps.rigid_fitted)
    mirrored = analyse_meshing(model, _omegas(d, 6), TOL, ITOL)
    monkeypatch.setattr(meshing, "_mirror_rows", lambda phase, model: np.full(len(phase), -1))
    direct = analyse_meshing(model, _omegas(d, 6), TOL, ITOL)
    assert np.array_equal(np.isnan(mirrored.backlash_right), np.isnan(direct.backlash_right))
    assert np.nanmax(np.abs(mirrored.backlash_right - direct.backlash_right)) < 1e-9
    assert (mirrored.contact_label == direct.contact_label).all()


def test_placements_in_the_same_pose_are_measured_once(drive, monkeypatch):
    """A two-wave drive places teeth half a turn apart in identical poses: measuring each pose once gives the
    figures of measuring every placement. Controls: merging by a coarse pose key (0.05) is caught by the same
    comparison, and a pitch error (no two teeth in the same pose) leaves every placement distinct."""
    from gearcad.geometry import meshing

    d, ps, dm, _ = drive
    model = _model(d, ps, dm, ps.rigid_fitted)
    seen: list[tuple[int, int]] = []
    distinct = meshing._distinct_placements

    def counting(frames, phase):
        reps, of = distinct(frames, phase)
        seen.append((len(phase), len(reps)))
        return reps, of

    def every(frames, phase):
        return np.arange(len(phase)), np.arange(len(phase))

    def compare(a, b):
        worst = 0.0
        for name in ("backlash_left", "backlash_right", "tip_clearance", "root_clearance", "area"):
            x, y = getattr(a, name), getattr(b, name)
            if not np.array_equal(np.isnan(x), np.isnan(y)):
                return np.inf, -1  # in mesh in one, out of mesh in the other
            worst = max(worst, float(np.nanmax(np.abs(x - y))))
        return worst, int((a.contact_label != b.contact_label).sum())

    monkeypatch.setattr(meshing, "_distinct_placements", counting)
    once = analyse_meshing(model, _omegas(d, 12), TOL, ITOL)
    assert seen[-1][1] * 2 == seen[-1][0]  # half the placements: z_f = 100 teeth in two waves
    monkeypatch.setattr(meshing, "_distinct_placements", every)
    each = analyse_meshing(model, _omegas(d, 12), TOL, ITOL)
    worst, labels = compare(once, each)
    assert worst < 1e-9 and labels == 0
    monkeypatch.setattr(meshing, "_distinct_placements", distinct)
    monkeypatch.setattr(meshing, "_SAME_POSE", 0.05)  # control: distinct poses merged
    coarse, _ = compare(analyse_meshing(model, _omegas(d, 12), TOL, ITOL), each)
    assert coarse > 1e-4
    monkeypatch.setattr(meshing, "_SAME_POSE", 1e-10)
    monkeypatch.setattr(meshing, "_distinct_placements", counting)
    pitch = np.random.default_rng(1).normal(0.0, 1e-5, d.z_f)
    analyse_meshing(replace(model, pitch_error=pitch), _omegas(d, 12), TOL, ITOL)
    assert seen[-1][1] == seen[-1][0]


def test_backlash_bound_is_an_upper_bound_at_the_tightest_angles(drive):
    """min_backlash_bound measures only the angles where another analysis found each section's smallest backlash:
    for the same drive it is that smallest backlash exactly; for the drive with another flank allowance it is at
    least the whole analysis' smallest (and, for a small change, the same to well under a nanometre)."""
    from gearcad.geometry.meshing import analyse_drive, drive_meshing_model, min_backlash_bound

    d, ps, _, _ = drive
    design = ps.design
    full = analyse_drive(design, ps.flexspline, ps.rigid_fitted)
    assert min_backlash_bound(drive_meshing_model(design, ps.flexspline, ps.rigid_fitted), full) == pytest.approx(
        full.min_backlash, abs=1e-12)
    for change in (-1e-5, 1e-5, 0.02):
        other = compute_profiles(replace(design, rigid=replace(design.rigid,
                                                               flank_allowance=design.rigid.flank_allowance + change)))
        whole = analyse_drive(other.design, other.flexspline, other.rigid_fitted).min_backlash
        bound = min_backlash_bound(drive_meshing_model(other.design, other.flexspline, other.rigid_fitted), full)
        assert bound >= whole - 1e-12
        if abs(change) < 1e-4:
            assert bound - whole < 1e-6


def test_backlash_estimate_finds_the_analysis_smallest(drive):
    """min_backlash_estimate (every sixth angle, then every angle around the two tightest) gives the whole analysis'
    smallest backlash at three allowances, and so does every ninth angle with its candidates, although the tightest
    placement (angle 60 of 180, its mirror image 120) is on none of those angles; control: every ninth angle
    without candidates misses it by 0.020 um, which the same comparison catches (with the rounded tip edges; with
    sharp ones it was angle 54, and every fifth angle missed it by 0.14 um)."""
    from gearcad.geometry.meshing import analyse_drive, min_backlash_estimate

    _, ps, _, _ = drive
    design = ps.design
    for allowance in (0.0, design.rigid.flank_allowance, 0.03):
        other = compute_profiles(replace(design, rigid=replace(design.rigid, flank_allowance=allowance)))
        args = (other.design, other.flexspline, other.rigid_fitted)
        whole = analyse_drive(*args).min_backlash
        assert min_backlash_estimate(*args) == pytest.approx(whole, abs=1e-12)
        assert min_backlash_estimate(*args, coarse=9) == pytest.approx(whole, abs=1e-12)
        coarse = min_backlash_estimate(*args, coarse=9, candidates=0)
        assert coarse > whole + 1e-5
