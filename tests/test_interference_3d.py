"""3D interference of the deformed drive: the default design; local-bump, shrink, pulled-apart and over-deformed
controls; closed forms and the 2D meshing analysis as oracles."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from manifold3d import Manifold

from gearcad.cad import DriveParts
from gearcad.cad.flexspline import build_flexspline
from gearcad.cad.rigid_spline import build_rigid_spline
from gearcad.cad.wave_generator import build_wave_generator
from gearcad.checks import CheckError
from gearcad.checks.folder import deformed_rim_volume
from gearcad.checks.interference_3d import (
    MeshSettings,
    build_meshes,
    check_interference_3d,
    interference_3d,
    interference_findings,
    prism,
    rigid_section,
)
from gearcad.design import DriveDesign, DriveInputs, RigidInputs
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.kinematics import field_for_design, tooth_phase, tooth_poses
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
    # a fixed allowance of 0.002 m leaves the ~3 um rear-face overlap the tests below measure ("auto" removes it).
    # It was 0.01 m (the former default) while the tip edges were sharp: the overlap was the flexspline's tip
    # corner on the rigid tip arc, and the rounded tip edge (flexspline.tip_edge_radius) opens it to +0.9 um; at
    # 0.004 m the overlap (2.1 um of backlash) is 0.94 um deep in 3D
    return _parts(DriveDesign(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102),
                              rigid=RigidInputs(flank_allowance=0.002)))


@pytest.fixture(scope="module")
def default_meshes(default_drive):
    d, _, parts = default_drive
    return build_meshes(d, parts, MeshSettings(), field_for_design(d))


@pytest.fixture(scope="module")
def default_result(default_drive, default_meshes):
    d, ps, parts = default_drive
    cycle = 360.0 / d.z_c
    return interference_3d(d, parts, angles_deg=[0.0, cycle / 3, 2 * cycle / 3], ps=ps, meshes=default_meshes)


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
    dev = r["mesh"]["deviation_depth_mm"]
    assert len(r["angles_deg"]) == 3
    for i in range(3):
        # no lens deeper than the meshes' own deviation could make, in any region ...
        assert not r["interference"][i] and r["interfering_regions"][i] == 0
        assert r["max_depth_um"][i] <= 1000 * dev["rigid_spline"]
        # ... and yet touching: teeth in contact, as many as the 2D analysis finds in each section
        assert r["contact"][i] and r["teeth_in_contact"][i] >= 2
        for name, n3 in r["teeth_in_contact_sections"][i].items():
            assert abs(n3 - r["teeth_in_contact_2d"][i][name]) <= 1, (i, name, r["teeth_in_contact_2d"][i])
        assert r["min_gap_mm"][i] is not None and r["min_gap_mm"][i] < 0.004 * d.module
        assert 0 < r["tightest_contact"][i]["backlash_um"] < 1000 * d.meshing.contact_tolerance * d.module
    check_interference_3d(r)
    assert dev["rigid_spline"] < 1e-3
    assert r["mesh"]["z_interpolation_error_mm"] < 1e-5


def test_wave_generator_fills_the_coned_bore(default_result):
    """The coned outer race and the rim bore moved by the field are one surface: no overlap, contact all round."""
    r = default_result
    for i in range(3):
        assert not r["wave_generator_interference"][i] and r["wave_generator_interfering_regions"][i] == 0
        assert r["wave_generator_max_depth_um"][i] <= 1000 * r["mesh"]["deviation_depth_mm"]["wave_generator"]
        assert r["wave_generator_coverage"][i] == 1.0 and r["wave_generator_contact"][i]
    assert r["mesh"]["deviation_depth_mm"]["wave_generator"] < 5e-5


def test_every_ball_touches_both_raceways(default_drive, default_result):
    """The balls read from the B-rep (centres, radii) against both races' groove surfaces at every angle: within
    the curves' deviation of touching, no ball in the next; the verdict rows and findings are clean."""
    from gearcad.checks.verdicts import verdicts

    d, _, parts = default_drive
    b = default_result["balls"]
    lay = d.ball_bearing
    assert b["count"] == lay.ball_count == 39 and b["diameter_mm"] == pytest.approx(4.0, abs=1e-12)
    assert b["placement_error_mm"] < 1e-9  # built where the layout puts them
    floor = b["overlap_floor_mm"]
    assert floor < 1e-4
    for race in ("inner_race", "outer_race"):
        assert max(b["max_overlap_um"][race]) <= 1000 * floor and max(b["max_gap_um"][race]) <= 1000 * floor
    assert not any(b["interference"]) and all(b["contact"])
    assert min(b["ball_ball_min_clearance_mm"]) > 0.05 * lay.ball_diameter
    rows = [r for r in verdicts({"interference_3d": default_result}) if r["check"].startswith("3D: ")]
    assert [r["passed"] for r in rows if "ball" in r["check"]] == [True, True]
    assert not [f for f in interference_findings(default_result) if "ball" in f]


