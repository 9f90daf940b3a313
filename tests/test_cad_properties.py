"""Property-based tests through the solids: random valid designs give valid, watertight parts with the right teeth.

A fast default (CI: HYPOTHESIS_PROFILE=ci -> 24 designs with 40-90 teeth); HYPOTHESIS_PROFILE=deep for more.
Each design either builds with every invariant, or fails validation with a DesignError naming its keys —
never a crash or a silently wrong shape.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gearcad.cad import build_drive
from gearcad.cad.export import write_stl
from gearcad.checks.mesh import check_mesh, count_teeth, load_mesh, section_points, toothed_points
from gearcad.design import DriveDesign, DriveInputs, FlexsplineInputs, HobInputs, RigidInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import compute_profiles

pytestmark = pytest.mark.cad


@settings(max_examples=24 if settings().max_examples <= 100 else 80, deadline=None, derandomize=True)
@given(
    module=st.floats(0.3, 2.0),
    z_f=st.integers(40, 90),
    dz=st.sampled_from([2, 4]),
    alpha=st.floats(15.0, 22.0),
    hat=st.booleans(),
)
def test_random_designs_build_valid_solids(module, z_f, dz, alpha, hat, tmp_path_factory):
    try:
        design = DriveDesign(drive=DriveInputs(module=module, flexspline_teeth=z_f, rigid_teeth=z_f + dz),
                             hob=HobInputs(pressure_angle=alpha),
                             flexspline=FlexsplineInputs(type="hat" if hat else "cup"),
                             rigid=RigidInputs(flank_allowance=0.03))
        ps = compute_profiles(design)
    except DesignError as err:
        assert err.keys and all("." in k for k in err.keys)
        return
    parts = build_drive(ps)
    folder = tmp_path_factory.mktemp("prop")
    teeth = {"flexspline": design.z_f, "rigid_spline": design.z_c, "pinion_cutter": design.cutter_teeth}
    for part in parts:
        from gearcad.cad.solids import count_solids, is_valid, volume

        assert is_valid(part.shape), part.name
        assert count_solids(part.shape) == part.expected_solids, part.name
        vol = volume(part.shape)
        assert vol > 0 and math.isfinite(vol)
        assert part.sketch_deviation <= design.export.sketch_tolerance * design.module * 1.0001, part.name
        path = folder / f"{part.name}.stl"
        write_stl(part.shape, path, design.export.stl_linear_tolerance, math.radians(design.export.stl_angular_tolerance))
        mesh = load_mesh(path)
        check_mesh(part.name, mesh, vol, per_solid=part.expected_solids > 1)
        if part.name in teeth:
            pts = section_points(mesh, part.section_z)
            r = np.hypot(pts[:, 0], pts[:, 1])
            prof = {"flexspline": ps.flexspline, "rigid_spline": ps.rigid_fitted, "pinion_cutter": ps.cutter}[part.name]
            rp = np.hypot(*prof.sample(400).points.T)
            lo, hi = rp.min() - 1e-3, rp.max() + 1e-3
            band = toothed_points(pts, lo, hi)
            assert count_teeth(band) == teeth[part.name], part.name
            assert len(r) > 0
