"""Wave-generator kinematics, the kinematic conjugate and the CTC flexspline: proofs by independent oracles."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

from gearcad.design import DriveDesign, DriveInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import compute_profiles, conjugate_pair
from gearcad.geometry.ctc_flexspline import CTCFlexspline
from gearcad.geometry.curves import Profile, polyline_distance
from gearcad.geometry.envelope import ToothMotion, compare_profiles, envelope_diagnostics, kinematic_rigid_profile
from gearcad.geometry.kinematics import (
    CosineDeformation,
    EllipticalDeformation,
    FourierDeformation,
    deformation_for_design,
    output_rotation,
    tooth_phase,
    tooth_poses,
)
from gearcad.geometry.rack import CTCRack

R_M, W0 = 40.0, 0.5
MODELS = [CosineDeformation(R_M, W0), EllipticalDeformation(R_M, W0),
          FourierDeformation(R_M, {2: W0, 4: -0.04, 6: 0.01})]


def _arc_length(d, phi0: float, phi1: float, n: int = 50001) -> float:
    pts = d.state(np.linspace(phi0, phi1, n)).points
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


@pytest.fixture(scope="module")
def drive100():
    d = DriveDesign(drive=DriveInputs(flexspline_teeth=100, rigid_teeth=102))
    return d, compute_profiles(d)


# --- deformation -------------------------------------------------------------


def test_ellipse_semi_axes_and_perimeter():
    e = EllipticalDeformation(R_M, W0)
    assert e.a == pytest.approx(R_M + W0, abs=1e-12)
    # Ramanujan's second approximation, independent of scipy's elliptic integral (error ~ h^5)
    h = ((e.a - e.b) / (e.a + e.b)) ** 2
    ramanujan = math.pi * (e.a + e.b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h)))
    assert ramanujan == pytest.approx(2 * math.pi * R_M, rel=1e-12)
    # the minor axis moves in by slightly more than w0 (second order)
    assert R_M - W0 - 0.01 < e.b < R_M - W0
    assert e.state(np.array([0.0, np.pi / 2])).w == pytest.approx([W0, e.b - R_M], abs=1e-12)


def test_ellipse_is_inextensible():
    """Arc length of the deformed neutral line between material points equals r_m * delta phi."""
    e = EllipticalDeformation(R_M, W0)
    for phi1 in (0.3, 1.0, np.pi / 2, 2.5, 2 * np.pi):
        assert _arc_length(e, 0.0, phi1) == pytest.approx(R_M * phi1, rel=2e-9)


def test_fourier_is_inextensible_to_first_order():
    """The linear model's perimeter excess is the second-order value pi sum w_n^2 (n^2-2) / (2 r_m)."""
    for d in (MODELS[0], MODELS[2]):
        excess = _arc_length(d, 0.0, 2 * np.pi) - 2 * np.pi * R_M
        assert excess == pytest.approx(d.perimeter_error(), rel=0.02)
        assert abs(excess) < 0.02 * 2 * np.pi * W0  # second order: far below the first-order amplitude
    # the classic two-wave displacements
    phi = np.linspace(-3, 3, 31)
    st = MODELS[0].state(phi)
    assert st.w == pytest.approx(W0 * np.cos(2 * phi), abs=1e-14)
    assert st.v == pytest.approx(-W0 / 2 * np.sin(2 * phi), abs=1e-12)


