"""CAD tier: the balls in the wave generator's files -- one geodesic sphere grid in the STL, checked in closed form
against each B-rep sphere, and the ball plane in the DXF -- each check with its controls."""

from __future__ import annotations

import math
from types import SimpleNamespace

import ezdxf
import numpy as np
import pytest
from build123d import Compound, Solid
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
from OCP.gp import gp_Pnt
from OCP.IMeshTools import IMeshTools_MeshAlgoType, IMeshTools_Parameters

from gearcad.cad.export import write_dxf, write_stl
from gearcad.cad.tessellate import sphere_grid
from gearcad.cad.wave_generator import build_wave_generator
from gearcad.checks import CheckError
from gearcad.checks.ball_files import (
    _RECORD,
    check_ball_meshes,
    check_ball_plane,
    read_stl_corners,
    sphere_mesh_findings,
    triangle_distances,
)
from gearcad.checks.mesh import solid_meshes
from gearcad.design import DriveDesign

pytestmark = pytest.mark.cad

CHORD = 0.01  # mm, the default export.stl_linear_tolerance
ANGLE = math.radians(DriveDesign().export.stl_angular_tolerance)


@pytest.fixture(scope="module")
def wg():
    return build_wave_generator(DriveDesign())


@pytest.fixture(scope="module")
def stl(wg, tmp_path_factory):
    path = tmp_path_factory.mktemp("balls") / "wave_generator.stl"
    write_stl(wg.shape, path, CHORD, ANGLE)
    return path


def _ball_triangles(path, centre: np.ndarray, radius: float) -> np.ndarray:
    """The triangles of the file whose three corners are on the sphere (to 1e-5 mm): one ball's."""
    corners = read_stl_corners(path)
    on = np.abs(np.linalg.norm(corners - centre, axis=2) - radius).max(axis=1) < 1e-5
    return corners[on]


def test_occ_sphere_mesh_is_twice_the_chord():
    """BRepMesh with the build's settings (Watson, 0.01 mm absolute, 11.5 deg) leaves triangles of a 4 mm ball
    0.0206 mm inside the sphere -- twice the chord, at the equator (measured; last session's note said 0.10 mm at the
    poles, which does not reproduce): the closed-form check refuses it (a control); the geodesic grid is within the
    chord everywhere."""
    centre = np.array([30.0, 5.0, 12.0])
    shape = Solid(BRepPrimAPI_MakeSphere(gp_Pnt(*centre), 2.0).Shape())
    params = IMeshTools_Parameters()
    params.MeshAlgo = IMeshTools_MeshAlgoType.IMeshTools_MeshAlgoType_Watson
    params.Deflection, params.Angle, params.Relative = CHORD, ANGLE, False
    BRepMesh_IncrementalMesh(shape.wrapped, params)
    mesh = solid_meshes(Compound(children=[shape]))[0]
    occ = mesh.vertices[mesh.faces]
    depth = 2.0 - triangle_distances(occ, centre)
    assert len(occ) == 2020 and depth.max() > 2 * CHORD  # measured 0.02060 mm
    _, bad = sphere_mesh_findings(occ, centre, 2.0, CHORD, 1e-9)
    assert any("inside the sphere" in b for b in bad)
    unit, tris = sphere_grid(2.0, CHORD)
    grid = unit[tris] + centre
    assert len(tris) == 1280 and (2.0 - triangle_distances(grid, centre)).max() <= CHORD
    fig, bad = sphere_mesh_findings(grid, centre, 2.0, CHORD, 1e-12)
    assert not bad and fig["euler_characteristic"] == 2 and fig["max_chord_mm"] == pytest.approx(0.009057, abs=1e-6)
    # the next coarser grid (frequency 7, 980 triangles) is 0.0118 mm deep: the grid is the coarsest within the chord
    assert len(sphere_grid(2.0, 0.0119)[1]) == 980


def test_triangle_distance_against_sampling():
    """The closed-form least distance of a triangle from a point against dense barycentric samples, for feet of the
    perpendicular inside and outside the triangle."""
    rng = np.random.default_rng(7)
    tri = rng.normal(size=(40, 3, 3))
    point = rng.normal(size=3)
    u, v = (g.ravel() for g in np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301)))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    samples = tri[:, None, 0] + u[None, :, None] * (tri[:, None, 1] - tri[:, None, 0]) + \
        v[None, :, None] * (tri[:, None, 2] - tri[:, None, 0])
    brute = np.linalg.norm(samples - point, axis=2).min(axis=1)
    exact = triangle_distances(tri, point)
    assert np.all(exact <= brute + 1e-12) and np.all(brute - exact < 2e-2 * np.ptp(tri, axis=1).max(axis=1))


def test_every_ball_of_the_written_stl(wg, stl):
    """The default wave generator's 39 balls in its STL: each on its B-rep sphere, within the chord, outward,
    closed, volume within the inscribed bounds."""
    res = check_ball_meshes(stl, wg, CHORD)
    assert res["count"] == 39 and res["triangles_per_ball"] == [1280]
    assert res["max_chord_mm"] <= CHORD and res["max_radial_error_mm"] <= res["vertex_tolerance_mm"] < 1e-5
    lo = (1 - CHORD / 2.0) ** 3 - 1
    assert lo < res["volume_rel_error"][0] <= res["volume_rel_error"][1] < 0


