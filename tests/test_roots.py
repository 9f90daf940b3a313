"""Root fillets: exact curvature of generated segments, the rounded tool edges, the root-curvature check."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from gearcad.config import load_config
from gearcad.design import CutterInputs, DriveDesign, HobInputs, RigidInputs
from gearcad.errors import DesignError
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.curves import MIN_EDGE, ArcSegment, LineSegment, cross2, curvature
from gearcad.geometry.roots import MIN_ROOT_CURVATURE_RADIUS_MODULES, check_root_curvature, root_curvatures

SHARP = {"hob": HobInputs(tip_edge_radius=0.0), "cutter": CutterInputs(tip_edge_radius=0.0, root_edge_radius=0.0),
         "rigid": RigidInputs(root_edge_radius=0.0)}


@pytest.fixture(scope="module")
def rounded():
    return compute_profiles(DriveDesign())


@pytest.fixture(scope="module")
def sharp():
    return compute_profiles(DriveDesign(**SHARP))


def _menger(p: np.ndarray, k: int) -> np.ndarray:
    """Curvature of the circle through points i - k, i, i + k (points only: no normals, no derivatives)."""
    a, b, c = p[: -2 * k], p[k:-k], p[2 * k :]
    return 2.0 * cross2(b - a, c - a) / (np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - b, axis=1)
                                         * np.linalg.norm(c - a, axis=1))


def test_curvature_of_exact_segments():
    arc = ArcSegment(np.zeros(2), 2.0, 0.1, 1.0, True, "tip_arc")
    np.testing.assert_allclose(curvature(arc, np.linspace(0, 1, 5)), 0.5, rtol=1e-14)
    hollow = ArcSegment(np.zeros(2), 2.0, 1.0, 0.1, False, "root_arc")
    np.testing.assert_allclose(curvature(hollow, np.linspace(0, 1, 5)), -0.5, rtol=1e-14)
    assert np.all(curvature(LineSegment([0, 0], [1, 0], [0, 1], "line"), np.linspace(0, 1, 3)) == 0.0)
    np.testing.assert_allclose(curvature(arc.mirrored(), np.linspace(0, 1, 5)), 0.5, rtol=1e-14)
    np.testing.assert_allclose(curvature(arc.sub(0.2, 0.7), np.linspace(0, 1, 5)), 0.5, rtol=1e-14)


@pytest.mark.parametrize("which", ["rounded", "sharp"])
@pytest.mark.parametrize("name", ["flexspline", "rigid_theoretical", "rigid_fitted", "cutter"])
def test_generated_curvature_matches_finite_differences(request, which, name):
    """Exact curvature through the conjugation maps against circles through dense samples of the points."""
    prof = getattr(request.getfixturevalue(which), name)
    checked = 0
    for seg in prof.segments:
        if seg.length() <= 0.0:
            continue
        u = np.linspace(0.0, 1.0, 4001)
        p, n = seg.evaluate(u)
        k = 10
        exact = curvature(seg, u[k:-k])
        # a left turn is convex when the material lies on the left, i.e. the outward normal on the right
        fd = -np.sign(cross2(p[2 * k :] - p[: -2 * k], n[k:-k])) * _menger(p, k)
        # rounding of 40 mm coordinates leaves ~1e-4 /mm of noise on the differences
        assert np.all(np.abs(fd - exact) < 2e-3 * np.abs(exact) + 2e-4), (name, seg.label)
        checked += 1
    assert checked >= 6


def test_default_roots_are_round(rounded):
    d = rounded.design
    m = d.module
    found = root_curvatures(rounded)
    for part, rc in found.items():
        # the envelope of the rounding is the centre's trochoid offset by the radius: at least the radius,
        # and at most the radius plus the sharp corner's trochoid (< 0.02 m here)
        assert 0.3 * m <= rc.radius < 0.32 * m, part
        assert rc.label == "fillet", part
    check_root_curvature(rounded, found)


def test_sharp_corner_is_flagged(sharp):
    """Control: without the roundings every root has a ~5 um trochoid and the check names the three keys."""
    found = root_curvatures(sharp)
    m = sharp.design.module
    for part, rc in found.items():
        assert rc.radius < 0.012 * m, part
        assert rc.radius < MIN_ROOT_CURVATURE_RADIUS_MODULES * m
    assert found["flexspline"].radius == pytest.approx(0.005, rel=0.02)  # the issue's ~5 um
    with pytest.raises(DesignError) as err:
        check_root_curvature(sharp, found)
    assert set(err.value.keys) >= {"hob.tip_edge_radius", "cutter.tip_edge_radius", "cutter.root_edge_radius"}


def test_hob_rounding_is_tangent_and_checked():
    d = DriveDesign()
    segs = d.rack.right_flank()
    assert [s.label for s in segs] == ["land", "fillet", "tip_arc", "line", "root_arc", "land"]
    for a, b in itertools.pairwise(segs):
        pa, na = a.evaluate(np.array([1.0]))
        pb, nb = b.evaluate(np.array([0.0]))
        np.testing.assert_allclose(pa, pb, atol=1e-12)
        if {a.label, b.label} <= {"land", "fillet", "tip_arc", "line"}:
            np.testing.assert_allclose(na, nb, atol=1e-9)
    assert segs[1].radius == pytest.approx(0.3 * d.module)
    with pytest.raises(DesignError, match="hob.tip_edge_radius.*at most 0.52"):
        DriveDesign(hob=HobInputs(tip_edge_radius=0.6))
    with pytest.raises(DesignError, match="cutter.tip_edge_radius"):
        compute_profiles(DriveDesign(cutter=CutterInputs(tip_edge_radius=0.9)))


def test_rounding_radius_sets_the_fillet():
    """A larger rounding gives a proportionally larger generated radius (envelope of an offset)."""
    small = root_curvatures(compute_profiles(DriveDesign(hob=HobInputs(tip_edge_radius=0.1))))["flexspline"].radius
    large = root_curvatures(compute_profiles(DriveDesign(hob=HobInputs(tip_edge_radius=0.4))))["flexspline"].radius
    m = 0.5
    assert 0.1 * m < small < 0.12 * m and 0.4 * m < large < 0.42 * m


def test_ctc_tooth_root_corner_is_filled():
    """A directly given CTC tooth meets its root circle in a concave corner: filled by default, radius 0 without."""
    from gearcad.design import FlexsplineCTCInputs, FlexsplineInputs

    ctc = FlexsplineInputs(profile="ctc")
    filled = root_curvatures(compute_profiles(DriveDesign(flexspline=ctc)))["flexspline"]
    assert filled.radius == pytest.approx(0.3 * 0.5, rel=1e-9) and filled.label == "fillet"
    corner = root_curvatures(compute_profiles(DriveDesign(flexspline=ctc, flexspline_ctc=FlexsplineCTCInputs(
        root_edge_radius=0.0))))["flexspline"]
    assert corner.radius == 0.0 and corner.key == "flexspline_ctc.root_edge_radius"
    assert "corner" in corner.label


def test_round_corner_convex_and_concave():
    from gearcad.geometry.curves import round_corner

    up = np.array([0.0, 1.0])
    floor = LineSegment([-2.0, 0.0], [0.0, 0.0], up, "land")
    wall_out = LineSegment([0.0, 0.0], [0.0, -2.0], [1.0, 0.0], "line")  # convex 90 deg corner
    wall_in = LineSegment([0.0, 0.0], [0.0, 2.0], [-1.0, 0.0], "line")  # concave 90 deg corner
    cut = round_corner(floor, wall_out, 0.5)
    np.testing.assert_allclose(cut[1].center, [-0.5, -0.5], atol=1e-12)
    assert cut[1].convex and curvature(cut[1], np.array([0.5]))[0] == pytest.approx(2.0)
    fill = round_corner(floor, wall_in, 0.5)
    np.testing.assert_allclose(fill[1].center, [-0.5, 0.5], atol=1e-12)
    assert not fill[1].convex and curvature(fill[1], np.array([0.5]))[0] == pytest.approx(-2.0)
    assert round_corner(floor, wall_in, 2.5) is None


def test_ctc_tooth_root_rounding_leaving_a_sliver_of_land_is_an_error(tmp_path):
    """Regression (2D sweep seed 276668897, case 39): the CTC tooth's root rounding left a root land of 9.2e-5 mm
    (0.0008 m), an edge shorter than MIN_EDGE; now a DesignError naming the rounding. Control: half the rounding
    leaves land enough and every piece of the flexspline is at least MIN_EDGE long."""
    config = tmp_path / "sliver.toml"
    config.write_text("""
[drive]
module = 0.1196
flexspline_teeth = 89
rigid_teeth = 91
deformation_coefficient = 1.061
[hob]
pressure_angle = 29.471
addendum = 0.7611
dedendum = 0.7921
[flexspline]
addendum = 0.6421
type = "hat"
profile = "ctc"
[rigid]
addendum = 0.5921
flank_allowance = 0.01
[meshing]
angles = 12
[flexspline_ctc]
tip_center = [-0.487664, -0.389578]
root_center = [2.145521, 0.438777]
""")
    design, _ = load_config(config)
    with pytest.raises(DesignError, match="root land of 9.1[0-9]e-05 mm") as err:
        compute_profiles(design)
    assert "flexspline_ctc.root_edge_radius" in err.value.keys
    half = replace(design, flexspline_ctc=replace(design.flexspline_ctc,
                                                  root_edge_radius=design.flexspline_ctc.root_edge_radius / 2))
    pieces = [s.length() for s in compute_profiles(half).flexspline.segments]
    assert min(pieces) >= MIN_EDGE * design.module
