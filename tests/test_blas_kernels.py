"""One OpenBLAS kernel family on every x86-64 machine, so output files are byte-identical across machines.

The fitted rigid-spline profile (scipy ``least_squares`` on OpenBLAS) moves in its last digits with the kernel
family OpenBLAS picks for the CPU; ``gearcad/__init__.py`` asks for one family before numpy loads.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest
import threadpoolctl

import gearcad

pytestmark = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                                reason="the kernel pin applies to x86-64 only")

FIT_DIGEST = """
import hashlib, sys
import gearcad
from gearcad.design import DriveDesign
from gearcad.geometry.chain import compute_profiles
import numpy as np, threadpoolctl
points = np.ascontiguousarray(compute_profiles(DriveDesign()).rigid_fitted.sample(200).points, dtype=float)
arch = {i.get("architecture") for i in threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}
print(",".join(sorted(arch)), hashlib.sha256(points.tobytes()).hexdigest())
"""


def _openblas_architectures() -> set[str]:
    return {i.get("architecture") for i in threadpoolctl.threadpool_info() if i["internal_api"] == "openblas"}


def _fit_in_subprocess(coretype: str | None) -> tuple[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    out = subprocess.run([sys.executable, "-c", FIT_DIGEST], env=env, capture_output=True, text=True, check=True)
    arch, digest = out.stdout.split()
    return arch, digest


def test_this_test_process_runs_the_pinned_kernels():
    import numpy  # noqa: F401 - loaded by now; OpenBLAS shows up in threadpool_info
    import scipy.linalg  # noqa: F401 - scipy's own OpenBLAS

    assert _openblas_architectures() == {gearcad.BLAS_CORETYPE}


def test_the_fit_depends_on_the_kernels_and_gearcad_pins_them():
    pinned_arch, pinned = _fit_in_subprocess(None)
    assert pinned_arch == gearcad.BLAS_CORETYPE
    # control: a user's own choice is kept, and another family (AVX only, runs on any x86-64 with AVX) moves
    # the fitted profile; without the pin an AVX-512 machine would do the same with its SkylakeX kernels
    other_arch, other = _fit_in_subprocess("Sandybridge")
    assert other_arch == "Sandybridge"
    assert other != pinned, "the fit no longer depends on the BLAS kernels: the pin may be unnecessary"
