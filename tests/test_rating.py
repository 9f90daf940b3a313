"""The strength rating (gearcad.rating): materials, deformation stresses, load sharing, Hertz, fatigue, rated torque.

Oracles: closed forms (thin ring, two-cylinder Hertz in Shigley's half-width form, a two-pair load split),
the meshing analysis' own backlash (recomputed by the contact locator), exact arcs of a CTC-given tooth;
controls: a thicker rim, an over-deformed drive, a printing material.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from gearcad.config import design_from_dict, load_config, template_path
from gearcad.design import CutterInputs, DriveDesign, DriveInputs, FlexsplineInputs, LoadInputs, RigidInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import compute_profiles, conjugate_pair
from gearcad.geometry.curves import ArcSegment, Profile
from gearcad.geometry.kinematics import CosineDeformation, EllipticalDeformation
from gearcad.geometry.meshing import analyse_drive
from gearcad.rating.contact import flank_table, hertz_line_contact
from gearcad.rating.deformation import rim_stress
from gearcad.rating.drive import rating_setup
from gearcad.rating.load_sharing import pair_stiffness, share_load, supported_by_wave_generator
from gearcad.rating.materials import builtin_materials, equivalent_modulus
from gearcad.rating.rate import DriveRating
from gearcad.rating.root import dolan_broghamer, notch_sensitivity, rim_root_factor, root_geometry
from gearcad.report.rating_section import governing_contact, rate

ANGLES = 24  # wave-generator angles of the test sweeps (the build uses the design's 180)


def _rated(design: DriveDesign, torque: float | None = None):
    ps = compute_profiles(replace(design, meshing=replace(design.meshing, angles=ANGLES)))
    return rate(ps.design, ps.flexspline, ps.meshing, design.load.torque if torque is None else torque)


@pytest.fixture(scope="module")
def thin_rim() -> DriveDesign:
    """The default drive with a 0.5 mm rim: the sharp root trace of the default hob still leaves steel a margin.

    The flank allowance is fixed at 0.01 m (what ``auto`` finds at 180 angles; at these tests' 24 angles it finds
    0.0062 m, which leaves the middle section without load at 50 N·m): every section then carries load.
    """
    return DriveDesign(flexspline=FlexsplineInputs(rim_thickness=0.5), rigid=RigidInputs(flank_allowance=0.01))


@pytest.fixture(scope="module")
def thin_rim_rated(thin_rim):
    return _rated(thin_rim, 5.0)


# --- materials ---------------------------------------------------------------


def test_material_table_is_complete_and_sourced():
    table = builtin_materials()
    for name in ("steel_40crnimoa", "petg", "pa12", "pa6_cf", "pla"):
        assert name in table
    assert {"steel_c45", "ductile_iron_gjs700"} & set(table)
    for m in table.values():
        assert m.source and m.description
        assert 0 < m.endurance < m.ultimate and 0 < m.yield_strength <= m.ultimate
        assert 0 < m.poisson_ratio < 0.5 and m.youngs_modulus > 0 and m.density > 0 and m.contact_allowable > 0


def test_unknown_material_names_key_and_known_ones():
    with pytest.raises(DesignError) as err:
        design_from_dict({"rigid": {"material": "unobtainium"}})
    assert err.value.keys == ("rigid.material",)
    assert "steel_40crnimoa" in str(err.value) and "petg" in str(err.value)


def test_user_material_is_used_and_checked():
    mat = {"youngs_modulus": 3000.0, "poisson_ratio": 0.35, "ultimate": 60.0, "yield_strength": 50.0,
           "endurance": 15.0, "endurance_cycles": 1e7, "contact_allowable": 36.0, "density": 1300.0}
    d = design_from_dict({"materials": {"my_petg": mat}, "flexspline": {"material": "my_petg"}})
    assert d.flexspline_material.youngs_modulus == 3000.0 and d.flexspline_material.name == "my_petg"
    with pytest.raises(DesignError) as err:
        design_from_dict({"materials": {"bad": {k: v for k, v in mat.items() if k != "ultimate"}}})
    assert err.value.keys == ("materials.bad.ultimate",)
    with pytest.raises(DesignError) as err:
        design_from_dict({"materials": {"bad": {**mat, "poisson_ratio": 0.7}}})
    assert err.value.keys == ("materials.bad.poisson_ratio",)


# --- deformation stresses ----------------------------------------------------


def test_rim_bending_matches_thin_ring_closed_form():
    r_m, w0, t, e, nu = 39.15, 0.5, 0.8, 205000.0, 0.29
    phi = np.linspace(-np.pi, np.pi, 721)
    closed = e / (1 - nu**2) * 0.5 * t * 3.0 * w0 / r_m**2
    cos = rim_stress(CosineDeformation(r_m, w0), t, e, nu, phi)
    # linear ring theory; the curved-beam factor 1/(1 + y/r_m) is the only first-order difference
    assert cos.root.max() == pytest.approx(closed / (1 + 0.5 * t / r_m), rel=2e-3)
    assert cos.bore.min() == pytest.approx(-closed / (1 - 0.5 * t / r_m), rel=2e-3)
    assert abs(cos.root[360]) == pytest.approx(cos.root.max(), rel=1e-6)  # peak on the major axis (phi = 0)
    ell = rim_stress(EllipticalDeformation(r_m, w0), t, e, nu, phi)
    assert ell.root.max() == pytest.approx(closed, rel=0.03)  # the true ellipse differs at second order
    assert np.abs(ell.membrane).max() < 1e-6  # exactly inextensible
    plane_stress = rim_stress(CosineDeformation(r_m, w0), t, e, nu, phi, plane_strain=False)
    assert plane_stress.root.max() == pytest.approx(cos.root.max() * (1 - nu**2), rel=1e-12)


def test_control_thicker_rim_bends_proportionally_harder():
    phi = np.linspace(-np.pi, np.pi, 361)
    root = 39.55
    peaks = {}
    for t in (0.6, 1.2):
        r_m = root - t / 2
        peaks[t] = (rim_stress(CosineDeformation(r_m, 0.5), t, 205000.0, 0.29, phi).bore.min(), r_m)
    (s1, r1), (s2, r2) = peaks[0.6], peaks[1.2]
    assert s2 / s1 == pytest.approx(2.0 * (r1 / r2) ** 2 * (1 - 0.3 / r1) / (1 - 0.6 / r2), rel=2e-3)
    assert 1.9 < s2 / s1 < 2.1


# --- root geometry -----------------------------------------------------------


def test_root_geometry_of_a_ctc_given_tooth():
    """A tooth given as CTC arcs: its root rounding is an exact arc (the oracle); unrounded, a corner (radius 0)."""
    rounded = DriveDesign(flexspline=FlexsplineInputs(profile="ctc"))
    g = root_geometry(compute_profiles(rounded).flexspline, rounded.flexspline_pitch_radius)
    assert g.min_fillet_radius == pytest.approx(rounded.flexspline_ctc.root_edge_radius * rounded.module, rel=1e-9)
    assert g.root_radius == pytest.approx(rounded.flexspline_root_radius, abs=1e-9)
    assert g.tooth_height == pytest.approx(rounded.flexspline_tip_radius - rounded.flexspline_root_radius, abs=1e-9)
    assert g.critical_fillet_radius == pytest.approx(rounded.flexspline_ctc.root_radius * rounded.module, rel=1e-6)
    sharp = replace(rounded, flexspline_ctc=replace(rounded.flexspline_ctc, root_edge_radius=0.0))
    g0 = root_geometry(compute_profiles(sharp).flexspline, sharp.flexspline_pitch_radius)
    assert g0.min_fillet_radius == 0.0
    f0 = rim_root_factor(compute_profiles(sharp).flexspline, g0, sharp.dimensions.flexspline.rim_thickness,
                         sharp.flexspline_pitch_radius, sharp.rack.pressure_angle)
    assert not f0.in_range and f0.kt > 3.0


@pytest.mark.parametrize("template", ["default", "fifty", "printable", "source_hob", "industrial_100"])
def test_critical_section_on_the_concave_fillet(template):
    """The ISO 30-degree section sits on the concave root fillet, with a finite fillet radius for Dolan–Broghamer
    (control: searched over the whole flank it fell on the straight flank near the tip of fifty's tooth,
    radius inf, K_f = H = 0.18 and no tooth-load root stress)."""
    d = load_config(template_path(template))[0]
    g = root_geometry(conjugate_pair(d).flexspline, d.flexspline_pitch_radius + d.shift)
    assert math.isfinite(g.critical_fillet_radius) and g.critical_fillet_radius > g.min_fillet_radius
    assert g.root_radius < g.critical_height < d.flexspline_pitch_radius + d.shift
    assert dolan_broghamer(g.critical_chord, g.critical_fillet_radius, 0.3 * d.module, d.rack.pressure_angle) > 1.0


def test_root_factor_follows_the_fillet(default_design):
    """The calibrated factor from the measured root: the rounded hob (default) against a sharper rounding."""
    sharp = replace(default_design, hob=replace(default_design.hob, tip_edge_radius=0.15))
    factors = []
    for d in (default_design, sharp):
        g = root_geometry(compute_profiles(d).flexspline, d.flexspline_pitch_radius)
        assert g.min_fillet_radius == pytest.approx(d.hob.tip_edge_radius * d.module, rel=0.05)
        f = rim_root_factor(compute_profiles(d).flexspline, g, d.dimensions.flexspline.rim_thickness,
                            d.flexspline_pitch_radius, d.rack.pressure_angle)
        factors.append(f)
    rounded, sharper = factors
    assert rounded.in_range and sharper.in_range and 1.5 < rounded.kt < sharper.kt < 4.0


def test_notch_sensitivity_matches_shigley():
    """Shigley 10th ed., Example 6-6: S_ut = 690 MPa, r = 3 mm in bending gives q = 0.84 (Fig. 6-20)."""
    assert notch_sensitivity(690.0, 205000.0, 3.0) == pytest.approx(0.84, abs=0.01)
    petg = builtin_materials()["petg"]
    assert notch_sensitivity(petg.ultimate, petg.youngs_modulus, 0.15) == 1.0  # outside the fit: the safe side
    assert notch_sensitivity(980.0, 205000.0, 0.05) < notch_sensitivity(980.0, 205000.0, 0.15) < 1.0


def test_fatigue_uses_kf_and_yield_kt(default_design, default_profiles):
    """The root's Goodman stresses carry K_f = 1 + q (K_t - 1), its yield peak K_t (control: both the same at q = 1)."""
    r = DriveRating(rating_setup(default_design, default_profiles.flexspline, default_profiles.meshing))
    root = r.at(0.0).locations["root_front"]
    assert 1.0 < r.rim_kf < r.rim_kt
    assert root["fatigue_max_mpa"] / root["max_mpa"] == pytest.approx(r.rim_kf / r.rim_kt, rel=1e-9)


