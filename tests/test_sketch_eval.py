"""The vectorised B-spline evaluation gives OpenCASCADE's numbers bit for bit, and build123d's scikit-learn import
waits for a use (both are speed work of issue 12 that must change no output byte)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import BSpline

from gearcad.cad.sketch import (
    Arc2D,
    BSpline2D,
    Line2D,
    approximate_points,
    bspline_points,
    curve_points,
    sketch_profile,
)
from gearcad.design import DriveDesign, DriveInputs
from gearcad.geometry.chain import compute_profiles

pytestmark = pytest.mark.cad  # OCC curves

ROOT = Path(__file__).resolve().parents[1]


def _kernel(c: BSpline2D, u: np.ndarray) -> np.ndarray:
    """``Geom_BSplineCurve.Value`` one point at a time: the reference."""
    g = c.geom()
    t0, t1 = g.FirstParameter(), g.LastParameter()
    return np.array([g.Value(t).Coord()[:2] for t in (t0 + u * (t1 - t0)).tolist()])


def _random_spline(rng: np.random.Generator, degree: int, poles: int) -> BSpline2D:
    inner = np.sort(rng.random(poles - degree - 1)) * 7.3 + 0.4
    knots = np.concatenate([[0.4] * (degree + 1), inner, [7.7] * (degree + 1)])
    return BSpline2D(rng.normal(size=(poles, 2)) * 20.0, knots, degree, f"random degree {degree}")


@pytest.fixture(scope="module")
def splines() -> list[BSpline2D]:
    """Every degree 1..8 (random poles and knots), the default design's sketched B-splines, their rotated and
    mirrored copies (knots rebuilt), and fits of noisy points."""
    rng = np.random.default_rng(12)
    out = [_random_spline(rng, d, n) for d in range(1, 9) for n in (d + 1, d + 4, 3 * d + 7)]
    ps = compute_profiles(DriveDesign(DriveInputs()))
    d = ps.design
    for prof, teeth in ((ps.flexspline, d.z_f), (ps.rigid_fitted, d.z_c), (ps.cutter, d.cutter_teeth)):
        sk = sketch_profile(prof, teeth, 1e-4)
        curves = [c for c in sk.curves if isinstance(c, BSpline2D)]
        out += curves + [c.rotated(0.3) for c in curves] + [c.mirrored() for c in curves]
    t = np.linspace(0.0, 3.0, 60)
    out.append(approximate_points(np.column_stack([t, np.sin(3 * t) + 1e-3 * rng.normal(size=60)]), 1e-5, "fit"))
    return [c for c in out if isinstance(c, BSpline2D)]


def _params(c: BSpline2D, rng: np.random.Generator) -> np.ndarray:
    k = c.flat_knots()
    at_knots = (k - k[0]) / (k[-1] - k[0])  # exactly on every knot, where the span choice matters
    return np.concatenate([np.linspace(0.0, 1.0, 301), rng.random(100), at_knots, [0.0, 1.0]])


def test_vectorised_evaluation_is_the_kernel_bit_for_bit(splines):
    rng = np.random.default_rng(3)
    params = [_params(c, rng) for c in splines]
    got = bspline_points(splines, params)  # all at once: every degree, mixed curves
    assert {c.degree for c in splines} >= set(range(1, 9))
    for c, u, pts in zip(splines, params, got, strict=True):
        want = _kernel(c, u)
        assert np.array_equal(pts, want), f"{c.label}: {np.sum(np.any(pts != want, axis=1))} of {len(u)} points differ"
        assert np.array_equal(c.points(u), want) and np.array_equal(c.points(u[:3]), want[:3])  # both paths
    # control 1: an evaluation equal in exact arithmetic but in another order (scipy's) differs in the last bits,
    # so bit-for-bit equality is a real test, not one any correct evaluator passes
    differ = 0
    for c, u in zip(splines, params, strict=True):
        g = c.geom()
        t = g.FirstParameter() + u * (g.LastParameter() - g.FirstParameter())
        differ += int(np.sum(np.any(BSpline(c.flat_knots(), c.poles, c.degree)(t) != _kernel(c, u), axis=1)))
    assert differ > 1000, differ
    # control 2: one pole moved by 1e-9 mm is seen in the points
    c = splines[len(splines) // 2]
    moved = BSpline2D(c.poles + np.where(np.arange(len(c.poles))[:, None] == 2, 1e-9, 0.0), c.knots, c.degree, "moved")
    u = np.linspace(0.0, 1.0, 301)
    assert not np.array_equal(bspline_points([moved], [u])[0], _kernel(c, u))


def test_curve_points_keeps_each_curve_and_its_order(splines):
    line = Line2D(np.array([0.0, 1.0]), np.array([2.0, 3.0]), "line")
    arc = Arc2D(np.array([0.0, 0.0]), 5.0, 0.1, 1.2, "arc")
    curves = [line, splines[0], arc, splines[-1], splines[0]]
    params = [np.linspace(0.0, 1.0, n) for n in (2, 50, 17, 9, 1)]
    for c, u, pts in zip(curves, params, curve_points(curves, params), strict=True):
        assert np.array_equal(pts, c.points(u)), c.label


_PROBE = """
import json, sys
{code}
print(json.dumps(sorted(m for m in sys.modules if m.startswith("sklearn"))))
"""


def _sklearn_loaded(code: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", _PROBE.format(code=code)], capture_output=True, encoding="utf-8",
                       cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_build123d_does_not_import_scikit_learn_until_it_is_used():
    # after gearcad.cad (build123d and all): the stand-in only; then the real DBSCAN through it, with the same
    # clusters as scikit-learn's own
    code = ("import gearcad.cad\nimport numpy as np\n"
            "before = sorted(m for m in sys.modules if m.startswith('sklearn'))\n"
            "from build123d.brep_from_stl import DBSCAN\n"
            "x = np.r_[np.zeros((5, 2)), np.ones((4, 2)) * 9]\n"
            "assert list(DBSCAN(eps=1, min_samples=3).fit(x).labels_) == [0] * 5 + [1] * 4\n"
            "print(json.dumps(before))")
    r = subprocess.run([sys.executable, "-c", _PROBE.format(code=code)], capture_output=True, encoding="utf-8",
                       cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    before, after = (json.loads(line) for line in r.stdout.strip().splitlines()[-2:])
    assert before == ["sklearn.cluster"], before
    assert "sklearn.base" in after
    # control: build123d imported without gearcad first loads scikit-learn (what the probe would see)
    assert "sklearn.base" in _sklearn_loaded("import build123d")
