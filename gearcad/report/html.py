"""report.html: one self-contained page (plots embedded, no network) a designer can read.

It is rendered from report.json and the PNG plots of the same output folder,
so it always shows what the run measured.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from gearcad.report.viewer import CSS as VIEWER_CSS
from gearcad.report.viewer import viewer_section

__all__ = ["write_html"]

_REPORTS = ("report.json", "report.html")

_CSS = (
    "\nbody{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1100px;color:#222;"
    "padding:0 1em}\n"
    "h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;"
    "margin-top:1.6em}\n"
    "table{border-collapse:collapse;margin:.6em 0;font-size:.92em}th,td{border:1px solid #ccc;padding:.3em .6em;"
    "text-align:right}\n"
    """th{background:#f3f3f3}td.l,th.l{text-align:left}.pass{color:#0a7d20;font-weight:600}.fail{color:#b00020;font-weight:600}
img{max-width:100%;border:1px solid #ddd;margin:.4em 0}.muted{color:#666;font-size:.9em}"""
    "code{background:#f5f5f5;padding:0 .2em}\n"
)


def _fmt(v: Any, digits: int = 6) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e6):
            return f"{v:.3e}"
        return f"{v:.{digits}g}"
    return html.escape(str(v))


def _table(headers: list[str], rows: list[list[Any]], left_cols: int = 1) -> str:
    h = "".join(f'<th class="{"l" if i < left_cols else ""}">{html.escape(c)}</th>' for i, c in enumerate(headers))
    body = []
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            cls = "l" if i < left_cols else ""
            if isinstance(v, tuple) and v and v[0] == "check":
                cls += " pass" if v[1] else " fail"
                v = "pass" if v[1] else "FAIL"
            cells.append(f'<td class="{cls}">{_fmt(v)}</td>')
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{h}</tr>{''.join(body)}</table>"


def _img(folder: Path, rel: str, alt: str) -> str:
    p = folder / rel
    if not p.is_file():
        return ""
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _kv(d: dict[str, Any], keys: list[tuple[str, str]]) -> str:
    return _table(["quantity", "value"], [[label, d.get(k)] for k, label in keys if k in d])


def _checks(report: dict[str, Any]) -> list[list[Any]]:
    """The run's verdicts as computed by its checks (report.json ``checks``); nothing is judged here."""
    return [[r["check"], r["value"], r["unit"], r["limit"], ("check", r["passed"])] for r in report.get("checks", [])]


