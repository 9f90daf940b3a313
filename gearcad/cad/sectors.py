"""Toothed planar faces split into sectors, generated flanks joined into one face each, faces listed in connected
order: STEP files that open fast.

A gear's end face is one planar face whose toothed wire has ten edges per
tooth: 1600 edges for a 160-tooth flexspline. Every OCC-based STEP reader
(FreeCAD, the build's own re-import) heals what it reads, and two passes of
that healing are quadratic here: the wire healing in the edges of a wire
(``ShapeFix_Wire``), and the shell healing (``ShapeFix_Shell``) in the faces
of a shell when a face does not share an edge with one listed before it. The
default rigid spline took 8 s to open in FreeCAD.

:func:`split_toothed_faces` replaces each such face by faces on the same
plane, with the same boundary:

* an auxiliary loop between the toothed wire and the face's other wires
  (bore, outer circle, bolt holes) in ``K`` exact circular arcs: one circle
  about the axis where one fits (the undeformed parts), else arcs through
  points midway in each sector (the deformed rim, whose bore and teeth move
  by more than the rim is thick);
* ``K`` sectors, each bounded by a run of about :data:`SECTOR_EDGES` edges
  of the toothed wire, two straight seams to the auxiliary loop and one of
  its arcs;
* the remainder: the auxiliary loop and the face's other wires.

Nothing of the original boundary changes (the toothed edges, exact arcs and
lines and B-splines alike, are the very same edges), so the region, its
volume and the side faces stay as they were; only seams inside the plane are
added. A seam starts at a vertex of the toothed wire at its extreme radius
towards the auxiliary loop (a root corner), so the straight seam to the loop
at the same polar angle stays in the material.

:func:`join_side_faces` then replaces each run of B-spline side faces that
continue each other (a generated flank: one B-spline per profile segment, so
four faces) by one face on the same surface point for point, bounded by the
very same edges but the vertical seams inside the run: 1700 faces of the
default flexspline become 740 (FreeCAD's ``Part.read`` 2.3 -> 1.85 s CPU).
The solid's faces are then listed breadth first over shared edges
(:func:`_connected_order`).

Frame: the gear axis is Z through the origin; the faces are planes z = const.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from build123d import Solid
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.GC import GC_MakeArcOfCircle
from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface, Geom_SurfaceOfLinearExtrusion
from OCP.GeomAbs import GeomAbs_Plane
from OCP.gp import gp_Ax2d, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec, gp_Vec2d
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_SHELL
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Iterator, TopoDS_Shell, TopoDS_Solid, TopoDS_Wire
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape, TopTools_ListOfShape

from gearcad.cad.solids import sub_shapes
from gearcad.errors import GeometryError

__all__ = ["MAX_WIRE_EDGES", "SECTOR_EDGES", "face_like", "join_side_faces", "longest_wire", "split_toothed_faces"]

# A sector takes about this many edges of the toothed wire (four pitches of ten curves).
SECTOR_EDGES = 40
# Faces whose longest wire has more edges than this are split.
MAX_WIRE_EDGES = 2 * SECTOR_EDGES
_TIE = 1e-9  # mm: vertices this close to the extreme radius count as extreme
_JOIN_GAP = 1e-9  # mm: side faces whose basis curves meet this closely ...
_JOIN_ANGLE = 0.02  # rad: ... with tangents this parallel are joined
_LAND_ANGLE = math.radians(8.0)  # a side face whose row's middle runs this close to about the axis is a land


def face_wires(face: TopoDS_Face) -> list[TopoDS_Wire]:
    """The face's wires, oriented as the face is (orientation composed)."""
    out, it = [], TopoDS_Iterator(face)
    while it.More():
        out.append(TopoDS.Wire_s(it.Value()))
        it.Next()
    return out


def _ordered_edges(wire: TopoDS_Wire, face: TopoDS_Face) -> list[TopoDS_Edge]:
    """The wire's edges in traversal order, each oriented as the wire runs."""
    out, exp = [], BRepTools_WireExplorer(wire, face)
    while exp.More():
        out.append(exp.Current())
        exp.Next()
    return out


