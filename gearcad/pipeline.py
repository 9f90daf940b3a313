"""The stages of a gearcad job, run in order on one typed build context.

``profiles`` and ``build`` are explicit lists of :class:`Stage` objects in
dependency order (:data:`PROFILE_STAGES`, :data:`BUILD_STAGES`). A stage reads
what earlier stages left in the :class:`BuildContext` and adds its own typed results; progress and timings are
handled once, by :func:`run_stages`. Adding a stage is a class here (or in its
own module) and one line in the list.

The report dictionary is built only at the edge (:func:`build_report`), from the
context, in the documented key order whatever order the stages ran in. Stage
timings go to a separate ``timings`` section of report.json so the rest of the
report is reproducible byte for byte.

The CAD stack (OCC through build123d, trimesh, ezdxf, pygltflib) is imported inside the build's stages
(marked ``OCC: build only``), so that ``gearcad profiles`` loads none of it.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from gearcad import __version__
from gearcad.checks import require
from gearcad.checks.folder import (
    FolderVolumes,
    design_outlines,
    design_solids,
    dxf_loops,
    read_checked,
    vertices_on_outline,
)
from gearcad.checks.verdicts import require_profile_self_checks, sketch_within, verdicts
from gearcad.config import design_from_dict
from gearcad.design import DriveDesign
from gearcad.forked import Forked
from gearcad.geometry.chain import ProfileSet, compute_profiles
from gearcad.geometry.kinematics import design_deformation_model
from gearcad.geometry.roots import RootCurvature, check_root_curvature, root_curvatures
from gearcad.output import OutputLayout, staged_output, write_json
from gearcad.printing.checks import PrinterReport
from gearcad.printing.stages import BomStage, CouponsStage, PrinterChecksStage, bom_report, printing_report
from gearcad.report.glb import decimated, drive_models, write_glb
from gearcad.report.html import write_html
from gearcad.report.meshing_section import meshing_analysis
from gearcad.report.plots import plot_fit_error, plot_profiles, plot_root_curvature
from gearcad.report.profiles import profile_report, write_profile_csvs
from gearcad.report.rating_section import rating_analysis, rating_findings

if TYPE_CHECKING:  # pragma: no cover - the CAD stack is imported by the CAD stages only (gearcad profiles is 2D)
    from gearcad.cad import DriveParts
    from gearcad.checks.step import Reimport

__all__ = ["BUILD_STAGES", "PROFILE_STAGES", "Beside", "BuildContext", "Join", "PartChecks", "Stage", "StageEvent",
           "StepExpectation", "build_report", "run_build", "run_profiles", "run_stages", "verify_folder"]


@dataclass(frozen=True)
class StageEvent:
    """Progress of a run: stage ``index`` (1-based) of ``total`` starts (``seconds`` None) or ends."""

    index: int
    total: int
    name: str
    elapsed: float
    seconds: float | None = None


Progress = Callable[[StageEvent], None]


class Stage(Protocol):
    """One step of a job: a name (its progress line and ``timings`` key) and ``run`` on the context."""

    name: str

    def run(self, ctx: BuildContext) -> None: ...


@dataclass(frozen=True)
class StepExpectation:
    """What a written STEP file must hold when it is read back."""

    key: str  # name in messages and in ``step_volumes``
    path: Path
    volume_mm3: float
    solids: int
    label: str
    children: list[str] | None = None
    volume_tolerance_mm3: float | None = None  # default STEP_REL_VOLUME of the volume (a B-rep's own)


@dataclass
class PartChecks:
    """The verification results of one part (plain report figures), filled by the build's stages."""

    stl_triangles: int = 0
    brep: dict[str, Any] = field(default_factory=dict)
    step_bytes: int = 0
    sketch_deviation_mm: float = 0.0
    sketch_tolerance_mm: float = 0.0
    sketch_edges_per_pitch: dict[str, int] | None = None
    sketch_poles_per_pitch: int | None = None
    solid_meshes: list[dict[str, Any]] | None = None
    stl_watertight: bool | None = None
    stl: dict[str, Any] = field(default_factory=dict)
    threemf: dict[str, Any] = field(default_factory=dict)
    section: dict[str, Any] | None = None
    dxf: dict[str, Any] = field(default_factory=dict)
    step_reimport_volume_mm3: float | None = None

    @property
    def volume_mm3(self) -> float:
        return float(self.brep["volume_mm3"])


@dataclass
class BuildContext:
    """Everything a job knows: its inputs, where it writes, and each stage's results."""

    design: DriveDesign
    meta: dict[str, str]
    layout: OutputLayout
    progress: Progress = lambda event: None
    timings: dict[str, float | list[float]] = field(default_factory=dict)
    cpu: dict[str, float] = field(default_factory=dict)  # CPU seconds of each stage (and of each forked child)
    # [name, start s, end s, process] of every stage and forked child, from ``origin`` (report.json timings.timeline)
    timeline: list[list[Any]] = field(default_factory=list)
    origin: float = field(default_factory=time.perf_counter)
    where: str = "main"  # the process the stages run in: "main" or the key of a Beside child
    profiles: ProfileSet | None = None
    roots: dict[str, RootCurvature] | None = None
    meshing: dict[str, Any] | None = None
    rating: dict[str, Any] | None = None
    parts: DriveParts | None = None
    meshes: dict[str, Any] = field(default_factory=dict)  # trimesh.Trimesh of each part's STL, as read back
    dxf_counts: dict[str, dict[str, int]] = field(default_factory=dict)
    part_checks: dict[str, PartChecks] = field(default_factory=dict)
    interference_3d: dict[str, Any] | None = None
    deformed: dict[str, Any] | None = None
    rim_meshes: dict[float, tuple[Any, Any]] = field(default_factory=dict)  # the 3D check's deformed rims by angle
    glb_models: dict[str, list[Any]] = field(default_factory=dict)  # GLB file stem -> its MeshParts
    glb_view: dict[str, tuple[list[Any], float]] = field(default_factory=dict)  # the 3D view's models, grid cells
    glb: dict[str, Any] | None = None
    step_expected: list[StepExpectation] = field(default_factory=list)
    step_volumes: dict[str, float] = field(default_factory=dict)  # re-imported STEP volumes by expectation key
    mesh_expected: dict[str, MeshExpectation] = field(default_factory=dict)
    reimport: Reimport | None = None  # STEP re-import workers running beside the stages
    background: dict[str, Forked] = field(default_factory=dict)  # forked checks running beside the stages
    report: dict[str, Any] = field(default_factory=dict)
    printer: PrinterReport | None = None  # printer checks of a printed design
    coupons: dict[str, Any] | None = None  # the clearance coupons written (report section)
    bom: list[Any] | None = None  # the bill of materials' rows (gearcad.printing.bom.BomRow)

    def require_profiles(self) -> ProfileSet:
        assert self.profiles is not None, "the profile chain stage runs first"
        return self.profiles

    def require_parts(self) -> DriveParts:
        assert self.parts is not None, "the solids stage runs first"
        return self.parts

    def design_warnings(self) -> list[str]:
        """Interference (with the amounts) or missing contact found by the 2D meshing analysis or the 3D check, and
        safety factors below their targets in the rating."""
        out = []
        mesh = self.meshing
        if mesh and mesh.get("interference"):
            w = mesh.get("worst_interference") or {}
            out.append(f"2D meshing: interference {mesh['max_interference_mm2']:.3e} mm^2 (backlash "
                       f"{w.get('backlash_mm', float('nan')) * 1000:.2f} um) in the {w.get('section', '?')} section, "
                       f"{w.get('from_major_axis_deg', float('nan')):.1f} deg from the major axis")
        if mesh and mesh.get("teeth_in_contact") == 0:
            out.append("2D meshing: at some wave-generator angle no tooth is in contact within "
                       f"{self.design.meshing.contact_tolerance * self.design.module:.4f} mm"
                       + no_contact_reason(self.design, mesh))
        if self.interference_3d:
            from gearcad.checks.interference_3d import interference_findings  # OCC: build only

            out += [f"3D: {f}" for f in interference_findings(self.interference_3d)]
        if self.printer is not None:
            out += self.printer.findings
        return out + rating_findings(self.rating)