def _rating_card(rating: dict[str, Any], folder: Path) -> list[str]:
    """The rating card: rated torque, safety factors coloured against their targets, the involute comparison."""
    fat, con = rating.get("fatigue", {}), rating.get("contact", {})
    target, c_target = fat.get("target", 1.0), con.get("target", 1.0)
    governing_target = c_target if rating.get("governing") == "contact" else target

    def sf(value: Any, goal: float) -> tuple[str, bool] | str:
        return "–" if value is None else (f"{value:.3g} (target {goal:.3g})", value >= goal)

    def cell(v: Any) -> Any:
        return ("sf",) + v if isinstance(v, tuple) else v

    rows: list[list[Any]] = [["rated torque (N·m)", rating.get("rated_torque_nm")],
            ["rated torque, fatigue / contact alone (N·m)",
             " / ".join(_fmt(v) for v in rating.get("rated_torque_by_criterion_nm", {}).values()) or "–"],
            ["configured torque (N·m)", rating.get("configured_torque_nm")],
            ["minimum safety factor (governing: " + str(rating.get("governing")) + ")",
             cell(sf(rating.get("min_safety_factor"), governing_target))],
            ["flexspline fatigue / yield safety (Goodman, governing " + str(fat.get("governing_location")) + ")",
             cell(sf(fat.get("min_safety_factor"), target))],
            ["contact: max Hertz stress / allowable (MPa)",
             f"{_fmt(con.get('max_contact_stress_mpa'))} / {_fmt(con.get('allowable_mpa'))}"],
            ["contact safety factor", cell(sf(con.get("safety_factor"), c_target))],
            ["materials (flexspline / rigid)", (f"{rating['materials']['flexspline']['name']} / "
                                                f"{rating['materials']['rigid']['name']}")],
            ["rim stress concentration K_t (min fillet radius, mm)",
             (f"{_fmt(rating['deformation_stress']['rim_stress_concentration'])} "
              f"({_fmt(rating['deformation_stress']['root_geometry']['min_fillet_radius_mm'])})")]]
    body = []
    for label, v in rows:
        if isinstance(v, tuple) and v and v[0] == "sf":
            body.append(f'<tr><td class="l">{html.escape(label)}</td>'
                        f'<td class="{"pass" if v[2] else "fail"}">{html.escape(v[1])}</td></tr>')
        else:
            body.append(f'<tr><td class="l">{html.escape(label)}</td><td>{_fmt(v)}</td></tr>')
    out = ["<h2>Rating (engineering estimate)</h2>",
           f"<table><tr><th class='l'>quantity</th><th>value</th></tr>{''.join(body)}</table>"]
    cmp_ = rating.get("involute_comparison")
    if cmp_:
        keys = [("max_contact_stress_mpa", "max contact stress (MPa)"),
                ("root_stress_max_mpa", "max root stress (MPa)"),
                ("tooth_load_root_stress_max_mpa", "tooth-load root stress (MPa)"),
                ("loaded_teeth_max", "loaded tooth pairs (all sections)"), ("rated_torque_nm", "rated torque (N·m)")]
        out.append(f"<p>CTC against straight-flank (involute) teeth, same drive, at {_fmt(cmp_.get('torque_nm'))} "
                   "N·m, both with the theoretical conjugate rigid spline:</p>")
        out.append(_table(["quantity", "CTC", "involute"],
                          [[label, cmp_["ctc"].get(k), cmp_["involute"].get(k)] for k, label in keys]))
    for stem, alt in (("rating_stress", "rim stress"), ("rating_load", "load per tooth"),
                      ("rating_contact", "contact stress per tooth")):
        out.append(_img(folder, f"plots/{stem}.png", alt))
    out.append("<p class='muted'>" + " ".join(html.escape(a) for a in rating.get("assumptions", [])) + "</p>")
    return out


def _printing_section(report: dict[str, Any]) -> list[str]:
    """Printer checks, flexspline strain, clearance coupons, print advice and the slicer's estimates."""
    p = report.get("printing")
    if not p:
        return []
    out = ["<h2>Printing</h2>",
           f"<p>Printer: {_fmt(p['nozzle_diameter_mm'])} mm nozzle, {_fmt(p['layer_height_mm'])} mm layers, "
           f"{p['perimeters']} perimeters; printed outlines expected {_fmt(p['oversize_mm'])} mm over size per side "
           "(the 3D check judges contact as printed and interference as printed and as built).</p>"]
    if p.get("checks"):
        out.append(_table(["printer check", "value", "limit", "unit", "result", "keys"],
                          [[c["check"], c["value"], c["limit"], c["unit"], ("check", c["passed"]),
                            ", ".join(c["keys"])] for c in p["checks"]]))
    s = p.get("flexspline_strain")
    if s:
        out.append(f"<p>Flexspline ({html.escape(s['material'])}): cyclic bending strain "
                   f"{_fmt(100 * s['peak_strain'])} % against an allowable {_fmt(100 * s['allowable_strain'])} % "
                   f"({html.escape(s['allowable_definition'])}; {html.escape(s.get('allowable_basis', ''))}); "
                   f"{html.escape(s['model'])}.</p>")
    c = p.get("coupons")
    if c:
        out.append(f"<h3>Clearance coupons ({html.escape(c['folder'])}/)</h3><p>{html.escape(c['how_to_use'])}. "
                   f"Gap: {html.escape(c['gap_definition'])}.</p>")
        out.append(_table(["holes", "step (mm)", "flexspline clearance (mm)", "rigid clearance (mm)",
                           "gap as designed (mm)", "gap as printed (mm)", "files"],
                          [[r["holes"], r["step_mm"], r["flexspline_clearance_mm"], r["rigid_clearance_mm"],
                            r["min_gap_as_designed_mm"], r["min_gap_as_printed_mm"],
                            f"{r['flexspline']['file']}, {r['rigid_spline']['file']}"] for r in c["steps"]], 1))
    if p.get("advice"):
        out.append("<h3>How to print each part</h3>")
        out.append(_table(["part", "orientation", "why", "seam", "notes"],
                          [[a["part"], a["orientation"], a["reason"], a["seam"], "; ".join(a["notes"])]
                           for a in p["advice"]], 5))
    sl = p.get("slicing")
    if sl:
        out.append(f"<h3>Sliced by {html.escape(sl['slicer'])}</h3>")
        if sl.get("estimates_note"):
            out.append(f"<p>Estimates {html.escape(sl['estimates_note'])}.</p>")
        out.append(_table(["file", "estimated time", "filament (g)", "filament (cm³)", "filament (m)"],
                          [[f, r["estimated_time"], r["filament_g"], r["filament_cm3"], r["filament_m"]]
                           for f, r in sl["files"].items()]))
    return out


