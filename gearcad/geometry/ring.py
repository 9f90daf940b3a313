"""A thin inextensible ring pressed from inside by rigid circular rollers: the roller wave generator's flexspline.

Model (curved-beam theory of thin rings)
----------------------------------------
* The flexspline's neutral line is a thin circular ring of radius ``R``,
  inextensible, of bending stiffness ``EI``, loaded only by the rollers
  (frictionless, unilateral contact). The rollers are rigid circles of radius
  ``r_roller`` whose centres are fixed in the wave-generator frame; the ring's
  neutral line must stay at least ``r_roller + offset`` from every centre
  (``offset``: from the bore to the neutral line, plus any printed ring).
* Radial displacement ``w(phi) = sum_n a_n cos(n phi)`` with ``n`` a multiple
  of the number of lobes (the layout repeats every ``2 pi / waves`` and is
  mirror-symmetric about the major axis). ``n = 0`` would change the perimeter
  (inextensibility) and ``n = 1`` is a rigid shift: neither appears.
  Inextensibility gives the tangential displacement ``v = -sum (a_n / n) sin(n phi)``.
* The bending energy of the ring is
  ``U = EI / (2 R^3) * integral (w'' + w)^2 dphi = pi EI / (2 R^3) * sum a_n^2 (n^2 - 1)^2``:
  the Fourier modes are the ring's own modes (stiffness ``(n^2 - 1)^2 EI / R^4``,
  the classic ring-deflection series, e.g. Timoshenko & Gere, *Theory of
  Elastic Stability*, ch. 7, and Roark's Formulas for Stress and Strain,
  table 9.2). The equilibrium shape minimises ``U`` over the admissible
  shapes (minimum potential energy under unilateral constraints), so between
  contacts the ring satisfies the unloaded ring equation
  ``w'''''' + 2 w'''' + w'' = 0`` (free spans), and each roller contact is
  either a point (a concentrated force) or, where the free-span curvature would
  exceed the roller's, an arc wrapped on the roller (a run of active
  constraints). Being displacement-controlled, the shape does not depend on ``EI``.
* Contact constraints are written exactly (the deformed neutral point at polar
  angle ``phi + v / R``, its distance from each roller centre), linearised at
  the current shape and solved as a least-distance programme in the scaled
  amplitudes ``(n^2 - 1) a_n`` (Lawson & Hanson, *Solving Least Squares
  Problems*, ch. 23: LDP through NNLS); a few such steps converge.

Closed form it reproduces (the test): two opposite point forces ``P`` on a thin
ring, radial displacement for ``0 <= phi <= pi`` (Timoshenko, *Strength of
Materials* I, art. 83; Roark table 9.2 case 1: ``Delta D = (pi/4 - 2/pi) P R^3 / EI``)::

    w(phi) = P R^3 / EI * [ (pi/8) cos phi + (1/4) sin phi - 1/pi - (phi/4) cos phi ]

Units: mm, rad; angles from the major axis (+y), counter-clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq, minimize_scalar, nnls

from gearcad.errors import GeometryError

__all__ = ["RingContact", "center_radius_for", "center_radius_touching", "harmonic_orders", "ring_on_rollers",
           "two_force_ring"]

# Harmonics per lobe count: the point-contact solution's amplitudes fall as n^-4, its curvature's
# as n^-2; 96 terms leave the curvature within ~0.3 % and w within 1e-5 of w0.
HARMONICS = 96
SAMPLES_PER_ROLLER = 201  # over the roller's angular reach, plus as many within FINE_WINDOW of its axis line
FINE_WINDOW = 0.03  # rad: point contacts lie near the roller's axis line; 1.5e-4 rad spacing there
STEPS = 12
CONTACT_TOLERANCE = 1e-6  # mm: a constraint this close counts as touching
# rad: a point contact touches within CONTACT_TOLERANCE over ~0.02 deg (the curvatures differ); wider is an arc
POINT_CONTACT = 2e-3


def harmonic_orders(waves: int, count: int = HARMONICS) -> np.ndarray:
    """The Fourier orders ``n = waves * k`` (``k = 1 .. count``) of a ``waves``-lobed symmetric layout."""
    return waves * np.arange(1, count + 1)


def two_force_ring(phi: np.ndarray, w0: float) -> np.ndarray:
    """Radial displacement of a thin inextensible ring under two opposite outward forces at ``phi = 0, pi``.

    Timoshenko's closed form (module docstring), scaled to ``w(0) = w0``.
    """
    p = np.mod(np.asarray(phi, dtype=float), np.pi)  # period pi, symmetric about pi/2
    shape = np.pi / 8 * np.cos(p) + np.sin(p) / 4 - 1 / np.pi - p * np.cos(p) / 4
    return w0 * shape / (np.pi / 8 - 1 / np.pi)


@dataclass(frozen=True)
class RingContact:
    """The ring's equilibrium on its rollers.

    Attributes:
        orders, amplitudes: ``w = sum a_n cos(n phi)`` (mm).
        gaps: smallest gap of each roller (mm; ~0 when touching).
        contact_arcs: angular extent of each roller's contact (rad; 0 for a point contact, below POINT_CONTACT).
        contact_angles: polar angle of each roller's contact centre (rad).
    """

    orders: np.ndarray
    amplitudes: np.ndarray
    gaps: np.ndarray
    contact_arcs: np.ndarray
    contact_angles: np.ndarray

    def w(self, phi: np.ndarray) -> np.ndarray:
        return np.cos(np.multiply.outer(np.asarray(phi, dtype=float), self.orders)) @ self.amplitudes


def _points(orders, amplitudes, phi, radius):
    """Deformed neutral points at material angles ``phi``."""
    w = np.cos(np.multiply.outer(phi, orders)) @ amplitudes
    v = -(np.sin(np.multiply.outer(phi, orders)) / orders) @ amplitudes
    theta = phi + v / radius
    return (radius + w)[:, None] * np.stack([-np.sin(theta), np.cos(theta)], axis=-1)


def _geometry(orders, amplitudes, phi, radius):
    """Deformed neutral points and their derivatives with respect to the amplitudes."""
    c = np.cos(np.multiply.outer(phi, orders))
    s = np.sin(np.multiply.outer(phi, orders))
    w = c @ amplitudes
    v = -(s / orders) @ amplitudes
    theta = phi + v / radius
    e_r = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    e_t = np.stack([-np.cos(theta), -np.sin(theta)], axis=-1)
    rho = radius + w
    points = rho[:, None] * e_r
    # dP/da_n = cos(n phi) e_r + rho e_t dtheta/da_n, dtheta/da_n = -sin(n phi) / (n R)
    jac = c[:, :, None] * e_r[:, None, :] - (rho[:, None] * s / (orders * radius))[:, :, None] * e_t[:, None, :]
    return points, jac


def _ldp(E: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Least-distance programme: the shortest ``x`` with ``E x >= f`` (Lawson & Hanson, ch. 23)."""
    n = E.shape[1]
    M = np.vstack([E.T, f[None, :]])
    d = np.zeros(n + 1)
    d[-1] = 1.0
    u, _ = nnls(M, d, maxiter=50 * M.shape[1])
    r = M @ u - d
    if not abs(r[-1]) > 1e-14:
        raise GeometryError("roller ring model: the contact constraints are incompatible")
    return -r[:n] / r[-1]


