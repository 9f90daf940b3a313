"""Mesh checks (trimesh): watertight, consistent winding, volume, tooth count and section vs profile.

The tooth count and the section are read from the STL itself: a plane section
at mid face width, the toothed loop found by its radial spread, teeth counted
as upward crossings of the mid radius, and every section point mapped into the
sketched pitch and measured against the profile.
"""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_Sphere
from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED, TopAbs_SOLID
from OCP.TopLoc import TopLoc_Location
from scipy.spatial import cKDTree
from trimesh.intersections import mesh_plane

from gearcad.cad.export import degenerate_triangles
from gearcad.cad.part import DrivePart
from gearcad.checks import CheckError, require
from gearcad.checks.folder import count_teeth
from gearcad.checks.limits import MESH_REL_VOLUME
from gearcad.geometry.curves import polar_angle, polyline_distance, rotate
from gearcad.occ import sub_shapes

__all__ = ["check_mesh", "count_teeth", "load_mesh", "read_3mf", "same_vertices", "section_check", "section_points",
           "toothed_points"]


def load_mesh(path: Path):
    return trimesh.load(str(path), force="mesh")


_3MF_MODEL = "3D/3dmodel.model"
_3MF_VERTEX = re.compile(rb'<vertex x="([^"]*)" y="([^"]*)" z="([^"]*)" */>')
_3MF_TRIANGLE = re.compile(rb'<triangle v1="(\d+)" v2="(\d+)" v3="(\d+)" */>')
_3MF_OBJECT = re.compile(rb'<object id="\d+" name="([^"]*)"')


def read_3mf(path: Path) -> tuple[str, np.ndarray, np.ndarray]:
    """Name, vertices and triangles of the single mesh object of a 3MF file.

    Read with the zip and XML text of the file, not with lib3mf (its writer): every ``<vertex>`` and
    ``<triangle>`` element must parse, the unit must be millimetres, and the coordinates are rounded to
    single precision as 3MF readers hold them (the same numbers lib3mf's reader gives).
    """
    with zipfile.ZipFile(path) as archive:
        data = archive.read(_3MF_MODEL)
    require(b'unit="millimeter"' in data[:2000], f"{path}: the 3MF model is not in millimetres")
    names = _3MF_OBJECT.findall(data)
    require(len(names) == 1, f"{path}: {len(names)} mesh objects, expected 1")
    vertices, triangles = _3MF_VERTEX.findall(data), _3MF_TRIANGLE.findall(data)
    require(len(vertices) == data.count(b"<vertex ") and len(triangles) == data.count(b"<triangle "),
            f"{path}: unreadable <vertex> or <triangle> elements")
    try:
        verts = np.array(vertices, dtype=np.float64).astype(np.float32).astype(np.float64).reshape(-1, 3)
        tris = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    except ValueError as exc:
        raise CheckError(f"{path}: unreadable <vertex> or <triangle> elements ({exc})") from exc
    require(len(tris) == 0 or (tris.min() >= 0 and tris.max() < len(verts)),
            f"{path}: a triangle refers to a vertex the file does not hold")
    return names[0].decode("utf-8"), verts, tris


def check_mesh(name: str, mesh, brep_volume: float, per_solid: bool = False, reference: str = "the B-rep"
               ) -> dict[str, Any]:
    """Watertight, consistent winding, a volume, and the volume within 0.5 % of the B-rep's (``reference`` names
    where ``brep_volume`` comes from in the message).

    ``per_solid``: the mesh holds several touching solids whose shared surfaces
    merge vertices, so only the volume is checked here; the topology is checked
    on each solid's own mesh (:func:`solid_meshes`).
    """
    watertight = bool(mesh.is_watertight)
    winding = bool(mesh.is_winding_consistent)
    is_volume = bool(mesh.is_volume)
    rel = float(mesh.volume / brep_volume - 1.0)
    if per_solid:
        watertight = winding = is_volume = None  # type: ignore[assignment]
    else:
        require(watertight, f"{name}: the mesh is not watertight")
        require(winding, f"{name}: the mesh winding is not consistent")
        require(is_volume, f"{name}: the mesh does not bound a volume")
    require(abs(rel) <= MESH_REL_VOLUME, f"{name}: mesh volume differs from {reference} by {rel:+.3%}")
    return {"triangles": int(len(mesh.faces)), "watertight": watertight, "winding_consistent": winding,
            "is_volume": is_volume, "volume_rel_error": rel}


