"""CAD tier: `gearcad build` / `gearcad check`, every exported file re-read, byte-identical re-export."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from gearcad.report.glb import MeshPart, write_glb
from tests import browser
from tests.test_step_structure import _bump_a_digit, _edit, _entity_of

pytestmark = pytest.mark.cad

ROOT = Path(__file__).resolve().parents[1]
# A small drive in contact as designed: at deformation coefficient 1.0 (the default) this 60/62 drive has an
# angle with no tooth in 2D contact (rear 0.50 um backlash at best, middle 30, front 20 um) and no 3D contact at
# 0 deg; at 1.02 every angle has teeth in contact (rear 0.93, front 0.50 um), without interference.
CONFIG = """
[meta]
name = "small"
[drive]
module = 0.5
flexspline_teeth = 60
rigid_teeth = 62
deformation_coefficient = 1.02
[rigid]
profile = "{profile}"
"""


def run(*args, seed="0"):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONHASHSEED": seed}
    return subprocess.run([sys.executable, "-m", "gearcad.cli", *args], capture_output=True, encoding="utf-8", env=env)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("b")
    cfg = tmp / "small.toml"
    cfg.write_text(CONFIG.format(profile="fitted"))
    a, b = tmp / "a", tmp / "b"
    r = run("build", str(cfg), "--out", str(a), "-q")
    assert r.returncode == 0, r.stderr
    # no interference and contact as designed, 2D and 3D: the one warning is the rating's (the 60-tooth cup at
    # this deformation is not fatigue-safe: safety factor 0.54 at 0 N m, a verdict of its own)
    warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("gearcad: warning:")]
    assert len(warnings) == 1 and warnings[0].startswith("gearcad: warning: rating: flexspline fatigue/yield "
                                                         "safety factor"), r.stderr
    r = run("build", str(cfg), "--out", str(b), "-q", seed="123")
    assert r.returncode == 0, r.stderr
    return a, b


def test_layout_and_report(built):
    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    names = ("flexspline", "rigid_spline", "pinion_cutter", "wave_generator")
    for n in names:
        for sub, ext in (("step", "step"), ("stl", "stl"), ("3mf", "3mf"), ("dxf", "dxf")):
            assert (a / sub / f"{n}.{ext}").stat().st_size > 1000
        p = rep["parts"][n]
        for key in ("volume_mm3", "valid", "solids", "step_bytes", "stl_triangles", "stl_watertight",
                    "sketch_deviation_mm"):
            assert key in p
        assert p["valid"] and p["stl_watertight"]
        assert p["step_bytes"] <= 5_000_000
    assert (a / "step" / "assembly.step").is_file()
    assert rep["parts"]["flexspline"]["section"]["section_teeth"] == 60
    assert rep["parts"]["rigid_spline"]["section"]["section_teeth"] == 62
    assert rep["parts"]["rigid_spline"]["sketch_edges_per_pitch"]["arc"] >= 4  # exact arcs in the kernel


def test_reexport_is_byte_identical(built):
    a, b = built
    for f in sorted(a.rglob("*")):
        rel = f.relative_to(a)
        if f.is_file() and rel.parts[0] in ("step", "stl", "3mf", "dxf", "glb"):
            assert f.read_bytes() == (b / rel).read_bytes(), rel
    assert (a / "step" / "assembly.step").read_bytes() == (b / "step" / "assembly.step").read_bytes()


def test_assembly_names_and_colours(built):
    """The assembly re-imports with every part (and the wave generator's three solids) named, coloured, in place."""
    from build123d import import_step

    from gearcad.cad.solids import count_solids, is_valid, volume

    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    asm = import_step(str(a / "step" / "assembly.step"))
    assert asm.label == "harmonic_drive" and is_valid(asm)
    colours = {"flexspline": (0.70, 0.72, 0.76), "rigid_spline": (0.80, 0.50, 0.20),
               "pinion_cutter": (0.85, 0.72, 0.25), "wave_generator": (0.25, 0.45, 0.75)}
    children = {c.label: c for c in asm.children}
    assert sorted(children) == sorted(colours)
    for name, rgb in colours.items():
        c = children[name]
        assert tuple(c.color)[:3] == pytest.approx(rgb, abs=1e-6), name
        assert volume(c) == pytest.approx(rep["parts"][name]["volume_mm3"], rel=1e-6), name
        assert count_solids(c) == rep["parts"][name]["solids"]
    wg = {c.label: c for c in children["wave_generator"].children}
    balls = rep["wave_generator"]["ball_bearing"]["ball_count"]
    assert sorted(wg) == sorted(["hub", "inner_race", "outer_race"] + [f"ball_{i + 1:02d}" for i in range(balls)])
    assert tuple(wg["inner_race"].color)[:3] != tuple(wg["hub"].color)[:3]
    assert sum(volume(c) for c in wg.values()) == pytest.approx(rep["parts"]["wave_generator"]["volume_mm3"], rel=1e-6)


def test_every_file_reads_back(built):
    import ezdxf
    import trimesh
    from build123d import import_step

    from gearcad.checks.mesh import read_3mf

    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    for n, p in rep["parts"].items():
        mesh = trimesh.load(a / "stl" / f"{n}.stl", force="mesh")
        assert mesh.volume == pytest.approx(p["volume_mm3"], rel=5e-3)
        name, v, t = read_3mf(a / "3mf" / f"{n}.3mf")
        assert name == n and len(t) == p["stl_triangles"]
        doc = ezdxf.readfile(a / "dxf" / f"{n}.dxf")
        assert len(doc.modelspace()) > 0
    ring = import_step(str(a / "step" / "rigid_spline.step"))
    assert ring.volume == pytest.approx(rep["parts"]["rigid_spline"]["volume_mm3"], rel=1e-6)
    dxf = ezdxf.readfile(a / "dxf" / "rigid_spline.dxf")
    radii = {round(e.dxf.radius, 6) for e in dxf.modelspace().query("ARC")}
    fit = rep["rigid_fit"]
    tip = fit["tip_arc"]["radius_mm"]
    assert round(tip, 6) in radii or any(abs(r - tip) < 1e-6 for r in radii)


def _moved_vertex(mesh, pick, distance: float):
    """A copy of ``mesh``'s vertices with the one ``pick(vertices)`` indexes moved ``distance`` mm radially."""
    import numpy as np

    v = np.array(mesh.vertices)
    i = pick(v)
    r = float(np.hypot(v[i, 0], v[i, 1]))
    v[i, :2] *= (r + distance) / r
    return v, v[i]


def test_every_stl_vertex_on_the_brep_and_a_moved_one_caught(built, tmp_path):
    """Every STL vertex of the four parts on the B-rep of their STEP files read back (the build's and
    `gearcad check`'s worker function). Controls: one vertex of the cup's outer cylinder (below the rim), and one
    of the wave generator's cam (the hub's outer face), moved 0.02 mm radially (twice the chord tolerance): each
    caught, naming the STL file, 0.0200 mm off its face."""
    import numpy as np

    from gearcad.checks import CheckError
    from gearcad.checks.mesh import load_mesh
    from gearcad.checks.step import MeshOnBrep, read_step, step_summary
    from gearcad.checks.surfaces import brep_faces, vertices_on_brep
    from gearcad.config import design_from_dict

    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    tol = rep["export"]["stl_linear_tolerance_mm"]
    shapes = {n: read_step(str(a / "step" / f"{n}.step"))[0] for n in rep["parts"]}
    meshes = {n: load_mesh(a / "stl" / f"{n}.stl") for n in rep["parts"]}
    for n in rep["parts"]:
        got = vertices_on_brep(n, shapes[n], meshes[n].vertices, meshes[n].faces, tol)
        assert got["vertices_checked"] == len(meshes[n].vertices) and got["max_distance_mm"] < 5e-5, (n, got)
    f = design_from_dict({k: v for k, v in rep["inputs"].items() if k != "materials"}).dimensions.flexspline
    flex = meshes["flexspline"]
    r = np.hypot(flex.vertices[:, 0], flex.vertices[:, 1])
    below_rim = flex.vertices[:, 2] < f.length - f.face_width - 0.5
    on_wall = np.nonzero(below_rim & (np.abs(r - f.wall_outer_radius) < 1e-4))[0]
    assert len(on_wall) > 10

    wg = meshes["wave_generator"]
    extrusions = [f for f in brep_faces(shapes["wave_generator"]) if f.kind == "SurfaceOfExtrusion"]
    on = {f.index: np.nonzero(f.distance(np.asarray(wg.vertices)) < 1e-5)[0] for f in extrusions}
    cam = min(extrusions, key=lambda f: np.hypot(*np.asarray(wg.vertices)[on[f.index], :2].T).mean())
    for name, pick in (("flexspline", lambda v: on_wall[len(on_wall) // 2]),
                       ("wave_generator", lambda v: on[cam.index][len(on[cam.index]) // 2])):
        v, where = _moved_vertex(meshes[name], pick, 0.02)
        stl = tmp_path / f"{name}.stl"
        trimesh.Trimesh(v, meshes[name].faces, process=False).export(str(stl))
        with pytest.raises(CheckError) as caught:
            step_summary(str(a / "step" / f"{name}.step"), True, MeshOnBrep(str(stl), tol))
        message = str(caught.value)
        assert f"{stl}: the mesh vertex at ({where[0]:.4f}, {where[1]:.4f}, {where[2]:.4f}) mm is 0.0200 mm off" in \
            message, message
        print(message)


def test_glb_meshes_are_the_stl_meshes_and_a_swapped_or_redecimated_one_is_caught(built, tmp_path):
    """`gearcad check` holds each GLB part to the STL mesh it re-read (checked against the design), not to
    report.json's triangle counts. Controls: the assembly with the rigid spline's mesh swapped for the cutter's,
    and a view file decimated to another budget, each caught naming the file."""
    import numpy as np

    from gearcad.cad.part import PART_NAMES
    from gearcad.checks import CheckError
    from gearcad.checks.glb import read_glb
    from gearcad.checks.mesh import load_mesh
    from gearcad.pipeline import _same_glb_meshes
    from gearcad.report.glb import decimated

    a, _ = built
    meshes = {n: load_mesh(a / "stl" / f"{n}.stl") for n in PART_NAMES}
    parts = [MeshPart(n, np.asarray(m.vertices), np.asarray(m.faces), (0.5, 0.5, 0.5)) for n, m in meshes.items()]
    _same_glb_meshes(a / "glb" / "assembly.glb", read_glb(a / "glb" / "assembly.glb"), parts)
    cutter = parts[2]
    swapped = [parts[0], MeshPart("rigid_spline", cutter.vertices, cutter.triangles, cutter.color), *parts[2:]]
    write_glb(tmp_path / "swapped.glb", swapped)
    with pytest.raises(CheckError, match=r"swapped.glb: rigid_spline has \d+ triangles, the design's files give \d+"):
        _same_glb_meshes(tmp_path / "swapped.glb", read_glb(tmp_path / "swapped.glb"), parts)
    total = sum(len(p.triangles) for p in parts)
    light, cell = decimated(parts, total // 2)
    other, other_cell = decimated(parts, total // 3)
    assert 0 < cell < other_cell
    write_glb(tmp_path / "view.glb", other)
    _same_glb_meshes(tmp_path / "view.glb", read_glb(tmp_path / "view.glb"), other)
    with pytest.raises(CheckError, match=r"view.glb: \w+ has \d+ triangles, the design's files give \d+"):
        _same_glb_meshes(tmp_path / "view.glb", read_glb(tmp_path / "view.glb"), light)


def test_balls_read_back_from_step_and_stl(built):
    """The ball solids counted in the written files, and their diameter: STEP (OCC's reader: solids bounded by one
    spherical face, its radius) and STL (trimesh: connected pieces of the mesh shaped like a ball of that size)."""
    import numpy as np
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Sphere
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from gearcad.cad.solids import sub_shapes
    from gearcad.checks.step import read_step

    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    bb = rep["wave_generator"]["ball_bearing"]
    n, d = bb["ball_count"], bb["ball_diameter_mm"]
    assert rep["wave_generator"]["type"] == "ball_bearing" and rep["wave_generator"]["deformation_model"] == "cosine"
    assert n >= 20 and d == 1.5  # the small drive's 1.2 mm race gap takes 1.5 mm balls
    shape, _, names = read_step(str(a / "step" / "wave_generator.step"))
    solids = sub_shapes(shape, TopAbs_SOLID)
    radii = []
    for solid in solids:
        faces = sub_shapes(solid, TopAbs_FACE)
        surf = BRepAdaptor_Surface(faces[0])
        if len(faces) == 1 and surf.GetType() == GeomAbs_Sphere:
            radii.append(surf.Sphere().Radius())
    assert len(solids) == 3 + n and len(radii) == n
    assert np.allclose(2 * np.array(radii), d, atol=1e-9)
    assert sum(name.startswith("ball_") for name in names) == n
    mesh = trimesh.load(a / "stl" / "wave_generator.stl", force="mesh")
    adj = mesh.face_adjacency  # the mesh's connected pieces (scipy), their size and volume (closed triangle sums)
    graph = coo_matrix((np.ones(len(adj)), (adj[:, 0], adj[:, 1])), shape=(len(mesh.faces),) * 2)
    count, label = connected_components(graph, directed=False)
    tol = rep["export"]["stl_linear_tolerance_mm"]
    ball_volume = np.pi * d**3 / 6
    # a mesh with its vertices on the sphere and every triangle within the chord tolerance of it holds between the
    # inscribed sphere's volume and the ball's (a 1.5 mm ball at 0.01 mm: -3.9 %; a ball 0.05 mm too large: +10 %)
    least_volume = (1 - tol / (d / 2)) ** 3
    balls = 0
    for k in range(count):
        tri = mesh.triangles[label == k]
        extents = tri.reshape(-1, 3).max(axis=0) - tri.reshape(-1, 3).min(axis=0)
        vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
        balls += bool(np.all(np.abs(extents - d) <= 2 * tol) and least_volume - 1e-6 <= vol / ball_volume <= 1 + 1e-6)
    # exactly n ball-shaped pieces; hub and races touch along whole faces (shared STL vertices, edges of four
    # triangles), which face adjacency does not join, so they come in several pieces
    assert balls == n and count > n


FREECAD_SCRIPT = """
import json, os
import Part
out = {}
for path in os.environ["GEARCAD_STEP_FILES"].split(os.pathsep):
    shape = Part.read(path)
    out[os.path.basename(path)] = {"valid": shape.isValid(), "solids": len(shape.Solids), "volume": shape.Volume}
print("GEARCAD-FREECAD " + json.dumps(out))
"""


@pytest.mark.skipif(shutil.which("freecadcmd") is None,
                    reason="FreeCAD (freecadcmd) not installed (.ci/run installs it)")
def test_freecad_opens_every_step_file(built, tmp_path):
    """A real client: FreeCAD's Part.read gives every STEP file valid, with its solids and the report's volume."""
    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    parts, deformed = rep["parts"], rep["deformed"]
    expected = {f"{n}.step": (p["solids"], p["volume_mm3"]) for n, p in parts.items()}
    expected["assembly.step"] = (sum(p["solids"] for p in parts.values()), rep["assembly"]["volume_mm3"])
    expected["flexspline_deformed.step"] = (1, deformed["volume_mm3"])
    expected["assembly_deformed.step"] = (
        1 + parts["rigid_spline"]["solids"] + parts["wave_generator"]["solids"],
        deformed["volume_mm3"] + parts["rigid_spline"]["volume_mm3"] + parts["wave_generator"]["volume_mm3"])
    script = tmp_path / "open_steps.py"
    script.write_text(FREECAD_SCRIPT)
    files = os.pathsep.join(str(a / "step" / name) for name in expected)
    r = subprocess.run(["freecadcmd", str(script)], capture_output=True, encoding="utf-8", timeout=600,
                       env={**os.environ, "GEARCAD_STEP_FILES": files})
    line = next((x for x in r.stdout.splitlines() if x.startswith("GEARCAD-FREECAD ")), None)
    assert line is not None, r.stdout[-2000:] + r.stderr[-2000:]
    got = json.loads(line.split(" ", 1)[1])
    assert sorted(got) == sorted(expected)
    for name, (solids, volume) in expected.items():
        assert got[name]["valid"], name
        assert got[name]["solids"] == solids, name
        assert got[name]["volume"] == pytest.approx(volume, rel=1e-6), name


def test_3d_view(built, tmp_path):
    """report.html's 3D view: the glb/ files hold the STL / 3D-check meshes; the browser reads the models the page
    embeds (report.viewer = decimated: within 60000 triangles each) with their triangle counts and draws."""
    a, _ = built
    rep = json.loads((a / "report.json").read_text(encoding="utf-8"))
    expected = {n: p["stl_triangles"] for n, p in rep["parts"].items()}
    expected["flexspline_deformed"] = rep["interference_3d"]["mesh"]["triangles"]["flexspline"]
    assert rep["glb"]["models"]["assembly"]["parts"] == list(rep["parts"])
    assert rep["glb"]["models"]["assembly_deformed"]["parts"] == ["flexspline_deformed", "rigid_spline",
                                                                  "wave_generator"]
    view = rep["glb"]["view"]  # report.viewer = "decimated" (the default): at most 60000 triangles per model
    assert view["mode"] == "decimated" and view["triangle_budget"] == 60000
    info = browser.viewer_info(a, tmp_path)
    assert info["error"] is None
    for key, model in rep["glb"]["models"].items():
        assert (a / model["file"]).stat().st_size == model["bytes"]
        assert model["triangles"] == {n: expected[n] for n in model["parts"]}  # the glb/ files: the full meshes
        shown = view["models"][key]
        assert (a / shown["file"]).stat().st_size == shown["bytes"] and shown["parts"] == model["parts"]
        if shown["cell_mm"] > 0:  # a lighter copy in glb/view/
            assert sum(shown["triangles"].values()) <= 60000 < sum(model["triangles"].values())
        else:
            assert shown["file"] == model["file"] and sum(model["triangles"].values()) <= 60000
        assert info["models"][key]["parts"] == [{"name": n, "triangles": shown["triangles"][n]}
                                                for n in shown["parts"]]
    assert browser.drawn(browser.canvas_pixels(a, tmp_path, info["canvas"])).mean() > 0.03


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _shift_vertex(path: Path) -> None:
    """Move one STL vertex of the toothed band (every triangle corner at it) 0.2 mm outward."""
    import numpy as np
    import trimesh

    mesh = trimesh.load(str(path), force="mesh")
    r = np.hypot(mesh.vertices[:, 0], mesh.vertices[:, 1])
    i = int(np.argmax(r))  # a tooth tip corner
    vertices = mesh.vertices.copy()
    vertices[i, :2] *= 1.0 + 0.2 / r[i]
    trimesh.Trimesh(vertices, mesh.faces, process=False).export(str(path))


def _drop_entity(path: Path) -> None:
    import ezdxf

    doc = ezdxf.readfile(str(path))
    msp = doc.modelspace()
    msp.delete_entity(next(e for e in msp if e.dxftype() != "CIRCLE"))
    doc.saveas(str(path))


def _scale_dxf(path: Path) -> None:
    """Every entity of the outline scaled by 1.005 about the axis: still closed, the STL untouched."""
    import ezdxf
    from ezdxf.math import Matrix44

    doc = ezdxf.readfile(str(path))
    for e in doc.modelspace():
        e.transform(Matrix44.scale(1.005, 1.005, 1.0))
    doc.saveas(str(path))


def _drop_glb_triangle(path: Path) -> None:
    """Write the GLB again with one triangle fewer in the rigid spline."""
    scene = trimesh.load(str(path))
    write_glb(path, [MeshPart(n, g.vertices, g.faces[: len(g.faces) - (n == "rigid_spline")], (0.5, 0.5, 0.5))
                     for n, g in scene.geometry.items()])


def _move_a_point_in_the_assembly(path: Path) -> None:
    """One digit of one coordinate of the rigid spline's copy in assembly.step changed (its part file untouched)."""
    data = path.read_bytes()
    path.write_bytes(_edit(data, _entity_of(data, "rigid_spline", b"CARTESIAN_POINT"), _bump_a_digit))


CORRUPTIONS = {
    "assembly STEP with a moved point": ("step/assembly.step", _move_a_point_in_the_assembly),
    "truncated deformed STEP": ("step/flexspline_deformed.step", _truncate),
    "shifted STL vertex": ("stl/flexspline.stl", _shift_vertex),
    "DXF missing an entity": ("dxf/rigid_spline.dxf", _drop_entity),
    "DXF scaled 0.5 %": ("dxf/pinion_cutter.dxf", _scale_dxf),
    "3MF with another mesh": ("3mf/flexspline.3mf",
                              lambda p: p.write_bytes((p.parent / "rigid_spline.3mf").read_bytes())),
    "truncated 3MF": ("3mf/wave_generator.3mf", _truncate),
    "GLB a triangle short": ("glb/assembly.glb", _drop_glb_triangle),
    "truncated GLB": ("glb/assembly_deformed.glb", _truncate),
}


def test_check_command_passes_a_clean_folder(built):
    a, _ = built
    r = run("check", str(a))
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("case", list(CORRUPTIONS))
def test_check_command_catches_each_corruption(built, tmp_path, case):
    """Each kind of file corrupted in turn: a check failure (exit 1) naming the file, never an internal error."""
    import shutil

    a, _ = built
    copy = tmp_path / "copy"
    shutil.copytree(a, copy)
    rel, corrupt = CORRUPTIONS[case]
    corrupt(copy / rel)
    r = run("check", str(copy))
    assert r.returncode == 1, r.stderr
    assert "check failed" in r.stderr and "internal error" not in r.stderr, r.stderr
    assert Path(rel).name in r.stderr, r.stderr


_STEP_POINT = re.compile(r"(CARTESIAN_POINT\('[^']*',\(\s*[-+.\dEe]+\s*,\s*[-+.\dEe]+\s*,\s*)([-+.\dEe]+)")


def _scale_step_axially(step: Path, mid: float, factor: float) -> None:
    step.write_text(_STEP_POINT.sub(lambda m: f"{m.group(1)}{mid + factor * (float(m.group(2)) - mid)!r}",
                                    step.read_text(encoding="utf-8")), encoding="utf-8")


def _scale_axially(folder: Path, name: str, factor: float) -> None:
    """Part ``name`` made ``factor`` times wider about its mid-plane in its STL, 3MF and STEP files alike, and
    report.json's volume for it edited to match: a corruption consistent across every file that records it."""
    import numpy as np

    from gearcad.cad.export import write_3mf
    from gearcad.checks.mesh import read_3mf

    rep_path = folder / "report.json"
    rep = json.loads(rep_path.read_text(encoding="utf-8"))
    z0, z1 = rep["parts"][name]["dimensions"]["z_range_mm"]
    mid = 0.5 * (z0 + z1)
    mesh = trimesh.load(str(folder / "stl" / f"{name}.stl"), force="mesh")
    v = mesh.vertices.copy()
    v[:, 2] = mid + factor * (v[:, 2] - mid)
    trimesh.Trimesh(v, mesh.faces, process=False).export(str(folder / "stl" / f"{name}.stl"))
    label, v3, t3 = read_3mf(folder / "3mf" / f"{name}.3mf")
    v3 = np.array(v3, dtype=float)
    v3[:, 2] = mid + factor * (v3[:, 2] - mid)
    write_3mf(folder / "3mf" / f"{name}.3mf", v3, np.asarray(t3), label)
    _scale_step_axially(folder / "step" / f"{name}.step", mid, factor)
    rep["parts"][name]["volume_mm3"] *= factor
    rep_path.write_text(json.dumps(rep), encoding="utf-8")


def _check_a_corrupted_copy(built, tmp_path: Path, corrupt) -> tuple[Path, subprocess.CompletedProcess]:
    """`gearcad check` on a copy of the clean build after ``corrupt(copy)``: it must fail (exit 1)."""
    a, _ = built
    copy = tmp_path / "copy"
    shutil.copytree(a, copy)
    corrupt(copy)
    r = run("check", str(copy))
    assert r.returncode == 1, r.stderr
    return copy, r


def test_check_expects_the_designs_volumes_not_the_reports(built, tmp_path):
    """Control: the rigid spline 1 % wider in its STL, 3MF and STEP files and in report.json alike; `gearcad check`
    recomputes the volume from the design's profiles and fails at the STL, naming it and the design's volume."""
    from gearcad.checks.step import reimport_all

    copy, r = _check_a_corrupted_copy(built, tmp_path, lambda p: _scale_axially(p, "rigid_spline", 1.01))
    assert re.search(r"stl/rigid_spline.stl: mesh volume differs from the design's volume \(from its profiles\) by "
                     r"\+(0\.9|1\.0)\d*%", r.stderr), r.stderr
    # the STEP file really is consistent with the edited report (what a check against the report would pass)
    rep = json.loads((copy / "report.json").read_text(encoding="utf-8"))
    back = reimport_all([copy / "step" / "rigid_spline.step"], 0)[str(copy / "step" / "rigid_spline.step")]
    assert back["valid"] and back["volume_mm3"] == pytest.approx(rep["parts"]["rigid_spline"]["volume_mm3"],
                                                                 rel=1e-6)


def test_check_expects_the_wave_generators_volume_from_the_design(built, tmp_path):
    """Control: the wave generator 1 % wider in its STL and 3MF files and in report.json alike; `gearcad check`
    recomputes its volume from the design's deformation and bearing layout and fails at the STL."""
    _, r = _check_a_corrupted_copy(built, tmp_path, lambda p: _scale_axially(p, "wave_generator", 1.01))
    assert re.search(r"stl/wave_generator.stl: mesh volume differs from the design's volume \(from its deformation "
                     r"and bearing layout\) by \+\d\.\d+%", r.stderr), r.stderr


def _widen_the_deformed_rim(folder: Path) -> None:
    """The deformed rim 1 % wider in step/flexspline_deformed.step and in report.json alike."""
    rep_path = folder / "report.json"
    rep = json.loads(rep_path.read_text(encoding="utf-8"))
    z0, z1 = rep["deformed"]["z_range_mm"]
    _scale_step_axially(folder / "step" / "flexspline_deformed.step", 0.5 * (z0 + z1), 1.01)
    rep["deformed"]["volume_mm3"] *= 1.01
    rep_path.write_text(json.dumps(rep), encoding="utf-8")


def test_check_expects_the_deformed_rims_volume_from_the_design(built, tmp_path):
    """Control: the deformed rim 1 % wider in its STEP file and in report.json alike (consistent: the file holds
    the edited volume); `gearcad check` recomputes it from the flexspline profile moved by the displacement field
    and fails there."""
    from gearcad.checks.step import reimport_all

    copy, r = _check_a_corrupted_copy(built, tmp_path, _widen_the_deformed_rim)
    assert re.search(r"step/flexspline_deformed.step: STEP volume [\d.]+ != [\d.]+ mm\^3", r.stderr), r.stderr
    step = copy / "step" / "flexspline_deformed.step"
    back = reimport_all([step], 0)[str(step)]
    rep = json.loads((copy / "report.json").read_text(encoding="utf-8"))
    assert back["valid"] and back["volume_mm3"] == pytest.approx(rep["deformed"]["volume_mm3"], rel=1e-6)


def test_theoretical_ring(tmp_path):
    cfg = tmp_path / "t.toml"
    cfg.write_text(CONFIG.format(profile="theoretical"))
    r = run("build", str(cfg), "--out", str(tmp_path / "o"), "-q")
    assert r.returncode == 0, r.stderr
    rep = json.loads((tmp_path / "o" / "report.json").read_text(encoding="utf-8"))
    assert rep["parts"]["rigid_spline"]["dimensions"]["profile"] == "theoretical"
    assert rep["parts"]["rigid_spline"]["sketch_edges_per_pitch"].get("line", 0) == 0