def _solve(radius: float, centers: np.ndarray, reach: float, orders: np.ndarray, window: float) -> np.ndarray:
    """Minimum-energy amplitudes with every neutral point at least ``reach`` from every centre."""
    angles = np.arctan2(-centers[:, 0], centers[:, 1])
    offsets = _offsets(window)
    scale = orders.astype(float) ** 2 - 1.0  # x = scale * a: |x|^2 is the bending energy (to a constant)
    a = np.zeros(len(orders))
    for _ in range(STEPS):
        rows, rhs = [], []
        for centre, ang in zip(centers, angles, strict=True):
            # material angles whose deformed points lie near this roller's axis line
            phi = ang + offsets
            v = -(np.sin(np.multiply.outer(phi, orders)) / orders) @ a
            phi = phi - v / radius
            pts, jac = _geometry(orders, a, phi, radius)
            rel = pts - centre
            dist = np.linalg.norm(rel, axis=1)
            grad = np.einsum("mk,mnk->mn", rel / dist[:, None], jac)
            rows.append(grad)
            rhs.append(reach - dist + grad @ a)
        new = _ldp(np.vstack(rows) / scale, np.concatenate(rhs)) / scale
        step = float(np.max(np.abs(new - a)))
        a = new
        if step < 1e-10 * radius:
            return a
    raise GeometryError(f"roller ring model: the contact iteration did not converge ({step:.2e} mm last step)")


def _offsets(window: float) -> np.ndarray:
    return np.union1d(np.linspace(-window, window, SAMPLES_PER_ROLLER),
                      np.linspace(-FINE_WINDOW, FINE_WINDOW, 2 * SAMPLES_PER_ROLLER))


