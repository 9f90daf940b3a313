"""Output folders written all-or-nothing.

A run writes into a temporary sibling folder and moves it into place only
after every file was written and every check passed, so an interrupted or
failed run leaves the previous result untouched and never a half-filled
folder.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from gearcad.errors import DesignError

__all__ = ["staged_output", "write_json", "folder_is_replaceable"]


def write_json(path: Path, data: Any) -> None:
    """Deterministic JSON (sorted keys would scramble the documented order, so insertion order is kept)."""
    path.write_text(json.dumps(data, indent=2, allow_nan=True, default=_jsonable) + "\n", encoding="utf-8")


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def folder_is_replaceable(target: Path, inputs: dict[str, Any]) -> bool:
    """True if ``target`` is absent, empty, or a gearcad result of the same inputs."""
    if not target.exists():
        return True
    if not target.is_dir():
        return False
    if not any(target.iterdir()):
        return True
    report = target / "report.json"
    if not report.is_file():
        return False
    try:
        old = json.loads(report.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return json.loads(json.dumps(old.get("inputs"), default=_jsonable)) == json.loads(json.dumps(inputs, default=_jsonable))


@contextmanager
def staged_output(target: Path, inputs: dict[str, Any], force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder; on success it replaces ``target`` in one move.

    Raises:
        DesignError: ``target`` holds something else and ``force`` is False.
    """
    target = Path(target).absolute()
    if not force and not folder_is_replaceable(target, inputs):
        raise DesignError("--out", f"{target} exists with other content; pass --force to replace it")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        if target.exists():
            old = target.parent / f".{target.name}.old-{os.getpid()}"
            if target.is_dir():
                target.rename(old)
            else:
                target.replace(old)
            tmp.rename(target)
            shutil.rmtree(old, ignore_errors=True) if old.is_dir() else old.unlink(missing_ok=True)
        else:
            tmp.rename(target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
