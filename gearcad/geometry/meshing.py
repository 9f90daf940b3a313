"""2D meshing analysis of the deformed flexspline against the rigid spline.

At a wave-generator angle ``omega`` (relative to the rigid spline, see
:mod:`gearcad.geometry.kinematics`) every flexspline tooth is placed by the
deformation model. Each tooth that reaches into the rigid spline's tooth ring
is compared with the tooth space it sits in.

Definitions
-----------
* **Circumferential backlash** of a flank: the angle the flexspline tooth can
  turn about the rigid-spline centre before that flank touches the rigid
  spline, times the rigid pitch radius (mm on the pitch circle). It is the
  minimum over the flank of ``theta_rigid(r) - theta_flex(r)`` (polar angles
  at equal radius), evaluated at every flank sample inside the rigid tooth
  ring and exactly at the rigid tip circle (the rigid tooth's tip corner).
  Negative values are overlaps (interference). The tooth's backlash is the
  smaller of its two flanks; a tooth is **in contact** when that is at most
  the contact tolerance. A normal (shortest-distance) clearance is about
  ``cos(pressure angle)`` times the circumferential one; the polygon distance
  of the tightest touching tooth is reported too (``normal_clearance_mm``).
* **Radial clearances**: flexspline tip to rigid root circle, rigid tip circle
  to flexspline root land (the root land's highest posed point).
* **Interference**: a tooth whose backlash or radial clearance is below
  ``-interference_tolerance`` (overlaps shallower than that are contact within
  the measurement's resolution). Its **interference area** is the polygon
  overlap (shapely) of the posed tooth with the rigid-spline material.
* **Conjugate zones**: for each flexspline segment label the range of tooth
  phases (angle from the major axis) over which it holds the contact point.
  Labels of a hobbed flexspline name the hob segment that cut the point.

Cup coning: a cup flexspline is held round by its diaphragm, so the rim's
deformation grows linearly with the axial distance ``z`` from the diaphragm:
``w(z) = w0 * z / L`` with ``L`` the cup length, diaphragm to the open end.
The nominal ``w0`` is reached at the front face (the open end, ``z = L``);
with face width ``b`` the analysed sections are front ``z = L``, middle
``z = L - b/2`` and rear ``z = L - b``; every displacement (``w``, ``v``,
``mu``) scales by ``s = z / L <= 1``. The rigid spline is the same in every
section. (Putting ``w0`` at the middle of the face instead drives the front
section ``b / 2L`` deeper: with the default cup that is +9 % of ``w0`` and
an overlap of ~0.06 mm on the default design, see the meshing tests.)

A full meshing cycle is one rigid pitch of wave-generator angle: after
``omega = 2 pi / z_c`` the picture repeats with every tooth moved on by one.

Units: mm, rad (``_deg`` in keys means degrees).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely

from gearcad.design import DriveDesign
from gearcad.errors import DesignError
from gearcad.geometry.curves import Profile, polar_angle, rotate, wrap_angle
from gearcad.geometry.kinematics import Deformation, deformation_for_design, tooth_phase, tooth_poses

__all__ = [
    "CupSection",
    "CupSections",
    "Interference",
    "MeshingAnalysis",
    "MeshingModel",
    "NormalClearance",
    "Placement",
    "SectionSummary",
    "SweepResult",
    "analyse_drive",
    "analyse_meshing",
    "analyse_sections",
    "drive_meshing_model",
    "min_backlash_bound",
    "min_backlash_estimate",
    "summarise",
]


@dataclass(frozen=True)
class CupSections:
    """Axial sections of a cup flexspline: deformation scale ``s = z / L`` per section.

    Args:
        cup_length: diaphragm to the open end (mm); the front face gets ``w = w0``.
        face_width: toothed face width (mm), ending at the open end.
    """

    cup_length: float
    face_width: float

    @classmethod
    def default(cls, pitch_diameter: float) -> CupSections:
        """A typical cup: ``L = 0.8 d`` and ``b = 0.15 d`` (d the flexspline pitch diameter)."""
        return cls(0.8 * pitch_diameter, 0.15 * pitch_diameter)

    def sections(self) -> list[CupSection]:
        """The rear, middle and front sections."""
        L, b = self.cup_length, self.face_width
        return [CupSection(name, z, z / L) for name, z in (("rear", L - b), ("middle", L - b / 2), ("front", L))]


@dataclass(frozen=True)
class CupSection:
    """One analysed axial section: ``z`` from the diaphragm (mm) and its deformation scale ``z / L``."""

    name: str
    z: float
    scale: float


MIN_SEGMENT_SAMPLES = 24


def _left_flank(profile: Profile, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Points and labels of the left half's flank segments (no lands), end points included, in order."""
    half = profile.segments[: len(profile.segments) // 2]
    flank = [s for s in half if s.label != "land" and s.length() > 0]
    total = sum(s.length() for s in flank)
    pts: list[np.ndarray] = []
    labs: list[np.ndarray] = []
    for seg in flank:
        # at least MIN_SEGMENT_SAMPLES on every segment: a 0.1 m tip-edge rounding is 3 % of the flank and
        # would get 6 of 160 samples by length, too few to place a contact on it
        n = max(MIN_SEGMENT_SAMPLES, int(np.ceil(samples * seg.length() / total)) + 1)
        p, _ = seg.evaluate(np.linspace(0.0, 1.0, n))
        if pts:
            p = p[1:]
        pts.append(p)
        labs.append(np.full(len(p), seg.label, dtype=object))
    return np.vstack(pts), np.concatenate(labs)


@dataclass
class MeshingModel:
    """What the analysis needs: the tooth, the tooth space, the motion.

    Args:
        flexspline: the whole flexspline tooth (gear frame, tooth on +y).
        rigid: the whole rigid tooth space (rigid frame, space on +y).
        deformation: neutral-line model (the design section's).
        z_f, z_c: tooth counts.
        rigid_pitch_radius: radius at which circumferential backlash is expressed.
        samples: samples per flank.
        center_offset: the flexspline's (wave generator's) axis off the rigid spline's, in the
            rigid frame (mm): assembly eccentricity, for tolerance studies.
        pitch_error: per flexspline tooth, the error of its angular place on the undeformed
            flexspline (rad, ``(z_f,)``), for tolerance studies.
    """

    flexspline: Profile
    rigid: Profile
    deformation: Deformation
    z_f: int
    z_c: int
    rigid_pitch_radius: float
    rigid_name: str = "rigid_fitted"
    waves: int = 2
    labels_refer_to: str = "hob segment that generated the flexspline point"
    samples: int = 160
    center_offset: tuple[float, float] = (0.0, 0.0)
    pitch_error: np.ndarray | None = None

    def __post_init__(self):
        self.flank, self.flank_labels = _left_flank(self.flexspline, self.samples)
        r = np.hypot(self.flank[:, 0], self.flank[:, 1])
        if not np.all(np.diff(r) > 0):
            order = np.argsort(r)
            self.flank, self.flank_labels = self.flank[order], self.flank_labels[order]
        lands = [s for s in self.flexspline.segments if s.label == "land"]
        land_pts = np.vstack([s.evaluate(np.linspace(0.0, 1.0, 24))[0] for s in lands])
        rr = np.hypot(land_pts[:, 0], land_pts[:, 1])
        mid = 0.5 * (rr.min() + rr.max())
        self.tip_land = land_pts[rr > mid]
        self.root_land = land_pts[rr < mid]
        self.tooth_outline = self.flexspline.sample(4 * self.samples).points
        pts, labs = _left_flank(self.rigid, 4 * self.samples)
        r_tab = np.hypot(pts[:, 0], pts[:, 1])
        order = np.argsort(r_tab, kind="stable")
        self.rigid_r = r_tab[order]
        self.rigid_theta = polar_angle(pts[order])
        self.rigid_labels = labs[order]
        rs = self.rigid.sample(4 * self.samples)
        rall = np.hypot(rs.points[:, 0], rs.points[:, 1])
        self.r_tip = float(rall.min())
        self.r_root = float(rall.max())
        self.rigid_outline = rs.points
        self._rigid_material = None

    # ------------------------------------------------------------------
    @property
    def pitch_angle(self) -> float:
        return 2.0 * np.pi / self.z_c

    def rigid_material(self) -> shapely.Polygon:
        """Rigid-spline material around space 0: three spaces and the ring behind them."""
        if self._rigid_material is None:
            chain = np.vstack([rotate(self.rigid_outline, k * self.pitch_angle) for k in (1, 0, -1)])
            a0 = np.arctan2(chain[0, 1], chain[0, 0])
            a1 = np.arctan2(chain[-1, 1], chain[-1, 0])
            t = np.linspace(a1, a0, 100)
            back = (self.r_root + 2.0 * (self.r_root - self.r_tip)) * np.column_stack([np.cos(t), np.sin(t)])
            self._rigid_material = shapely.Polygon(np.vstack([chain, back]))
        return self._rigid_material

    def tooth_polygon_coords(self) -> np.ndarray:
        """Closed tooth outline reaching down past the root land (tooth frame)."""
        o = self.tooth_outline
        depth = 2.0 * (self.r_root - self.r_tip)
        ends = [o[-1] * (1 - depth / np.hypot(*o[-1])), o[0] * (1 - depth / np.hypot(*o[0]))]
        return np.vstack([o, ends])

    def with_deformation(self, deformation: Deformation) -> MeshingModel:
        m = MeshingModel.__new__(MeshingModel)
        m.__dict__.update(self.__dict__)
        m.deformation = deformation
        return m


@dataclass(frozen=True)
class NormalClearance:
    """Shortest (polygon) distance of the tightest touching tooth to the rigid spline.

    Attributes:
        tooth: flexspline tooth index; omega: wave-generator angle (rad).
        backlash: its circumferential backlash (mm); distance: polygon distance (mm);
        overlap_area: polygon overlap (mm^2, 0 unless it overlaps within the tolerance).
    """

    tooth: int
    omega: float
    backlash: float
    distance: float
    overlap_area: float


@dataclass
class SweepResult:
    """Per (wave-generator angle, tooth) results; NaN where the tooth is out of mesh."""

    omega: np.ndarray  # (A,)
    phase: np.ndarray  # (A, Z) tooth phase from the major axis, wrapped to (-pi, pi]
    backlash_left: np.ndarray  # (A, Z) mm at the rigid pitch circle
    backlash_right: np.ndarray
    tip_clearance: np.ndarray  # (A, Z) mm, NaN out of mesh
    root_clearance: np.ndarray
    area: np.ndarray  # (A, Z) mm^2, 0 where not interfering
    contact_label: np.ndarray  # (A, Z) object: flexspline label at the tightest point, "" if not in contact
    rigid_label: np.ndarray
    contact_tolerance: float
    normal_clearance: NormalClearance | None = None
    waves: int = 2

    @property
    def from_major_axis(self) -> np.ndarray:
        """Tooth phase from the nearest major axis (rad), in (-pi/waves, pi/waves]."""
        return wrap_angle(self.phase * self.waves) / self.waves

    @property
    def backlash(self) -> np.ndarray:
        """Smaller of the two flanks (mm)."""
        return np.fmin(self.backlash_left, self.backlash_right)

    @property
    def in_contact(self) -> np.ndarray:
        b = self.backlash
        return np.isfinite(b) & (b <= self.contact_tolerance)

    @property
    def interfering(self) -> np.ndarray:
        return self.area > 0


def _twice_dot(q: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """``2 q.p`` (E, W) of placement vectors ``q`` (E, 2) and points ``(px, py)``, (W,) or (E, W)."""
    out = (2.0 * q[:, 0:1]) * px
    out += (2.0 * q[:, 1:2]) * py
    return out


@dataclass(frozen=True)
class _Frames:
    """Placements ``X = R(angle) p + offset`` written for cheap radii and polar angles of many points.

    With ``q = R(-angle) offset``: ``|X|^2 = |p|^2 + |offset|^2 + 2 q.p`` and
    ``polar_angle(X) = angle + polar_angle(p + q)``, so the rigid-frame points themselves are never formed.
    ``2 q.p`` for all placements and points is two broadcast products, not a matrix product: numpy hands
    ``q @ p.T`` to the threaded BLAS, whose extra threads (spinning between the many small products)
    cost about half as much CPU again as the analysis itself on an idle machine, for no gain in wall time.
    """

    angle: np.ndarray  # (E,)
    offset: np.ndarray  # (E, 2)
    q: np.ndarray  # (E, 2)
    offset_sq: np.ndarray  # (E,)

    @classmethod
    def of(cls, angle: np.ndarray, offset: np.ndarray) -> _Frames:
        c, s = np.cos(angle), np.sin(angle)
        q = np.column_stack([c * offset[:, 0] + s * offset[:, 1], -s * offset[:, 0] + c * offset[:, 1]])
        return cls(angle, offset, q, np.einsum("ij,ij->i", offset, offset))

    def radii_sq(self, pts: np.ndarray, rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """``|X|^2`` of tooth-frame points at placements ``rows``: ``pts[idx]`` with ``idx`` (W,) the same
        samples for every placement, or (len(rows), W) samples per placement."""
        px, py = pts[idx, 0], pts[idx, 1]
        out = _twice_dot(self.q[rows], px, py)
        out += px * px + py * py
        out += self.offset_sq[rows, None]
        return out

    def max_radius(self, pts: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Largest ``|X|`` over tooth-frame points ``pts`` (n, 2) at each placement of ``rows``.

        Points on one circle about the tooth frame's origin (the lands) need no search: the farthest
        is the one whose direction is nearest that of ``q``, so only its angular neighbours are measured.
        """
        pp = np.einsum("ij,ij->i", pts, pts)
        q = self.q[rows]
        if np.ptp(pp) <= 1e-12 * pp.max():
            ang = np.arctan2(pts[:, 1], pts[:, 0])
            order = np.argsort(ang)
            k = np.searchsorted(ang[order], np.arctan2(q[:, 1], q[:, 0]))
            cand = order[np.stack([k - 1, np.minimum(k, len(pts) - 1), np.zeros_like(k), np.full_like(k, len(pts) - 1)],
                                  axis=1) % len(pts)]
            r2 = (2.0 * (q[:, 0:1] * pts[cand, 0] + q[:, 1:2] * pts[cand, 1]) + pp[cand]).max(axis=1)
        else:
            r2 = (_twice_dot(q, pts[:, 0], pts[:, 1]) + pp[None, :]).max(axis=1)
        return np.sqrt(np.maximum(r2 + self.offset_sq[rows], 0.0))

    def polar_angles(self, pts: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Polar angle (from +y) of point ``pts[cols[k]]`` at placement ``rows[k]``, for every k."""
        q = self.q[rows]
        return self.angle[rows] + np.arctan2(-(pts[cols, 0] + q[:, 0]), pts[cols, 1] + q[:, 1])

    def place(self, pts: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Rigid-frame points (len(rows), n, 2) (for the polygon checks)."""
        ca, sa = np.cos(self.angle[rows])[:, None], np.sin(self.angle[rows])[:, None]
        o = self.offset[rows]
        return np.stack([ca * pts[:, 0] - sa * pts[:, 1] + o[:, 0:1],
                         sa * pts[:, 0] + ca * pts[:, 1] + o[:, 1:2]], axis=-1)

    def subset(self, rows: np.ndarray) -> _Frames:
        """The placements ``rows`` only."""
        return _Frames(self.angle[rows], self.offset[rows], self.q[rows], self.offset_sq[rows])


# Placements whose poses relative to their tooth spaces agree to this (rad, and mm for the offset) are measured
# once: the gap differs by at most ~ r * 1e-10 mm between them, far below every tolerance of the analysis.
_SAME_POSE = 1e-10


def _distinct_placements(frames: _Frames, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Representative placements and, per placement, the index of its representative among them.

    Every measured figure of a placement is a function of its pose relative to the tooth space it sits
    in (``frames``). With ``waves`` symmetric waves and ``z_f`` and ``z_c - z_f`` multiples of ``waves``,
    the teeth ``2 pi / waves`` of phase apart sit in identical poses (half the placements of the usual
    two-wave drive): those are measured once. The representative of a group is the placement of the
    smallest ``|phase|``, so that a representative's mirror image (phase ``-phi``, see
    :func:`_mirror_rows`) is a representative too. Placements that only happen to agree (a tolerance
    sample's pitch errors, a centre offset) are merged all the same, which is exact to ``_SAME_POSE``.
    """
    key = np.round(np.column_stack([frames.angle, frames.q]) / _SAME_POSE).astype(np.int64)
    order = np.lexsort((np.abs(phase), key[:, 2], key[:, 1], key[:, 0]))
    ranked = key[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(ranked[1:] != ranked[:-1], axis=1)
    group = np.cumsum(first) - 1
    reps = order[first]
    inverse = np.empty(len(order), dtype=np.int64)
    inverse[order] = group
    # representatives in placement order (the measured arrays then follow the placements' order)
    by_place = np.argsort(reps, kind="stable")
    rank = np.empty_like(by_place)
    rank[by_place] = np.arange(len(by_place))
    return reps[by_place], rank[inverse]


@dataclass(frozen=True)
class _FlankGap:
    """One flank's tightest point per placement (see :func:`_flank_gaps`)."""

    gap: np.ndarray  # (E,) mm, NaN where the flank does not reach into the ring
    flex_label: np.ndarray  # (E,) object
    rigid_label: np.ndarray
    sample: np.ndarray  # (E,) flank sample of the smallest ring gap
    ring_gaps: np.ndarray  # (E, W) rad at the measured samples, inf outside the ring
    crossing: np.ndarray  # (E,) first sample at or beyond the rigid tip circle where the flank crosses it, -1: none


def _flank_gaps(model: MeshingModel, frames: _Frames, idx: np.ndarray, side: float, rows: np.ndarray,
                corner_idx: np.ndarray | None = None) -> _FlankGap:
    """Circumferential gap (mm) of one flank at placements ``rows``, measured at flank samples ``idx``.

    The gap is the smallest ``theta_rigid(r) - theta(r)`` over the samples inside the rigid tooth ring
    and at the rigid tip circle (the tooth's tip corner, interpolated between the samples that
    straddle it), times the rigid pitch radius. The right flank (``side = -1``) is mirrored onto the
    left. ``idx`` are ascending sample indices, (W,) for every placement or (E, W) per placement;
    ``corner_idx`` (E, W') the samples searched for the tip-circle crossing (default ``idx``).
    """
    pts = model.flank * np.array([side, 1.0])
    rt, rr = model.r_tip, model.r_root
    e = np.arange(len(rows))
    r2 = frames.radii_sq(pts, rows, idx)
    e_in, k_in = np.nonzero((r2 >= rt * rt) & (r2 <= rr * rr))
    s_in = idx[k_in] if idx.ndim == 1 else idx[e_in, k_in]
    gap = np.full(r2.shape, np.inf)
    th_in = side * frames.polar_angles(pts, rows[e_in], s_in)
    gap[e_in, k_in] = np.interp(np.sqrt(r2[e_in, k_in]), model.rigid_r, model.rigid_theta) - th_in
    j = np.argmin(gap, axis=1)
    g = gap[e, j]
    sample = idx[j] if idx.ndim == 1 else idx[e, j]
    # exactly at the rigid tip circle: the rigid tooth's tip corner against the flank
    if corner_idx is None:
        ci, rc2 = (np.broadcast_to(idx, r2.shape) if idx.ndim == 1 else idx), r2
    else:
        ci, rc2 = corner_idx, frames.radii_sq(pts, rows, corner_idx)
    k1 = np.clip((rc2 < rt * rt).sum(axis=1), 1, rc2.shape[1] - 1)
    ec = np.nonzero((rc2[e, k1 - 1] < rt * rt) & (rc2[e, k1] >= rt * rt))[0]
    corner = np.full(len(rows), np.inf)
    crossing = np.full(len(rows), -1)
    if len(ec):
        i0, i1 = ci[ec, k1[ec] - 1], ci[ec, k1[ec]]
        r0, r1 = np.sqrt(rc2[ec, k1[ec] - 1]), np.sqrt(rc2[ec, k1[ec]])
        t0 = side * frames.polar_angles(pts, rows[ec], i0)
        t1 = side * frames.polar_angles(pts, rows[ec], i1)
        corner[ec] = model.rigid_theta[0] - (t0 + (t1 - t0) * (rt - r0) / (r1 - r0))
        crossing[ec] = i1
    use_corner = corner < g
    g = np.where(use_corner, corner, g)
    flex = np.where(use_corner, model.flank_labels[np.maximum(crossing, 0)], model.flank_labels[sample])
    k_rig = np.clip(np.searchsorted(model.rigid_r, np.sqrt(np.maximum(r2[e, j], 0.0))), 0, len(model.rigid_r) - 1)
    rig = np.where(use_corner, model.rigid_labels[0], model.rigid_labels[k_rig])
    g = g * model.rigid_pitch_radius
    g[~np.isfinite(g)] = np.nan
    return _FlankGap(g, flex, rig, sample, gap, crossing)


_DIPS = 2  # coarse local minima refined per flank


def _dips(gaps: np.ndarray, coarse: np.ndarray, step: int, count: int) -> np.ndarray:
    """Ascending sample indices (E, count * (2 step + 1)) around the ``count`` lowest local minima of
    the coarse gaps (E, len(coarse)) of each row: all samples between each minimum's coarse neighbours."""
    pad = np.pad(gaps, ((0, 0), (1, 1)), constant_values=np.inf)
    local = (gaps <= pad[:, :-2]) & (gaps <= pad[:, 2:])
    score = np.where(local, gaps, np.inf)
    count = min(count, gaps.shape[1])
    k = np.argpartition(score, count - 1, axis=1)[:, :count]
    last = len(coarse) - 1
    wins = [_windows(coarse[np.maximum(k[:, i] - 1, 0)], coarse[np.minimum(k[:, i] + 1, last)], 2 * step + 1)
            for i in range(count)]
    return np.sort(np.concatenate(wins, axis=1), axis=1)


def _windows(starts: np.ndarray, stops: np.ndarray, width: int) -> np.ndarray:
    """(E, width) ascending sample indices ``start .. stop`` per row, the last one repeated to fill."""
    return np.minimum(starts[:, None] + np.arange(width)[None, :], stops[:, None])


_Side = tuple[np.ndarray, np.ndarray, np.ndarray]  # gap (mm), flexspline label, rigid label per placement


def _mirror_rows(phase: np.ndarray, model: MeshingModel) -> np.ndarray:
    """Per placement, the placement at the opposite phase (-1: none, or the motion is not symmetric).

    For a deformation symmetric about the major axis (``rho`` even, ``theta`` and ``mu`` odd in the
    phase: every cosine series, the ellipse) and concentric axes, the pose relative to its tooth space
    at ``-phi`` is the mirror image of the pose at ``phi``, so the right flank at ``phi`` is the left
    flank at ``-phi`` (a per-tooth pitch error only moves the phases).
    """
    none = np.full(len(phase), -1)
    deformation = model.deformation
    if any(model.center_offset):
        return none
    probe = np.linspace(0.05, 3.1, 9)
    a, b = deformation.state(probe), deformation.state(-probe)
    tol = 1e-12 * deformation.r_m
    if not (np.allclose(a.rho, b.rho, rtol=0, atol=tol) and np.allclose(a.theta, -b.theta, rtol=0, atol=1e-12)
            and np.allclose(a.mu, -b.mu, rtol=0, atol=1e-12)):
        return none
    order = np.argsort(phase)
    ranked = phase[order]
    target = wrap_angle(-phase)
    pos = np.searchsorted(ranked, target)
    for cand in (np.clip(pos, 0, len(phase) - 1), np.clip(pos - 1, 0, len(phase) - 1)):
        hit = (none < 0) & (np.abs(ranked[cand] - target) < 1e-12)
        none[hit] = order[cand[hit]]
    return none


def _both_flanks(model: MeshingModel, frames: _Frames, phase: np.ndarray, contact_tolerance: float,
                 coarse_step: int) -> tuple[_Side, _Side]:
    """Left and right flank gaps of every placement: coarse, then refined where near contact.

    Every placement is first measured on every ``coarse_step``-th flank sample; those within
    ``contact_tolerance + 0.05 m`` of contact are measured again on all samples around the lowest
    coarse dips and the tip-circle crossing. Right flanks are the mirrored left flanks of the
    placements at the opposite phase where those exist (see :func:`_mirror_rows`).
    """
    n = len(model.flank)
    coarse = np.unique(np.r_[np.arange(0, n, coarse_step), n - 1])
    every = np.arange(len(phase))
    mirror = _mirror_rows(phase, model)
    direct = np.nonzero(mirror < 0)[0]
    jobs = ((1.0, every), (-1.0, direct))
    measured = [_flank_gaps(model, frames, coarse, side, rows) for side, rows in jobs]

    def assemble(parts: list[_FlankGap]) -> tuple[_Side, _Side]:
        lft = (parts[0].gap.copy(), parts[0].flex_label.copy(), parts[0].rigid_label.copy())
        rgt = tuple(np.where(mirror >= 0, x[np.maximum(mirror, 0)], x) for x in lft)
        for x, y in zip(rgt, (parts[1].gap, parts[1].flex_label, parts[1].rigid_label), strict=False):
            x[direct] = y
        return lft, rgt  # type: ignore[return-value]

    left, right = assemble(measured)
    m_equiv = 2.0 * model.rigid_pitch_radius / model.z_c
    near = np.nan_to_num(np.fmin(left[0], right[0]), nan=np.inf) < contact_tolerance + 0.05 * m_equiv
    if not near.any():
        return left, right
    # all samples between the coarse neighbours of the lowest coarse local minima and of the tip-circle
    # crossing (a flank can touch at two places: the gap along it has two or three dips)
    refined = []
    for (side, rows), cg in zip(jobs, measured, strict=False):
        sel = near[rows]
        around_min = _dips(cg.ring_gaps[sel], coarse, coarse_step, _DIPS)
        c = cg.crossing[sel]
        kc = np.searchsorted(coarse, np.where(c >= 0, c, coarse[-1]))
        around_corner = _windows(coarse[np.maximum(kc - 1, 0)], coarse[kc], coarse_step + 1)
        fg = _flank_gaps(model, frames, around_min, side, rows[sel], around_corner)
        out = _FlankGap(cg.gap.copy(), cg.flex_label.copy(), cg.rigid_label.copy(), cg.sample, cg.ring_gaps,
                        cg.crossing)
        out.gap[sel], out.flex_label[sel], out.rigid_label[sel] = fg.gap, fg.flex_label, fg.rigid_label
        refined.append(out)
    return assemble(refined)


def analyse_meshing(model: MeshingModel, omegas: np.ndarray, contact_tolerance: float,
                    interference_tolerance: float, coarse_step: int = 8) -> SweepResult:
    """Place every tooth at every wave-generator angle and measure backlash and interference.

    Args:
        model: tooth, tooth space and motion.
        omegas: wave-generator angles relative to the rigid spline (rad).
        contact_tolerance: a tooth whose backlash is at most this is in contact (mm).
        interference_tolerance: overlaps shallower than this are contact, not
            interference (mm); it must exceed the discretisation error
            (~1e-5 mm at the default sampling, second order in the samples).
        coarse_step: teeth are first measured on every ``coarse_step``-th flank
            sample; those within ``contact_tolerance + 0.05 m`` of contact are
            measured again on all samples. Far teeth keep the coarse value (an
            upper bound, off by at most a few um).

    Returns:
        Per (angle, tooth) backlash, clearances, interference areas and contact labels.

    Only teeth whose tip can reach the rigid tip circle are evaluated (a
    conservative radial filter); the rest are out of mesh (NaN).
    """
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    z_f = model.z_f
    phase = tooth_phase(omegas[:, None], np.arange(z_f)[None, :], z_f, model.z_c)  # (A, Z)
    if model.pitch_error is not None:
        phase = phase + np.asarray(model.pitch_error)[None, :]
    phase = wrap_angle(phase)
    shape = phase.shape
    bl, br, tipc, rootc = (np.full(shape, np.nan) for _ in range(4))
    area = np.zeros(shape)
    clab = np.full(shape, "", dtype=object)
    rlab = np.full(shape, "", dtype=object)
    depth_ring = model.r_root - model.r_tip

    # radial filter: in reach when the tip circle, moved out by w, passes the rigid tip circle
    r_tip_f = float(np.hypot(model.tip_land[:, 0], model.tip_land[:, 1]).max())
    engaged = model.deformation.state(phase).w + r_tip_f + 0.1 * depth_ring > model.r_tip
    ia, iz = np.nonzero(engaged)
    if len(ia) == 0:
        return SweepResult(omegas, phase, bl, br, tipc, rootc, area, clab, rlab, contact_tolerance, None, model.waves)
    P = tooth_poses(model.deformation, phase[ia, iz], omegas[ia], 0.0)
    if any(model.center_offset):
        P = replace(P, offset=P.offset + np.asarray(model.center_offset, dtype=float))
    # the rigid space each tooth sits in, and the pose relative to that space
    axis = P.apply(np.array([[0.0, model.deformation.r_m]]))[:, 0]
    turn = -np.round(polar_angle(axis) / model.pitch_angle) * model.pitch_angle
    all_frames = _Frames.of(wrap_angle(P.angle + turn), rotate(P.offset, turn))
    rt, rr_ = model.r_tip, model.r_root
    # measured once per distinct pose (see _distinct_placements), then given to every placement of that pose
    reps, of = _distinct_placements(all_frames, phase[ia, iz])
    frames = all_frames.subset(reps)
    every = np.arange(len(reps))

    left, right = _both_flanks(model, frames, phase[ia, iz][reps], contact_tolerance, coarse_step)
    gl, ll, rl = (x[of] for x in left)
    gr, lr, rrl = (x[of] for x in right)
    bl[ia, iz], br[ia, iz] = gl, gr
    tipc[ia, iz] = (rr_ - frames.max_radius(model.tip_land, every))[of]
    rootc[ia, iz] = (rt - frames.max_radius(model.root_land, every))[of]
    left_tight = np.nan_to_num(gl, nan=np.inf) <= np.nan_to_num(gr, nan=np.inf)
    gmin = np.fmin(gl, gr)
    contact = np.isfinite(gmin) & (gmin <= contact_tolerance)
    clab[ia[contact], iz[contact]] = np.where(left_tight, ll, lr)[contact]
    rlab[ia[contact], iz[contact]] = np.where(left_tight, rl, rrl)[contact]

    # interference: polygon overlap (shapely) of the teeth that overlap by more than the tolerance
    tol = interference_tolerance
    cand = (np.nan_to_num(gmin, nan=np.inf) < -tol) | (tipc[ia, iz] < -tol) | (rootc[ia, iz] < -tol)
    normal = None
    poly_local = model.tooth_polygon_coords()
    rigid = model.rigid_material()
    if cand.any():
        sel = np.nonzero(cand)[0]
        distinct, back = np.unique(of[sel], return_inverse=True)
        polys = shapely.polygons(frames.place(poly_local, distinct))
        area[ia[sel], iz[sel]] = shapely.area(shapely.intersection(polys, rigid))[back]
    touching = contact & ~cand
    if touching.any():
        # shortest distance of the tightest touching tooth (normal clearance, polygon exact)
        e = np.nonzero(touching)[0][np.argmin(gmin[touching])]
        poly = shapely.Polygon(all_frames.place(poly_local, np.array([e]))[0])
        normal = NormalClearance(int(iz[e]), float(omegas[ia[e]]), float(gmin[e]), float(shapely.distance(poly, rigid)),
                                 float(poly.intersection(rigid).area))
    return SweepResult(omegas, phase, bl, br, tipc, rootc, area, clab, rlab, contact_tolerance, normal, model.waves)


# ---------------------------------------------------------------------------
# Summaries


@dataclass(frozen=True)
class Placement:
    """Where in the cycle: wave-generator angle (rad), flexspline tooth, its angle from the major axis (rad)."""

    omega: float
    tooth: int
    from_major_axis: float


@dataclass(frozen=True)
class Interference:
    """The worst interfering tooth of a sweep: overlap area (mm^2), its backlash and tip clearance (mm)."""

    at: Placement
    area: float
    backlash: float
    tip_clearance: float


@dataclass(frozen=True)
class SectionSummary:
    """Figures of one cup section over one meshing cycle (mm, mm^2, rad).

    Attributes:
        min_backlash: smallest backlash of any tooth in mesh (NaN if none is in reach).
        teeth_in_contact, teeth_in_contact_max: fewest / most teeth in contact at one angle.
        contact_fraction: mean teeth in contact over the cycle / z_f.
        conjugate_zones: flexspline label -> (lowest, highest) angle from the major axis (rad)
            over which that segment holds the contact point.
    """

    section: CupSection
    max_interference: float
    interfering_teeth_max: int
    min_backlash: float
    min_backlash_at: Placement | None
    min_tip_clearance: float | None
    min_root_clearance: float | None
    teeth_in_contact: int
    teeth_in_contact_max: int
    contact_fraction: float
    conjugate_zones: dict[str, tuple[float, float]]
    normal_clearance: NormalClearance | None
    worst_interference: Interference | None


def _zones(res: SweepResult) -> dict[str, tuple[float, float]]:
    out: dict[str, tuple[float, float]] = {}
    ph = res.from_major_axis
    for lab in sorted({str(x) for x in res.contact_label.ravel() if x}):
        sel = res.contact_label == lab
        out[lab] = (float(ph[sel].min()), float(ph[sel].max()))
    return out


def _placement(res: SweepResult, a: int | np.integer, t: int | np.integer) -> Placement:
    return Placement(float(res.omega[a]), int(t), float(res.from_major_axis[a, t]))


def _finite_min(values: np.ndarray) -> float | None:
    return float(np.nanmin(values)) if np.isfinite(values).any() else None


def summarise(res: SweepResult, z_f: int, section: CupSection | None = None) -> SectionSummary:
    """Worst interference, minimum backlash, teeth in contact of one sweep (one section)."""
    b = res.backlash
    n_contact = res.in_contact.sum(axis=1)
    a, t = np.unravel_index(np.argmax(res.area), res.area.shape)
    worst_area = float(res.area[a, t])
    finite = np.isfinite(b)
    ib = np.unravel_index(np.nanargmin(np.where(finite, b, np.nan)), b.shape) if finite.any() else None
    worst = (Interference(_placement(res, a, t), worst_area, float(b[a, t]), float(res.tip_clearance[a, t]))
             if worst_area > 0 else None)
    return SectionSummary(
        section=section or CupSection("section", float("nan"), 1.0),
        max_interference=worst_area,
        interfering_teeth_max=int(res.interfering.sum(axis=1).max()),
        min_backlash=float(b[ib]) if ib else float("nan"),
        min_backlash_at=_placement(res, ib[0], ib[1]) if ib else None,
        min_tip_clearance=_finite_min(res.tip_clearance),
        min_root_clearance=_finite_min(res.root_clearance),
        teeth_in_contact=int(n_contact.min()),
        teeth_in_contact_max=int(n_contact.max()),
        contact_fraction=float(n_contact.mean() / z_f),
        conjugate_zones=_zones(res),
        normal_clearance=res.normal_clearance,
        worst_interference=worst,
    )


@dataclass(frozen=True)
class MeshingAnalysis:
    """The meshing analysis of a drive over one cycle in several cup sections (mm, mm^2, rad).

    ``sweeps`` holds the per (angle, tooth) arrays of each section, ``sections`` their summaries.
    The drive-level figures take a tooth as in contact when it touches in *any* section, since a
    coned flexspline meets the rigid spline where along the face width it fits tightest.
    """

    model: MeshingModel
    cup: CupSections
    sections: tuple[SectionSummary, ...]
    sweeps: dict[str, SweepResult]
    contact_tolerance: float
    interference_tolerance: float

    @property
    def omega(self) -> np.ndarray:
        """Wave-generator angles of the cycle (rad)."""
        return next(iter(self.sweeps.values())).omega

    @property
    def tightest(self) -> SectionSummary:
        """The section with the smallest backlash."""
        return min(self.sections, key=lambda s: s.min_backlash if np.isfinite(s.min_backlash) else np.inf)

    @property
    def worst(self) -> SectionSummary:
        """The section with the largest interference area."""
        return max(self.sections, key=lambda s: s.max_interference)

    @property
    def min_backlash(self) -> float:
        """Smallest backlash of any tooth in any section over the cycle (mm; negative: overlap)."""
        return self.tightest.min_backlash

    @property
    def max_interference(self) -> float:
        """Largest interference area of one tooth (mm^2)."""
        return self.worst.max_interference

    @property
    def interference(self) -> bool:
        return self.max_interference > 0

    @property
    def in_contact(self) -> np.ndarray:
        """(A, Z): the tooth touches in at least one section."""
        return np.logical_or.reduce([s.in_contact for s in self.sweeps.values()])

    @property
    def teeth_in_contact_per_angle(self) -> np.ndarray:
        """(A,) teeth in contact (any section) at each wave-generator angle."""
        return self.in_contact.sum(axis=1)

    @property
    def teeth_in_contact(self) -> int:
        """Fewest teeth in contact (any section) over the cycle."""
        return int(self.teeth_in_contact_per_angle.min())

    @property
    def teeth_in_contact_max(self) -> int:
        return int(self.teeth_in_contact_per_angle.max())

    @property
    def contact_fraction(self) -> float:
        """Mean teeth in contact (any section) over the cycle / z_f."""
        return float(self.teeth_in_contact_per_angle.mean() / self.model.z_f)


def analyse_sections(model: MeshingModel, cup: CupSections, angles: int, contact_tolerance: float,
                     interference_tolerance: float) -> MeshingAnalysis:
    """Sweep one meshing cycle (one rigid pitch) at ``angles`` angles in the rear, middle and front sections.

    Args:
        model: the nominal (front-face) model; each section scales its deformation by ``z / L``.
        cup: cup length and face width (mm).
        angles: wave-generator angles over the cycle.
        contact_tolerance, interference_tolerance: mm (see :func:`analyse_meshing`).
    """
    omegas = np.arange(angles) * (2.0 * np.pi / model.z_c) / angles
    summaries, sweeps = [], {}
    for section in cup.sections():
        res = analyse_meshing(model.with_deformation(model.deformation.scaled(section.scale)), omegas,
                              contact_tolerance, interference_tolerance)
        sweeps[section.name] = res
        summaries.append(summarise(res, model.z_f, section))
    return MeshingAnalysis(model, cup, tuple(summaries), sweeps, float(contact_tolerance),
                           float(interference_tolerance))


def min_backlash_bound(model: MeshingModel, like: MeshingAnalysis) -> float:
    """An upper bound of the smallest backlash :func:`analyse_sections` would find for ``model`` (mm), cheaply.

    Each section is measured at one wave-generator angle only: the angle at which ``like`` (the
    analysis of a drive with the same sections, angles and tolerances, e.g. the same drive with
    another flank allowance) found that section's smallest backlash. A placement's figures do not
    depend on the other placements analysed with it, so the smallest over these placements is at
    least the smallest over the whole cycle. No interference areas are computed. NaN if no tooth at those
    angles reaches into the ring.
    """
    smallest = np.inf
    for summary in like.sections:
        if summary.min_backlash_at is None:
            continue
        res = analyse_meshing(model.with_deformation(model.deformation.scaled(summary.section.scale)),
                              np.array([summary.min_backlash_at.omega]), like.contact_tolerance, np.inf)
        b = res.backlash
        if np.isfinite(b).any():
            smallest = min(smallest, float(np.nanmin(b)))
    return smallest if np.isfinite(smallest) else float("nan")


def min_backlash_estimate(design: DriveDesign, flexspline: Profile, rigid: Profile, coarse: int = 6,
                          candidates: int = 2) -> float:
    """The smallest backlash :func:`analyse_drive` would find (mm), from about a quarter of its work.

    Each section is measured at every ``coarse``-th wave-generator angle of the cycle, then at every
    angle around the ``candidates`` angles with the smallest backlash. A tooth's phase moves on by one
    fine step per angle, so those angles hold every placement whose phase lies between the tightest
    coarse placements' neighbours. The measured placements are a subset of the analysis' (the same
    angles, bit for bit), so the estimate is an upper bound, and it is the analysis' value whenever the
    tightest placement lies next to a candidate (every shipped template and the 200/202 drives at 18
    to 22 degrees). No interference areas are computed. NaN if no tooth reaches into the ring.
    """
    mi, m = design.meshing, design.module
    fd = design.dimensions.flexspline
    model = drive_meshing_model(design, flexspline, rigid)
    angles = mi.angles
    omegas = np.arange(angles) * (2.0 * np.pi / model.z_c) / angles  # as analyse_sections
    every = np.arange(0, angles, coarse)
    steps = np.arange(-coarse + 1, coarse)
    smallest = np.inf
    for section in CupSections(fd.length, fd.face_width).sections():
        scaled = model.with_deformation(model.deformation.scaled(section.scale))
        per_angle = _min_per_angle(analyse_meshing(scaled, omegas[every], mi.contact_tolerance * m, np.inf))
        picked = every[np.argsort(per_angle, kind="stable")[:candidates]]
        around = np.setdiff1d(np.unique((picked[:, None] + steps[None, :]) % angles), every)
        if len(around):
            per_angle = np.r_[per_angle, _min_per_angle(analyse_meshing(scaled, omegas[around],
                                                                        mi.contact_tolerance * m, np.inf))]
        smallest = min(smallest, float(per_angle.min()))
    return smallest if np.isfinite(smallest) else float("nan")


def _min_per_angle(res: SweepResult) -> np.ndarray:
    """Smallest backlash at each angle of a sweep (inf where no tooth is in reach)."""
    return np.where(np.isfinite(res.backlash), res.backlash, np.inf).min(axis=1)


def drive_meshing_model(design: DriveDesign, flexspline: Profile, rigid: Profile,
                        deformation: Deformation | None = None,
                        center_offset: tuple[float, float] = (0.0, 0.0),
                        pitch_error: np.ndarray | None = None) -> MeshingModel:
    """The meshing model of a design: its wave generator's deformation, tooth counts and pitch radius.

    ``rigid`` is the analysed rigid tooth space (``design.meshing.rigid_profile`` names which);
    ``deformation`` replaces the wave generator's, ``center_offset`` and ``pitch_error`` add assembly
    and pitch errors (see :class:`MeshingModel`).
    """
    dm = deformation or deformation_for_design(design)
    return MeshingModel(flexspline, rigid, dm, design.z_f, design.z_c, design.rigid_pitch_radius,
                        rigid_name=f"rigid_{design.meshing.rigid_profile}", waves=design.drive.waves,
                        center_offset=center_offset, pitch_error=pitch_error)


def analyse_drive(design: DriveDesign, flexspline: Profile, rigid: Profile,
                  model: MeshingModel | None = None, interference_areas: bool = True) -> MeshingAnalysis:
    """The 2D meshing analysis of a design as configured (``[meshing]``), no plots, no report.

    The cup's length and face width come from the flexspline as built (``design.dimensions``);
    tolerances are ``[meshing]``'s, in modules, turned into mm here. ``model`` (default
    :func:`drive_meshing_model` of the profiles) analyses an as-made drive instead.
    ``interference_areas=False`` skips the polygon overlaps (all areas 0, the backlash and contact
    figures unchanged): for callers that need only the backlash map, e.g. a rating.

    Raises:
        DesignError: no flexspline tooth reaches into the rigid spline in any section.
    """
    mi, m = design.meshing, design.module
    fd = design.dimensions.flexspline
    out = analyse_sections(model or drive_meshing_model(design, flexspline, rigid),
                           CupSections(fd.length, fd.face_width),
                           mi.angles, mi.contact_tolerance * m,
                           mi.interference_tolerance * m if interference_areas else np.inf)
    if not np.isfinite(out.min_backlash):
        raise DesignError(("drive.deformation_coefficient", "rigid.addendum"),
                          "no flexspline tooth reaches into the rigid spline's tooth ring")
    return out
