"""Tooth load sharing from the meshing analysis' backlash map, with each pair's own stiffness.

Model (documented, linear): the output torque turns the flexspline against
the rigid spline by a small angle; at the rigid pitch circle that is a
circumferential displacement ``delta``, the same for every tooth. A tooth pair
whose loaded-flank backlash ``b_i`` (circumferential, at the rigid pitch
circle) is smaller than ``delta`` carries the circumferential force
``F_i = k_i (delta - b_i)``; teeth with less backlash engage first. ``delta``
follows from the torque, ``sum_i F_i r_c = T``; the sum is piecewise linear in
``delta``, so it is solved exactly (sort the backlashes, find the segment).

Pair stiffness (:func:`pair_stiffness`), per axial slice of the face width:
the turn ``delta / r_c`` closes the gap along the contact normal ``n`` by
``(a / r_c) (delta - b)``, ``a`` the normal's moment arm about the rigid
centre. The normal force ``F_n`` compresses the pair (teeth and contact) by
``F_n / k_n`` and pushes the flexspline rim inward by ``F_n s / k_r`` (``s``
the radial part of ``n``, ``k_r`` the rim's radial support), which opens the
gap by ``s`` times that; so

    F_n = (a / r_c) (delta - b) / (1 / k_n + s^2 / k_r),   F_i = F_n a / r_c.

``k_n = c' w`` (``c'`` the single-pair mesh stiffness per face width,
ISO 6336-1, about 14 N/(mm um) for solid steel spur gears, scaled by
``E_eq / 206 GPa`` with ``E_eq = 2 E1 E2 / (E1 + E2)``; ``w`` the slice
width). A flank contact (``a / r_c`` about ``cos(alpha)``, ``s`` about
``sin(alpha)``) barely feels ``k_r``; a contact near the tips, whose normal
points steeply towards the flexspline centre, does.

Radial support: where the wave generator presses the rim outward, the rim
rests on the bearing (taken as rigid: its ball compliance is of the order of
the pair's and is neglected). The contact pressure a ring needs to follow
the deformation ``w(phi)`` is ``q = E I (w'''' + 2 w'' + w) / r_m^4``
(thin-ring equilibrium, inextensible); a bearing can only push, so the rim is
supported where ``q > 0`` (``|phi| < 45 deg`` for the cosine cam) and free
elsewhere, where only its own ring stiffness resists a radial tooth force:
``k_r = E' I / (0.1488 r_m^3)``, the thin ring under two opposite point
loads (Roark, *Formulas for Stress and Strain*, table 9.2 case 1).

The flexspline's torsion and the wave generator turn all teeth alike and do
not change the sharing. Not modelled: the tooth forces' effect on the
deformed shape beyond the radial yield of each loaded tooth, friction, tip
relief.

Units: mm, N, N·mm.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LoadSharing", "normal_stiffness", "pair_stiffness", "ring_radial_stiffness", "share_load",
           "supported_by_wave_generator"]


def normal_stiffness(mesh_stiffness: float, e_flex: float, e_rigid: float, slice_width: float) -> float:
    """Normal stiffness ``k_n`` of one tooth pair in one axial slice (N/mm).

    Args:
        mesh_stiffness: ``c'`` of steel pairs, N/(mm um).
        e_flex, e_rigid: Young's moduli (MPa).
        slice_width: axial width of the slice (mm).
    """
    e_eq = 2.0 * e_flex * e_rigid / (e_flex + e_rigid)
    return float(mesh_stiffness * 1e3 * (e_eq / 206000.0) * slice_width)


def pair_stiffness(normal: float, arm: np.ndarray, contact_radius: np.ndarray, pitch_radius: float,
                   radial: np.ndarray | float) -> np.ndarray:
    """Circumferential stiffness ``F_i / (delta - b_i)`` of pairs at the pitch circle (N/mm), module notes.

    Args:
        normal: ``k_n`` (N/mm).
        arm: moment arm of each contact normal about the rigid centre (mm).
        contact_radius: distance of each contact from the rigid centre (mm).
        pitch_radius: ``r_c``, where backlash and windup are measured (mm).
        radial: the rim's radial support ``k_r`` under each tooth (N/mm; inf: rigid).
    """
    arm = np.asarray(arm, float)
    tangential = np.clip(arm / np.asarray(contact_radius, float), 0.0, 1.0)
    radial_part = 1.0 - tangential**2
    with np.errstate(divide="ignore"):
        compliance = 1.0 / normal + radial_part / np.asarray(radial, float)
    return (arm / pitch_radius) ** 2 / compliance


def ring_radial_stiffness(plate_modulus: float, slice_width: float, rim_thickness: float,
                          neutral_radius: float) -> float:
    """Radial stiffness of a free thin ring under two opposite point loads, one slice wide (N/mm)."""
    inertia = slice_width * rim_thickness**3 / 12.0
    return float(plate_modulus * inertia / (0.1488 * neutral_radius**3))


def supported_by_wave_generator(phi: np.ndarray, radial_displacement: np.ndarray) -> np.ndarray:
    """Where the rim, following ``w(phi)`` (uniform periodic grid), needs the bearing to push it (bool).

    ``q ~ w'''' + 2 w'' + w`` by spectral derivatives of the periodic samples (module notes).
    """
    n = len(phi)
    spectrum = np.fft.rfft(radial_displacement)
    k = np.fft.rfftfreq(n, d=1.0 / n)  # harmonics of the full turn
    q = np.fft.irfft(spectrum * (k**4 - 2.0 * k**2 + 1.0), n)
    return q > 1e-9 * max(float(np.abs(q).max()), 1e-300)


class LoadSharing:
    """The sorted backlash map of one drive, solved for any torque (the sort is done once).

    Args:
        backlash: ``(A, K)`` loaded-flank backlash of every candidate pair (all sections'
            teeth side by side), mm; NaN or inf: out of mesh. Negative backlash (an overlap) is
            taken as zero: such a pair engages first, without preload.
        stiffness: circumferential stiffness of each pair (N/mm): a scalar or ``(A, K)``;
            :meth:`set_stiffness` replaces it.
        radius: radius the backlash and forces refer to (the rigid pitch radius, mm).
    """

    def __init__(self, backlash: np.ndarray, stiffness: np.ndarray | float, radius: float):
        self.b = np.where(np.isfinite(backlash), np.maximum(backlash, 0.0), np.inf)
        self.radius = float(radius)
        self.order = np.argsort(self.b, axis=1, kind="stable")
        self.bs = np.take_along_axis(self.b, self.order, axis=1)
        self.finite = np.isfinite(self.bs)
        self.first = self.bs[:, 0]
        self.set_stiffness(stiffness)

    def set_stiffness(self, stiffness: np.ndarray | float) -> None:
        """Each pair's stiffness (N/mm), scalar or ``(A, K)``."""
        self.k = np.broadcast_to(np.asarray(stiffness, float), self.b.shape)
        ks = np.where(self.finite, np.take_along_axis(self.k, self.order, axis=1), 0.0)
        bs = np.where(self.finite, self.bs, 0.0)
        self.cum_k = np.cumsum(ks, axis=1)
        self.cum_kb = np.cumsum(ks * bs, axis=1)
        # torque when delta reaches the i-th backlash: pairs 0..i-1 engaged
        prev_k = np.concatenate([np.zeros((len(ks), 1)), self.cum_k[:, :-1]], axis=1)
        prev_kb = np.concatenate([np.zeros((len(ks), 1)), self.cum_kb[:, :-1]], axis=1)
        self.t_at = np.where(self.finite, self.radius * (prev_k * self.bs - prev_kb), np.inf)

    def solve(self, torque: float) -> tuple[np.ndarray, np.ndarray]:
        """Circumferential force on every pair ``(A, K)`` (N, 0 where unloaded) and ``delta`` ``(A,)`` (mm)."""
        if torque <= 0.0:
            return np.zeros_like(self.b), self.first.copy()
        if not self.finite[:, 0].all():
            raise ValueError("a wave-generator angle without any tooth in mesh cannot carry torque")
        engaged = np.maximum(np.sum(self.t_at <= torque, axis=1), 1)  # pairs 0..engaged-1 carry load
        rows = np.arange(len(engaged))
        k_sum = self.cum_k[rows, engaged - 1]
        if np.any(k_sum <= 0.0):
            raise ValueError("the engaged pairs have no stiffness")
        delta = (torque / self.radius + self.cum_kb[rows, engaged - 1]) / k_sum
        forces = np.where(np.isfinite(self.b), self.k * np.maximum(delta[:, None] - self.b, 0.0), 0.0)
        return forces, delta


def share_load(backlash: np.ndarray, torque: float, stiffness: np.ndarray | float,
               radius: float) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`LoadSharing.solve` of one torque (N·mm); see :class:`LoadSharing` for the arguments."""
    return LoadSharing(backlash, stiffness, radius).solve(torque)
