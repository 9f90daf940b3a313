"""3MF files: written through lib3mf's C call from the arrays, read back by gearcad's own reader (zip + XML text).

Oracle: lib3mf's own reader gives the same name, vertices and triangles; controls: a damaged element, a
triangle pointing past the vertices and a file in other units are check failures naming the file.
"""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from gearcad.checks import CheckError
from gearcad.checks.mesh import read_3mf

pytestmark = pytest.mark.cad  # gearcad.cad.export imports build123d


def _lib3mf_read(path):
    import lib3mf

    model = lib3mf.get_wrapper().CreateModel()
    model.QueryReader("3mf").ReadFromFile(str(path))
    it = model.GetMeshObjects()
    assert it.MoveNext()
    obj = it.GetCurrentMeshObject()
    return (obj.GetName(), np.array([v.Coordinates[:] for v in obj.GetVertices()], dtype=float),
            np.array([t.Indices[:] for t in obj.GetTriangleIndices()], dtype=np.int64))


def _mesh():
    rng = np.random.default_rng(7)
    vertices = rng.uniform(-80.0, 80.0, (500, 3))  # float64, as trimesh holds an STL's vertices
    k = rng.integers(0, len(vertices), 900)
    return vertices, np.stack([k, k + 1 + k % 7, k + 9], axis=1) % len(vertices)  # three distinct corners each


def _rewrite(path, change):
    with zipfile.ZipFile(path) as z:
        items = {n: z.read(n) for n in z.namelist()}
    items["3D/3dmodel.model"] = change(items["3D/3dmodel.model"])
    with zipfile.ZipFile(path, "w") as z:
        for n, data in items.items():
            z.writestr(n, data)


def test_written_from_arrays_read_back_as_lib3mf_reads_it(tmp_path):
    from gearcad.cad.export import write_3mf

    vertices, triangles = _mesh()
    path = tmp_path / "part.3mf"
    write_3mf(path, vertices, triangles, "part")
    name, v, t = read_3mf(path)
    ref = _lib3mf_read(path)
    assert name == ref[0] == "part"
    assert np.array_equal(v, ref[1]) and np.array_equal(t, ref[2]) and np.array_equal(t, triangles)
    assert np.abs(v - vertices).max() <= 2 * np.spacing(np.float32(80.0))  # single precision, twice rounded
    write_3mf(tmp_path / "again.3mf", vertices, triangles, "part")
    assert (tmp_path / "again.3mf").read_bytes() == path.read_bytes()


@pytest.mark.parametrize("fault, message", [
    (lambda m: m.replace(b'<vertex x="', b'<vertex x="x', 1), "unreadable <vertex>"),
    (lambda m: m.replace(b'<triangle v1="', b'<triangle v1="9999', 1), "refers to a vertex"),
    (lambda m: m.replace(b'unit="millimeter"', b'unit="inch"'), "not in millimetres"),
])
def test_a_damaged_model_is_a_check_failure_naming_the_file(tmp_path, fault, message):
    from gearcad.cad.export import write_3mf

    path = tmp_path / "part.3mf"
    write_3mf(path, *_mesh(), "part")
    _rewrite(path, fault)
    with pytest.raises(CheckError, match=rf"part\.3mf: .*{message}"):
        read_3mf(path)