def longest_wire(shape) -> int:
    """The largest number of edges in any wire of any face of ``shape`` (a ``TopoDS_Shape``)."""
    return max((sum(1 for _ in _iterate(w)) for f in sub_shapes(shape, TopAbs_FACE) for w in face_wires(f)), default=0)


def _iterate(shape):
    it = TopoDS_Iterator(shape)
    while it.More():
        yield it.Value()
        it.Next()


def _xy(vertex) -> np.ndarray:
    p = BRep_Tool.Pnt_s(vertex)
    return np.array([p.X(), p.Y()])


def _polar(edges: list[TopoDS_Edge], samples: int) -> np.ndarray:
    """(angle, radius) about the Z axis of ``samples`` points on each edge, shape (n, 2)."""
    out = []
    for e in edges:
        c = BRepAdaptor_Curve(e)
        for t in np.linspace(c.FirstParameter(), c.LastParameter(), samples):
            p = c.Value(float(t))
            out.append((math.atan2(p.Y(), p.X()), math.hypot(p.X(), p.Y())))
    return np.asarray(out).reshape(-1, 2)


def _radii_in_span(polar: np.ndarray, start: float, span: float, sense: float) -> np.ndarray:
    """Radii of the polar samples whose angle lies within ``span`` of ``start`` in the sense ``sense``."""
    return polar[((polar[:, 0] - start) * sense) % (2 * math.pi) <= span, 1]


def _aux_radii(tooth: np.ndarray, other: np.ndarray, angles: list[float], sense: float,
               inward: bool) -> tuple[list[float], list[float]] | None:
    """Radii of the auxiliary loop at the seam angles and at the middle of each sector, or None if it fits nowhere.

    Each sector's band lies between the toothed wire and the other wires over the sector's angles (polar
    samples ``tooth``, ``other``). Where one circle fits every band it is used (the undeformed parts);
    otherwise each point takes the middle of its own band(s): the deformed rim's bore and teeth move by more
    than the rim is thick, but not within one sector.
    """
    k_all = len(angles)
    spans = [((angles[(k + 1) % k_all] - angles[k]) * sense) % (2 * math.pi) for k in range(k_all)]
    lo, hi = [], []
    for k in range(k_all):
        rt, ro = (_radii_in_span(pts, angles[k], spans[k], sense) for pts in (tooth, other))
        if inward:
            lo.append(float(ro.max()) if len(ro) else 0.0)
            hi.append(float(rt.min()))
        else:
            lo.append(float(rt.max()))
            hi.append(float(ro.min()) if len(ro) else math.inf)
    if max(lo) < min(hi):
        r = 0.5 * (max(lo) + min(hi))
        return [r] * k_all, [r] * k_all
    at_seam = [(max(lo[k - 1], lo[k]), min(hi[k - 1], hi[k])) for k in range(k_all)]
    if any(a >= b for a, b in at_seam) or any(a >= b for a, b in zip(lo, hi, strict=False)):
        return None
    return [0.5 * (a + b) for a, b in at_seam], [0.5 * (a + b) for a, b in zip(lo, hi, strict=False)]


def _plane_z(face: TopoDS_Face) -> float | None:
    s = BRepAdaptor_Surface(face)
    if s.GetType() != GeomAbs_Plane:
        return None
    ax = s.Plane().Position()
    if abs(abs(ax.Direction().Z()) - 1.0) > 1e-12:
        return None
    return ax.Location().Z()


