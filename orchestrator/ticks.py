"""Integer time of the co-simulation master: times are whole numbers of ticks (1 tick =
1 ns), so that a run's time is never accumulated as ``t += dt``.
"""
from __future__ import annotations

from .scenario_elements import ScenarioError

__all__ = ["TICKS_PER_SECOND", "to_ticks"]

TICKS_PER_SECOND = 1_000_000_000


def to_ticks(seconds: float, what: str) -> int:
    """``seconds`` as a whole number of ticks (``what`` names it in the error)."""
    ticks = round(seconds * TICKS_PER_SECOND)
    if ticks <= 0 or abs(ticks / TICKS_PER_SECOND - seconds) > 1e-12 * max(1.0, seconds):
        raise ScenarioError(f"{what} must be a positive whole number of nanoseconds (got {seconds!r} s)")
    return ticks
