"""Profiles -> planar edges: exact lines and arcs, approximated B-splines, toothed wires.

A gear outline is built from one pitch of its profile (one tooth or one
tooth space): exact lines and circles where the profile has them, otherwise a
B-spline *approximating* the profile's points within a stated tolerance with
few poles (never an interpolation through hundreds of points). The right half
is the exact mirror image of the left half; the pitch is rotated ``z`` times
into one closed wire, from which the face is made and extruded once.

Every edge is also kept as a typed curve (:class:`Line2D`, :class:`Arc2D`,
:class:`BSpline2D`: plain numbers), from which the
DXF outlines are written, so DXF and STEP carry the same geometry.

Units: mm and rad; the sketch plane is XY, the gear axis Z.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from build123d import Face, Wire
from OCP.Approx import Approx_ParametrizationType
from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakeWire,
    BRepBuilderAPI_Transform,
)
from OCP.GC import GC_MakeArcOfCircle
from OCP.Geom import Geom_BSplineCurve, Geom_TrimmedCurve
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_PointsToBSpline, GeomAPI_ProjectPointOnCurve
from OCP.gp import gp_Ax1, gp_Ax2, gp_Circ, gp_Dir, gp_Pln, gp_Pnt, gp_Trsf
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopoDS import TopoDS, TopoDS_Edge

from gearcad.errors import DesignError, GeometryError
from gearcad.geometry.curves import (
    Profile,
    Segment,
    offset_profile,
    polygon_area,
    polyline_distance,
    rotate,
    segment_turn,
    wrap_angle,
)

__all__ = ["Arc2D", "BSpline2D", "Curve2D", "Line2D", "ToothSketch", "approximate_points", "bspline_points",
           "circle_curve", "closed_wire", "curve_points", "loop_splines", "planar_face",
           "signed_area", "sketch_profile", "toothed_wire"]

_MIRROR = np.array([-1.0, 1.0])
_EVAL_CHUNK = 4096  # points per block of the vectorised B-spline evaluation
_KERNEL_POINTS = 8  # up to this many points of one B-spline, one kernel call each is cheaper than the vectorised pass


class _Curve:
    """What every planar curve offers: end points from its parametrisation, its kernel edge."""

    label: str
    kind: ClassVar[str]  # the report's name of the curve type (sketch_edges_per_pitch)

    @property
    def is_full_circle(self) -> bool:
        return False

    def points(self, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @property
    def start(self) -> np.ndarray:
        return self.points(np.array([0.0]))[0]

    @property
    def end(self) -> np.ndarray:
        return self.points(np.array([1.0]))[0]


@dataclass
class Line2D(_Curve):
    """A straight edge from ``p0`` to ``p1`` (mm)."""

    p0: np.ndarray
    p1: np.ndarray
    label: str
    kind: ClassVar[str] = "line"

    def points(self, u: np.ndarray) -> np.ndarray:
        """Points at normalised parameters ``u`` in [0, 1]."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        return self.p0 + u[:, None] * (self.p1 - self.p0)

    def rotated(self, angle: float) -> Line2D:
        return Line2D(rotate(self.p0, angle), rotate(self.p1, angle), self.label)

    def mirrored(self) -> Line2D:
        """Mirror image in the y axis, traversed the other way (so a mirrored half chains on)."""
        return Line2D(self.p1 * _MIRROR, self.p0 * _MIRROR, self.label)

    def edge(self) -> TopoDS_Edge:
        """The kernel edge: a true line."""
        p0, p1 = self.p0, self.p1
        return _made(BRepBuilderAPI_MakeEdge(gp_Pnt(float(p0[0]), float(p0[1]), 0.0),
                                             gp_Pnt(float(p1[0]), float(p1[1]), 0.0)), self)


