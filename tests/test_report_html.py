"""report.html is self-contained and renders in a real browser (headless Chromium)."""

from __future__ import annotations

import re

import pytest

from gearcad.config import load_config
from gearcad.pipeline import run_profiles
from tests import browser
from tests.test_cli import ROOT


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    design, meta = load_config(ROOT / "templates" / "default.toml")
    folder = tmp_path_factory.mktemp("html") / "default"
    run_profiles(design, meta, folder)
    return folder


def test_self_contained(out):
    text = (out / "report.html").read_text(encoding="utf-8")
    # no external resources: every image is inline, no scripts or links to fetch
    assert not re.search(r"""(src|href)=["'](?!data:)""", text)
    assert text.count("data:image/png;base64,") >= 2
    for needle in ("hob (input)", "fitted rigid spline", "pressure angle", "Checks", "Files"):
        assert needle in text


def test_renders_in_headless_chromium(out, tmp_path):
    shot = tmp_path / "report.png"
    browser.run(out / "report.html", tmp_path / "profile", f"--screenshot={shot}")
    from matplotlib.image import imread

    img = imread(shot)
    assert img.shape[0] == 2000 and img.shape[1] == 1200
    # a rendered page: mostly white background with real content (text, tables, plots)
    gray = img[..., :3].mean(axis=2)
    assert 0.6 < gray.mean() < 0.99
    assert (gray < 0.5).mean() > 0.01


def test_checks_table_shows_the_verdicts_of_report_json(out, tmp_path):
    """report.html judges nothing itself: flip one verdict in report.json and the page shows it failed."""
    import json

    from gearcad.report.html import write_html

    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    rows = report["checks"]
    assert rows and all(r["passed"] for r in rows)
    assert {"CTC fit: tangency of line and arcs", "cutter round trip: shaped vs fitted rigid spline"} <= {
        r["check"] for r in rows}
    text = write_html(report, out).read_text(encoding="utf-8")
    assert ">FAIL<" not in text
    rows[1] = rows[1] | {"passed": False, "value": 123.456}
    folder = tmp_path / "flipped"
    folder.mkdir()
    text = write_html(report, folder).read_text(encoding="utf-8")
    assert text.count(">FAIL<") == 1 and "123.456" in text


def test_html_holds_no_thresholds():
    """No comparison with a numeric limit in the code that lays out the page (number formatting aside)."""
    import inspect

    import gearcad.report.html as page

    for fn in (page._checks, page.write_html, page._table):
        assert not re.search(r"[<>]=?\s*\d*\.?\d+e-\d+", inspect.getsource(fn)), fn.__name__


def test_cage_card_shows_the_cage_check_of_report_json(tmp_path):
    """The wave-generator card shows report.json's ``interference_3d.cage`` figures and verdicts as they are (a
    control: the same report with a ball in its window wall at one angle shows one FAIL there)."""
    from gearcad.report.html import write_html

    cage = {"angles_deg": [0.0, 45.0], "min_ball_clearance_mm": [0.119987, 0.113711],
            "max_ball_clearance_mm": [0.120013, 0.126333], "worst_ball": ["ball_07", "ball_31"],
            "interference": [False, False], "race_clearance_mm": {"inner_race": 0.480004, "outer_race": 0.460602},
            "race_interference": False, "pocket_clearance_mm": 0.12}
    report = {"name": "caged", "wave_generator": {"type": "ball_bearing", "deformation_model": "cosine"},
              "interference_3d": {"cage": cage}}
    text = write_html(report, tmp_path).read_text(encoding="utf-8")
    for figure in ("0.119987", "0.126333", "ball_31", "0.480004", "0.460602", "Cage (3D check)"):
        assert figure in text, figure
    assert ">FAIL<" not in text and text.count(">pass<") == 3
    bad = {**cage, "interference": [False, True], "min_ball_clearance_mm": [0.119987, -0.002345]}
    text = write_html({**report, "interference_3d": {"cage": bad}}, tmp_path).read_text(encoding="utf-8")
    assert text.count(">FAIL<") == 1 and "-0.002345" in text
