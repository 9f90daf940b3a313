"""3D interference of the deformed drive: the default design, pulled-apart and over-deformed controls, 2D oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearcad.cad import DriveParts
from gearcad.cad.flexspline import build_flexspline
from gearcad.cad.rigid_spline import build_rigid_spline
from gearcad.cad.wave_generator import build_wave_generator
from gearcad.checks.interference_3d import check_interference_3d, field_for_design, interference_3d
from gearcad.design import DriveDesign, DriveInputs
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.kinematics import tooth_phase, tooth_poses
from gearcad.geometry.meshing import MeshingModel, analyse_meshing

pytestmark = pytest.mark.cad


def _parts(design):
    ps = compute_profiles(design)
    parts = DriveParts(build_flexspline(design, ps.flexspline), build_rigid_spline(design, ps), None,
                       build_wave_generator(design))
    return design, ps, parts


@pytest.fixture(scope="module")
def default_drive():
    return _parts(DriveDesign())


@pytest.fixture(scope="module")
def small_drive():
    return _parts(DriveDesign(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102)))


@pytest.fixture(scope="module")
def default_result(default_drive):
    d, _, parts = default_drive
    cycle = 360.0 / d.z_c
    return interference_3d(d, parts, angles_deg=[0.0, cycle / 3, 2 * cycle / 3])


def _volume_2d(design, ps, field, omega: float, sections: int) -> float:
    """Interference volume from the 2D analysis: per-section overlap area summed over teeth, integrated over z."""
    f = design.dimensions.flexspline
    model = MeshingModel(ps.flexspline, ps.rigid_fitted, field.deformation, design.z_f, design.z_c,
                         design.rigid_pitch_radius)
    zs = np.linspace(f.length - f.face_width, f.length, sections)
    areas = []
    for z in zs:
        s = float(field.scale(np.array([z]))[0])
        res = analyse_meshing(model.with_deformation(field.deformation.scaled(s)), np.array([omega]), 1e-3, 1e-6)
        areas.append(float(res.area.sum()))
    return float(np.trapezoid(areas, zs))


def test_field_is_the_2d_tooth_pose_model(small_drive):
    d, ps, _ = small_drive
    field = field_for_design(d)
    omega = 0.013
    pts = ps.flexspline.sample(200).points
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > d.flexspline_root_radius + field.blend]  # rigid-tooth region
    j = 7
    a = 2 * np.pi * j / d.z_f
    ca, sa = math.cos(a), math.sin(a)
    tooth_j = np.column_stack([ca * pts[:, 0] - sa * pts[:, 1], sa * pts[:, 0] + ca * pts[:, 1]])
    L = d.dimensions.flexspline.length
    got = field.apply(np.column_stack([tooth_j, np.full(len(pts), L)]), omega)[:, :2]
    P = tooth_poses(field.deformation, np.array([tooth_phase(omega, j, d.z_f, d.z_c)]), np.array([omega]), 0.0)
    np.testing.assert_allclose(got, P.apply(pts)[0], atol=1e-12)
    # coning: at the rear face the same tooth moves with the deformation scaled by z / L
    z = L - d.dimensions.flexspline.face_width
    got = field.apply(np.column_stack([tooth_j, np.full(len(pts), z)]), omega)[:, :2]
    P = tooth_poses(field.deformation.scaled(z / L), np.array([tooth_phase(omega, j, d.z_f, d.z_c)]),
                    np.array([omega]), 0.0)
    np.testing.assert_allclose(got, P.apply(pts)[0], atol=1e-12)
    # the rim below the teeth keeps its distance from the deformed neutral line (Kirchhoff, inextensible)
    r_b = d.dimensions.flexspline.rim_bore_radius
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    bore = field.apply(np.column_stack([-r_b * np.sin(t), r_b * np.cos(t), np.full(len(t), L)]), 0.0)[:, :2]
    st = field.deformation.state(t)
    off = bore - st.points
    n = np.stack([-np.sin(st.theta + st.mu), np.cos(st.theta + st.mu)], axis=-1)
    np.testing.assert_allclose(np.einsum("ij,ij->i", off, n), r_b - field.deformation.r_m, atol=1e-12)
    np.testing.assert_allclose(n[:, 0] * off[:, 1] - n[:, 1] * off[:, 0], 0.0, atol=1e-12)


def test_default_design_no_interference_and_contact(default_drive, default_result):
    d, _, _ = default_drive
    r = default_result
    assert len(r["angles_deg"]) == 3
    for i in range(3):
        # no overlap beyond what the mesh deviation could create ...
        assert r["volume_mm3"][i] <= r["threshold_mm3"][i] + 1e-12
        assert not r["interference"][i]
        # ... and yet touching: the dilated rim overlaps, the meshes come within a few um
        assert r["contact"][i]
        assert r["contact_volume_mm3"][i] > 1e-4 > 100 * r["threshold_mm3"][i]
        assert r["min_gap_mm"][i] is not None and r["min_gap_mm"][i] < 0.004 * d.module
        assert r["seconds"][i] < 60.0  # sanity only; timing is the benchmark's job
    check_interference_3d(r)
    assert r["mesh"]["deviation_depth_mm"]["rigid_spline"] < 1e-3
    assert r["mesh"]["z_interpolation_error_mm"] < 1e-5


def test_wave_generator_fills_the_coned_bore(default_drive, default_result):
    """The coned outer race and the rim bore moved by the field are one surface: no overlap, contact all round."""
    d, _, parts = default_drive
    f = d.dimensions.flexspline
    r = default_result
    area = 2 * math.pi * f.rim_bore_radius * parts.wave_generator.info["width_mm"]
    for i in range(3):
        assert not r["wave_generator_interference"][i] and r["wave_generator_contact"][i]
        # dilating the rim by t overlaps the whole bore: t * area (the race touches everywhere, rear to front)
        assert r["wave_generator_contact_volume_mm3"][i] == pytest.approx(
            r["wave_generator_contact_tolerance_mm"] * area, rel=0.005)
    assert r["mesh"]["deviation_depth_mm"]["wave_generator"] < 5e-5


def test_prismatic_wave_generator_is_flagged_with_the_coning_wedge(default_drive):
    """Control: a wave generator at the full w0 over its width (no coning) in the coned cup overlaps by the wedge."""
    d, _, parts = default_drive
    f = d.dimensions.flexspline
    prismatic = DriveParts(parts.flexspline, parts.rigid_spline, None, build_wave_generator(d, coning=False))
    r = interference_3d(d, prismatic, angles_deg=[0.0, 7.0], min_gap=False)
    # first order: overlap depth (1 - z/L) w0 max(cos 2 phi, 0) over the bore, the WG spanning the face width
    wedge = f.rim_bore_radius * d.w0 * 2.0 * f.face_width**2 / (2.0 * f.length)
    for i in range(2):
        assert r["wave_generator_volume_mm3"][i] == pytest.approx(wedge, rel=0.03)
        assert r["wave_generator_volume_mm3"][i] > 100 * r["wave_generator_threshold_mm3"][i]
    assert all(r["wave_generator_interference"])
    with pytest.raises(Exception, match="wave generator with the flexspline bore"):
        check_interference_3d(r)


def test_pulled_apart_no_contact(small_drive):
    d, _, parts = small_drive
    shift = (0.0, 0.0, d.dimensions.flexspline.face_width + 1.0)
    r = interference_3d(d, parts, angles_deg=[0.0], rigid_shift=shift, min_gap=False)
    assert r["volume_mm3"] == [0.0] and r["contact_volume_mm3"] == [0.0]
    assert r["contact"] == [False] and r["interference"] == [False]
    with pytest.raises(Exception, match="no 3D contact"):
        check_interference_3d(r)


def test_overdeformed_design_interferes_like_the_2d_model(small_drive):
    d, ps, parts = small_drive
    field = field_for_design(d).with_factor(1.5)
    r = interference_3d(d, parts, angles_deg=[0.0], field=field, min_gap=False)
    v2d = _volume_2d(d, ps, field, 0.0, 9)
    assert r["interference"] == [True]
    assert r["volume_mm3"][0] > 1.0  # mm^3: w0 50 % too large drives the teeth ~0.25 mm too deep
    assert r["volume_mm3"][0] == pytest.approx(v2d, rel=0.02)  # measured: 27.20 (3D) vs 27.24 mm^3 (2D)
    with pytest.raises(Exception, match="3D interference"):
        check_interference_3d(r)


def test_small_design_rear_face_overlap_matches_2d(small_drive):
    """100/102 teeth: the 2D analysis finds a ~3 um overlap at the rear face, ~65 deg from the major axis.

    So does the 3D check, with about the volume the 2D overlap areas integrate to.
    """
    d, ps, parts = small_drive
    field = field_for_design(d)
    r = interference_3d(d, parts, angles_deg=[0.0], min_gap=False)
    f = d.dimensions.flexspline
    zs = np.linspace(f.length - f.face_width, f.length - f.face_width + 0.6, 61)
    model = MeshingModel(ps.flexspline, ps.rigid_fitted, field.deformation, d.z_f, d.z_c, d.rigid_pitch_radius)
    areas = [float(analyse_meshing(model.with_deformation(field.deformation.scaled(z / f.length)),
                                   np.array([0.0]), 1e-3, 1e-6).area.sum()) for z in zs]
    v2d = float(np.trapezoid(areas, zs))
    assert areas[0] > 0 and areas[-1] == 0  # 2D: only the rear end of the face overlaps
    assert r["interference"] == [True]
    # measured 1.65e-5 (3D) vs 1.90e-5 mm^3 (2D): um-deep, near the mesh noise
    assert r["volume_mm3"][0] == pytest.approx(v2d, rel=0.25)


def test_deformed_rim_step(small_drive, tmp_path):
    from gearcad.cad.deformed import write_deformed
    from gearcad.checks.step import check_step, step_summary

    d, ps, parts = small_drive
    omega = math.radians(7.0)
    info = write_deformed(ps, parts, tmp_path, omega)
    assert info["valid"] and info["solids"] == 1
    assert info["spline_deviation_mm"] <= 1.01 * info["spline_tolerance_mm"]
    # the solid is what its sections predict; inextensible rim: the volume is kept to first order in w0 / r
    assert info["volume_mm3"] == pytest.approx(info["section_volume_mm3"], rel=2e-5)
    assert info["volume_mm3"] == pytest.approx(info["undeformed_volume_mm3"], rel=5e-4)
    assert info["volume_mm3"] != pytest.approx(info["undeformed_volume_mm3"], rel=1e-9)  # it did move
    rim = step_summary(str(tmp_path / "step" / "flexspline_deformed.step"))
    check_step("flexspline_deformed", rim, info["volume_mm3"], 1, label="flexspline_deformed")
    asm = step_summary(str(tmp_path / "step" / "assembly_deformed.step"))
    total = info["volume_mm3"] + _volume(parts.rigid_spline) + _volume(parts.wave_generator)
    check_step("assembly_deformed", asm, total, 5, children=["flexspline_deformed", "rigid_spline", "wave_generator"])
    # the rim is deformed and coned: along the major axis (turned by omega) the front face reaches w0 further
    # out than round; across the minor axis the widest section is the rear one, pulled in by only (L - b) / L w0
    bb = _box(tmp_path / "step" / "flexspline_deformed.step", omega)
    r_tip = float(np.hypot(*ps.flexspline.sample(200).points.T).max())
    assert bb[0] == pytest.approx(2 * (r_tip + d.w0), abs=0.02 * d.module)  # major axis
    f = d.dimensions.flexspline
    assert bb[1] == pytest.approx(2 * (r_tip - (f.length - f.face_width) / f.length * d.w0), abs=0.02 * d.module)


def _box(path, omega: float) -> tuple[float, float]:
    """Extent of a STEP solid along the turned major axis and along the minor axis (mm)."""
    from build123d import Axis, import_step

    shape = import_step(str(path)).rotate(Axis.Z, -math.degrees(omega))
    bb = shape.bounding_box()
    return bb.size.Y, bb.size.X


def _volume(part) -> float:
    from gearcad.cad.solids import volume

    return volume(part.shape)
