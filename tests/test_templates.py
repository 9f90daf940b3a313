"""Every template is built and checked: the 2D chain and meshing (fast tier), the full build (CAD tier)."""

from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import pytest

from gearcad.config import load_config, template_names, template_path
from gearcad.geometry.chain import compute_profiles
from gearcad.output import digest_differences, file_digests
from gearcad.printing.slicer import find_slicer, mesh_info, slice_stl
from gearcad.report.meshing_section import meshing_analysis
from tests.test_cli import run

TEMPLATES = template_names()
OUTPUT_HASHES = Path(__file__).parent / "output_hashes.json"  # scripts/update_output_hashes.py writes it
# fifty warns "2D meshing: at some wave-generator angle no tooth is in contact within 0.0040 mm" with its fixed
# rigid.flank_allowance = 0.023; the automatic allowance (rigid.flank_allowance = "auto") is what fixes it, so
# the known failure is expected only while the template keeps a fixed number (strict: no silent pass either).
FIXED_ALLOWANCE = load_config(template_path("fifty"))[0].rigid.flank_allowance != "auto"
FIFTY_NO_CONTACT = pytest.mark.xfail(FIXED_ALLOWANCE, strict=True, reason="fifty: no tooth in 2D contact at some angle")
VERDICT_CASES = [pytest.param(n, marks=FIFTY_NO_CONTACT) if n == "fifty" else n for n in TEMPLATES]


def test_expected_templates_exist():
    assert {"default", "industrial_100", "fifty", "printable", "source_hob"} <= set(TEMPLATES)


@pytest.mark.parametrize("name", VERDICT_CASES)
def test_template_profiles_and_meshing(name):
    design, meta = load_config(template_path(name))
    assert meta["description"]
    ps = compute_profiles(design)
    assert ps.roundtrip_max <= 1e-9
    assert ps.rigid_fit.rms < 1e-3 * design.module
    rep = meshing_analysis(ps)
    assert not rep["interference"], rep["worst_interference"]
    assert rep["teeth_in_contact"] >= 1  # in contact at every wave-generator angle, not only somewhere
    assert rep["min_backlash_mm"] <= 2 * rep["contact_tolerance_mm"]


def test_source_template_reproduces_the_source_hob():
    design, _ = load_config(template_path("source_hob"))
    m = design.module
    assert design.rack.tip_radius == pytest.approx(1.3 * m)
    assert design.rack.root_radius == pytest.approx(1.4 * m)
    assert design.hob.pressure_angle == 30.0


@pytest.mark.cad
@pytest.mark.parametrize("name", VERDICT_CASES)
def test_template_builds_and_passes_its_own_verdicts(name, tmp_path):
    """`gearcad build --strict` succeeds without a warning: no interference, contact as designed, 2D and 3D."""
    out = tmp_path / name
    r = run("build", str(template_path(name)), "--out", str(out), "--strict")
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr[-2000:]
    # behaviour unchanged: every file the same bytes as recorded (report.json without its wall times), compared
    # before `gearcad slice` adds to the folder
    diff = digest_differences(json.loads(OUTPUT_HASHES.read_text(encoding="utf-8"))[name], file_digests(out))
    assert not diff, (f"{name}: {len(diff)} output files differ from tests/output_hashes.json: {diff[:12]}; if the "
                      "change is intended, run scripts/update_output_hashes.py and say why in the commit")
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    failed = [c for c in rep["checks"] if not c["passed"]]
    assert not failed, failed
    mesh, inter = rep["meshing"], rep["interference_3d"]
    assert not mesh["interference"] and mesh["teeth_in_contact"] >= 1  # 2D: at every angle of the cycle
    assert not any(inter["interference"]) and not any(inter["wave_generator_interference"])
    assert all(n >= 1 for n in inter["teeth_in_contact"]) and all(inter["wave_generator_contact"])
    for s3, s2 in zip(inter["teeth_in_contact_sections"], inter["teeth_in_contact_2d"], strict=True):
        assert all(abs(s3[k] - s2[k]) <= 1 for k in s3), (s3, s2)
    assert set(rep["parts"]) == {"flexspline", "rigid_spline", "pinion_cutter", "wave_generator"}
    for part in rep["parts"].values():
        assert part["valid"] and part["stl_watertight"]
    for sub in ("step", "stl", "3mf", "dxf", "profiles", "plots"):
        assert any((out / sub).iterdir())
    assert (out / "report.html").is_file()
    if name == "printable":
        assert rep["inputs"]["flexspline"]["print_clearance"] > 0
        assert inter["print_oversize_mm"] == {"flexspline": 0.1, "rigid_spline": 0.1}
        assert not any(inter["as_built"]["interference"])
        _check_printed_build(out, rep)
    # (`gearcad check` re-verification of a build folder is tested in test_cad_build.py)