# --- Hertz -------------------------------------------------------------------


def _circle(radius: float, convex: bool) -> Profile:
    """A whole 'tooth' of one arc (left half, then its mirror) for the curvature sampler."""
    half = ArcSegment(np.zeros(2), radius, math.pi * 0.75, math.pi * 0.5, convex, "arc")
    return Profile("circle", [half, half.mirrored()])


@pytest.mark.parametrize("r1, r2", [(0.65, 0.7), (0.65, -0.9), (2.0, 13.0)])
def test_hertz_matches_two_cylinder_closed_form(r1, r2):
    """p_max from the sampled exact curvature vs Shigley's form b = sqrt(2F/(pi l) * (...)/(1/d1 + 1/d2))."""
    steel, iron = builtin_materials()["steel_40crnimoa"], builtin_materials()["ductile_iron_gjs700"]
    k1 = np.median(flank_table(_circle(r1, True)).curvature)
    k2 = np.median(flank_table(_circle(abs(r2), r2 > 0)).curvature)
    assert k1 == pytest.approx(1 / r1, rel=1e-6) and k2 == pytest.approx(1 / r2, rel=1e-6)
    force, length = 120.0, 4.0
    p, b = hertz_line_contact(np.array([force / length]), np.array([k1 + k2]), equivalent_modulus(steel, iron))
    d1, d2 = 2 * r1, 2 * r2
    soft = (1 - steel.poisson_ratio**2) / steel.youngs_modulus + (1 - iron.poisson_ratio**2) / iron.youngs_modulus
    b_closed = math.sqrt(2 * force / (math.pi * length) * soft / (1 / d1 + 1 / d2))
    assert b[0] == pytest.approx(b_closed, rel=1e-6)
    assert p[0] == pytest.approx(2 * force / (math.pi * b_closed * length), rel=1e-6)