def no_contact_reason(design: DriveDesign, mesh: dict[str, Any]) -> str:
    """Why the 2D meshing finds an angle without contact: each section's closest approach and where, the flank
    allowance, and the roller count of a roller wave generator (whose shape sets that allowance)."""
    where = [f"{s['name']} {s['min_backlash_mm'] * 1000:.2f} um at {s['min_backlash_at']['from_major_axis_deg']:.1f} "
             "deg from the major axis" for s in mesh.get("sections", []) if s.get("min_backlash_at")]
    fa = mesh.get("flank_allowance", {})
    parts = [f"smallest backlash per section: {', '.join(where)}"] if where else []
    parts.append(f"rigid.flank_allowance {fa.get('value_m', float('nan')):.4f} m ({fa.get('mode', '?')})")
    if design.wave_generator.type == "rollers":
        parts.append(f"the shape of wave_generator.rollers = {design.wave_generator.rollers} rollers needs that "
                     "allowance to stay clear of interference")
    return " (" + "; ".join(parts) + ")"


@dataclass(frozen=True)
class MeshExpectation:
    """What a part's STL and 3MF files must hold (from its B-rep, or from the design in ``gearcad check``)."""

    volume_mm3: float
    solids: int
    reference: str = "the B-rep"  # where ``volume_mm3`` comes from, for messages


@dataclass
class Beside:
    """Stages run in a forked child beside the stages after this one; :class:`Join` takes their results back.

    The child inherits the context (nothing is serialised on the way in); it hands back the context
    ``fields`` the stages set and their timings. For stages that write files and set plain report data,
    not for those whose objects later stages use.
    """

    key: str
    stages: tuple[Stage, ...]
    fields: tuple[str, ...]
    name: str = field(init=False)

    def __post_init__(self) -> None:
        self.name = f"{self.key}: start"

    def run(self, ctx: BuildContext) -> None:
        ctx.background[self.key] = Forked.start(partial(self._child, ctx))

    def _child(self, ctx: BuildContext) -> dict[str, Any]:
        ctx.progress = _silent
        ctx.timings, ctx.cpu, ctx.timeline, ctx.where = {}, {}, [], self.key
        run_stages(ctx, self.stages)
        return {"fields": {f: getattr(ctx, f) for f in self.fields}, "timings": ctx.timings, "cpu": ctx.cpu,
                "timeline": ctx.timeline}


@dataclass
class Join:
    """Waits for the child of :class:`Beside` ``key`` (or runs its stages here) and takes its results."""

    beside: Beside
    name: str = field(init=False)

    def __post_init__(self) -> None:
        self.name = self.beside.key

    def run(self, ctx: BuildContext) -> None:
        job = ctx.background.pop(self.beside.key, None)
        if job is None:
            run_stages(ctx, self.beside.stages)
            return
        out = job.result()
        for f, value in out["fields"].items():
            setattr(ctx, f, value)
        ctx.timings.update(out["timings"])
        ctx.cpu.update(out["cpu"])
        ctx.timeline += out["timeline"]
        _record_child(ctx, self.beside.key, job)


def _record_child(ctx: BuildContext, key: str, job: Forked) -> None:
    """A forked child's wall and CPU seconds in ``timings`` and its span in the timeline."""
    ctx.timings[f"{key}: in the child"] = round(job.seconds, 4)
    ctx.cpu[f"{key}: in the child"] = round(job.cpu_seconds, 4)
    ctx.timeline.append([f"{key}: in the child", round(job.started - ctx.origin, 3),
                         round(job.started + job.seconds - ctx.origin, 3), key])


def _silent(event: StageEvent) -> None:
    """No progress from a child: the parent's display owns the terminal."""


def run_stages(ctx: BuildContext, stages: Sequence[Stage]) -> None:
    """Run ``stages`` in order, reporting progress and recording each stage's wall time in ``ctx.timings``."""
    t_start = time.perf_counter()
    for k, stage in enumerate(stages, 1):
        ctx.progress(StageEvent(k, len(stages), stage.name, time.perf_counter() - t_start))
        t0, c0 = time.perf_counter(), time.process_time()
        stage.run(ctx)
        t1 = time.perf_counter()
        ctx.timings[stage.name] = round(t1 - t0, 4)
        ctx.cpu[stage.name] = round(time.process_time() - c0, 4)
        ctx.timeline.append([stage.name, round(t0 - ctx.origin, 3), round(t1 - ctx.origin, 3), ctx.where])
        ctx.progress(StageEvent(k, len(stages), stage.name, t1 - t_start, t1 - t0))


