"""The profile chain, proven against independent constructions.

* the hob's straight flank must generate an exact involute;
* simulated hobbing (boolean subtraction of many rack positions) must leave
  the flexspline outline the normal method computes;
* the flexspline tooth swept through the internal-gear motion must leave the
  theoretical rigid-spline outline, and the cutter swept through shaping the
  fitted one;
* the fit's residuals, recomputed from the exact fitted segments, must match.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from gearcad.geometry.curves import TIP_EDGE, polyline_distance, self_intersections
from tests.oracles import boundary_distance, simulate_hobbing, simulate_internal, tooth_polygon


def nearest_polyline_distance(query, dense):
    """Distance to a densely sampled curve: nearest vertex (k-d tree), refined on its two edges."""
    from scipy.spatial import cKDTree

    _, i = cKDTree(dense).query(query)
    out = np.full(len(query), np.inf)
    for j0 in (i - 1, i):
        j0 = np.clip(j0, 0, len(dense) - 2)
        a, b = dense[j0], dense[j0 + 1]
        t = np.clip(np.einsum("ij,ij->i", query - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
        out = np.minimum(out, np.linalg.norm(query - (a + t[:, None] * (b - a)), axis=1))
    return out


def _labelled(profile, label, n=1200):
    s = profile.sample(n)
    sel = s.labels == label
    return s.points[sel], s.normals[sel]


@pytest.mark.parametrize("fixture", ["default_profiles", "shifted_profiles"])
def test_line_generates_exact_involute(fixture, request):
    ps = request.getfixturevalue(fixture)
    d = ps.design
    rb = d.flexspline_pitch_radius * math.cos(d.rack.pressure_angle)
    pts, normals = _labelled(ps.flexspline, "line")
    left = pts[:, 0] < 0
    pts, normals = pts[left], normals[left]
    assert len(pts) > 50
    r = np.hypot(pts[:, 0], pts[:, 1])
    alpha = np.arccos(rb / r)
    theta = np.arctan2(pts[:, 1], pts[:, 0])  # polar angle from +x
    # left flank: polar angle grows as the involute unwinds inwards
    const = theta + (np.tan(alpha) - alpha)
    deviation_mm = r * np.abs(const - const[0])
    assert deviation_mm.max() <= 1e-9
    # and every normal is tangent to the base circle: distance of the normal line from the centre = rb
    dist = np.abs(pts[:, 0] * normals[:, 1] - pts[:, 1] * normals[:, 0])
    assert np.abs(dist - rb).max() <= 1e-9


def test_pressure_angle_at_pitch_circle_equals_rack(default_profiles):
    # a classical result: the generated gear's pressure angle at the rolling circle is the rack's
    assert default_profiles.theoretical["pressure_angle"] == pytest.approx(default_profiles.design.rack.pressure_angle,
                                                                           abs=1e-9)


@pytest.fixture(scope="module")
def sharp_hob_profiles():
    from gearcad.design import DriveDesign, HobInputs
    from gearcad.geometry.chain import compute_profiles

    return compute_profiles(DriveDesign(hob=HobInputs(tip_edge_radius=0.0)))


_HOBBED: dict[int, tuple] = {}  # id(ProfileSet) -> (the ProfileSet, kept alive so the id stays its own; its cut)


def _simulated_hobbing(ps):
    from gearcad.geometry.generation import rack_contact_shift

    if id(ps) in _HOBBED:
        return _HOBBED[id(ps)][1]

    d = ps.design
    m = d.module
    hob_pts = ps.hob.sample(2000)
    shifts = rack_contact_shift(hob_pts.points, hob_pts.normals, d.shift)
    shifts = shifts[np.isfinite(shifts)]
    # the hob tooth at x1 = 0 cuts the left flank, the one at x1 = p the right flank
    span = (shifts.min() - 0.1 * m, shifts.max() + np.pi * m + 0.1 * m)
    _HOBBED[id(ps)] = (ps, simulate_hobbing(ps.hob, m, d.z_f, d.shift, d.flexspline_tip_radius, 2500, span))
    return _HOBBED[id(ps)][1]


@pytest.mark.parametrize("fixture", ["default_profiles", "shifted_profiles", "sharp_hob_profiles"])
def test_flexspline_matches_simulated_hobbing(fixture, request):
    """The rounded hob edge (default) and the sharp one both cut what the normal method generates."""
    ps = request.getfixturevalue(fixture)
    d = ps.design
    m = d.module
    cut = _simulated_hobbing(ps)
    sampled = ps.flexspline.sample(2 * d.sampling.points_per_flank)
    _matches_but_the_tip_edge(cut, sampled, m, inside=True)


def _matches_but_the_tip_edge(region, sampled, m: float, inside: bool) -> None:
    """Every sample of the outline but its tip-edge rounding on the boundary of the simulated ``region`` within
    1e-4 m; the rounding's samples (not cut by the tool: an edge break) in the material, within the depth a
    0.1 m rounding of a corner turning 50 degrees or less reaches, 0.1 (1 / cos 25 deg - 1) m = 0.0103 m.

    ``inside``: the region is the part's material (else the tooth space)."""
    import shapely

    dist = boundary_distance(region, sampled.points)
    edge = sampled.labels == TIP_EDGE
    assert edge.sum() > 10  # the rounding is there
    assert dist[~edge].max() <= 1e-4 * m, f"max distance {dist[~edge].max() / m:.2e} m"
    assert dist[edge].max() <= 0.0103 * m
    # within 1e-6 m of the region's boundary counts as on it (the rounding's tangent points are)
    covered = shapely.covers(region.buffer((1e-6 if inside else -1e-6) * m), shapely.points(sampled.points[edge]))
    assert bool(np.all(covered)) if inside else not bool(np.any(covered))