def _seam_indices(radii: np.ndarray, sectors: int, inward: bool, what: str) -> list[int]:
    """Vertex indices where the sectors start: about evenly spaced, each at the extreme radius of its window."""
    n = len(radii)
    key = radii if inward else -radii
    first = int(np.argmin(key))
    half = max(1, n // (4 * sectors))
    out = [first]
    offsets = np.arange(-half, half + 1)
    for k in range(1, sectors):
        window = (first + round(k * n / sectors) + offsets) % n
        near = key[window] <= key[window].min() + _TIE
        out.append(int(window[near][np.argmin(np.abs(offsets[near]))]))
    if len(set(out)) != sectors or out != sorted(out, key=lambda j: (j - first) % n):
        raise GeometryError(f"{what}: sector seams out of order")
    return out


def face_like(face: TopoDS_Face, wires: list[TopoDS_Wire]) -> TopoDS_Face:
    """A face on ``face``'s surface and with its orientation, bounded by ``wires`` (oriented as ``face``'s own)."""
    builder = BRep_Builder()
    loc = face.Location()
    new = TopoDS_Face()
    builder.MakeFace(new, BRep_Tool.Surface_s(face, loc), loc, BRep_Tool.Tolerance_s(face))
    for w in wires:
        builder.Add(new, w.Reversed() if face.Orientation() == TopAbs_REVERSED else w)
    return TopoDS.Face_s(new.Oriented(face.Orientation()))


def _wire(edges: list[TopoDS_Edge]) -> TopoDS_Wire:
    builder = BRep_Builder()
    wire = TopoDS_Wire()
    builder.MakeWire(wire)
    for e in edges:
        builder.Add(wire, e)
    wire.Closed(True)
    return wire


def _split_face(face: TopoDS_Face, z: float, what: str) -> list[TopoDS_Face] | None:
    """``face`` as sectors and remainder (see the module docstring), or None where no auxiliary circle fits."""
    wires = face_wires(face)
    counts = [sum(1 for _ in _iterate(w)) for w in wires]
    k_tooth = int(np.argmax(counts))
    toothed = _ordered_edges(wires[k_tooth], face)
    others = [w for k, w in enumerate(wires) if k != k_tooth]
    tooth = _polar(toothed, 3)
    other = _polar([e for w in others for e in _ordered_edges(w, face)], 64) if others else np.zeros((0, 2))
    inward = not others or tooth[:, 1].mean() > other[:, 1].mean()  # external teeth: the toothed wire outside
    starts = [TopExp.FirstVertex_s(e, True) for e in toothed]
    xy = np.array([_xy(v) for v in starts])
    sectors = max(3, round(len(toothed) / SECTOR_EDGES))
    seams = _seam_indices(np.hypot(xy[:, 0], xy[:, 1]), sectors, inward, what)
    angles = [math.atan2(xy[j, 1], xy[j, 0]) for j in seams]
    sense = 1.0 if math.remainder(angles[1] - angles[0], 2 * math.pi) > 0 else -1.0
    radii = _aux_radii(tooth, other, angles, sense, inward)
    if radii is None:
        return None
    at_seam, at_middle = radii
    aux_points = [gp_Pnt(r * math.cos(a), r * math.sin(a), z) for r, a in zip(at_seam, angles, strict=False)]
    aux = [BRepBuilderAPI_MakeVertex(p).Vertex() for p in aux_points]
    seam_edges, arc_edges = [], []
    for k, j in enumerate(seams):
        seam = BRepBuilderAPI_MakeEdge(starts[j], aux[k])
        span = math.remainder((angles[(k + 1) % sectors] - angles[k]) * sense, 2 * math.pi) % (2 * math.pi)
        middle = angles[k] + 0.5 * sense * span
        through = gp_Pnt(at_middle[k] * math.cos(middle), at_middle[k] * math.sin(middle), z)
        arc = BRepBuilderAPI_MakeEdge(GC_MakeArcOfCircle(aux_points[k], through, aux_points[(k + 1) % sectors]).Value(),
                                      aux[k], aux[(k + 1) % sectors])
        if not (seam.IsDone() and arc.IsDone()):
            raise GeometryError(f"{what}: sector seam construction failed")
        seam_edges.append(seam.Edge())
        arc_edges.append(arc.Edge())
    n = len(toothed)
    faces = []
    for k in range(sectors):
        j0, j1 = seams[k], seams[(k + 1) % sectors]
        run = [toothed[(j0 + i) % n] for i in range((j1 - j0) % n or n)]
        boundary = run + [seam_edges[(k + 1) % sectors], TopoDS.Edge_s(arc_edges[k].Reversed()),
                          TopoDS.Edge_s(seam_edges[k].Reversed())]
        faces.append(face_like(face, [_wire(boundary)]))
    faces.append(face_like(face, [_wire(arc_edges), *others]))
    return faces


def _two_or_all(shapes: TopTools_ListOfShape) -> list:
    """The list's items (an edge has one or two faces: First/Last; iterating the list in Python is slow)."""
    n = shapes.Size()
    return [shapes.First(), shapes.Last()][:n] if n <= 2 else list(shapes)


def _neighbours(faces: list[TopoDS_Face]) -> Callable[[int], Iterator[int]]:
    """``neighbours(k)``: the indices of the faces sharing each edge of ``faces[k]``, edge by edge (``k`` itself
    among them)."""
    shell = TopoDS_Shell()
    BRep_Builder().MakeShell(shell)
    numbers = TopTools_IndexedMapOfShape()
    for f in faces:
        BRep_Builder().Add(shell, f)
        numbers.Add(f)
    edge_faces = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shell, TopAbs_EDGE, TopAbs_FACE, edge_faces)

    def neighbours(k: int) -> Iterator[int]:
        for edge in sub_shapes(faces[k], TopAbs_EDGE):
            for other in _two_or_all(edge_faces.FindFromKey(edge)):
                yield numbers.FindIndex(other) - 1

    return neighbours


