"""Exports: STEP (parts and assembly), STL, 3MF and DXF, all byte-reproducible.

Layout under the output folder::

    step/{flexspline,rigid_spline,pinion_cutter,wave_generator}.step, step/assembly.step
    stl/<part>.stl   3mf/<part>.3mf   dxf/<part>.dxf

* STEP: AP214 (or AP203 / AP242, ``export.step_schema``), millimetres, names
  from the labels, colours from them unless ``export.step_colors = false``
  (no presentation styles at all: some CAD systems fail on them), a fixed
  timestamp, no p-curves (2.7 times smaller files, same solids). OCC's XCAF
  writer appends the colour blocks (one MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_
  REPRESENTATION with its styled items per coloured component) in the order
  of a shape-keyed hash map, i.e. of memory addresses: files with several
  coloured components (the assembly) came out in a different order on every
  run. :func:`canonical_styles` sorts those blocks by their content and
  renumbers them, and :func:`canonical_occurrence_ids` renumbers the
  assembly-usage ids (a process-wide counter in OCC), so the same config
  gives byte-identical files whatever was written before in the process.
* STL (binary) and 3MF: one triangulation per part with an ABSOLUTE chord
  deviation ``export.stl_linear_tolerance`` and angular deviation
  ``export.stl_angular_tolerance`` (BRepMesh, after clearing any older mesh).
  3MF is written with lib3mf with UUIDs derived from the part name.
* DXF (R2000, mm): the part's main section as written by the sketches -
  true ARC and LINE entities where the profile is arcs and lines, SPLINE
  entities (the same control points and knots as in the STEP) elsewhere.
"""

from __future__ import annotations

import ctypes
import io
import os
import re
import sys
import time
import traceback
import uuid
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from build123d import Shape, Unit
from build123d.exporters3d import _create_xde  # build123d's XCAF document: names, colours, assembly (pinned < 0.13)
from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_Plane, GeomAbs_Sphere
from OCP.gp import gp_Pnt
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.IMeshTools import IMeshTools_MeshAlgoType, IMeshTools_Parameters
from OCP.Interface import Interface_Static
from OCP.Message import Message, Message_Gravity
from OCP.Poly import Poly_Triangle, Poly_Triangulation
from OCP.STEPCAFControl import STEPCAFControl_Controller, STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_StepModelType
from OCP.StlAPI import StlAPI_Writer
from OCP.TCollection import TCollection_HAsciiString
from OCP.TopAbs import TopAbs_FACE
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face
from OCP.XSControl import XSControl_WorkSession

from gearcad.cad.assembly import assembly
from gearcad.cad.part import DrivePart
from gearcad.cad.sketch import Arc2D, Curve2D, Line2D
from gearcad.cad.solids import sub_shapes
from gearcad.cad.tessellate import sphere_grid
from gearcad.errors import GeometryError
from gearcad.output import OutputLayout

__all__ = ["STEP_SCHEMAS", "STEP_TIMESTAMP", "StepLayoutError", "StepOptions", "canonical_occurrence_ids",
           "canonical_styles", "canonicalise", "degenerate_triangles", "export_drive", "export_part_step",
           "step_bytes", "write_3mf", "write_dxf", "write_step", "write_stl"]

STEP_TIMESTAMP = "2000-01-01T00:00:00"
_UUID_NS = uuid.uuid5(uuid.NAMESPACE_URL, "https://github.com/gearcad")  # gearcad's namespace for 3MF UUIDs


# the schemas of ``export.step_schema`` -> OCC's names (``write.step.schema``; OCC 7.9 also has the AP214 drafts)
STEP_SCHEMAS = {"AP214": "AP214IS", "AP203": "AP203", "AP242": "AP242DIS"}


@dataclass(frozen=True)
class StepOptions:
    """How STEP files are written (``[export]`` ``step_colors``, ``step_schema``)."""

    colors: bool = True
    schema: str = "AP214"

    @classmethod
    def of(cls, export) -> StepOptions:
        """From the design's :class:`~gearcad.design.ExportInputs`."""
        return cls(export.step_colors, export.step_schema)


