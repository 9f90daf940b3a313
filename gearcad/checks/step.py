"""STEP re-import: volume, solid count and names read back from the written files.

The files are read with OCC's XCAF reader (names, assembly structure) and its
shape healing, except the healing of self-intersecting wires: that pass is
quadratic in the edges of a wire, and a toothed face has one wire of
thousands of edges (the default rigid spline's transfer took 9.3 s with it,
1.5 s without). The check is the stricter for it: the solids must come back
valid and with their volume without having been repaired.

An assembly file repeats the B-reps of the part files: it is not transferred
again but checked by its structure and against the part files' B-reps
(:mod:`gearcad.checks.step_graph`, :func:`assembly_summary`); every file's
product tree is read by that second reader, the part files' shapes by OCC.

Reading is still the slowest check, so :func:`reimport_all` spreads the files
over worker processes forked from the caller (:class:`gearcad.forked.Forked`:
the build forks them after its solids, so they start with OCP already loaded,
where a fresh interpreter paid about 1.3 s of CPU to import it; no ``__main__``
guard is needed by callers).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.Resource import Resource_DataMapOfAsciiStringAsciiString
from OCP.STEPCAFControl import STEPCAFControl_Reader
from OCP.TCollection import TCollection_AsciiString, TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDF import TDF_Label, TDF_LabelSequence
from OCP.TDocStd import TDocStd_Document
from OCP.XCAFDoc import XCAFDoc_DocumentTool, XCAFDoc_ShapeTool

from gearcad.checks import CheckError, require
from gearcad.checks.limits import STEP_REL_VOLUME
from gearcad.checks.step_graph import PLACEMENT_TOLERANCE, Product, StepGraph, compare_products, same_solids
from gearcad.forked import Forked
from gearcad.occ import count_solids, is_valid, volume

__all__ = ["MeshOnBrep", "Reimport", "assembly_summary", "check_step", "read_step", "reimport_all", "start_reimport",
           "step_summary"]


def _label_name(label) -> str:
    attr = TDataStd_Name()
    if label.FindAttribute(TDataStd_Name.GetID_s(), attr):
        return TCollection_AsciiString(attr.Get()).ToCString()
    return ""


def read_step(path: str) -> tuple[Any, str, list[str]]:
    """The shape (``TopoDS_Shape``) of a STEP file, its top-level name and its components' names."""
    doc = TDocStd_Document(TCollection_ExtendedString("XCAF"))
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    require(reader.ReadFile(path) == IFSelect_ReturnStatus.IFSelect_RetDone, f"{path}: not a readable STEP file")
    fix = Resource_DataMapOfAsciiStringAsciiString()  # after ReadFile, which loads the defaults
    fix.Bind(TCollection_AsciiString("FixShape.FixSelfIntersectionMode"), TCollection_AsciiString("0"))
    reader.SetShapeFixParameters(fix)
    require(reader.Transfer(doc), f"{path}: STEP transfer failed")
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    free = TDF_LabelSequence()
    tool.GetFreeShapes(free)
    require(free.Length() == 1, f"{path}: {free.Length()} top-level shapes, expected 1")
    top = free.Value(1)
    children = []
    if XCAFDoc_ShapeTool.IsAssembly_s(top):
        comps = TDF_LabelSequence()
        XCAFDoc_ShapeTool.GetComponents_s(top, comps)
        for i in range(1, comps.Length() + 1):
            ref = TDF_Label()
            comp = comps.Value(i)
            children.append(_label_name(ref if XCAFDoc_ShapeTool.GetReferredShape_s(comp, ref) else comp))
    return XCAFDoc_ShapeTool.GetShape_s(top), _label_name(top), children


@dataclass(frozen=True)
class MeshOnBrep:
    """A mesh file whose every vertex must lie on the B-rep of the STEP file read back beside it
    (:func:`gearcad.checks.surfaces.vertices_on_brep`), within ``tolerance_mm`` (the chord tolerance)."""

    path: str
    tolerance_mm: float