def _check_printed_build(out, rep):
    """The printable build's printing outputs: printer checks, coupons, bill of materials, and PrusaSlicer: every
    coupon and the wave generator sliced, every printed part's mesh read with no repair (tests/test_printing.py
    holds the checks' oracles)."""
    printing = rep["printing"]
    assert printing["checks"] and all(c["passed"] for c in printing["checks"])
    assert [a["part"] for a in printing["advice"]] == ["flexspline", "rigid_spline", "wave_generator"]
    coupons = printing["coupons"]
    assert len(coupons["steps"]) >= 3
    for step in coupons["steps"]:
        assert (out / coupons["folder"] / step["flexspline"]["file"]).is_file()
    rows = list(csv.DictReader((out / "bom.csv").open(encoding="utf-8")))
    assert [r["item"] for r in rows][:3] == ["flexspline", "rigid_spline", "wave_generator"]
    for r in rows[:3]:  # printed parts: the solid's volume (the wave generator's without its balls), PETG's mass
        built = rep["parts"][r["item"]]["volume_mm3"] / 1000
        assert float(r["volume_cm3"]) == pytest.approx(built, rel=1e-3) if r["item"] != "wave_generator" else (
            0.5 * built < float(r["volume_cm3"]) <= built * (1 + 1e-3))
        assert float(r["mass_g"]) == pytest.approx(float(r["volume_cm3"]) * 1.27, rel=1e-3)
    assert any(r["item"] == "balls" and "6 mm airsoft BB" in r["description"] for r in rows)
    assert {r["description"] for r in rows if r["standard"] == "ISO 4762"} == {
        "socket head cap screw M3 x 12", "socket head cap screw M3 x 25"}
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Bill of materials" in html and "Clearance coupons" in html and "How to print each part" in html
    if shutil.which("prusa-slicer") is None:
        return
    # `gearcad slice` on the coupons (6 CPU-s each), then the smallest printed part sliced the way it slices them
    # and the two larger ones checked by PrusaSlicer (--info: manifold, no repair) without slicing: slicing the
    # flexspline and rigid spline took 51.7 and 30.6 CPU-s of this test; tests/test_printing.py slices a coupon pair
    r = run("slice", str(out), "--coupons-only")
    assert r.returncode == 0, r.stderr[-2000:]
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    files = rep["printing"]["slicing"]["files"]
    assert len(files) == 2 * len(coupons["steps"])
    for name, f in files.items():
        assert f["manifold"] == "yes" and f["gcode_bytes"] > 10_000 and f["filament_g"] > 0, name
        assert (out / "gcode" / f["gcode"]).is_file() and f"gcode/{f['gcode']}" in rep["files"]
    assert "Sliced by PrusaSlicer" in (out / "report.html").read_text(encoding="utf-8")
    slicer = find_slicer()
    assert slicer is not None
    wg = slice_stl(slicer, out / "stl" / "wave_generator.stl", out / "wave_generator.gcode",
                   rep["printing"]["slicing"]["options"][:-2])
    assert wg.info["manifold"] == "yes" and re.search(r"\d+h", wg.estimated_time)  # hours, not minutes
    for part in ("flexspline", "rigid_spline"):
        assert mesh_info(slicer, out / "stl" / f"{part}.stl")["manifold"] == "yes"  # raises on any repair


@pytest.mark.cad
def test_a_wrong_design_fails_strict_with_the_amount(tmp_path):
    """Control: no flank allowance on 100/102 teeth overlaps at the rear of the coned cup, in 2D and in 3D."""
    cfg = tmp_path / "wrong.toml"
    cfg.write_text('[meta]\nname = "wrong"\n[drive]\nmodule = 0.4\nflexspline_teeth = 100\nrigid_teeth = 102\n'
                   "[rigid]\nflank_allowance = 0.0\n")
    out = tmp_path / "wrong"
    r = run("build", str(cfg), "--out", str(out), "--strict", "-q")
    assert r.returncode == 1, r.stderr[-2000:]
    assert (out / "report.json").is_file()  # a design verdict: the folder is written
    assert re.search(r"2D meshing: interference \d\.\d+e-\d+ mm\^2", r.stderr), r.stderr
    assert re.search(r"3D interference with the rigid spline at [\d.]+ deg: \d+\.\d um deep at tooth \d+", r.stderr)
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert any(not c["passed"] and c["kind"] == "design" for c in rep["checks"])
    r = run("build", str(cfg), "--out", str(out), "-q")  # without --strict: the same warnings, exit 0
    assert r.returncode == 0 and "3D interference" in r.stderr