def step_bytes(shape: Shape, options: StepOptions = StepOptions()) -> bytes:
    """The STEP file of ``shape`` (a part or a labelled assembly) as written by OCC's XCAF writer, in mm.

    Names always; colours (presentation styles) only with ``options.colors``; no p-curves; the header's
    timestamp fixed and its originating system ``gearcad``.
    """
    doc = _create_xde(shape, Unit.MM, auto_naming=True)
    for printer in Message.DefaultMessenger_s().Printers():  # no transfer statistics on the console
        printer.SetTraceLevel(Message_Gravity.Message_Fail)
    STEPCAFControl_Controller.Init_s()
    Interface_Static.SetCVal_s("write.step.schema", STEP_SCHEMAS[options.schema])
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 0)
    Interface_Static.SetIVal_s("write.precision.mode", 0)
    writer = STEPCAFControl_Writer(XSControl_WorkSession(), False)
    writer.SetColorMode(options.colors)
    writer.SetLayerMode(True)
    writer.SetNameMode(True)
    if not writer.Transfer(doc, STEPControl_StepModelType.STEPControl_AsIs):
        raise GeometryError("STEP transfer failed")
    header = APIHeaderSection_MakeHeader(writer.Writer().Model())  # the transfer made it, FILE_SCHEMA included
    if not header.IsDone():
        raise GeometryError("STEP transfer made no file header")
    if shape.label:
        header.SetName(TCollection_HAsciiString(shape.label))
    header.SetTimeStamp(TCollection_HAsciiString(STEP_TIMESTAMP))
    header.SetOriginatingSystem(TCollection_HAsciiString("gearcad"))
    buf = io.BytesIO()
    if writer.WriteStream(buf) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise GeometryError("STEP write failed")
    return buf.getvalue()


def write_step(shape: Shape, path: Path, options: StepOptions = StepOptions()) -> int:
    """STEP file with canonical colour blocks and occurrence ids (byte-reproducible); returns the file size."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = canonicalise(step_bytes(shape, options), path)
    path.write_bytes(data)
    return len(data)


class StepLayoutError(ValueError):
    """The writer's colour section is not laid out as :func:`canonical_styles` expects."""


STRICT_ENV = "GEARCAD_STRICT_STEP"  # set (the test suite does): an unexpected layout is an error


def canonicalise(step: bytes, path: Path) -> bytes:
    """``step`` with canonical colour blocks and occurrence ids; loud when its layout is unexpected.

    An unexpected layout leaves the file valid but no longer byte-reproducible: with
    ``GEARCAD_STRICT_STEP`` set that is a :class:`~gearcad.errors.GeometryError`, otherwise
    a warning naming the file, never a silent fallback.
    """
    try:
        styled = canonical_styles(step)
    except StepLayoutError as exc:
        if os.environ.get(STRICT_ENV):
            raise GeometryError(f"{path}: STEP colour section not canonicalised: {exc}") from exc
        warnings.warn(f"{path}: STEP colour section not canonicalised ({exc}); the file is valid but not "
                      "byte-reproducible", stacklevel=2)
        styled = step
    return canonical_occurrence_ids(styled)


_MDGPR = b"MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION("
_REF = re.compile(rb"#(\d+)")


def _records(text: bytes) -> list[bytes] | None:
    """Split ``#n = ...;`` records (a ';' inside a quoted string does not end a record)."""
    out, start, quoted = [], 0, False
    for i, ch in enumerate(text):
        if ch == 0x27:  # '
            quoted = not quoted
        elif ch == 0x3B and not quoted:  # ;
            out.append(text[start:i + 1].strip())
            start = i + 1
    return out if not text[start:].strip() and not quoted else None


def _unwrap(record: bytes) -> bytes:
    """The record on one line: the writer's line breaks (and their indentation) outside strings removed."""
    parts = record.split(b"'")
    for k in range(0, len(parts), 2):  # even pieces are outside quotes
        parts[k] = re.sub(rb"\s*\n\s*", b"", parts[k])
    return b"'".join(parts)


