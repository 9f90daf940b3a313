"""Planar curves -> polygons whose vertices lie on the curves and whose chords stay within a tolerance.

The meshes of the 3D checks are extruded from these polygons, so their
deviation from the B-rep is the chord deviation stated here (measured, not
assumed: :func:`chord_error`). Inputs are the :class:`~gearcad.cad.sketch.Curve2D`
edges the B-rep was built from (exact lines and arcs, approximating B-splines).

Units: mm and rad.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import shapely
from scipy.spatial import cKDTree

from gearcad.cad.sketch import Arc2D, Curve2D, Line2D
from gearcad.geometry.curves import rotate

__all__ = ["chord_error", "circle_polygon", "loop_polygon", "pitch_samples", "ruled_polygons", "sphere_grid",
           "toothed_polygon", "vertex_correspondence"]


def _arc_points(c: Arc2D, tol: float) -> np.ndarray:
    span = c.a1 - c.a0
    rad = float(c.radius)
    step = 2.0 * math.acos(max(-1.0, 1.0 - tol / rad)) if tol < rad else math.pi / 2
    n = max(1, math.ceil(abs(span) / step))
    a = c.a0 + span * np.linspace(0.0, 1.0, n + 1)
    return c.center + rad * np.stack([np.cos(a), np.sin(a)], axis=-1)


def _thin(points: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker thinning of an open polyline (end points kept; vertices stay on the curve)."""
    keep = np.zeros(len(points), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        length = float(np.hypot(*ab))
        q = points[i + 1:j] - a
        dist = np.abs(ab[0] * q[:, 1] - ab[1] * q[:, 0]) / length if length > 0 else np.hypot(q[:, 0], q[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return points[keep]


# An arc's chords stay within this fraction of its radius too (at most ``tol``): a tooth's small roundings (a
# 0.1 m tip edge is 0.05 mm on the default drive) get ~14 chords instead of ~4. Where two convex roundings touch
# (tip edge on tip edge) both polygons' chords lie inside the material, so the meshes' overlap there is short of
# the true one by up to both sags: with ``tol`` on each, teeth 0.58 um inside the 4 um contact tolerance of fifty
# (overlap 0.17 um after the turn) were not seen in 3D.
ARC_SAG_PER_RADIUS = 4e-4


def _curve_points(c: Curve2D, tol: float, dense: int) -> np.ndarray:
    """Polygon of one Curve2D from start to end, every chord within ``tol`` of the curve (an arc's also within
    :data:`ARC_SAG_PER_RADIUS` of its radius)."""
    if isinstance(c, Line2D):
        return np.vstack([c.p0, c.p1])
    if isinstance(c, Arc2D):
        return _arc_points(c, min(tol, ARC_SAG_PER_RADIUS * float(c.radius)))
    pts = c.points(np.linspace(0.0, 1.0, dense))
    # thin to 0.8 tol: the dense polyline itself is within ~tol/100 of the spline
    return _thin(pts, 0.8 * tol)


def loop_polygon(curves: list, tol: float, dense: int = 400) -> np.ndarray:
    """One closed loop of chained Curve2D as a polygon (no repeated end point)."""
    return np.vstack([_curve_points(c, tol, dense)[:-1] for c in curves])


def toothed_polygon(sketch, tol: float, dense: int = 400) -> np.ndarray:
    """The whole toothed outline of a :class:`~gearcad.cad.sketch.ToothSketch` as a polygon.

    One pitch is polygonised and rotated ``teeth`` times, as the wire was built.
    """
    pitch = loop_polygon(sketch.curves, tol, dense)
    return np.vstack([rotate(pitch, -k * sketch.pitch) for k in range(sketch.teeth)])


def pitch_samples(sketch, per_curve: int = 200) -> tuple[np.ndarray, list[int]]:
    """Dense points of one pitch of a sketch and the index at which each curve's points start.

    Each curve gives ``per_curve`` points evenly spaced in its parameter, its end left out (the next curve, or
    the next pitch, starts there): the pitch's points in order, from its first curve's start.
    """
    pts, starts, n = [], [], 0
    for c in sketch.curves:
        p = c.points(np.linspace(0.0, 1.0, per_curve))[:-1]
        starts.append(n)
        pts.append(p)
        n += len(p)
    return np.vstack(pts), starts


def circle_polygon(radius: float, tol: float, center=(0.0, 0.0)) -> np.ndarray:
    """Regular polygon inscribed in a circle, chords within ``tol`` (counter-clockwise from +x)."""
    n = max(8, math.ceil(math.pi / math.acos(1.0 - tol / radius)))
    t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.asarray(center) + radius * np.column_stack([np.cos(t), np.sin(t)])


def chord_error(poly: np.ndarray, curves_dense: np.ndarray) -> float:
    """Largest distance of dense curve samples from the polygon (closed), via shapely."""
    ring = shapely.LinearRing(poly)
    return float(shapely.distance(ring, shapely.points(curves_dense)).max())


def _sagitta(curve, t: np.ndarray) -> float:
    """Largest distance of the curve at interval midpoints from the chords between parameters ``t``."""
    p = curve.points(t)
    m = curve.points(0.5 * (t[1:] + t[:-1]))
    a, ab = p[:-1], p[1:] - p[:-1]
    q = m - a
    return float(np.max(np.abs(ab[:, 0] * q[:, 1] - ab[:, 1] * q[:, 0]) / np.hypot(ab[:, 0], ab[:, 1])))


def ruled_polygons(rear: list, front: list, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Polygons of two corresponding loops sampled at the same curve parameters (chords within ``tol``).

    Vertex ``i`` of the rear polygon and vertex ``i`` of the front one are the
    points a ruled B-rep surface joins (equal parameters of corresponding curves).
    """
    out_r, out_f = [], []
    for cr, cf in zip(rear, front, strict=True):
        n = 32
        while True:
            t = np.linspace(0.0, 1.0, n + 1)
            err = max(_sagitta(cr, t), _sagitta(cf, t))
            if err <= 0.8 * tol:
                break
            n = max(2 * n if err > 16 * tol else n + 1, math.ceil(1.05 * n * math.sqrt(err / (0.8 * tol))))
        out_r.append(cr.points(t)[:-1])
        out_f.append(cf.points(t)[:-1])
    return np.vstack(out_r), np.vstack(out_f)


def vertex_correspondence(points: np.ndarray, contour: np.ndarray) -> np.ndarray:
    """Index of the contour vertex each of ``points`` coincides with (raises if one is off its contour)."""
    dist, idx = cKDTree(contour).query(points)
    if len(dist) and dist.max() > 1e-9 * max(1.0, float(np.abs(contour).max())):
        raise ValueError(f"ruled mesh: a prism vertex is {dist.max():.3e} mm off its contour")
    return idx


# The icosahedron: 12 unit vertices (the golden rectangles) and 20 faces, counter-clockwise seen from outside.
_PHI = (1.0 + math.sqrt(5.0)) / 2.0
_ICO_VERTICES = np.array([[-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0], [0, -1, _PHI], [0, 1, _PHI],
                          [0, -1, -_PHI], [0, 1, -_PHI], [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1]],
                         dtype=float) / math.hypot(1.0, _PHI)
_ICO_FACES = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
                       [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
                       [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])


def _geodesic(frequency: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit-sphere geodesic grid: every icosahedron face cut into ``frequency**2`` triangles, the points pushed out
    to the sphere; shared edge points merged (their exact flat positions are equal, so are their projections)."""
    n = frequency
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    keep = i + j <= n
    i, j = i[keep], j[keep]
    index = -np.ones((n + 1, n + 1), dtype=np.int64)
    index[i, j] = np.arange(len(i))
    up = [(index[a, b], index[a + 1, b], index[a, b + 1]) for a in range(n) for b in range(n - a)]
    down = [(index[a + 1, b], index[a + 1, b + 1], index[a, b + 1]) for a in range(n) for b in range(n - a - 1)]
    local = np.array(up + down, dtype=np.int64)
    a, b, c = (_ICO_VERTICES[_ICO_FACES[:, k]] for k in range(3))
    # flat points of every face (20, points, 3): a + (b - a) i / n + (c - a) j / n, exact at shared edges up to rounding
    flat = a[:, None] + (b - a)[:, None] * (i / n)[None, :, None] + (c - a)[:, None] * (j / n)[None, :, None]
    pts = flat.reshape(-1, 3)
    pts = pts / np.linalg.norm(pts, axis=1)[:, None]
    tris = (local[None] + len(i) * np.arange(20)[:, None, None]).reshape(-1, 3)
    unique, inverse = np.unique(np.round(pts, 12), axis=0, return_inverse=True)
    return unique / np.linalg.norm(unique, axis=1)[:, None], inverse.reshape(-1)[tris]


def _sphere_sagitta(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Largest depth of the unit sphere over the grid's triangles: 1 minus each plane's distance from the centre
    (every triangle of the grid is acute, so the foot of the perpendicular lies inside it)."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return float(np.max(1.0 - np.einsum("ij,ij->i", n, a) / np.linalg.norm(n, axis=1)))


@lru_cache(maxsize=8)
def sphere_grid(radius: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of every ball of ``radius``: the coarsest geodesic (icosphere) grid whose triangles all lie within
    ``tol`` of the sphere, centred on the origin (translate it to each ball).

    Returns vertices (n, 3) on the sphere and triangles (m, 3), counter-clockwise seen from outside. One grid for
    every ball: the same triangles, translated. OCC's BRepMesh of a 4 mm ball at the build's settings (0.01 mm,
    11.5 deg) has 2020 triangles and leaves some 0.0206 mm inside the sphere, twice the chord asked
    (tests/test_ball_meshes.py). For a 4 mm ball at 0.01 mm: frequency 8, 1280 triangles, 0.0091 mm deep; a
    latitude-longitude grid of equal steps needs about 45 x 23 cells (1980 triangles) for the same chord.
    """
    if not 0.0 < tol < radius:
        raise ValueError(f"sphere grid: tolerance {tol} mm for a sphere of radius {radius} mm")
    frequency = 1
    while True:
        unit, tris = _geodesic(frequency)
        if radius * _sphere_sagitta(unit, tris) <= tol:
            break
        frequency += 1
    out = radius * unit
    out.setflags(write=False)
    tris.setflags(write=False)
    return out, tris
