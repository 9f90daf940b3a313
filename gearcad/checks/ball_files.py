"""The balls of the wave generator in its written files: the STL's balls and the DXF's ball plane.

**STL** (:func:`check_ball_meshes`): each ball checked in closed form against its own B-rep sphere.

Read from the written file (binary STL records, single precision as every reader holds them), not from the
triangulation that wrote it. The triangles are split into connected pieces (corners that are the same point
joined); a ball is the piece whose points' middle is at a B-rep ball's centre (``ball_NN``: centre and radius read
from its spherical face, :func:`gearcad.checks.ball_contact.built_balls`). For each ball, with ``c`` its centre,
``R`` its radius and ``delta`` the STL chord tolerance (``export.stl_linear_tolerance``):

* every vertex is on the sphere: ``| |v - c| - R |`` within the single-precision rounding of its coordinates;
* every triangle is within the chord: ``R - d <= delta``, ``d`` the least distance of the triangle from ``c``
  (the foot of the perpendicular if it falls inside the triangle, else the nearest point of its edges);
* every triangle faces outwards: its winding's normal points away from ``c`` (at its centroid);
* the piece is closed and consistently wound: every directed edge once, its reverse once; Euler characteristic 2;
* its volume (signed tetrahedra from ``c``) lies between the inscribed bounds ``4/3 pi (R - delta)^3`` and
  ``4/3 pi R^3``.

This replaces the generic per-solid mesh check (trimesh) for the balls: it is exact for a sphere and cheaper.

**DXF** (:func:`check_ball_plane`): the drawing re-read with ezdxf. Layer BALLS holds one circle per ball (its
equator, in the ball plane), layer GROOVES the two groove bottoms (closed chains of splines), layer CAGE the cage's
two walls when there is a cage. Every circle must be where its B-rep ball is (centre and radius within
:data:`DXF_POSITION` mm: the file holds 16 digits) and touch both groove lines: the distance from its centre to
each line (the splines' poles and knots as read, evaluated by scipy: the nearest of dense samples, then refined on
a fine grid about it) minus its radius within the curves' measured deviation (``DrivePart.sketch_deviation``, the
largest distance of the fitted offset curves from the exact ones; the exact bottoms are ``D/2`` from the ball
track) plus :data:`DXF_POSITION`.

Units: mm.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import BSpline
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from gearcad.checks import require
from gearcad.checks.ball_contact import built_balls

__all__ = ["DXF_POSITION", "check_ball_meshes", "check_ball_plane", "read_stl_corners", "sphere_mesh_findings",
           "triangle_distances", "vertex_ids"]

DXF_POSITION = 1e-6  # mm: a ball circle's centre and radius against its B-rep ball
_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def read_stl_corners(path: Path) -> np.ndarray:
    """Corners (m, 3, 3) of a binary STL file's triangles, as single precision read back (float64 copies)."""
    data = Path(path).read_bytes()
    require(len(data) >= 84, f"{path}: not a binary STL file")
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    require(len(data) == 84 + count * _RECORD.itemsize, f"{path}: {len(data)} bytes for {count} triangles")
    return np.frombuffer(data, dtype=_RECORD, offset=84)["corners"].astype(np.float64)


