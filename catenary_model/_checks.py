"""Validation helpers that phrase errors in the user's terms."""
from __future__ import annotations

import math

__all__ = ["ParameterError", "require_positive", "require_nonnegative", "require_finite"]


class ParameterError(ValueError):
    """A physical parameter is outside its valid range.

    The message names the parameter, the value received and the valid range, e.g.
    ``parameter 'T' must be > 0 (got -5)``.
    """


def require_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' must be a finite number (got {value:g})")
    return value


def require_positive(name: str, value: float) -> float:
    value = require_finite(name, value)
    if value <= 0.0:
        raise ParameterError(f"parameter '{name}' must be > 0 (got {value:g})")
    return value


def require_nonnegative(name: str, value: float) -> float:
    value = require_finite(name, value)
    if value < 0.0:
        raise ParameterError(f"parameter '{name}' must be >= 0 (got {value:g})")
    return value