# ---------------------------------------------------------------------------------------------------------- profiles

class ProfileChain:
    name = "profile chain"

    def run(self, ctx: BuildContext) -> None:
        ctx.profiles = compute_profiles(ctx.design)
        require_profile_self_checks(ctx.profiles)


class RootCurvatureCheck:
    """Each part's smallest root curvature radius, against the printable/cuttable minimum."""

    name = "root curvature"

    def run(self, ctx: BuildContext) -> None:
        ps = ctx.require_profiles()
        ctx.roots = root_curvatures(ps)
        check_root_curvature(ps, ctx.roots)


class ProfileFiles:
    name = "profile files"

    def run(self, ctx: BuildContext) -> None:
        write_profile_csvs(ctx.require_profiles(), ctx.layout.profiles_dir)


PROFILE_PLOTS = ("profiles", "fit_error", "root_curvature")


@dataclass
class Plots:
    """The profile chain's plots, or some of them (``figures``; the root curvature once its check has run)."""

    figures: tuple[str, ...] = PROFILE_PLOTS
    name: str = "plots"

    def run(self, ctx: BuildContext) -> None:
        ps = ctx.require_profiles()
        if "profiles" in self.figures:
            plot_profiles(ps, ctx.layout.plots_dir)
        if "fit_error" in self.figures:
            plot_fit_error(ps, ctx.layout.plots_dir)
        if "root_curvature" in self.figures and ctx.roots is not None:
            plot_root_curvature(ps, ctx.roots, ctx.layout.plots_dir)


# ------------------------------------------------------------------------------------------------------------- build

class MeshingAnalysis:
    name = "meshing analysis"

    def run(self, ctx: BuildContext) -> None:
        ctx.meshing = meshing_analysis(ctx.require_profiles(), ctx.layout.plots_dir)


class Rating:
    name = "rating"

    def run(self, ctx: BuildContext) -> None:
        ctx.rating, _ = rating_analysis(ctx.require_profiles(), ctx.layout.plots_dir)


class Solids:
    name = "solids"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.cad import build_drive  # OCC: build only

        ctx.parts = build_drive(ctx.require_profiles())
        ctx.part_checks = {p.name: PartChecks() for p in ctx.parts}


def _stl_tolerances(design: DriveDesign) -> tuple[float, float]:
    ex = design.export
    return ex.stl_linear_tolerance, math.radians(ex.stl_angular_tolerance)


class ExportStepStl:
    name = "export step + stl"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.cad.export import StepOptions, export_drive  # OCC: build only

        parts = ctx.require_parts()
        # STEP files in two forked writers while this process meshes the STLs (same bytes either way)
        tris = export_drive(list(parts), ctx.layout, *_stl_tolerances(ctx.design),
                            step_options=StepOptions.of(ctx.design.export))
        for part in parts:
            ctx.part_checks[part.name].stl_triangles = tris[part.name]


class Export3mfDxf:
    name = "export 3mf+dxf"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.cad.export import write_3mf, write_dxf  # OCC: build only
        from gearcad.checks.mesh import load_mesh

        for part in ctx.require_parts():
            m = ctx.meshes[part.name] = load_mesh(ctx.layout.stl(part.name))
            write_3mf(ctx.layout.threemf(part.name), m.vertices, m.faces, part.name)
            ctx.dxf_counts[part.name] = write_dxf(part, ctx.layout.dxf(part.name))


class CheckBrep:
    """B-rep validity, solid count and volume; the sketch within its tolerance. Sets the file expectations."""

    name = "check brep"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.checks.brep import check_brep  # OCC: build only

        tol = ctx.design.export.sketch_tolerance * ctx.design.module
        parts = ctx.require_parts()
        for part in parts:
            r = ctx.part_checks[part.name]
            r.brep = check_brep(part)
            r.step_bytes = ctx.layout.step(part.name).stat().st_size
            r.sketch_deviation_mm = part.sketch_deviation
            r.sketch_tolerance_mm = tol
            require(sketch_within(part.sketch_deviation, tol),
                    f"{part.name}: sketch deviation {part.sketch_deviation:.2e} mm exceeds the tolerance")
            if part.sketch is not None:
                r.sketch_edges_per_pitch = part.sketch.counts()
                r.sketch_poles_per_pitch = part.sketch.poles
            ctx.mesh_expected[part.name] = MeshExpectation(r.volume_mm3, part.expected_solids)
            ctx.step_expected.append(StepExpectation(part.name, ctx.layout.step(part.name), r.volume_mm3,
                                                     part.expected_solids, label=part.name))
        ctx.step_expected.append(StepExpectation(
            "assembly", ctx.layout.assembly_step, sum(ctx.part_checks[p.name].volume_mm3 for p in parts),
            sum(p.expected_solids for p in parts), label="harmonic_drive", children=[p.name for p in parts]))


def _solid_volume(shape: Any, index: int) -> float:
    from gearcad.cad.solids import volume  # OCC: build only

    return volume(shape.solids()[index])