def triangle_distances(corners: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Least distance (m,) of each triangle (m, 3, 3) from ``point`` (3,): closed form, the foot of the
    perpendicular on its plane where that lies inside the triangle, else the nearest point of its three edges."""
    a, b, c = (corners[:, k] - point for k in range(3))
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    foot = (np.einsum("ij,ij->i", a, n) / np.where(nn > 0, nn, 1.0))[:, None] * n  # foot of the perpendicular
    inside = np.ones(len(a), dtype=bool)
    for p, q in ((a, b), (b, c), (c, a)):  # the foot on the inner side of every edge
        inside &= np.einsum("ij,ij->i", np.cross(q - p, foot - p), n) >= 0.0
    best = np.where(inside & (nn > 0), np.linalg.norm(foot, axis=1), np.inf)
    for p, q in ((a, b), (b, c), (c, a)):
        e = q - p
        ee = np.einsum("ij,ij->i", e, e)
        t = np.clip(-np.einsum("ij,ij->i", p, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p + t[:, None] * e, axis=1))
    return best


def sphere_mesh_findings(corners: np.ndarray, centre: np.ndarray, radius: float, chord: float,
                         vertex_tol: float) -> tuple[dict[str, Any], list[str]]:
    """One ball's triangles (m, 3, 3) against the sphere (``centre``, ``radius``): the figures and what is wrong."""
    rel = corners - centre
    radial = np.abs(np.linalg.norm(rel, axis=2) - radius)
    depth = radius - triangle_distances(corners, centre)
    normal = np.cross(rel[:, 1] - rel[:, 0], rel[:, 2] - rel[:, 0])
    facing = np.einsum("ij,ij->i", normal, rel.mean(axis=1))
    volume = float(np.einsum("ij,ij->i", rel[:, 0], np.cross(rel[:, 1], rel[:, 2])).sum() / 6.0)
    lo, hi = 4.0 / 3.0 * math.pi * (radius - chord) ** 3, 4.0 / 3.0 * math.pi * radius**3
    # closed and consistently wound: each directed edge once and its reverse once (vertices: equal corners)
    ids = vertex_ids(corners)
    n = int(ids.max()) + 1
    directed = np.sort(np.concatenate([ids[:, k] * n + ids[:, (k + 1) % 3] for k in range(3)]))
    repeated = int(np.count_nonzero(directed[1:] == directed[:-1]))
    edges = np.unique(directed)
    reverse = (edges % n) * n + edges // n
    unpaired = int(np.count_nonzero(edges[np.minimum(np.searchsorted(edges, reverse), len(edges) - 1)] != reverse))
    euler = n - len(edges) // 2 + len(ids)
    fig = {"triangles": int(len(corners)), "max_radial_error_mm": float(radial.max()),
           "max_chord_mm": float(depth.max()), "min_facing": float((facing / np.linalg.norm(normal, axis=1)).min()),
           "unpaired_edges": unpaired, "repeated_edges": repeated, "euler_characteristic": euler,
           "volume_mm3": volume, "volume_bounds_mm3": [lo, hi]}
    bad = []
    if radial.max() > vertex_tol:
        bad.append(f"a vertex is {radial.max():.2e} mm off the sphere (allowed {vertex_tol:.1e} mm)")
    if depth.max() > chord + vertex_tol:
        bad.append(f"a triangle is {depth.max():.4f} mm inside the sphere (chord tolerance {chord:g} mm)")
    if not (facing > 0).all():
        bad.append(f"{int((facing <= 0).sum())} triangle(s) face inwards")
    if unpaired or repeated:
        bad.append(f"the mesh is not closed ({unpaired} edge(s) without a partner, {repeated} repeated)")
    elif euler != 2:
        bad.append(f"Euler characteristic {euler}, not a sphere's 2")
    if not lo <= volume <= hi:
        bad.append(f"volume {volume:.4f} mm^3 outside the inscribed bounds [{lo:.4f}, {hi:.4f}]")
    return fig, bad


def vertex_ids(corners: np.ndarray) -> np.ndarray:
    """Vertex index (m, 3) of each triangle corner: equal coordinates, equal index (a lexicographic sort)."""
    flat = corners.reshape(-1, 3)
    order = np.lexsort((flat[:, 2], flat[:, 1], flat[:, 0]))
    s = flat[order]
    new = np.ones(len(s), dtype=bool)
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    ids = np.empty(len(s), dtype=np.int64)
    ids[order] = np.cumsum(new) - 1
    return ids.reshape(-1, 3)


def _pieces(corners: np.ndarray) -> tuple[np.ndarray, int]:
    """The connected piece of each triangle (corners that are the same point joined)."""
    ids = vertex_ids(corners)
    n = int(ids.max()) + 1 if len(ids) else 0
    graph = coo_matrix((np.ones(2 * len(ids)), (np.concatenate([ids[:, 0], ids[:, 1]]),
                                                 np.concatenate([ids[:, 1], ids[:, 2]]))), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    return label[ids[:, 0]], count


def check_ball_meshes(stl: Path, part, chord: float) -> dict[str, Any]:
    """Every ball of the wave generator's STL file against its B-rep sphere (module docstring); raises on a fault.

    Returns the figures over all balls: count, triangles per ball, largest vertex error, deepest chord, the
    volume range relative to the sphere's, and the single-precision vertex tolerance used.
    """
    names, centres, radii = built_balls(part)
    corners = read_stl_corners(stl)
    piece, count = _pieces(corners)
    order = np.argsort(piece, kind="stable")
    starts = np.searchsorted(piece[order], np.arange(count + 1))
    middles = np.array([corners[order[starts[k]:starts[k + 1]]].reshape(-1, 3).mean(axis=0) for k in range(count)])
    dist, nearest = cKDTree(centres).query(middles)
    # single precision: half a unit in the last place of the largest coordinate, per coordinate
    vertex_tol = 1.01 * math.sqrt(3.0) * 0.5 * float(np.spacing(np.float32(np.abs(corners).max())))
    figs, per_ball = [], []
    for i, name in enumerate(names):
        mine = np.nonzero((nearest == i) & (dist < 0.5 * radii[i]))[0]
        require(len(mine) == 1, f"{stl.name}: {len(mine)} mesh pieces at {name}'s centre, expected 1")
        tris = corners[order[starts[mine[0]]:starts[mine[0] + 1]]]
        fig, bad = sphere_mesh_findings(tris, centres[i], float(radii[i]), chord, vertex_tol)
        require(not bad, f"{stl.name}: {name}: " + "; ".join(bad))
        figs.append(fig)
        per_ball.append(fig["triangles"])
    sphere = [4.0 / 3.0 * math.pi * r**3 for r in radii]
    rel = [f["volume_mm3"] / v - 1.0 for f, v in zip(figs, sphere, strict=True)]
    return {"count": len(names), "triangles_per_ball": sorted(set(per_ball)),
            "max_radial_error_mm": max((f["max_radial_error_mm"] for f in figs), default=0.0),
            "max_chord_mm": max((f["max_chord_mm"] for f in figs), default=0.0), "chord_tolerance_mm": chord,
            "vertex_tolerance_mm": vertex_tol,
            "volume_rel_error": [float(min(rel, default=0.0)), float(max(rel, default=0.0))]}


def _spline_loops(entities) -> list[list[BSpline]]:
    """The spline entities as scipy B-splines, grouped into the closed chains they form (end meets start)."""
    curves = [BSpline(np.asarray(e.knots, dtype=float), np.asarray(e.control_points, dtype=float)[:, :2],
                      int(e.dxf.degree)) for e in entities]
    ends = [(c(c.t[c.k]), c(c.t[-c.k - 1])) for c in curves]
    loops, used = [], set()
    for i in range(len(curves)):
        if i in used:
            continue
        loop, j = [curves[i]], i
        used.add(i)
        while True:
            nxt = next((k for k in range(len(curves)) if k not in used
                        and np.linalg.norm(ends[k][0] - ends[j][1]) < 1e-6), None)
            if nxt is None:
                break
            loop.append(curves[nxt])
            used.add(nxt)
            j = nxt
        require(bool(np.linalg.norm(ends[j][1] - ends[i][0]) < 1e-6), "the DXF's groove line is not closed")
        loops.append(loop)
    return loops


def _line_distance(loop: list[BSpline], points: np.ndarray, dense: int = 400, fine: int = 200) -> np.ndarray:
    """Distance of each point (n, 2) from a closed chain of B-splines: the nearest of ``dense`` samples per
    curve, then ``fine`` samples over the two sample intervals about it (the least of those)."""
    params = [np.linspace(c.t[c.k], c.t[-c.k - 1], dense) for c in loop]
    samples = np.vstack([c(t) for c, t in zip(loop, params, strict=True)])
    which = np.concatenate([np.full(dense, k) for k in range(len(loop))])
    index = np.concatenate([np.arange(dense) for _ in loop])
    _, near = cKDTree(samples).query(points)
    out = np.empty(len(points))
    for i, (p, s) in enumerate(zip(points, near, strict=True)):
        k, j = int(which[s]), int(index[s])
        t = params[k]
        sub = np.linspace(t[max(j - 1, 0)], t[min(j + 1, dense - 1)], fine)
        out[i] = float(np.linalg.norm(loop[k](sub) - p, axis=1).min())
    return out


def check_ball_plane(dxf: Path, part) -> dict[str, Any]:
    """The wave generator's drawing: its BALLS circles where the B-rep's balls are, each touching both GROOVES
    lines within the part's measured curve deviation (``DrivePart.sketch_deviation``) plus :data:`DXF_POSITION`;
    a CAGE layer exactly when there is a cage. Raises on a fault; returns the figures."""
    import ezdxf  # heavy optional reader, only where a DXF file is checked

    names, centres, radii = built_balls(part)
    tolerance = float(part.sketch_deviation) + DXF_POSITION
    msp = ezdxf.readfile(str(dxf)).modelspace()
    circles = msp.query('CIRCLE[layer=="BALLS"]')
    require(len(circles) == len(names), f"{dxf.name}: {len(circles)} circles on layer BALLS for {len(names)} balls")
    got = np.array([tuple(e.dxf.center)[:2] for e in circles], dtype=float)
    r = np.array([e.dxf.radius for e in circles], dtype=float)
    offset, which = cKDTree(got).query(centres[:, :2])
    require(len(set(which.tolist())) == len(names), f"{dxf.name}: two balls nearest one circle on layer BALLS")
    radius_error = np.abs(r[which] - radii)
    worst = int(np.argmax(np.maximum(offset, radius_error)))
    require(max(offset.max(), radius_error.max()) <= DXF_POSITION,
            f"{dxf.name}: the circle of {names[worst]} is {offset[worst]:.2e} mm from its ball's centre, its radius "
            f"{radius_error[worst]:.2e} mm off (allowed {DXF_POSITION:.0e} mm)")
    lines = _spline_loops(msp.query('SPLINE[layer=="GROOVES"]'))
    require(len(lines) == 2, f"{dxf.name}: {len(lines)} closed groove lines on layer GROOVES, expected 2")
    gaps = np.array([_line_distance(line, got[which]) for line in lines]) - r[which]
    k = np.unravel_index(int(np.argmax(np.abs(gaps))), gaps.shape)
    require(np.abs(gaps).max() <= tolerance,
            f"{dxf.name}: the circle of {names[k[1]]} is {gaps[k] * 1000:+.2f} um from a groove line (touching: "
            f"within {tolerance * 1000:.2f} um)")
    cage = len(msp.query('*[layer=="CAGE"]'))
    has_cage = any(c.label == "cage" for c in part.shape.children)
    require((cage > 0) == has_cage, f"{dxf.name}: {cage} entities on layer CAGE, the wave generator "
                                    f"{'has' if has_cage else 'has no'} cage")
    return {"balls": len(names), "max_centre_offset_mm": float(offset.max()),
            "max_radius_error_mm": float(radius_error.max()), "groove_gap_um": [float(gaps.min() * 1000),
                                                                              float(gaps.max() * 1000)],
            "tolerance_um": tolerance * 1000, "cage_entities": cage}