@pytest.mark.parametrize("d", MODELS, ids=lambda d: d.name)
def test_tooth_axis_is_normal_to_the_neutral_line(d):
    """The axis turn mu makes the tooth perpendicular to the (numerically differentiated) neutral line."""
    phi = np.linspace(-np.pi, np.pi, 73)
    h = 1e-6
    tangent = d.state(phi + h).points - d.state(phi - h).points
    st = d.state(phi)
    axis_angle = st.theta + st.mu  # from +y, counter-clockwise
    axis = np.stack([-np.sin(axis_angle), np.cos(axis_angle)], axis=-1)
    cos = np.einsum("ij,ij->i", axis, tangent) / np.linalg.norm(tangent, axis=1)
    assert np.max(np.abs(cos)) < 1e-8
    # ... and equals the linear theory's mu = -(1/r_m) dw/dphi to higher order
    dw = (d.state(phi + h).w - d.state(phi - h).w) / (2 * h)
    assert np.max(np.abs(st.mu + dw / R_M)) < 20 * (W0 / R_M) ** 2 * (4 * W0 / R_M)
    # sign: behind the major axis (phi > 0 small) the radius falls, the axis leans forward (mu > 0)
    assert d.state(np.array([0.3])).mu[0] > 0


@pytest.mark.parametrize("d", MODELS, ids=lambda d: d.name)
def test_deformation_symmetry(d):
    phi = np.linspace(0.01, 3.0, 20)
    a, b = d.state(phi), d.state(-phi)
    assert a.w == pytest.approx(b.w, abs=1e-12)
    assert a.v == pytest.approx(-b.v, abs=1e-12)
    assert a.mu == pytest.approx(-b.mu, abs=1e-12)
    # poses: tooth at -phi is the mirror image of the tooth at +phi (frozen wave generator at 0)
    pa, pb = tooth_poses(d, phi, 0.0, 0.0), tooth_poses(d, -phi, 0.0, 0.0)
    pts = np.array([[0.3, R_M + 0.2], [-0.1, R_M - 1.0]])
    xa, xb = pa.apply(pts), pb.apply(pts * [-1, 1])
    assert xa == pytest.approx(xb * [-1, 1], abs=1e-12)


def test_pose_derivatives_match_finite_differences():
    d = MODELS[1]
    k = 100 / 102
    phi, h = np.linspace(-1.2, 1.2, 9), 1e-6
    P = tooth_poses(d, phi, -k * phi, -k)
    Pp, Pm = tooth_poses(d, phi + h, -k * (phi + h), -k), tooth_poses(d, phi - h, -k * (phi - h), -k)
    assert P.dangle == pytest.approx((Pp.angle - Pm.angle) / (2 * h), abs=1e-7)
    assert P.doffset == pytest.approx((Pp.offset - Pm.offset) / (2 * h), abs=1e-6)


def test_drive_kinematics_both_modes():
    z_f, z_c = 160, 162
    omega = np.linspace(-3.0, 7.0, 11)
    # rigid spline fixed: the material angle of tooth j in the rigid frame turns with the flexspline
    for j in (0, 7, 100):
        body = tooth_phase(omega, j, z_f, z_c) + omega - 2 * np.pi * j / z_f
        assert body == pytest.approx(output_rotation(omega, z_f, z_c, "rigid"), abs=1e-12)
    # one wave-generator turn: the flexspline goes back by two teeth
    assert output_rotation(2 * np.pi, z_f, z_c, "rigid") == pytest.approx(-2 * 2 * np.pi / z_f)
    assert 2 * np.pi / output_rotation(2 * np.pi, z_f, z_c, "rigid") == pytest.approx(DriveDesign().ratio_rigid_fixed)
    # flexspline fixed: with the wave generator turned by Omega the rigid spline turns by gamma and the
    # relative angle is Omega - gamma; the flexspline material must then stand still (phi + Omega const)
    big = np.linspace(0.0, 10.0, 7)
    gamma = output_rotation(big, z_f, z_c, "flexspline")
    phi = tooth_phase(big - gamma, 3, z_f, z_c)
    assert phi + big == pytest.approx(np.full_like(big, 2 * np.pi * 3 / z_f), abs=1e-12)
    ratio = 2 * np.pi / output_rotation(2 * np.pi, z_f, z_c, "flexspline")
    assert ratio == pytest.approx(DriveDesign().ratio_flexspline_fixed)
    # every tooth passes the major axis exactly at the centre of a rigid tooth space
    d = CosineDeformation(R_M, W0)
    for j in range(0, z_f, 17):
        om = 2 * np.pi * j / z_c  # phase 0
        assert tooth_phase(om, j, z_f, z_c) == pytest.approx(0.0, abs=1e-12)
        P = tooth_poses(d, 0.0, om, 0.0)
        axis = P.apply(np.array([[0.0, R_M]]))[0]
        assert (np.arctan2(-axis[0], axis[1]) - om + np.pi) % (2 * np.pi) - np.pi == pytest.approx(0.0, abs=1e-12)