class CheckMeshes:
    """Every part's STL and 3MF read back: watertight, winding, volume, the same mesh in both; the section.

    The section is measured against the sketched profile and each touching
    solid's own mesh is checked.
    """

    name = "check mesh"

    def run(self, ctx: BuildContext) -> None:
        import trimesh  # trimesh and OCC: the build's checks only (`gearcad profiles` loads neither)

        from gearcad.checks.ball_files import check_ball_meshes
        from gearcad.checks.mesh import (
            check_mesh,
            load_mesh,
            read_3mf,
            same_vertices,
            section_check,
            solid_meshes,
        )

        lin = ctx.design.export.stl_linear_tolerance
        for name, exp in ctx.mesh_expected.items():
            r = ctx.part_checks.setdefault(name, PartChecks())
            stl, mf = ctx.layout.stl(name), ctx.layout.threemf(name)
            stl_name, mf_name = ctx.layout.relative(stl), ctx.layout.relative(mf)
            mesh = ctx.meshes.get(name)
            if mesh is None:
                mesh = ctx.meshes[name] = read_checked(stl, "STL file", partial(load_mesh, stl))
            multi = exp.solids > 1
            part = ctx.parts[name] if ctx.parts is not None else None
            if part is not None and multi:  # touching solids share STL vertices: check each solid's own mesh
                sub = solid_meshes(part.shape, spheres=False)  # the balls: closed form on the STL, below
                require(len(sub) == exp.solids, f"{name}: {len(sub)} meshed solids")
                r.solid_meshes = [check_mesh(f"{name}[{i}]", m, _solid_volume(part.shape, i))
                                  for i, m in enumerate(sub) if m is not None]
            mc = check_mesh(stl_name, mesh, exp.volume_mm3, per_solid=multi, reference=exp.reference)
            if part is not None and "ball_bearing" in part.info:
                mc["balls"] = check_ball_meshes(stl, part, lin)
            watertight = mc.pop("watertight")
            r.stl_watertight = (watertight if watertight is not None or r.solid_meshes is None
                                else all(m["watertight"] for m in r.solid_meshes))
            r.stl = mc
            got, v3, t3 = read_checked(mf, "3MF file", partial(read_3mf, mf))
            require(got == name and len(t3) == len(mesh.faces),
                    f"{mf_name}: the 3MF file holds {got!r} with {len(t3)} triangles, not {name}'s mesh of the STL "
                    f"({len(mesh.faces)} triangles)")
            r.threemf = check_mesh(mf_name, trimesh.Trimesh(v3, t3, process=True), exp.volume_mm3,
                                   per_solid=multi, reference=exp.reference)
            same_vertices(mf_name, v3, mesh.vertices, stl_name)
            if part is not None and part.sketch is not None:
                r.section = section_check(part, mesh, part.sketch.tolerance + lin + 1e-6)


class CheckDxf:
    name = "check dxf"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.checks.ball_files import check_ball_plane
        from gearcad.checks.dxf import check_dxf, outline_length  # ezdxf: only where a DXF file is checked

        for part in ctx.require_parts():
            dxf = ctx.part_checks[part.name].dxf = check_dxf(ctx.layout.dxf(part.name), ctx.dxf_counts[part.name],
                                                             outline_length(part))
            if "ball_bearing" in part.info:  # the ball plane: balls where the B-rep's are, touching both grooves
                dxf["ball_plane"] = check_ball_plane(ctx.layout.dxf(part.name), part)


def _interference(ctx: BuildContext) -> dict[str, Any]:
    from gearcad.checks.interference_3d import interference_3d  # OCC: build only

    rim_meshes: dict[float, tuple[Any, Any]] = {}
    result = interference_3d(ctx.design, ctx.require_parts(), ps=ctx.require_profiles(), rim_meshes=rim_meshes)
    return result | {"rim_meshes": rim_meshes}


class StartInterference3D:
    """The 3D interference check, started in a forked child (it needs only the solids) beside the exports."""

    name = "interference 3d: start"

    def run(self, ctx: BuildContext) -> None:
        ctx.background["interference 3d"] = Forked.start(lambda: _interference(ctx))


class Interference3D:
    """The 3D interference check's result (waits for :class:`StartInterference3D`'s child, or runs it here)."""

    name = "interference 3d"

    def run(self, ctx: BuildContext) -> None:
        job = ctx.background.pop("interference 3d", None)
        # a design verdict, not a broken file: reported (and flagged by the CLI), the build completes
        result = job.result() if job is not None else _interference(ctx)
        # the deformed assembly's GLB reuses the check's rim mesh (carried back from the forked child)
        ctx.rim_meshes = result.pop("rim_meshes")
        # wall times belong in ``timings``: the rest of report.json is the same bytes on every run
        if job is not None:
            _record_child(ctx, "interference 3d", job)
        ctx.timings["interference 3d: meshes"] = round(result["mesh"].pop("build_seconds"), 4)
        ctx.timings["interference 3d: per angle"] = [round(s, 4) for s in result.pop("seconds")]
        ctx.interference_3d = result


@dataclass
class DeformedExport:
    """What the deformed export's child hands back: the report section and its two STEP files read back."""

    report: dict[str, Any]  # ctx.deformed
    reread: dict[str, dict[str, Any]]  # step_summary of each file by path (gearcad.checks.step)
    spans: list[list[Any]]  # the re-import workers' [name, start s, end s] (perf_counter)


def _export_deformed(ctx: BuildContext) -> DeformedExport:
    """The deformed rim and assembly written, each read back at once by a re-import worker forked from this process
    (the deformed export's child) as soon as it is written: they need not wait for the main process to reach
    :class:`ExportDeformed`, and the rim's read runs beside the assembly's writing."""
    from gearcad.cad.deformed import write_deformed  # OCC: build only
    from gearcad.checks.step import Reimport, start_reimport

    layout, job = ctx.layout, Reimport([])

    def reread(path: Path) -> None:
        assembly = path == layout.deformed_assembly_step  # read by its structure, against its parts' files
        workers = min(1, ctx.design.export.check_workers)  # 0: read here, at once
        job.extend(start_reimport([] if assembly else [path], workers, [path] if assembly else []))

    try:
        report = write_deformed(ctx.require_profiles(), ctx.require_parts(), layout, omega=DEFORMED_OMEGA,
                                written=reread)
        report["files"] = {k: layout.relative(v) for k, v in report["files"].items()}
        return DeformedExport(report, job.results(), job.spans)
    finally:
        job.cancel()  # workers are left only when the export or a read failed


class StartExportDeformed:
    """The deformed rim and the deformed assembly, built and written by a forked child beside the exports."""

    name = "export deformed: start"

    def run(self, ctx: BuildContext) -> None:
        ctx.background["export deformed"] = Forked.start(lambda: _export_deformed(ctx))


class ExportDeformed:
    """The deformed export's result (waits for :class:`StartExportDeformed`'s child, or runs it here) with its two
    STEP files as read back by the child's re-import workers (their checks follow in :class:`CheckStep`). Needs
    the B-rep volumes of :class:`CheckBrep`."""

    name = "export deformed"

    def run(self, ctx: BuildContext) -> None:
        job = ctx.background.pop("export deformed", None)
        out: DeformedExport = job.result() if job is not None else _export_deformed(ctx)
        ctx.deformed = deformed = out.report
        if job is not None:
            _record_child(ctx, "export deformed", job)
        ctx.timeline += [[name, round(t0 - ctx.origin, 3), round(t1 - ctx.origin, 3), "export deformed"]
                         for name, t0, t1 in out.spans]
        parts, layout = ctx.require_parts(), ctx.layout
        rigid, wg, rim_volume = parts.rigid_spline, parts.wave_generator, deformed["volume_mm3"]
        ctx.step_expected += [
            StepExpectation("flexspline_deformed", layout.deformed_step, rim_volume, 1, label="flexspline_deformed"),
            StepExpectation("assembly_deformed", layout.deformed_assembly_step,
                            rim_volume + ctx.part_checks[rigid.name].volume_mm3 + ctx.part_checks[wg.name].volume_mm3,
                            1 + rigid.expected_solids + wg.expected_solids, label="harmonic_drive_deformed",
                            children=["flexspline_deformed", "rigid_spline", "wave_generator"]),
        ]
        if ctx.reimport is not None:  # else CheckStep reads every file (these again)
            ctx.reimport.done.update(out.reread)


