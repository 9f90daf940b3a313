"""The command line and the output contract of `gearcad profiles`."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXE = [sys.executable, "-m", "gearcad.cli"]


def run(*args, cwd=None):
    return subprocess.run([*EXE, *args], capture_output=True, encoding="utf-8", cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.fixture(scope="module")
def profiles_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("p") / "default"
    r = run("profiles", str(ROOT / "templates" / "default.toml"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out


def test_profiles_contract(profiles_out):
    for name in ("hob", "flexspline", "rigid_theoretical", "rigid_fitted", "cutter"):
        path = profiles_out / "profiles" / f"{name}.csv"
        rows = list(csv.reader(path.open()))
        assert rows[0] == ["x_mm", "y_mm", "segment"]
        assert len(rows) > 1000
        assert {r[2] for r in rows[1:]} <= {"tip_arc", "line", "root_arc", "fillet", "tip_edge", "land"}
    assert (profiles_out / "plots" / "profiles.png").stat().st_size > 10_000
    assert (profiles_out / "plots" / "fit_error.png").is_file()
    rep = json.loads((profiles_out / "report.json").read_text(encoding="utf-8"))
    for key in ("module_mm", "flexspline_teeth", "rigid_teeth", "w0_mm", "center_distance_mm", "ratio"):
        assert key in rep["drive"]
    for key in ("pressure_angle_deg", "profile_shift_coefficient", "k", "b_mm", "tip_arc", "root_arc"):
        assert key in rep["hob"]
    assert set(rep["hob"]["tip_arc"]) == {"radius_mm", "center_mm"}
    for key in ("pitch_radius_mm", "tip_radius_mm", "root_radius_mm"):
        assert key in rep["flexspline"]
    for key in ("tip_arc", "root_arc", "k", "b_mm", "pressure_angle_deg", "rms_mm", "max_mm"):
        assert key in rep["rigid_fit"]
    for key in ("teeth", "pitch_radius_mm", "center_distance_mm", "root_radius_mm", "roundtrip_max_mm"):
        assert key in rep["cutter"]
    assert rep["drive"]["ratio"] == pytest.approx(-80.0)


def test_profiles_reproducible(profiles_out, tmp_path):
    out2 = tmp_path / "again"
    assert run("profiles", str(ROOT / "templates" / "default.toml"), "--out", str(out2), "-q").returncode == 0
    for p in (profiles_out / "profiles").glob("*.csv"):
        assert p.read_bytes() == (out2 / "profiles" / p.name).read_bytes()
    a = json.loads((profiles_out / "report.json").read_text(encoding="utf-8"))
    b = json.loads((out2 / "report.json").read_text(encoding="utf-8"))
    a.pop("timings"), b.pop("timings")
    assert a == b


def test_same_inputs_may_overwrite_other_needs_force(profiles_out, tmp_path):
    cfg = tmp_path / "other.toml"
    cfg.write_text((ROOT / "templates" / "default.toml").read_text(encoding="utf-8")
                   .replace("flexspline_teeth = 160", "flexspline_teeth = 158")
                   .replace("rigid_teeth = 162", "rigid_teeth = 160"))
    r = run("profiles", str(cfg), "--out", str(profiles_out))
    assert r.returncode == 2 and "--force" in r.stderr
    # rerun of the same config into its own folder is fine
    assert run("profiles", str(ROOT / "templates" / "default.toml"), "--out", str(profiles_out), "-q").returncode == 0


@pytest.mark.parametrize(
    "patch, key",
    [
        (("module = 0.5", "module = -0.5"), "drive.module"),
        (("module = 0.5", "modul = 0.5"), "drive.modul"),
        (("pressure_angle = 20.0", 'pressure_angle = "20"'), "hob.pressure_angle"),
        (("rigid_teeth = 162", "rigid_teeth = 163"), "drive.rigid_teeth"),
        (("addendum = 0.9", "addendum = nan"), "hob.addendum"),
    ],
)
def test_bad_input_exit_2_one_line_no_output(tmp_path, patch, key):
    cfg = tmp_path / "bad.toml"
    text = (ROOT / "templates" / "default.toml").read_text(encoding="utf-8")
    assert patch[0] in text
    cfg.write_text(text.replace(patch[0], patch[1], 1))
    out = tmp_path / "out"
    r = run("profiles", str(cfg), "--out", str(out))
    assert r.returncode == 2
    assert key in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
    assert not any(p.name.startswith(".out") for p in tmp_path.iterdir())


def test_missing_file_and_bad_toml(tmp_path):
    r = run("profiles", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "no such file" in r.stderr
    bad = tmp_path / "x.toml"
    bad.write_text("[drive\nmodule=1")
    r = run("profiles", str(bad))
    assert r.returncode == 2 and "TOML" in r.stderr


def test_templates_and_new(tmp_path):
    r = run("templates")
    assert r.returncode == 0 and "default" in r.stdout
    r = run("new", "mydrive", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "mydrive.toml").read_text(encoding="utf-8")
    assert 'name = "mydrive"' in text
    assert run("new", "mydrive", cwd=tmp_path).returncode == 2  # exists
    assert run("new", "x", "--from", "nonexistent", cwd=tmp_path).returncode == 2


def test_help_everywhere():
    for cmd in ([], ["profiles"], ["new"], ["templates"]):
        r = run(*cmd, "--help")
        assert r.returncode == 0 and "Usage" in r.stdout


def test_readme_reference_is_current():
    from gearcad.config import README_END, README_START, config_reference

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split(README_START, 1)[1].split(README_END, 1)[0].strip()
    assert block == config_reference().strip(), "run `python -m gearcad.config` to refresh README.md"
