"""GLB export and report.html's 3D view (fast tier: small synthetic meshes, no CAD).

The GLB is re-read by pygltflib (not its writer) and by the browser's loader;
the page is rendered in headless Chromium (WebGL through SwiftShader) and the
canvas counted for drawn pixels, with a corrupted file as the control.
"""

from __future__ import annotations

import base64
import json
import re
import struct
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gearcad.checks import CheckError
from gearcad.checks.glb import check_glb, read_glb
from gearcad.report.glb import MeshPart, linear_from_srgb, srgb_from_linear, write_glb
from gearcad.report.html import write_html
from tests import browser

RED, BLUE = (0.85, 0.12, 0.1), (0.1, 0.25, 0.85)


def _part(name: str, mesh: trimesh.Trimesh, color) -> MeshPart:
    return MeshPart(name, np.asarray(mesh.vertices), np.asarray(mesh.faces), color)


def _models() -> dict[str, list[MeshPart]]:
    ring = trimesh.creation.annulus(r_min=12.0, r_max=20.0, height=10.0, sections=96)
    hub = trimesh.creation.cylinder(radius=11.0, height=30.0, sections=64)
    twisted = ring.copy()
    twisted.vertices[:, 0] *= 1.1  # an "elliptical" ring
    return {"assembly": [_part("ring", ring, RED), _part("hub", hub, BLUE)],
            "assembly_deformed": [_part("ring_deformed", twisted, RED), _part("hub", hub, BLUE)]}


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    """A report folder with two GLB models and the report.html that embeds them."""
    folder = tmp_path_factory.mktemp("viewer")
    models = {}
    for key, parts in _models().items():
        rel = f"glb/{key}.glb"
        models[key] = {"file": rel, "label": key.replace("_", " "), **check_glb(_write(folder / rel, parts), parts)}
    write_html({"name": "viewer test", "glb": {"reader": "pygltflib", "models": models}}, folder)
    return folder


def _write(path: Path, parts: list[MeshPart]) -> Path:
    write_glb(path, parts)
    return path


def test_srgb_round_trip():
    for c in np.linspace(0.0, 1.0, 101):
        assert abs(srgb_from_linear(linear_from_srgb(c)) - c) < 1e-12
    assert linear_from_srgb(0.5) == pytest.approx(0.214, abs=1e-3)


def test_glb_round_trip_and_layout(tmp_path):
    parts = _models()["assembly"]
    path = _write(tmp_path / "a.glb", parts)
    got = check_glb(path, parts)
    assert got["parts"] == ["ring", "hub"]
    assert got["triangles"] == {p.name: len(p.triangles) for p in parts}
    back = {p.name: p for p in read_glb(path)}
    assert back["ring"].color == pytest.approx(RED, abs=1e-9)
    # GLB container (glTF 2.0 binary): magic, version 2, total length, a JSON chunk then a BIN chunk, 4-byte aligned
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, json_type = struct.unpack_from("<II", data, 12)
    bin_len, bin_type = struct.unpack_from("<II", data, 20 + json_len)
    assert json_type == 0x4E4F534A and bin_type == 0x004E4942 and json_len % 4 == 0 and bin_len % 4 == 0
    assert 28 + json_len + bin_len == len(data)
    doc = json.loads(data[20:20 + json_len])
    assert doc["asset"]["version"] == "2.0"
    assert [n["name"] for n in doc["nodes"]] == ["ring", "hub"]
    assert "NORMAL" not in doc["meshes"][0]["primitives"][0]["attributes"]
    # same meshes, same bytes
    assert _write(tmp_path / "b.glb", parts).read_bytes() == data


@pytest.mark.parametrize("fault", ["name", "order", "triangle", "vertex", "color"])
def test_check_glb_catches(tmp_path, fault):
    """Control: the re-read check fails when the file does not hold the meshes it claims to."""
    parts = _models()["assembly"]
    path = _write(tmp_path / "a.glb", parts)
    ring = parts[0]
    bad = {"name": [replace(ring, name="rim"), parts[1]],
           "order": parts[::-1],
           "triangle": [replace(ring, triangles=ring.triangles[:-1]), parts[1]],
           "vertex": [replace(ring, vertices=ring.vertices + np.array([0.0, 0.0, 1e-3])), parts[1]],
           "color": [replace(ring, color=(0.85, 0.13, 0.1)), parts[1]]}[fault]
    with pytest.raises(CheckError):
        check_glb(path, bad)