class StartStepReimport:
    """The part and assembly STEP files handed to re-import workers, which run beside the next stages (the deformed
    ones follow in :class:`ExportDeformed`)."""

    name = "check step: start re-import"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.checks.step import start_reimport  # OCC: build only

        layout = ctx.layout
        names = [p.name for p in ctx.require_parts()]
        ctx.reimport = start_reimport([layout.step(n) for n in names], ctx.design.export.check_workers,
                                      [layout.assembly_step], _meshes_on_brep(ctx.design, layout, names))


def _meshes_on_brep(design: DriveDesign, layout: OutputLayout, names: Sequence[str]) -> dict[Path, Any]:
    """Each part's STL, its every vertex checked on the B-rep of its STEP file read back, within the chord
    tolerance (:class:`gearcad.checks.step.MeshOnBrep`; the 3MF's vertices are held to the STL's by
    :class:`CheckMeshes`)."""
    from gearcad.checks.step import MeshOnBrep  # OCC: build and check only

    return {layout.step(n): MeshOnBrep(str(layout.stl(n)), design.export.stl_linear_tolerance) for n in names}


class ExportGlb:
    """glb/assembly.glb and glb/assembly_deformed.glb from the STL meshes and the 3D check's deformed rim (the wave
    generator turned as in the deformed export: it need not wait for that export)."""

    name = "export glb"

    def run(self, ctx: BuildContext) -> None:
        ctx.glb_models = drive_models(list(ctx.require_parts()), ctx.meshes, ctx.rim_meshes,
                                      math.degrees(DEFORMED_OMEGA))
        for key, mesh_parts in ctx.glb_models.items():
            write_glb(ctx.layout.root / "glb" / f"{key}.glb", mesh_parts)
        if ctx.design.report.viewer == "decimated":  # report.html embeds lighter copies (report.viewer_triangles)
            for key, mesh_parts in ctx.glb_models.items():
                ctx.glb_view[key] = decimated(mesh_parts, ctx.design.report.viewer_triangles)
                if ctx.glb_view[key][1] > 0:
                    write_glb(ctx.layout.root / "glb" / "view" / f"{key}.glb", ctx.glb_view[key][0])


class CheckGlb:
    """The GLB files re-read by pygltflib against their meshes and the STL / 3D-check triangle counts."""

    name = "check glb"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.checks.glb import check_drive_glbs, check_view_glbs  # pygltflib: the build's GLB checks only

        assert ctx.interference_3d is not None, "the 3D check runs first"
        stl_triangles = {name: r.stl_triangles for name, r in ctx.part_checks.items()}
        rim_triangles = ctx.interference_3d["mesh"]["triangles"]["flexspline"]
        ctx.glb = check_drive_glbs(ctx.layout.root, ctx.glb_models, stl_triangles, rim_triangles)
        page = ctx.design.report
        ctx.glb["view"] = check_view_glbs(ctx.layout.root, ctx.glb_view, ctx.glb["models"], page.viewer,
                                          page.viewer_triangles)


class CheckStep:
    """Every STEP file read back (worker processes): valid, solid count, volume, names.

    Part files are re-imported by OCC; an assembly is checked by its structure and against the part files it
    repeats (:func:`gearcad.checks.step.assembly_summary`). Waits for the workers of :class:`StartStepReimport`
    if it ran, else starts them here.
    """

    name = "check step (re-import)"

    def run(self, ctx: BuildContext) -> None:
        from gearcad.checks.step import assembly_summary, check_step, start_reimport  # OCC: build only

        job = ctx.reimport or start_reimport([e.path for e in ctx.step_expected if e.children is None],
                                             ctx.design.export.check_workers,
                                             [e.path for e in ctx.step_expected if e.children is not None],
                                             _meshes_on_brep(ctx.design, ctx.layout, list(ctx.mesh_expected)))
        back = job.results()
        ctx.timeline += [[name, round(t0 - ctx.origin, 3), round(t1 - ctx.origin, 3), "re-import"]
                         for name, t0, t1 in job.spans]
        unread = [e.key for e in ctx.step_expected if str(e.path) not in back]
        require(not unread, f"STEP files not re-imported: {unread}")
        by_key = {e.key: back[str(e.path)] for e in ctx.step_expected}
        for e in ctx.step_expected:
            s = back[str(e.path)]
            if e.children is not None:
                s = assembly_summary(str(e.path), s, {c: by_key[c] for c in e.children if c in by_key})
            check_step(ctx.layout.relative(e.path), s, e.volume_mm3, e.solids, label=e.label, children=e.children,
                       volume_tolerance=e.volume_tolerance_mm3)
            ctx.step_volumes[e.key] = s["volume_mm3"]
        for name, r in ctx.part_checks.items():
            r.step_reimport_volume_mm3 = ctx.step_volumes.get(name)
        if ctx.deformed is not None:
            ctx.deformed["step_reimport_volume_mm3"] = ctx.step_volumes["flexspline_deformed"]


DEFORMED_OMEGA = 0.0  # rad: the wave generator's angle in the deformed export and the deformed GLB

# `gearcad profiles`: the largest plot is drawn by a forked child while this process draws the other two and writes
# the CSV files (the two cores; about 0.6 and 0.45 s of CPU). The build draws all three in its 2D report child.
PROFILE_PLOT_CHILD = Beside("profiles plot", (Plots(("profiles",), "plots: profiles"),), ())
PROFILE_STAGES: list[Stage] = [ProfileChain(), RootCurvatureCheck(), PROFILE_PLOT_CHILD, ProfileFiles(),
                               Plots(("fit_error", "root_curvature")), Join(PROFILE_PLOT_CHILD)]
