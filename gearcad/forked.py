"""Work run in a forked child: it inherits the parent's memory (solids, imported libraries), nothing is serialised
on the way in, and only its result comes back.

Used for the stages run beside the others (:class:`gearcad.pipeline.Beside`, the 3D check, the deformed export)
and for the STEP re-import workers (:mod:`gearcad.checks.step`): a child forked after the heavy imports (OCP,
build123d) starts at once instead of paying them again as a fresh interpreter does (about 1.3 s of CPU each).
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Forked"]


@dataclass
class Forked:
    """A function running in a forked child (it inherits the solids: nothing is serialised on the way in).

    The child pickles its result (or its exception) to a file and leaves with ``os._exit``;
    :meth:`result` waits for it and returns the value or raises the child's exception. Where
    fork is not available the function runs at :meth:`start`.
    """

    pid: int | None
    path: Path
    started: float
    seconds: float = 0.0
    cpu_seconds: float = 0.0  # the child's own CPU (a forked child's counters start at zero)

    @classmethod
    def start(cls, fn: Callable[[], Any]) -> Forked:
        fd, name = tempfile.mkstemp(prefix="gearcad-", suffix=".pickle")
        os.close(fd)
        t0 = time.perf_counter()
        parent = os.getpid()
        pid = os.fork() if hasattr(os, "fork") else None
        if pid in (0, None):
            try:
                if pid == 0:
                    _die_with(parent)
                Path(name).write_bytes(_outcome(fn, t0))
            finally:
                if pid == 0:
                    os._exit(0)  # the child runs none of the parent's code or exit handlers, whatever happened
        return cls(pid, Path(name), t0)

    def result(self) -> Any:
        if self.pid is not None:
            _, status = os.waitpid(self.pid, 0)
            if os.waitstatus_to_exitcode(status) != 0:
                raise RuntimeError(f"forked check {self.pid} died (exit {os.waitstatus_to_exitcode(status)})")
        try:
            ok, value, self.seconds, self.cpu_seconds = pickle.loads(self.path.read_bytes())
        finally:
            self.path.unlink(missing_ok=True)
        if not ok:
            raise value
        return value


def _die_with(parent: int) -> None:
    """Linux: have the kernel kill this child when its parent dies.

    A build or ``gearcad profiles`` killed with SIGKILL cannot stop its children; one left running wrote into
    the dead run's staging folder after the next run had started, so the next run's sweep took the folder for a
    live one and left it (tests/test_faults.py). Elsewhere nothing changes.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _outcome(fn: Callable[[], Any], t0: float) -> bytes:
    """``(ok, value or exception, wall s, CPU s)`` of ``fn()``, pickled (an exception that does not pickle, e.g. a
    kernel's, as a RuntimeError naming it)."""
    c0 = time.process_time()
    try:
        out: tuple[bool, Any, float, float] = (True, fn(), time.perf_counter() - t0, time.process_time() - c0)
    except BaseException as exc:  # handed to the parent, raised there
        out = (False, exc, time.perf_counter() - t0, time.process_time() - c0)
    try:
        return pickle.dumps(out)
    except Exception as exc:
        return pickle.dumps((False, RuntimeError(f"{out[1]!r} (its result does not pickle: {exc})"), *out[2:]))
