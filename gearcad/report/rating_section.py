"""The ``rating`` section of report.json, its plots, and the involute comparison.

Rates the drive at the configured torque (``[load] torque``), finds the rated
torque, and rates the same drive with straight-flank (involute) teeth through
the same chain, meshing analysis and rating code
(:func:`gearcad.rating.drive.involute_design`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gearcad.design import DriveDesign
from gearcad.geometry.chain import ProfileSet, conjugate_pair
from gearcad.geometry.curves import Profile
from gearcad.geometry.meshing import MeshingAnalysis, analyse_drive
from gearcad.rating.contact import hertz_line_contact
from gearcad.rating.drive import involute_design, rating_setup
from gearcad.rating.rate import DriveRating, LoadCase

__all__ = ["ASSUMPTIONS", "COMPARISON_ANGLES", "RatingRun", "rate", "rating_analysis", "rating_findings"]

# The involute comparison sweeps fewer wave-generator angles than the main analysis (both drives alike).
COMPARISON_ANGLES = 45

ASSUMPTIONS = [
    ("An engineering estimate, not a certification: static and fatigue strength of the flexspline, Hertzian "
     "contact of the teeth; every formula and its source is in the README's Rating section."),
    ("Rim bending from the curvature change of the modelled deformed neutral line (the wave generator's model, "
     "coned per section), curved-beam fibre strain, plate modulus E/(1-nu^2); the neutral line is inextensible."),
    ("Root stress = rim bending x the root factor calibrated on FE of the toothed rim (min fillet radius, root depth, "
     "pressure angle, rim and tooth outline; within 6 % of the FE on 13 geometries outside the calibration) + "
     "tooth-load bending (Lewis at the ISO 30-degree section) x Dolan-Broghamer, added at their peaks."),
    ("Load sharing: one circumferential windup for all teeth; each pair's stiffness from its contact normal: c' "
     "(ISO 6336-1 order) per third of the face width in series with the rim's radial yield, rigid where the wave "
     "generator pushes the rim out, the free ring's bending elsewhere; a pair carries load once the windup "
     "exceeds its loaded-flank backlash (the unloaded map)."),
    ("Hertz line contact per loaded pair with the exact radii of curvature at the contact point; relative radius "
     "capped at 100 modules (near-conformal contact)."),
    ("Torsional shear of thin-walled tubes (rim, cup wall) and of the diaphragm at its inner edge; cup wall twist "
     "and diaphragm bending from the coning law are strip/shell estimates."),
    ("Fatigue: modified Goodman on von Mises amplitude and mean; yield on the largest von Mises stress."),
    ("Not covered: ratcheting (tooth skipping) torque, the wave-generator bearing's life, the tooth forces' effect "
     "on the deformed shape, friction and efficiency, wear, thermal effects and creep (printed polymers), dynamic "
     "factors, manufacturing errors and the print_clearance offsets."),
]


@dataclass
class RatingRun:
    """A rated drive: the model, the case at the configured torque and the rated torque (N·m)."""

    rating: DriveRating
    case: LoadCase
    rated_torque: float
    rated_by: dict[str, float]
    min_safety_factor: float
    governing: str
    meets_targets: bool


def rate(design: DriveDesign, flexspline: Profile, meshing: MeshingAnalysis, torque_nm: float) -> RatingRun:
    """Rate a drive (its design and flexspline tooth) whose meshing analysis is ``meshing`` at ``torque_nm``."""
    d = design
    r = DriveRating(rating_setup(d, flexspline, meshing))
    rated_by = {k: r.rated_torque(k) for k in ("fatigue", "contact")}
    rated = min(rated_by.values())  # each criterion falls with the torque: both hold up to the smaller
    case = r.at(torque_nm)
    locs = case.locations
    factors = {k: min(v["fatigue_safety"], v["yield_safety"]) for k, v in locs.items()}
    peak = case.max_contact_stress
    allow = min(d.flexspline_material.contact_allowable, d.rigid_material.contact_allowable)
    if peak > 0:
        factors["contact"] = allow / peak
    governing = min(factors, key=lambda k: factors[k] / (d.rating.contact_safety_target if k == "contact"
                                                          else d.rating.fatigue_safety_target))
    return RatingRun(r, case, rated, rated_by, float(min(factors.values())), governing, r.margin(case) >= 1.0)


def governing_contact(rating: DriveRating, case: LoadCase) -> dict[str, Any]:
    """The most stressed Hertzian pair of a load case: where it is, its radii and its load (empty if none)."""
    best: dict[str, Any] = {}
    for name, _, _ in rating.sections:
        stress = case.contact_stress[name]
        if stress.max(initial=0.0) <= best.get("contact_stress_mpa", 0.0):
            continue
        idx, cp = rating.contacts(name)
        j = int(np.argmax(stress[idx[:, 0], idx[:, 1]]))
        a, z = idx[j]
        force = float(case.forces[name][a, z])
        curvature = float(cp.flex_curvature[j] + cp.rigid_curvature[j])
        best = {"section": name, "contact_stress_mpa": float(stress[a, z]),
                "tooth_angle_from_major_axis_deg": float(np.degrees(rating.setup.sweeps[name].from_major_axis[a, z])),
                "flexspline_segment": str(cp.flex_label[j]), "rigid_segment": str(cp.rigid_label[j]),
                "relative_radius_mm": 1.0 / max(curvature, 1.0 / rating.contact_cap_radius),
                "normal_load_n_per_mm": force * rating.setup.rigid_pitch_radius / float(cp.arm[j]) / rating.slice_width}
    return best


def _summary(rr: RatingRun) -> dict[str, Any]:
    locs = rr.case.locations
    root = max((v for k, v in locs.items() if k.startswith("root_")), key=lambda v: v["max_mpa"])
    return {"max_contact_stress_mpa": rr.case.max_contact_stress, "root_stress_max_mpa": root["max_mpa"],
            "tooth_load_root_stress_max_mpa": max(v.get("tooth_load_root_max_mpa", 0.0) for v in locs.values()),
            "rim_stress_concentration": rr.rating.rim_kt,
            "min_fillet_radius_mm": rr.rating.root.min_fillet_radius,
            "loaded_teeth_max": int(sum((f > 0).sum(axis=1) for f in rr.case.forces.values()).max()),
            "governing_contact": governing_contact(rr.rating, rr.case),
            "min_safety_factor": rr.min_safety_factor, "rated_torque_nm": rr.rated_torque,
            "rated_torque_by_criterion_nm": rr.rated_by}


def involute_comparison(ps: ProfileSet, torque_nm: float) -> dict[str, Any]:
    """The CTC drive and its straight-flank twin, both with the theoretical conjugate, at ``torque_nm``."""
    angles = min(ps.design.meshing.angles, COMPARISON_ANGLES)

    def compared(design: DriveDesign) -> DriveDesign:
        return replace(design, meshing=replace(design.meshing, rigid_profile="theoretical", angles=angles))

    ctc_design = compared(ps.design)  # same profiles, the theoretical rigid spline analysed
    # the rating reads only the backlash map: no interference areas (the polygon overlaps were 85 % of the cost)
    ctc = rate(ctc_design, ps.flexspline, analyse_drive(ctc_design, ps.flexspline, ps.rigid_theoretical,
                                                        interference_areas=False), torque_nm)
    inv = compared(involute_design(ps.design))
    pair = conjugate_pair(inv)
    invr = rate(inv, pair.flexspline, analyse_drive(inv, pair.flexspline, pair.rigid_theoretical,
                                                    interference_areas=False), torque_nm)
    c, i = _summary(ctc), _summary(invr)
    gc, gi = c["governing_contact"], i["governing_contact"]
    same_load = {}
    if gc and gi:
        # both governing contacts under the CTC one's load per length: what the radii of curvature alone do
        load = gc["normal_load_n_per_mm"]
        for key, g, rr in (("ctc", gc, ctc), ("involute", gi, invr)):
            p, _ = hertz_line_contact(np.array([load]), np.array([1.0 / g["relative_radius_mm"]]), rr.rating.e_star)
            same_load[f"{key}_mpa"] = float(p[0])
    return {
        "what": "same module, teeth, w0, hob addendum/dedendum, datum thickness and pressure angle; involute = "
                "straight-sided hob with ISO 53 fillets (0.38 m tip, 0.2 m root); both with the theoretical "
                "conjugate rigid spline, same meshing analysis and rating code",
        "torque_nm": torque_nm, "wave_generator_angles": angles,
        "involute_hob": {"tip_radius_m": inv.hob.tip_radius, "root_radius_m": inv.hob.root_radius,
                         "tip_tangent_height_m": inv.hob.tip_tangent_height,
                         "root_tangent_height_m": inv.hob.root_tangent_height},
        "ctc": c, "involute": i,
        "contact_stress_ratio_ctc_to_involute": (c["max_contact_stress_mpa"] / i["max_contact_stress_mpa"]
                                                 if i["max_contact_stress_mpa"] > 0 else None),
        "root_stress_ratio_ctc_to_involute": c["root_stress_max_mpa"] / i["root_stress_max_mpa"],
        "governing_contact_at_the_same_load": {"normal_load_n_per_mm": gc.get("normal_load_n_per_mm"), **same_load},
    }


def rating_analysis(ps: ProfileSet, plots: Path | None = None) -> tuple[dict[str, Any], RatingRun]:
    """The ``rating`` section: the drive at the configured torque, its rated torque, the involute comparison.

    Uses the design's meshing analysis (``ps.meshing``, computed once for the build).
    """
    d = ps.design
    torque = d.load.torque
    rr = rate(d, ps.flexspline, ps.meshing, torque)
    rep = rr.rating.report(rr.case, rr.rated_torque, rr.rated_by)
    rep["configured_torque_nm"] = torque
    contact_rated = rr.rated_by["contact"]
    rep["contact"]["governing_at_rated_torque"] = (
        {"torque_nm": contact_rated, **governing_contact(rr.rating, rr.rating.at(contact_rated))}
        if 0.0 < contact_rated < float("inf") else {})
    rep["fatigue"]["safety_factor_without_torque"] = rr.rating.at(0.0).min_fatigue_factor()
    rep["min_safety_factor"] = rr.min_safety_factor
    rep["governing"] = rr.governing
    rep["meets_targets"] = rr.meets_targets
    if d.rating.involute_comparison:
        t_cmp = torque if torque > 0 else (rr.rated_torque if rr.rated_torque > 0 else 1.0)
        rep["involute_comparison"] = involute_comparison(ps, t_cmp)
    rep["assumptions"] = list(ASSUMPTIONS)
    if plots is not None:
        from gearcad.report.rating_plots import plot_rating  # lazy: matplotlib, only when plots are written

        # at the configured torque, else at the flexspline's fatigue-rated torque (a load that engages teeth)
        shown = rr.case if torque > 0 else rr.rating.at(rr.rated_by["fatigue"] or rr.rated_torque)
        plot_rating(rr.rating, shown, plots)
        rep["plots_torque_nm"] = shown.torque / 1e3
    return rep, rr


def rating_findings(rating: dict[str, Any] | None) -> list[str]:
    """Design warnings of the ``rating`` section: safety factors below their targets at the configured torque."""
    if not rating or rating.get("meets_targets", True):
        return []
    fat, con = rating["fatigue"], rating["contact"]
    out = []
    if fat["min_safety_factor"] < fat["target"]:
        alone = fat.get("safety_factor_without_torque")
        why = (f"; the deformation alone leaves {alone:.2f} (no torque): a thinner rim or a smaller w0 is needed"
               if alone is not None and alone < fat["target"] else "")
        out.append(f"rating: flexspline fatigue/yield safety factor {fat['min_safety_factor']:.2f} below the target "
                   f"{fat['target']:g} at {rating['configured_torque_nm']:g} N·m ({fat['governing_location']}); rated "
                   f"torque {rating['rated_torque_nm']:.3g} N·m{why}")
    sf = con.get("safety_factor")
    if sf is not None and sf < con["target"]:
        out.append(f"rating: contact safety factor {sf:.2f} below the target {con['target']:g} at "
                   f"{rating['configured_torque_nm']:g} N·m (max {con['max_contact_stress_mpa']:.0f} MPa, allowable "
                   f"{con['allowable_mpa']:.0f} MPa); rated torque {rating['rated_torque_nm']:.3g} N·m")
    return out
