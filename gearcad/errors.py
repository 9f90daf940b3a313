"""Exceptions raised by gearcad.

Every problem a user can fix by changing the design is a :class:`DesignError`
that names the configuration key(s) involved; anything else is a bug.
"""

from __future__ import annotations


class GearcadError(Exception):
    """Base class of all gearcad errors."""


class DesignError(GearcadError, ValueError):
    """An input (or a combination of inputs) that cannot give a sound drive.

    Args:
        keys: the configuration key(s) at fault, e.g. ``"hob.tip_radius"``.
        message: what is wrong and what is allowed.
    """

    def __init__(self, keys: str | tuple[str, ...], message: str):
        self.keys = (keys,) if isinstance(keys, str) else tuple(keys)
        self.message = message
        super().__init__(f"{', '.join(self.keys)}: {message}")


class GeometryError(GearcadError):
    """A geometric construction failed for inputs that passed validation."""


class CheckError(GearcadError):
    """A verification of a generated result failed (the result is not trusted)."""
