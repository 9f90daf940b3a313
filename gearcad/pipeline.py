"""Run the stages of a gearcad job and write an output folder.

``profiles`` runs the 2D chain; ``build`` adds solids, exports and checks.
Stage timings go to a separate ``timings`` section of report.json so the rest
of the report is reproducible byte for byte.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gearcad import __version__
from gearcad.design import DriveDesign
from gearcad.geometry.chain import ProfileSet, compute_profiles
from gearcad.output import staged_output, write_json
from gearcad.report.html import write_html
from gearcad.report.plots import plot_fit_error, plot_profiles
from gearcad.report.profiles import profile_report, write_profile_csvs

__all__ = ["Job", "run_profiles"]

Progress = Callable[[str], None]


@dataclass
class Job:
    """One run: the design, where it goes, and what happened."""

    design: DriveDesign
    meta: dict[str, str]
    progress: Progress = lambda msg: None
    timings: dict[str, float] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)
    profiles: ProfileSet | None = None

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        self.progress(name)
        t0 = time.perf_counter()
        yield
        self.timings[name] = round(time.perf_counter() - t0, 4)

    def run_profiles(self, folder: Path) -> ProfileSet:
        with self.stage("profile chain"):
            ps = compute_profiles(self.design)
        self.profiles = ps
        with self.stage("profile files"):
            write_profile_csvs(ps, folder / "profiles")
        with self.stage("plots"):
            plot_profiles(ps, folder / "plots")
            plot_fit_error(ps, folder / "plots")
        self.report = {
            "gearcad_version": __version__,
            "name": self.meta.get("name", ""),
            "description": self.meta.get("description", ""),
            **profile_report(ps),
        }
        return ps

    def finish(self, folder: Path) -> None:
        files = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}
        self.report["files"] = sorted(files | {"report.json", "report.html"})
        self.report["timings"] = {"note": "wall seconds; the only part of this report that changes between runs",
                                  **self.timings}
        write_json(folder / "report.json", self.report)
        write_html(self.report, folder)


def run_profiles(design: DriveDesign, meta: dict[str, str], out: Path, force: bool = False,
                 progress: Progress = lambda m: None) -> Job:
    """``gearcad profiles``: the 2D chain, its CSV files, plots and report.json."""
    job = Job(design, meta, progress)
    inputs = profile_report_inputs(design)
    with staged_output(out, inputs, force) as tmp:
        job.run_profiles(tmp)
        job.finish(tmp)
    return job


def profile_report_inputs(design: DriveDesign) -> dict[str, Any]:
    from dataclasses import asdict, fields

    return {f.name: asdict(getattr(design, f.name)) for f in fields(design)}
