"""The roller wave generator's solids, their files, and the 3D check on the roller deformation (CAD tier)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gearcad.cad import DriveParts
from gearcad.cad.export import write_dxf, write_step, write_stl
from gearcad.cad.flexspline import build_flexspline
from gearcad.cad.rigid_spline import build_rigid_spline
from gearcad.cad.roller_wave_generator import RING_FRACTION, build_roller_wave_generator
from gearcad.cad.solids import count_solids, is_valid, volume
from gearcad.checks.interference_3d import check_interference_3d, interference_3d, interference_findings
from gearcad.checks.mesh import check_mesh, load_mesh, section_points
from gearcad.design import DriveDesign, DriveInputs, WaveGeneratorInputs
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.kinematics import RollerDeformation, field_for_design
from gearcad.geometry.rollers import roller_layout

pytestmark = pytest.mark.cad

SMALL = dict(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102))


def small(**wg) -> DriveDesign:
    return DriveDesign(**SMALL, wave_generator=WaveGeneratorInputs(type="rollers", roller_bearing="623", rollers=4,
                                                                   roller_spacing=40.0, **wg))


@pytest.fixture(scope="module")
def small_rollers():
    d = small()
    ps = compute_profiles(d)
    parts = DriveParts(build_flexspline(d, ps.flexspline), build_rigid_spline(d, ps), None,
                       build_roller_wave_generator(d))
    return d, ps, parts


def test_solids_named_and_sized(small_rollers):
    d, _, parts = small_rollers
    wg, lay = parts.wave_generator, roller_layout(d)
    names = [c.label for c in wg.shape.children]
    assert names[0] == "carrier" and len(names) == 1 + 2 * lay.count == wg.expected_solids
    assert {f"roller_{k}_{r}" for k in range(4) for r in ("inner_ring", "outer_ring")} <= set(names)
    assert is_valid(wg.shape) and count_solids(wg.shape) == wg.expected_solids
    # closed forms: the bearing rings are annuli of RING_FRACTION of the section
    section, b = (lay.outer_diameter - lay.bore) / 2, lay.width
    t = RING_FRACTION * section
    rings = {c.label: volume(c) for c in wg.shape.children}
    r_o, r_i = lay.outer_diameter / 2, lay.bore / 2
    assert rings["roller_0_outer_ring"] == pytest.approx(math.pi * (r_o**2 - (r_o - t) ** 2) * b, rel=1e-9)
    assert rings["roller_2_inner_ring"] == pytest.approx(math.pi * ((r_i + t) ** 2 - r_i**2) * b, rel=1e-9)
    # every outer ring's centre on the layout circle at its angle; the bearings span z_range
    for k, a in enumerate(lay.angles):
        ring = wg.loops[f"roller_{k}_outside"][0]
        assert np.allclose(ring.center, lay.center_radius * np.array([-math.sin(a), math.cos(a)]), atol=1e-12)
    bb = wg.shape.children[1].bounding_box()
    assert (bb.min.Z, bb.max.Z) == pytest.approx(lay.z_range, abs=1e-6)


def test_files_read_back(small_rollers, tmp_path):
    """STEP (re-read by OCC's reader), STL (mesh components) and DXF (circles) hold every solid."""
    from build123d import import_step

    _, _, parts = small_rollers
    wg = parts.wave_generator
    write_step(wg.shape, tmp_path / "wg.step")
    back = import_step(str(tmp_path / "wg.step"))
    assert count_solids(back) == wg.expected_solids
    assert volume(back) == pytest.approx(volume(wg.shape), rel=1e-6)
    write_stl(wg.shape, tmp_path / "wg.stl", 0.01, math.radians(11.5))
    mesh = load_mesh(tmp_path / "wg.stl")
    check_mesh("wave_generator", mesh, volume(wg.shape), per_solid=True)
    # the rollers read back from the STL: the mid-plane section holds each outer ring's outside circle, all round
    lay = roller_layout(small_rollers[0])
    pts = section_points(mesh, (lay.z_range[0] + lay.z_range[1]) / 2)
    found = 0
    for c in lay.centers():
        d = np.linalg.norm(pts - c, axis=1)
        ring = pts[np.abs(d - lay.roller_radius) < 0.01]
        angles = np.sort(np.arctan2(ring[:, 1] - c[1], ring[:, 0] - c[0]))
        found += bool(len(ring)) and float(np.max(np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]])))) < 0.2
    assert found == lay.count
    counts = write_dxf(wg, tmp_path / "wg.dxf")
    assert counts == {"CIRCLE": 2 * 4 + 2}


def test_3d_check_rollers_in_contact_no_interference(small_rollers):
    d, ps, parts = small_rollers
    field = field_for_design(d)
    assert isinstance(field.deformation, RollerDeformation)
    angles = [0.0, 1.2, 45.0]
    res = interference_3d(d, parts, angles_deg=angles, ps=ps)
    assert res["wave_generator_type"] == "rollers" and res["deformation"]["model"].startswith("rollers")
    assert not any(res["wave_generator_interference"]), interference_findings(res)
    assert res["wave_generator_coverage"] == [1.0] * len(angles)  # every roller touches the bore
    assert max(res["wave_generator_max_depth_um"]) < 1e-3
    check_interference_3d(res)


def test_3d_check_controls(small_rollers):
    """A roller 0.05 mm too large is flagged as interference; rollers 0.05 mm short of the bore as no contact."""
    d, ps, parts = small_rollers
    wg = parts.wave_generator
    for grow, what in ((0.05, "interference"), (-0.05, "contact")):
        loops = dict(wg.loops)
        ring = loops["roller_1_outside"][0]
        loops["roller_1_outside"] = [dataclasses.replace(ring, radius=ring.radius + grow)]
        bad = dataclasses.replace(parts, wave_generator=dataclasses.replace(wg, loops=loops))
        res = interference_3d(d, bad, angles_deg=[0.0], ps=ps)
        found = interference_findings(res)
        if what == "interference":
            assert res["wave_generator_interference"] == [True]
            assert 40 < res["wave_generator_max_depth_um"][0] < 60
        else:
            assert res["wave_generator_contact"] == [False] and res["wave_generator_coverage"] == [0.75]
        assert found



def test_printed_ring_between_rollers_and_bore(small_rollers):
    """ring_thickness > 0: a ruled printed ring whose outside is the coned bore; it covers the bore, no overlap."""
    _, ps, parts = small_rollers
    d = small(ring_thickness=0.8)
    wg = build_roller_wave_generator(d)
    ring = next(c for c in wg.shape.children if c.label == "printed_ring")
    assert is_valid(wg.shape) and count_solids(wg.shape) == 1 + 2 * 4 + 1
    lay = roller_layout(d)
    assert lay.contact_offset == pytest.approx(d.dimensions.flexspline.rim_thickness / 2 + 0.8)
    # its volume: the ruled band of thickness 0.8 on the deformed bore's perimeter (2 pi r_bore, inextensible)
    r_b = d.dimensions.flexspline.rim_bore_radius
    band = 2 * math.pi * (r_b - 0.4) * 0.8 * (lay.z_range[1] - lay.z_range[0])
    assert volume(ring) == pytest.approx(band, rel=2e-3)
    res = interference_3d(d, dataclasses.replace(parts, wave_generator=wg), angles_deg=[0.0], ps=ps)
    assert res["wave_generator_contact_rule"].startswith("bore coverage")
    assert res["wave_generator_interference"] == [False] and res["wave_generator_contact"] == [True]
