"""Contact points of the loaded flank and Hertzian contact stress.

For every tooth that carries load, the contact point is where its loaded
(left) flank comes closest, in the meshing analysis' circumferential sense,
to the rigid spline: the flank is placed by the deformation model exactly as
in :func:`gearcad.geometry.meshing.analyse_meshing`, and the sample with the
smallest angular gap to the rigid flank at the same radius is the contact.
The radii of curvature there come from the exact profile segments of both
parts (:func:`gearcad.rating.root.sample_curvature`), the flexspline's at the
contact sample and the rigid spline's interpolated at the contact radius.

Hertz (two cylinders in line contact; Johnson, *Contact Mechanics*, ch. 4):
``1/R = kappa_f + kappa_r`` (convex > 0), ``p_max = sqrt(w E* / (pi R))`` with
``w`` the normal load per unit length and ``E*`` the contact modulus; half
width ``b = sqrt(4 w R / (pi E*))``. A near-conformal pair (``1/R`` below
``1 / (100 m)``) is capped at ``R = 100 m``: Hertz no longer holds there and
the cap keeps the stress finite and on the high side.

Units: mm, rad, N, MPa.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from gearcad.geometry.curves import TIP_EDGE, Profile, cross2, polar_angle, rotate
from gearcad.geometry.kinematics import Deformation, tooth_poses
from gearcad.rating.root import sample_curvature

__all__ = ["ContactPoints", "FlankTable", "flank_table", "hertz_line_contact", "locate_contacts"]

_STEP = 8  # coarse stride of the contact search (flank samples)


@dataclass(frozen=True)
class FlankTable:
    """Samples of a profile's left half (lands excluded), sorted by radius from the gear centre."""

    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    labels: np.ndarray
    radius: np.ndarray
    polar: np.ndarray
    sharp_tip: bool = True  # the tooth's tip edge is a corner (no rounding labelled TIP_EDGE)

    @property
    def arc(self) -> np.ndarray:
        """Arc length along the samples from the innermost one (mm): the flank's radius grows along it."""
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.points, axis=0), axis=1))])


def flank_table(profile: Profile, samples_per_segment: int = 241) -> FlankTable:
    """The left half of a whole tooth (or tooth space) with exact normals and curvatures."""
    half = profile.segments[: len(profile.segments) // 2]
    pts, nrm, kap, lab = [], [], [], []
    for seg in half:
        if seg.label == "land" or seg.length() <= 0.0:
            continue
        p, n, k = sample_curvature(seg, samples_per_segment)
        pts.append(p)
        nrm.append(n)
        kap.append(k)
        lab.append(np.full(len(p), seg.label, dtype=object))
    p, n, k, lb = np.vstack(pts), np.vstack(nrm), np.concatenate(kap), np.concatenate(lab)
    r = np.hypot(p[:, 0], p[:, 1])
    order = np.argsort(r, kind="stable")
    return FlankTable(p[order], n[order], k[order], lb[order], r[order], polar_angle(p[order]),
                      not any(seg.label == TIP_EDGE for seg in half))


@dataclass(frozen=True)
class ContactPoints:
    """One contact per placed tooth (arrays of length E).

    Attributes:
        gap: circumferential gap at the contact, times the rigid pitch radius (mm): the backlash.
        radius: distance of the contact point from the rigid centre (mm).
        flex_curvature, rigid_curvature: signed curvatures (1/mm, convex > 0).
        arm: moment arm of the contact normal about the rigid centre (mm).
        lever: height of the contact above the flexspline root circle, along the tooth axis (mm).
        normal_x: tooth-frame x component of the flexspline's contact normal (bending part of the force).
        flex_label, rigid_label: the segments in contact.
        edge: contact at a sharp tip corner (``tip_edge_radius = 0``) of the rigid tooth (rated with the tip
            arc's curvature, as if the corner were rounded to it) or of the flexspline tooth, or at the far
            end of the rigid flank. A rounded tip edge is a flank segment like the others: Hertz with its
            exact radius.
        corner_distance: arc length on the rigid flank from its innermost sample (its tip corner, or the end
            of its tip rounding on the tip circle) to the contact (mm); a Hertz contact wider than this runs
            over a sharp edge.
        flex_corner_distance: the same on the flexspline flank, from its outermost sample (mm).
    """

    gap: np.ndarray
    radius: np.ndarray
    flex_curvature: np.ndarray
    rigid_curvature: np.ndarray
    arm: np.ndarray
    lever: np.ndarray
    normal_x: np.ndarray
    flex_label: np.ndarray
    rigid_label: np.ndarray
    edge: np.ndarray
    corner_distance: np.ndarray
    flex_corner_distance: np.ndarray

    @classmethod
    def concatenate(cls, parts: list[ContactPoints]) -> ContactPoints:
        """The contacts of several batches, in order."""
        return cls(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)))