@pytest.mark.parametrize("grow, flagged", [(0.05, "interference"), (-0.05, "contact")])
def test_a_ball_off_size_is_flagged(default_drive, grow, flagged):
    """Control: one ball 0.05 mm too large overlaps both raceways by 25 um (interference, named); one 0.05 mm too
    small leaves 25 um to each (not touching)."""
    from build123d import Compound, Location

    from gearcad.cad.raceway import ball_solids
    from gearcad.checks.ball_contact import ball_contacts, ball_findings

    d, _, parts = default_drive
    wg = parts.wave_generator
    children = []
    for c in wg.shape.children:  # copies: a new Compound takes its children away from the fixture's
        copy = c.moved(Location())
        copy.label, copy.color = c.label, c.color
        children.append(copy)
    i = [c.label for c in children].index("ball_13")
    c = children[i].center()
    odd = ball_solids(np.array([[c.X, c.Y, c.Z]]), d.ball_bearing.ball_diameter + grow)[0]
    odd.label = "ball_13"
    children[i] = odd
    edited = dataclasses.replace(wg, shape=Compound(children=children))
    r = ball_contacts(d, edited, [0.0, 7.0], field_for_design(d).deformation, 0.01 * d.module)
    if flagged == "interference":
        assert r["interference"] == [True, True] and r["worst"][0]["ball"] == "ball_13"
        for race in ("inner_race", "outer_race"):
            assert r["max_overlap_um"][race][0] == pytest.approx(25.0, abs=0.1)
        assert "ball ball_13 overlaps" in ball_findings(r)[0]
    else:
        assert r["interference"] == [False, False] and r["contact"] == [False, False]
        assert max(r["max_gap_um"]["inner_race"]) == pytest.approx(25.0, abs=0.1)
        assert "ball ball_13 is 25.0" in ball_findings(r)[0]


def test_prismatic_wave_generator_is_flagged_with_the_coning_wedge(default_drive):
    """Control: a wave generator at the full w0 over its width (no coning) in the coned cup overlaps by the wedge.

    Deepest at its rear edge on the major axis: (1 - z_rear / L) w0, the bore's coning there.
    """
    d, _, parts = default_drive
    f = d.dimensions.flexspline
    prismatic = DriveParts(parts.flexspline, parts.rigid_spline, None, build_wave_generator(d, coning=False))
    r = interference_3d(d, prismatic, angles_deg=[0.0, 7.0], min_gap=False)
    z_rear = parts.wave_generator.info["z_range_mm"][0]
    for i in range(2):
        w = r["wave_generator_worst"][i]
        assert w["depth_um"] == pytest.approx(1000 * (1 - z_rear / f.length) * d.w0, rel=0.02)
        assert w["z_mm"] == pytest.approx(z_rear, abs=1e-6)
        assert abs(w["from_major_axis_deg"]) < 1.0
    assert all(r["wave_generator_interference"])
    with pytest.raises(Exception, match="wave generator with the flexspline bore"):
        check_interference_3d(r)


