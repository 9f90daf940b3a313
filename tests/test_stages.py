"""Stages run beside the others (Beside / Join, Forked): results, timings and errors come back from the child."""

from __future__ import annotations

import os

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