def _wrap(record: bytes, width: int = 78) -> bytes:
    """Break a record after commas so that lines stay under ``width`` (continuation indented by 2)."""
    if len(record) <= width:
        return record
    lines, line = [], b""
    for piece in re.split(rb"(?<=,)", record):
        if line and len(line) + len(piece) > width:
            lines.append(line)
            line = b"  "
        line += piece
    lines.append(line)
    return b"\n".join(lines)


# one NEXT_ASSEMBLY_USAGE_OCCURRENCE record: its id, then anything up to the ';' that ends it outside quotes
_NAUO = re.compile(rb"(#\d+ = )NEXT_ASSEMBLY_USAGE_OCCURRENCE\('\d+'((?:[^';]|'[^']*')*);")


def canonical_occurrence_ids(step: bytes) -> bytes:
    """The ids of the NEXT_ASSEMBLY_USAGE_OCCURRENCEs numbered 1, 2, ... in file order.

    OCC takes them from a counter that runs on over every STEP file the
    process writes, so a part file's id depended on what was written before
    it (and in which process), and so did where the writer broke the record's
    line. They only need to be unique within the file; each record is
    renumbered and re-wrapped.
    """
    counter = iter(range(1, 1 << 30))

    def renumber(m: re.Match) -> bytes:
        record = m.group(1) + b"NEXT_ASSEMBLY_USAGE_OCCURRENCE('%d'" % next(counter) + m.group(2) + b";"
        return _wrap(_unwrap(record))

    return _NAUO.sub(renumber, step)


def canonical_styles(step: bytes) -> bytes:
    """``step`` with its colour section in a canonical order and numbering (see the module docstring).

    The colour section is the tail of the DATA section from the first
    MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION on; its entities
    refer to each other and to earlier entities only. The writer shares a
    COLOUR_RGB between blocks or not depending on the order it met them, so
    equal colours are first merged into one entity. The graph's roots are
    sorted by their expanded text (references into the
    section replaced by the referred entity's text, so no number matters) and
    numbered depth first from the section's first number, children in the
    order they are referenced. A file without colours is returned unchanged.

    Raises:
        StepLayoutError: the colour section is laid out differently (nothing is guessed).
    """
    first = step.find(_MDGPR)
    if first < 0:
        return step
    start = step.rfind(b"\n#", 0, first) + 1
    end = step.find(b"ENDSEC;", start)
    records = _records(step[start:end])
    if not records:
        raise StepLayoutError("the colour section does not split into records")
    body: dict[int, bytes] = {}
    for r in records:
        m = re.match(rb"#(\d+)\s*=\s*", r)
        if m is None:
            raise StepLayoutError(f"a colour-section record without an id: {r[:60]!r}")
        body[int(m.group(1))] = _unwrap(r[m.end():])
    lo, hi = min(body), max(body)
    if list(body) != list(range(lo, hi + 1)) or not body[lo].startswith(_MDGPR):
        raise StepLayoutError(f"the colour section's ids #{lo}..#{hi} are not consecutive from its first entity")

    # equal colours -> one entity (the first), references redirected
    alias: dict[int, int] = {}
    seen: dict[bytes, int] = {}
    for n, b in body.items():
        if b.startswith((b"COLOUR_RGB(", b"DRAUGHTING_PRE_DEFINED_COLOUR(")):
            alias[n] = seen.setdefault(b, n)
    refs = {n: [alias.get(int(x), int(x)) for x in _REF.findall(b) if lo <= int(x) <= hi]
            for n, b in body.items() if alias.get(n, n) == n}
    referrers: dict[int, int] = {n: 0 for n in refs}
    for children in refs.values():
        for c in children:
            referrers[c] += 1

    expanded: dict[int, bytes] = {}

    def text(n: int) -> bytes:
        if n not in expanded:
            expanded[n] = _REF.sub(lambda m: b"(" + text(alias.get(int(m.group(1)), int(m.group(1)))) + b")"
                                   if lo <= int(m.group(1)) <= hi else m.group(0), body[n])
        return expanded[n]

    order: dict[int, int] = {}

    def visit(n: int) -> None:
        if n in order:
            return
        order[n] = lo + len(order)
        for c in refs[n]:
            visit(c)

    try:
        for root in sorted((n for n, k in referrers.items() if k == 0), key=text):
            visit(root)
    except RecursionError as exc:  # a reference cycle: not a colour section
        raise StepLayoutError("the colour section's references form a cycle") from exc
    if len(order) != len(refs):
        raise StepLayoutError(f"{len(refs) - len(order)} colour-section entities are not reachable from a root")

    def renumber(m: re.Match) -> bytes:
        n = int(m.group(1))
        return b"#%d" % order[alias.get(n, n)] if lo <= n <= hi else m.group(0)

    out = [_wrap(b"#%d = " % new + _REF.sub(renumber, body[old]))
           for old, new in sorted(order.items(), key=lambda kv: kv[1])]
    return step[:start] + b"\n".join(out) + b"\n" + step[end:]