def _foot_and_normal(ring: np.ndarray, p: np.ndarray, outward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of a closed polygon nearest to ``p`` and the polygon's unit normal there, on ``outward``'s side."""
    a, b = ring, np.roll(ring, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    foot = a + t[:, None] * ab
    k = int(np.argmin(np.linalg.norm(foot - p, axis=1)))
    n = np.array([-ab[k, 1], ab[k, 0]]) / np.linalg.norm(ab[k])
    return foot[k], n if n @ outward > 0 else -n


def _bump(foot: np.ndarray, normal: np.ndarray, z: float, height: float = 0.010, size: float = 0.2) -> Manifold:
    """A box ``size`` x ``size`` (tangential x axial) standing ``height`` proud of a surface, half as deep inside."""
    depth = 1.5 * height
    box = Manifold.cube((size, depth, size), True)  # local y along the normal
    centre = foot + normal * (height - 0.5 * depth)
    turn = math.degrees(math.atan2(normal[1], normal[0])) - 90.0
    return box.rotate((0.0, 0.0, turn)).translate((float(centre[0]), float(centre[1]), float(z)))


def test_local_bump_on_either_mate_is_flagged_with_its_location(default_drive, default_meshes, default_result):
    """Control: 10 um over 0.2 x 0.2 mm, where the rigid spline touches a tooth and on the wave generator's race.

    Over one tooth (or one sector) in one 0.1 mm slice, the verdict cannot be diluted by the contact elsewhere.
    """
    d, ps, parts = default_drive
    M = default_meshes
    tight = default_result["tightest_contact"][0]  # at 0 deg
    sec = rigid_section(parts.rigid_spline, MeshSettings())[-1]
    p = np.array([tight["x_mm"], tight["y_mm"]])
    # the lens centre is inside the rigid material, so its nearest surface point is outward from it
    foot, n = _foot_and_normal(sec, p, _foot_and_normal(sec, p, np.ones(2))[0] - p)
    # 0.15 mm into the face from the contact: the tightest contact is at the front face since the tip edges are
    # rounded (it was at the rear, where + 0.15 mm was inside the face; at the front it put the bump beyond it)
    face_end = d.dimensions.flexspline.length
    z = tight["z_mm"] + (0.15 if tight["z_mm"] + 0.25 <= face_end else -0.15)
    bumped = dataclasses.replace(M, mates={**M.mates, "rigid_spline": M.mates["rigid_spline"] + _bump(foot, n, z)})
    r = interference_3d(d, parts, angles_deg=[0.0], ps=ps, meshes=bumped, min_gap=False)
    w = r["worst"][0]
    assert r["interference"] == [True]
    # 10 um proud, less the gap the tooth had there (normal gap: less than its backlash)
    assert 10.0 - tight["backlash_um"] - 0.5 < w["depth_um"] <= 10.1
    assert w["tooth"] == tight["tooth"] and abs(w["z_mm"] - z) <= 0.1 + 1e-9
    assert w["from_major_axis_deg"] == pytest.approx(tight["from_major_axis_deg"], abs=0.5)
    assert not r["wave_generator_interference"][0]
    assert f"tooth {tight['tooth']}" in interference_findings(r)[0]

    # the wave generator, 30 deg from the major axis, in the middle of its width
    wz = parts.wave_generator.info["z_range_mm"]
    zb, a = 0.5 * (wz[0] + wz[1]), math.radians(30.0)
    u = np.array([-math.sin(a), math.cos(a)])
    rings = M.mates["wave_generator"].slice(zb).to_polygons()
    outside = max(rings, key=lambda c: float(np.hypot(c[:, 0], c[:, 1]).max()))
    hit = shapely.LineString([(0.0, 0.0), tuple(200.0 * u)]).intersection(shapely.LinearRing(outside))
    foot, n = _foot_and_normal(outside, np.asarray(hit.coords)[0], u)
    bumped = dataclasses.replace(M, mates={**M.mates, "wave_generator": M.mates["wave_generator"] + _bump(foot, n, zb)})
    r = interference_3d(d, parts, angles_deg=[0.0], ps=ps, meshes=bumped, min_gap=False)
    w = r["wave_generator_worst"][0]
    assert r["wave_generator_interference"] == [True] and r["interference"] == [False]
    # radial depth: the box's outer corners stand ~0.7 um further out along the radius than along the race normal
    assert w["depth_um"] == pytest.approx(10.0, abs=1.0)
    assert w["from_major_axis_deg"] == pytest.approx(30.0, abs=0.5)
    assert abs(w["z_mm"] - zb) <= 0.1 + 1e-9
    assert any("wave generator" in f and "30." in f for f in interference_findings(r))


def test_uniform_shrink_of_either_mate_is_not_flagged(default_drive, default_meshes):
    """Control: both mates 2 um smaller all over: no interference anywhere; the bore is still touched all round."""
    d, ps, parts = default_drive
    M = default_meshes
    settings = MeshSettings()
    reach = d.rigid_root_radius + 2.0 * d.module
    rigid = prism(rigid_section(parts.rigid_spline, settings, reach), *parts.rigid_spline.info["z_range_mm"],
                  offset=-0.002)
    r_out = M.bore_radius
    k = (r_out - 0.002) / r_out
    shrunk = dataclasses.replace(M, mates={"rigid_spline": rigid,
                                           "wave_generator": M.mates["wave_generator"].scale((k, k, 1))})
    r = interference_3d(d, parts, angles_deg=[0.0, 7.0], ps=ps, meshes=shrunk, min_gap=False)
    assert r["interference"] == [False, False] and r["wave_generator_interference"] == [False, False]
    assert r["wave_generator_coverage"] == [1.0, 1.0]
    assert max(r["max_depth_um"] + r["wave_generator_max_depth_um"]) < 0.5


def test_pulled_apart_no_contact(small_drive):
    d, _, parts = small_drive
    shift = (0.0, 0.0, d.dimensions.flexspline.face_width + 1.0)
    r = interference_3d(d, parts, angles_deg=[0.0], rigid_shift=shift, min_gap=False)
    assert r["volume_mm3"] == [0.0] and r["teeth_in_contact"] == [0]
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
    # 0.5 w0 too deep at the major axis of the front face, the tip going into the rigid root by about that
    assert r["worst"][0]["depth_um"] > 100 and abs(r["worst"][0]["from_major_axis_deg"]) < 5
    with pytest.raises(Exception, match="3D interference"):
        check_interference_3d(r)


def test_small_design_rear_face_overlap_matches_2d(small_drive):
    """100/102 teeth: the 2D analysis finds a ~3 um overlap at the rear face, ~61 deg from the major axis.

    So does the 3D check, with about the volume the 2D overlap areas integrate to.
    """
    d, ps, parts = small_drive
    field = field_for_design(d)
    r = interference_3d(d, parts, angles_deg=[0.0], min_gap=False)
    f = d.dimensions.flexspline
    zs = np.linspace(f.length - f.face_width, f.length - f.face_width + 0.6, 61)
    model = MeshingModel(ps.flexspline, ps.rigid_fitted, field.deformation, d.z_f, d.z_c, d.rigid_pitch_radius)
    sweeps = [analyse_meshing(model.with_deformation(field.deformation.scaled(z / f.length)), np.array([0.0]), 1e-3,
                              1e-6) for z in zs]
    areas = [float(sw.area.sum()) for sw in sweeps]
    v2d = float(np.trapezoid(areas, zs))
    assert areas[0] > 0 and areas[-1] == 0  # 2D: only the rear end of the face overlaps
    assert r["interference"] == [True]
    # um-deep, near the mesh noise (2D: 4.48e-5 mm^3)
    assert r["volume_mm3"][0] == pytest.approx(v2d, rel=0.25)
    # where the 2D analysis has it (2D: 3.1 um of backlash overlap, 61.2 deg from the major axis, 0.28 mm into the
    # face)
    tooth = int(np.nanargmin(sweeps[0].backlash[0]))
    w = r["worst"][0]
    assert w["nearest_section"] == "rear" and w["z_mm"] < zs[-1]
    assert abs(w["from_major_axis_deg"]) == pytest.approx(abs(math.degrees(sweeps[0].from_major_axis[0, tooth])),
                                                          abs=1.0)
    assert 1.0 < w["depth_um"] < 5.0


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
    # `gearcad check`'s expectation from the design (the profile, not the sketch, moved by the field) holds the
    # solid within its bound (twice the sketch tolerance over the thin rim's walls: 3e-4 of its volume here), and
    # the bound sees the rim's volume 1e-3 off (control)
    expected = deformed_rim_volume(d, ps, omega)
    expected.check("flexspline_deformed", info["volume_mm3"])
    assert expected.tolerance_mm3 < 5e-4 * expected.volume_mm3
    with pytest.raises(CheckError, match="flexspline_deformed: volume .* differs from the design's"):
        expected.check("flexspline_deformed", info["volume_mm3"] * (1 + 1e-3))
    rim = step_summary(str(tmp_path / "step" / "flexspline_deformed.step"))
    check_step("flexspline_deformed", rim, info["volume_mm3"], 1, label="flexspline_deformed")
    asm = step_summary(str(tmp_path / "step" / "assembly_deformed.step"))
    total = info["volume_mm3"] + _volume(parts.rigid_spline) + _volume(parts.wave_generator)
    solids = 1 + parts.rigid_spline.expected_solids + parts.wave_generator.expected_solids  # the balls are solids
    check_step("assembly_deformed", asm, total, solids,
               children=["flexspline_deformed", "rigid_spline", "wave_generator"])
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


def test_as_built_is_implied_without_printed_overlap_and_measured_with_it(default_drive):
    """Printed parts: no overlap as printed implies none as built (no second sweep); an overlap as printed is
    measured again on the drawn outlines (control: a 0.05 mm over-size on the default m 0.5 drive overlaps as
    printed, the drawing does not)."""
    d, _, parts = default_drive
    printed = dataclasses.replace(d, flexspline=dataclasses.replace(d.flexspline, print_clearance=1e-6),
                                  rigid=dataclasses.replace(d.rigid, print_clearance=1e-6))
    tiny = dataclasses.replace(printed, print=dataclasses.replace(printed.print, oversize=1e-6))
    r = interference_3d(tiny, parts, angles_deg=[0.0], min_gap=False)
    assert r["as_built"]["implied"] and r["as_built"]["interference"] == r["interference"] == [False]
    fat = dataclasses.replace(printed, print=dataclasses.replace(printed.print, oversize=0.05))
    r = interference_3d(fat, parts, angles_deg=[0.0], min_gap=False)
    assert r["interference"] == [True] and r["print_oversize_mm"] == {"flexspline": 0.05, "rigid_spline": 0.05}
    assert r["as_built"]["implied"] is None and r["as_built"]["interference"] == [False]
    assert r["as_built"]["max_depth_um"][0] < r["max_depth_um"][0]
