"""The meshing section of the build report: the default design is interference-free and in contact."""

from __future__ import annotations

import numpy as np
import pytest

from gearcad.report.meshing_section import meshing_analysis


def test_default_design_interference_free_and_in_contact(default_profiles, tmp_path):
    rep = meshing_analysis(default_profiles, tmp_path)
    assert rep["max_interference_mm2"] == 0.0
    assert rep["interference"] is False
    assert rep["min_backlash_mm"] >= 0.0
    # in contact: a few teeth at every wave-generator angle, within the contact tolerance
    assert rep["teeth_in_contact"] >= 2
    assert rep["min_backlash_mm"] <= rep["contact_tolerance_mm"]
    assert [s["name"] for s in rep["sections"]] == ["rear", "middle", "front"]
    # the kinematic envelope and the internal-gear conjugate are close but not identical
    cmp = rep["rigid_comparison"]["vs_theoretical"]
    assert 0 < cmp["max_mm"] < 0.01 * default_profiles.design.module
    assert (tmp_path / "meshing_backlash.png").is_file() and (tmp_path / "meshing_frame.png").is_file()


def test_zero_allowance_is_flagged(default_profiles):
    """Without the flank allowance the fitted rigid spline overlaps the deformed flexspline: flagged with the amount."""
    from dataclasses import replace

    from gearcad.design import RigidInputs
    from gearcad.geometry.chain import compute_profiles

    d = default_profiles.design
    ps = compute_profiles(replace(d, rigid=RigidInputs(flank_allowance=0.0)))
    rep = meshing_analysis(ps)
    assert rep["interference"] is True
    assert rep["max_interference_mm2"] > 0
    w = rep["worst_interference"]
    assert w["backlash_mm"] < 0 and np.isfinite(w["from_major_axis_deg"])


def test_flexspline_given_directly_as_ctc():
    """The literature's route: the flexspline tooth given as CTC arcs, conjugated by the same machinery."""
    from gearcad.design import DriveDesign, FlexsplineInputs, HobInputs
    from gearcad.errors import DesignError
    from gearcad.geometry.chain import compute_profiles

    ps = compute_profiles(DriveDesign(flexspline=FlexsplineInputs(profile="ctc")))
    kinds = {(s.label, s.kind) for s in ps.flexspline.segments}
    assert kinds <= {("tip_arc", "arc"), ("line", "line"), ("root_arc", "arc"), ("fillet", "arc"), ("tip_edge", "arc"),
                     ("land", "arc")}
    d = ps.design
    r = np.hypot(*ps.flexspline.sample(800).points.T)
    assert r.max() == pytest.approx(d.flexspline_tip_radius, abs=1e-9)
    assert r.min() == pytest.approx(d.flexspline_root_radius, abs=1e-9)
    assert ps.roundtrip_max < 1e-9 and ps.rigid_fit.rms < 1e-3 * d.module
    rep = meshing_analysis(ps)
    assert not rep["interference"] and rep["teeth_in_contact"] >= 1
    with pytest.raises(DesignError):
        compute_profiles(DriveDesign(flexspline=FlexsplineInputs(profile="ctc"), hob=HobInputs(profile_shift=0.1)))