def export_part_step(part: DrivePart, folder: Path | OutputLayout, options: StepOptions = StepOptions()) -> Path:
    path = OutputLayout.of(folder).step(part.name)
    write_step(part.labelled(), path, options)
    return path


def _write_steps(jobs: list[tuple[Shape, Path]], options: StepOptions) -> None:
    for shape, path in jobs:
        tmp = path.with_name(path.name + ".part")
        write_step(shape, tmp, options)
        os.replace(tmp, path)


def _fork(jobs: list[tuple[Shape, Path]], options: StepOptions) -> int | None:
    """Run ``jobs`` in a forked child (its pid), or None where fork is not available."""
    if not hasattr(os, "fork"):
        return None
    pid = os.fork()
    if pid == 0:  # child: write, then leave without running any of the parent's exit handlers
        code = 1
        try:
            _write_steps(jobs, options)
            code = 0
        except BaseException:
            traceback.print_exc()
            sys.stderr.flush()
        finally:
            os._exit(code)
    return pid


def _join(pid: int, timeout: float) -> bool:
    """Wait for a child; True if it exited cleanly (a hung child is killed after ``timeout`` s)."""
    t_end = time.monotonic() + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status) == 0
        if time.monotonic() > t_end:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            return False
        time.sleep(0.01)


def export_drive(parts: list[DrivePart], folder: Path | OutputLayout, linear: float, angular_rad: float,
                 parallel: bool = True, timeout: float = 600.0,
                 step_options: StepOptions = StepOptions()) -> dict[str, int]:
    """Every part's STEP, the assembly STEP and every part's STL under ``folder``; returns STL triangles per part.

    OCC's STEP writer holds the GIL and is the slowest export (the assembly
    writes every B-rep again), so with ``parallel`` the STEP files are written
    by two forked children (no re-import, no serialisation: they inherit the
    solids) while this process meshes the STLs: about half the wall time on
    two cores. The children use no OCC thread pool; a child that fails or
    hangs is reported and its files are written here instead. The files are
    the same bytes either way (each STEP is written whole to ``*.part`` and
    renamed).
    """
    layout = OutputLayout.of(folder)
    layout.step_dir.mkdir(parents=True, exist_ok=True)
    # two balanced groups: the assembly (all four B-reps) | the four part files
    groups = [[(assembly(list(parts)), layout.assembly_step)], [(p.labelled(), layout.step(p.name)) for p in parts]]
    pids = [_fork(g, step_options) if parallel else None for g in groups]
    tris = {p.name: write_stl(p.shape, layout.stl(p.name), linear, angular_rad) for p in parts}
    for pid, group in zip(pids, groups, strict=True):
        if pid is None or not _join(pid, timeout):
            if pid is not None:
                names = [p.name for _, p in group]
                warnings.warn(f"STEP writer child {pid} failed; writing {names} here", stacklevel=2)
            _write_steps(group, step_options)
    return tris


def _compound(faces: list) -> TopoDS_Compound:
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for f in faces:
        builder.Add(comp, f)
    return comp