# The 2D report (plots, meshing analysis, rating and their plots) needs only the profiles and gives only report
# data: a forked child writes it while this process builds and exports the solids.
REPORT_2D = Beside("2d report", (Plots(), MeshingAnalysis(), Rating()), ("meshing", "rating"))
# The checks of the written part files against their solids (B-rep, STL/3MF, DXF) give only report data and the
# files' expectations: a forked child runs them while this process writes and checks the GLB files.
FILE_CHECKS = Beside("file checks", (CheckBrep(), CheckMeshes(), CheckDxf()),
                     ("part_checks", "mesh_expected", "step_expected"))
# Order: the checks that need no written file (3D interference) and the STEP re-import start in other
# processes as early as they can, so that they run on the second core beside the exports and file checks; this
# process's own chain (its stages and what they wait for) is the build's critical path, kept short.
BUILD_STAGES: list[Stage] = [
    ProfileChain(),
    RootCurvatureCheck(),
    ProfileFiles(),
    REPORT_2D,
    PrinterChecksStage(),
    CouponsStage(),
    Solids(),
    StartInterference3D(),
    StartExportDeformed(),
    ExportStepStl(),
    StartStepReimport(),
    Export3mfDxf(),
    FILE_CHECKS,
    Interference3D(),
    ExportGlb(),
    CheckGlb(),
    Join(FILE_CHECKS),
    BomStage(),
    ExportDeformed(),
    CheckStep(),
    Join(REPORT_2D),
]


# ------------------------------------------------------------------------------------------------------- report edge

def _part_report(r: PartChecks, dimensions: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"stl_triangles": r.stl_triangles, **r.brep, "step_bytes": r.step_bytes,
                           "sketch_deviation_mm": r.sketch_deviation_mm, "sketch_tolerance_mm": r.sketch_tolerance_mm}
    if r.sketch_edges_per_pitch is not None:
        out["sketch_edges_per_pitch"] = r.sketch_edges_per_pitch
        out["sketch_poles_per_pitch"] = r.sketch_poles_per_pitch
    if r.solid_meshes is not None:
        out["solid_meshes"] = r.solid_meshes
    out["stl_watertight"] = r.stl_watertight
    out["stl"] = r.stl
    out["3mf"] = r.threemf
    if r.section is not None:
        out["section"] = r.section
    out["dxf"] = r.dxf
    out["step_reimport_volume_mm3"] = r.step_reimport_volume_mm3
    out["dimensions"] = dimensions
    return out


def build_report(ctx: BuildContext) -> dict[str, Any]:
    """report.json (without ``files`` and ``timings``) from the context, sections in the documented order."""
    rep: dict[str, Any] = {"gearcad_version": __version__, "name": ctx.meta.get("name", ""),
                           "description": ctx.meta.get("description", ""),
                           **profile_report(ctx.require_profiles(), ctx.roots)}
    wg = ctx.design.wave_generator
    rep["wave_generator"] = {"type": wg.type, "deformation_model": design_deformation_model(ctx.design)}
    if wg.type == "ball_bearing":
        rep["wave_generator"]["ball_bearing"] = ctx.design.ball_bearing.summary()
    if ctx.meshing is not None:
        rep["meshing"] = ctx.meshing
    if ctx.rating is not None:
        rep["rating"] = ctx.rating
    if ctx.design.printed:
        rep["printing"] = printing_report(ctx.design, ctx.printer, ctx.coupons)
    if ctx.interference_3d is not None:
        rep["interference_3d"] = ctx.interference_3d
    if ctx.deformed is not None:
        rep["deformed"] = ctx.deformed
    if ctx.glb is not None:
        rep["glb"] = ctx.glb
    if ctx.bom is not None:
        rep["bom"] = bom_report(ctx.bom)
    if ctx.parts is not None:
        parts = ctx.parts
        ex = ctx.design.export
        rep["parts"] = {p.name: _part_report(ctx.part_checks[p.name], p.info) for p in parts}
        rep["assembly"] = {"label": "harmonic_drive", "parts": [p.name for p in parts],
                           "step_bytes": ctx.layout.assembly_step.stat().st_size,
                           "volume_mm3": sum(ctx.part_checks[p.name].volume_mm3 for p in parts)}
        rep["export"] = {"stl_linear_tolerance_mm": ex.stl_linear_tolerance,
                         "stl_angular_tolerance_deg": ex.stl_angular_tolerance,
                         "sketch_tolerance_mm": ex.sketch_tolerance * ctx.design.module}
    return rep


def _write_report(ctx: BuildContext) -> None:
    layout = ctx.layout
    rep = build_report(ctx)
    rep["files"] = sorted(set(layout.files()) | {layout.relative(layout.report_json),
                                                  layout.relative(layout.report_html)})
    rep["checks"] = verdicts(rep)
    t = os.times()
    rep["timings"] = {"note": "wall seconds; the only part of this report that changes between runs", **ctx.timings,
                      "cpu": {"note": "CPU seconds per stage and forked child; process and children (forked checks, "
                                      "STEP writers and re-import workers) so far, this job or not", **ctx.cpu,
                              "process": round(t.user + t.system, 4),
                              "children": round(t.children_user + t.children_system, 4)},
                      "timeline": ctx.timeline}
    ctx.report = rep
    write_json(layout.report_json, rep)
    write_html(rep, layout.root)


def _run(stages: Sequence[Stage], design: DriveDesign, meta: dict[str, str], out: Path, force: bool,
         progress: Progress) -> BuildContext:
    with staged_output(out, asdict(design), force) as tmp:  # report.json's ``inputs``: same ones may overwrite
        ctx = BuildContext(design, meta, OutputLayout(tmp), progress)
        run_stages(ctx, stages)
        _write_report(ctx)
    ctx.layout = OutputLayout(Path(out).absolute())
    return ctx


def run_profiles(design: DriveDesign, meta: dict[str, str], out: Path, force: bool = False,
                 progress: Progress = lambda event: None) -> BuildContext:
    """``gearcad profiles``: the 2D chain, its CSV files, plots and report.json."""
    return _run(PROFILE_STAGES, design, meta, out, force, progress)


def run_build(design: DriveDesign, meta: dict[str, str], out: Path, force: bool = False,
              progress: Progress = lambda event: None) -> BuildContext:
    """``gearcad build``: profiles, solids, STEP/STL/3MF/DXF and every check; all-or-nothing."""
    return _run(BUILD_STAGES, design, meta, out, force, progress)


