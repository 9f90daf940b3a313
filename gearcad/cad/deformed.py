"""The deformed flexspline rim as a B-rep, and the drive assembled in its deformed state.

The rim's toothed outline and bore (the very curves of the built flexspline,
``DrivePart.sketch`` / its bore circle) are sampled densely, every point is moved
by the 2D model's displacement field
(:class:`gearcad.geometry.kinematics.DisplacementField`: rigid tooth poses,
neutral-line field under the teeth, cup coning ``s = z / L``) at the rear
(``z = L - b``) and front (``z = L``) faces, and each deformed section is
approximated by B-splines within ``export.sketch_tolerance`` (one spline per
sketch curve, so the joints stay where the profile has them; a spline across
a curvature jump needs many poles and gave wrong volumes; eight for the
bore). Corresponding splines of the two sections are joined by ruled surfaces
(``BRepOffsetAPI_ThruSections``, ruled): the coning is linear in z to within
the field's measured z-interpolation error (~1e-6 mm). The ruled shells and
the two planar caps are sewn into one closed solid (no boolean: a cut of the
bore took 6x longer).

Files (``folder/step/``): ``flexspline_deformed.step`` (the rim alone) and
``assembly_deformed.step`` (deformed rim, rigid spline, wave generator turned
to ``omega``; named and coloured like ``assembly.step``).

Units: mm, rad (``omega`` is the wave generator's angle relative to the fixed
rigid spline).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from build123d import Axis

from gearcad.cad.assembly import assembly
from gearcad.cad.export import StepOptions, write_step
from gearcad.cad.part import DrivePart
from gearcad.cad.sectors import split_toothed_faces
from gearcad.cad.sketch import Curve2D, approximate_points, curve_points, loop_splines
from gearcad.cad.solids import count_solids, is_valid, ruled_ring, volume
from gearcad.cad.tessellate import pitch_samples
from gearcad.errors import GeometryError
from gearcad.geometry.curves import polygon_area, polyline_distance, rotate
from gearcad.geometry.kinematics import field_for_design
from gearcad.output import OutputLayout

__all__ = ["DeformedRim", "deformed_assembly", "deformed_rim", "write_deformed"]

BORE_PIECES = 8
REFINE = 4  # reference samples per fitted sample, for the measured spline deviation


class DeformedRim:
    """Deformed sections of the rim at one wave-generator angle and their B-spline approximations.

    Args:
        design: the DriveDesign.
        flexspline: the built flexspline :class:`~gearcad.cad.part.DrivePart` (its sketch and bore are used).
        field: the displacement field (default :func:`~gearcad.geometry.kinematics.field_for_design`).
        omega: wave-generator angle relative to the rigid spline (rad).
        per_curve: dense samples per sketch curve.
    """

    def __init__(self, design, flexspline: DrivePart, field=None, omega: float = 0.0, per_curve: int = 24):
        self.design = design
        self.field = field or field_for_design(design)
        self.omega = float(omega)
        self._moved: dict[tuple[int, float], np.ndarray] = {}
        f = design.dimensions.flexspline
        self.z0, self.z1 = f.length - f.face_width, f.length
        self.tol = design.export.sketch_tolerance * design.module
        sk = flexspline.require_sketch()
        pitch, self.starts = pitch_samples(sk, per_curve)
        ref, self.ref_starts = pitch_samples(sk, REFINE * (per_curve - 1) + 1)
        self.teeth = sk.teeth
        self.n_pitch, self.n_ref = len(pitch), len(ref)
        self.outline = np.vstack([rotate(pitch, -k * sk.pitch) for k in range(sk.teeth)])  # closed, clockwise
        self.reference = np.vstack([rotate(ref, -k * sk.pitch) for k in range(sk.teeth)])
        self.bore_radius = float(flexspline.circles()[0].radius)
        t = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
        self.bore = self.bore_radius * np.column_stack([np.cos(t), np.sin(t)])  # closed, counter-clockwise

    def _move(self, p: np.ndarray, z: float) -> np.ndarray:
        """``p`` (one of this rim's point sets) moved by the field at height ``z``; each set and z moved once."""
        key = (id(p), z)
        if key not in self._moved:
            self._moved[key] = self.field.apply(np.column_stack([p, np.full(len(p), z)]), self.omega)[:, :2]
        return self._moved[key]

    def section(self, z: float) -> tuple[np.ndarray, np.ndarray]:
        """Deformed (outline, bore) points at height ``z`` (rigid-spline frame)."""
        return self._move(self.outline, z), self._move(self.bore, z)

    def curves(self, z: float) -> tuple[list[Curve2D], list[Curve2D], float]:
        """B-splines of the deformed outline (one per sketch curve) and bore, and their largest deviation (mm)."""
        outline, bore = self.section(z)
        reference = self._move(self.reference, z)  # the deformed curves, REFINE times denser
        n, nr = self.n_pitch, self.n_ref
        bounds, rb = [*self.starts, n], [*self.ref_starts, nr]
        out, refs = [], []
        for k in range(self.teeth):
            for i in range(len(self.starts)):
                idx = np.arange(k * n + bounds[i], k * n + bounds[i + 1] + 1) % len(outline)
                out.append(approximate_points(outline[idx], self.tol, f"deformed_{k}_{i}"))
                refs.append(reference[np.arange(k * nr + rb[i], k * nr + rb[i + 1] + 1) % len(reference)])
        pieces = loop_splines(bore, BORE_PIECES, self.tol, "deformed_bore")
        dev = _deviation(out + [c for c, _ in pieces], refs + [pts for _, pts in pieces])
        return out, [c for c, _ in pieces], dev


def _deviation(curves: list[Curve2D], references: list[np.ndarray]) -> float:
    """Largest distance of dense points of each deformed curve from its spline (sampled 4x denser; mm)."""
    on = curve_points(curves, [np.linspace(0.0, 1.0, 4 * len(r)) for r in references])
    return max(float(polyline_distance(r, p).max()) for r, p in zip(references, on, strict=True))


def deformed_rim(design, flexspline: DrivePart, omega: float = 0.0, field=None) -> DrivePart:
    """The deformed toothed rim at wave-generator angle ``omega`` as a valid closed solid (a DrivePart).

    ``info`` holds the volumes: the solid's, the undeformed rim's, and the
    ruled solid's volume predicted from the deformed section polygons
    (Simpson's rule on the linearly interpolated sections), and the largest
    B-spline deviation from the deformed points.
    """
    rim = DeformedRim(design, flexspline, field, omega)
    (o0, b0, d0), (o1, b1, d1) = rim.curves(rim.z0), rim.curves(rim.z1)
    solid = split_toothed_faces(ruled_ring(o0, b0, o1, b1, rim.z0, rim.z1, "deformed rim"), "deformed rim")
    b = rim.z1 - rim.z0
    (po0, pb0), (po1, pb1) = ((rim._move(rim.reference, z), rim._move(rim.bore, z)) for z in (rim.z0, rim.z1))
    a0 = abs(polygon_area(po0)) - abs(polygon_area(pb0))
    a1 = abs(polygon_area(po1)) - abs(polygon_area(pb1))
    am = abs(polygon_area(0.5 * (po0 + po1))) - abs(polygon_area(0.5 * (pb0 + pb1)))
    undeformed = (abs(polygon_area(rim.reference)) - abs(polygon_area(rim.bore))) * b
    vol = volume(solid)
    info: dict[str, Any] = {
        "wave_generator_deg": math.degrees(omega),
        "z_range_mm": [rim.z0, rim.z1],
        "volume_mm3": vol,
        # polygon sums over ~1e5 points differ at ~1e-12 relative between runs (the solid and its files do not);
        # 1e-4 mm3 keeps report.json reproducible and is far below the checks' tolerances
        "undeformed_volume_mm3": round(undeformed, 4),
        "section_volume_mm3": round(b * (a0 + 4 * am + a1) / 6.0, 4),
        "valid": is_valid(solid),
        "solids": count_solids(solid),
        "spline_deviation_mm": max(d0, d1),
        "spline_tolerance_mm": rim.tol,
        "deformation": rim.field.deformation.describe() | {"factor": rim.field.factor, "coning": rim.field.coning},
    }
    return DrivePart(name="flexspline_deformed", shape=solid, expected_solids=1,
                     color=flexspline.color, sketch=None,
                     section_z=0.5 * (rim.z0 + rim.z1), z_range=(rim.z0, rim.z1), loops={},
                     sketch_deviation=max(d0, d1), info=info)


def deformed_assembly(rim: DrivePart, rigid_spline: DrivePart, wave_generator: DrivePart, omega: float):
    """The deformed rim, the rigid spline and the wave generator turned by ``omega``: one labelled compound."""
    wg = replace(wave_generator, shape=wave_generator.shape.rotate(Axis.Z, math.degrees(omega)), loops={},
                 info=dict(wave_generator.info), ruled_sections=[])
    return assembly([rim, rigid_spline, wg], label="harmonic_drive_deformed")


def write_deformed(ps, parts, folder: Path | OutputLayout, omega: float = 0.0,
                   written: Callable[[Path], None] = lambda path: None) -> dict[str, Any]:
    """Write ``step/flexspline_deformed.step`` and ``step/assembly_deformed.step`` under ``folder``.

    Args:
        ps: the ProfileSet (``ps.design`` is used).
        parts: the built :class:`~gearcad.cad.DriveParts`.
        folder: output folder.
        omega: wave-generator angle relative to the rigid spline (rad).
        written: called with each file's path as soon as it is written (the build starts reading it back).

    Returns:
        The rim's ``info`` plus file paths and sizes (for report.json).
    """
    rim = deformed_rim(ps.design, parts.flexspline, omega)
    if not rim.info["valid"]:
        raise GeometryError("deformed rim: the B-rep is not valid")
    layout = OutputLayout.of(folder)
    p_rim, p_asm = layout.deformed_step, layout.deformed_assembly_step
    options = StepOptions.of(ps.design.export)
    size_rim = write_step(rim.labelled(), p_rim, options)
    written(p_rim)
    size_asm = write_step(deformed_assembly(rim, parts.rigid_spline, parts.wave_generator, omega), p_asm, options)
    written(p_asm)
    return {**rim.info, "files": {"flexspline_deformed": str(p_rim), "assembly_deformed": str(p_asm)},
            "step_bytes": {"flexspline_deformed": size_rim, "assembly_deformed": size_asm}}