def test_simulated_hobbing_sees_the_rounded_edge(default_profiles, sharp_hob_profiles):
    """Control: the sharp hob's cut differs from the rounded flexspline root by far more than the tolerance."""
    m = default_profiles.design.module
    cut = _simulated_hobbing(sharp_hob_profiles)
    pts = default_profiles.flexspline.sample(2 * default_profiles.design.sampling.points_per_flank).points
    assert boundary_distance(cut, pts).max() > 50 * 1e-4 * m


def test_rigid_theoretical_matches_swept_flexspline(default_profiles):
    import shapely
    from shapely.geometry import Point

    ps = default_profiles
    d = ps.design
    m = d.module
    from gearcad.geometry.curves import Profile

    gen = Profile("gen", ps.flexspline_generating_half).mirrored_full().sample(3000).points
    tool = tooth_polygon(gen, 2 * np.pi / d.z_f, 3, d.flexspline_root_radius - m)
    r_f, r_c = d.rolling_radii
    angles = np.linspace(-0.09, 0.09, 1500)
    swept = simulate_internal(tool, d.center_distance, r_f, r_c, angles)
    space = shapely.union_all([swept, Point(0, 0).buffer(d.rigid_tip_radius, 4096)])
    # the buffered disc is a polygon: its chord sag is below 1e-7 mm here
    _matches_but_the_tip_edge(space, ps.rigid_theoretical.sample(2 * d.sampling.points_per_flank), m, inside=False)


def test_fitted_rigid_matches_ring_shaped_by_cutter(default_profiles):
    import shapely
    from shapely.geometry import Point

    ps = default_profiles
    d = ps.design
    m = d.module
    cutter = ps.cutter.sample(3000).points
    tool = tooth_polygon(cutter, 2 * np.pi / d.cutter_teeth, 3, d.cutter_pitch_radius - 2 * m)
    angles = np.linspace(-0.14, 0.14, 1500)
    swept = simulate_internal(tool, d.cutter_center_distance, d.cutter_pitch_radius, d.rigid_pitch_radius, angles)
    ring_space = shapely.union_all([swept, Point(0, 0).buffer(d.rigid_tip_radius, 4096)])
    sampled = ps.rigid_fitted.sample(2 * d.sampling.points_per_flank)
    _matches_but_the_tip_edge(ring_space, sampled, m, inside=False)
    fitted = sampled.points
    # and the other way: the shaped outline within the tooth space lies on the fitted profile (but where the
    # rounded tip edge leaves it)
    half = np.pi / d.z_c
    outline = np.asarray(ring_space.exterior.coords) if hasattr(ring_space, "exterior") else None
    assert outline is not None
    ang = np.arctan2(-outline[:, 0], outline[:, 1])
    r = np.hypot(outline[:, 0], outline[:, 1])
    # the rounding reaches 0.1 m (1 - cos 44 deg) = 0.028 m in from the tip circle
    window = outline[(np.abs(ang) < 0.9 * half) & (r > d.rigid_tip_radius + 0.03 * m)]
    back = polyline_distance(window, fitted)
    assert back.max() <= 1e-4 * m, f"shaped -> fitted: {back.max() / m:.2e} m"


