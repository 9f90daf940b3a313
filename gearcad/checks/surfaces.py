"""Every mesh vertex on the B-rep: each STL triangle's three vertices within the chord tolerance of one face.

The B-rep (the part's STEP file read back) is read face by face with OCC's surface adaptor, not from the
mesher's triangulation (the STL writer's). A triangle is held to the faces whose bounding box (grown by the
tolerance) holds it, and all three of its vertices must lie within the tolerance of one of their surfaces: a
vertex on an edge, moved within one face's plane, is still off the other face its triangles mesh.

* Planes, cylinders, cones, spheres and tori (the turned surfaces: cup, diaphragm, fillet, races, balls) in
  closed form, vectorised over the vertices.
* Surfaces of linear extrusion, and B-spline faces that are one (the wave generator's cam and race walls, the
  toothed flanks): the distance across the extrusion to the basis curve, sampled within :data:`SAMPLE_CHORD`,
  measured to the polyline's segments.
* Other non-periodic B-spline faces (the wave generator's ruled races and grooves): Gauss-Newton on the surface
  evaluated with scipy's B-spline basis from the face's knots, poles and weights, from the nearest of a grid of
  samples; only for the triangles no closed form has placed within :data:`PLACED`.
* Any other surface: OCC's projection (``ShapeAnalysis_Surface``).

A triangle on no face fails the check with the file, its farthest vertex and the nearest surface named. Units: mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.GCPnts import GCPnts_TangentialDeflection
from OCP.GeomAdaptor import GeomAdaptor_Curve
from OCP.gp import gp_Pnt
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.TopAbs import TopAbs_FACE
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

from gearcad.checks import require
from gearcad.geometry.curves import polyline_distance
from gearcad.occ import sub_shapes

__all__ = ["PLACED", "PROJECTION_PRECISION", "SAMPLE_CHORD", "BrepFace", "brep_faces", "vertices_on_brep"]

SAMPLE_CHORD = 1e-5  # mm: the sampled basis curve of an extrusion within this of the curve
_CLOSED_FORM = ("Plane", "Cylinder", "Cone", "Sphere", "Torus", "SurfaceOfExtrusion")
PLACED = 1e-4  # mm: a triangle this close to a closed-form face is on it; the others go to the B-spline faces
PROJECTION_PRECISION = 1e-6  # mm: OCC's projection converged this close (its distance is no better)


def _xyz(p: Any) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


def _radial(points: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Height along ``axis`` and distance from it of each point."""
    q = points - origin
    h = q @ axis
    return h, np.linalg.norm(q - h[:, None] * axis, axis=1)


def _polyline_distance(points: np.ndarray, curve: Any, direction: np.ndarray, first: float, last: float
                        ) -> np.ndarray:
    """Distance of ``points`` to the extrusion of ``curve`` (an adaptor, from ``first`` to ``last``) along
    ``direction``: across it, to the curve sampled within :data:`SAMPLE_CHORD`."""
    d = direction / np.linalg.norm(direction)
    sampler = GCPnts_TangentialDeflection(curve, first, last, 0.05, SAMPLE_CHORD)
    line = np.array([_xyz(sampler.Value(i)) for i in range(1, sampler.NbPoints() + 1)])
    e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    frame = np.column_stack([e1, np.cross(d, e1)])  # the plane normal to the extrusion
    return polyline_distance(points @ frame, line @ frame)