@pytest.mark.parametrize("fault, finding", [
    ("centre moved 1 um", "off the sphere"),
    ("a missing triangle", "not closed"),
    ("a flipped triangle", "face inwards"),
])
def test_ball_mesh_controls(wg, stl, fault, finding):
    """Each fault in one ball's triangles of the written file is caught."""
    from gearcad.checks.ball_contact import built_balls

    _, centres, radii = built_balls(wg)
    tris = _ball_triangles(stl, centres[4], float(radii[4]))
    assert len(tris) == 1280
    centre = centres[4]
    if fault == "centre moved 1 um":
        centre = centre + [0.0, 0.0, 1e-3]
    elif fault == "a missing triangle":
        tris = tris[1:]
    else:
        tris = tris.copy()
        tris[7] = tris[7][[0, 2, 1]]
    _, bad = sphere_mesh_findings(tris, centre, float(radii[4]), CHORD, 6.7e-6)
    assert any(finding in b for b in bad), bad


def test_a_damaged_stl_is_refused_by_the_build_check(wg, stl, tmp_path):
    """End to end: the file with one triangle of ball_05 dropped fails ``check_ball_meshes``, naming the ball."""
    from gearcad.checks.ball_contact import built_balls

    _, centres, radii = built_balls(wg)
    data = stl.read_bytes()
    records = np.frombuffer(data, dtype=_RECORD, offset=84)
    on = np.abs(np.linalg.norm(records["corners"].astype(float) - centres[4], axis=2) - radii[4]).max(axis=1) < 1e-5
    keep = np.delete(records, np.nonzero(on)[0][3])
    bad = tmp_path / "bad.stl"
    bad.write_bytes(data[:80] + np.uint32(len(keep)).tobytes() + keep.tobytes())
    with pytest.raises(CheckError, match="ball_05: the mesh is not closed"):
        check_ball_meshes(bad, wg, CHORD)


def test_balls_on_the_axes(tmp_path):
    """The grid does not depend on where the ball is: balls on +x (the sphere's parametric seam, source_hob's bug
    last session), -x, +y and off the axes all pass, through the STL writer."""
    centres = [(25.0, 0.0, 3.0), (-25.0, 0.0, 3.0), (0.0, 25.0, 3.0), (17.0, -9.0, 1.0)]
    balls = []
    for i, c in enumerate(centres):
        b = Solid(BRepPrimAPI_MakeSphere(gp_Pnt(*c), 3.0).Shape())
        b.label = f"ball_{i + 1:02d}"
        balls.append(b)
    shape = Compound(children=balls)
    path = tmp_path / "balls.stl"
    write_stl(shape, path, CHORD, ANGLE)
    res = check_ball_meshes(path, SimpleNamespace(shape=shape), CHORD)
    assert res["count"] == 4 and res["max_chord_mm"] <= CHORD


def _moved(src, dst, layer: str, dx: float, first_only: bool = False) -> None:
    doc = ezdxf.readfile(str(src))
    for e in doc.modelspace().query(f'*[layer=="{layer}"]'):
        e.translate(dx, 0.0, 0.0)
        if first_only:
            break
    doc.saveas(str(dst))


def test_ball_plane_in_the_dxf(wg, tmp_path):
    """The drawing's ball plane: 39 circles on BALLS where the B-rep's balls are, each touching both groove lines on
    GROOVES within the curves' deviation; no CAGE layer without a cage. Controls: one circle moved 1 um, the groove
    lines moved 20 um (and 20 nm) are flagged."""
    path = tmp_path / "wave_generator.dxf"
    counts = write_dxf(wg, path)
    # 8 B-spline pieces per loop: cam, inner race land, outer race bore and outside, two groove bottoms; hub bore
    assert counts == {"SPLINE": 6 * 8, "CIRCLE": 1 + 39}
    msp = ezdxf.readfile(str(path)).modelspace()
    assert len(msp.query('CIRCLE[layer=="BALLS"]')) == 39 and len(msp.query('SPLINE[layer=="GROOVES"]')) == 2 * 8
    res = check_ball_plane(path, wg)
    assert res["balls"] == 39 and res["max_centre_offset_mm"] < 1e-9 and res["cage_entities"] == 0
    assert max(map(abs, res["groove_gap_um"])) <= res["tolerance_um"] < 0.01
    _moved(path, tmp_path / "circle.dxf", "BALLS", 1e-3, first_only=True)
    with pytest.raises(CheckError, match="from its ball's centre"):
        check_ball_plane(tmp_path / "circle.dxf", wg)
    for dx in (0.02, 2e-5):
        _moved(path, tmp_path / "grooves.dxf", "GROOVES", dx)
        with pytest.raises(CheckError, match="from a groove line"):
            check_ball_plane(tmp_path / "grooves.dxf", wg)