def step_summary(path: str, transfer: bool = True, mesh: MeshOnBrep | None = None) -> dict[str, Any]:
    """What a STEP file holds, read back in a worker.

    Every file: its product tree by :class:`~gearcad.checks.step_graph.StepGraph` (``tree``, ``entities``) and
    the entity count of OCC's parser (``occ_entities``). With ``transfer`` (a part file) also OCC's shape:
    volume, solid count, validity and the XCAF names; without it (an assembly, see :func:`assembly_summary`)
    the names come from the product tree. With ``mesh`` (an STL file of the part), every vertex of it on the
    shape read back (``mesh_on_brep``: :func:`~gearcad.checks.surfaces.vertices_on_brep`'s figures).

    Raises:
        CheckError: a mesh vertex is off the B-rep (naming the mesh file), or the file cannot be read.
    """
    graph = StepGraph(path)
    tree = graph.products()
    out: dict[str, Any] = {"path": path, "entities": len(graph), "tree": tree.to_json()}
    if transfer:
        topo, label, children = read_step(path)
        if mesh is not None:
            from gearcad.checks.mesh import load_mesh  # trimesh: only where a mesh is checked
            from gearcad.checks.surfaces import vertices_on_brep

            m = load_mesh(Path(mesh.path))
            out["mesh_on_brep"] = vertices_on_brep(mesh.path, topo, m.vertices, m.faces, mesh.tolerance_mm)
        return {"volume_mm3": volume(topo), "solids": count_solids(topo), "valid": is_valid(topo),
                "label": label, "children": children, **out}
    return {**out, "label": tree.name, "children": tree.child_names(), "occ_entities": _occ_entities(path)}


def _occ_entities(path: str) -> int:
    """Entities of the file as OCC's STEP parser reads them (no shape transfer)."""
    reader = STEPCAFControl_Reader()
    require(reader.ReadFile(path) == IFSelect_ReturnStatus.IFSelect_RetDone, f"{path}: not a readable STEP file")
    return int(reader.Reader().StepModel().NbEntities())


