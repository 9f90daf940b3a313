"""Shared fixtures: designs and their profile sets are computed once per session."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from gearcad.design import DriveDesign, DriveInputs, HobInputs, RigidInputs
from gearcad.geometry.chain import compute_profiles

# An unexpected STEP layout is an error in the tests (a warning naming the file in use): gearcad.cad.export.
os.environ["GEARCAD_STRICT_STEP"] = "1"

# Hypothesis: a quick profile by default (CI), a deeper one with HYPOTHESIS_PROFILE=deep.
settings.register_profile("ci", max_examples=100, deadline=None, derandomize=True)
settings.register_profile("deep", max_examples=400, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_report_header(config):
    from tests.sweeps import SWEEP_SEED

    return f"gearcad property sweeps: GEARCAD_SWEEP_SEED={SWEEP_SEED} (set it to repeat this run's random designs)"


@pytest.fixture(scope="session")
def default_design() -> DriveDesign:
    return DriveDesign()


@pytest.fixture(scope="session")
def default_profiles(default_design):
    return compute_profiles(default_design)


@pytest.fixture(scope="session")
def shifted_profiles():
    """A profile-shifted (x = 0.3), coarser design with the source's hob radii."""
    d = DriveDesign(
        drive=DriveInputs(module=1.0, flexspline_teeth=100, rigid_teeth=102),
        hob=HobInputs(pressure_angle=20.0, profile_shift=0.3, addendum=0.9, dedendum=0.95),
        rigid=RigidInputs(addendum=0.5),
    )
    return compute_profiles(d)
