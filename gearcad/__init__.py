"""gearcad: CAD generator for harmonic drive (strain wave) gears.

The geometry core (:mod:`gearcad.geometry`) is pure numpy/scipy; the CAD layer
(:mod:`gearcad.cad`) builds build123d solids on top of it.
"""

import os
import platform
import sys

__version__ = "0.1.0"

#: The OpenBLAS kernel family gearcad asks for on x86-64 (AVX2 + FMA, every x86-64 CPU since about 2015).
BLAS_CORETYPE = "Haswell"


def _pin_blas_kernels() -> None:
    """Ask numpy's and scipy's OpenBLAS for one kernel family on every x86-64 machine.

    OpenBLAS picks its kernels by CPU, and the kernels sum in different orders: the least-squares fit of the
    rigid spline moves in its last digits between an AVX-512 machine (SkylakeX kernels) and an AVX2 one, and so
    do the fitted profile, the cutter and every file made from them. One family makes the output files
    byte-identical across machines (tests/output_hashes.json). OpenBLAS reads the variable when it loads, so this
    works only before numpy is imported; a user's own OPENBLAS_CORETYPE is kept.
    """
    if "numpy" not in sys.modules and platform.machine().lower() in ("x86_64", "amd64"):
        os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_CORETYPE)


_pin_blas_kernels()
