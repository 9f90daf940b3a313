"""rigid.flank_allowance = "auto": the smallest allowance that keeps the margin, found by a bracketing search."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gearcad.config import config_reference, design_from_dict
from gearcad.design import DriveDesign, DriveInputs, MeshingInputs, RigidInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import ALLOWANCE_TOLERANCE, compute_profiles
from gearcad.report.meshing_section import meshing_analysis

DESIGN = DriveDesign(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102))


@pytest.fixture(scope="module")
def auto():
    return compute_profiles(DESIGN)


def _given(a: float):
    return compute_profiles(replace(DESIGN, rigid=replace(DESIGN.rigid, flank_allowance=a)))


def test_auto_is_the_default():
    assert RigidInputs().flank_allowance == "auto"
    assert "(a number or one of `auto`)" in config_reference()


def test_auto_keeps_the_margin_and_less_interferes(auto):
    d, m = DESIGN, DESIGN.module
    fa = auto.flank_allowance
    margin = d.meshing.allowance_margin
    assert fa.automatic and fa.margin == margin
    assert auto.design.rigid.flank_allowance == fa.value  # the profiles are built with the value found
    an = auto.meshing
    assert not an.interference and an.max_interference == 0.0
    assert an.min_backlash >= margin * m
    assert an.min_backlash == fa.min_backlash
    assert an.min_backlash <= margin * m + 2 * ALLOWANCE_TOLERANCE * m  # the smallest: the bracket is closed
    assert an.teeth_in_contact >= 1  # the margin is below the contact tolerance: contact kept
    assert 0 < fa.tolerance <= ALLOWANCE_TOLERANCE
    assert len(fa.tried) <= 5
    # control: the allowance less the margin (and a little more) overlaps, and the analysis says so
    eps = 3 * d.meshing.interference_tolerance
    less = _given(fa.value - margin - eps).meshing
    assert less.interference and less.max_interference > 0
    assert less.min_backlash < -d.meshing.interference_tolerance * m


def test_backlash_grows_by_one_module_per_module_of_allowance():
    """Monotone (so a bracketing search finds the smallest allowance), and linear with slope m: the flanks turn about
    the rigid centre, so every circumferential backlash grows by the allowance's arc on the pitch circle."""
    samples = np.array([0.0, 0.004, 0.008, 0.012, 0.02, 0.03])
    backlash = np.array([_given(a).meshing.min_backlash for a in samples])
    assert np.all(np.diff(backlash) > 0)
    slope = np.diff(backlash) / np.diff(samples)
    assert slope == pytest.approx(DESIGN.module, rel=0.01)


def test_a_number_overrides(auto):
    ps = _given(0.03)
    assert ps.flank_allowance is None and ps.design.rigid.flank_allowance == 0.03
    rep = meshing_analysis(ps)["flank_allowance"]
    assert rep["mode"] == "given" and rep["value_m"] == 0.03
    assert rep["value_mm"] == pytest.approx(0.03 * DESIGN.module)
    assert ps.meshing.min_backlash > auto.meshing.min_backlash  # 0.03 m is more than auto needs here


def test_report_gives_value_margin_and_backlash(auto):
    rep = meshing_analysis(auto)
    fa, m = auto.flank_allowance, DESIGN.module
    block = rep["flank_allowance"]
    assert block["mode"] == "auto"
    assert block["value_m"] == fa.value and block["value_mm"] == pytest.approx(fa.value * m)
    assert block["margin_m"] == DESIGN.meshing.allowance_margin
    assert block["margin_mm"] == pytest.approx(block["margin_m"] * m)
    assert block["min_backlash_mm"] == rep["min_backlash_mm"] >= block["margin_mm"]
    assert [t["allowance_m"] for t in block["search"]["tried"]][-1] in (fa.value, *[t[0] for t in fa.tried])
    assert rep["flank_allowance_mm"] == pytest.approx(fa.value * m)


@pytest.mark.parametrize("value", ["automatic", -0.01, 0.5, True, [0.01]])
def test_invalid_allowance_names_the_key(value):
    with pytest.raises(DesignError) as err:
        design_from_dict({"rigid": {"flank_allowance": value}})
    assert "rigid.flank_allowance" in str(err.value)


def test_margin_must_stay_below_the_contact_tolerance():
    with pytest.raises(DesignError) as err:
        DriveDesign(meshing=MeshingInputs(allowance_margin=0.02, contact_tolerance=0.01))
    assert "meshing.allowance_margin" in str(err.value)
    DriveDesign(meshing=MeshingInputs(allowance_margin=0.02, contact_tolerance=0.01),
                rigid=RigidInputs(flank_allowance=0.01))  # a given allowance does not use the margin


def test_the_bracket_is_closed_from_below_by_a_bound(auto):
    """The search's lower side is an upper bound of the smallest backlash at value - 0.99 tolerance, measured at the
    chosen allowance's tightest angles; the whole analysis there (independent) finds no more backlash than the bound,
    and less than the margin: the value is the smallest to the tolerance."""
    fa, m = auto.flank_allowance, DESIGN.module
    assert fa.bound is not None
    below, bound = fa.bound
    assert below == pytest.approx(fa.value - 0.99 * ALLOWANCE_TOLERANCE, abs=1e-12)
    assert bound < fa.margin * m
    whole = _given(below).meshing.min_backlash
    assert whole <= bound + 1e-12 and whole < fa.margin * m
    assert len(fa.tried) == 1  # a far first guess (estimated), then one whole analysis just past the root
    first, estimate = fa.first_guess
    assert estimate == pytest.approx(_given(first).meshing.min_backlash, abs=1e-12)  # exact here (an upper bound)


SIXTY_AT_15 = {"drive": {"module": 0.5, "flexspline_teeth": 60, "rigid_teeth": 62},
               "hob": {"pressure_angle": 15.0}}


def test_no_allowance_frees_says_where_and_why():
    """60/62 at 15 degrees overlaps by 0.012 m in its rear section even at the largest allowance (0.2 m; its tip
    edges, rounded, against each other; with sharp ones it was 0.033 m): the
    error names the section, the flank, the overlap left and the allowance it would need (linear, slope m), and a
    sweep row of that design carries it as an invalid point."""
    from gearcad.explore.evaluate import evaluate_point

    with pytest.raises(DesignError) as err:
        compute_profiles(design_from_dict(SIXTY_AT_15))
    msg = str(err.value)
    assert err.value.keys == ("rigid.flank_allowance",)
    for words in ("largest allowance, 0.2 m", "overlap of 0.012", "rear section", "left flank", "deg from the major",
                  "grows by 1.000 m per m", "monotone", "would need about 0.21"):
        assert words in msg, (words, msg)
    # independent: whole analyses at given allowances find that overlap, there, and the slope the message states
    overlap = float(msg.split("overlap of ")[1].split(" m")[0])
    at_limit, at_tenth = (compute_profiles(design_from_dict({**SIXTY_AT_15, "rigid": {"flank_allowance": a}})).meshing
                          for a in (0.2, 0.1))
    assert at_limit.min_backlash == pytest.approx(-overlap * 0.5, abs=1e-4 * 0.5)
    assert at_limit.tightest.section.name == "rear" and at_limit.interference
    assert (at_limit.min_backlash - at_tenth.min_backlash) / (0.1 * 0.5) == pytest.approx(1.0, abs=1e-3)
    row = evaluate_point(SIXTY_AT_15, 7, {"hob.pressure_angle": 15.0}).row()
    assert row["status"] == "invalid" and row["error"] == msg

