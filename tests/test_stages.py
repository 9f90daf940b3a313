"""Stages run beside the others (Beside / Join, Forked): results, timings and errors come back from the child."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gearcad.design import DriveDesign
from gearcad.output import OutputLayout
from gearcad.pipeline import Beside, BuildContext, Forked, Join, run_stages


class _Note:
    name = "note"

    def run(self, ctx: BuildContext) -> None:
        ctx.meshing = {"pid": os.getpid(), "answer": 42}


class _Fails:
    name = "fails"

    def run(self, ctx: BuildContext) -> None:
        raise ValueError("from the child")


def _ctx(tmp_path) -> BuildContext:
    return BuildContext(DriveDesign(), {}, OutputLayout(tmp_path))


def test_a_stage_beside_runs_in_another_process_and_its_results_come_back(tmp_path):
    ctx = _ctx(tmp_path)
    beside = Beside("side", (_Note(),), ("meshing",))
    run_stages(ctx, [beside, Join(beside)])
    assert ctx.meshing["answer"] == 42
    assert ctx.meshing["pid"] != os.getpid()  # control: it ran in the forked child
    assert set(ctx.timings) >= {"side: start", "note", "side", "side: in the child"}
    assert {"note", "side: in the child"} <= set(ctx.cpu) and ctx.cpu["side: in the child"] >= 0
    # the timeline: each stage where it ran, the child's stage inside the child's span, the join after both
    spans = {(name, where): (t0, t1) for name, t0, t1, where in ctx.timeline}
    assert set(spans) == {("side: start", "main"), ("note", "side"), ("side: in the child", "side"), ("side", "main")}
    child, note, join = spans["side: in the child", "side"], spans["note", "side"], spans["side", "main"]
    assert all(t0 <= t1 for t0, t1 in spans.values())
    assert child[0] <= note[0] <= note[1] <= child[1] <= join[1]


def test_a_failure_in_the_child_is_raised_at_the_join(tmp_path):
    ctx = _ctx(tmp_path)
    beside = Beside("side", (_Fails(),), ())
    run_stages(ctx, [beside])  # the child fails meanwhile; the parent goes on
    with pytest.raises(ValueError, match="from the child"):
        run_stages(ctx, [Join(beside)])


def test_forked_gives_the_value_and_its_own_times():
    job = Forked.start(lambda: sum(range(200_000)))
    assert job.result() == sum(range(200_000))
    assert job.seconds > 0 and job.cpu_seconds > 0


@pytest.mark.cad  # the STEP re-import workers are OCC's
def test_the_deformed_files_are_read_back_as_soon_as_the_child_writes_them(tmp_path, monkeypatch):
    """The deformed export's child hands each file to a re-import worker when it is written: a broken file fails
    the export naming it, and a failed export leaves no worker behind."""
    import gearcad.cad.deformed
    from gearcad.checks import CheckError
    from gearcad.pipeline import _export_deformed

    ctx = _ctx(tmp_path)
    ctx.profiles, ctx.parts = object(), object()  # type: ignore[assignment]  # only handed to the writer
    started: list[int] = []

    def broken(ps, parts, layout, omega, written):
        layout.deformed_step.parent.mkdir(parents=True, exist_ok=True)
        layout.deformed_step.write_text("ISO-10303-21;\nHEADER;\n")  # cut short
        written(layout.deformed_step)
        return {"files": {}}

    monkeypatch.setattr(gearcad.cad.deformed, "write_deformed", broken)
    with pytest.raises(CheckError, match="flexspline_deformed.step: not a complete STEP exchange file"):
        _export_deformed(ctx)

    def fails_after_the_rim(ps, parts, layout, omega, written):
        layout.deformed_step.write_text("ISO-10303-21;\nHEADER;\n")
        written(layout.deformed_step)
        # only the worker this export started: earlier tests may leave children of their own in this process
        started.extend(set(_children()) - earlier)
        raise RuntimeError("the assembly could not be written")

    def _children() -> list[int]:  # this process's children (Linux)
        return [int(p) for p in Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").read_text().split()]

    monkeypatch.setattr(gearcad.cad.deformed, "write_deformed", fails_after_the_rim)
    earlier = set(_children())
    with pytest.raises(RuntimeError, match="assembly could not be written"):
        _export_deformed(ctx)
    assert started and not set(started) & set(_children())  # control: a worker was running