def verify_folder(folder: Path, workers: int = 2) -> dict[str, Any]:
    """``gearcad check``: re-verify a build folder with the build's own check stages, against the design.

    The design is rebuilt from report.json's ``inputs`` and every expectation comes from it, not from the
    figures the build reported (:mod:`gearcad.checks.folder`): each part's solids and volume (the toothed parts
    from their profiles, the wave generator from its deformation and layout, the deformed rim from the
    profile moved by the displacement field), the toothed outlines and tooth counts. The build's stages then
    read every file back (:class:`CheckMeshes`: STL and 3MF; :class:`CheckStep`: every STEP file incl. the
    deformed ones and the assemblies' structure; every STL vertex on its STEP file's B-rep, every 3MF vertex on
    the STL's), and the folder's own checks follow: each DXF outline closed and on the design's profile, every
    toothed STL/3MF vertex on the DXF outline, the teeth in the mesh sections, the GLB files against the STL
    meshes and the design, report.json's volumes. A file that cannot be read fails the check naming it.
    """
    # the parts' names live with the CAD parts and the STEP re-import is OCC's: `gearcad check` only
    from gearcad.cad.part import PART_NAMES
    from gearcad.checks.step import start_reimport

    folder = Path(folder)
    rep_path = folder / "report.json"
    require(rep_path.is_file(), f"{folder}: no report.json")
    rep = read_checked(rep_path, "report", lambda: json.loads(rep_path.read_text(encoding="utf-8")))
    require("parts" in rep, f"{folder}: report.json has no parts (not a `gearcad build` folder)")
    # the geometry's sections; the materials table is recorded resolved, not in its config form, and shapes nothing
    design = design_from_dict({k: v for k, v in rep["inputs"].items() if k != "materials"})
    missing = [f for f in rep.get("files", []) if not (folder / f).is_file()]
    require(not missing, f"{folder}: missing files {missing[:5]}")
    ps = compute_profiles(design)  # the chain run again (the allowance searched again where it is ``auto``)
    volumes = FolderVolumes.of(design, rep, ps)  # from the design, not from the report checked
    solids = design_solids(design)
    layout = OutputLayout(folder)
    ctx = BuildContext(design, {}, layout)
    ctx.mesh_expected = {n: MeshExpectation(volumes.volume(n), solids[n], volumes.source(n)) for n in PART_NAMES}
    ctx.step_expected = [StepExpectation(n, layout.step(n), volumes.volume(n), solids[n], label=n,
                                         volume_tolerance_mm3=volumes.tolerance(n)) for n in PART_NAMES]
    ctx.step_expected.append(StepExpectation(
        "assembly", layout.assembly_step, volumes.volume(*PART_NAMES), sum(solids.values()), label="harmonic_drive",
        children=list(PART_NAMES), volume_tolerance_mm3=volumes.tolerance(*PART_NAMES)))
    mates = ("flexspline_deformed", "rigid_spline", "wave_generator")
    ctx.step_expected += [  # every build writes the deformed rim and assembly
        StepExpectation("flexspline_deformed", layout.deformed_step, volumes.volume("flexspline_deformed"), 1,
                        label="flexspline_deformed", volume_tolerance_mm3=volumes.tolerance("flexspline_deformed")),
        StepExpectation("assembly_deformed", layout.deformed_assembly_step, volumes.volume(*mates),
                        1 + solids["rigid_spline"] + solids["wave_generator"], label="harmonic_drive_deformed",
                        children=list(mates), volume_tolerance_mm3=volumes.tolerance(*mates))]
    # the STEP files are read back by workers beside the mesh and DXF checks
    ctx.reimport = start_reimport([e.path for e in ctx.step_expected if e.children is None], workers,
                                  [e.path for e in ctx.step_expected if e.children is not None],
                                  _meshes_on_brep(design, layout, PART_NAMES))
    try:
        run_stages(ctx, [CheckMeshes(), _CheckFolderFiles(rep, design_outlines(design, ps),
                                                          volumes.volume("flexspline_deformed")), CheckStep()])
    finally:
        ctx.reimport.cancel()  # workers are left only when an earlier check failed
    volumes.check_report(rep_path)
    for n in PART_NAMES:  # the worker's figures: every STL vertex on the STEP file's B-rep
        ctx.report.setdefault(n, {})["stl_on_brep"] = ctx.reimport.done[str(layout.step(n))]["mesh_on_brep"]
    return ctx.report