def test_cutter_round_trip(default_profiles):
    assert default_profiles.roundtrip_max <= 1e-9


def test_fit_residuals_recomputed_from_exact_segments(default_profiles):
    ps = default_profiles
    curve = ps.rigid_fit.curve
    # dense samples of the exact fitted arcs and line (no optimiser code involved)
    tip, line, root = curve.segments(0.6, 0.6)
    dense = np.vstack([s.evaluate(np.linspace(0, 1, 200001))[0] for s in (tip, line, root)])
    d = nearest_polyline_distance(ps.rigid_fit_points, dense)
    rms = float(np.sqrt(np.mean(d**2)))
    assert rms == pytest.approx(ps.rigid_fit.rms, rel=1e-4, abs=1e-10)
    assert d.max() == pytest.approx(ps.rigid_fit.max, rel=1e-4, abs=1e-10)
    # the physical floor of the fit (DESIGN.md): a few 1e-4 m at 160 teeth, certainly below 1e-3 m
    assert ps.rigid_fit.rms < 1e-3 * ps.design.module


def test_fit_is_a_true_optimum(default_profiles):
    """Perturbing any of the six independent parameters cannot lower the sum of squares."""
    from gearcad.geometry.fitting import CTCCurve

    ps = default_profiles
    m = ps.design.module
    c = ps.rigid_fit.curve
    q = np.array([c.tip_radius, -c.tip_center[0], c.tip_center[1], c.root_radius,
                  c.root_center[0] - np.pi * m / 2, c.root_center[1]])
    base = np.sum(c.distances(ps.rigid_fit_points) ** 2)
    for i in range(6):
        for step in (1e-4 * m, -1e-4 * m):
            qq = q.copy()
            qq[i] += step
            cc = CTCCurve.from_parameters(m, qq, c.normal)
            assert np.sum(cc.distances(ps.rigid_fit_points) ** 2) >= base * (1 - 1e-9)


def test_fit_tangency(default_profiles):
    errs = default_profiles.rigid_fit.curve.tangency_errors()
    assert max(errs.values()) <= 1e-9


@pytest.mark.parametrize("name", ["flexspline", "rigid_theoretical", "rigid_fitted", "cutter", "hob"])
def test_profiles_symmetric_continuous_simple(default_profiles, name):
    prof = getattr(default_profiles, name)
    for a, b in itertools.pairwise(prof.segments):
        assert np.linalg.norm(a.end - b.start) <= 1e-9, (a.label, b.label)
    s = prof.sample(2400)
    pts = s.points
    assert np.all(np.isfinite(pts))
    np.testing.assert_allclose(pts[::-1] * [-1, 1], pts, atol=1e-9)
    assert not self_intersections(pts)
    # unit outward normals
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0, atol=1e-12)


def test_profile_frames(default_profiles):
    ps = default_profiles
    d = ps.design
    f = ps.flexspline.sample(1000).points
    assert np.hypot(*f.T).max() == pytest.approx(d.flexspline_tip_radius, abs=1e-9)
    assert np.hypot(*f.T).min() == pytest.approx(d.flexspline_root_radius, abs=1e-9)
    # one tooth from mid-space to mid-space
    assert np.arctan2(-f[0, 0], f[0, 1]) == pytest.approx(np.pi / d.z_f, abs=1e-9)
    r = ps.rigid_fitted.sample(1000).points
    assert np.hypot(*r.T).min() == pytest.approx(d.rigid_tip_radius, abs=1e-9)
    assert np.hypot(*r.T).max() == pytest.approx(d.rigid_root_radius, abs=1e-9)
    assert np.arctan2(-r[0, 0], r[0, 1]) == pytest.approx(np.pi / d.z_c, abs=1e-9)
    k = ps.cutter.sample(1000).points
    assert np.arctan2(-k[0, 0], k[0, 1]) == pytest.approx(np.pi / d.cutter_teeth, abs=1e-9)


def test_fitted_profile_is_exact_arcs_and_lines(default_profiles):
    kinds = [(s.label, s.kind) for s in default_profiles.rigid_fitted.segments]
    ctc = [k for lab, k in kinds if lab in ("tip_arc", "line", "root_arc")]
    assert ctc and all(k in ("arc", "line") for k in ctc)
    assert all(k == "arc" for lab, k in kinds if lab == "land")