def test_model_validation():
    with pytest.raises(DesignError):
        EllipticalDeformation(R_M, 30.0)
    with pytest.raises(DesignError):
        FourierDeformation(R_M, {0: 1.0})
    with pytest.raises(DesignError):
        deformation_for_design(DriveDesign(), model="rollers")


# --- kinematic conjugate -------------------------------------------------------


@pytest.mark.parametrize("model", ["cosine", "elliptical"])
def test_envelope_residual_and_internal_model(drive100, model):
    d, ps = drive100
    motion = ToothMotion(deformation_for_design(d, model), d.z_f, d.z_c)
    diag = envelope_diagnostics(motion, Profile("gen", ps.flexspline_generating_half), 600)
    assert diag.without_contact == 0
    assert diag.max_residual_mm_per_rad < 1e-9
    prof, _ = kinematic_rigid_profile(ps.flexspline_generating_half, motion, d.rigid_tip_radius)
    # the conjugate as generated: the part's outline has its tip edge rounded (rigid.tip_edge_radius), no conjugate
    sharp = conjugate_pair(replace(d, rigid=replace(d.rigid, tip_edge_radius=0.0))).rigid_theoretical
    cmp = compare_profiles(prof, sharp)
    # the internal-gear model is a close approximation of the deformed motion (far below the module)
    assert cmp["max_mm"] < 0.005 * d.module


def test_envelope_is_the_swept_boundary(drive100):
    """Independent oracle: union of the flexspline tooth polygon over many motion positions (shapely)."""
    d, ps = drive100
    motion = ToothMotion(deformation_for_design(d, "cosine"), d.z_f, d.z_c)
    half = Profile("gen", ps.flexspline_generating_half)
    tooth = half.mirrored_full().sample(1500).points
    below = d.flexspline_root_radius - 2.0
    poly = np.vstack([tooth, [[tooth[-1, 0], below], [tooth[0, 0], below]]])
    span = 0.1  # contact phases lie within a few degrees of the major axis
    moved = motion.poses(np.linspace(-span, span, 401)).apply(poly)
    swept = shapely.union_all(shapely.polygons(moved))
    smp = half.sample(600)
    X, _, phi = motion.envelope(smp.points, smp.normals)
    r = np.hypot(X[:, 0], X[:, 1])
    sel = (r > d.rigid_tip_radius) & (np.abs(phi) < 0.9 * span)
    assert sel.sum() > 300
    dist = shapely.distance(swept.boundary, shapely.points(X[sel]))
    assert np.max(dist) < 1e-4 * d.module
    # and the other way: the swept boundary in the working depth lies on the envelope
    b = shapely.get_coordinates(swept.exterior)
    rb = np.hypot(b[:, 0], b[:, 1])
    ang = np.arctan2(-b[:, 0], b[:, 1])
    work = ((rb > d.rigid_tip_radius + 0.05 * d.module) & (rb < d.rigid_root_radius - 0.2 * d.module)
            & (ang > 0) & (ang < np.pi / d.z_c))
    assert work.sum() > 50
    env = X[np.isfinite(X[:, 0]) & (X[:, 0] < 0)]
    env = env[np.argsort(np.hypot(env[:, 0], env[:, 1]))]
    assert np.max(polyline_distance(b[work], env)) < 1e-4 * d.module