# --- load sharing ------------------------------------------------------------


def test_two_pair_split_closed_form():
    k, r = 1000.0, 40.0
    backlash = np.array([[0.0, 0.002, np.nan]])
    f, delta = share_load(backlash, 40.0 * 1000 * 0.001, k, r)  # T = 40 N·mm: only the first pair (needs 80 for two)
    assert f[0, 0] == pytest.approx(1.0) and f[0, 1] == 0 and f[0, 2] == 0
    f, delta = share_load(backlash, 200.0, k, r)  # 2 pairs: k (2 delta - 0.002) r = 200 -> delta = 0.0035
    assert delta[0] == pytest.approx(0.0035) and f[0, 0] == pytest.approx(3.5) and f[0, 1] == pytest.approx(1.5)


def test_per_pair_stiffness_split_closed_form():
    """Two pairs of different stiffness: delta = (T/r + sum k b) / sum k once both engage."""
    k, r = np.array([[1000.0, 3000.0, 5000.0]]), 40.0
    backlash = np.array([[0.0, 0.002, np.nan]])
    f, delta = share_load(backlash, 40.0 * 1000 * 0.001, k, r)  # the first pair alone: k1 * 0.001 * r = 40
    assert f[0, 0] == pytest.approx(1.0) and f[0, 1] == 0 and f[0, 2] == 0
    f, delta = share_load(backlash, 400.0, k, r)  # (400/40 + 3000 * 0.002) / 4000 = 0.004
    assert delta[0] == pytest.approx(0.004) and f[0, 0] == pytest.approx(4.0) and f[0, 1] == pytest.approx(6.0)


