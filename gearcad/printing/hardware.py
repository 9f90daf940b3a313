"""Bought parts the drive's holes take: ISO metric socket head cap screws for the bolt holes.

Data (mm), ISO coarse threads M2 .. M20:

* pitch: ISO 261 coarse series;
* clearance holes: ISO 273 fine / medium / coarse series (``d_h``);
* lengths: the preferred nominal lengths of ISO 4762 socket head cap screws.

A hole set names its thread (``flexspline.bolt_thread``, ``rigid.bolt_thread``)
or leaves it ``auto``: the largest thread whose *medium* clearance hole fits the
hole. A named thread is held to its *fine* clearance hole, the tightest a screw
of that size passes. Printed holes come out smaller than drawn by the printed
over-size on each side (``print.oversize``), so a printed part's hole is judged
at ``d - 2 oversize``.

Screw length: the part's thickness at the holes (the grip) plus a thread
engagement of 1.5 d into the part it is fastened to (a tapped hole or a
heat-set insert in a printed mate), rounded up to the next ISO 4762 length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["THREADS", "ScrewChoice", "Thread", "choose_screw", "iso4762_length"]


@dataclass(frozen=True)
class Thread:
    """One ISO metric coarse thread and its ISO 273 clearance holes (mm)."""

    name: str
    diameter: float
    pitch: float
    hole_fine: float
    hole_medium: float
    hole_coarse: float


THREADS: dict[str, Thread] = {t.name: t for t in (
    Thread("M2", 2.0, 0.4, 2.2, 2.4, 2.6),
    Thread("M2.5", 2.5, 0.45, 2.7, 2.9, 3.1),
    Thread("M3", 3.0, 0.5, 3.2, 3.4, 3.6),
    Thread("M4", 4.0, 0.7, 4.3, 4.5, 4.8),
    Thread("M5", 5.0, 0.8, 5.3, 5.5, 5.8),
    Thread("M6", 6.0, 1.0, 6.4, 6.6, 7.0),
    Thread("M8", 8.0, 1.25, 8.4, 9.0, 10.0),
    Thread("M10", 10.0, 1.5, 10.5, 11.0, 12.0),
    Thread("M12", 12.0, 1.75, 13.0, 13.5, 14.5),
    Thread("M16", 16.0, 2.0, 17.0, 17.5, 18.5),
    Thread("M20", 20.0, 2.5, 21.0, 22.0, 24.0),
)}

# ISO 4762 preferred nominal lengths (mm)
ISO4762_LENGTHS = (3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 80, 90, 100, 110, 120, 130,
                   140, 150, 160, 180, 200)

ENGAGEMENT = 1.5  # thread engagement into the mate, in screw diameters


def iso4762_length(needed: float) -> int:
    """The shortest ISO 4762 nominal length of at least ``needed`` mm (ValueError beyond 200 mm)."""
    for length in ISO4762_LENGTHS:
        if length >= needed - 1e-9:
            return length
    raise ValueError(f"no ISO 4762 length reaches {needed:.1f} mm")


@dataclass(frozen=True)
class ScrewChoice:
    """The screw of one hole set, or why there is none.

    Attributes:
        key: the config key that names the thread (``flexspline.bolt_thread``).
        hole_key: the key of the hole diameter (``flexspline.bolt_hole_diameter``).
        count: number of holes.
        hole: designed hole diameter (mm).
        hole_as_made: the hole as printed (``hole - 2 oversize``) or as designed (mm).
        grip: part thickness at the holes (mm).
        thread: the chosen or named thread, or None when no ISO thread fits.
        length: ISO 4762 nominal length (mm), or None.
        problem: what is wrong (a named thread too large for its hole, or no thread fits), or None.
    """

    key: str
    hole_key: str
    count: int
    hole: float
    hole_as_made: float
    grip: float
    thread: Thread | None
    length: int | None
    problem: str | None

    @property
    def part(self) -> str:
        """The part whose holes these are, in words (``flexspline``, ``rigid spline``)."""
        return {"rigid": "rigid spline"}.get(self.key.split(".")[0], self.key.split(".")[0])

    @property
    def designation(self) -> str:
        """``ISO 4762 M4 x 16`` (or an empty string without a thread)."""
        return f"ISO 4762 {self.thread.name} x {self.length}" if self.thread and self.length else ""


def choose_screw(key: str, hole_key: str, named: str, count: int, hole: float, oversize: float,
                 grip: float) -> ScrewChoice:
    """The socket head cap screw of a hole set (see the module notes for the rules).

    Args:
        key: config key of the thread; named: its value (``"auto"`` or a name of :data:`THREADS`).
        hole_key: config key of the hole diameter; hole: its value (mm); count: holes.
        oversize: printed over-size per side (mm; 0 for a part that is not printed).
        grip: part thickness the screw passes (mm).
    """
    as_made = hole - 2.0 * oversize
    shrink = f" (prints about {as_made:.2f} mm: print.oversize {oversize:g} mm per side)" if oversize else ""
    if named == "auto":
        fits = [t for t in THREADS.values() if t.hole_medium <= as_made + 1e-9]
        if not fits:
            smallest = next(iter(THREADS.values()))
            return ScrewChoice(key, hole_key, count, hole, as_made, grip, None, None,
                               f"no ISO metric screw fits {hole_key} = {hole:g} mm{shrink}: {smallest.name} needs "
                               f"{smallest.hole_medium:g} mm (ISO 273 medium)")
        thread = fits[-1]
    else:
        thread = THREADS[named]
        if thread.hole_fine > as_made + 1e-9:
            need = thread.hole_fine + 2.0 * oversize
            return ScrewChoice(key, hole_key, count, hole, as_made, grip, thread, None,
                               f"{key} = {named} needs a clearance hole of at least {thread.hole_fine:g} mm (ISO 273 "
                               f"fine); {hole_key} = {hole:g} mm is too small{shrink}: draw it at least "
                               f"{math.ceil(need * 10 - 1e-9) / 10:g} mm")
    return ScrewChoice(key, hole_key, count, hole, as_made, grip, thread,
                       iso4762_length(grip + ENGAGEMENT * thread.diameter), None)
