"""Units: the conversion of a connection (the factor and offset taking an output's value to
the unit of the input it feeds, from the units the two FMUs declare: their UnitDefinitions),
and the units a value may be given in (studies, SSP parameter sets) with their factors.
"""
from __future__ import annotations

from .scenario_elements import ScenarioError

__all__ = ["unit_conversion", "UNITS", "value_factor"]

#: Units a value may be given in: (factor to SI, dimension).
UNITS = {
    "m": (1.0, "length"), "mm": (1e-3, "length"), "km": (1e3, "length"),
    "m/s": (1.0, "speed"), "km/h": (1 / 3.6, "speed"),
    "N": (1.0, "force"), "kN": (1e3, "force"),
    "s": (1.0, "time"), "ms": (1e-3, "time"),
    "kg": (1.0, "mass"), "N/m": (1.0, "stiffness"), "kN/m": (1e3, "stiffness"),
    "N.s/m": (1.0, "damping"), "Hz": (1.0, "frequency"), "": (1.0, "number"),
}


def value_factor(unit: str, target_unit: str, where: str, error=ScenarioError) -> float:
    """The factor taking a value given in ``unit`` to a quantity in ``target_unit`` (a value
    in the quantity's own unit, whichever it is, is taken as it is); ``error`` (an
    InputError) when they do not convert."""
    if unit == target_unit:
        return 1.0
    if unit not in UNITS:
        raise error(f"{where}: unit {unit!r} is not one of {sorted(u for u in UNITS if u)}")
    if target_unit not in UNITS:
        if unit in ("", target_unit):
            return 1.0
        raise error(f"{where}: the quantity is in {target_unit!r}, which {unit!r} does not convert to")
    (fa, da), (fb, db) = UNITS[unit], UNITS[target_unit]
    if da != db:
        raise error(f"{where}: unit {unit!r} ({da}) does not convert to {target_unit!r} ({db})")
    return fa / fb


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