def test_pair_stiffness_flank_and_tip():
    """A flank contact on a supported rim is the old k_n cos^2(alpha); a steep tip contact on a free rim yields."""
    kn, rc, alpha = 5e4, 40.0, math.radians(20.0)
    flank = pair_stiffness(kn, np.array([rc * math.cos(alpha)]), np.array([rc]), rc, np.inf)
    assert flank[0] == pytest.approx(kn * math.cos(alpha) ** 2, rel=1e-12)
    ring = 4.0
    tip = pair_stiffness(kn, np.array([0.7 * rc]), np.array([rc]), rc, ring)
    assert tip[0] == pytest.approx(0.49 / (1 / kn + 0.51 / ring), rel=1e-12) and tip[0] < 10.0


def test_wave_generator_supports_the_rim_where_the_cam_pushes():
    """Cosine cam: the ring needs an outward push, 9 E I w0 cos(2 phi) / r^4, only within 45 deg of the major axis."""
    phi = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    held = supported_by_wave_generator(phi, 0.5 * np.cos(2 * phi))
    clear = np.abs(np.cos(2 * phi)) > 1e-6  # the grid has points on the 45-degree boundary itself
    assert np.array_equal(held[clear], np.cos(2 * phi[clear]) > 0)
    ell = EllipticalDeformation(40.0, 0.5).state(phi).w
    assert 0.45 < supported_by_wave_generator(phi, ell).mean() < 0.5  # its higher harmonics narrow the zone


def test_tip_contacts_on_a_free_rim_do_not_rate_the_drive(default_design, default_profiles):
    """Control: with the rim held by the wave generator all round, the rear section's tip-on-tip contacts near the
    minor axis (0.5 um backlash) carry the first load at a 0.33 mm relative radius and rate the contact below
    1 N·m; with the rim free where the cam does not push, the contact rates the drive above 100 N·m."""
    setup = rating_setup(default_design, default_profiles.flexspline, default_profiles.meshing)
    zone = DriveRating(setup)
    everywhere = DriveRating(setup)
    everywhere.supported = {n: np.ones_like(v) for n, v in everywhere.supported.items()}
    assert everywhere.rated_torque("contact") < 1.0
    rated = zone.rated_torque("contact")
    assert rated > 100.0
    # independent Hertz check at the rated torque: the most stressed flank pair by the two-cylinder closed form
    case = zone.at(rated)
    worst = 0.0
    for name, _, _ in zone.sections:
        idx, cp = zone.contacts(name)
        ft = case.forces[name][idx[:, 0], idx[:, 1]]
        fn = ft * setup.rigid_pitch_radius / cp.arm
        flank = ~(cp.edge | case.edge[name][idx[:, 0], idx[:, 1]]) & (ft > 0)
        inv_d = (cp.flex_curvature[flank] + cp.rigid_curvature[flank]) / 2.0  # 1/d1 + 1/d2
        soft = 1.0 / zone.e_star  # (1 - nu1^2)/E1 + (1 - nu2^2)/E2
        b = np.sqrt(2.0 * fn[flank] / (math.pi * zone.slice_width) * soft / inv_d)  # Shigley eq. 3-73
        worst = max(worst, float(np.max(2.0 * fn[flank] / (math.pi * b * zone.slice_width), initial=0.0)))
    assert worst == pytest.approx(zone.contact_allowable * setup.contact_target, rel=0.01)


