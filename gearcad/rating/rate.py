"""The strength rating of one drive: deformation stresses, load sharing, contact, fatigue, rated torque.

:class:`DriveRating` gathers everything that does not depend on the torque
(materials, the rim's deformation stresses per section, the root geometry and
its stress concentration, the backlash map, the contact points and radii of
curvature of the candidate pairs) once; :meth:`DriveRating.at` evaluates a
torque and :meth:`DriveRating.rated_torque` finds the largest torque meeting
the safety targets (bisection; every safety factor falls with the torque).

Fatigue: at every location the stress over one pass of a tooth round the wave
generator is split into an alternating and a mean part, ``sigma_a = (max - min) / 2``,
``sigma_m = (max + min) / 2``; shear from the torque is steady. Equivalent
(von Mises) amplitudes ``sigma_a' = sqrt(sigma_a^2 + 3 tau_a^2)`` and means
``sigma_m' = sqrt(sigma_m^2 + 3 tau_m^2)`` (Shigley, 10th ed., eq. 6-66) enter the
modified Goodman line, ``n = 1 / (sigma_a'/S_e + sigma_m'/S_u)``; the yield
factor is ``S_y / max von Mises``. Locations: the tooth root (rim bending times
the rim's calibrated root factor ``K_t`` for yield, times the fatigue factor
``K_f = 1 + q (K_t - 1)`` for Goodman, see :func:`gearcad.rating.root.notch_sensitivity`;
plus the tooth-load bending times Dolan–Broghamer's
factor, added at their peaks: on the safe side, the two peaks sit a little
apart on the fillet), the bore, the cup wall and the diaphragm (the coning
estimate of :mod:`gearcad.rating.deformation`).

Units: mm, rad, N, N·mm inside; N·m and MPa in the report keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from gearcad.geometry.curves import Profile
from gearcad.geometry.kinematics import Deformation
from gearcad.geometry.meshing import CupSections, SweepResult
from gearcad.rating.contact import ContactPoints, FlankTable, flank_table, hertz_line_contact, locate_contacts
from gearcad.rating.deformation import CupGeometry, RimStress, cup_stresses, rim_stress
from gearcad.rating.load_sharing import (
    LoadSharing,
    normal_stiffness,
    pair_stiffness,
    ring_radial_stiffness,
    supported_by_wave_generator,
)
from gearcad.rating.materials import Material, equivalent_modulus
from gearcad.rating.root import (
    RootFactor,
    RootGeometry,
    dolan_broghamer,
    notch_sensitivity,
    rim_root_factor,
    root_geometry,
)

__all__ = ["DriveRating", "LoadCase", "RatingSetup", "goodman"]

CIRCUMFERENCE_SAMPLES = 720


def goodman(sigma_a: float, sigma_m: float, endurance: float, ultimate: float) -> float:
    """Modified Goodman safety factor ``1 / (sigma_a/S_e + sigma_m/S_u)`` (inf when unstressed)."""
    demand = sigma_a / endurance + sigma_m / ultimate
    return float("inf") if demand <= 0 else float(1.0 / demand)


@dataclass(frozen=True)
class RatingSetup:
    """Everything the rating needs from the design and the meshing analysis (mm, rad, MPa)."""

    flexspline: Profile
    rigid: Profile
    deformation: Deformation
    sweeps: dict[str, SweepResult]
    cup: CupSections
    z_f: int
    z_c: int
    module: float
    rigid_pitch_radius: float
    flexspline_pitch_radius: float  # shifted: the root region ends there
    pressure_angle: float
    rim_thickness: float
    cup_geometry: CupGeometry
    flex_material: Material
    rigid_material: Material
    mesh_stiffness: float
    fatigue_target: float
    contact_target: float
    input_speed_rpm: float
    waves: int = 2


@dataclass
class LoadCase:
    """The rating at one torque: forces, contact stresses, safety factors (see :meth:`DriveRating.at`)."""

    torque: float  # N·mm
    forces: dict[str, np.ndarray]  # per section (A, Z) circumferential force, N
    delta: np.ndarray  # (A,) mm
    contact_stress: dict[str, np.ndarray]  # per section (A, Z), MPa, 0 unloaded or edge contact
    tooth_root: dict[str, np.ndarray]  # per section (A, Z), tooth-load root stress incl. K_f, MPa
    edge: dict[str, np.ndarray] = field(default_factory=dict)  # per section (A, Z): loaded pair touching an edge
    edge_pressure: dict[str, np.ndarray] = field(default_factory=dict)  # as if the edge were rounded (MPa)
    locations: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def max_contact_stress(self) -> float:
        return float(max(v.max(initial=0.0) for v in self.contact_stress.values()))

    def min_fatigue_factor(self) -> float:
        return min(min(v["fatigue_safety"], v["yield_safety"]) for v in self.locations.values())


class DriveRating:
    """Torque-independent parts of the rating, and the rating at any torque."""

    def __init__(self, setup: RatingSetup):
        self.setup = s = setup
        self.e_star = equivalent_modulus(s.flex_material, s.rigid_material)
        self.contact_allowable = min(s.flex_material.contact_allowable, s.rigid_material.contact_allowable)
        self.sections = [(c.name, c.z, c.scale) for c in s.cup.sections()]  # (name, z mm, deformation scale)
        self.slice_width = s.cup.face_width / len(self.sections)
        self.normal_stiffness = normal_stiffness(s.mesh_stiffness, s.flex_material.youngs_modulus,
                                                 s.rigid_material.youngs_modulus, self.slice_width)
        # a flank pair at the pressure angle on a supported rim: the pairs not located yet (none engaged) take it
        self.stiffness = self.normal_stiffness * float(np.cos(s.pressure_angle)) ** 2
        self.ring_stiffness = ring_radial_stiffness(s.flex_material.plate_modulus, self.slice_width,
                                                    s.rim_thickness, s.deformation.r_m)
        self.root: RootGeometry = root_geometry(s.flexspline, s.flexspline_pitch_radius)
        self.root_factor: RootFactor = rim_root_factor(s.flexspline, self.root, s.rim_thickness,
                                                       s.flexspline_pitch_radius, s.pressure_angle)
        self.rim_kt = self.root_factor.kt
        self.notch_sensitivity = notch_sensitivity(s.flex_material.ultimate, s.flex_material.youngs_modulus,
                                                   self.root.min_fillet_radius)
        self.rim_kf = 1.0 + self.notch_sensitivity * (self.rim_kt - 1.0)
        phi = np.linspace(-np.pi, np.pi, CIRCUMFERENCE_SAMPLES, endpoint=False)
        m = s.flex_material
        self.rim: dict[str, RimStress] = {
            name: rim_stress(s.deformation.scaled(scale), s.rim_thickness, m.youngs_modulus, m.poisson_ratio, phi,
                             name=name, z=z, scale=scale) for name, z, scale in self.sections}
        rear = self.rim[self.sections[0][0]]
        self.cup = cup_stresses(s.cup_geometry, s.deformation.w0, float(np.abs(rear.curvature_change).max()),
                                m.youngs_modulus, m.poisson_ratio, s.deformation.r_m)
        self.flex_table: FlankTable = flank_table(s.flexspline)
        self.rigid_table: FlankTable = flank_table(s.rigid)
        self.backlash = {name: s.sweeps[name].backlash_left for name, _, _ in self.sections}
        self.support_phi = phi
        self.supported = {name: supported_by_wave_generator(phi, s.deformation.scaled(scale).state(phi).w)
                          for name, _, scale in self.sections}
        self.pair_k = np.full((len(s.sweeps[self.sections[0][0]].omega), len(self.sections) * s.z_f),
                              self.stiffness)
        self.sharing = LoadSharing(np.concatenate([self.backlash[n] for n, _, _ in self.sections], axis=1),
                                   self.pair_k, s.rigid_pitch_radius)
        self._contacts: dict[str, tuple[np.ndarray, ContactPoints]] = {}
        self._cap = 0.0
        self.contact_cap_radius = 100.0 * s.module

    # ------------------------------------------------------------------
    def _ensure_contacts(self, cap: float) -> None:
        """Locate the contacts of every pair whose backlash is below ``cap`` (mm), each pair once."""
        if cap <= self._cap:
            return
        s = self.setup
        cap = max(cap, 1.5 * self._cap, 0.002 * s.module)
        for k, (name, _, scale) in enumerate(self.sections):
            sweep = s.sweeps[name]
            b = np.where(np.isfinite(self.backlash[name]), np.maximum(self.backlash[name], 0.0), np.inf)
            new = np.argwhere((b > self._cap if self._cap > 0 else np.isfinite(b)) & (b <= cap))
            phase = sweep.phase[new[:, 0], new[:, 1]]
            cp = locate_contacts(self.flex_table, self.rigid_table, s.deformation.scaled(scale),
                                 phase, sweep.omega[new[:, 0]], s.z_c, s.rigid_pitch_radius,
                                 self.root.critical_height)
            if name in self._contacts:
                old_idx, old_cp = self._contacts[name]
                self._contacts[name] = (np.concatenate([old_idx, new]), ContactPoints.concatenate([old_cp, cp]))
            else:
                self._contacts[name] = (new, cp)
            idx = new
            self.pair_k[idx[:, 0], k * s.z_f + idx[:, 1]] = pair_stiffness(
                self.normal_stiffness, cp.arm, cp.radius, s.rigid_pitch_radius,
                np.where(self.is_supported(name, phase), np.inf, self.ring_stiffness))
        self._cap = cap
        self.sharing.set_stiffness(self.pair_k)

    def is_supported(self, name: str, phase: np.ndarray) -> np.ndarray:
        """Whether the rim rests on the wave generator at these tooth phases (rad) in section ``name``."""
        grid = self.support_phi
        step = grid[1] - grid[0]
        i = np.round((np.mod(np.asarray(phase) - grid[0], 2.0 * np.pi)) / step).astype(int) % len(grid)
        return self.supported[name][i]

    def contacts(self, name: str) -> tuple[np.ndarray, ContactPoints]:
        return self._contacts[name]

    # ------------------------------------------------------------------
    def at(self, torque_nm: float) -> LoadCase:
        """The rating at output torque ``torque_nm`` (N·m)."""
        s = self.setup
        t = float(torque_nm) * 1e3
        names = [n for n, _, _ in self.sections]
        forces_all, delta = self.sharing.solve(t)
        while t > 0 and float(delta.max()) > self._cap:  # pairs engaged beyond the located ones: locate, re-solve
            self._ensure_contacts(float(delta.max()))
            forces_all, delta = self.sharing.solve(t)
        z = s.z_f
        forces = {n: forces_all[:, k * z:(k + 1) * z] for k, n in enumerate(names)}
        contact, tooth_root, edge, edge_p = {}, {}, {}, {}
        for n in names:
            f = forces[n]
            sig_h, sig_f = np.zeros_like(f), np.zeros_like(f)
            on_edge, p_edge = np.zeros(f.shape, dtype=bool), np.zeros_like(f)
            if t > 0:
                idx, cp = self._contacts[n]
                ft = f[idx[:, 0], idx[:, 1]]
                if np.any(f > 0) and ft.sum() < f.sum() * (1 - 1e-12):
                    raise RuntimeError("a loaded pair has no located contact")  # pragma: no cover - cap logic
                fn = ft * s.rigid_pitch_radius / np.maximum(cp.arm, 1e-9)
                w = fn / self.slice_width
                p, _ = hertz_line_contact(w, cp.flex_curvature + cp.rigid_curvature, self.e_star,
                                          self.contact_cap_radius)
                # edge zone: the half width the contact would have at the allowable stress, 2 p R / E*
                # (load-independent, so every criterion stays monotonic in the torque)
                zone = 2.0 * self.contact_allowable / self.e_star / np.maximum(
                    cp.flex_curvature + cp.rigid_curvature, 1.0 / self.contact_cap_radius)
                at_edge = (cp.edge | (self.rigid_table.sharp_tip & (cp.corner_distance < zone))
                           | (self.flex_table.sharp_tip & (cp.flex_corner_distance < zone)))
                # a sharp edge (a tooth's tip corner, tip_edge_radius = 0) is not a Hertzian contact: kept
                # apart, with the pressure it would have if rounded to the adjacent arc; a rounded tip edge is
                # rated by Hertz with its own radius
                sig_h[idx[:, 0], idx[:, 1]] = np.where(at_edge, 0.0, p)
                on_edge[idx[:, 0], idx[:, 1]] = at_edge & (ft > 0)
                p_edge[idx[:, 0], idx[:, 1]] = np.where(at_edge, p, 0.0)
                lever = np.maximum(cp.lever, 0.0)
                kf = dolan_broghamer(self.root.critical_chord, self.root.critical_fillet_radius,
                                     np.maximum(lever, 1e-6), s.pressure_angle)
                sig_f[idx[:, 0], idx[:, 1]] = kf * 6.0 * fn * np.abs(cp.normal_x) * lever / (
                    self.slice_width * self.root.critical_chord**2)
            contact[n], tooth_root[n], edge[n], edge_p[n] = sig_h, sig_f, on_edge, p_edge
        case = LoadCase(t, forces, delta, contact, tooth_root, edge, edge_p)
        case.locations = self._locations(case)
        return case

    def _locations(self, case: LoadCase) -> dict[str, dict[str, float]]:
        s = self.setup
        m = s.flex_material
        t = case.torque
        r_m, th = s.deformation.r_m, s.rim_thickness
        tau_rim = t / (2.0 * np.pi * r_m**2 * th)
        out: dict[str, dict[str, float]] = {}

        def entry(sig_max: float, sig_min: float, tau_mean: float, tau_alt: float = 0.0,
                  peak: tuple[float, float] | None = None, **extra) -> dict[str, float]:
            """Goodman on (sig_max, sig_min); yield on ``peak`` (max, min), the elastic peak, if given."""
            sa, sm = 0.5 * (sig_max - sig_min), 0.5 * (sig_max + sig_min)
            a_eq = max(abs(sa), np.sqrt(3.0) * tau_alt)  # bending and twist are a quarter wave apart
            m_eq = float(np.sqrt(sm**2 + 3.0 * tau_mean**2))
            p_max, p_min = peak if peak is not None else (sig_max, sig_min)
            vm = max(np.sqrt(p_max**2 + 3 * tau_mean**2), np.sqrt(p_min**2 + 3 * tau_mean**2),
                     np.sqrt(3.0) * (tau_mean + tau_alt))
            return {"max_mpa": float(p_max), "min_mpa": float(p_min), "fatigue_max_mpa": float(sig_max),
                    "fatigue_min_mpa": float(sig_min), "shear_mean_mpa": float(tau_mean),
                    "shear_alternating_mpa": float(tau_alt), "alternating_mpa": float(a_eq), "mean_mpa": m_eq,
                    "von_mises_max_mpa": float(vm), "fatigue_safety": goodman(a_eq, m_eq, m.endurance, m.ultimate),
                    "yield_safety": float(m.yield_strength / vm) if vm > 0 else float("inf"), **extra}

        for name, _, _ in self.sections:
            rim = self.rim[name]
            sweep = s.sweeps[name]
            loaded = case.tooth_root[name] > 0
            root_def = np.interp(sweep.phase[loaded], rim.phi, rim.root, period=2 * np.pi)

            tooth_load = case.tooth_root[name][loaded]

            def root_range(k: float, rim: RimStress = rim, root_def: np.ndarray = root_def,
                           tooth_load: np.ndarray = tooth_load) -> tuple[float, float]:
                """Largest and smallest root stress with the rim factor k (the tooth load's K_f is Dolan's)."""
                peak_loaded = float(np.max(k * root_def + tooth_load, initial=-np.inf))
                return max(k * float(rim.root.max()), peak_loaded), k * float(rim.root.min())

            out[f"root_{name}"] = entry(*root_range(self.rim_kf), tau_rim, peak=root_range(self.rim_kt),
                                        tooth_load_root_max_mpa=float(case.tooth_root[name].max(initial=0.0)))
            out[f"bore_{name}"] = entry(float(rim.bore.max()), float(rim.bore.min()), tau_rim)
        cg = s.cup_geometry
        tau_wall = t / (2.0 * np.pi * cg.wall_radius**2 * cg.wall_thickness)
        wb = self.cup["wall_bending_mpa"]
        out["cup_wall"] = entry(wb, -wb, tau_wall, self.cup["wall_twist_shear_mpa"])
        r_in = max(cg.wall_radius - cg.diaphragm_width, 1e-9)
        tau_d = t / (2.0 * np.pi * r_in**2 * cg.diaphragm_thickness)
        db = self.cup["diaphragm_bending_mpa"]
        out["diaphragm"] = entry(db, -db, tau_d, estimate="strip model, see gearcad.rating.deformation")
        return out

    # ------------------------------------------------------------------
    def margins(self, case: LoadCase) -> dict[str, float]:
        """Safety factor / its target, for the flexspline's fatigue and yield and for the contact; >= 1 meets it."""
        s = self.setup
        peak = case.max_contact_stress
        allow = min(s.flex_material.contact_allowable, s.rigid_material.contact_allowable)
        return {"fatigue": case.min_fatigue_factor() / s.fatigue_target,
                "contact": float((allow / peak) / s.contact_target) if peak > 0 else float("inf")}

    def margin(self, case: LoadCase) -> float:
        """Smallest of :meth:`margins`."""
        return float(min(self.margins(case).values()))

    def rated_torque(self, criterion: str | None = None, rel_tol: float = 1e-3) -> float:
        """Largest output torque (N·m) meeting the targets (0 if none): of ``criterion`` ("fatigue" or
        "contact") alone, or of both (None).

        Every margin falls continuously with the torque: the bracket doubles from 1 N·m, then Brent's
        method finds where the margin crosses 1, to ``rel_tol``; the result itself meets the targets.
        """

        def excess(torque: float) -> float:
            m = self.margins(self.at(torque))
            value = min(m.values()) if criterion is None else m[criterion]
            return float(min(value, 1e6)) - 1.0

        if excess(0.0) < 0.0:
            return 0.0
        lo, hi = 0.0, 1.0
        while excess(hi) >= 0.0:
            lo, hi = hi, 2.0 * hi
            if hi > 1e9:  # pragma: no cover - would need a material without limits
                return float("inf")
        torque = brentq(excess, lo, hi, xtol=1e-9, rtol=rel_tol / 4.0)
        while excess(torque) < 0.0:  # Brent's last step may sit just beyond the crossing
            torque *= 1.0 - rel_tol / 4.0
        return float(torque)

    def _edge_report(self, case: LoadCase) -> dict[str, Any]:
        """Loaded pairs touching a sharp tip corner (an edge set to 0): not Hertzian, not in the contact criterion."""
        per = {n: case.edge[n] for n, _, _ in self.sections}
        loaded = {n: int(e.sum(axis=1).max(initial=0)) for n, e in per.items()}
        forces = [case.forces[n][e] for n, e in per.items() if e.any()]
        return {"what": "loaded pairs whose contact is a sharp tooth tip corner (flexspline.tip_edge_radius or "
                        "rigid.tip_edge_radius = 0), or nearer to it than the Hertz half width at the allowable "
                        "stress, 2 p_allow R / E* (edge contact: Hertz does not apply; excluded from the contact "
                        "criterion, which rates flank contacts; a rounded tip edge is rated by Hertz with its radius)",
                "sharp_tip_edges": [part for part, table in (("flexspline", self.flex_table),
                                                             ("rigid", self.rigid_table)) if table.sharp_tip],
                "pairs_max_per_section": loaded,
                "share_of_torque_max": float(max((case.forces[n] * e).sum(axis=1).max(initial=0.0)
                                                 / max(case.forces[n].sum(axis=1).max(initial=0.0), 1e-300)
                                                 for n, e in per.items())) if case.torque > 0 else 0.0,
                "max_force_n": float(max((f.max() for f in forces), default=0.0)),
                "pressure_if_rounded_to_tip_arc_mpa": float(max(v.max(initial=0.0)
                                                                for v in case.edge_pressure.values()))}

    def report(self, case: LoadCase, rated: float, rated_by: dict[str, float] | None = None) -> dict[str, Any]:
        """The ``rating`` section of report.json (units in every key)."""
        s = self.setup
        allow = min(s.flex_material.contact_allowable, s.rigid_material.contact_allowable)
        peak = case.max_contact_stress
        locs = case.locations
        governing = min(locs, key=lambda k: min(locs[k]["fatigue_safety"], locs[k]["yield_safety"]))
        sections = []
        for name, z, scale in self.sections:
            rim = self.rim[name]
            f = case.forces[name]
            sections.append({
                "name": name, "z_mm": z, "deformation_scale": scale,
                "bore_max_mpa": float(rim.bore.max()), "bore_min_mpa": float(rim.bore.min()),
                "root_nominal_max_mpa": float(rim.root.max()), "root_nominal_min_mpa": float(rim.root.min()),
                "root_max_mpa": float(self.rim_kt * rim.root.max()),
                "model_membrane_max_mpa": float(np.abs(rim.membrane).max()),
                "loaded_teeth_min": int((f > 0).sum(axis=1).min()), "loaded_teeth_max": int((f > 0).sum(axis=1).max()),
                "max_tooth_force_n": float(f.max(initial=0.0)),
                "max_contact_stress_mpa": float(case.contact_stress[name].max(initial=0.0)),
                "rim_on_wave_generator_deg": float(360.0 * self.supported[name].mean()),
            })
        cycles_per_hour = 60.0 * s.input_speed_rpm * s.waves
        mat = s.flex_material
        fatigue_sf = case.min_fatigue_factor()
        return {
            "materials": {"flexspline": s.flex_material.report(), "rigid": s.rigid_material.report(),
                          "contact_modulus_mpa": self.e_star},
            "deformation_stress": {
                "model": s.deformation.name, "neutral_radius_mm": s.deformation.r_m,
                "rim_thickness_mm": s.rim_thickness,
                "modulus": "plate modulus E/(1-nu^2) (wide rim)",
                "thin_ring_root_mpa": float(mat.plate_modulus * 0.5 * s.rim_thickness * 3.0 * s.deformation.w0
                                            / s.deformation.r_m**2),
                "root_geometry": self.root.report(),
                **self.root_factor.report(),
                "notch_sensitivity": self.notch_sensitivity, "rim_fatigue_stress_concentration": self.rim_kf,
                "rim_stress_concentration_formula": "calibrated on FE of the toothed rim: (1 + a (h_f/r)^b (1 + c "
                                                    "tan alpha)) / mean((t / (t + lambda y))^3), gearcad.rating.root",
                "sections": sections,
                "cup": self.cup,
            },
            "load_sharing": {
                "torque_nm": case.torque / 1e3,
                "loaded_flank": "left (the drive is symmetric: the other sense mirrors it)",
                "pair_stiffness_n_per_mm": self.stiffness, "slice_width_mm": self.slice_width,
                "normal_stiffness_n_per_mm": self.normal_stiffness,
                "ring_radial_stiffness_n_per_mm": self.ring_stiffness,
                "loaded_pairs_unsupported_max": int(sum(
                    ((case.forces[n] > 0) & ~self.is_supported(n, s.sweeps[n].phase)).sum(axis=1)
                    for n, _, _ in self.sections).max()),
                "mesh_stiffness_n_per_mm_um": s.mesh_stiffness,
                "windup_at_pitch_circle_max_mm": float(case.delta.max()) if case.torque > 0 else 0.0,
                "sections": [{k: sec[k] for k in ("name", "loaded_teeth_min", "loaded_teeth_max", "max_tooth_force_n",
                                                  "rim_on_wave_generator_deg")}
                             for sec in sections],
                "loaded_teeth_max": int(sum((case.forces[n] > 0).sum(axis=1) for n, _, _ in self.sections).max()),
            },
            "contact": {"max_contact_stress_mpa": peak, "allowable_mpa": allow,
                        "edge_contact": self._edge_report(case),
                        "safety_factor": (allow / peak) if peak > 0 else None, "target": s.contact_target,
                        "relative_radius_cap_mm": self.contact_cap_radius},
            "fatigue": {"criterion": "modified Goodman on von Mises amplitude and mean (Shigley eq. 6-66); yield on "
                                     "max von Mises", "target": s.fatigue_target, "locations": locs,
                        "min_safety_factor": fatigue_sf, "governing_location": governing,
                        "meets_target": bool(fatigue_sf >= s.fatigue_target),
                        "bending_cycles_per_hour": cycles_per_hour,
                        "hours_to_endurance_cycles": mat.endurance_cycles / cycles_per_hour},
            "rated_torque_nm": rated,
            "rated_torque_by_criterion_nm": rated_by or {},
        }