def _bspline_extrusion(s: Any) -> tuple[Any, np.ndarray, float, float] | None:
    """A B-spline surface that is a linear extrusion (degree 1 and two pole rows in u or v, the second the
    first translated, equal weights): an iso-curve along the other direction, the translation and the
    curve's parameter range; None otherwise."""
    b = s.BSpline()
    nu, nv = b.NbUPoles(), b.NbVPoles()
    if b.UDegree() == 1 and nu == 2:
        rows = np.array([[_xyz(b.Pole(i, j)) for j in range(1, nv + 1)] for i in (1, 2)])
        weights = np.array([[b.Weight(i, j) for j in range(1, nv + 1)] for i in (1, 2)])
        curve, first, last = b.UIso(b.UKnot(1)), s.FirstVParameter(), s.LastVParameter()
    elif b.VDegree() == 1 and nv == 2:
        rows = np.array([[_xyz(b.Pole(i, j)) for i in range(1, nu + 1)] for j in (1, 2)])
        weights = np.array([[b.Weight(i, j) for i in range(1, nu + 1)] for j in (1, 2)])
        curve, first, last = b.VIso(b.VKnot(1)), s.FirstUParameter(), s.LastUParameter()
    else:
        return None
    shift = rows[1] - rows[0]
    if np.abs(shift - shift[0]).max() > 1e-9 or np.abs(weights[1] - weights[0]).max() > 1e-12:
        return None
    return GeomAdaptor_Curve(curve), shift[0], first, last