def assembly_summary(path: str, summary: dict[str, Any], parts: dict[str, dict[str, Any]],
                     placements: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """An assembly's :func:`step_summary` (read without transfer) completed from its part files' summaries.

    Each child product must equal the product tree of its part file (``parts[name]``, re-imported in full) solid
    by solid, and sit at ``placements[name]`` (default: where the part file has it, the identity); the
    assembly's volume and validity are then its parts'.

    Raises:
        CheckError: the two parsers disagree, a part is missing, differs from its file or is misplaced.
    """
    require(summary["entities"] == summary["occ_entities"],
            f"{path}: {summary['entities']} entities, OCC's STEP parser reads {summary['occ_entities']}")
    tree = Product.from_json(summary["tree"])
    volume_mm3, valid, problems = 0.0, True, []
    graphs: dict[str, StepGraph] = {}

    def graph(file: str) -> StepGraph:  # read again here only where a part's copy differs from its file
        if file not in graphs:
            graphs[file] = StepGraph(file)
        return graphs[file]

    for placement, child in tree.children:
        require(child.name in parts, f"{path}: {child.name} has no part file to compare with")
        part = parts[child.name]
        want = (placements or {}).get(child.name, np.eye(4))
        if not np.allclose(placement, want, rtol=0, atol=PLACEMENT_TOLERANCE):
            problems.append(f"{path}: {child.name} is not at its place in the assembly")
        problems += compare_products(path, child, Product.from_json(part["tree"]), child.name,
                                     near=partial(_same_solids, graph, path, part["path"]))
        volume_mm3 += part["volume_mm3"]
        valid = valid and part["valid"]
    require(not problems, "; ".join(problems))
    return {**summary, "volume_mm3": volume_mm3, "solids": tree.solid_count(), "valid": valid}


def _same_solids(graph: Callable[[str], StepGraph], path: str, part_path: str, got: Product, want: Product) -> bool:
    return same_solids(got, graph(path), want, graph(part_path))


@dataclass
class Reimport:
    """STEP files being re-imported by forked worker processes; :meth:`results` waits for them."""

    jobs: list[Forked]
    done: dict[str, dict[str, Any]] = field(default_factory=dict)
    spans: list[list[Any]] = field(default_factory=list)  # each finished worker: [its files, start s, end s]

    def extend(self, other: Reimport) -> None:
        """Wait for ``other``'s workers too (files written later, read beside these)."""
        self.jobs += other.jobs
        self.done.update(other.done)
        self.spans += other.spans

    def cancel(self) -> None:
        """Stop the workers still running (a check before failed) and remove their result files."""
        for job in self.jobs:
            if job.pid is not None:
                os.kill(job.pid, signal.SIGKILL)
                os.waitpid(job.pid, 0)
            job.path.unlink(missing_ok=True)
        self.jobs = []

    def results(self) -> dict[str, dict[str, Any]]:
        """:func:`step_summary` of every file, by path (waits for the workers).

        Raises:
            CheckError: a worker failed (an unreadable file, a failed transfer) or died.
        """
        while self.jobs:
            job = self.jobs.pop(0)
            try:
                got = job.result()
            except Exception as exc:  # a failed check, a reader's exception, or the worker died (a crash)
                raise CheckError(f"STEP re-import: {exc}") from exc
            self.done.update(got)
            self.spans.append([f"re-import {', '.join(Path(p).stem for p in got)}", job.started,
                               job.started + job.seconds])
        return self.done


def start_reimport(paths: list[Path], workers: int, structure: Sequence[Path] = (),
                   meshes: Mapping[Path, MeshOnBrep] | None = None) -> Reimport:
    """Start reading ``paths`` (shapes transferred) and ``structure`` (assemblies: no transfer) back in ``workers``
    forked worker processes (0: now, in this process) and return at once; ``meshes``: a part file's mesh whose
    vertices are checked on the shape read back (:func:`step_summary`).

    The files are spread over the workers, the costliest first, onto the least loaded one.
    """
    on = {str(p): m for p, m in (meshes or {}).items()}
    jobs = [(str(p), True, on.get(str(p))) for p in paths] + [(str(p), False, None) for p in structure]
    if workers <= 0:
        return Reimport([], _summaries(jobs))
    groups: list[list[tuple[str, bool, MeshOnBrep | None]]] = [[] for _ in range(min(workers, len(jobs)))]
    loads = [0.0] * len(groups)
    for job in sorted(jobs, key=lambda job: -_cost(*job)):
        k = loads.index(min(loads))
        groups[k].append(job)
        loads[k] += _cost(*job)
    return Reimport([Forked.start(partial(_summaries, g)) for g in groups])


def _summaries(group: list[tuple[str, bool, MeshOnBrep | None]]) -> dict[str, dict[str, Any]]:
    """One worker's files: :func:`step_summary` of each, by path."""
    return {p: step_summary(p, transfer, mesh) for p, transfer, mesh in group}


def _cost(path: str, transfer: bool, mesh: MeshOnBrep | None = None) -> float:
    """Relative CPU of reading ``path`` back (a shape transfer costs about five times the structure read; a mesh
    checked on it about a third of its STL's size: measured on the default build)."""
    return Path(path).stat().st_size * (1.0 if transfer else 0.2) + (
        Path(mesh.path).stat().st_size / 3 if mesh is not None else 0.0)


def reimport_all(paths: list[Path], workers: int, structure: Sequence[Path] = ()) -> dict[str, dict[str, Any]]:
    """:func:`step_summary` of every file in ``workers`` worker processes (0: in this process)."""
    return start_reimport(paths, workers, structure).results()


def check_step(name: str, summary: dict[str, Any], volume: float, solids: int, label: str | None = None,
               children: list[str] | None = None, volume_tolerance: float | None = None) -> None:
    """Compare a re-imported STEP file with the solid that was written (``volume_tolerance``: mm^3, default
    STEP_REL_VOLUME of ``volume``; larger where ``volume`` comes from the profiles, not the B-rep)."""
    require(summary["valid"], f"{name}: the re-imported STEP shape is not valid")
    require(summary["solids"] == solids, f"{name}: STEP holds {summary['solids']} solids, expected {solids}")
    allowed = STEP_REL_VOLUME * abs(volume) if volume_tolerance is None else volume_tolerance
    require(abs(summary["volume_mm3"] - volume) <= allowed,
            f"{name}: STEP volume {summary['volume_mm3']:.6f} != {volume:.6f} mm^3 (allowed {allowed:.6f})")
    if label is not None:
        require(summary["label"] == label, f"{name}: STEP name {summary['label']!r}, expected {label!r}")
    if children is not None:
        require(sorted(summary["children"]) == sorted(children),
                f"{name}: STEP parts {summary['children']}, expected {children}")