def mesh(shape: Shape, linear: float, angular_rad: float) -> None:
    """(Re)triangulate ``shape`` with absolute deflections (an older, finer mesh would be kept otherwise).

    Two passes over the same shape: the curved faces with OCC's default
    Delaunay (Watson), then the planar faces with Delabella. Watson took
    1.3 s of 1.6 s for a 202-tooth ring on its two toothed planar faces
    (thousands of boundary nodes), Delabella takes 0.1 s for them, but leaves
    some narrow curved faces untriangulated. The second pass re-uses the
    edge discretisation of the first (shared edges), so the mesh stays
    watertight; the mesh checks (watertight, winding, volume, section) run on
    every build. Spherical faces (the wave generator's balls, each a whole
    sphere: one face, its own solid) are not given to BRepMesh: each gets the
    one geodesic grid of its radius (:func:`_sphere_triangulation`), checked
    in closed form on the written STL (:mod:`gearcad.checks.ball_files`).
    """
    BRepTools.Clean_s(shape.wrapped)
    planar: list[TopoDS_Face] = []
    curved: list[TopoDS_Face] = []
    spheres: list[TopoDS_Face] = []
    for f in sub_shapes(shape.wrapped, TopAbs_FACE):
        kind = BRepAdaptor_Surface(f).GetType()
        (spheres if kind == GeomAbs_Sphere else planar if kind == GeomAbs_Plane else curved).append(f)
    watson = IMeshTools_MeshAlgoType.IMeshTools_MeshAlgoType_Watson
    for group, algo in ((curved, watson), (planar, IMeshTools_MeshAlgoType.IMeshTools_MeshAlgoType_Delabella)):
        if not group:
            continue
        params = IMeshTools_Parameters()
        params.MeshAlgo = algo
        params.Deflection = linear
        params.Angle = angular_rad
        params.Relative = False
        params.InParallel = False  # the other core is busy writing STEP meanwhile (export_drive)
        if not BRepMesh_IncrementalMesh(_compound(group), params).IsDone():
            raise GeometryError("meshing failed")
    builder = BRep_Builder()
    for f in spheres:
        builder.UpdateFace(f, _sphere_triangulation(BRepAdaptor_Surface(f).Sphere(), linear))
    for f in planar + curved + spheres:
        if BRep_Tool.Triangulation_s(f, TopLoc_Location()) is None:
            raise GeometryError("meshing left a face without triangles")


def _sphere_triangulation(sphere, linear: float) -> Poly_Triangulation:
    """A whole sphere's triangulation: :func:`~gearcad.cad.tessellate.sphere_grid` at the sphere's centre, wound
    along the surface's normal (outwards for a direct frame; the STL writer turns a reversed face's triangles)."""
    unit, tris = sphere_grid(sphere.Radius(), linear)
    c = sphere.Location()
    pts = unit + np.array([c.X(), c.Y(), c.Z()])
    order = (0, 1, 2) if sphere.Position().Direct() else (0, 2, 1)
    tri = Poly_Triangulation(len(pts), len(tris), False)
    for i, (x, y, z) in enumerate(pts.tolist(), start=1):
        tri.SetNode(i, gp_Pnt(x, y, z))
    for i, t in enumerate((tris[:, order] + 1).tolist(), start=1):
        tri.SetTriangle(i, Poly_Triangle(*t))
    tri.Deflection(linear)
    return tri


_STL_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def degenerate_triangles(corners: np.ndarray) -> np.ndarray:
    """Mask of the triangles (m, 3, 3) with two equal corners: OCC's mesh of a sphere has one at each pole (its
    two seam nodes there), which bounds nothing and splits the merged mesh at the pole."""
    c = np.asarray(corners)
    return (np.all(c[:, 0] == c[:, 1], axis=1) | np.all(c[:, 1] == c[:, 2], axis=1)
            | np.all(c[:, 0] == c[:, 2], axis=1))


def write_stl(shape: Shape, path: Path, linear: float, angular_rad: float) -> int:
    """Binary STL of ``shape`` without degenerate triangles (:func:`degenerate_triangles`); returns the number of
    triangles."""
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh(shape, linear, angular_rad)
    writer = StlAPI_Writer()
    writer.ASCIIMode = False
    if not writer.Write(shape.wrapped, str(path)):
        raise GeometryError(f"STL export failed: {path}")
    data = path.read_bytes()
    records = np.frombuffer(data, dtype=_STL_RECORD, offset=84)
    bad = degenerate_triangles(records["corners"])
    if bad.any():
        keep = records[~bad]
        path.write_bytes(data[:80] + np.uint32(len(keep)).tobytes() + keep.tobytes())
        return len(keep)
    return len(records)


