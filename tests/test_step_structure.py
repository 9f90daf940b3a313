"""Assembly STEP files checked by structure and against their part files (gearcad.checks.step_graph).

The oracle is OCC's full shape transfer of the same assembly: the structure check must report the same
volume, solid count, names and validity, in every schema and colour mode; and each fault it is for (a changed
coordinate in one part's copy, a renamed part, a moved part, a truncated file, a dangling reference) must fail
it, naming the file and the part.
"""

from __future__ import annotations

import math
import re

import pytest

from gearcad.checks import CheckError
from gearcad.design import DriveDesign, DriveInputs

pytestmark = pytest.mark.cad


@pytest.fixture(scope="module")
def drive_parts():
    from gearcad.cad import build_drive
    from gearcad.geometry.chain import compute_profiles

    d = DriveDesign(drive=DriveInputs(module=0.5, flexspline_teeth=40, rigid_teeth=42))
    parts = build_drive(compute_profiles(d))
    return [parts.pinion_cutter, parts.wave_generator]  # one single solid, one nested three-solid part


def _write(parts, folder, options):
    from gearcad.cad.assembly import assembly
    from gearcad.cad.export import write_step

    paths = {}
    for p in parts:
        paths[p.name] = folder / f"{p.name}.step"
        write_step(p.labelled(), paths[p.name], options)
    paths["assembly"] = folder / "assembly.step"
    write_step(assembly(list(parts)), paths["assembly"], options)
    return paths


def _read(paths, names):
    from gearcad.checks.step import assembly_summary, reimport_all

    back = reimport_all([paths[n] for n in names], 0, [paths["assembly"]])
    parts = {n: back[str(paths[n])] for n in names}
    return assembly_summary(str(paths["assembly"]), back[str(paths["assembly"])], parts)


@pytest.mark.parametrize("schema, colors", [("AP214", True), ("AP203", False), ("AP242", True)])
def test_structure_check_reports_what_the_shape_transfer_reads(drive_parts, tmp_path, schema, colors):
    from gearcad.cad.export import StepOptions
    from gearcad.checks.step import check_step, step_summary

    paths = _write(drive_parts, tmp_path, StepOptions(colors, schema))
    names = [p.name for p in drive_parts]
    ours = _read(paths, names)
    occ = step_summary(str(paths["assembly"]))  # the full transfer, as the build did before
    solids = sum(p.expected_solids for p in drive_parts)  # the wave generator's balls are solids of their own
    assert math.isclose(ours["volume_mm3"], occ["volume_mm3"], rel_tol=1e-9)
    assert (ours["solids"], ours["valid"], ours["label"], ours["children"]) == \
        (occ["solids"], occ["valid"], occ["label"], occ["children"]) == (solids, True, "harmonic_drive", names)
    check_step("assembly", ours, occ["volume_mm3"], solids, label="harmonic_drive", children=names)


def _entity_of(data: bytes, product: str, kind: bytes) -> int:
    """The number of the first ``kind`` entity inside ``product``'s B-rep in an assembly file."""
    from gearcad.checks.step_graph import StepGraph

    graph = StepGraph.from_bytes(data, "assembly.step")
    (pd,) = [n for n in graph.of_type("PRODUCT_DEFINITION") if graph.product_name(n) == product]
    todo = [n for r in graph.representations(pd) for n in graph.refs(r)
            if graph.entities[n][0] == "MANIFOLD_SOLID_BREP"]
    seen = set()
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        if graph.entities[n][0] == kind.decode():
            return n
        todo += graph.refs(n)
    raise AssertionError(f"no {kind} in {product}")


def _edit(data: bytes, n: int, change) -> bytes:
    m = re.search(rb"\n#%d = [^;]*;" % n, data)
    assert m is not None
    return data[:m.start()] + change(m.group(0)) + data[m.end():]


def _bump_a_digit(text: bytes) -> bytes:
    """The record with the first digit of its first coordinate changed (one byte)."""
    at = text.index(b"(", text.index(b"(") + 1) + 1
    while not text[at:at + 1].isdigit():
        at += 1
    return text[:at] + b"%d" % ((int(text[at:at + 1]) + 1) % 10) + text[at + 1:]