@lru_cache(maxsize=64)
def _ring_on_rollers(radius: float, angles: tuple[float, ...], center_radius: float, reach: float, waves: int,
                     window: float) -> RingContact:
    orders = harmonic_orders(waves)
    ang = np.asarray(angles)
    centers = center_radius * np.stack([-np.sin(ang), np.cos(ang)], axis=-1)
    # the amplitudes keep the layout's symmetry: one half lobe's rollers carry every distinct constraint
    lobe = 2 * np.pi / waves
    half = np.unique(np.round(np.abs(np.mod(ang + lobe / 2, lobe) - lobe / 2), 12))
    a = _solve(radius, center_radius * np.stack([-np.sin(half), np.cos(half)], axis=-1), reach, orders, window)
    offsets = _offsets(window)
    gaps, arcs, where = [], [], []
    for centre, psi in zip(centers, ang, strict=True):
        phi = psi + np.union1d(np.linspace(-window, window, 8 * SAMPLES_PER_ROLLER), offsets / 4)
        pts = _points(orders, a, phi, radius)
        gap = np.linalg.norm(pts - centre, axis=1) - reach
        touching = gap < CONTACT_TOLERANCE + 1e-9 * radius
        gaps.append(float(gap.min()))
        where.append(float(np.arctan2(-pts[np.argmin(gap), 0], pts[np.argmin(gap), 1])))
        arc = float(np.ptp(phi[touching])) if touching.sum() > 1 else 0.0
        arcs.append(arc if arc > POINT_CONTACT else 0.0)
    return RingContact(orders, a, np.array(gaps), np.array(arcs), np.array(where))


def ring_on_rollers(radius: float, angles: np.ndarray, center_radius: float, roller_radius: float, offset: float,
                    waves: int) -> RingContact:
    """The equilibrium of a ring of neutral radius ``radius`` on rollers at ``angles`` (rad from the major axis).

    Args:
        radius: neutral-line radius ``R`` (mm).
        angles: polar angles of the roller centres (rad), a ``waves``-fold, mirror-symmetric layout.
        center_radius: distance of every roller centre from the axis (mm).
        roller_radius: outer radius of the rollers (mm).
        offset: distance from the roller surface to the neutral line (mm): half the rim plus any printed ring.
        waves: lobes of the layout.
    """
    reach = roller_radius + offset
    window = float(min(np.pi / len(angles), 1.2 * reach / radius, 0.5))
    return _ring_on_rollers(float(radius), tuple(float(a) for a in angles), float(center_radius), float(reach),
                            int(waves), window)


def center_radius_for(radius: float, angles: np.ndarray, roller_radius: float, offset: float, waves: int,
                      w_major: float) -> float:
    """The roller centre radius at which the ring's major-axis displacement ``w(0)`` is ``w_major`` (mm)."""
    reach = roller_radius + offset

    def excess(c: float) -> float:
        return float(ring_on_rollers(radius, angles, c, roller_radius, offset, waves).w(np.zeros(1))[0]) - w_major

    base = radius - reach  # centre radius at which the rollers just touch the round ring
    # w(0) grows almost linearly with the rollers' reach: secant steps, bracketed search if they stall
    c0, c1 = base + w_major, base + 1.02 * w_major
    f0, f1 = excess(c0), excess(c1)
    for _ in range(8):
        if abs(f1) < 1e-9 * w_major + 1e-12 or f1 == f0:
            break
        c0, c1, f0 = c1, c1 - f1 * (c1 - c0) / (f1 - f0), f1
        f1 = excess(c1)
    if abs(f1) < 1e-9 * w_major + 1e-12:
        return float(c1)
    return float(brentq(excess, base, base + 4.0 * w_major + 1e-3 * radius, xtol=1e-12, rtol=1e-14))


def center_radius_touching(radius: float, orders: np.ndarray, amplitudes: np.ndarray, angle: float, reach: float,
                           window: float = 0.5) -> float:
    """The largest centre radius at which a circle of radius ``reach`` on the ray at ``angle`` stays inside a shape.

    The shape is the neutral line ``w = sum a_n cos(n phi)`` (with its inextensible ``v``); a circle centred at
    ``c u`` (``u`` the unit ray) touches the point ``P`` when ``c = P.u - sqrt(reach^2 - (P x u)^2)``: the
    smallest such ``c`` over the points near the ray.
    """
    u = np.array([-np.sin(angle), np.cos(angle)])

    def c_of(phi: np.ndarray) -> np.ndarray:
        p = _points(orders, amplitudes, np.atleast_1d(phi), radius)
        along, across = p @ u, p[:, 0] * u[1] - p[:, 1] * u[0]
        return np.where(np.abs(across) < reach, along - np.sqrt(np.maximum(reach**2 - across**2, 0.0)), np.inf)

    phi = angle + np.linspace(-window, window, 4001)
    c = c_of(phi)
    k = int(np.argmin(c))
    step = phi[1] - phi[0]
    best = minimize_scalar(lambda t: float(c_of(np.array([t]))[0]), bounds=(phi[k] - step, phi[k] + step),
                           method="bounded", options={"xatol": 1e-12})
    return float(min(best.fun, c[k]))