@dataclass
class _CheckFolderFiles:
    """``gearcad check``'s checks of the files the build checks against its solids: each DXF outline closed and on
    the design's profile, every toothed STL/3MF vertex on the DXF outline, the teeth in the mesh sections, the
    GLB files against the STL meshes and the design (:meth:`check_glbs`). Results go to ``ctx.report``."""

    rep: dict[str, Any]
    outlines: dict[str, Any]  # name -> gearcad.checks.folder.ToothedOutline
    rim_volume: float  # the deformed rim's, from the design (mm^3)
    name: str = "check folder files"

    def run(self, ctx: BuildContext) -> None:
        # pygltflib, trimesh and OCC behind these: `gearcad check` only
        from gearcad.checks.mesh import count_teeth, read_3mf, section_points, toothed_points

        design, layout, rep = ctx.design, ctx.layout, self.rep
        fd = design.dimensions.flexspline
        toothed_z = {"flexspline": (fd.length - fd.face_width, fd.length)}
        spacing = 0.01
        tol = design.export.stl_linear_tolerance + design.export.sketch_tolerance * design.module + 0.5 * spacing
        for name in ctx.mesh_expected:
            dxf = layout.dxf(name)
            circles, outline = dxf_loops(dxf, spacing)
            out: dict[str, Any] = {"dxf_circles": len(circles)}
            if name in self.outlines:
                out["dxf_on_profile"] = self.outlines[name].check_dxf(
                    dxf, outline, design.export.sketch_tolerance * design.module + 0.5 * spacing)
                rr = np.hypot(outline[:, 0], outline[:, 1])
                band = (float(rr.min() + 0.05 * np.ptp(rr)), float("inf"))  # beyond the tip too: circles are outline
                loops, z_range = [outline, *circles], toothed_z.get(name, (-np.inf, np.inf))
                stl, mf = layout.stl(name), layout.threemf(name)
                mesh = ctx.meshes[name]
                out["stl_on_outline"] = vertices_on_outline(layout.relative(stl), mesh.vertices, loops, band, z_range,
                                                            tol, mesh.faces)
                z = _section_z(rep, name)
                lo, hi = rep["parts"][name]["section"]["radius_band_mm"]
                n = count_teeth(toothed_points(section_points(mesh, z), lo, hi))
                teeth = self.outlines[name].teeth
                require(n == teeth, f"{layout.relative(stl)}: {n} teeth in the mesh section at z = {z:.3f} mm, the "
                                    f"design has {teeth}")
                out["section_teeth"] = n
                _, v3, t3 = read_checked(mf, "3MF file", partial(read_3mf, mf))
                out["3mf_on_outline"] = vertices_on_outline(layout.relative(mf), v3, loops, band, z_range, tol, t3)
            ctx.report[name] = out
        self.check_glbs(ctx)

    def check_glbs(self, ctx: BuildContext) -> None:
        """glb/assembly.glb holds the four STL meshes as re-read (checked against the design), in assembly order;
        glb/assembly_deformed.glb the deformed rim (closed, the design's volume), the rigid spline's STL mesh and
        the wave generator's turned to the recorded angle; each glb/view/ file those models decimated to
        report.viewer_triangles as the build decimates them. report.json's triangle counts must be the files'."""
        import trimesh  # trimesh, pygltflib and the CAD parts' names: `gearcad check` only

        from gearcad.cad.part import PART_NAMES
        from gearcad.checks.glb import read_glb
        from gearcad.checks.mesh import check_mesh
        from gearcad.report.glb import MeshPart

        layout, rep, design = ctx.layout, self.rep, ctx.design
        stl = {n: MeshPart(n, np.asarray(m.vertices), np.asarray(m.faces), (0.0, 0.0, 0.0))
               for n, m in ctx.meshes.items()}
        omega = math.radians(float(rep["deformed"]["wave_generator_deg"]))
        read: dict[str, list[Any]] = {}
        for key in ("assembly", "assembly_deformed"):
            path = layout.root / "glb" / f"{key}.glb"
            read[key] = read_checked(path, "GLB file", partial(read_glb, path))
        require(bool(read["assembly_deformed"]) and read["assembly_deformed"][0].name == "flexspline_deformed",
                f"{layout.root / 'glb/assembly_deformed.glb'}: the deformed rim is not its first part")
        rim = read["assembly_deformed"][0]
        rim_mesh = MeshPart(rim.name, np.asarray(rim.vertices, dtype=float), np.asarray(rim.triangles), rim.color)
        # the deformed rim's mesh (the 3D check's): closed, with the design's volume
        check_mesh(f"{layout.root / 'glb/assembly_deformed.glb'}: flexspline_deformed",
                   trimesh.Trimesh(rim_mesh.vertices, rim_mesh.triangles, process=True), self.rim_volume,
                   reference="the design's deformed rim volume")
        want = {"assembly": [stl[n] for n in PART_NAMES],
                "assembly_deformed": [rim_mesh, stl["rigid_spline"], stl["wave_generator"].rotated_z(omega)]}
        for key, parts in want.items():
            _same_glb_meshes(layout.root / "glb" / f"{key}.glb", read[key], parts)
        page = design.report
        view = rep.get("glb", {}).get("view", {}).get("models", {})
        for key, parts in want.items():
            if page.viewer != "decimated":
                break
            light, cell = decimated(parts, page.viewer_triangles)
            if cell > 0:
                path = layout.root / "glb" / "view" / f"{key}.glb"
                got = read_checked(path, "GLB file", partial(read_glb, path))
                exact = 0
                if key == "assembly_deformed":  # the rim decimated from its float32 copy: clusters near a cube's
                    _near_decimated(path, got[0], light[0], rim_mesh, cell)  # face may differ
                    exact = 1
                _same_glb_meshes(path, got[exact:], light[exact:])
                require(key in view and view[key]["triangles"] == {p.name: len(p.triangles) for p in got},
                        f"{layout.root / 'report.json'}: glb.view.models.{key}.triangles differ from the file's")
        for key, model in rep.get("glb", {}).get("models", {}).items():
            require(model["triangles"] == {p.name: len(p.triangles) for p in read[key]},
                    f"{layout.root / 'report.json'}: glb.models.{key}.triangles differ from the file's")


def _near_decimated(path: Path, got: Any, want: Any, source: Any, cell: float) -> None:
    """A decimated part decimated again here from a float32 copy of its source (``want``): its triangle count
    within 1 % of ``want``'s and every vertex within a cube's diagonal of a source vertex (a cluster's mean)."""
    from scipy.spatial import cKDTree

    n, m = len(got.triangles), len(want.triangles)
    require(got.name == want.name and abs(n - m) <= 0.01 * m,
            f"{path}: {got.name} has {n} triangles, decimated from its full mesh it has {m}")
    dist, _ = cKDTree(np.asarray(source.vertices, dtype=float)).query(np.asarray(got.vertices, dtype=float))
    require(float(dist.max()) <= cell * math.sqrt(3.0) + 1e-6,
            f"{path}: a vertex of {got.name} is {float(dist.max()):.4f} mm from its full mesh (a cluster's mean is "
            f"within {cell * math.sqrt(3.0):.4f})")


def _same_glb_meshes(path: Path, got: Sequence[Any], want: Sequence[Any]) -> None:
    """The GLB file's parts (:func:`gearcad.checks.glb.read_glb`) are ``want``'s meshes: names, triangles and float32
    positions."""
    require([p.name for p in got] == [p.name for p in want],
            f"{path}: parts {[p.name for p in got]}, expected {[p.name for p in want]}")
    for g, w in zip(got, want, strict=True):
        require(len(g.triangles) == len(w.triangles),
                f"{path}: {w.name} has {len(g.triangles)} triangles, the design's files give {len(w.triangles)}")
        require(np.array_equal(g.triangles, w.triangles)
                and np.array_equal(g.vertices, np.asarray(w.vertices, dtype=np.float32)),
                f"{path}: {w.name}'s mesh differs from the one its files give")


def _section_z(rep: dict[str, Any], name: str) -> float:
    z0, z1 = rep["parts"][name]["dimensions"]["z_range_mm"]
    if name == "flexspline":
        fw = rep["parts"][name]["dimensions"]["face_width_mm"]
        return z1 - fw / 2
    return 0.5 * (z0 + z1)
