"""Validation helpers that phrase errors in the user's terms."""
from __future__ import annotations

import math

__all__ = ["ParameterError", "require", "read_toml"]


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


def read_toml(path, what: str, error=ParameterError) -> dict:
    """Parse a TOML file; a missing, unreadable or malformed file raises ``error`` with a
    one-line message naming ``what`` it is ("scenario file", "design file", ...)."""
    import tomllib
    from pathlib import Path

    p = Path(path)
    try:
        return tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise error(f"{what} '{p}' does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{what} '{p}' cannot be read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} '{p}' is not valid TOML: {exc}") from None
