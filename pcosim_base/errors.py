"""The user-error types and the range checks that raise them.

:class:`InputError` is the one base class of every error that the input causes (a scenario,
a design, a profile, a parameter, an FMU refusing its parameters); the command line reports
exactly those as one line with exit status 2. Everything else is a bug.
"""
from __future__ import annotations

import math

__all__ = ["InputError", "ParameterError", "require_finite", "require_positive", "require_nonnegative",
           "require_in_range", "require"]


class InputError(ValueError):
    """The input cannot be used as given; the message says which value and what is valid."""


class ParameterError(InputError):
    """A physical parameter is outside its valid range.

    The message names the parameter, the value received and the valid range, e.g.
    ``parameter 'T' must be > 0 (got -5)``.
    """


def require_finite(name: str, value: float) -> float:
    """``value`` as a float if finite, else :class:`ParameterError`."""
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' must be a finite number (got {value:g})")
    return value


def require_positive(name: str, value: float) -> float:
    """``value`` as a float if finite and > 0, else :class:`ParameterError`."""
    value = require_finite(name, value)
    if value <= 0.0:
        raise ParameterError(f"parameter '{name}' must be > 0 (got {value:g})")
    return value


def require_nonnegative(name: str, value: float) -> float:
    """``value`` as a float if finite and >= 0, else :class:`ParameterError`."""
    value = require_finite(name, value)
    if value < 0.0:
        raise ParameterError(f"parameter '{name}' must be >= 0 (got {value:g})")
    return value


def require_in_range(name: str, value: float, low: float, high: float, unit: str = "") -> float:
    """``value`` as a float if finite and in [low, high], else :class:`ParameterError`."""
    value = require_finite(name, value)
    if not low <= value <= high:
        u = f" {unit}" if unit else ""
        raise ParameterError(f"parameter '{name}' must be in [{low:g}, {high:g}]{u} (got {value:g})")
    return value


def require(name: str, value: float, *, positive: bool) -> float:
    """:func:`require_positive` (``positive``) or :func:`require_nonnegative`."""
    return require_positive(name, value) if positive else require_nonnegative(name, value)