@dataclass
class Arc2D(_Curve):
    """A circular arc: ``center``, ``radius``, from angle ``a0`` to ``a1`` in traversal order (rad from +x)."""

    center: np.ndarray
    radius: float
    a0: float
    a1: float
    label: str
    kind: ClassVar[str] = "arc"

    def points(self, u: np.ndarray) -> np.ndarray:
        """Points at normalised parameters ``u`` in [0, 1]."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        a = self.a0 + u * (self.a1 - self.a0)
        return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def rotated(self, angle: float) -> Arc2D:
        return Arc2D(rotate(self.center, angle), self.radius, self.a0 + angle, self.a1 + angle, self.label)

    def mirrored(self) -> Arc2D:
        """Mirror image in the y axis, traversed the other way (so a mirrored half chains on)."""
        return Arc2D(self.center * _MIRROR, self.radius, math.pi - self.a1, math.pi - self.a0, self.label)

    @property
    def is_full_circle(self) -> bool:
        return abs(abs(self.a1 - self.a0) - 2 * math.pi) < 1e-12

    def _circle(self) -> gp_Circ:
        return gp_Circ(gp_Ax2(gp_Pnt(float(self.center[0]), float(self.center[1]), 0.0), gp_Dir(0, 0, 1)),
                       float(self.radius))

    def geom(self) -> Geom_TrimmedCurve:
        """The OCC trimmed circle."""
        lo, hi = sorted((self.a0, self.a1))
        return GC_MakeArcOfCircle(self._circle(), float(lo), float(hi), True).Value()

    def edge(self) -> TopoDS_Edge:
        """The kernel edge: a true circle (or arc of one)."""
        return _made(BRepBuilderAPI_MakeEdge(self._circle()) if self.is_full_circle
                     else BRepBuilderAPI_MakeEdge(self.geom()), self)


@dataclass
class BSpline2D(_Curve):
    """A B-spline: ``poles`` (n, 2), flat ``knots`` (with repeats), ``degree``.

    ``occ`` is the kernel curve, made from the numbers on first use (or the
    curve the numbers were read from); it is not part of the value.
    """

    poles: np.ndarray
    knots: np.ndarray
    degree: int
    label: str
    occ: Geom_BSplineCurve | None = field(default=None, repr=False, compare=False)
    kind: ClassVar[str] = "bspline"

    def geom(self) -> Geom_BSplineCurve:
        """The OCC curve."""
        if self.occ is None:
            poles = TColgp_Array1OfPnt(1, len(self.poles))
            for i, (x, y) in enumerate(self.poles):
                poles.SetValue(i + 1, gp_Pnt(float(x), float(y), 0.0))
            uniq, mult = _knots_mults(np.asarray(self.knots))
            ka, ma = TColStd_Array1OfReal(1, len(uniq)), TColStd_Array1OfInteger(1, len(uniq))
            for i, (kv, mv) in enumerate(zip(uniq, mult, strict=True)):
                ka.SetValue(i + 1, float(kv))
                ma.SetValue(i + 1, int(mv))
            self.occ = Geom_BSplineCurve(poles, ka, ma, int(self.degree))
        return self.occ

    def points(self, u: np.ndarray) -> np.ndarray:
        """Points at normalised parameters ``u`` in [0, 1] (of the kernel curve's parameter range).

        The same numbers, bit for bit, as the kernel curve's ``Value``: a few points (end points) from the kernel,
        more at once by :func:`bspline_points`.
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if len(u) > _KERNEL_POINTS:
            return bspline_points([self], [u])[0]
        curve = self.geom()
        t0, t1 = curve.FirstParameter(), curve.LastParameter()
        return np.array([curve.Value(t).Coord()[:2] for t in (t0 + u * (t1 - t0)).tolist()], dtype=float).reshape(-1, 2)

    def flat_knots(self) -> np.ndarray:
        """The knot vector as the kernel curve holds it (each knot repeated by its multiplicity)."""
        uniq, mult = _knots_mults(np.asarray(self.knots))
        return np.repeat(np.asarray(uniq, dtype=float), mult)

    def rotated(self, angle: float) -> BSpline2D:
        return BSpline2D(rotate(self.poles, angle), self.knots, self.degree, self.label)

    def mirrored(self) -> BSpline2D:
        """Mirror image in the y axis, traversed the other way (so a mirrored half chains on)."""
        k = np.asarray(self.knots)
        return BSpline2D((self.poles * _MIRROR)[::-1].copy(), (k[0] + k[-1] - k)[::-1].copy(), self.degree,
                         self.label)

    def edge(self) -> TopoDS_Edge:
        """The kernel edge: the B-spline."""
        return _made(BRepBuilderAPI_MakeEdge(self.geom()), self)


Curve2D = Line2D | Arc2D | BSpline2D
"""One planar edge as plain numbers (mm, rad): what the sketches, the DXF writer and the checks share."""


def bspline_points(curves: Sequence[BSpline2D], params: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Points of each B-spline at its normalised parameters (in [0, 1]), all curves of one degree at once.

    De Boor's algorithm with OpenCASCADE's operation order (``BSplCLib::Eval``: the span's poles blended in
    place, ``p = p * x + (1 - x) * p_next`` with ``x = (k_right - t) / (k_right - k_left)``) and its span
    choice (the span whose first knot is the last one <= t, the last span at the end), vectorised over every
    point: the same bits as ``Geom_BSplineCurve.Value`` (tests/test_sketch_eval.py compares millions of
    points), without a kernel call per point.
    """
    out: list[np.ndarray] = [np.empty((0, 2)) for _ in curves]
    by_degree: dict[int, list[int]] = {}
    for k, c in enumerate(curves):
        by_degree.setdefault(int(c.degree), []).append(k)
    for deg, members in by_degree.items():
        knots, poles, ts, kspans, pspans = [], [], [], [], []
        k_off = p_off = 0
        for k in members:
            c = curves[k]
            flat = c.flat_knots()
            u = np.atleast_1d(np.asarray(params[k], dtype=float))
            t = flat[0] + u * (flat[-1] - flat[0])
            span = np.clip(np.searchsorted(flat, t, side="right") - 1, deg, len(flat) - deg - 2)
            ts.append(t)
            knots.append(flat)
            poles.append(np.asarray(c.poles, dtype=float))
            if len(flat) != len(c.poles) + deg + 1:
                raise GeometryError(f"{c.label}: {len(flat)} knots for {len(c.poles)} poles of degree {deg}")
            kspans.append(span + k_off)  # each point's span in the stacked knots; its last pole has its index
            pspans.append(span + p_off)
            k_off += len(flat)
            p_off += len(c.poles)
        all_k, all_p, t = np.concatenate(knots), np.concatenate(poles), np.concatenate(ts)
        kspan, pspan = np.concatenate(kspans), np.concatenate(pspans)
        sizes = [len(x) for x in ts]
        pts = np.empty((len(t), 2))
        for lo in range(0, len(t), _EVAL_CHUNK):  # rows of one coordinate, contiguous: cache-sized blocks
            sl = slice(lo, lo + _EVAL_CHUNK)
            tk = t[sl]
            knot = all_k[kspan[sl] + np.arange(1 - deg, deg + 1)[:, None]]  # (2 deg, points) around the span
            px, py = np.moveaxis(all_p[pspan[sl] + np.arange(-deg, 1)[:, None]], 2, 0)  # (deg + 1, points) each
            for level in range(deg):
                for i in range(deg - level):
                    right, left = knot[deg + i], knot[level + i]
                    x = (right - tk) / (right - left)
                    y = 1 - x
                    px[i] = px[i] * x + y * px[i + 1]
                    py[i] = py[i] * x + y * py[i + 1]
            pts[sl, 0], pts[sl, 1] = px[0], py[0]
        for k, chunk in zip(members, np.split(pts, np.cumsum(sizes)[:-1]), strict=True):
            out[k] = chunk
    return out


def curve_points(curves: Sequence[Curve2D], params: Sequence[np.ndarray]) -> list[np.ndarray]:
    """``curve.points(u)`` of each curve and its parameters, the B-splines evaluated together
    (:func:`bspline_points`; the same numbers as one curve at a time)."""
    splines = {k: c for k, c in enumerate(curves) if isinstance(c, BSpline2D)}
    batch = dict(zip(splines, bspline_points(list(splines.values()), [params[k] for k in splines]), strict=True))
    return [batch[k] if k in batch else c.points(u) for k, (c, u) in enumerate(zip(curves, params, strict=True))]


def _made(mk: BRepBuilderAPI_MakeEdge, curve: Curve2D) -> TopoDS_Edge:
    if not mk.IsDone():
        raise GeometryError(f"cannot make the {curve.kind} edge {curve.label}")
    return mk.Edge()


def _knots_mults(flat: np.ndarray) -> tuple[list[float], list[int]]:
    uniq: list[float] = []
    mult: list[int] = []
    for k in flat:
        if uniq and abs(k - uniq[-1]) <= 1e-14 * max(1.0, abs(k)):
            mult[-1] += 1
        else:
            uniq.append(float(k))
            mult.append(1)
    return uniq, mult


def _bspline_from_geom(curve, label: str) -> Curve2D:
    poles = np.array([[curve.Pole(i).X(), curve.Pole(i).Y()] for i in range(1, curve.NbPoles() + 1)])
    knots = []
    for i in range(1, curve.NbKnots() + 1):
        knots += [curve.Knot(i)] * curve.Multiplicity(i)
    return BSpline2D(poles, np.array(knots), curve.Degree(), label, occ=curve)


def approximate_points(points: np.ndarray, tol: float, label: str) -> Curve2D:
    """A B-spline (degree 3..8, C2) within ``tol`` of ``points``, through both end points exactly."""
    arr = TColgp_Array1OfPnt(1, len(points))
    for i, (x, y) in enumerate(points):
        arr.SetValue(i + 1, gp_Pnt(float(x), float(y), 0.0))
    fit = GeomAPI_PointsToBSpline(arr, Approx_ParametrizationType.Approx_ChordLength, 3, 8, GeomAbs_C2, tol)
    if not fit.IsDone():
        raise GeometryError(f"B-spline approximation of {label} failed")
    return _bspline_from_geom(fit.Curve(), label)


def loop_splines(points: np.ndarray, pieces: int, tol: float, label: str) -> list[tuple[Curve2D, np.ndarray]]:
    """A closed point loop (no repeated end point) as ``pieces`` approximating B-splines sharing their end points.

    Each spline comes with the points it approximates, for the caller's deviation measure.
    """
    n = len(points)
    step = n // pieces
    out = []
    for k in range(pieces):
        pts = points[np.arange(k * step, (k + 1) * step + 1) % n]
        out.append((approximate_points(pts, tol, label), pts))
    return out


def curve_deviation(curve: Curve2D, reference: np.ndarray) -> float:
    """Largest distance between ``curve`` and a dense reference polyline, both ways (mm)."""
    worst = 0.0
    if not isinstance(curve, Line2D):
        geom = curve.geom()
        proj = GeomAPI_ProjectPointOnCurve()
        for x, y in reference:
            proj.Init(gp_Pnt(float(x), float(y), 0.0), geom)
            if proj.NbPoints():
                worst = max(worst, proj.LowerDistance())
            else:  # beyond the ends: distance to the nearer end
                worst = max(worst, float(min(np.hypot(*(curve.start - (x, y))), np.hypot(*(curve.end - (x, y))))))
    else:
        worst = float(polyline_distance(reference, curve.points(np.array([0.0, 1.0]))).max())
    back = curve.points(np.linspace(0.0, 1.0, 2 * len(reference)))
    return max(worst, float(polyline_distance(back, reference).max()))


def _segment_curve(seg: Segment, tol: float) -> tuple[Curve2D, float]:
    """The kernel description of one profile segment and its measured deviation (mm)."""
    ex = seg.exact()
    turn = segment_turn(seg)
    n_ref = max(64, int(math.ceil(turn / 0.002)) + 1)
    reference, _ = seg.evaluate(np.linspace(0.0, 1.0, 4 * n_ref + 1))
    if ex is not None and ex["type"] == "line":
        c: Curve2D = Line2D(np.asarray(ex["start"], float), np.asarray(ex["end"], float), seg.label)
    elif ex is not None and ex["type"] == "arc":
        ctr = np.asarray(ex["center"], float)
        a0 = math.atan2(*(ex["start"] - ctr)[::-1])
        am = math.atan2(*(ex["mid"] - ctr)[::-1])
        a1 = a0 + 2 * wrap_angle(am - a0)  # the mid point fixes the sense
        c = Arc2D(ctr, float(ex["radius"]), a0, a1, seg.label)
    else:
        return _approx_curve(seg, tol)
    return c, curve_deviation(c, reference)


def _approx_curve(seg: Segment, tol: float) -> tuple[Curve2D, float]:
    """An approximating B-spline of one generated segment, and its measured deviation (mm)."""
    n = max(24, int(math.ceil(segment_turn(seg) / 0.002)) + 1)
    fit_pts, _ = seg.evaluate(np.linspace(0.0, 1.0, n))
    if not np.all(np.isfinite(fit_pts)):
        raise GeometryError(f"segment {seg.label} has no valid points to approximate")
    reference, _ = seg.evaluate(np.linspace(0.0, 1.0, 4 * max(n, 64) + 1))
    c = approximate_points(fit_pts, tol, seg.label)
    return c, curve_deviation(c, reference)


def _same_circle(a: Curve2D, b: Curve2D) -> bool:
    return bool(isinstance(a, Arc2D) and isinstance(b, Arc2D) and abs(a.radius - b.radius) < 1e-9
                and np.linalg.norm(a.center - b.center) < 1e-9)


def _is_mirror_symmetric(segs: list[Segment]) -> bool:
    n = len(segs)
    if n % 2:
        return False
    u = np.linspace(0.0, 1.0, 7)
    for i in range(n // 2):
        pa, _ = segs[i].evaluate(u)
        pb, _ = segs[n - 1 - i].evaluate(1.0 - u)
        if not np.allclose(pa * _MIRROR, pb, atol=1e-9, rtol=0.0):
            return False
    return True


@dataclass
class ToothSketch:
    """One pitch of a gear outline as kernel-ready curves.

    Attributes:
        curves: ordered left to right; the last curve ends where the first curve
            of the next pitch (rotated by ``-pitch``) starts.
        teeth: number of pitches around the gear.
        deviation: largest measured distance between the curves and the profile (mm).
        profile: the profile that was sketched (after any clearance offset).
    """

    curves: list[Curve2D]
    teeth: int
    deviation: float
    profile: Profile
    tolerance: float

    @property
    def pitch(self) -> float:
        return 2.0 * math.pi / self.teeth

    @property
    def poles(self) -> int:
        return sum(len(c.poles) for c in self.curves if isinstance(c, BSpline2D))

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.curves:
            out[c.kind] = out.get(c.kind, 0) + 1
        return out

    @property
    def counter_clockwise(self) -> bool:
        """Whether :func:`toothed_wire` runs counter-clockwise (seen from +z).

        The signed area of the pitch's sector (origin, pitch curve) is 1/teeth
        of the whole loop's signed area: the spokes of neighbouring sectors cancel.
        """
        pts = np.vstack([np.zeros((1, 2))] + [c.points(np.linspace(0.0, 1.0, 16, endpoint=False)) for c in self.curves]
                        + [self.curves[-1].end[None, :]])
        return polygon_area(pts) > 0.0

    def outline(self) -> list[Curve2D]:
        """The whole closed outline, ``teeth`` pitches, as plain curves."""
        return [c.rotated(-k * self.pitch) for k in range(self.teeth) for c in self.curves]


def sketch_profile(profile: Profile, teeth: int, tol: float) -> ToothSketch:
    """Kernel curves for one pitch of ``profile`` (one tooth or tooth space centred on +y).

    Arcs and lines stay exact; generated curves become approximating
    B-splines within ``tol``. A symmetric profile is built from its left half
    and mirrored exactly. Every generated segment gets its own B-spline, so the
    joints stay exactly where the profile has them (a single C2 spline across
    a curvature jump needs many knots and made OCC's volume integration
    unreliable). Consecutive arcs of one circle (the split tip/root
    lands, the land shared with the neighbouring pitch) become one arc.
    """
    segs = [s for s in profile.segments if s.length() > 0.0]
    symmetric = _is_mirror_symmetric(segs)
    half = segs[: len(segs) // 2] if symmetric else segs
    curves, devs = [], []
    for seg in half:
        c, dv = _segment_curve(seg, tol)
        curves.append(c)
        devs.append(dv)
    if symmetric:
        curves = curves + [c.mirrored() for c in reversed(curves)]
    merged: list[Curve2D] = []
    for c in curves:
        last = merged[-1] if merged else None
        if isinstance(last, Arc2D) and isinstance(c, Arc2D) and _same_circle(last, c):
            merged[-1] = _join_arcs(last, c)
        else:
            merged.append(c)
    pitch = 2 * math.pi / teeth
    first_next, last = merged[0].rotated(-pitch), merged[-1]
    if len(merged) > 2 and isinstance(last, Arc2D) and isinstance(first_next, Arc2D) and _same_circle(last, first_next):
        merged[-1] = _join_arcs(last, first_next)
        merged = merged[1:]
    gap = np.linalg.norm(merged[-1].end - merged[0].rotated(-pitch).start)
    if gap > 1e-7:
        raise GeometryError(f"{profile.name}: the pitch does not close ({gap:.2e} mm)")
    return ToothSketch(merged, teeth, max(devs) if devs else 0.0, profile, tol)


def _join_arcs(a: Arc2D, b: Arc2D) -> Arc2D:
    """``a`` followed by ``b`` on the same circle: one arc from a's start to b's end."""
    b_shift = a.a1 - b.a0
    b_shift = b_shift - wrap_angle(b_shift)  # a multiple of 2 pi
    return Arc2D(a.center, a.radius, a.a0, b.a1 + b_shift, a.label)


def circle_curve(radius: float, center: tuple[float, float] = (0.0, 0.0), label: str = "circle") -> Arc2D:
    """A full circle (counter-clockwise from +x)."""
    return Arc2D(np.asarray(center, float), float(radius), 0.0, 2 * math.pi, label)


def signed_area(curves: Sequence[Curve2D], samples: int = 16) -> float:
    """Signed area (positive: counter-clockwise) of a closed chain of curves, from sample points."""
    return polygon_area(np.vstack([c.points(np.linspace(0.0, 1.0, samples, endpoint=False)) for c in curves]))


def planar_face(outer: Wire, outer_ccw: bool, holes: Sequence[tuple[Wire, bool]] = ()) -> Face:
    """The face in the XY plane bounded by ``outer`` with ``holes``, given each wire's sense (ccw seen from +z).

    Every wire is oriented as the face needs (outer counter-clockwise, holes
    clockwise) from its known sense: no shape fixing, which took 0.6 s for
    a 200-tooth outline in build123d's ``Face(outer, inner)``.
    """
    def oriented(w: Wire, ccw: bool, want_ccw: bool):
        return w.wrapped if ccw == want_ccw else TopoDS.Wire_s(w.wrapped.Reversed())

    mk = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), oriented(outer, outer_ccw, True), True)
    for w, ccw in holes:
        mk.Add(oriented(w, ccw, False))
    if not mk.IsDone():
        raise GeometryError(f"planar face construction failed (error {mk.Error()})")
    return Face(mk.Face())


def closed_wire(curves: Sequence[Curve2D]) -> Wire:
    """One closed wire from curves that chain end to start."""
    mk = BRepBuilderAPI_MakeWire()
    for c in curves:
        mk.Add(c.edge())
    return _finish(mk, "outline")


def _finish(mk: BRepBuilderAPI_MakeWire, what: str) -> Wire:
    if not mk.IsDone():
        raise GeometryError(f"{what}: wire construction failed (error {mk.Error()})")
    w = mk.Wire()
    if not BRep_Tool.IsClosed_s(w):
        raise GeometryError(f"{what}: the wire is not closed")
    return Wire(w)


def toothed_wire(sketch: ToothSketch) -> Wire:
    """The whole gear outline as ONE closed wire: the pitch's edges rotated ``teeth`` times."""
    edges = [c.edge() for c in sketch.curves]
    ax = gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))
    mk = BRepBuilderAPI_MakeWire()
    for k in range(sketch.teeth):
        if k == 0:
            for e in edges:
                mk.Add(e)
            continue
        tr = gp_Trsf()
        tr.SetRotation(ax, -k * sketch.pitch)
        for e in edges:
            mk.Add(TopoDS.Edge_s(BRepBuilderAPI_Transform(e, tr, True).Shape()))
    return _finish(mk, f"{sketch.profile.name} ({sketch.teeth} teeth)")


def clearance_profile(profile, clearance: float, key: str):
    """``profile`` moved ``clearance`` (mm) into the material along its normals (printing clearance).

    Raises:
        DesignError: naming ``key`` when the offset cannot be made (e.g. larger than a fillet radius).
    """
    try:
        return offset_profile(profile, -clearance)
    except ValueError as exc:
        raise DesignError(key, str(exc)) from None
