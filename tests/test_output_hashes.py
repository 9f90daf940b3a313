"""The output-hash snapshot's comparison (tests/output_hashes.json, scripts/update_output_hashes.py).

tests/test_templates.py compares every template's build with the snapshot; these fast tests are its control:
the wall times of report.json are the only bytes left out, one changed byte anywhere else is named.
"""

from __future__ import annotations

import json

from gearcad.output import digest_differences, file_digests, write_json


def _folder(root):
    (root / "stl").mkdir(parents=True)
    (root / "stl" / "part.stl").write_bytes(bytes(range(256)) * 4)
    write_json(root / "report.json", {"name": "x", "volume_mm3": 1.25, "timings": {"solids": 1.0}})
    return root


def test_one_changed_byte_is_named_and_the_wall_times_are_not(tmp_path):
    folder = _folder(tmp_path / "a")
    want = file_digests(folder)
    assert sorted(want) == ["report.json", "stl/part.stl"]
    rep = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    rep["timings"] = {"solids": 2.5, "check step (re-import)": 9.0}  # another run's wall times
    write_json(folder / "report.json", rep)
    assert digest_differences(want, file_digests(folder)) == []
    stl = folder / "stl" / "part.stl"
    data = bytearray(stl.read_bytes())
    data[700] ^= 1  # one bit of one byte
    stl.write_bytes(bytes(data))
    assert digest_differences(want, file_digests(folder)) == ["changed: stl/part.stl"]
    rep["volume_mm3"] = 1.26
    write_json(folder / "report.json", rep)
    (folder / "stl" / "extra.stl").write_bytes(b"x")
    (folder / "stl" / "part.stl").unlink()
    assert digest_differences(want, file_digests(folder)) == ["changed: report.json", "missing: stl/part.stl",
                                                               "new: stl/extra.stl"]