def test_rotated_z_turns_about_the_axis():
    p = _models()["assembly"][0]
    q = p.rotated_z(np.pi / 2)
    assert np.allclose(q.vertices[:, 0], -p.vertices[:, 1]) and np.allclose(q.vertices[:, 1], p.vertices[:, 0])
    assert np.array_equal(q.vertices[:, 2], p.vertices[:, 2])


def test_page_is_self_contained(page):
    text = (page / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)=["'](?!data:)""", text)
    assert not re.search(r"""(fetch|import)\(\s*["']https?:""", text)
    assert text.count("type='application/octet-stream'") == 2
    assert "var OGL=" in text


def reddish(pixels: np.ndarray) -> np.ndarray:
    return (pixels[..., 0] > pixels[..., 2] + 0.15) & browser.drawn(pixels)


def test_browser_reads_the_glb_and_draws_it(page, tmp_path):
    info = browser.viewer_info(page, tmp_path)
    assert info["error"] is None and info["frames"] >= 1 and info["shown"] == "assembly"
    for key, parts in _models().items():
        assert info["models"][key]["parts"] == [{"name": p.name, "triangles": len(p.triangles)} for p in parts]
    px = browser.canvas_pixels(page, tmp_path, info["canvas"])
    assert px.shape[0] > 300 and px.shape[1] > 600
    assert 0.03 < browser.drawn(px).mean() < 0.9  # the model covers part of the canvas
    assert reddish(px).mean() > 0.005  # the ring's material colour reached the screen
    assert ((px[..., 2] > px[..., 0] + 0.15) & browser.drawn(px)).mean() > 0.005  # and the hub's


def test_hidden_part_and_deformed_model(page, tmp_path):
    suffix = "#gc-model=assembly_deformed&gc-hide=ring_deformed"
    info = browser.viewer_info(page, tmp_path, suffix)
    assert info["shown"] == "assembly_deformed" and info["hidden"] == ["ring_deformed"]
    px = browser.canvas_pixels(page, tmp_path, info["canvas"], suffix)
    assert browser.drawn(px).mean() > 0.01 and reddish(px).mean() == 0.0  # the hub alone


def test_corrupted_glb_leaves_a_blank_canvas(page, tmp_path):
    """Control: with a broken GLB the page reports the error and draws nothing."""
    bad = tmp_path / "bad"
    bad.mkdir()
    text = (page / "report.html").read_text(encoding="utf-8")
    glb = base64.b64encode(b"glTF").decode()[:5]  # the file's magic, as it starts the base64 text
    assert text.count(f">{glb}") == 2
    (bad / "report.html").write_text(text.replace(f">{glb}", ">AAAAA"), encoding="utf-8")
    info = browser.viewer_info(bad, tmp_path)
    assert info["error"] and "canvas" not in info
    dom_rect = browser.viewer_info(page, tmp_path)["canvas"]  # same layout as the good page
    px = browser.canvas_pixels(bad, tmp_path, dom_rect)
    assert browser.drawn(px).mean() == 0.0  # nothing but the background colour


def _dense() -> list[MeshPart]:
    """A finely meshed ring and hub (the assembly's shapes with 12 times the sections)."""
    ring = trimesh.creation.annulus(r_min=12.0, r_max=20.0, height=10.0, sections=1200)
    hub = trimesh.creation.cylinder(radius=11.0, height=30.0, sections=800)
    return [_part("ring", ring, RED), _part("hub", hub, BLUE)]


def test_decimated_meets_the_budget_near_the_original():
    """Vertex clustering: at most the budget, every vertex within a cell diagonal of the original's, on a grid
    at the budget's edge (control: half its cell exceeds the budget), the same bytes on every run."""
    from scipy.spatial import cKDTree

    from gearcad.report.glb import clustered, decimated

    parts = _dense()
    full = sum(len(p.triangles) for p in parts)
    same, cell = decimated(parts, full)
    assert cell == 0.0 and same == parts  # within the budget: unchanged
    budget = full // 4
    light, cell = decimated(parts, budget)
    assert 0.0 < cell < 1.0 and 0.8 * budget < sum(len(p.triangles) for p in light) <= budget
    assert [p.name for p in light] == ["ring", "hub"] and [p.color for p in light] == [RED, BLUE]
    for p, q in zip(parts, light, strict=True):
        dist, _ = cKDTree(p.vertices).query(q.vertices)
        assert dist.max() <= cell * np.sqrt(3)
        assert q.triangles.max() == len(q.vertices) - 1  # compact: every vertex used
    origin = np.vstack([p.vertices for p in parts]).min(axis=0)
    finer = sum(len(clustered(p, 0.5 * cell, origin).triangles) for p in parts)
    assert finer > budget  # control: not coarser than the budget needs
    again, _ = decimated(parts, budget)
    assert all(np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
               for a, b in zip(light, again, strict=True))


