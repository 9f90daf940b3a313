"""gearcad: CAD generator for harmonic drive (strain wave) gears.

The geometry core (:mod:`gearcad.geometry`) is pure numpy/scipy; the CAD layer
(:mod:`gearcad.cad`) builds build123d solids on top of it.
"""

__version__ = "0.1.0"