def write_3mf(path: Path, vertices: np.ndarray, triangles: np.ndarray, name: str) -> None:
    """A 3MF file (mm) of one mesh object, with UUIDs derived from ``name`` (reproducible)."""
    import lib3mf  # heavy optional writer (its shared library), loaded only when a 3MF file is written

    path.parent.mkdir(parents=True, exist_ok=True)
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    model.SetUnit(lib3mf.ModelUnit.MilliMeter)
    obj = model.AddMeshObject()
    obj.SetName(name)
    # the arrays handed to lib3mf's C call as they are (its Position/Triangle structs are packed float32 x 3 and
    # uint32 x 3): MeshObject.SetGeometry would build a Python object per vertex and triangle first (10x slower)
    v = np.ascontiguousarray(vertices, dtype=np.float32)
    t = np.ascontiguousarray(triangles, dtype=np.uint32)
    wrapper.checkError(obj, wrapper.lib.lib3mf_meshobject_setgeometry(
        obj._handle, ctypes.c_uint64(len(v)), (lib3mf.Position * len(v)).from_buffer(v),
        ctypes.c_uint64(len(t)), (lib3mf.Triangle * len(t)).from_buffer(t)))
    obj.SetUUID(str(uuid.uuid5(_UUID_NS, "object:" + name)))
    item = model.AddBuildItem(obj, wrapper.GetIdentityTransform())
    item.SetUUID(str(uuid.uuid5(_UUID_NS, "item:" + name)))
    model.SetBuildUUID(str(uuid.uuid5(_UUID_NS, "build:" + name)))
    model.QueryWriter("3mf").WriteToFile(str(path))


def _dxf_entity(msp, c: Curve2D, layer: str) -> str:
    """Add ``c`` to the modelspace; returns the DXF entity type written."""
    if isinstance(c, Line2D):
        msp.add_line(tuple(map(float, c.p0)), tuple(map(float, c.p1)), dxfattribs={"layer": layer})
        return "LINE"
    if isinstance(c, Arc2D):
        if c.is_full_circle:
            msp.add_circle(tuple(map(float, c.center)), float(c.radius), dxfattribs={"layer": layer})
            return "CIRCLE"
        lo, hi = sorted((c.a0, c.a1))
        msp.add_arc(tuple(map(float, c.center)), float(c.radius), float(np.degrees(lo)), float(np.degrees(hi)),
                    dxfattribs={"layer": layer})
        return "ARC"
    msp.add_open_spline([(float(x), float(y), 0.0) for x, y in c.poles], degree=int(c.degree),
                        knots=[float(k) for k in c.knots], dxfattribs={"layer": layer})
    return "SPLINE"


def write_dxf(part: DrivePart, path: Path) -> dict[str, int]:
    """DXF of the part's section loops (layer OUTLINE, or the part's ``layers`` of the loop); entity counts."""
    import ezdxf  # heavy optional writer, loaded only when a DXF file is written

    path.parent.mkdir(parents=True, exist_ok=True)
    # ezdxf stamps creation/write times and random GUIDs unless told to write fixed metadata
    previous = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        return _write_dxf(part, path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = previous


def _write_dxf(part: DrivePart, path: Path) -> dict[str, int]:
    import ezdxf  # (see write_dxf)

    doc = ezdxf.new("R2000", setup=False)
    doc.units = ezdxf.units.MM
    doc.header["$MEASUREMENT"] = 1
    msp = doc.modelspace()
    counts: dict[str, int] = {}
    for name, loop in part.loops.items():
        for c in loop:
            key = _dxf_entity(msp, c, part.layers.get(name, "OUTLINE"))
            counts[key] = counts.get(key, 0) + 1
    doc.saveas(str(path))
    return counts