def _connected_order(faces: list[TopoDS_Face]) -> list[TopoDS_Face]:
    """``faces`` in breadth-first order over shared edges from the first: every face meets an earlier one.

    OCC's shell healing (``ShapeFix_Shell``, run by every STEP reader) adds
    faces to a shell in the order they are listed, rescanning the list from
    its start after each face it adds: listed so that each face shares an
    edge with an earlier one, the scan always stops at the first face left.
    """
    neighbours = _neighbours(faces)
    order, seen, queue = [], {0}, deque([0])
    while queue:
        k = queue.popleft()
        order.append(k)
        for j in neighbours(k):
            if j not in seen:
                seen.add(j)
                queue.append(j)
    order += [k for k in range(len(faces)) if k not in seen]  # faces of other connected pieces keep their place
    return [faces[k] for k in order]


@dataclass(frozen=True)
class _Ruled:
    """A side face ruled between two B-spline rows: ``S(u, v)`` runs along the rows in ``u`` and straight from
    ``rows[0]`` (at ``v = v[0]``) to ``rows[1]`` (at ``v = v[1]``); the face spans the rows' whole ``u`` range."""

    rows: tuple[Geom_BSplineCurve, Geom_BSplineCurve]
    v: tuple[float, float]


def _ruled(face: TopoDS_Face) -> _Ruled | None:
    """The face as a :class:`_Ruled` (its location applied), if it is one: a B-spline extruded along a line (the
    prisms) or a B-spline surface of degree 1 across (the deformed rim's ruled faces); else None."""
    surface = BRep_Tool.Surface_s(face)
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    if isinstance(surface, Geom_SurfaceOfLinearExtrusion):
        basis = surface.BasisCurve()
        if not isinstance(basis, Geom_BSplineCurve) or basis.IsRational() or basis.IsPeriodic():
            return None
        step = gp_Vec(surface.Direction())
        rows = (basis.Translated(step * v0), basis.Translated(step * v1))
    elif isinstance(surface, Geom_BSplineSurface):
        if (surface.VDegree() != 1 or surface.NbVPoles() != 2 or surface.IsURational() or surface.IsVRational()
                or surface.IsUPeriodic() or surface.IsVPeriodic()
                or abs(v0 - surface.VKnot(1)) > 1e-12 or abs(v1 - surface.VKnot(2)) > 1e-12):
            return None
        knots, mults = TColStd_Array1OfReal(1, surface.NbUKnots()), TColStd_Array1OfInteger(1, surface.NbUKnots())
        surface.UKnots(knots)
        surface.UMultiplicities(mults)
        pair = []
        for j in (1, 2):
            poles = TColgp_Array1OfPnt(1, surface.NbUPoles())
            for i in range(1, surface.NbUPoles() + 1):
                poles.SetValue(i, surface.Pole(i, j))
            pair.append(Geom_BSplineCurve(poles, knots, mults, surface.UDegree()))
        rows = (pair[0], pair[1])
    else:
        return None
    if any(abs(u0 - r.FirstParameter()) > 1e-12 or abs(u1 - r.LastParameter()) > 1e-12 for r in rows):
        return None
    return _Ruled(rows, (v0, v1))