def _bom_section(report: dict[str, Any]) -> list[str]:
    bom = report.get("bom")
    if not bom:
        return []
    rows = [[r["item"], r["quantity"], r["description"], r["standard"], r["material"], r["volume_cm3"], r["mass_g"],
             r["note"]] for r in bom["rows"]]
    return [f"<h2>Bill of materials ({html.escape(bom['file'])})</h2>",
            _table(["item", "qty", "description", "standard", "material", "volume (cm³)", "mass (g)", "note"], rows,
                   5)]


def _wave_generator_card(report: dict[str, Any]) -> list[str]:
    """The wave generator: type, deformation model, the ball bearing and its 3D check per angle."""
    wg = report.get("wave_generator")
    if not wg:
        return []
    out = ["<h2>Wave generator</h2>", _kv(wg, [("type", "type"), ("deformation_model", "deformation model")])]
    bb = wg.get("ball_bearing")
    if bb:
        out.append(_table(["quantity", "value"], [
            ["balls", f"{bb['ball_count']} x {html.escape(bb['ball_name'])} ({_fmt(bb['ball_diameter_mm'])} mm, "
                      f"{html.escape(bb['ball_series'])} series)"],
            ["ball material (suggestion)", html.escape(bb["material_suggestion"])],
            ["groove conformity r_g / D", bb["groove_conformity"]],
            ["groove radius / depth (mm)", f"{_fmt(bb['groove_radius_mm'])} / {_fmt(bb['groove_depth_mm'])}"],
            ["ball track pitch radius (mm, undeformed)", bb["pitch_radius_mm"]],
            ["race gap between the lands (mm)", bb["race_gap_mm"]],
            ["least distance of neighbouring balls (mm, deformed)", bb["min_ball_distance_mm"]],
            ["cage", "yes" if bb["cage"] else "no"],
        ]))
    balls = report.get("interference_3d", {}).get("balls")
    if balls:
        rows = [[a, *(balls["max_overlap_um"][r][i] for r in ("inner_race", "outer_race")),
                 *(balls["max_gap_um"][r][i] for r in ("inner_race", "outer_race")),
                 balls["ball_ball_min_clearance_mm"][i]] for i, a in enumerate(balls["angles_deg"])]
        out.append(_table(["wave-generator angle (deg)", "inner race: deepest overlap (µm)",
                           "outer race: deepest overlap (µm)", "inner race: largest gap (µm)",
                           "outer race: largest gap (µm)", "least clearance between balls (mm)"], rows))
    out += _cage_card(report.get("interference_3d", {}).get("cage"))
    return out


def _cage_card(cage: dict[str, Any] | None) -> list[str]:
    """The 3D check's cage (report.json ``interference_3d.cage``): each ball's clearance to its window walls per
    angle and the cage's clearance to both races, with the check's own verdicts (nothing is judged here)."""
    if not cage:
        return []
    rows = [[a, cage["min_ball_clearance_mm"][i], cage["max_ball_clearance_mm"][i], html.escape(cage["worst_ball"][i]),
             ("check", not cage["interference"][i])] for i, a in enumerate(cage["angles_deg"])]
    races = [[race.replace("_", " "), v] for race, v in cage["race_clearance_mm"].items()]
    return ["<h3>Cage (3D check)</h3>",
            _table(["wave-generator angle (deg)", "least ball clearance to its window walls (mm)",
                    "largest (mm)", "ball of the least", "no ball in a window wall"], rows, 1),
            _table(["race", "least clearance of the cage (mm)"],
                   [*races, ["cage clear of both races", ("check", not cage["race_interference"])]]),
            f"<p class='muted'>window pocket clearance c = {_fmt(cage.get('pocket_clearance_mm'))} mm</p>"]


