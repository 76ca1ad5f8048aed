"""Unit conversion of a connection: the factor and offset taking an output's value to the
unit of the input it feeds, from the units the two FMUs declare (their UnitDefinitions).
"""
from __future__ import annotations

from .scenario_elements import ScenarioError

__all__ = ["unit_conversion"]


def unit_conversion(src_unit: str, dst_unit: str, src_units: dict, dst_units: dict, where: str):
    """(factor, offset, note) taking a value in ``src_unit`` to ``dst_unit``, with the units
    the two FMUs define (name -> ``fmi.UnitDefinition``). A missing unit is taken to be the
    other side's (noted); declared units that differ are converted when both FMUs define
    them with the same base units, else refused."""
    if src_unit == dst_unit:
        return 1.0, 0.0, ""
    if not src_unit or not dst_unit:
        side, unit = ("output", dst_unit) if not src_unit else ("input", src_unit)
        return 1.0, 0.0, f"{where}: the {side} has no unit; taken to be in '{unit}'"
    a, b = src_units.get(src_unit), dst_units.get(dst_unit)
    if a is None or b is None:
        missing = src_unit if a is None else dst_unit
        raise ScenarioError(f"{where}: units differ ('{src_unit}' -> '{dst_unit}') and '{missing}' is not in "
                            "its FMU's UnitDefinitions, so it cannot be converted; add a factor to the "
                            "connection")
    if a.exponents != b.exponents:
        raise ScenarioError(f"{where}: units differ ('{src_unit}' -> '{dst_unit}'): they measure different "
                            "quantities")
    return a.factor / b.factor, (a.offset - b.offset) / b.factor, (
        f"{where}: converted from '{src_unit}' to '{dst_unit}'")