def _view_folder(folder: Path, mode: str, budget: int = 3000) -> Path:
    """A report folder as a build writes it with ``report.viewer = mode``: glb/ files and the view's copies."""
    from gearcad.checks.glb import check_view_glbs
    from gearcad.report.glb import decimated

    dense = _dense()
    sources = {"assembly": dense, "assembly_deformed": [replace(dense[0], name="ring_deformed"), dense[1]]}
    models, view = {}, {}
    for key, parts in sources.items():
        rel = f"glb/{key}.glb"
        models[key] = {"file": rel, "label": key.replace("_", " "), **check_glb(_write(folder / rel, parts), parts)}
        if mode == "decimated":
            view[key] = decimated(parts, budget)
            _write(folder / "glb" / "view" / f"{key}.glb", view[key][0])
    section = {"reader": "pygltflib", "models": models,
               "view": check_view_glbs(folder, view, models, mode, budget)}
    write_html({"name": "viewer test", "glb": section}, folder)
    return folder


def test_page_embeds_the_decimated_models_and_draws_them(tmp_path):
    """report.viewer = decimated: the page holds the glb/view copies, not the full files, and Chromium draws
    them with their triangle counts; full embeds the glb/ files; off leaves the 3D view out (controls)."""
    light = _view_folder(tmp_path / "decimated", "decimated")
    full = _view_folder(tmp_path / "full", "full")
    off = _view_folder(tmp_path / "off", "off")
    text = {k: (f / "report.html").read_text(encoding="utf-8") for k, f in
            (("decimated", light), ("full", full), ("off", off))}
    for key in ("assembly", "assembly_deformed"):
        small = base64.b64encode((light / "glb" / "view" / f"{key}.glb").read_bytes()).decode()
        large = base64.b64encode((light / "glb" / f"{key}.glb").read_bytes()).decode()
        assert small in text["decimated"] and large not in text["decimated"] and large in text["full"]
    assert len(text["decimated"]) < 0.5 * len(text["full"])
    assert "3D view" not in text["off"] and "application/octet-stream" not in text["off"]
    info = browser.viewer_info(light, tmp_path)
    assert info["error"] is None and info["frames"] >= 1
    for key in ("assembly", "assembly_deformed"):
        parts = read_glb(light / "glb" / "view" / f"{key}.glb")
        assert sum(len(p.triangles) for p in parts) <= 3000
        assert info["models"][key]["parts"] == [{"name": p.name, "triangles": len(p.triangles)} for p in parts]
    px = browser.canvas_pixels(light, tmp_path, info["canvas"])
    assert 0.03 < browser.drawn(px).mean() < 0.9 and reddish(px).mean() > 0.005


def test_verdict_rows_hold_the_view_to_its_budget():
    """report.html's checks table: a row per decimated view model, failing when it exceeds the budget (control)."""
    from gearcad.checks.verdicts import _glb_rows

    full = {"file": "glb/assembly.glb", "triangles": {"ring": 9600, "hub": 3200}}
    shown = {"file": "glb/view/assembly.glb", "triangles": {"ring": 2000, "hub": 900}, "cell_mm": 0.2}
    report = {"parts": {"ring": {"stl_triangles": 9600}, "hub": {"stl_triangles": 3200}},
              "glb": {"reader": "pygltflib", "models": {"assembly": full},
                      "view": {"mode": "decimated", "triangle_budget": 3000, "models": {"assembly": shown}}}}
    rows = _glb_rows(report)
    assert [r["passed"] for r in rows] == [True, True] and rows[1]["value"] == 2900
    report["glb"]["view"]["triangle_budget"] = 2800
    assert [r["passed"] for r in _glb_rows(report)] == [True, False]
    report["glb"]["view"] = {"mode": "full", "models": {"assembly": {**full, "cell_mm": 0.0}}}
    assert len(_glb_rows(report)) == 1  # the full files are the glb/ rows already
