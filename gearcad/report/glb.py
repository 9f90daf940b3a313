"""GLB (binary glTF 2.0) files of the assembled drive, for viewing (report.html's 3D view, any glTF viewer).

Each part is one node and one mesh named after the part (``flexspline``, ...),
with one PBR material of the same name whose ``baseColorFactor`` is the part's
display colour (converted from sRGB to the linear values glTF specifies).
Positions are float32 millimetres in the drive frame (Z the drive axis), as
in the STL files; no normals (viewers shade flat), no textures. The meshes are
the ones the build already made: the STL meshes of the parts and, for the
deformed assembly, the 3D interference check's deformed rim
(:func:`gearcad.checks.interference_3d.interference_3d`, ``rim_meshes``).

Written by trimesh; the build re-reads every file with another reader
(:mod:`gearcad.checks.glb`, pygltflib).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MODEL_LABELS", "MeshPart", "clustered", "decimated", "drive_models", "linear_from_srgb", "srgb_from_linear",
           "write_glb"]

# file stem -> what the report's 3D view calls it
MODEL_LABELS = {"assembly": "assembly", "assembly_deformed": "deformed assembly"}


@dataclass(frozen=True)
class MeshPart:
    """One named, coloured triangle mesh.

    Attributes:
        name: part name (node, mesh and material name in the file).
        vertices: (n, 3) positions, mm.
        triangles: (m, 3) vertex indices, counter-clockwise seen from outside.
        color: display colour, sRGB 0..1.
    """

    name: str
    vertices: np.ndarray
    triangles: np.ndarray
    color: tuple[float, float, float]

    def rotated_z(self, angle: float) -> MeshPart:
        """The same mesh turned by ``angle`` (rad) about the drive axis Z."""
        c, s = math.cos(angle), math.sin(angle)
        v = self.vertices
        turned = np.column_stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]])
        return MeshPart(self.name, turned, self.triangles, self.color)


def drive_models(parts: Sequence[Any], meshes: dict[str, Any], rim_meshes: dict[float, tuple[np.ndarray, np.ndarray]],
                 omega_deg: float) -> dict[str, list[MeshPart]]:
    """The two GLB models of a build, as the STEP assemblies hold them.

    Args:
        parts: the built parts (name and colour are used), in assembly order.
        meshes: part name -> its STL mesh (``vertices``, ``faces``).
        rim_meshes: the 3D interference check's deformed rim meshes by wave-generator angle (deg).
        omega_deg: wave-generator angle of the deformed assembly (deg); the check must have meshed it.

    Returns:
        ``assembly``: every part; ``assembly_deformed``: the deformed rim (``flexspline_deformed``, in the
        flexspline's colour), the rigid spline, and the wave generator turned by ``omega_deg``.

    Raises:
        ValueError: the check has no rim mesh at ``omega_deg``.
    """
    near = [a for a in rim_meshes if abs(a - omega_deg) <= 1e-9]
    if not near:
        raise ValueError(f"no deformed rim mesh at {omega_deg} deg (the 3D check meshed {sorted(rim_meshes)})")
    rim = rim_meshes[near[0]]
    omega = math.radians(omega_deg)
    nominal = {p.name: MeshPart(p.name, np.asarray(meshes[p.name].vertices), np.asarray(meshes[p.name].faces),
                                tuple(p.color)) for p in parts}
    rim_part = MeshPart("flexspline_deformed", rim[0], rim[1], nominal["flexspline"].color)
    return {"assembly": list(nominal.values()),
            "assembly_deformed": [rim_part, nominal["rigid_spline"], nominal["wave_generator"].rotated_z(omega)]}


def clustered(part: MeshPart, cell: float, origin: np.ndarray) -> MeshPart:
    """``part`` with its vertices clustered on a grid of ``cell`` mm cubes (corner ``origin``): the vertices in
    one cube become one at their mean, triangles that lose a corner that way and repeats of a triangle are
    dropped, the others keep their sense.

    Every vertex of the result is the mean of vertices of ``part`` within one cube: within ``cell * sqrt(3)``
    of them.
    """
    v = np.asarray(part.vertices, dtype=float)
    cube = np.floor((v - origin) / cell).astype(np.int64)
    cube -= cube.min(axis=0)
    n = cube.max(axis=0) + 1
    _, index = np.unique((cube[:, 0] * n[1] + cube[:, 1]) * n[2] + cube[:, 2], return_inverse=True)
    count = np.bincount(index)
    means = np.column_stack([np.bincount(index, weights=v[:, i]) / count for i in range(3)])
    tri = index[np.asarray(part.triangles)]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    ordered = np.sort(tri, axis=1)
    m = int(len(means))
    _, first = np.unique((ordered[:, 0] * m + ordered[:, 1]) * m + ordered[:, 2], return_index=True)
    tri = tri[np.sort(first)]
    used, compact = np.unique(tri, return_inverse=True)
    return MeshPart(part.name, means[used], compact.reshape(-1, 3), part.color)


def decimated(parts: Sequence[MeshPart], budget: int) -> tuple[list[MeshPart], float]:
    """``parts`` with at most ``budget`` triangles in all, for report.html's 3D view: each clustered
    (:func:`clustered`) on one grid whose cell is at the budget's edge (doubled from 1e-4 of the model's size
    until the budget is met, then 10 halvings of the last bracket; the count is not monotone in the cell, so
    this is the edge bisection finds, not always the very smallest cell).

    Returns:
        The parts and the cell (mm); the parts themselves and 0.0 when they are within the budget already.
    """
    if sum(len(p.triangles) for p in parts) <= budget:
        return list(parts), 0.0
    points = np.vstack([np.asarray(p.vertices, dtype=float) for p in parts])
    origin = points.min(axis=0)
    size = float(np.linalg.norm(points.max(axis=0) - origin))

    def made(cell: float) -> tuple[list[MeshPart], int]:
        out = [clustered(p, cell, origin) for p in parts]
        return out, sum(len(p.triangles) for p in out)

    lo, hi = 0.0, 1e-4 * size
    best, n = made(hi)
    while n > budget and hi < size:
        lo, hi = hi, 2.0 * hi
        best, n = made(hi)
    for _ in range(10):
        mid = 0.5 * (lo + hi)
        trial, n = made(mid)
        if n <= budget:
            hi, best = mid, trial
        else:
            lo = mid
    return best, hi


def linear_from_srgb(c: float) -> float:
    """sRGB component (0..1) to linear light, as glTF's ``baseColorFactor`` wants it."""
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def srgb_from_linear(c: float) -> float:
    """Inverse of :func:`linear_from_srgb`."""
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def write_glb(path: Path, parts: Sequence[MeshPart]) -> int:
    """Write ``parts`` as one GLB file (nodes in the given order); returns its size in bytes.

    The same parts give the same bytes.
    """
    # lazy: trimesh's exchange modules are only needed by the build, not by the geometry core
    import trimesh
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    scene = trimesh.Scene()
    factors = {}
    for p in parts:
        mesh = trimesh.Trimesh(np.asarray(p.vertices, dtype=float), np.asarray(p.triangles, dtype=np.int64),
                               process=False)
        factors[p.name] = [*(linear_from_srgb(c) for c in p.color), 1.0]
        mesh.visual = TextureVisuals(material=PBRMaterial(name=p.name, baseColorFactor=factors[p.name],
                                                          metallicFactor=0.3, roughnessFactor=0.5))
        scene.add_geometry(mesh, geom_name=p.name, node_name=p.name)

    def exact_colors(tree: dict) -> None:
        # trimesh keeps colours as 8-bit values; linear light needs the exact factor (dark sRGB tones)
        for mat in tree.get("materials", []):
            mat["pbrMetallicRoughness"]["baseColorFactor"] = factors[mat["name"]]

    data = scene.export(file_type="glb", include_normals=False, tree_postprocessor=exact_colors)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return len(data)