def test_kinematic_space_is_symmetric(drive100):
    """The right flank's envelope (mirrored tooth) is the mirror image of the left flank's."""
    d, ps = drive100
    motion = ToothMotion(deformation_for_design(d, "elliptical"), d.z_f, d.z_c)
    smp = Profile("gen", ps.flexspline_generating_half).sample(300)
    left, _, pl = motion.envelope(smp.points, smp.normals)
    right, _, pr = motion.envelope(smp.points * [-1, 1], smp.normals * [-1, 1])
    assert right == pytest.approx(left * [-1, 1], abs=1e-9)
    assert pr == pytest.approx(-pl, abs=1e-9)


# --- flexspline given as CTC -----------------------------------------------------


def _ctc(z=100, m=0.5) -> CTCFlexspline:
    rack = CTCRack.from_design(m, math.radians(20), 1.3 * m, 1.4 * m, 0.8 * m, 0.9 * m, math.pi * m / 2,
                               0.25 * m, 0.25 * m)
    return CTCFlexspline.like_rack(rack, z, 0.8 * m, 0.9 * m, 1.0)


def test_ctc_flexspline_profile_is_exact_and_smooth():
    f = _ctc()
    prof = f.profile()
    segs = prof.segments
    assert [s.label for s in segs[:5]] == ["land", "root_arc", "line", "tip_arc", "land"]
    assert all(s.exact() is not None for s in segs)
    for a, b in itertools.pairwise(segs):
        pa, na = a.evaluate(np.array([1.0]))
        pb, nb = b.evaluate(np.array([0.0]))
        assert np.linalg.norm(pa - pb) < 1e-12
        if {a.label, b.label} <= {"root_arc", "line", "tip_arc"}:
            assert float(na[0] @ nb[0]) == pytest.approx(1.0, abs=1e-12)  # tangent joins
    pts = prof.sample(800).points
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert r.max() == pytest.approx(f.tip_circle, abs=1e-9)
    assert r.min() == pytest.approx(f.root_circle, abs=1e-9)
    assert np.arctan2(-pts[0, 0], pts[0, 1]) == pytest.approx(np.pi / f.teeth, abs=1e-12)
    # tooth thickness on the pitch circle is the rack's datum thickness (straight tooth wrapped up)
    smp = prof.sample(800)
    flank = smp.points[(smp.labels != "land") & (smp.points[:, 0] < 0)]
    x_at_pitch = np.interp(f.pitch_radius, flank[:, 1], flank[:, 0])  # on the line y = r (tooth frame origin)
    assert -2 * x_at_pitch == pytest.approx(math.pi * f.module / 2, abs=1e-12)
    assert f.neutral_radius == pytest.approx(f.root_circle - 0.5)


def test_ctc_flexspline_conjugates_like_the_hobbed_one():
    f = _ctc()
    d = CosineDeformation(f.neutral_radius, 0.5)
    motion = ToothMotion(d, 100, 102)
    r_tip = 102 * 0.5 / 2 - 0.75 * 0.5
    prof, _ = kinematic_rigid_profile(f.left_half(extra_tip=0.05), motion, r_tip)
    diag = envelope_diagnostics(motion, Profile("gen", f.left_half(0.05)), 400)
    assert diag.max_residual_mm_per_rad < 1e-9
    pts = prof.sample(600).points
    assert np.allclose(pts[::-1] * [-1, 1], pts, atol=1e-9)
    r = np.hypot(pts[:, 0], pts[:, 1])
    # the tip at the major axis (the tilting tip corners reach a few nm deeper just off the axis)
    assert r.max() == pytest.approx(f.tip_circle + 0.05 + d.w0, abs=1e-4)


def test_ctc_flexspline_rejects_bad_input():
    f = _ctc()
    with pytest.raises(DesignError, match="flexspline_ctc"):
        CTCFlexspline(f.module, f.teeth, f.tip_radius, f.tip_center, f.root_radius, (f.tip_center[0], f.tip_center[1]),
                      f.addendum, f.dedendum, 1.0).profile()
    with pytest.raises(DesignError):
        CTCFlexspline(f.module, f.teeth, f.tip_radius, f.tip_center, f.root_radius, f.root_center,
                      3.0 * f.module, f.dedendum, 1.0).profile()
