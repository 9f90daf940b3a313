"""Build every template and record the SHA-256 of every output file (tests/output_hashes.json).

The snapshot pins the bytes of every file ``gearcad build`` writes for every
shipped template (``--strict`` changes the exit code only) (report.json without its wall-time ``timings``:
:data:`gearcad.output.VOLATILE_REPORT_KEYS`). tests/test_templates.py builds
every template in the CAD tier and compares against it, naming each file that
differs. A change that alters output files on purpose regenerates the snapshot
in the same commit (and says why in the message):

    python scripts/update_output_hashes.py [--jobs 2] [--only default fifty] [--check]

``--check`` compares without writing (exit 1 and the differing files if any).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gearcad.config import template_names, template_path  # noqa: E402 - after the tree is put first on the path
from gearcad.output import digest_differences, file_digests  # noqa: E402

SNAPSHOT = ROOT / "tests" / "output_hashes.json"


def build(name: str, tmp: Path) -> dict[str, str]:
    out = tmp / name
    r = subprocess.run([sys.executable, "-m", "gearcad.cli", "build", str(template_path(name)), "--out", str(out),
                        "-q"], capture_output=True, encoding="utf-8",
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=tmp)
    if r.returncode != 0:
        raise SystemExit(f"gearcad build {name} failed:\n{r.stderr[-2000:]}")
    return file_digests(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", help="templates to rebuild (the others keep their recorded digests)")
    ap.add_argument("--jobs", type=int, default=1, help="templates built at once")
    ap.add_argument("--check", action="store_true", help="compare with the snapshot, write nothing")
    args = ap.parse_args()
    names = args.only or template_names()
    old = json.loads(SNAPSHOT.read_text(encoding="utf-8")) if SNAPSHOT.is_file() else {}
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(max(1, args.jobs)) as pool:
        new = dict(zip(names, pool.map(lambda n: build(n, Path(tmp)), names), strict=True))
    diff = {n: digest_differences(old.get(n, {}), new[n]) for n in names}
    for n in names:
        print(f"{n}: {len(new[n])} files, " + (f"{len(diff[n])} differ" if diff[n] else "unchanged"))
        for line in diff[n]:
            print(f"  {line}")
    if args.check:
        raise SystemExit(1 if any(diff.values()) else 0)
    merged = {n: (new[n] if n in new else old[n]) for n in sorted(set(old) | set(new)) if n in template_names()}
    SNAPSHOT.write_text(json.dumps(merged, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {SNAPSHOT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
