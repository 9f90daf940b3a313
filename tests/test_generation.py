"""Unit tests of the generation machinery: loops (undercut), trimming, corner fans, conjugate maps."""

from __future__ import annotations

import numpy as np
import pytest

from gearcad.geometry.curves import ArcSegment, CornerSegment, LineSegment, corner_between, self_intersections
from gearcad.geometry.generation import (
    find_undercut,
    internal_conjugation_map,
    rack_generation_map,
    trim_inside,
    trim_outside,
)


def test_loop_is_cut_and_sized():
    up = [0.0, 1.0]
    chain = [
        LineSegment([0, 0], [2, 0], up, "line"),
        LineSegment([2, 0], [1.5, 1], up, "line"),
        LineSegment([1.5, 1], [1.5, -1], up, "tip_arc"),
        LineSegment([1.5, -1], [3, -1], up, "land"),
    ]
    res = find_undercut(chain)
    assert len(res.undercuts) == 1
    u = res.undercuts[0]
    # the loop (1.5,0) -> (2,0) -> (1.5,1) -> (1.5,0) is removed; farthest removed point (1.5, 1) is 1 from the crossing
    assert u.size_mm == pytest.approx(1.0, abs=1e-9)
    pts = np.vstack([s.evaluate(np.linspace(0, 1, 50))[0] for s in res.segments])
    assert not self_intersections(pts)
    assert np.allclose(res.segments[0].end, [1.5, 0.0], atol=1e-12)


def test_trim_by_circles_is_exact():
    seg = LineSegment([0.0, 0.5], [0.0, 3.0], [1.0, 0.0], "line")
    kept, x = trim_outside([seg], 2.0)
    assert np.hypot(*x) == pytest.approx(2.0, abs=1e-14)
    kept, x = trim_inside([seg], 1.0)
    assert np.hypot(*x) == pytest.approx(1.0, abs=1e-14) and kept[0].start[1] == pytest.approx(1.0, abs=1e-14)


def test_convex_corner_detected_concave_not():
    a = LineSegment([0, 1], [1, 1], [0, 1], "land")
    b = LineSegment([1, 1], [1.5, 0], [np.sqrt(0.8), np.sqrt(0.2)], "line")  # turns down: into the material
    c = corner_between(a, b, "x")
    assert isinstance(c, CornerSegment) and c.turn < 0
    d = LineSegment([1, 1], [1.5, 2], [-np.sqrt(0.8), np.sqrt(0.2)], "line")  # turns up: away from the material
    assert corner_between(a, d, "x") is None


def test_rack_map_straight_line_is_involute_generator():
    """Every point of a straight rack flank maps to a point whose normal is tangent to the base circle."""
    alpha, R = np.radians(20), 30.0
    n = np.array([np.cos(alpha), -np.sin(alpha)])  # S1 right flank normal (y flipped)
    t = np.array([np.sin(alpha), np.cos(alpha)])
    pts = np.array([0.3, 0.0]) + np.linspace(-1, 1, 21)[:, None] * t
    p, nn = rack_generation_map(R, 0.0, 0.0)(pts, np.tile(n, (21, 1)))
    dist = np.abs(p[:, 0] * nn[:, 1] - p[:, 1] * nn[:, 0])
    np.testing.assert_allclose(dist, R * np.cos(alpha), atol=1e-12)


def test_internal_map_reduces_to_translation_for_large_radii():
    """With the radii growing and their difference fixed, internal meshing tends to two racks in
    translation, whose conjugate is the tool itself: the deviation shrinks like 1/R."""
    # a convex tool flank near the pitch point (the origin), centre off the pitch point
    arc = ArcSegment([-1.2, -0.6], 1.0, np.radians(-10), np.radians(40), True, "tip_arc")
    p0, n0 = arc.evaluate(np.linspace(0, 1, 9))
    errs = []
    for R in (1e2, 1e3, 1e4):
        # source rolling circle radius R about (0, -R); destination R + 1 about (0, -R - 1): pitch point at the origin
        p, n = internal_conjugation_map(-R, R, -R - 1.0, R + 1.0)(p0 + [0.0, R], n0)
        errs.append(np.max(np.linalg.norm(p - (p0 + [0.0, R + 1.0]), axis=1)))
        np.testing.assert_allclose(n, -n0, atol=10 / R)
    assert errs[0] > 1e-4  # not trivially zero: the contact is away from the pitch point
    assert errs[1] < errs[0] / 5 and errs[2] < errs[1] / 5
    assert errs[2] < 1e-3
