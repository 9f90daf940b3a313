"""Property sweeps over the design space: each design keeps the chain's invariants, or fails with a clear error.

The grid covers the corners (module, tooth count, tooth difference, pressure angle); the seeded random
designs (tests/sweeps.py: GEARCAD_SWEEP_SEED, a new one per run, printed in the pytest header and in
every failure) add profile shift, CTC-direct flexsplines, the kinematic conjugate, elliptical
deformation, the deformation coefficient and cup/hat. A DesignError is allowed for at most
MAX_ERROR_FRACTION of the random designs.
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import replace

import numpy as np
import pytest

from gearcad.config import design_from_dict
from gearcad.design import DriveDesign, DriveInputs, FlexsplineInputs, HobInputs, RigidInputs
from gearcad.errors import DesignError
from gearcad.geometry import chain
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.curves import Profile
from gearcad.geometry.meshing import analyse_drive
from tests.oracles import mesh_clearances
from tests.sweeps import (
    SLIVER_DESIGN,
    SWEEP_SEED,
    SweepCase,
    check_chain,
    check_design_error,
    check_profile,
    heights,
    random_case,
)

# Random designs per run, and the largest fraction of them that may be input errors. The generator's
# ranges give about 15% (measured over seeds 1-3, 220 designs): kappa below cos(pressure angle) (no
# internal-gear conjugate), pointed rigid tips at steep flanks, collapsed CTC fits; 35% is 3 standard
# deviations above that at 40 designs.
RANDOM_DESIGNS = 40
MAX_ERROR_FRACTION = 0.35
# Designs whose automatic flank allowance is checked against the polygon oracle (drawn until this many are
# valid, at most three times as many), at this many meshing angles, and the oracle's angles between them.
MESHING_DESIGNS = 4
MESHING_ANGLES = 24
ORACLE_ANGLES = 8


def run_case(module, z_f, dz, alpha, scaled=True):
    h = heights(alpha) if scaled else heights(20.0)
    try:
        design = DriveDesign(drive=DriveInputs(module=module, flexspline_teeth=z_f, rigid_teeth=z_f + dz),
                             hob=HobInputs(pressure_angle=alpha, addendum=h["hob_addendum"],
                                           dedendum=h["hob_dedendum"]),
                             flexspline=FlexsplineInputs(addendum=h["flex_addendum"]),
                             # the chain's invariants at a given allowance: "auto" adds a meshing analysis, and
                             # rejects a design no allowance makes interference-free (60/62 at 15 degrees: the
                             # teeth overlap by 0.03 m even at 0.2 m), which tests/test_allowance.py covers
                             rigid=RigidInputs(addendum=h["rigid_addendum"], flank_allowance=0.01))
        ps = compute_profiles(design)
    except DesignError as err:
        check_design_error(err)
        return "error", str(err)
    check_chain(ps)
    return "ok", ps


GRID = list(itertools.product([0.1, 0.5, 2.0], [60, 200, 320], [2, 4], [15.0, 20.0, 27.0, 35.0]))


@pytest.mark.parametrize("module, z_f, dz, alpha", GRID)
def test_grid(module, z_f, dz, alpha):
    status, info = run_case(module, z_f, dz, alpha)
    assert status == "ok", info


@pytest.mark.parametrize("alpha", [27.0, 35.0])
def test_default_heights_too_tall_for_steep_flanks(alpha):
    """With the 20-degree heights a steep hob is pointed: a clear error, not a crash."""
    status, info = run_case(0.5, 200, 2, alpha, scaled=False)
    assert status == "error" and "hob.addendum" in info


def test_random_designs_keep_the_chain_invariants():
    """Seeded random designs: every valid one keeps every invariant; few are input errors; none crashes."""
    failures, errors = [], []
    for index in range(RANDOM_DESIGNS):
        case = random_case(SWEEP_SEED, index)
        try:
            ps = compute_profiles(case.design())
        except DesignError as err:
            try:
                check_design_error(err)
            except AssertionError as bad:
                failures.append(f"{case}\n-> bad DesignError: {bad}")
            errors.append(f"{case.index}: {err}")
            continue
        except Exception as crash:
            failures.append(f"{case}\n-> {type(crash).__name__}: {crash}")
            continue
        try:
            check_chain(ps)
        except AssertionError as broken:
            failures.append(f"{case}\n-> {broken}")
    assert not failures, "\n\n".join(failures)
    assert len(errors) <= MAX_ERROR_FRACTION * RANDOM_DESIGNS, (
        f"GEARCAD_SWEEP_SEED={SWEEP_SEED}: {len(errors)} of {RANDOM_DESIGNS} designs are input errors:\n"
        + "\n".join(errors))


def test_sweep_cases_are_seeded():
    a, b = random_case(7, 3), random_case(7, 3)
    assert a.tables == b.tables and a.toml() == b.toml()
    assert random_case(8, 3).tables != a.tables
    # the printed tables rebuild the same design
    assert SweepCase(7, 3, copy.deepcopy(a.tables)).design() == a.design()


def check_meshing(ps) -> dict:
    """After the flank allowance, no tooth overlaps the fitted rigid spline and the tightest one touches it.

    The oracle (tests/oracles.py) places every tooth against the whole rigid spline as polygons in the
    three cup sections: at ORACLE_ANGLES angles between the analysis's, no tooth eroded by
    meshing.interference_tolerance meets the rigid material; at the analysis's tightest angle some tooth
    lies within the smallest backlash the analysis found (meshing.allowance_margin where the search moved
    the flanks, more where even no allowance leaves more; a normal distance at most the circumferential
    one, 2/z_c for the radius) plus that tolerance.
    """
    d = ps.design
    m, mi = d.module, d.meshing
    cycle = 2 * np.pi / d.z_c
    between = (np.arange(ORACLE_ANGLES) + 0.5) * cycle / ORACLE_ANGLES + 0.5 * cycle / mi.angles
    tol = mi.interference_tolerance * m
    far = mesh_clearances(d, ps.flexspline, ps.rigid_fitted, between, tol, tol)
    assert far["overlap_mm2"].max() == 0.0, f"overlap {far['overlap_mm2'].max():.3e} mm^2 between the analysed angles"
    # the allowance shapes the fitted rigid spline, whichever one meshing.rigid_profile analyses
    an = ps.meshing if mi.rigid_profile == "fitted" else analyse_drive(d, ps.flexspline, ps.rigid_fitted)
    at = an.tightest.min_backlash_at
    near = max(an.min_backlash, 0.0) * (1 + 2 / d.z_c) + 2 * tol
    tight = mesh_clearances(d, ps.flexspline, ps.rigid_fitted, np.array([at.omega]), tol, near)
    assert tight["teeth_within"][0] >= 1, f"no tooth within {near:.2e} mm at the tightest angle"
    return {"far": far, "tight": tight}


def test_random_designs_are_interference_free_after_the_allowance():
    """Seeded random designs with rigid.flank_allowance = "auto": the polygon oracle agrees with the search."""
    failures, errors, valid = [], [], 0
    for index in range(1000, 1000 + 3 * MESHING_DESIGNS):
        case = random_case(SWEEP_SEED, index, allowance="auto", angles=MESHING_ANGLES)
        ps = case.profiles(errors)
        if ps is None:
            continue
        try:
            check_meshing(ps)
        except AssertionError as broken:
            failures.append(f"{case}\n-> {broken}")
        valid += 1
        if valid == MESHING_DESIGNS:
            break
    assert not failures, "\n\n".join(failures)
    assert valid == MESHING_DESIGNS, f"GEARCAD_SWEEP_SEED={SWEEP_SEED}: only {valid} valid designs:\n" + "\n".join(
        errors)


def test_meshing_oracle_catches_overlap_and_lost_contact(default_profiles):
    """Controls: 0.002 m less allowance than the search found (0.0022 m with the rounded tip edges; 0.003 m less
    before) overlaps between the analysed angles; 0.05 m more leaves no tooth near the rigid spline at the
    tightest angle."""
    ps = default_profiles
    d = ps.design
    found = ps.flank_allowance.value
    for delta, match in ((-0.002, "overlap"), (0.05, "no tooth within")):
        other = compute_profiles(replace(d, rigid=replace(d.rigid, flank_allowance=found + delta)))
        other.__dict__["meshing"] = ps.meshing  # the tightest angle of the design the search accepted
        with pytest.raises(AssertionError, match=match):
            check_meshing(other)


# --- the chain defects the sweeps found: each now an input error naming its keys -------------------------

def test_kappa_below_cos_alpha_has_no_internal_gear_conjugate():
    """kappa 0.9 on the default design left a 0.388 mm hole between the tip and root arcs of the theoretical
    rigid spline (the rolling radius 0.9 r lies inside the flank's base circle r cos 20 deg)."""
    design = DriveDesign(drive=DriveInputs(deformation_coefficient=0.9), rigid=RigidInputs(flank_allowance=0.01))
    with pytest.raises(DesignError, match=r"hole of 0\.388\d mm") as err:
        compute_profiles(design)
    assert "drive.deformation_coefficient" in err.value.keys and "1.044" in str(err.value)
    # the bound it names holds: 1.045 times kappa has a joined conjugate
    ok = replace(design, drive=replace(design.drive, deformation_coefficient=0.9 * 1.045))
    check_chain(compute_profiles(ok))


def test_kinematic_conjugate_with_a_hole_is_an_input_error():
    """The kinematic envelope loses contact the same way (NaN segments before: a crash in the sampling)."""
    case = random_case(3, 36)  # module 0.6038, 62/66, 15.4 deg, kappa 0.933, shift -0.168, elliptical
    assert case.tables["rigid"]["conjugate"] == "kinematic"
    with pytest.raises(DesignError, match="kinematic envelope") as err:
        compute_profiles(case.design())
    assert "drive.deformation_coefficient" in err.value.keys


def test_collapsed_ctc_fit_is_an_input_error():
    """kappa 1.074 with profile shift 0.364: the CTC fit's tangent line shrank to 8e-7 m (tangency ill-conditioned,
    rms 0.017 m); with either alone the fit is sound."""
    case = random_case(2, 29)
    with pytest.raises(DesignError, match="common tangent shrinks") as err:
        compute_profiles(case.design())
    assert {"drive.deformation_coefficient", "hob.profile_shift"} <= set(err.value.keys)
    for key, value in (("profile_shift", 0.0), ("deformation_coefficient", 1.0)):
        tables = copy.deepcopy(case.tables)
        tables["drive" if key == "deformation_coefficient" else "hob"][key] = value
        tables["rigid"]["addendum"] = 0.75 - tables["hob"]["profile_shift"]
        check_chain(compute_profiles(SweepCase(0, 0, tables).design()))


# --- controls: each invariant of check_chain catches the fault it is for ----------------------------------

def _faulty(ps, **changes):
    out = copy.copy(ps)
    out.__dict__.update(changes)
    return out


def test_chain_invariants_catch_their_faults(default_profiles):
    ps = default_profiles
    check_chain(ps)
    segs = list(ps.rigid_theoretical.segments)
    k = next(i for i, s in enumerate(segs) if s.label == "line")
    gap = Profile(ps.rigid_theoretical.name, segs[:k] + [segs[k].sub(0.01, 1.0)] + segs[k + 1:])
    with pytest.raises(AssertionError, match="do not meet"):
        check_chain(_faulty(ps, rigid_theoretical=gap))
    # a tooth space one land short is not one pitch wide
    short = Profile("rigid_fitted", list(ps.rigid_fitted.segments[1:]))
    with pytest.raises(AssertionError, match="half a pitch"):
        check_profile(short, ps.design.z_c, ps.design.module * ps.design.z_c)
    with pytest.raises(AssertionError):
        check_chain(_faulty(ps, roundtrip_max=1e-6))
    half = list(ps.rigid_regenerated_half)
    with pytest.raises(AssertionError, match="rigid_regenerated_half"):
        check_chain(_faulty(ps, rigid_regenerated_half=half[:1] + half[2:]))
    # profiles whose tip circle is not the design's (the design asks for 0.001 m more addendum)
    taller = replace(ps.design, flexspline=replace(ps.design.flexspline, addendum=ps.design.flexspline.addendum + 1e-3))
    with pytest.raises(AssertionError, match="Not equal to tolerance"):
        check_chain(_faulty(ps, design=taller))


def test_no_rounding_leaves_a_sliver(monkeypatch):
    """Regression (the CAD sweep's non-watertight cutter): every segment of the chain is at least MIN_EDGE long.

    Control: without the bound the largest rounding that fits leaves the cutter a root land of 1e-7 mm, which
    the invariant names.
    """
    design = design_from_dict(copy.deepcopy(SLIVER_DESIGN))
    check_chain(compute_profiles(design))
    monkeypatch.setattr(chain, "MIN_EDGE", 0.0)
    with pytest.raises(AssertionError, match=r"cutter: segments shorter than 0.001 m: \[\('land', '[1-9]\.\d+e-07'\)"):
        check_chain(compute_profiles(design))