def test_governing_contact_is_the_hertz_of_its_own_load(default_design, default_profiles):
    """The involute comparison's per-drive governing contact: its stress is Hertz of its load and relative radius."""
    r = DriveRating(rating_setup(default_design, default_profiles.flexspline, default_profiles.meshing))
    case = r.at(20.0)
    g = governing_contact(r, case)
    assert g["contact_stress_mpa"] == pytest.approx(case.max_contact_stress, rel=1e-12)
    p = math.sqrt(g["normal_load_n_per_mm"] * r.e_star / (math.pi * g["relative_radius_mm"]))
    assert g["contact_stress_mpa"] == pytest.approx(p, rel=1e-9)
    assert governing_contact(r, r.at(0.0)) == {}


def test_load_sharing_sums_to_torque_and_grows(thin_rim_rated):
    rating = thin_rim_rated.rating
    r_c = rating.setup.rigid_pitch_radius
    counts = []
    for torque in (0.5, 5.0, 50.0, 200.0):
        case = rating.at(torque)
        total = sum(f.sum(axis=1) for f in case.forces.values()) * r_c
        assert np.allclose(total, torque * 1e3, rtol=1e-9)
        assert all((f >= 0).all() for f in case.forces.values())
        counts.append(sum((f > 0).sum(axis=1) for f in case.forces.values()))
    for lo, hi in itertools.pairwise(counts):
        assert (hi >= lo).all()
    assert counts[-1].max() > counts[0].max()


def test_contact_locator_reproduces_the_meshing_backlash(thin_rim_rated):
    rating = thin_rim_rated.rating
    rating.at(50.0)
    located = 0
    for name, _, _ in rating.sections:
        idx, cp = rating.contacts(name)  # located in batches as the windup grows: each pair once
        assert len(np.unique(idx, axis=0)) == len(idx)
        mesh = rating.backlash[name][idx[:, 0], idx[:, 1]]
        located += len(idx)
        if len(idx):
            assert np.abs(cp.gap - mesh).max() < 2e-4 * rating.setup.module
    assert located > 0


# --- fatigue and rated torque ------------------------------------------------


def test_rated_torque_meets_targets_exactly(thin_rim_rated):
    rr = thin_rim_rated
    assert rr.rated_torque > 0
    rating = rr.rating
    assert rating.margin(rating.at(rr.rated_torque)) >= 1.0
    assert rating.margin(rating.at(rr.rated_torque * 1.01)) < 1.0


def test_control_over_deformed_drive_is_less_safe():
    # a rigid addendum of 0.32 m leaves the rigid tip clear of the flexspline root at kappa = 1.5 (0.35 m reaches
    # it); its shorter rigid tooth takes a smaller cutter root rounding. (0.3 m cut the fitted CTC line below
    # the tip arc: "the fitted tip arc of the rigid spline does not reach r = 40.35 mm", already on main bb2ec69)
    base = DriveDesign(rigid=RigidInputs(addendum=0.32), flexspline=FlexsplineInputs(rim_thickness=0.5),
                       cutter=CutterInputs(root_edge_radius=0.1))
    over = replace(base, drive=replace(base.drive, deformation_coefficient=1.5))
    a, b = _rated(base, 2.0), _rated(over, 2.0)
    ra = max(v["max_mpa"] for k, v in a.case.locations.items() if k.startswith("bore"))
    rb = max(v["max_mpa"] for k, v in b.case.locations.items() if k.startswith("bore"))
    assert rb / ra == pytest.approx(1.5, rel=0.03)
    assert b.min_safety_factor < a.min_safety_factor
    assert b.rated_torque <= a.rated_torque


