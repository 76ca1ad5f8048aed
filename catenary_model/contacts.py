"""Where the contact points of N pantographs are: their offsets ahead of the trailing one.

Pantograph 1 leads, pantograph N trails at ``x = v t``; pantograph i runs at ``x = v t + d_i``
with ``d_1 > d_2 > ... > d_N = 0``. One pantograph has ``(0,)``, two ``(L, 0)``.
"""
from __future__ import annotations

import math

from pcosim_base import ParameterError

__all__ = ["check_offsets", "contact_offsets", "parse_offsets", "MAX_OFFSET"]

#: The largest distance [m] of a pantograph ahead of the trailing one (trains are at most a
#: few hundred metres long; beyond this a value is a slip, not a train).
MAX_OFFSET = 10_000.0


def check_offsets(offsets, name: str = "offsets") -> tuple[float, ...]:
    """``offsets`` as a tuple of floats if they are finite, strictly decreasing and end at 0
    (the trailing pantograph), else a one-line :class:`ParameterError`."""
    try:
        d = tuple(float(x) for x in offsets)
    except (TypeError, ValueError):
        raise ParameterError(f"parameter '{name}' must be a list of distances [m] (got {offsets!r})") from None
    if not d:
        raise ParameterError(f"parameter '{name}' must list one distance per pantograph (got none)")
    if not all(math.isfinite(x) for x in d):
        raise ParameterError(f"parameter '{name}' must be finite distances [m] (got {list(d)})")
    if d[-1] != 0.0:
        raise ParameterError(f"parameter '{name}' must end with 0, the trailing pantograph's own offset "
                             f"(got {list(d)})")
    if any(a <= b for a, b in zip(d, d[1:])):
        raise ParameterError(f"parameter '{name}' must be strictly decreasing, pantograph 1 leading "
                             f"(got {list(d)})")
    return d


def parse_offsets(text: str, name: str = "offsets") -> tuple[float, ...]:
    """'111, 74, 37, 0' -> (111.0, 74.0, 37.0, 0.0), checked by :func:`check_offsets`."""
    parts = [p.strip() for p in str(text).replace(";", ",").split(",") if p.strip()]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ParameterError(f"parameter '{name}' must be distances [m] separated by commas, e.g. "
                             f"'74, 37, 0' (got {text!r})") from None
    return check_offsets(values, name)


def contact_offsets(n_pantographs: int, L: float, offsets: str = "") -> tuple[float, ...]:
    """The offsets of ``n_pantographs`` pantographs: ``offsets`` (text, one per pantograph)
    when given, else equal spacings ``L`` [m] (one pantograph: (0,)); the leading one at most
    MAX_OFFSET ahead."""
    n = int(n_pantographs)
    if n < 1 or n != n_pantographs:
        raise ParameterError(f"parameter 'n_pantographs' must be a whole number >= 1 (got {n_pantographs})")
    if str(offsets).strip():
        d = parse_offsets(offsets)
        if len(d) != n:
            raise ParameterError(f"parameter 'offsets' must list {n} distances, one per pantograph, the last 0 "
                                 f"(got {len(d)}: {offsets!r})")
        if d[0] > MAX_OFFSET:
            raise ParameterError(f"parameter 'offsets' must be distances of at most {MAX_OFFSET:g} m (got {list(d)})")
        return d
    if n == 1:
        return (0.0,)
    if not (math.isfinite(L) and 0 < L and L * (n - 1) <= MAX_OFFSET):
        raise ParameterError(f"parameter 'L' must be in (0, {MAX_OFFSET / (n - 1):g}] m for {n} pantographs, the "
                             f"leading one at most {MAX_OFFSET:g} m ahead (got {L:g})")
    return tuple(float(L) * (n - 1 - i) for i in range(n))