def _smooth_join(a: Geom_BSplineCurve, b: Geom_BSplineCurve) -> bool:
    """``a`` ends where ``b`` starts, with the same tangent direction (G1)."""
    if a.EndPoint().Distance(b.StartPoint()) > _JOIN_GAP:
        return False
    ta, tb = gp_Vec(), gp_Vec()
    a.D1(a.LastParameter(), gp_Pnt(), ta)
    b.D1(b.FirstParameter(), gp_Pnt(), tb)
    return ta.Magnitude() > 0 and tb.Magnitude() > 0 and ta.Angle(tb) < _JOIN_ANGLE


def _continues(a: _Ruled, b: _Ruled) -> bool:
    return a.v == b.v and all(_smooth_join(ra, rb) for ra, rb in zip(a.rows, b.rows, strict=True))


def _middle(r: _Ruled) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent (x, y) of the near row at its middle."""
    row = r.rows[0]
    p, t = gp_Pnt(), gp_Vec()
    row.D1(0.5 * (row.FirstParameter() + row.LastParameter()), p, t)
    v = np.array([t.X(), t.Y()])
    return np.array([p.X(), p.Y()]), v / max(float(np.hypot(*v)), 1e-300)


def _ring_cuts(ring: list[int], ruled: dict[int, _Ruled]) -> list[int]:
    """The faces of a closed ring of side faces (G1 all round: a tooth outline without corners, e.g. the
    deformed rim with rounded tip edges) at which it is cut into runs: its tip lands.

    A land runs about the axis: the middle of its row is within :data:`_LAND_ANGLE` of perpendicular to the
    radius (a flank's rounding or fillet turns through more than twice that, the deformation tilts a tooth by
    ~4 w0 / (z m) rad, a few degrees). Tip and root lands alternate round the ring: a tip land lies farther
    from the axis than the lands before and after it (by the tooth height). Empty if the ring has no lands.
    """
    mids = [_middle(ruled[k]) for k in ring]
    lands = [i for i, (p, t) in enumerate(mids)
             if abs(float(p @ t)) < math.sin(_LAND_ANGLE) * max(float(np.hypot(*p)), 1e-300)]
    if len(lands) < 3:
        return []
    radius = [float(np.hypot(*mids[i][0])) for i in lands]
    n = len(lands)
    return [ring[lands[i]] for i in range(n) if radius[i] > radius[i - 1] and radius[i] > radius[(i + 1) % n]]


def _chains(faces: list[TopoDS_Face]) -> list[list[int]]:
    """Runs of ruled B-spline side faces (indices into ``faces``) that share an edge and continue each other
    smoothly, in the order of their rows.

    A closed ring (every face continues another: no corner anywhere on the outline) is cut at its tip lands
    (:func:`_ring_cuts`): each tip land stays alone, the faces between two are one run, as where the tip
    edges were corners.
    """
    neighbours = _neighbours(faces)
    ruled = {k: r for k, f in enumerate(faces) if (r := _ruled(f)) is not None}
    following: dict[int, int] = {}
    for k, r in ruled.items():
        for j in neighbours(k):
            if j != k and j in ruled and faces[j].Orientation() == faces[k].Orientation() \
                    and _continues(r, ruled[j]):
                following[k] = j
    preceding = {j: k for k, j in following.items()}
    in_run: set[int] = set()
    for k in sorted(ruled):  # the open runs' faces
        if k not in preceding:
            while k in following and k not in in_run:
                in_run.add(k)
                k = following[k]
            in_run.add(k)
    for k in sorted(ruled):  # what is left with a follower lies on a closed ring
        if k in in_run or k not in following:
            continue
        ring = [k]
        while following[ring[-1]] != k:
            ring.append(following[ring[-1]])
        in_run.update(ring)
        for cut in _ring_cuts(ring, ruled):
            following.pop(preceding.pop(cut), None)
            if cut in following:
                preceding.pop(following.pop(cut))
    out = []
    for k in sorted(ruled):
        if k in preceding or k not in following:
            continue  # inside a run, or alone; closed rings without lands (every face preceded) stay as they are
        run = [k]
        while run[-1] in following:
            run.append(following[run[-1]])
        out.append(run)
    return out


def _raised(curve: Geom_BSplineCurve, degree: int) -> Geom_BSplineCurve:
    """``curve`` with its degree raised to ``degree`` (the same curve)."""
    if curve.Degree() == degree:
        return curve
    out = curve.Copy()
    out.IncreaseDegree(degree)
    return out


def _joined_curve(curves: list[Geom_BSplineCurve]) -> tuple[Geom_BSplineCurve, list[float]]:
    """The curves concatenated (each keeps its parameter length; joints are knots of full multiplicity; degrees
    raised to the highest), and the parameter shift of each curve in the joined one."""
    degree = max(c.Degree() for c in curves)
    poles: list[gp_Pnt] = []
    knots: list[float] = []
    mults: list[int] = []
    shifts: list[float] = []
    for k, c in enumerate(_raised(c, degree) for c in curves):
        shift = (knots[-1] - c.FirstParameter()) if knots else 0.0
        shifts.append(shift)
        ps = [c.Pole(i) for i in range(1, c.NbPoles() + 1)]
        poles += ps if k == 0 else ps[1:]
        for i in range(1, c.NbKnots() + 1):
            if k and i == 1:
                mults[-1] = degree  # the joint: C0 in the parameter (the curves are G1 there)
                continue
            knots.append(c.Knot(i) + shift)
            mults.append(c.Multiplicity(i))
    pa = TColgp_Array1OfPnt(1, len(poles))
    for i, p in enumerate(poles):
        pa.SetValue(i + 1, p)
    ka, ma = TColStd_Array1OfReal(1, len(knots)), TColStd_Array1OfInteger(1, len(knots))
    for i, (kv, mv) in enumerate(zip(knots, mults, strict=True)):
        ka.SetValue(i + 1, kv)
        ma.SetValue(i + 1, mv)
    return Geom_BSplineCurve(pa, ka, ma, degree), shifts


def _ordered_wire(edges: list[TopoDS_Edge], what: str) -> TopoDS_Wire:
    """A closed wire of the oriented ``edges`` in traversal order."""
    vertices = TopTools_IndexedMapOfShape()
    first = [vertices.Add(TopExp.FirstVertex_s(e, True)) for e in edges]
    last = [vertices.Add(TopExp.LastVertex_s(e, True)) for e in edges]
    by_start = {v: k for k, v in enumerate(first)}
    if len(by_start) != len(edges):
        raise GeometryError(f"{what}: a joined side face's boundary does not chain")
    order, k = [], 0
    for _ in edges:
        order.append(k)
        k = by_start.get(last[k], -1)
    if k != 0 or len(set(order)) != len(edges):
        raise GeometryError(f"{what}: a joined side face's boundary is not one closed loop")
    return _wire([edges[k] for k in order])


def _joined_face(faces: list[TopoDS_Face], what: str) -> TopoDS_Face:
    """One face on the B-spline surface ruled between the concatenated rows of ``faces`` (a run from
    :func:`_chains`), bounded by their edges except those between two faces of the run.

    The new surface's U runs across (degree 1), its V along the concatenated
    rows: OCC's Gauss volume integration (FreeCAD's ``Shape.Volume``)
    integrates in U from the face's U minimum to each boundary point, exact
    along a straight line, and in V along each boundary edge, which stays
    within one of the joined curves. (With U along the rows, as the original
    faces have it, the inner integral ran across the joints: volumes 5e-4
    off.) Swapping the parameters flips the surface normal, so the face takes
    the opposite orientation and every edge its opposite sense in the face;
    each kept edge gets its p-curve swapped and shifted.
    """
    ruled = [r for f in faces if (r := _ruled(f)) is not None]
    (near, shifts), (far, _) = (_joined_curve([r.rows[k] for r in ruled]) for k in (0, 1))
    poles = TColgp_Array2OfPnt(1, 2, 1, near.NbPoles())
    for j in range(1, near.NbPoles() + 1):
        poles.SetValue(1, j, near.Pole(j))
        poles.SetValue(2, j, far.Pole(j))
    u_knots, u_mults = TColStd_Array1OfReal(1, 2), TColStd_Array1OfInteger(1, 2)
    for i, u in enumerate(ruled[0].v):
        u_knots.SetValue(i + 1, u)
        u_mults.SetValue(i + 1, 2)
    v_knots, v_mults = TColStd_Array1OfReal(1, near.NbKnots()), TColStd_Array1OfInteger(1, near.NbKnots())
    near.Knots(v_knots)
    near.Multiplicities(v_mults)
    surface = Geom_BSplineSurface(poles, u_knots, v_knots, u_mults, v_mults, 1, near.Degree())
    count = TopTools_IndexedDataMapOfShapeListOfShape()
    for f in faces:
        TopExp.MapShapesAndAncestors_s(f, TopAbs_EDGE, TopAbs_FACE, count)
    new = TopoDS_Face()
    builder = BRep_Builder()
    builder.MakeFace(new, surface, TopLoc_Location(), max(BRep_Tool.Tolerance_s(f) for f in faces))
    swap = gp_Ax2d(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 1.0))
    kept, curves_2d = [], []
    for f, shift in zip(faces, shifts, strict=True):
        for w in face_wires(TopoDS.Face_s(f.Oriented(TopAbs_FORWARD))):
            for e in _iterate(w):
                edge = TopoDS.Edge_s(e)
                if count.FindFromKey(edge).Size() > 1:  # between two faces of the run
                    continue
                pcurve = BRep_Tool.CurveOnSurface_s(edge, f, 0.0, 0.0)
                kept.append(TopoDS.Edge_s(edge.Reversed()))
                curves_2d.append(pcurve.Translated(gp_Vec2d(shift, 0.0)).Mirrored(swap))
    for edge, pcurve in zip(kept, curves_2d, strict=True):
        builder.UpdateEdge(edge, pcurve, new, BRep_Tool.Tolerance_s(edge))
    builder.Add(new, _ordered_wire(kept, what))
    return TopoDS.Face_s(new.Oriented(TopAbs_REVERSED if faces[0].Orientation() == TopAbs_FORWARD
                                      else TopAbs_FORWARD))


def join_side_faces(faces: list[TopoDS_Face], what: str) -> list[TopoDS_Face]:
    """``faces`` with every run of ruled B-spline side faces that continue each other smoothly (G1) replaced by
    one face.

    A gear's generated flank is a few B-splines (one per profile segment, see
    :func:`gearcad.cad.sketch.sketch_profile`), so a few side faces: extruded
    (the prisms) or ruled between the deformed sections (the deformed rim);
    every face costs a STEP reader its healing. The joined face is ruled
    between the concatenated rows (joints as knots of full multiplicity, each
    curve keeping its parameter range shifted, degrees raised to the highest),
    so it is the same surface point for point, and every edge of its boundary
    is the very same edge: the planar faces' wires keep one edge per profile
    segment, so OCC's Gauss integration never runs along an edge across a
    joint (joined edges: volumes 1.6 % off).
    """
    runs = _chains(faces)
    if not runs:
        return faces
    inside = {k for run in runs for k in run}
    first = {run[0]: run for run in runs}
    out = []
    for k, f in enumerate(faces):
        if k in first:
            out.append(_joined_face([faces[j] for j in first[k]], what))
        elif k not in inside:
            out.append(f)
    return out

def split_toothed_faces(solid: Solid, what: str) -> Solid:
    """``solid`` with every planar Z face whose longest wire exceeds :data:`MAX_WIRE_EDGES` edges split into
    sectors, each generated flank's side faces joined into one (:func:`join_side_faces`), and its faces listed
    in connected order (:func:`_connected_order`).

    The region is unchanged by construction; the build's checks (BRepCheck, the volume against the
    re-imported STEP and the mesh) and the tests' independent volumes confirm it.
    """
    builder = BRep_Builder()
    new_solid = TopoDS_Solid()
    builder.MakeSolid(new_solid)
    for shell in sub_shapes(solid.wrapped, TopAbs_SHELL):
        faces = []
        for f in sub_shapes(shell, TopAbs_FACE):
            z = _plane_z(f)
            pieces = None
            if z is not None and max(sum(1 for _ in _iterate(w)) for w in face_wires(f)) > MAX_WIRE_EDGES:
                pieces = _split_face(f, z, what)
            faces += pieces or [f]
        new_shell = TopoDS_Shell()
        builder.MakeShell(new_shell)
        for f in _connected_order(join_side_faces(faces, what)):
            builder.Add(new_shell, f)
        new_shell.Closed(True)
        builder.Add(new_solid, new_shell)
    return Solid(new_solid)