def test_control_printing_material_rates_far_lower(thin_rim, thin_rim_rated):
    """The flexspline's fatigue limit falls with the material's strength (PETG S_e is 1/28 of the steel's).

    Not by the full 28: the soft teeth share the load among more pairs, and the deformation (stress ~ E) takes
    a much smaller share of the polymer's fatigue budget (measured: 10.3 vs 60.8 N·m). The contact limit does
    not follow at all: the polymer's allowable pressure is low, but its teeth conform (README, Rating).
    """
    printed = replace(thin_rim, flexspline=replace(thin_rim.flexspline, material="petg"),
                      rigid=replace(thin_rim.rigid, material="petg"))
    low = _rated(printed, 0.0)
    steel = thin_rim_rated.rated_by["fatigue"]
    assert 0 < low.rated_by["fatigue"] < 0.3 * steel
    assert low.rated_torque <= low.rated_by["fatigue"]


def test_configured_torque_below_target_is_flagged(thin_rim_rated, thin_rim):
    over = _rated(replace(thin_rim, load=LoadInputs(torque=thin_rim_rated.rated_torque * 1.2)))
    assert not over.meets_targets
    under = _rated(replace(thin_rim, load=LoadInputs(torque=thin_rim_rated.rated_torque * 0.8)))
    assert under.meets_targets


def test_report_keys_carry_units(thin_rim, thin_rim_rated):
    rep = thin_rim_rated.rating.report(thin_rim_rated.case, thin_rim_rated.rated_torque)
    unitless = {"poisson_ratio", "deformation_scale", "rim_stress_concentration", "notch_factor", "notch_sensitivity",
                "rim_fatigue_stress_concentration",
                "tooth_stiffening_factor", "target", "safety_factor",
                "fatigue_safety", "yield_safety", "min_safety_factor", "endurance_cycles", "loaded_teeth_min",
                "loaded_teeth_max", "bending_cycles_per_hour", "hours_to_endurance_cycles", "share_of_torque_max"}

    def walk(node, key=""):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, k)
        elif isinstance(node, list):
            for v in node:
                walk(v, key)
        elif isinstance(node, float) and not isinstance(node, bool):
            assert key in unitless or any(key.endswith(u) for u in ("_mm", "_mpa", "_nm", "_n", "_rad", "_kg_m3",
                                                                    "_n_per_mm", "_n_per_mm_um", "_deg")), key

    walk(rep)
    assert {"materials", "deformation_stress", "load_sharing", "contact", "fatigue", "rated_torque_nm"} <= set(rep)


def test_default_design_rates(default_design):
    assert default_design.flexspline_material.name == "steel_40crnimoa"
    assert default_design.load.torque == 0.0
    with pytest.raises(DesignError):
        DriveDesign(drive=DriveInputs(), flexspline=FlexsplineInputs(material="nope"))


def test_comparison_analysis_without_interference_areas_keeps_the_backlash(default_design):
    """The involute comparison analyses both drives without polygon overlaps: the rating reads only the backlash
    map, which is the same bit for bit (control: with the areas, the theoretical conjugate overlaps somewhere)."""
    d = replace(default_design, meshing=replace(default_design.meshing, angles=ANGLES, rigid_profile="theoretical"))
    ps = compute_profiles(d)
    full = analyse_drive(ps.design, ps.flexspline, ps.rigid_theoretical)
    lean = analyse_drive(ps.design, ps.flexspline, ps.rigid_theoretical, interference_areas=False)
    for name, sweep in full.sweeps.items():
        other = lean.sweeps[name]
        for key in ("backlash_left", "backlash_right", "phase", "omega"):
            assert np.array_equal(getattr(sweep, key), getattr(other, key), equal_nan=True), (name, key)
        assert not other.area.any()
    assert any(s.area.any() for s in full.sweeps.values())


# --- tip edges ---------------------------------------------------------------

_SHARP = {"flexspline": FlexsplineInputs(tip_edge_radius=0.0), "rigid": RigidInputs(tip_edge_radius=0.0)}


def test_no_outline_keeps_a_tip_corner(default_profiles):
    """Every part's tip region is rounded (0.1 m on each tip edge, the cutter's 0.3 m or less); control: with both
    edges at 0 the flexspline's and the rigid spline's tip corners come back, radius 0 (42 and 43.5 degrees)."""
    from gearcad.geometry.roots import tip_curvatures

    m = default_profiles.design.module
    tips = tip_curvatures(default_profiles)
    assert tips["flexspline"].radius == pytest.approx(0.1 * m, rel=1e-9)
    assert tips["rigid"].radius == pytest.approx(0.1 * m, rel=1e-9)
    assert tips["cutter"].radius > 0.1 * m
    for name in ("flexspline", "rigid_theoretical", "rigid_fitted"):
        assert sum(s.label == "tip_edge" for s in getattr(default_profiles, name).segments) == 2, name
    sharp = tip_curvatures(compute_profiles(DriveDesign(**_SHARP)))
    assert sharp["flexspline"].radius == 0.0 and sharp["rigid"].radius == 0.0
    assert "corner" in sharp["flexspline"].label and "corner" in sharp["rigid"].label


