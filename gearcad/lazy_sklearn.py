"""A stand-in for ``sklearn.cluster`` while build123d is imported: the real module is imported on first use.

build123d imports scikit-learn's ``DBSCAN`` at its top, for ``build123d.brep_from_stl.detect_primitives`` only,
which gearcad never calls; importing scikit-learn costs about 0.5 s of CPU in every build. The stand-in holds a
``DBSCAN`` that imports the real class when it is called, and hands any other attribute to the real module
(imported then), so code that does use scikit-learn gets it. Importing this module installs it
(:mod:`gearcad.cad` does so first of all).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__all__ = ["install"]

_NAME = "sklearn.cluster"


class _DeferredModule(types.ModuleType):
    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):  # the import system's questions (``__path__``...): not a package's attributes
            raise AttributeError(name)
        return getattr(_real(), name)


class _DBSCAN:
    """Calls the real ``sklearn.cluster.DBSCAN`` (imported then)."""

    def __new__(cls, *args: Any, **kwargs: Any) -> Any:
        return _real().DBSCAN(*args, **kwargs)


def _real() -> types.ModuleType:
    if isinstance(sys.modules.get(_NAME), _DeferredModule):
        del sys.modules[_NAME]
    return importlib.import_module(_NAME)


def install() -> None:
    """Put the stand-in in ``sys.modules`` unless scikit-learn's module is imported already."""
    if _NAME not in sys.modules:
        stand_in = _DeferredModule(_NAME, __doc__)
        stand_in.DBSCAN = _DBSCAN  # type: ignore[attr-defined]
        sys.modules[_NAME] = stand_in


install()
