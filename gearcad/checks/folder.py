"""``gearcad check DIR``: the checks of a written build folder that need no solids, against the design.

The expectations come from the design in report.json's ``inputs`` (rebuilt with
:func:`gearcad.config.design_from_dict`), not from the figures the build reported:
tooth counts of the toothed sections, and the toothed outlines themselves from
the DXF files, which are checked on their own first (every outline a closed
chain of entities). Every file is read by a reader other than its writer; a file
that cannot be read is a :class:`~gearcad.errors.CheckError` naming it.

* :func:`read_checked`: any reader's exception becomes a check failure naming the file.
* :func:`dxf_loops`: the DXF's entities must chain end to end into closed loops
  (a missing entity leaves two open ends); returned densely sampled.
* :func:`vertices_on_outline`: every STL/3MF vertex of a toothed part from its
  root region outward (over the toothed face width) lies on the DXF's loops
  within the mesh chord tolerance (a vertex moved by 0.2 mm is 0.2 mm off).
* :func:`design_volumes`: the volumes the files must hold, recomputed from the design's 2D profiles
  (the chain run again, the tooth outlines' areas by the shoelace formula, the cup by Pappus), with
  the bound the B-rep's sketch approximation allows; report.json's figures are checked against them,
  never used as the expectation.

Units: mm.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from scipy.spatial import cKDTree

from gearcad.checks import CheckError, require
from gearcad.checks.limits import STEP_REL_VOLUME
from gearcad.design import DriveDesign
from gearcad.dimensions import HAT_FLANGE_RING_WIDTH
from gearcad.geometry.chain import ProfileSet, compute_profiles
from gearcad.geometry.curves import Profile, offset_profile, rotate

__all__ = ["ExpectedVolume", "FolderVolumes", "design_volumes", "dxf_loops", "read_checked", "vertices_on_outline"]

T = TypeVar("T")
JOIN = 1e-6  # mm: DXF entity ends that belong together (the writer writes shared end points)


@dataclass(frozen=True)
class ExpectedVolume:
    """A part's volume from the design's profiles (mm^3) and how far its B-rep may be off it (mm^3).

    ``tolerance`` is the toothed outline's perimeter times the sketch tolerance times the toothed
    width (the B-rep's curves lie within the sketch tolerance of the profile), plus 1e-9 relative.
    """

    volume_mm3: float
    tolerance_mm3: float

    def check(self, name: str, volume: float) -> None:
        off = volume - self.volume_mm3
        require(abs(off) <= self.tolerance_mm3,
                f"{name}: volume {volume:.6f} mm^3 differs from the design's {self.volume_mm3:.6f} mm^3 by "
                f"{off:+.6f} mm^3 (allowed {self.tolerance_mm3:.6f}; recomputed from the profiles)")


def _toothed_area(profile: Profile, teeth: int, clearance: float) -> tuple[float, float]:
    """Area inside a toothed outline and its perimeter (mm^2, mm): ``teeth`` copies of the profile, offset
    ``clearance`` mm into the material as the parts are (the print clearance), densely sampled (shoelace)."""
    prof = offset_profile(profile, -clearance) if clearance else profile
    pts = prof.sample(6000).points[:-1]
    ring = np.vstack([rotate(pts, -k * 2 * math.pi / teeth) for k in range(teeth)])
    x, y = ring[:, 0], ring[:, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    perimeter = float(np.sum(np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)))
    return area, perimeter


def _revolved(points: list[tuple[float, float]]) -> float:
    """Volume of the closed (r, z) polygon revolved about the axis (Pappus: 2 pi r_centroid A), mm^3."""
    r, z = np.array(points).T
    cross = r * np.roll(z, -1) - np.roll(r, -1) * z
    area = 0.5 * cross.sum()
    r_bar = float(((r + np.roll(r, -1)) * cross).sum() / (6.0 * area))
    return 2.0 * math.pi * r_bar * abs(float(area))


def _cup_volume(design: DriveDesign) -> float:
    """The flexspline below its rim: the revolved (r, z) section, its fillet spandrel, less the bolt holes."""
    f = design.dimensions.flexspline
    rb, ro, top, td, tb = f.rim_bore_radius, f.wall_outer_radius, f.length - f.face_width, f.diaphragm_thickness, \
        f.boss_thickness
    spandrel = f.diaphragm_fillet ** 2 * (1 - math.pi / 4)
    from_corner = f.diaphragm_fillet * (10 - 3 * math.pi) / (12 - 3 * math.pi)  # its centroid off the wall
    if f.type == "cup":
        rh, rs = f.bore_diameter / 2, f.boss_diameter / 2
        section = [(rh, 0.0), (ro, 0.0), (ro, top), (rb, top), (rb, td), (rs, td), (rs, tb), (rh, tb)]
        fillet_radius = rb - from_corner
    else:
        rf = f.boss_diameter / 2
        rring = rf - HAT_FLANGE_RING_WIDTH * 2 * design.flexspline_pitch_radius
        section = [(rb, 0.0), (rf, 0.0), (rf, tb), (rring, tb), (rring, td), (ro, td), (ro, top), (rb, top)]
        fillet_radius = ro + from_corner
    holes = f.bolt_holes * math.pi * (f.bolt_hole_diameter / 2) ** 2 * tb
    return _revolved(section) + 2 * math.pi * fillet_radius * spandrel - holes


def design_volumes(design: DriveDesign, ps: ProfileSet) -> dict[str, ExpectedVolume]:
    """The volumes of the flexspline, rigid spline and cutter from the design's profiles (mm^3).

    The wave generator is not among them (its shape is not a tooth profile); its files are checked
    against report.json's B-rep volume.
    """
    rel = 1e-9
    tol = design.export.sketch_tolerance * design.module
    f, rg, cu = design.dimensions.flexspline, design.dimensions.rigid, design.dimensions.cutter
    out: dict[str, ExpectedVolume] = {}
    area, perimeter = _toothed_area(ps.flexspline, design.z_f, f.print_clearance)
    rim = (area - math.pi * f.rim_bore_radius ** 2) * f.face_width
    volume = rim + _cup_volume(design)
    out["flexspline"] = ExpectedVolume(volume, perimeter * tol * f.face_width + rel * volume)
    space = ps.rigid_fitted if rg.profile == "fitted" else ps.rigid_theoretical
    area, perimeter = _toothed_area(space, design.z_c, rg.print_clearance)
    volume = (math.pi * (rg.outer_diameter / 2) ** 2 - area
              - rg.bolt_holes * math.pi * (rg.bolt_hole_diameter / 2) ** 2) * rg.width
    out["rigid_spline"] = ExpectedVolume(volume, perimeter * tol * rg.width + rel * volume)
    area, perimeter = _toothed_area(ps.cutter, design.cutter_teeth, cu.print_clearance)
    volume = (area - math.pi * (cu.bore_diameter / 2) ** 2) * cu.face_width
    out["pinion_cutter"] = ExpectedVolume(volume, perimeter * tol * cu.face_width + rel * volume)
    return out


@dataclass(frozen=True)
class FolderVolumes:
    """The volume each part's files must hold in ``gearcad check``.

    Recomputed from the design's profiles (:func:`design_volumes`) where that can be done; the others
    (the wave generator, the deformed flexspline) take report.json's B-rep volume, held to STEP_REL_VOLUME.
    """

    expected: dict[str, ExpectedVolume]
    reported: dict[str, float]

    @classmethod
    def of(cls, design: DriveDesign, report: dict[str, Any]) -> FolderVolumes:
        """The chain run again for ``design`` (the allowance searched again where it is ``auto``)."""
        reported = {name: float(part["volume_mm3"]) for name, part in report["parts"].items()}
        if "volume_mm3" in report.get("deformed", {}):
            reported["flexspline_deformed"] = float(report["deformed"]["volume_mm3"])
        return cls(design_volumes(design, compute_profiles(design)), reported)

    def volume(self, *names: str) -> float:
        """The volume of these parts together (mm^3)."""
        return sum(self.expected[n].volume_mm3 if n in self.expected else self.reported[n] for n in names)

    def source(self, name: str) -> str:
        """Where :meth:`volume` of ``name`` comes from, for messages."""
        return "the design's volume (from its profiles)" if name in self.expected else "report.json's B-rep volume"

    def tolerance(self, *names: str) -> float:
        """How far a STEP file of these parts together may be off :meth:`volume` (mm^3)."""
        return sum(self.expected[n].tolerance_mm3 if n in self.expected else STEP_REL_VOLUME * self.reported[n]
                   for n in names)

    def check_report(self, path: Path) -> None:
        """report.json's part volumes agree with the design's (an edited report is caught as well)."""
        for name, exp in self.expected.items():
            exp.check(f"{path}: parts.{name}.volume_mm3", self.reported[name])


def read_checked(path: Path, what: str, reader: Callable[[], T]) -> T:
    """``reader()``; any exception but a check failure becomes one naming ``path``."""
    try:
        return reader()
    except CheckError:
        raise
    except Exception as exc:  # every reader has its own exception types
        raise CheckError(f"{path}: not a readable {what} ({type(exc).__name__}: {exc})") from exc


def _entity_points(e, spacing: float) -> np.ndarray:
    kind = e.dxftype()
    if kind == "LINE":
        a, b = np.array(e.dxf.start)[:2], np.array(e.dxf.end)[:2]
        n = max(2, math.ceil(np.linalg.norm(b - a) / spacing) + 1)
        return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    if kind in ("CIRCLE", "ARC"):
        c, r = np.array(e.dxf.center)[:2], float(e.dxf.radius)
        a0 = math.radians(e.dxf.start_angle) if kind == "ARC" else 0.0
        span = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360.0) if kind == "ARC" else 2 * math.pi
        n = max(2, math.ceil(span * r / spacing) + 1)
        t = a0 + np.linspace(0.0, span, n)
        return c + r * np.column_stack([np.cos(t), np.sin(t)])
    if kind == "SPLINE":
        tool = e.construction_tool()
        coarse = np.array([tuple(p)[:2] for p in tool.points(np.linspace(0, tool.max_t, 50))])
        length = float(np.sum(np.linalg.norm(np.diff(coarse, axis=0), axis=1)))
        n = max(2, math.ceil(length / spacing) + 1)
        return np.array([tuple(p)[:2] for p in tool.points(np.linspace(0, tool.max_t, n))])
    raise CheckError(f"unexpected DXF entity {kind}")


def dxf_loops(path: Path, spacing: float = 0.01) -> tuple[list[np.ndarray], np.ndarray]:
    """A DXF outline as dense points (``spacing`` mm apart at most): its full circles, and the points of all
    other entities, which must chain end to end into closed loops (the toothed outline).

    Raises:
        CheckError: the file cannot be read, or an entity end meets no other end (an outline is open).
    """
    import ezdxf  # heavy optional reader, only for DXF

    doc = read_checked(path, "DXF file", lambda: ezdxf.readfile(str(path)))
    pieces = [(e, _entity_points(e, spacing)) for e in doc.modelspace()]
    require(bool(pieces), f"{path}: no entities")
    closed = [p for e, p in pieces if e.dxftype() == "CIRCLE"]
    open_ = [p for e, p in pieces if e.dxftype() != "CIRCLE"]
    ends = np.array([q for p in open_ for q in (p[0], p[-1])]).reshape(-1, 2)
    if len(ends):
        tree = cKDTree(ends)
        partners = np.array([len(tree.query_ball_point(q, JOIN)) for q in ends])
        lonely = np.nonzero(partners < 2)[0]
        if len(lonely):
            raise CheckError(f"{path}: the outline is open at {len(lonely)} entity end(s), first at "
                             f"({ends[lonely[0], 0]:.4f}, {ends[lonely[0], 1]:.4f}) mm (an entity is missing)")
    return closed, (np.vstack(open_) if open_ else np.zeros((0, 2)))


def vertices_on_outline(name: str, vertices: np.ndarray, loops: list[np.ndarray], band: tuple[float, float],
                        z_range: tuple[float, float], tolerance: float,
                        faces: np.ndarray | None = None) -> dict[str, Any]:
    """Every vertex with radius in ``band`` and height in ``z_range`` lies within ``tolerance`` of the outline.

    With ``faces``, only vertices of a side wall are held to it (a vertex with an adjacent
    triangle that is not horizontal): the mesher may add nodes inside a planar end face.

    The outline is the DXF's loops (dense points: a point's distance to the
    nearest sample overstates its distance to the curve by at most half the
    sample spacing, which ``tolerance`` must include).
    """
    v = np.asarray(vertices, dtype=float)
    r = np.hypot(v[:, 0], v[:, 1])
    sel = (r >= band[0]) & (r <= band[1]) & (v[:, 2] >= z_range[0] - 1e-6) & (v[:, 2] <= z_range[1] + 1e-6)
    if faces is not None:
        f = np.asarray(faces, dtype=np.int64)
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        wall = np.abs(n[:, 2]) < 0.999 * np.linalg.norm(n, axis=1)
        on_wall = np.zeros(len(v), dtype=bool)
        on_wall[f[wall].ravel()] = True
        sel &= on_wall
    require(sel.any(), f"{name}: no mesh vertex in the toothed band r = {band[0]:.3f}..{band[1]:.3f} mm")
    dist, _ = cKDTree(np.vstack(loops)).query(v[sel, :2])
    worst = int(np.argmax(dist))
    require(dist[worst] <= tolerance,
            f"{name}: a mesh vertex at ({v[sel][worst, 0]:.4f}, {v[sel][worst, 1]:.4f}, {v[sel][worst, 2]:.4f}) mm "
            f"is {dist[worst]:.4f} mm off the DXF outline (allowed {tolerance:.4f} mm)")
    return {"vertices_checked": int(sel.sum()), "max_distance_mm": float(dist[worst])}
