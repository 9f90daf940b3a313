"""GLB files re-read by a reader other than their writer (pygltflib; trimesh writes them).

The check compares, part by part and in order: node, mesh and material names,
the triangle count, the triangles themselves and the positions (equal to the
source's float32 values), and the colour.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib

from gearcad.checks import require
from gearcad.report.glb import MODEL_LABELS, MeshPart, srgb_from_linear

__all__ = ["GlbPart", "check_drive_glbs", "check_glb", "check_view_glbs", "read_glb"]

_DTYPES = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC3": 3}


@dataclass(frozen=True)
class GlbPart:
    """One node of a GLB file as read back.

    Attributes:
        name: node name.
        mesh: its mesh's name.
        material: the primitive's material name.
        color: the material's base colour as sRGB 0..1.
        vertices: (n, 3) float32 positions.
        triangles: (m, 3) vertex indices.
    """

    name: str
    mesh: str
    material: str
    color: tuple[float, float, float]
    vertices: np.ndarray
    triangles: np.ndarray


def _accessor(gltf: pygltflib.GLTF2, blob: bytes, index: int) -> np.ndarray:
    acc = gltf.accessors[index]
    view = gltf.bufferViews[acc.bufferView]
    width = _WIDTH[acc.type]
    dtype = np.dtype(_DTYPES[acc.componentType])
    require(view.byteStride in (None, 0, width * dtype.itemsize), "GLB: interleaved buffer views are not expected")
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    data = np.frombuffer(blob, dtype=dtype, count=acc.count * width, offset=start)
    return data.reshape(acc.count, width) if width > 1 else data


def read_glb(path: Path) -> list[GlbPart]:
    """The mesh nodes of a GLB file's scene, in scene order (one triangle primitive per mesh)."""
    gltf = pygltflib.GLTF2().load_binary(str(path))
    blob = gltf.binary_blob()
    require(blob is not None, f"{path}: no binary chunk")
    out = []
    for n in gltf.scenes[gltf.scene or 0].nodes:
        node = gltf.nodes[n]
        require(node.mesh is not None, f"{path}: node {node.name!r} has no mesh")
        mesh = gltf.meshes[node.mesh]
        require(len(mesh.primitives) == 1, f"{path}: mesh {mesh.name!r} has {len(mesh.primitives)} primitives")
        prim = mesh.primitives[0]
        require(prim.mode in (None, 4), f"{path}: mesh {mesh.name!r} is not a triangle list")
        mat = gltf.materials[prim.material]
        color = tuple(srgb_from_linear(c) for c in mat.pbrMetallicRoughness.baseColorFactor[:3])
        verts = _accessor(gltf, blob, prim.attributes.POSITION)
        tris = _accessor(gltf, blob, prim.indices).reshape(-1, 3)
        out.append(GlbPart(node.name, mesh.name, mat.name, color, verts, tris))  # type: ignore[arg-type]
    return out


def check_glb(path: Path, expected: Sequence[MeshPart]) -> dict[str, Any]:
    """Re-read ``path`` and compare it with the meshes it was written from.

    Raises:
        CheckError: a name, count, triangle, position or colour differs.

    Returns:
        ``{"parts": [names], "triangles": {name: count}, "bytes": size}`` for report.json.
    """
    back = read_glb(path)
    names = [p.name for p in back]
    require(names == [p.name for p in expected], f"{path}: parts {names}, expected {[p.name for p in expected]}")
    for got, want in zip(back, expected, strict=True):
        where = f"{path}: {want.name}"
        require(got.mesh == want.name and got.material == want.name,
                f"{where}: mesh/material named {got.mesh!r}/{got.material!r}")
        require(len(got.triangles) == len(want.triangles),
                f"{where}: {len(got.triangles)} triangles, the source mesh has {len(want.triangles)}")
        require(np.array_equal(got.triangles, want.triangles), f"{where}: the triangles differ from the source mesh")
        require(np.array_equal(got.vertices, np.asarray(want.vertices, dtype=np.float32)),
                f"{where}: the positions differ from the source mesh")
        require(max(abs(a - b) for a, b in zip(got.color, want.color, strict=True)) <= 1e-6,
                f"{where}: colour {got.color}")
    return {"parts": names, "triangles": {p.name: len(p.triangles) for p in back},
            "bytes": Path(path).stat().st_size}


def check_drive_glbs(folder: Path, models: dict[str, list[MeshPart]], stl_triangles: dict[str, int],
                     rim_triangles: int) -> dict[str, Any]:
    """Check ``folder/glb/<model>.glb`` against its meshes and the triangle counts other stages reported.

    Args:
        folder: the build folder.
        models: :func:`gearcad.report.glb.drive_models`.
        stl_triangles: part name -> triangles the STL writer wrote.
        rim_triangles: triangles of the 3D check's deformed rim mesh.

    Returns:
        The ``glb`` section of report.json.
    """
    expected = {**stl_triangles, "flexspline_deformed": rim_triangles}
    out: dict[str, Any] = {"writer": "trimesh", "reader": "pygltflib", "models": {}}
    for key, parts in models.items():
        rel = f"glb/{key}.glb"
        got = check_glb(folder / rel, parts)
        for name, n in got["triangles"].items():
            require(n == expected[name], f"{rel}: {name} has {n} triangles, its source mesh {expected[name]}")
        out["models"][key] = {"file": rel, "label": MODEL_LABELS[key], **got}
    return out


def check_view_glbs(folder: Path, view: dict[str, tuple[list[MeshPart], float]], models: dict[str, Any],
                    mode: str, budget: int) -> dict[str, Any]:
    """The models report.html's 3D view embeds (``report.viewer``), checked like the glb/ files.

    Args:
        folder: the build folder.
        view: model key -> its decimated parts and grid cell (:func:`gearcad.report.glb.decimated`), written to
            ``glb/view/<model>.glb`` where the cell is not 0 (``viewer = "decimated"``; empty otherwise).
        models: the ``glb`` section's ``models`` (:func:`check_drive_glbs`).
        mode: ``report.viewer``: decimated, full or off.
        budget: ``report.viewer_triangles``.

    Returns:
        The ``glb.view`` section of report.json: per model the file embedded, its parts, triangles, bytes and
        grid cell (mm; 0: the full file).
    """
    out: dict[str, Any] = {"mode": mode, "models": {}}
    if mode == "off":
        return out
    if mode == "decimated":
        out["triangle_budget"] = budget
    for key, full in models.items():
        parts, cell = view.get(key, ([], 0.0))
        if cell > 0:
            rel = f"glb/view/{key}.glb"
            got = check_glb(folder / rel, parts)
            total = sum(got["triangles"].values())
            require(total <= budget, f"{rel}: {total} triangles, more than report.viewer_triangles = {budget}")
            out["models"][key] = {"file": rel, "label": full["label"], **got, "cell_mm": cell}
        else:
            out["models"][key] = {**full, "cell_mm": 0.0}
    return out
