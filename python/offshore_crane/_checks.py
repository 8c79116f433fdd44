"""Validation helpers shared by the modules (private to the package, one place): each returns
the checked value or raises :class:`~offshore_crane.InvalidInputError` naming the field, the
value and what is allowed."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ._core import InvalidInputError

__all__ = ["real", "positive"]


def real(name: str, value: Any, unit: str = "", *, positive: bool = False) -> float:
    """A finite real number (Python or numpy scalar, not bool), > 0 if ``positive``; ``unit``
    names its unit in the message (none if empty)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be a real number{f' in {unit}' if unit else ''}"
        )
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0):
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be finite{' and > 0' if positive else ''}"
            + (f" ({unit})" if unit else "")
        )
    return v


def positive(name: str, value: float, unit: str) -> float:
    """``float(value)``, finite and > 0 (anything float() takes)."""
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must be finite and > 0 {unit}")
    return value
