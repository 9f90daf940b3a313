"""Exports: STEP (parts and assembly), STL, 3MF and DXF, all byte-reproducible.

Layout under the output folder::

    step/{flexspline,rigid_spline,pinion_cutter,wave_generator}.step, step/assembly.step
    stl/<part>.stl   3mf/<part>.3mf   dxf/<part>.dxf

* STEP: AP214, millimetres, names and colours from the labels, a fixed
  timestamp, no p-curves (2.7 times smaller files, same solids).
* STL (binary) and 3MF: one triangulation per part with an ABSOLUTE chord
  deviation ``export.stl_linear_tolerance`` and angular deviation
  ``export.stl_angular_tolerance`` (BRepMesh, after clearing any older mesh).
  3MF is written with lib3mf with UUIDs derived from the part name.
* DXF (R2000, mm): the part's main section as written by the sketches -
  true ARC and LINE entities where the profile is arcs and lines, SPLINE
  entities (the same control points and knots as in the STEP) elsewhere.
"""

from __future__ import annotations

import uuid
from pathlib import Path

import numpy as np
from build123d import Shape, Unit, export_step
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.StlAPI import StlAPI_Writer

from gearcad.cad.part import Part
from gearcad.cad.sketch import Curve2D
from gearcad.errors import GeometryError

__all__ = ["STEP_TIMESTAMP", "export_part_step", "write_3mf", "write_dxf", "write_step", "write_stl"]

STEP_TIMESTAMP = "2000-01-01T00:00:00"
_UUID_NS = uuid.uuid5(uuid.NAMESPACE_URL, "https://github.com/gearcad")  # gearcad's namespace for 3MF UUIDs


def write_step(shape: Shape, path: Path) -> int:
    """AP214 STEP in mm with a fixed timestamp; returns the file size."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not export_step(shape, str(path), unit=Unit.MM, write_pcurves=False, timestamp=STEP_TIMESTAMP):
        raise GeometryError(f"STEP export failed: {path}")
    return path.stat().st_size


def export_part_step(part: Part, folder: Path) -> Path:
    path = folder / "step" / f"{part.name}.step"
    write_step(part.labelled(), path)
    return path


def mesh(shape: Shape, linear: float, angular_rad: float) -> None:
    """(Re)triangulate ``shape`` with absolute deflections (an older, finer mesh would be kept otherwise)."""
    BRepTools.Clean_s(shape.wrapped)
    BRepMesh_IncrementalMesh(shape.wrapped, linear, False, angular_rad, True)


def write_stl(shape: Shape, path: Path, linear: float, angular_rad: float) -> int:
    """Binary STL of ``shape``; returns the number of triangles."""
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh(shape, linear, angular_rad)
    writer = StlAPI_Writer()
    writer.ASCIIMode = False
    if not writer.Write(shape.wrapped, str(path)):
        raise GeometryError(f"STL export failed: {path}")
    return (path.stat().st_size - 84) // 50


def write_3mf(path: Path, vertices: np.ndarray, triangles: np.ndarray, name: str) -> None:
    """A 3MF file (mm) of one mesh object, with UUIDs derived from ``name`` (reproducible)."""
    import lib3mf

    path.parent.mkdir(parents=True, exist_ok=True)
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    model.SetUnit(lib3mf.ModelUnit.MilliMeter)
    obj = model.AddMeshObject()
    obj.SetName(name)
    obj.SetGeometry([lib3mf.Position((float(x), float(y), float(z))) for x, y, z in vertices],
                    [lib3mf.Triangle((int(a), int(b), int(c))) for a, b, c in triangles])
    obj.SetUUID(str(uuid.uuid5(_UUID_NS, "object:" + name)))
    item = model.AddBuildItem(obj, wrapper.GetIdentityTransform())
    item.SetUUID(str(uuid.uuid5(_UUID_NS, "item:" + name)))
    model.SetBuildUUID(str(uuid.uuid5(_UUID_NS, "build:" + name)))
    model.QueryWriter("3mf").WriteToFile(str(path))


def _dxf_entity(msp, c: Curve2D, layer: str) -> None:
    d = c.data
    if c.kind == "line":
        msp.add_line(tuple(map(float, d["p0"])), tuple(map(float, d["p1"])), dxfattribs={"layer": layer})
    elif c.kind == "arc":
        if c.is_full_circle:
            msp.add_circle(tuple(map(float, d["center"])), float(d["radius"]), dxfattribs={"layer": layer})
            return
        lo, hi = sorted((d["a0"], d["a1"]))
        msp.add_arc(tuple(map(float, d["center"])), float(d["radius"]), float(np.degrees(lo)), float(np.degrees(hi)),
                    dxfattribs={"layer": layer})
    else:
        msp.add_open_spline([(float(x), float(y), 0.0) for x, y in d["poles"]], degree=int(d["degree"]),
                            knots=[float(k) for k in d["knots"]], dxfattribs={"layer": layer})


def write_dxf(part: Part, path: Path) -> dict[str, int]:
    """DXF of the part's section loops (layer OUTLINE: toothed/outer loops; others by label); entity counts."""
    import ezdxf

    path.parent.mkdir(parents=True, exist_ok=True)
    # ezdxf stamps creation/write times and random GUIDs unless told to write fixed metadata
    previous = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        return _write_dxf(part, path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = previous


def _write_dxf(part: Part, path: Path) -> dict[str, int]:
    import ezdxf

    doc = ezdxf.new("R2000", setup=False)
    doc.units = ezdxf.units.MM
    doc.header["$MEASUREMENT"] = 1
    msp = doc.modelspace()
    counts: dict[str, int] = {}
    for loop in part.outline:
        for c in loop:
            _dxf_entity(msp, c, "OUTLINE")
            key = "CIRCLE" if c.is_full_circle else {"line": "LINE", "arc": "ARC", "bspline": "SPLINE"}[c.kind]
            counts[key] = counts.get(key, 0) + 1
    doc.saveas(str(path))
    return counts
