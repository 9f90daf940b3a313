"""Planar curve segments and tooth profiles.

A tooth profile is an ordered chain of segments. Every segment can be
evaluated at parameters ``u`` in [0, 1] and returns points together with the
unit *outward* normal (pointing out of the body's material into the space), so
that profiles can be conjugated again without numerical differentiation.

Segments that are exact lines or circular arcs keep their exact description
(:meth:`Segment.exact`) so the CAD layer can hand them to the kernel as true
lines and circles. Generated segments (envelopes) are evaluated on demand from
the segment they were generated from, which makes trimming by a circle exact:
the trimming parameter is found by root finding on the composed map, not by
interpolating between samples.

Units: millimetres and radians.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
from scipy.optimize import brentq, least_squares
from scipy.spatial import cKDTree

__all__ = [
    "ArcSegment",
    "CornerSegment",
    "LineSegment",
    "MIN_EDGE",
    "MappedSegment",
    "Profile",
    "ProfilePoints",
    "Segment",
    "OffsetSegment",
    "SEGMENT_LABELS",
    "TIP_EDGE",
    "cross2",
    "curvature",
    "offset_profile",
    "offset_segment",
    "polar_angle",
    "polygon_area",
    "remove_loops",
    "round_corner",
    "rotate",
    "rotation_matrix",
    "self_intersections",
    "wrap_angle",
]

# Labels used in CSV files and reports (see README, "Output contract").
TIP_EDGE = "tip_edge"  # label of a part's rounded tooth tip edge (flexspline.tip_edge_radius, rigid.tip_edge_radius)
SEGMENT_LABELS = ("tip_arc", "line", "root_arc", "fillet", TIP_EDGE, "land")

# Shortest piece of a segment a rounding may leave (modules). The largest rounding that fits a short land
# consumed all but 1e-7..4e-7 mm of it (the bisection in chain._round_edge converging on the fit); that sliver
# became an edge of the solid shorter than the STL's float32 resolution, and the cutter's STL was not watertight.
MIN_EDGE = 1e-3

_Angle = TypeVar("_Angle", float, np.ndarray)


def rotation_matrix(angle: float) -> np.ndarray:
    """Counter-clockwise rotation by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def rotate(points: np.ndarray, angle: float | np.ndarray) -> np.ndarray:
    """Rotate points (n, 2) counter-clockwise about the origin.

    ``angle`` is a scalar or one angle per point.
    """
    points = np.asarray(points, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def polygon_area(points: np.ndarray) -> float:
    """Signed area of a closed polygon (n, 2), no repeated end point (positive: counter-clockwise)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of the cross product of 2D vectors (broadcasting)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def wrap_angle(angle: _Angle, center: float | None = None) -> _Angle:
    """An angle (rad), or each of an array of angles, moved by whole turns into [center - pi, center + pi)
    (default [-pi, pi))."""
    if center is None:
        return (angle + np.pi) % (2.0 * np.pi) - np.pi
    return center + (angle - center + np.pi) % (2.0 * np.pi) - np.pi


def polar_angle(points: np.ndarray) -> np.ndarray:
    """Angle of each point measured from +y, positive towards -x (counter-clockwise)."""
    points = np.asarray(points, dtype=float)
    return np.arctan2(-points[..., 0], points[..., 1])


# Sampling never lets the normal turn more than this between samples (rad): the
# chord error of a segment of curvature radius rho is then below rho * 1.25e-5.
MAX_TURN_PER_SAMPLE = 0.01


def segment_turn(seg: Segment, samples: int = 65) -> float:
    """Total turning of the normal along a segment (rad)."""
    _, n = seg.evaluate(np.linspace(0.0, 1.0, samples))
    return float(np.sum(np.abs(np.arctan2(cross2(n[:-1], n[1:]), np.einsum("ij,ij->i", n[:-1], n[1:])))))


# Parameter step of the numerical fallback in :meth:`Segment.derivatives`.
DERIVATIVE_STEP = 1e-6


def curvature(seg: Segment, u: np.ndarray) -> np.ndarray:
    """Signed curvature (1/mm) of ``seg`` at parameters ``u``, from its exact derivatives.

    With the unit outward normal ``n`` and the point ``p``, ``dn/ds = k t``:
    ``k = (p' . n') / |p'|^2``, positive where the outline is convex (material
    on the centre-of-curvature side), negative where it is concave. A point
    that does not move while its normal turns (a sharp corner) gives +-inf.
    """
    _, _, dp, dn = seg.derivatives(u)
    num = np.einsum("ij,ij->i", dp, dn)
    den = np.einsum("ij,ij->i", dp, dp)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), np.sign(num) * np.inf)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


class Segment:
    """A parametrised piece of a profile; ``u`` runs over [0, 1]."""

    label: str
    kind: str = "curve"  # "line", "arc" or "curve"

    def evaluate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points (n, 2) and unit outward normals (n, 2) at parameters ``u``.

        Parameters without a valid point (e.g. no conjugate contact) give NaN.
        """
        raise NotImplementedError

    def derivatives(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Points, unit outward normals and their derivatives d/du, each (n, 2).

        Lines, arcs, corners and the conjugation maps of
        :mod:`gearcad.geometry.generation` give exact derivatives (chain rule
        through the map). This fallback, for a segment or map without them
        (the kinematic envelope), differentiates the exact evaluation
        centrally with step :data:`DERIVATIVE_STEP` (one-sided at the ends).
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        lo, hi = np.clip(u - DERIVATIVE_STEP, 0.0, 1.0), np.clip(u + DERIVATIVE_STEP, 0.0, 1.0)
        p, n = self.evaluate(u)
        p_lo, n_lo = self.evaluate(lo)
        p_hi, n_hi = self.evaluate(hi)
        du = (hi - lo)[:, None]
        return p, n, (p_hi - p_lo) / du, (n_hi - n_lo) / du

    def sub(self, u0: float, u1: float) -> Segment:
        """The part of this segment between parameters ``u0`` and ``u1``."""
        return _SubSegment(self, u0, u1)

    def mirrored(self) -> Segment:
        """Mirror image in the y axis, traversed in the opposite direction."""
        return _MirroredSegment(self)

    def exact(self) -> dict | None:
        """Exact description for CAD: ``{"type": "line"|"arc", ...}`` or None."""
        return None

    # Conveniences -----------------------------------------------------
    @property
    def start(self) -> np.ndarray:
        return self.evaluate(np.array([0.0]))[0][0]

    @property
    def end(self) -> np.ndarray:
        return self.evaluate(np.array([1.0]))[0][0]

    def length(self, samples: int = 65) -> float:
        pts, _ = self.evaluate(np.linspace(0.0, 1.0, samples))
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


@dataclass(eq=False)
class LineSegment(Segment):
    """Straight segment from ``p0`` to ``p1`` with a constant outward normal."""

    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray
    label: str
    kind: str = field(default="line", init=False)

    def __post_init__(self):
        self.p0 = np.asarray(self.p0, dtype=float)
        self.p1 = np.asarray(self.p1, dtype=float)
        self.normal = _unit(np.asarray(self.normal, dtype=float))

    def evaluate(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))[:, None]
        pts = self.p0 + u * (self.p1 - self.p0)
        return pts, np.broadcast_to(self.normal, pts.shape).copy()

    def derivatives(self, u):
        p, n = self.evaluate(u)
        return p, n, np.broadcast_to(self.p1 - self.p0, p.shape).copy(), np.zeros_like(n)

    def sub(self, u0, u1):
        d = self.p1 - self.p0
        return LineSegment(self.p0 + u0 * d, self.p0 + u1 * d, self.normal, self.label)

    def mirrored(self):
        m = np.array([-1.0, 1.0])
        return LineSegment(self.p1 * m, self.p0 * m, self.normal * m, self.label)

    def exact(self):
        return {"type": "line", "start": self.p0.copy(), "end": self.p1.copy()}


