"""CAD tier: the ball-bearing wave generator's window cage (solid, design volume, 3D check), with controls."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

from gearcad.cad.wave_generator import build_wave_generator
from gearcad.checks.ball_contact import cage_clearances, cage_findings
from gearcad.checks.folder import wave_generator_volume
from gearcad.design import DriveDesign, DriveInputs, WaveGeneratorInputs
from gearcad.geometry import ball_bearing
from gearcad.geometry.kinematics import deformation_for_design
from gearcad.occ import count_solids, is_valid, volume

pytestmark = pytest.mark.cad

SMALL = DriveInputs(module=0.5, flexspline_teeth=80, rigid_teeth=82)


def _caged(**wave_generator) -> DriveDesign:
    return DriveDesign(drive=SMALL, wave_generator=WaveGeneratorInputs(cage=True, **wave_generator))


@pytest.fixture(scope="module")
def caged():
    d = _caged()
    return d, build_wave_generator(d)


def _half_plane(point: np.ndarray, normal: np.ndarray, size: float) -> shapely.Polygon:
    """The points ``p`` with ``(p - point) . normal >= 0`` within ``size``."""
    t = np.array([-normal[1], normal[0]])
    return shapely.Polygon([point + size * t, point - size * t, point - size * t + size * normal,
                            point + size * t + size * normal])


def test_window_cage_solid(caged):
    """The cage: one valid solid; every ball exactly the pocket clearance from it (OCC's B-rep distance, ball solid
    to cage solid); its volume the annulus times the width less every window (shapely areas of dense sections)."""
    d, wg = caged
    lay = d.ball_bearing
    parts = {c.label: c for c in wg.shape.children}
    cage = parts["cage"]
    assert is_valid(cage) and count_solids(cage) == 1 and count_solids(wg.shape) == 4 + lay.ball_count

    def distance(a, b) -> float:
        ext = BRepExtrema_DistShapeShape(a.wrapped, b.wrapped)
        assert ext.IsDone()
        return ext.Value()

    gaps = [distance(parts[f"ball_{i + 1:02d}"], cage) for i in range(lay.ball_count)]
    assert np.allclose(gaps, lay.cage.pocket_clearance, atol=1e-6)
    # volume: section areas from the loops' dense points, windows as the region between their two wall planes
    outside = shapely.Polygon(np.vstack([c.points(np.linspace(0, 1, 400))[:-1] for c in wg.loops["cage_outside"]]))
    bore = shapely.Polygon(np.vstack([c.points(np.linspace(0, 1, 400))[:-1] for c in wg.loops["cage_bore"]]))
    annulus = outside.difference(bore)
    from gearcad.checks.ball_contact import _window_walls  # the walls' planes, read from the B-rep

    walls = _window_walls(cage.wrapped)
    centres = np.array([[parts[f"ball_{i + 1:02d}"].center().X, parts[f"ball_{i + 1:02d}"].center().Y]
                        for i in range(lay.ball_count)])
    window_area = 0.0
    for c in centres:  # a window: the annulus between the ball's two nearest walls, on the ball's side of each
        region = annulus
        for w in walls[np.argsort(np.linalg.norm(walls[:, :2] - c, axis=1))[:2]]:
            region = region.intersection(_half_plane(w[:2], w[2:] * np.sign(np.dot(c - w[:2], w[2:])),
                                                     10 * lay.pitch_radius))
        window_area += region.area
    reach = lay.cage.pocket_diameter / 2
    expected = annulus.area * lay.cage.width - window_area * 2 * reach
    assert volume(cage) == pytest.approx(expected, rel=1e-4)
    # the whole caged wave generator against gearcad check's expectation from the design (windows on the
    # osculating circle), within its tolerance
    design = wave_generator_volume(d)
    assert abs(volume(wg.shape) - design.volume_mm3) <= design.tolerance_mm3


def test_cage_in_the_3d_check(caged):
    """The cage's check: every ball the pocket clearance from its window walls at zero (B-rep planes), close to it
    at the other angles; the cage clear of both races by about its land clearance."""
    d, wg = caged
    lay = d.ball_bearing
    r = cage_clearances(d, wg, [0.0, 1.5, 45.0], deformation_for_design(d))
    assert r["min_ball_clearance_mm"][0] == pytest.approx(lay.cage.pocket_clearance, abs=1e-4)
    assert r["max_ball_clearance_mm"][0] == pytest.approx(lay.cage.pocket_clearance, abs=1e-6)
    assert min(r["min_ball_clearance_mm"]) > 0.5 * lay.cage.pocket_clearance and not any(r["interference"])
    assert r["race_clearance_mm"]["inner_race"] == pytest.approx(lay.cage.land_clearance, abs=1e-5)
    assert 0.5 * lay.cage.land_clearance < r["race_clearance_mm"]["outer_race"] <= lay.cage.land_clearance + 1e-5
    assert not r["race_interference"] and not cage_findings(r)


@pytest.mark.parametrize("name, value, finding", [("POCKET_CLEARANCE", -0.01, "into its cage window"),
                                                  ("CAGE_LAND", -0.02, "the cage touches the")])
def test_cage_check_controls(monkeypatch, name, value, finding):
    """Controls: pockets 0.01 D smaller than the ball (the ball in the window walls), and a cage 0.02 G thicker
    than the race gap on each side (into both races), are flagged with the ball or race named."""
    monkeypatch.setattr(ball_bearing, name, value)
    d = _caged()
    wg = build_wave_generator(d)
    r = cage_clearances(d, wg, [0.0, 1.5], deformation_for_design(d))
    found = cage_findings(r)
    assert any(finding in f for f in found), found
    if name == "POCKET_CLEARANCE":
        assert all(r["interference"]) and r["min_ball_clearance_mm"][0] == pytest.approx(
            -0.01 * d.ball_bearing.ball_diameter, abs=1e-4)
    else:
        assert r["race_interference"] and all(v < 0 for v in r["race_clearance_mm"].values())


def test_cage_on_its_dxf_layer(caged, tmp_path):
    """The caged drawing: the cage's two walls on layer CAGE, the ball plane still checked (and a drawing without
    the CAGE layer refused for a caged wave generator: a control)."""
    import ezdxf

    from gearcad.cad.export import write_dxf
    from gearcad.checks import CheckError
    from gearcad.checks.ball_files import check_ball_plane

    _, wg = caged
    path = tmp_path / "wave_generator.dxf"
    write_dxf(wg, path)
    res = check_ball_plane(path, wg)
    assert res["cage_entities"] == 2 * len(wg.loops["cage_outside"]) and res["balls"] == wg.info["ball_bearing"][
        "ball_count"]
    doc = ezdxf.readfile(str(path))
    for e in doc.modelspace().query('*[layer=="CAGE"]'):
        doc.modelspace().delete_entity(e)
    doc.saveas(str(tmp_path / "no_cage.dxf"))
    with pytest.raises(CheckError, match="0 entities on layer CAGE"):
        check_ball_plane(tmp_path / "no_cage.dxf", wg)
