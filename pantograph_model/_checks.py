"""Validation helpers that phrase errors in the user's terms."""
from __future__ import annotations

import math

__all__ = ["ParameterError", "require"]


class ParameterError(ValueError):
    """A pantograph parameter is outside its valid range (message names it, its value, the range)."""


def require(name: str, value: float, *, positive: bool) -> float:
    """Return ``value`` as float if finite and > 0 (``positive``) or >= 0, else raise."""
    value = float(value)
    ok = math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)
    if not ok:
        rng = "> 0" if positive else ">= 0"
        raise ParameterError(f"parameter '{name}' must be {rng} (got {value:g})")
    return value
