"""Print orientation and notes for each printed part, as advice with the reason.

The advice follows from the part's shape and from how an FDM printer lays
material: perimeters run around each layer's outline (strong along the
extrusion, weakest across the layer lines), overhangs beyond ~45 degrees need
support, the first layers spread (elephant's foot), and every closed perimeter
has a seam, a small bump where it starts and ends.
"""

from __future__ import annotations

from dataclasses import dataclass

from gearcad.design import DriveDesign

__all__ = ["PrintAdvice", "print_advice"]


@dataclass(frozen=True)
class PrintAdvice:
    """How to print one part: orientation, seam placement and notes, each with its reason."""

    part: str
    orientation: str
    reason: str
    seam: str
    notes: tuple[str, ...]

    def report(self) -> dict[str, object]:
        return {"part": self.part, "orientation": self.orientation, "reason": self.reason, "seam": self.seam,
                "notes": list(self.notes)}


def print_advice(design: DriveDesign) -> list[PrintAdvice]:
    """Advice for the printed parts of ``design`` (toothed parts with a print clearance, and the wave generator)."""
    if not design.printed:
        return []
    m, pr = design.module, design.print
    f, r = design.dimensions.flexspline, design.dimensions.rigid
    clear_f = design.rigid.clearance * m
    foot = (f"the first layers spread (elephant's foot): set the slicer's elephant-foot compensation (PrusaSlicer: "
            f"Print settings > Advanced) to about {pr.oversize + 0.1:.1f} mm or the teeth of the first "
            f"{max(1, round(0.4 / pr.layer_height))} layers come out fatter than print.oversize")
    out = []
    if f.print_clearance > 0:
        closed_end = "flange" if f.type == "hat" else "diaphragm"
        out.append(PrintAdvice(
            "flexspline",
            f"axis vertical, the {closed_end} on the bed, open (toothed) end up",
            "the perimeters then run around the rim, along the hoop bending the wave generator imposes every "
            "half turn, so that strain is carried by continuous extrusions and never across layer lines; the "
            f"{closed_end} lies flat (no support), the teeth are straight prisms along z (no overhang)",
            f"aligned, in a tooth-space bottom: the seam's bump then sits where the rigid spline's tip never "
            f"reaches (radial clearance rigid.clearance = {clear_f:.3f} mm) instead of on a flank",
            (f"rim {f.rim_thickness - f.print_clearance:.2f} mm and cup wall {f.wall_thickness:.2f} mm: print them "
             f"as solid perimeters (at least print.perimeters = {pr.perimeters}, no infill gaps in a bending wall)",
             "the toothed rim is at the top: the first layers (and their elephant's foot) are the diaphragm's, "
             "away from the teeth",
             "PETG or PA: the flexspline bends every turn; PLA is stiff and brittle in fatigue (see the "
             "flexspline strain check)")))
    if r.print_clearance > 0:
        out.append(PrintAdvice(
            "rigid_spline",
            "axis vertical, lying on one face",
            "the teeth are straight prisms along the axis: no overhang, no support, round holes and teeth in "
            "the plane where the printer is most accurate",
            "aligned, in a tooth-space bottom (its outermost circle), where the flexspline's tip never reaches",
            (foot, "the bolt holes print small by about 2 x print.oversize: check them with a screw before the "
                   "long print (or ream them)")))
    out.append(PrintAdvice(
        "wave_generator",
        "axis vertical, lying on one face",
        "the cam contour and the races are outlines in the layer plane: their roundness is the printer's XY "
        "accuracy, not its layer steps",
        "aligned, on the hub side (inside): the outer contour runs in the flexspline bore",
        (foot, "the hub bore takes the input shaft: print it and ream to size")))
    return out
