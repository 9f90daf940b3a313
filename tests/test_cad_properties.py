"""Property sweep through the solids: seeded random designs give valid, watertight parts with the right teeth.

The designs are tests/sweeps.py's, the ring alternately with the fitted and the theoretical profile, from the
sweeps' seed: GEARCAD_SWEEP_SEED where it is set, else a new one every run (printed in the pytest header and in
every failure, with the case and its TOML tables; GEARCAD_SWEEP_SEED=N repeats it). A varied seed found the two
defects fixed in session 5 (a cutter root land of 1e-7 mm, gearcad.geometry.chain.MIN_EDGE, regression test
below; the toothed-vertex check's float32 margin, tests/test_check_folder.py). Each design either builds with
every invariant below, or fails validation with a DesignError naming its keys -- never a crash or a silently
wrong shape. At most MAX_DRAWS designs are drawn to find CAD_DESIGNS valid ones: a DesignError for at most
MAX_ERROR_FRACTION of them (asserted; the 2D sweep of the same generator holds it to 35 % of 40 designs, and
measured 8-20 % over seeds 1-6):

* every part valid with its solid count, its sketch within the sketch tolerance;
* every part's volume that recomputed from the design (gearcad check's: profiles, wave-generator layout);
* each STL watertight, within 0.5 % of the B-rep's volume, with the design's tooth count in its section;
* every STL vertex on the B-rep (every face: closed form, sampled extrusion or B-spline surface) within the
  chord tolerance, and every vertex of the toothed band on the profile's own outline.

The controls of these checks: tests/test_cad_parts.py (a volume 1e-4 off), tests/test_check_folder.py
(a vertex 0.2 mm off the outline), tests/test_cad_build.py (corrupted files, a vertex of the cup and one of the
wave generator's cam 0.02 mm off the B-rep).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearcad.cad import build_drive
from gearcad.cad.cutter import build_cutter
from gearcad.cad.export import write_stl
from gearcad.cad.solids import count_solids, is_valid, volume
from gearcad.checks.folder import design_volumes, vertices_on_outline
from gearcad.checks.mesh import check_mesh, count_teeth, load_mesh, section_points, toothed_points
from gearcad.checks.surfaces import vertices_on_brep
from gearcad.config import design_from_dict
from gearcad.geometry import chain
from gearcad.geometry.chain import compute_profiles
from gearcad.geometry.curves import rotate
from tests.sweeps import SLIVER_DESIGN, SWEEP_SEED, random_case

pytestmark = pytest.mark.cad

CAD_DESIGNS = 3  # valid designs built per run (each about 10 s on an idle machine)
MAX_DRAWS = 10  # designs drawn at most to find them: fewer than 3 valid in 10 at a 20 % error rate: p = 8e-5
MAX_ERROR_FRACTION = 0.7  # of MAX_DRAWS


def outline_points(profile, teeth: int) -> np.ndarray:
    """The whole toothed outline from the profile's own dense samples (not from the sketch)."""
    pts = profile.sample(3000).points
    return np.vstack([rotate(pts, -k * 2 * math.pi / teeth) for k in range(teeth)])


def check_parts(ps, folder) -> None:
    design = ps.design
    parts = build_drive(ps)
    expected = design_volumes(design, ps)
    outlines = {"flexspline": (ps.flexspline, design.z_f),
                "rigid_spline": (ps.rigid_fitted if design.rigid.profile == "fitted" else ps.rigid_theoretical,
                                 design.z_c),
                "pinion_cutter": (ps.cutter, design.cutter_teeth)}
    linear = design.export.stl_linear_tolerance
    for part in parts:
        assert is_valid(part.shape), part.name
        assert count_solids(part.shape) == part.expected_solids, part.name
        vol = volume(part.shape)
        assert part.sketch_deviation <= design.export.sketch_tolerance * design.module * 1.0001, part.name
        if part.name in expected:
            expected[part.name].check(part.name, vol)
        path = folder / f"{part.name}.stl"
        write_stl(part.shape, path, linear, math.radians(design.export.stl_angular_tolerance))
        mesh = load_mesh(path)
        check_mesh(part.name, mesh, vol, per_solid=part.expected_solids > 1)
        vertices_on_brep(part.name, part.shape, mesh.vertices, mesh.faces, linear)
        if part.name not in outlines:
            continue
        profile, teeth = outlines[part.name]
        outline = outline_points(profile, teeth)
        r = np.hypot(*outline.T)
        band = (float(r.min() + 0.05 * np.ptp(r)), float(r.max() - 0.05 * np.ptp(r)))
        z0, z1 = part.z_range
        if part.name == "flexspline":
            z0 = z1 - design.dimensions.flexspline.face_width
        spacing = float(np.linalg.norm(np.diff(outline, axis=0), axis=1).max())
        vertices_on_outline(part.name, mesh.vertices, [outline], band, (z0, z1),
                            linear + design.export.sketch_tolerance * design.module + 0.5 * spacing, mesh.faces)
        section = toothed_points(section_points(mesh, part.section_z), r.min() - 1e-3, r.max() + 1e-3)
        assert count_teeth(section) == teeth, part.name


def test_random_designs_build_valid_solids(tmp_path):
    drawn, errors, built = 0, [], 0
    for index in range(2000, 2000 + MAX_DRAWS):
        case = random_case(SWEEP_SEED, index)
        case.tables["rigid"]["profile"] = "theoretical" if index % 2 else "fitted"
        drawn += 1
        ps = case.profiles(errors)
        if ps is None:
            continue
        folder = tmp_path / str(index)
        folder.mkdir()
        try:
            check_parts(ps, folder)
        except Exception as broken:  # the case that broke, with the reason
            raise AssertionError(f"{case}\n-> {type(broken).__name__}: {broken}") from broken
        built += 1
        if built == CAD_DESIGNS:
            break
    assert len(errors) <= MAX_ERROR_FRACTION * MAX_DRAWS and built == CAD_DESIGNS, \
        f"GEARCAD_SWEEP_SEED={SWEEP_SEED}: {len(errors)} of {drawn} designs are input errors:\n" + "\n".join(errors)



def _cutter_mesh(design, folder):
    ps = compute_profiles(design)
    part = build_cutter(design, ps.cutter)
    path = folder / "pinion_cutter.stl"
    write_stl(part.shape, path, design.export.stl_linear_tolerance, math.radians(design.export.stl_angular_tolerance))
    return part, load_mesh(path)


def test_cutter_of_the_sliver_design_is_watertight(tmp_path, monkeypatch):
    """Regression: the cutter of the design the CAD sweep found (tests/sweeps.py SLIVER_DESIGN) passes the mesh
    checks. Control: without MIN_EDGE its root land is 1e-7 mm and the STL is not watertight."""
    import copy

    design = design_from_dict(copy.deepcopy(SLIVER_DESIGN))
    part, mesh = _cutter_mesh(design, tmp_path)
    check_mesh(part.name, mesh, volume(part.shape))
    monkeypatch.setattr(chain, "MIN_EDGE", 0.0)
    part, mesh = _cutter_mesh(design, tmp_path)
    with pytest.raises(Exception, match="pinion_cutter: the mesh is not watertight"):
        check_mesh(part.name, mesh, volume(part.shape))