def write_html(report: dict[str, Any], folder: Path) -> Path:
    """Write ``folder/report.html`` from the report dict and the plots already in ``folder/plots``."""
    drive = report.get("drive", {})
    title = f"gearcad report — {report.get('name', '')}"
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
             f"<style>{_CSS}{VIEWER_CSS}</style></head><body>"]
    parts.append(f"<h1>{html.escape(title)}</h1><p class='muted'>{html.escape(report.get('description', ''))} "
                 f"— gearcad {html.escape(str(report.get('gearcad_version', '')))}. "
                 "Lengths in mm, angles in degrees.</p>")
    parts.append(viewer_section(report, folder))

    if report.get("rating"):
        parts += _rating_card(report["rating"], folder)
    parts.append("<h2>Drive</h2>")
    parts.append(_kv(drive, [("module_mm", "module (mm)"), ("flexspline_teeth", "flexspline teeth"),
                             ("rigid_teeth", "rigid-spline teeth"), ("ratio_rigid_fixed", "ratio, rigid spline fixed"),
                             ("ratio_flexspline_fixed", "ratio, flexspline fixed"),
                             ("w0_mm", "radial deformation w0 (mm)"),
                             ("center_distance_mm", "centre distance C of the internal-gear model (mm)")]))

    parts += _wave_generator_card(report)

    if "comparison" in report:
        parts.append("<h2>Tooth profiles: hob input vs theoretical vs fitted rigid spline</h2>")
        rows = [[r["parameter"], r["hob"], r["theoretical"], r["fitted"]] for r in report["comparison"]]
        parts.append(_table(["parameter", "hob (input)", "theoretical rigid spline", "fitted rigid spline (CTC)"],
                            rows))
        fit = report.get("rigid_fit", {})
        parts.append(f"<p>Least-squares CTC fit over {fit.get('points')} theoretical points: RMS "
                     f"{_fmt(fit.get('rms_mm'))} mm, max {_fmt(fit.get('max_mm'))} mm (orthogonal distances, "
                     "nothing weighted or trimmed).</p>")
        parts.append(_img(folder, "plots/profiles.png", "profiles"))
        parts.append(_img(folder, "plots/fit_error.png", "fit error"))
        roots = report.get("root_curvature", {})
        if roots:
            parts.append("<h2>Root fillets: smallest radius of curvature</h2>")
            parts.append(_table(["part", "profile", "min radius of curvature (mm)", "at radius (mm)", "segment",
                                 "set by"],
                                [[k, v["profile"], v["min_curvature_radius_mm"], v["at_radius_mm"], v["segment"],
                                  v["set_by"]] for k, v in roots.items() if isinstance(v, dict)]))
            parts.append(f"<p>Root region: {html.escape(roots['region'])}. The build fails below "
                         f"{_fmt(roots['minimum_radius_mm'])} mm.</p>")
            parts.append(_img(folder, "plots/root_curvature.png", "root curvature"))
        hob, flex, rigid, cutter = (report.get(k, {}) for k in ("hob", "flexspline", "rigid", "cutter"))
        parts.append("<h2>Derived geometry</h2>")
        parts.append(_table(["quantity", "value"], [
            ["hob pressure angle (deg)", hob.get("pressure_angle_deg")],
            ["hob line slope k / intercept b (mm), frame S1", f"{_fmt(hob.get('k'))} / {_fmt(hob.get('b_mm'))}"],
            ["hob tooth thickness on the datum (mm)", hob.get("tooth_thickness_mm")],
            ["flexspline pitch / tip / root radius (mm)",
             f"{_fmt(flex.get('pitch_radius_mm'))} / {_fmt(flex.get('tip_radius_mm'))} / "
             f"{_fmt(flex.get('root_radius_mm'))}"],
            ["rigid pitch / tip / root radius (mm)",
             f"{_fmt(rigid.get('pitch_radius_mm'))} / {_fmt(rigid.get('tip_radius_mm'))} / "
             f"{_fmt(rigid.get('root_radius_mm'))}"],
            ["cutter teeth / pitch radius / centre distance (mm)",
             f"{_fmt(cutter.get('teeth'))} / {_fmt(cutter.get('pitch_radius_mm'))} / "
             f"{_fmt(cutter.get('center_distance_mm'))}"],
            ["undercut (flexspline)", "none" if not flex.get("undercut") else str(flex.get("undercut"))],
        ]))

    meshing = report.get("meshing")
    if meshing:
        parts.append("<h2>Meshing: backlash and interference</h2>")
        parts.append(_kv(meshing, [("model", "model"), ("max_interference_mm2", "worst interference (mm²)"),
                                   ("min_backlash_mm", "minimum backlash (mm)"),
                                   ("teeth_in_contact", "teeth in contact"),
                                   ("contact_fraction", "fraction of teeth in contact")]))
        parts.append(_img(folder, "plots/meshing_backlash.png", "backlash map"))
        parts.append(_img(folder, "plots/meshing_frame.png", "meshing frame"))
        parts.append(_img(folder, "plots/full_gear.png", "full gear view"))
    inter = report.get("interference_3d")
    if inter:
        parts.append("<h2>3D interference of the assembled, deformed gear set</h2>")
        rows = [[a, v, dr, nt, dw, cov] for a, v, dr, nt, dw, cov in zip(
            inter.get("angles_deg", []), inter.get("volume_mm3", []), inter.get("max_depth_um", []),
            inter.get("teeth_in_contact", []), inter.get("wave_generator_max_depth_um", []),
            inter.get("wave_generator_coverage", []), strict=False)]
        parts.append(_table(["wave-generator angle (deg)", "flexspline ∩ rigid spline (mm³)", "deepest overlap (µm)",
                             "teeth in contact", "wave generator: deepest overlap (µm)",
                             "rollers touching" if str(inter.get("wave_generator_contact_rule", "")).startswith(
                                 "every roller") else "bore coverage"], rows))
        worst = [w for w in inter.get("worst", []) + inter.get("wave_generator_worst", []) if w]
        if worst:
            w = max(worst, key=lambda x: x["depth_um"])
            parts.append(f"<p>Deepest overlap: {_fmt(w['depth_um'])} µm ({html.escape(w['mate'])}), "
                         f"tooth {w['tooth']}, "
                         f"{_fmt(w['from_major_axis_deg'])} deg from the major axis, z = {_fmt(w['z_mm'])} mm "
                         f"({_fmt(w['from_front_face_mm'])} mm from the front face).</p>")

    parts += _printing_section(report)
    parts += _bom_section(report)
    if report.get("parts"):
        parts.append("<h2>Parts</h2>")
        rows = []
        for name, p in report["parts"].items():
            rows.append([name, p.get("volume_mm3"), ("check", bool(p.get("valid"))), p.get("solids"),
                         p.get("step_bytes"), p.get("stl_triangles"), ("check", bool(p.get("stl_watertight"))),
                         p.get("sketch_deviation_mm")])
        parts.append(_table(["part", "volume (mm³)", "B-rep valid", "solids", "STEP bytes", "STL triangles",
                             "STL watertight", "sketch deviation (mm)"], rows))

    checks = _checks(report)
    if checks:
        parts.append("<h2>Checks</h2>")
        parts.append(_table(["check", "value", "unit", "limit", "result"], checks))

    # not the reports themselves: report.json's size changes with its wall times, and report.html would be the same
    # bytes on every run of the same inputs but for it
    files = sorted(p for p in folder.rglob("*") if p.is_file() and str(p.relative_to(folder)) not in _REPORTS)
    parts.append("<h2>Files</h2>")
    parts.append(_table(["file", "bytes"], [[str(p.relative_to(folder)), p.stat().st_size] for p in files]))
    parts.append("</body></html>")
    out = folder / "report.html"
    out.write_text("\n".join(x for x in parts if x), encoding="utf-8")
    return out