def same_vertices(name: str, vertices: np.ndarray, reference: np.ndarray, reference_name: str) -> float:
    """Every vertex of a mesh file within 1e-6 mm and four single-precision steps a coordinate of the nearest
    vertex of ``reference``
    (the same mesh in another file, whose vertices are checked on the B-rep), and one for each; returns the
    largest distance (mm).

    The 3MF and STL files hold one triangulation, each in its own number format (3MF's decimals round
    the last float32 digit: up to 3.8e-6 mm a coordinate at 50 mm on the default build).
    """
    v, ref = np.asarray(vertices, dtype=float), np.asarray(reference, dtype=float)
    require(len(v) == len(ref), f"{name}: {len(v)} vertices, {reference_name} has {len(ref)}")
    dist, index = cKDTree(ref).query(v)
    shared = len(v) - len(np.unique(index))
    require(shared == 0, f"{name}: {shared} vertices nearest to a vertex of {reference_name} another one is nearest to")
    allowed = 1e-6 + 4.0 * math.sqrt(3.0) * np.spacing(np.abs(v).max(axis=1).astype(np.float32)).astype(float)
    worst = int(np.argmax(dist - allowed))
    require(dist[worst] <= allowed[worst],
            f"{name}: the vertex at ({v[worst, 0]:.4f}, {v[worst, 1]:.4f}, {v[worst, 2]:.4f}) mm is "
            f"{dist[worst]:.2e} mm from every vertex of {reference_name} (allowed {allowed[worst]:.1e} mm: the same "
            f"mesh in two files)")
    return float(dist.max())


def section_points(mesh, z: float) -> np.ndarray:
    """End points (n, 2) of the segments where the plane z = const cuts the mesh."""
    seg = mesh_plane(mesh, plane_normal=[0.0, 0.0, 1.0], plane_origin=[0.0, 0.0, z])
    require(len(seg) > 0, f"no section at z = {z}")
    return np.unique(np.round(seg.reshape(-1, 3)[:, :2], 12), axis=0)


def toothed_points(points: np.ndarray, r_lo: float, r_hi: float) -> np.ndarray:
    """The section points in the band of the toothed outline's radii."""
    r = np.hypot(points[:, 0], points[:, 1])
    return points[(r >= r_lo) & (r <= r_hi)]


def section_check(part: DrivePart, mesh, tolerance: float) -> dict[str, Any]:
    """Tooth count and distance of the mesh section from the sketched profile (toothed parts)."""
    sk = part.require_sketch()
    r_prof = np.hypot(*sk.profile.sample(400).points.T)
    margin = 0.25 * (r_prof.max() - r_prof.min())
    toothed = toothed_points(section_points(mesh, part.section_z), r_prof.min() - margin, r_prof.max() + margin)
    teeth = count_teeth(toothed)
    require(teeth == sk.teeth, f"{part.name}: {teeth} teeth in the mesh section, expected {sk.teeth}")
    pitch = sk.pitch
    ang = polar_angle(toothed)
    k = np.round(ang / pitch)
    local = rotate(toothed, -k * pitch)
    prof = sk.profile.sample(4000).points
    ref = np.vstack([rotate(prof, pitch)[:-1], prof, rotate(prof, -pitch)[1:]])
    dist = polyline_distance(local, ref)
    worst = float(dist.max())
    require(worst <= tolerance, f"{part.name}: the mesh section is {worst:.2e} mm from the profile "
                                f"(allowed {tolerance:.2e} mm)")
    return {"section_teeth": teeth, "section_max_deviation_mm": worst, "section_points": int(len(toothed)),
            "section_tolerance_mm": tolerance,
            "radius_band_mm": [float(r_prof.min() - margin), float(r_prof.max() + margin)]}


def solid_meshes(shape, spheres: bool = True) -> list:
    """One trimesh per solid of ``shape`` from its current B-rep triangulation (touching solids stay apart);
    degenerate triangles are dropped as the STL writer drops them. ``spheres=False``: None for each solid that is
    one spherical face (a ball: :mod:`gearcad.checks.ball_files` checks those in closed form)."""
    out: list = []
    for solid in sub_shapes(shape.wrapped, TopAbs_SOLID):
        faces = sub_shapes(solid, TopAbs_FACE)
        if not spheres and len(faces) == 1 and BRepAdaptor_Surface(faces[0]).GetType() == GeomAbs_Sphere:
            out.append(None)
            continue
        verts, tris, base = [], [], 0
        for face in faces:
            loc = TopLoc_Location()
            tri = BRep_Tool.Triangulation_s(face, loc)
            require(tri is not None, "a face has no triangulation")
            trsf = loc.Transformation()
            for i in range(1, tri.NbNodes() + 1):
                p = tri.Node(i).Transformed(trsf)
                verts.append((p.X(), p.Y(), p.Z()))
            flip = face.Orientation() == TopAbs_REVERSED
            for i in range(1, tri.NbTriangles() + 1):
                a, b, c = tri.Triangle(i).Get()
                tris.append((base + a - 1, base + c - 1, base + b - 1) if flip
                            else (base + a - 1, base + b - 1, base + c - 1))
            base += tri.NbNodes()
        v, t = np.array(verts), np.array(tris)
        out.append(trimesh.Trimesh(v, t[~degenerate_triangles(v[t])], process=True))
    return out