@dataclass(eq=False)
class ArcSegment(Segment):
    """Circular arc from angle ``a0`` to ``a1`` (rad, from +x, counter-clockwise).

    ``convex`` means the material is on the centre's side, so the outward
    normal points away from the centre; otherwise towards it.
    """

    center: np.ndarray
    radius: float
    a0: float
    a1: float
    convex: bool
    label: str
    kind: str = field(default="arc", init=False)

    def __post_init__(self):
        self.center = np.asarray(self.center, dtype=float)
        self.radius = float(self.radius)

    def evaluate(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        a = self.a0 + u * (self.a1 - self.a0)
        radial = np.stack([np.cos(a), np.sin(a)], axis=-1)
        pts = self.center + self.radius * radial
        return pts, (radial if self.convex else -radial)

    def derivatives(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        p, n = self.evaluate(u)
        da = self.a1 - self.a0
        a = self.a0 + u * da
        dradial = da * np.stack([-np.sin(a), np.cos(a)], axis=-1)
        return p, n, self.radius * dradial, (dradial if self.convex else -dradial)

    def sub(self, u0, u1):
        da = self.a1 - self.a0
        return ArcSegment(self.center, self.radius, self.a0 + u0 * da, self.a0 + u1 * da, self.convex, self.label)

    def mirrored(self):
        c = self.center * np.array([-1.0, 1.0])
        return ArcSegment(c, self.radius, np.pi - self.a1, np.pi - self.a0, self.convex, self.label)

    def exact(self):
        pts, _ = self.evaluate(np.array([0.0, 0.5, 1.0]))
        return {
            "type": "arc",
            "center": self.center.copy(),
            "radius": self.radius,
            "start": pts[0],
            "mid": pts[1],
            "end": pts[2],
        }

    @classmethod
    def through(cls, center, radius, p_start, p_end, convex, label, ccw: bool | None = None) -> ArcSegment:
        """Arc of given centre and radius from the direction of ``p_start`` to that of ``p_end``.

        The shorter way round is taken unless ``ccw`` forces the sense.
        """
        center = np.asarray(center, dtype=float)
        a0 = float(np.arctan2(*(np.asarray(p_start) - center)[::-1]))
        a1 = float(np.arctan2(*(np.asarray(p_end) - center)[::-1]))
        d = wrap_angle(a1 - a0)
        if ccw is True and d < 0:
            d += 2 * np.pi
        elif ccw is False and d > 0:
            d -= 2 * np.pi
        return cls(center, radius, a0, a0 + d, convex, label)


@dataclass(eq=False)
class CornerSegment(Segment):
    """A sharp convex corner: one point whose outward normal turns from ``n0`` to ``n1``.

    Generating tools with corners sweep a fan of normals there; conjugating
    this segment gives the trochoid the corner cuts.
    """

    point: np.ndarray
    n0: np.ndarray
    n1: np.ndarray
    label: str

    def __post_init__(self):
        self.point = np.asarray(self.point, dtype=float)
        self.n0 = _unit(np.asarray(self.n0, dtype=float))
        self.n1 = _unit(np.asarray(self.n1, dtype=float))
        self._b0 = float(np.arctan2(self.n0[1], self.n0[0]))
        self._db = float(np.arctan2(cross2(self.n0, self.n1), np.dot(self.n0, self.n1)))

    @property
    def turn(self) -> float:
        """Signed turn of the normal across the corner (rad)."""
        return self._db

    def evaluate(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        b = self._b0 + u * self._db
        normals = np.stack([np.cos(b), np.sin(b)], axis=-1)
        return np.broadcast_to(self.point, normals.shape).copy(), normals

    def derivatives(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        p, n = self.evaluate(u)
        b = self._b0 + u * self._db
        return p, n, np.zeros_like(p), self._db * np.stack([-np.sin(b), np.cos(b)], axis=-1)

    def sub(self, u0, u1):
        b0, b1 = self._b0 + u0 * self._db, self._b0 + u1 * self._db
        return CornerSegment(self.point, [np.cos(b0), np.sin(b0)], [np.cos(b1), np.sin(b1)], self.label)

    def mirrored(self):
        m = np.array([-1.0, 1.0])
        return CornerSegment(self.point * m, self.n1 * m, self.n0 * m, self.label)

    def length(self, samples: int = 65) -> float:
        return 0.0


Mapping = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(eq=False)
class MappedSegment(Segment):
    """The image of ``source`` under a pointwise map of (point, normal) pairs.

    Conjugation (the tooth-profile normal method) is such a map: each tool
    point with its normal gives one generated point with its normal.
    """

    source: Segment
    mapping: Mapping
    label: str

    def evaluate(self, u):
        p, n = self.source.evaluate(u)
        return self.mapping(p, n)

    def derivatives(self, u):
        tangent = getattr(self.mapping, "tangent", None)
        if tangent is None:
            return Segment.derivatives(self, u)
        return tangent(*self.source.derivatives(u))

    def sub(self, u0, u1):
        return MappedSegment(self.source.sub(u0, u1), self.mapping, self.label)


@dataclass(eq=False)
class _SubSegment(Segment):
    base: Segment
    u0: float
    u1: float

    def __post_init__(self):
        self.label = self.base.label
        self.kind = self.base.kind

    def evaluate(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        return self.base.evaluate(self.u0 + u * (self.u1 - self.u0))

    def derivatives(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        p, n, dp, dn = self.base.derivatives(self.u0 + u * (self.u1 - self.u0))
        return p, n, dp * (self.u1 - self.u0), dn * (self.u1 - self.u0)

    def sub(self, u0, u1):
        d = self.u1 - self.u0
        return _SubSegment(self.base, self.u0 + u0 * d, self.u0 + u1 * d)


@dataclass(eq=False)
class _MirroredSegment(Segment):
    base: Segment

    def __post_init__(self):
        self.label = self.base.label
        self.kind = self.base.kind

    def evaluate(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        p, n = self.base.evaluate(1.0 - u)
        m = np.array([-1.0, 1.0])
        return p * m, n * m

    def derivatives(self, u):
        u = np.atleast_1d(np.asarray(u, dtype=float))
        p, n, dp, dn = self.base.derivatives(1.0 - u)
        m = np.array([-1.0, 1.0])
        return p * m, n * m, -dp * m, -dn * m

    def mirrored(self):
        return self.base

    def length(self, samples: int = 65) -> float:
        return self.base.length(samples)


# ---------------------------------------------------------------------------
# Root finding along segments


def find_parameter(
    segment: Segment,
    func: Callable[[np.ndarray, np.ndarray], np.ndarray],
    samples: int = 257,
    which: str = "first",
) -> float | None:
    """Parameter ``u`` where ``func(points, normals)`` changes sign along ``segment``.

    ``func`` is evaluated on a grid to bracket the root, which is then refined
    with Brent's method to machine precision. Returns None without a crossing.
    """
    u = np.linspace(0.0, 1.0, samples)
    p, n = segment.evaluate(u)
    f = func(p, n)
    ok = np.isfinite(f)
    idx = np.nonzero(ok[:-1] & ok[1:] & (np.sign(f[:-1]) != np.sign(f[1:])))[0]
    if len(idx) == 0:
        exact = np.nonzero(ok & (f == 0.0))[0]
        return float(u[exact[0]]) if len(exact) else None
    i = idx[0] if which == "first" else idx[-1]

    def scalar(t: float) -> float:
        pp, nn = segment.evaluate(np.array([t]))
        return float(func(pp, nn)[0])

    return float(brentq(scalar, u[i], u[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def valid_range(segment: Segment, samples: int = 257) -> tuple[float, float] | None:
    """The contiguous parameter range over which ``segment`` evaluates to finite points.

    Assumes the valid part is one interval; its ends are refined by bisection.
    """
    u = np.linspace(0.0, 1.0, samples)
    p, _ = segment.evaluate(u)
    ok = np.all(np.isfinite(p), axis=1)
    if not ok.any():
        return None
    i0, i1 = int(np.argmax(ok)), int(len(ok) - 1 - np.argmax(ok[::-1]))

    def ok_at(t: float) -> bool:
        pp, _ = segment.evaluate(np.array([t]))
        return bool(np.all(np.isfinite(pp)))

    def bisect(bad: float, good: float) -> float:
        for _ in range(60):
            mid = 0.5 * (bad + good)
            if ok_at(mid):
                good = mid
            else:
                bad = mid
        return good

    lo = u[i0] if i0 == 0 else bisect(u[i0 - 1], u[i0])
    hi = u[i1] if i1 == len(u) - 1 else bisect(u[i1 + 1], u[i1])
    return float(lo), float(hi)


# ---------------------------------------------------------------------------
# Profiles


@dataclass
class ProfilePoints:
    """Sampled profile: ordered points, unit outward normals, segment labels."""

    points: np.ndarray
    normals: np.ndarray
    labels: np.ndarray
    segment_index: np.ndarray

    def __len__(self) -> int:
        return len(self.points)


@dataclass
class Profile:
    """An ordered chain of segments describing (part of) a tooth outline.

    Attributes:
        name: what the profile is, e.g. ``"flexspline"``.
        segments: the chain, consecutive segments sharing end points.
    """

    name: str
    segments: list[Segment]

    def sample(self, points: int, min_per_segment: int = 3) -> ProfilePoints:
        """About ``points`` samples distributed along the chain by length.

        Zero-length segments (corners of tools) contribute no samples; shared
        end points appear once.
        """
        lengths = np.array([s.length() for s in self.segments])
        total = lengths.sum()
        pts: list[np.ndarray] = []
        nrm: list[np.ndarray] = []
        lab: list[np.ndarray] = []
        idx: list[np.ndarray] = []
        for k, (seg, length) in enumerate(zip(self.segments, lengths, strict=True)):
            if length <= 0.0:
                continue
            # by length, but never coarser than MAX_TURN_PER_SAMPLE of normal turn (short, curved fillets)
            count = max(min_per_segment, int(np.ceil(points * length / total)) + 1,
                        int(np.ceil(segment_turn(seg) / MAX_TURN_PER_SAMPLE)) + 1)
            u = np.linspace(0.0, 1.0, count)
            p, n = seg.evaluate(u)
            if pts and np.linalg.norm(p[0] - pts[-1][-1]) < 1e-12 * max(1.0, np.abs(p[0]).max()):
                p, n = p[1:], n[1:]
            pts.append(p)
            nrm.append(n)
            lab.append(np.full(len(p), seg.label, dtype=object))
            idx.append(np.full(len(p), k))
        return ProfilePoints(np.concatenate(pts), np.concatenate(nrm), np.concatenate(lab), np.concatenate(idx))

    def mirrored_full(self, name: str | None = None) -> Profile:
        """This half (ending on the y axis) followed by its mirror image: a whole, symmetric outline."""
        back = [s.mirrored() for s in reversed(self.segments)]
        return Profile(name or self.name, list(self.segments) + back)


# ---------------------------------------------------------------------------
# Polyline checks


def self_intersections(points: np.ndarray, closed: bool = False) -> list[tuple[int, int, np.ndarray]]:
    """Proper crossings between non-adjacent edges of a polyline.

    Returns ``(i, j, point)`` for edges ``i < j`` (edge ``i`` joins points
    ``i`` and ``i+1``). Vectorised O(n^2) with a bounding-box prefilter, which
    is fast for the few thousand points of a tooth.
    """
    p = np.asarray(points, dtype=float)
    if closed:
        p = np.vstack([p, p[:1]])
    a, b = p[:-1], p[1:]
    n = len(a)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    found: list[tuple[int, int, np.ndarray]] = []
    block = 512
    for s in range(0, n, block):
        i = np.arange(s, min(s + block, n))
        # candidate pairs j > i + 1 with overlapping boxes
        ov = (
            (lo[i, None, 0] <= hi[None, :, 0])
            & (hi[i, None, 0] >= lo[None, :, 0])
            & (lo[i, None, 1] <= hi[None, :, 1])
            & (hi[i, None, 1] >= lo[None, :, 1])
        )
        jj = np.arange(n)[None, :]
        ov &= jj > (i[:, None] + 1)
        if closed:
            ov &= ~((i[:, None] == 0) & (jj == n - 1))
        ii, jx = np.nonzero(ov)
        if len(ii) == 0:
            continue
        ii = i[ii]
        d1, d2 = b[ii] - a[ii], b[jx] - a[jx]
        den = cross2(d1, d2)
        r = a[jx] - a[ii]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = cross2(r, d2) / den
            v = cross2(r, d1) / den
        hit = (np.abs(den) > 0) & (t > 0) & (t < 1) & (v > 0) & (v < 1)
        for k in np.nonzero(hit)[0]:
            found.append((int(ii[k]), int(jx[k]), a[ii[k]] + t[k] * d1[k]))
    return found


def remove_loops(points: np.ndarray) -> tuple[np.ndarray, list[dict]]:
    """Cut the loops of a self-intersecting open polyline.

    Each loop between a crossing's two edges is removed and replaced by the
    crossing point. Returns the cleaned points and, per loop, its size: the
    largest distance of a removed point from the crossing and the number of
    removed points.
    """
    p = np.asarray(points, dtype=float)
    loops: list[dict] = []
    while True:
        hits = self_intersections(p)
        if not hits:
            return p, loops
        i, j, x = max(hits, key=lambda h: h[1] - h[0])
        removed = p[i + 1 : j + 1]
        loops.append(
            {
                "points_removed": int(len(removed)),
                "size_mm": float(np.max(np.linalg.norm(removed - x, axis=1))),
                "at": x.tolist(),
            }
        )
        p = np.vstack([p[: i + 1], x[None, :], p[j + 1 :]])


def polyline_distance(query: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Shortest distance from each query point to a polyline (exact, per edge).

    Only edges that can hold the nearest point are measured: with ``d`` the distance to the nearest
    vertex (a k-d tree) and ``L`` the longest edge, an edge closer than ``d`` has an end point within
    ``d + L / 2``. The edges either side of the query's :data:`NEAR_VERTICES` nearest vertices are measured
    at once; where the farthest of those vertices is still within ``d + L / 2`` (a polyline with an edge much
    longer than its spacing), the edges of every vertex within that reach are. Either way the minimum over
    the candidate edges is the exact minimum over all edges.
    """
    q = np.asarray(query, dtype=float).reshape(-1, 2)
    poly = np.asarray(polyline, dtype=float)
    if len(q) == 0:
        return np.empty(0)
    if len(poly) == 1:
        return np.linalg.norm(q - poly[0], axis=1)
    a, d = poly[:-1], np.diff(poly, axis=0)
    dd = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    dd[dd == 0] = 1.0
    tree = cKDTree(poly)
    k = min(NEAR_VERTICES, len(poly))
    vertex_dist, vertex = tree.query(q, k=k)
    vertex_dist, vertex = vertex_dist.reshape(len(q), k), vertex.reshape(len(q), k)
    reach = vertex_dist[:, 0] + 0.5 * float(np.sqrt(dd.max())) * (1.0 + 1e-9) + 1e-12
    # the edges before and after each near vertex: (queries, 2 k); the first and last vertex repeat an edge
    edge = np.clip(np.concatenate([vertex - 1, vertex], axis=1), 0, len(a) - 1)
    out = _edge_distance(q[:, None, :], a[edge], d[edge], dd[edge]).min(axis=1)
    open_ = np.flatnonzero(vertex_dist[:, -1] <= reach) if k < len(poly) else np.empty(0, dtype=int)
    if len(open_):  # vertices within reach beyond the k nearest: every vertex within reach
        near_vertices = tree.query_ball_point(q[open_], reach[open_])
        counts = np.array([len(v) for v in near_vertices])
        owner = np.repeat(np.arange(len(open_)), counts)
        ball = np.concatenate([np.asarray(v, dtype=int) for v in near_vertices])
        edge = np.clip(np.concatenate([ball - 1, ball]), 0, len(a) - 1)
        owner = np.concatenate([owner, owner])
        dist = _edge_distance(q[open_][owner], a[edge], d[edge], dd[edge])
        least = np.full(len(open_), np.inf)
        np.minimum.at(least, owner, dist)
        out[open_] = least
    return out


NEAR_VERTICES = 4
"""Nearest vertices whose edges :func:`polyline_distance` measures for every query at once."""


def _edge_distance(q: np.ndarray, a: np.ndarray, d: np.ndarray, dd: np.ndarray) -> np.ndarray:
    """Distance of points ``q`` from the edges ``a + t d`` (``0 <= t <= 1``, ``dd = |d|^2``), elementwise."""
    rx, ry = q[..., 0] - a[..., 0], q[..., 1] - a[..., 1]
    t = np.clip((rx * d[..., 0] + ry * d[..., 1]) / dd, 0.0, 1.0)
    ex, ey = rx - t * d[..., 0], ry - t * d[..., 1]
    return np.sqrt(ex * ex + ey * ey)


def corner_between(a: Segment, b: Segment, label: str, tol: float = 1e-10) -> CornerSegment | None:
    """The convex corner joining segment ``a``'s end to segment ``b``'s start, if any.

    A corner is convex (a fan of normals, which generates a trochoid) where
    the path turns into the material; concave corners and tangent joins give
    None.
    """
    pa, na = a.evaluate(np.array([1.0]))
    pb, nb = b.evaluate(np.array([0.0]))
    na, nb = na[0], nb[0]
    if abs(cross2(na, nb)) < tol and np.dot(na, nb) > 0:
        return None
    # direction of travel leaving the corner
    tb = b.evaluate(np.array([0.0, 1e-6]))[0]
    t_out = tb[1] - tb[0]
    if np.linalg.norm(t_out) == 0:
        return None
    if np.dot(t_out, na) < 0:  # turns into the material: convex
        return CornerSegment(pa[0], na, nb, label)
    return None


def chain_with_corners(segments: Sequence[Segment], corner_label: Callable[[Segment, Segment], str]) -> list[Segment]:
    """Insert a :class:`CornerSegment` wherever consecutive segments meet at a convex corner."""
    out: list[Segment] = []
    for k, seg in enumerate(segments):
        if k > 0:
            c = corner_between(segments[k - 1], seg, corner_label(segments[k - 1], seg))
            if c is not None:
                out.append(c)
        out.append(seg)
    return out


def translated(seg: Segment, offset: np.ndarray) -> Segment:
    """A line or arc segment moved by ``offset`` (exact)."""
    offset = np.asarray(offset, dtype=float)
    if isinstance(seg, LineSegment):
        return LineSegment(seg.p0 + offset, seg.p1 + offset, seg.normal, seg.label)
    if isinstance(seg, ArcSegment):
        return ArcSegment(seg.center + offset, seg.radius, seg.a0, seg.a1, seg.convex, seg.label)
    raise TypeError(f"cannot translate {type(seg).__name__} exactly")


# ---------------------------------------------------------------------------
# Normal offsets (flank clearance of printed parts)


@dataclass(eq=False)
class OffsetSegment(Segment):
    """A generated segment moved by ``distance`` along its own exact outward normals."""

    base: Segment
    distance: float

    def __post_init__(self):
        self.label = self.base.label
        self.kind = "curve"

    def evaluate(self, u):
        p, n = self.base.evaluate(u)
        return p + self.distance * n, n

    def derivatives(self, u):
        p, n, dp, dn = self.base.derivatives(u)
        return p + self.distance * n, n, dp + self.distance * dn, dn


def offset_segment(seg: Segment, distance: float) -> Segment:
    """``seg`` moved by ``distance`` along its outward normal (positive: grows the material).

    Lines shift, arcs change their radius exactly (same centre), curves move
    point by point along their exact normals.
    """
    if isinstance(seg, LineSegment):
        d = distance * seg.normal
        return LineSegment(seg.p0 + d, seg.p1 + d, seg.normal, seg.label)
    if isinstance(seg, ArcSegment):
        radius = seg.radius + distance if seg.convex else seg.radius - distance
        if radius <= 0:
            raise ValueError(f"offset {distance} mm removes the arc of radius {seg.radius} mm ({seg.label})")
        return ArcSegment(seg.center, radius, seg.a0, seg.a1, seg.convex, seg.label)
    return OffsetSegment(seg, float(distance))


def _intersect_ends(a: Segment, b: Segment) -> tuple[float, float] | None:
    """Parameters (u on ``a``, v on ``b``) where ``a``'s end region crosses ``b``'s start region."""
    def fun(x):
        pa, _ = a.evaluate(np.array([x[0]]))
        pb, _ = b.evaluate(np.array([x[1]]))
        return (pa - pb)[0]

    scale = max(1.0, float(np.abs(a.end).max()))
    for x0 in ([1.0, 0.0], [0.9, 0.1], [0.5, 0.5]):
        res = least_squares(fun, x0, bounds=([0.0, 0.0], [1.0, 1.0]), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.linalg.norm(res.fun) < 1e-11 * scale:
            return float(res.x[0]), float(res.x[1])
    return None


def offset_profile(profile: Profile, distance: float, join_tol: float = 1e-9) -> Profile:
    """Normal offset of a whole profile chain by ``distance`` (positive: grows the material).

    Tangent joins stay joined. Where the chain has a corner, the two offset
    neighbours either cross (they are trimmed at the crossing) or leave a gap
    (closed by an exact arc of radius ``|distance|`` about the corner, as a
    true offset curve does). Zero-length corner segments are dropped, and so is
    a convex arc that the offset shrinks to nothing (radius <= ``-distance``,
    e.g. a small tip-edge rounding under a print clearance): its offset
    neighbours cross, as at a corner.

    Raises:
        ValueError: the offset is too large for a segment or a corner.
    """
    if distance == 0.0:
        return profile

    def vanishes(s: Segment) -> bool:
        return isinstance(s, ArcSegment) and s.convex and s.radius + distance <= 0.0

    kept = [s for s in profile.segments if not isinstance(s, CornerSegment) and not vanishes(s)]
    if not kept:
        raise ValueError(f"offset {distance} mm removes every segment of {profile.name}")
    segs = [offset_segment(s, distance) for s in kept]
    corners = [s.start for s in kept][1:]
    out: list[Segment] = [segs[0]]
    for k in range(1, len(segs)):
        a, b = out[-1], segs[k]
        if np.linalg.norm(a.end - b.start) <= join_tol:
            out.append(b)
            continue
        hit = _intersect_ends(a, b)
        if hit is not None and 0.0 < hit[0] and hit[1] < 1.0:
            out[-1] = a.sub(0.0, hit[0])
            out.append(b.sub(hit[1], 1.0))
            continue
        c = corners[k - 1]
        if (abs(np.linalg.norm(a.end - c) - abs(distance)) > 1e-9
                or abs(np.linalg.norm(b.start - c) - abs(distance)) > 1e-9):
            raise ValueError(f"offset {distance} mm: cannot join {a.label} and {b.label} at {c}")
        out.append(ArcSegment.through(c, abs(distance), a.end, b.start, convex=distance > 0, label="fillet"))
        out.append(b)
    return Profile(profile.name, out)


def rotated(seg: Segment, angle: float) -> Segment:
    """A line or arc segment turned counter-clockwise about the origin by ``angle`` (exact)."""
    if isinstance(seg, LineSegment):
        return LineSegment(rotate(seg.p0, angle), rotate(seg.p1, angle), rotate(seg.normal, angle), seg.label)
    if isinstance(seg, ArcSegment):
        return ArcSegment(rotate(seg.center, angle), seg.radius, seg.a0 + angle, seg.a1 + angle, seg.convex, seg.label)
    raise TypeError(f"cannot rotate {type(seg).__name__} exactly")


# ---------------------------------------------------------------------------
# Rounding a convex corner


def _exact_offset_gap(seg: Segment, offset: float) -> Callable[[np.ndarray], np.ndarray]:
    """For an exact line or arc: signed gap of points from the curve moved ``offset`` along its outward normal."""
    if isinstance(seg, LineSegment):
        return lambda q: (q - seg.p0) @ seg.normal - offset
    if isinstance(seg, ArcSegment):
        offset_radius = seg.radius + offset if seg.convex else seg.radius - offset
        return lambda q: np.hypot(q[:, 0] - seg.center[0], q[:, 1] - seg.center[1]) - offset_radius
    raise TypeError(f"rounding needs an exact line or arc on one side, got {type(seg).__name__}")


def _foot_parameter(seg: Segment, q: np.ndarray) -> float:
    """Parameter of the foot of the perpendicular from ``q`` onto an exact line or arc (unbounded)."""
    if isinstance(seg, LineSegment):
        d = seg.p1 - seg.p0
        return float((q - seg.p0) @ d / (d @ d))
    assert isinstance(seg, ArcSegment)
    a = float(np.arctan2(q[1] - seg.center[1], q[0] - seg.center[0]))
    span = seg.a1 - seg.a0
    mid = seg.a0 + 0.5 * span
    a = wrap_angle(a, mid)
    return (a - seg.a0) / span


def round_corner(a: Segment, b: Segment, radius: float, label: str = "fillet") -> list[Segment] | None:
    """Round the corner where ``a`` ends and ``b`` starts by an arc of ``radius`` tangent to both.

    At a convex corner the rounding's centre lies ``radius`` inside the material from both curves
    (the corner is cut off), at a concave one ``radius`` outside (the corner is filled). One of the two
    segments must be an exact line or arc (the other may be any segment, e.g. a generated flank): the
    centre is found by root finding along the other one's offset, so the tangent points are exact.

    Returns:
        ``[a trimmed, rounding arc, b trimmed]``, or None when the rounding does not fit (a tangent
        point would lie beyond either segment).

    Raises:
        ValueError: the segments meet tangentially (no corner).
    """
    convex = corner_between(a, b, label) is not None
    na, nb = a.evaluate(np.array([1.0]))[1][0], b.evaluate(np.array([0.0]))[1][0]
    if not convex and abs(float(np.arctan2(cross2(na, nb), na @ nb))) < 1e-10:
        raise ValueError(f"{a.label} and {b.label} meet tangentially: no corner to round")
    offset = -radius if convex else radius  # the centre's offset along the outward normal
    exact_b = isinstance(b, (LineSegment, ArcSegment))
    general, exact = (a, b) if exact_b else (b, a)
    gap = _exact_offset_gap(exact, offset)
    u = find_parameter(general, lambda p, n: gap(p + offset * n), which="last" if exact_b else "first")
    if u is None:
        return None
    p, n = general.evaluate(np.array([u]))
    center = p[0] + offset * n[0]
    v = _foot_parameter(exact, center)
    if not 0.0 <= v <= 1.0:
        return None
    foot = exact.evaluate(np.array([v]))[0][0]
    start, end = (p[0], foot) if exact_b else (foot, p[0])
    ua, ub = (u, v) if exact_b else (v, u)
    if ua <= 0.0 or ub >= 1.0:
        return None
    rounding = ArcSegment.through(center, radius, start, end, convex, label)
    return [a.sub(0.0, ua), rounding, b.sub(ub, 1.0)]
