"""A scenario's lumped description of a pantograph (``[pantographs.lumped]``: m, c, k, k_h),
which the closed form uses for an FMU whose receptance pcosim cannot read, checked by the
pantograph model that will use it."""
from __future__ import annotations

from pantograph_model import PantographParameters

__all__ = ["lumped_chain"]


def lumped_chain(table: dict) -> dict:
    """The table's chain as plain lists, {"m", "c", "k", "k_h"}, after building its
    ``PantographParameters`` (an InputError names the bad value and its valid range)."""
    p = PantographParameters.from_dict(dict(table))
    return {"m": list(p.m), "c": list(p.c), "k": list(p.k), "k_h": p.k_h}
