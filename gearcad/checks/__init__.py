"""Checks run on every build: a failed check raises :class:`~gearcad.errors.CheckError`.

* :mod:`gearcad.checks.brep`: B-rep validity, solid count, volume.
* :mod:`gearcad.checks.step`: STEP re-import (in worker processes).
* :mod:`gearcad.checks.mesh`: STL/3MF meshes: watertight, winding, volume, tooth count, section vs profile.
* :mod:`gearcad.checks.dxf`: DXF re-import with ezdxf.
"""

from gearcad.errors import CheckError

__all__ = ["CheckError", "require"]


def require(ok: bool, what: str) -> None:
    """Raise :class:`CheckError` with ``what`` unless ``ok``."""
    if not ok:
        raise CheckError(what)
