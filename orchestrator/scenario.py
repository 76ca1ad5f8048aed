"""Scenarios as data: FMU instances, parameter values, connections and run settings.

A scenario is a TOML file (the shipped ones are in :mod:`.shipped`); :func:`load_scenario` reads and checks it,
:meth:`Scenario.validate` checks it against the FMUs' model descriptions (names exist,
causality and units match) before anything runs; it builds nothing (``build.resolve_fmus``
finds or builds the FMUs). Every error names the offending key and lists the valid ones.

This module reads the TOML (:func:`parse_scenario`, :func:`load_scenario`) and is where the
scenario's public names are imported from; the elements are in :mod:`.scenario_elements`,
the :class:`Scenario` and its checks in :mod:`.scenario_model`, unit conversion in
:mod:`.units`.
"""
from __future__ import annotations

from pathlib import Path

from pcosim_base import InputError, read_toml

from .evaluation.lumped import lumped_chain
from .scenario_elements import (Connection, Coupling, Evaluation, Instance, PantographRole, RunSettings,
                                ScenarioError, split_ref)
from .scenario_model import Scenario, check_evaluation, check_run
from .units import unit_conversion

__all__ = ["ScenarioError", "Instance", "Connection", "Coupling", "unit_conversion", "PantographRole",
           "RunSettings", "Evaluation", "Scenario", "load_scenario", "parse_scenario"]


_TOP_KEYS = {"title", "run", "instances", "connections", "pantographs", "evaluation", "record"}
_RUN_KEYS = set(RunSettings.__dataclass_fields__)
_EVAL_KEYS = set(Evaluation.__dataclass_fields__)


def _unknown(where: str, given, valid) -> None:
    bad = sorted(set(given) - set(valid))
    if bad:
        raise ScenarioError(f"unknown key(s) {bad} in {where}; valid keys are {sorted(valid)}")


def _connection(c, where: str) -> Connection:
    """``["source.output", "target.input"]``, or a table ``{source, target, factor, offset}``."""
    if isinstance(c, dict):
        _unknown(f"{where}: connection {c.get('source', '?')} -> {c.get('target', '?')}", c,
                 {"source", "target", "factor", "offset"})
        if "source" not in c or "target" not in c:
            raise ScenarioError(f"{where}: a connection table needs 'source' and 'target' (got {c!r})")
        vals = {}
        for key, default in (("factor", 1.0), ("offset", 0.0)):
            v = c.get(key, default)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or abs(v) == float("inf"):
                raise ScenarioError(f"{where}: connection {c['source']} -> {c['target']}: '{key}' must be a "
                                    f"finite number (got {v!r})")
            vals[key] = float(v)
        if vals["factor"] == 0.0:
            raise ScenarioError(f"{where}: connection {c['source']} -> {c['target']}: 'factor' must not be 0")
        return Connection(str(c["source"]), str(c["target"]), vals["factor"], vals["offset"])
    if not (isinstance(c, (list, tuple)) and len(c) == 2):
        raise ScenarioError(f"{where}: each connection is ['source.output', 'target.input'] or a table "
                            f"{{source, target, factor, offset}} (got {c!r})")
    return Connection(str(c[0]), str(c[1]))


def _lumped(table, where: str) -> dict | None:
    """A role's ``[pantographs.lumped]`` table (m, c, k lists, head first; optional k_h),
    checked by the pantograph model (:mod:`.evaluation.lumped`); None when there is none."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ScenarioError(f"{where} must be a table of m, c, k (lists, head first) and k_h (got {table!r})")
    _unknown(where, table, {"m", "c", "k", "k_h"})
    try:
        return lumped_chain(table)
    except InputError as exc:
        raise ScenarioError(f"{where}: {exc}") from None


def parse_scenario(data: dict, base_dir: Path = Path("."), where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML, refusing unknown keys."""
    _unknown(where, data, _TOP_KEYS)
    for key, kind in (("run", dict), ("evaluation", dict), ("instances", list), ("connections", list),
                      ("pantographs", list), ("record", list)):
        if key in data and not isinstance(data[key], kind):
            shape = f"a table [{key}]" if kind is dict else f"an array ({'[[' + key + ']]' if key in ('instances', 'pantographs') else key + ' = [...]'})"
            raise ScenarioError(f"{where}: '{key}' must be {shape} (got {type(data[key]).__name__})")
    for key in ("instances", "pantographs"):
        for i, item in enumerate(data.get(key, [])):
            if not isinstance(item, dict):
                raise ScenarioError(f"{where}: [[{key}]] #{i + 1} must be a table (got {item!r})")
    run = data.get("run", {})
    _unknown(f"{where} [run]", run, _RUN_KEYS)
    ev = data.get("evaluation", {})
    _unknown(f"{where} [evaluation]", ev, _EVAL_KEYS)
    insts = []
    for i, raw in enumerate(data.get("instances", [])):
        _unknown(f"{where} [[instances]] #{i + 1}", raw, {"name", "fmu", "parameters"})
        if "name" not in raw or "fmu" not in raw:
            raise ScenarioError(f"{where} [[instances]] #{i + 1} needs 'name' and 'fmu'")
        params = raw.get("parameters", {})
        if not isinstance(params, dict):
            raise ScenarioError(f"{where} [[instances]] #{i + 1}: 'parameters' must be a table (got {params!r})")
        insts.append(Instance(str(raw["name"]), str(raw["fmu"]), dict(params)))
    if not insts:
        raise ScenarioError(f"{where} declares no [[instances]]")
    names = [i.name for i in insts]
    if len(set(names)) != len(names):
        raise ScenarioError(f"{where}: instance names must be unique (got {names})")
    conns = [_connection(c, where) for c in data.get("connections", [])]
    roles = []
    for i, raw in enumerate(data.get("pantographs", [])):
        _unknown(f"{where} [[pantographs]] #{i + 1}", raw, {"name", "force", "position", "height", "uplift",
                                                             "lumped"})
        try:
            roles.append(PantographRole(str(raw["name"]), str(raw["force"]), str(raw["position"]),
                                        str(raw.get("height", "")), str(raw.get("uplift", "")),
                                        _lumped(raw.get("lumped"), f"{where} [pantographs.lumped] of '{raw['name']}'")))
        except KeyError as exc:
            raise ScenarioError(f"{where} [[pantographs]] #{i + 1} needs '{exc.args[0]}'") from None
    settings = check_run(RunSettings(**run))
    if settings.order:
        bad = [o for o in settings.order if o not in names]
        if bad or sorted(settings.order) != sorted(names):
            raise ScenarioError(f"[run] order must list every instance once: {names} (got {list(settings.order)})")
    evaluation = check_evaluation(Evaluation(**ev))
    record = data.get("record", [])
    if not (isinstance(record, list) and all(isinstance(r, str) for r in record)):
        raise ScenarioError(f"{where}: 'record' must be a list of 'instance.output' names (got {record!r})")
    for r in record:
        split_ref(r)
    return Scenario(title=str(data.get("title", "")), instances=tuple(insts), connections=tuple(conns),
                    run=settings, evaluation=evaluation, pantographs=tuple(roles), base_dir=base_dir,
                    record=tuple(record))


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file, or a shipped scenario by name (errors name the file and the key)."""
    from .shipped import resolve
    p = resolve(path, "scenario", error=ScenarioError)
    data = read_toml(p, "scenario file", ScenarioError)
    return parse_scenario(data, base_dir=p.resolve().parent, where=f"'{p.name}'")