def test_a_tip_edge_that_does_not_fit_names_its_key():
    with pytest.raises(DesignError, match="rigid.tip_edge_radius"):
        compute_profiles(DriveDesign(rigid=RigidInputs(tip_edge_radius=3.0)))
    with pytest.raises(DesignError, match="flexspline.tip_edge_radius"):
        compute_profiles(DriveDesign(flexspline=FlexsplineInputs(tip_edge_radius=3.0)))


def _contacts(rr) -> list:
    r = rr.rating
    r._ensure_contacts(0.01 * r.setup.module)
    return [r.contacts(n)[1] for n, _, _ in r.sections]


def test_rounded_tip_edges_are_hertz_contacts_with_their_radius():
    """80/82 at m = 1 (the exploration's case): its contact rating falls monotonically with w0, and from
    kappa 1.05 on the rigid spline's tip rounding governs, rated by Hertz with its exact radius 0.1 m. The
    deformation alone leaves the flexspline a safety factor below its target (physical: 0 N·m in fatigue),
    which the report gives and the warning says. Control: with sharp tip edges the tip corner's pairs are edge
    contacts outside the criterion, and the contact rating jumps 1.6 -> 108 N·m from kappa 1 to 1.05."""
    from gearcad.report.rating_section import rating_findings

    rated, sharp = {}, {}
    for k in (0.95, 1.0, 1.05, 1.1):
        base = DriveDesign(drive=DriveInputs(module=1.0, flexspline_teeth=80, rigid_teeth=82,
                                             deformation_coefficient=k))
        rated[k] = _rated(base, 0.0)
        if k in (1.0, 1.05):
            sharp[k] = _rated(replace(base, **_SHARP), 0.0)
    contact = [rated[k].rated_by["contact"] for k in sorted(rated)]
    assert all(a >= b for a, b in itertools.pairwise(contact)), contact
    assert contact[2] < 0.5 * contact[1]
    rr = rated[1.05]
    g = governing_contact(rr.rating, rr.rating.at(rr.rated_by["contact"]))
    assert g["rigid_segment"] == "tip_edge"
    m = 1.0
    for cp in _contacts(rr):
        on = cp.rigid_label == "tip_edge"
        np.testing.assert_allclose(cp.rigid_curvature[on], 1.0 / (0.1 * m), rtol=1e-6)
        np.testing.assert_allclose(cp.flex_curvature[cp.flex_label == "tip_edge"], 1.0 / (0.1 * m), rtol=1e-6)
        assert not cp.edge[on].any()
    assert not any(t.sharp_tip for t in (rr.rating.flex_table, rr.rating.rigid_table))
    # fatigue: 0 N·m, and why
    sf0 = rr.rating.at(0.0).min_fatigue_factor()
    assert rr.rated_by["fatigue"] == 0.0 and sf0 < rr.rating.setup.fatigue_target
    rep = rr.rating.report(rr.case, rr.rated_torque, rr.rated_by)
    rep.update(configured_torque_nm=0.0, meets_targets=False)
    rep["fatigue"]["safety_factor_without_torque"] = sf0
    assert any("the deformation alone leaves" in f for f in rating_findings(rep))
    # control
    s1, s2 = (sharp[k].rated_by["contact"] for k in (1.0, 1.05))
    assert s2 > 10 * s1
    case = sharp[1.05].rating.at(sharp[1.05].rated_by["contact"])
    assert all(t.sharp_tip for t in (sharp[1.05].rating.flex_table, sharp[1.05].rating.rigid_table))
    assert any(case.edge[n].any() for n in case.edge)
    assert all(not case.contact_stress[n][case.edge[n]].any() for n in case.edge)


def test_involute_twin_has_rounded_tip_edges_too(default_design):
    from gearcad.rating.drive import involute_design

    pair = conjugate_pair(involute_design(default_design))
    assert sum(s.label == "tip_edge" for s in pair.flexspline.segments) == 2
    assert sum(s.label == "tip_edge" for s in pair.rigid_theoretical.segments) == 2