def test_one_changed_coordinate_in_a_parts_copy_fails_naming_the_part(drive_parts, tmp_path):
    from gearcad.cad.export import StepOptions

    paths = _write(drive_parts, tmp_path, StepOptions())
    names = [p.name for p in drive_parts]
    good = paths["assembly"].read_bytes()
    _read(paths, names)  # control: the untouched files pass
    for product, where in (("pinion_cutter", "pinion_cutter"), ("hub", "wave_generator/hub")):
        n = _entity_of(good, product, b"CARTESIAN_POINT")
        bad = _edit(good, n, _bump_a_digit)
        assert bad != good and len(bad) == len(good)
        paths["assembly"].write_bytes(bad)
        with pytest.raises(CheckError, match=rf"assembly\.step: the B-rep of {where} "):
            _read(paths, names)
    paths["assembly"].write_bytes(good)


def test_renamed_moved_truncated_or_dangling_assemblies_fail(drive_parts, tmp_path):
    from gearcad.cad.export import StepOptions

    paths = _write(drive_parts, tmp_path, StepOptions())
    names = [p.name for p in drive_parts]
    good = paths["assembly"].read_bytes()
    faults = {
        "renamed": (good.replace(b"PRODUCT('pinion_cutter','pinion_cutter'",
                                 b"PRODUCT('pinion_cutter','pinion_cuttex'"), r"pinion_cuttex has no part file"),
        "truncated": (good[:len(good) // 2], r"not a complete STEP exchange file"),
        "dangling": (re.sub(rb"\n#5 = [^;]*;", b"", good, count=1), r"refers to #5, which the file does not hold"),
    }
    # a moved part: the second child's placement (its ITEM_DEFINED_TRANSFORMATION's target axis) shifted by 1 mm
    m = re.search(rb"ITEM_DEFINED_TRANSFORMATION\('','',#\d+,#(\d+)\);", good)
    axis = re.search(rb"\n#%s = AXIS2_PLACEMENT_3D\('',#(\d+)," % m.group(1), good)
    faults["moved"] = (_edit(good, int(axis.group(1)), lambda t: t.replace(b"(0.,0.,0.)", b"(1.,0.,0.)")),
                       r"pinion_cutter is not at its place")
    for what, (data, message) in faults.items():
        assert data != good, what
        paths["assembly"].write_bytes(data)
        with pytest.raises(CheckError, match=message):
            _read(paths, names)
            pytest.fail(what)


def test_instanced_balls_written_two_ways_pass_and_a_moved_ball_fails(tmp_path):
    """A wave generator of 36 located copies of one ball: its part file instances the ball (one B-rep, 36 placed
    occurrences), the assembly writes 36 B-reps whose numbers differ from the instance's by rounding (1e-16).
    The structure check agrees with OCC's transfer; one ball's copy moved by 1e-3 mm fails, naming that ball."""
    import copy

    from build123d import Compound, Location, Solid

    from gearcad.cad.export import write_step
    from gearcad.checks.step import step_summary

    one, balls = Solid.make_sphere(1.5), []
    for k in range(36):  # copies of one solid at 36 places (they share its B-rep)
        ball = one.moved(Location((20 * math.cos(k * math.pi / 18), 20 * math.sin(k * math.pi / 18), 3.0)))
        ball.label = f"ball_{k}"
        balls.append(ball)
    hub = Solid.make_cylinder(10, 5)
    hub.label = "hub"
    part = Compound(label="wave_generator", children=[hub, *balls])
    paths = {"wave_generator": tmp_path / "wave_generator.step", "assembly": tmp_path / "assembly.step"}
    write_step(part, paths["wave_generator"])
    write_step(Compound(label="harmonic_drive", children=[copy.copy(part)]), paths["assembly"])
    good = paths["assembly"].read_bytes()
    assert good.count(b"MANIFOLD_SOLID_BREP") == 37 and paths["wave_generator"].read_bytes().count(
        b"MANIFOLD_SOLID_BREP") == 2  # the two writings differ: instanced in the part file only
    ours, occ = _read(paths, ["wave_generator"]), step_summary(str(paths["assembly"]))
    assert (ours["solids"], ours["children"]) == (occ["solids"], occ["children"]) == (37, ["wave_generator"])
    assert math.isclose(ours["volume_mm3"], occ["volume_mm3"], rel_tol=1e-9)
    n = _entity_of(good, "ball_7", b"CARTESIAN_POINT")
    bad = _edit(good, n, lambda t: re.sub(rb"\(([-\d.E]+),", lambda m: b"(%r," % (float(m.group(1)) + 1e-3), t,
                                          count=1))
    paths["assembly"].write_bytes(bad)
    with pytest.raises(CheckError, match=r"the B-rep of wave_generator/ball_7 "):
        _read(paths, ["wave_generator"])