class _Nurbs:
    """A non-periodic B-spline surface of the B-rep evaluated here (scipy's B-spline basis on its knots, poles and
    weights), and the distance of points to it by Gauss-Newton from the nearest of a grid of samples."""

    def __init__(self, b: Any, u: tuple[float, float], v: tuple[float, float]):
        nu, nv = b.NbUPoles(), b.NbVPoles()
        seq = b.UKnotSequence()
        self.tu = np.array([seq.Value(i) for i in range(seq.Lower(), seq.Upper() + 1)])
        seq = b.VKnotSequence()
        self.tv = np.array([seq.Value(i) for i in range(seq.Lower(), seq.Upper() + 1)])
        self.ku, self.kv = b.UDegree(), b.VDegree()
        w = np.array([[b.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        poles = np.array([[_xyz(b.Pole(i, j)) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        self.pw = np.concatenate([poles * w[..., None], w[..., None]], axis=2)  # homogeneous (nu, nv, 4)
        self.bu, self.bv = BSpline(self.tu, np.eye(nu), self.ku), BSpline(self.tv, np.eye(nv), self.kv)
        self.dbu, self.dbv = self.bu.derivative(), self.bv.derivative()
        self.u, self.v = u, v

    def evaluate(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, d/du and d/dv at (u, v)."""
        bu, bv, du, dv = self.bu(u), self.bv(v), self.dbu(u), self.dbv(v)
        flat = self.pw.reshape(len(self.pw), -1)
        rows, drows = (bu @ flat).reshape(len(u), -1, 4), (du @ flat).reshape(len(u), -1, 4)
        a = np.einsum("pj,pjk->pk", bv, rows)
        au = np.einsum("pj,pjk->pk", bv, drows)
        av = np.einsum("pj,pjk->pk", dv, rows)
        w = a[:, 3:]
        s = a[:, :3] / w
        return s, (au[:, :3] - au[:, 3:] * s) / w, (av[:, :3] - av[:, 3:] * s) / w

    def distance(self, points: np.ndarray, iterations: int = 12) -> np.ndarray:
        gu = np.linspace(*self.u, 8 * len(self.pw) + 1)
        gv = np.linspace(*self.v, 8 * self.pw.shape[1] + 1)
        uu, vv = (g.ravel() for g in np.meshgrid(gu, gv, indexing="ij"))
        _, k = cKDTree(self.evaluate(uu, vv)[0]).query(points)
        u, v = uu[k], vv[k]
        for _ in range(iterations):
            s, su, sv = self.evaluate(u, v)
            r = s - points
            a, b, c = (su * su).sum(1), (su * sv).sum(1), (sv * sv).sum(1)
            g1, g2 = (r * su).sum(1), (r * sv).sum(1)
            det = a * c - b * b
            det[det == 0] = 1.0
            u_new = np.clip(u - (c * g1 - b * g2) / det, *self.u)
            v_new = np.clip(v - (a * g2 - b * g1) / det, *self.v)
            moved = max(np.abs(u_new - u).max(), np.abs(v_new - v).max())
            u, v = u_new, v_new
            if moved <= 1e-12 * (self.u[1] - self.u[0] + self.v[1] - self.v[0]):
                break
        return np.linalg.norm(self.evaluate(u, v)[0] - points, axis=1)


@dataclass(frozen=True)
class BrepFace:
    index: int
    kind: str
    lo: np.ndarray
    hi: np.ndarray
    adaptor: Any

    @property
    def closed_form(self) -> bool:
        """Its distance is closed form or to a sampled curve (cheap): a quadric, a torus or an extrusion."""
        return self.kind in _CLOSED_FORM or (self.kind == "BSplineSurface"
                                             and _bspline_extrusion(self.adaptor) is not None)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of ``points`` to this face's surface: closed form, to a sampled curve, by Gauss-Newton on a
        B-spline surface, or else by OCC's projection."""
        s, kind = self.adaptor, self.kind
        if kind == "Plane":
            pos = s.Plane().Position()
            return np.abs((points - _xyz(pos.Location())) @ _xyz(pos.Direction()))
        if kind == "Cylinder":
            c = s.Cylinder()
            pos = c.Position()
            _, rho = _radial(points, _xyz(pos.Location()), _xyz(pos.Direction()))
            return np.abs(rho - c.Radius())
        if kind == "Cone":
            c = s.Cone()
            pos = c.Position()
            h, rho = _radial(points, _xyz(pos.Location()), _xyz(pos.Direction()))
            a = c.SemiAngle()
            return np.abs(rho - c.RefRadius() - h * math.tan(a)) * math.cos(a)
        if kind == "Sphere":
            c = s.Sphere()
            return np.abs(np.linalg.norm(points - _xyz(c.Location()), axis=1) - c.Radius())
        if kind == "Torus":
            c = s.Torus()
            pos = c.Position()
            h, rho = _radial(points, _xyz(pos.Location()), _xyz(pos.Direction()))
            return np.abs(np.hypot(rho - c.MajorRadius(), h) - c.MinorRadius())
        if kind == "SurfaceOfExtrusion":
            curve = s.BasisCurve()
            return _polyline_distance(points, curve, _xyz(s.Direction()), curve.FirstParameter(),
                                      curve.LastParameter())
        if kind == "BSplineSurface":
            ext = _bspline_extrusion(s)
            if ext is not None:
                return _polyline_distance(points, *ext)
            b = s.BSpline()
            if not (b.IsUPeriodic() or b.IsVPeriodic()):
                return _Nurbs(b, (s.FirstUParameter(), s.LastUParameter()),
                              (s.FirstVParameter(), s.LastVParameter())).distance(points)
        return self.projected(points)

    def projected(self, points: np.ndarray) -> np.ndarray:
        """Distance of each point to this face's surface by OCC's projection (one call per point)."""
        tool = ShapeAnalysis_Surface(BRepAdaptor_Surface.Surface(self.adaptor).Surface())
        out = np.empty(len(points))
        for i, (x, y, z) in enumerate(points):
            tool.ValueOfUV(gp_Pnt(float(x), float(y), float(z)), PROJECTION_PRECISION)
            out[i] = tool.Gap()
        return out


def brep_faces(shape: Any) -> list[BrepFace]:
    out = []
    for i, face in enumerate(sub_shapes(shape, TopAbs_FACE)):
        box = Bnd_Box()
        BRepBndLib.Add_s(face, box, False)  # from the geometry, not from a triangulation
        xmin, ymin, zmin, xmax, ymax, zmax = box.Get()
        adaptor = BRepAdaptor_Surface(face)
        out.append(BrepFace(i, str(adaptor.GetType()).split("_")[-1], np.array([xmin, ymin, zmin]),
                         np.array([xmax, ymax, zmax]), adaptor))
    return out


def vertices_on_brep(name: str, shape: Any, vertices: np.ndarray, triangles: np.ndarray, tolerance: float
                     ) -> dict[str, Any]:
    """Every triangle of the mesh (``vertices`` (n, 3), ``triangles`` (m, 3)) has its three vertices within
    ``tolerance`` of one face of ``shape`` (a ``TopoDS_Shape`` or anything with ``.wrapped``) whose bounding box
    holds the triangle: every vertex on the B-rep, and on the face its triangles mesh (a vertex on an edge,
    moved within one of the two faces' planes, is still off the other's surface).

    Returns:
        ``vertices_checked``, ``max_distance_mm`` (of a vertex from the face its triangle lies on), ``faces``
        (surface type -> faces) and ``surface_fitted_vertices`` (distances found on a B-spline surface, not in
        closed form).

    Raises:
        CheckError: a triangle lies on no face within ``tolerance``, naming ``name``, its farthest vertex and the
        nearest face's surface type.
    """
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    corners = v[t]
    t_lo, t_hi = corners.min(axis=1), corners.max(axis=1)
    faces = brep_faces(getattr(shape, "wrapped", shape))
    best = np.full(len(t), np.inf)  # per triangle: its farthest vertex from the nearest face so far
    nearest = np.full(len(t), -1)
    pending: list[tuple[BrepFace, np.ndarray]] = []
    kinds: dict[str, int] = {}

    def place(f: BrepFace, cand: np.ndarray, dist: Any) -> None:
        used, local = np.unique(t[cand], return_inverse=True)
        d = dist(v[used])[local.reshape(-1, 3)].max(axis=1)
        closer = d < best[cand]
        best[cand[closer]], nearest[cand[closer]] = d[closer], f.index

    # triangles sorted by their lowest coordinate on each axis: a face's candidates are a slab of one order
    orders = [np.argsort(t_lo[:, k], kind="stable") for k in range(3)]
    sorted_lo = [t_lo[o, k] for k, o in enumerate(orders)]
    for f in faces:
        kinds[f.kind] = kinds.get(f.kind, 0) + 1
        k = int(np.argmin(f.hi - f.lo))
        a, b = np.searchsorted(sorted_lo[k], [f.lo[k] - tolerance, f.hi[k] + tolerance], side="left")
        slab = np.sort(orders[k][a:b])
        cand = slab[np.all((t_lo[slab] >= f.lo - tolerance) & (t_hi[slab] <= f.hi + tolerance), axis=1)]
        if not len(cand):
            continue
        if f.closed_form:
            place(f, cand, f.distance)
        else:
            pending.append((f, cand))
    surface_fitted = 0
    for f, cand in pending:  # the costly distances only for triangles no closed form has placed
        left = cand[best[cand] > min(tolerance, PLACED)]
        if len(left):
            surface_fitted += len(np.unique(t[left]))
            place(f, left, f.distance)
    worst = int(np.argmax(best)) if len(t) else 0
    if len(t) and best[worst] > tolerance:
        off = int(np.count_nonzero(best > tolerance))
        if nearest[worst] >= 0:
            f = faces[nearest[worst]]
            d = f.distance(corners[worst])
            p = corners[worst][int(np.argmax(d))]
            where = f"{best[worst]:.4f} mm off the nearest face (a {f.kind}) of the B-rep"
        else:
            p, where = corners[worst][0], "outside every face's bounding box"
        require(False, f"{name}: the mesh vertex at ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) mm is {where} "
                       f"(allowed {tolerance:.4f} mm; {off} of {len(t)} triangles off it)")
    return {"vertices_checked": int(len(np.unique(t))), "max_distance_mm": float(best.max()) if len(t) else 0.0,
            "faces": dict(sorted(kinds.items())), "surface_fitted_vertices": surface_fitted}