def locate_contacts(flex: FlankTable, rigid: FlankTable, deformation: Deformation, phase: np.ndarray,
                    omega: np.ndarray, z_c: int, rigid_pitch_radius: float, root_radius: float) -> ContactPoints:
    """Contact of the left flank of teeth at ``phase`` (wave generator at ``omega``) with the rigid spline."""
    phase, omega = np.broadcast_arrays(np.asarray(phase, float), np.asarray(omega, float))
    pitch = 2.0 * np.pi / z_c
    poses = tooth_poses(deformation, phase, omega, 0.0)
    axis = poses.apply(np.array([[0.0, deformation.r_m]]))[:, 0]
    turn = -np.round(polar_angle(axis) / pitch) * pitch
    ang = poses.angle + turn
    off = rotate(poses.offset, turn)
    c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]

    def gaps(idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y = flex.points[idx, 0], flex.points[idx, 1]
        X = np.stack([c * x - s * y + off[:, 0:1], s * x + c * y + off[:, 1:2]], axis=-1)
        r = np.hypot(X[..., 0], X[..., 1])
        inside = (r >= rigid.radius[0]) & (r <= rigid.radius[-1])
        return np.where(inside, np.interp(r, rigid.radius, rigid.polar) - polar_angle(X), np.inf), X, r

    # coarse search on every STEP-th sample, then every sample around the coarse minimum
    n = len(flex.points)
    coarse = np.arange(0, n, _STEP)
    g0, _, r0 = gaps(coarse[None, :])
    j0 = np.argmin(g0, axis=1) * _STEP
    steps = np.arange(-_STEP, _STEP + 1)[None, :]
    window = np.clip(j0[:, None] + steps, 0, n - 1)
    gap, X, r = gaps(window)
    e = np.arange(len(j0))
    jw = np.argmin(gap, axis=1)
    j = window[e, jw]
    gap, X, rc = gap[e, jw], X[e, jw], r[e, jw]
    # the rigid tooth's tip corner against the flank, where the flank crosses the rigid tip circle
    rt = rigid.radius[0]
    i1 = np.clip((r0 < rt).sum(axis=1) * _STEP, 0, n - 1)
    cw = np.clip(i1[:, None] + 2 * steps, 0, n - 1)
    _, Xc, rcw = gaps(cw)
    below = rcw < rt
    k1 = np.clip(below.sum(axis=1), 1, cw.shape[1] - 1)
    ra, rb = rcw[e, k1 - 1], rcw[e, k1]
    crosses = (ra < rt) & (rb >= rt) & rigid.sharp_tip  # a rounded tip edge is in the table: no corner
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(crosses, (rt - ra) / (rb - ra), 0.0)
    Xk = Xc[e, k1 - 1] + u[:, None] * (Xc[e, k1] - Xc[e, k1 - 1])
    corner = np.where(crosses, rigid.polar[0] - polar_angle(Xk), np.inf)
    use = corner < gap
    j = np.where(use, cw[e, k1], j)
    gap, X, rc = np.where(use, corner, gap), np.where(use[:, None], Xk, X), np.where(use, rt, rc)
    k_rig = np.clip(np.searchsorted(rigid.radius, rc), 0, len(rigid.radius) - 1)
    normal = rotate(flex.normals[j], ang)
    arm = np.abs(cross2(X, normal))
    edge = use | (k_rig >= len(rigid.radius) - 1) | (flex.sharp_tip & (j >= n - 1))
    flex_arc = flex.arc
    return ContactPoints(gap * rigid_pitch_radius, rc, flex.curvature[j],
                         np.interp(rc, rigid.radius, rigid.curvature), arm, flex.radius[j] - root_radius,
                         flex.normals[j, 0], flex.labels[j], rigid.labels[k_rig], edge,
                         np.interp(rc, rigid.radius, rigid.arc), flex_arc[-1] - flex_arc[j])


def hertz_line_contact(load_per_length: np.ndarray, curvature_sum: np.ndarray, contact_modulus: float,
                       max_radius: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Peak pressure (MPa) and half width (mm) of a Hertzian line contact.

    Args:
        load_per_length: normal force per unit contact length (N/mm).
        curvature_sum: ``1/R1 + 1/R2`` (1/mm, convex positive).
        contact_modulus: ``E*`` (MPa), see :func:`gearcad.rating.materials.equivalent_modulus`.
        max_radius: cap on the relative radius of curvature ``R`` (mm).
    """
    k = np.maximum(np.asarray(curvature_sum, float), 1.0 / max_radius)
    w = np.asarray(load_per_length, float)
    return np.sqrt(w * contact_modulus * k / np.pi), np.sqrt(4.0 * w / (np.pi * contact_modulus * k))
