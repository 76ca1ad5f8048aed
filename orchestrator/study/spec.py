"""Study files: a base scenario, the quantities varied over it, and the cases they make.

A study is a TOML file::

    title = "sigma against speed"
    base = "asm2_single"   # a scenario file relative to the study file, or a shipped name
    combine = "grid"                          # or "zip" (the lists side by side)

    [[vary]]                                  # an instance parameter, a run or evaluation setting
    name = "catenary.speed"
    range = { start = 200, stop = 350, step = 50, unit = "km/h" }   # stop included

    [[vary]]
    name = "run.step"
    values = [0.004, 0.002]

    [random]                                  # n cases drawn per grid point
    n = 32
    seed = 1
    [[random.parameters]]
    name = "catenary.dropper_seed"
    distribution = "integers"                 # normal, uniform, truncnormal, integers
    low = 0
    high = 1000000

    [derived]                                 # expressions of the case's values, in SI units
    "catenary.F_mean" = "0.00097 * (catenary.speed * 3.6)**2 + 70"   # Eq. 41
    "pantograph.F_static" = "catenary.F_mean"

:func:`load_study` reads and checks it; :meth:`Study.cases` expands it; both refuse what
cannot be run with one line naming the key. A random case's values come from a generator
seeded with (seed, case number): the same seed gives the same cases in any order of
execution and on any number of workers.
"""
from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pcosim_base import InputError, read_toml

from ..shipped import resolve

from ..scenario import Scenario
from ..ssp import load_system
from ..units import UNITS, value_factor

__all__ = ["StudyError", "Varied", "RandomParameter", "Study", "StudyCase", "load_study", "parse_study",
           "UNITS", "RUN_SETTINGS", "EVALUATION_SETTINGS"]


class StudyError(InputError):
    """The study file cannot be run as written (the message says where and what is valid)."""


#: The run settings a study may vary (as ``run.<name>``) with their units.
RUN_SETTINGS = {"stop_time": "s", "step": "s", "tolerance": "", "max_iterations": "", "relaxation": "",
                "record_every": "", "error_tolerance": "", "max_step": "s"}

#: The evaluation settings a study may vary (as ``evaluation.<name>``) with their units.
EVALUATION_SETTINGS = {"start": "s", "end": "s", "lowpass_hz": "Hz", "span_length": "m", "filter": "",
                       "filter_order": ""}

_SETTINGS = {"run": RUN_SETTINGS, "evaluation": EVALUATION_SETTINGS}

_MAX_CASES = 100_000


@dataclass(frozen=True)
class Varied:
    """A quantity taking the listed values (SI, the quantity's unit) in turn."""

    name: str  # 'instance.parameter', 'run.setting' or 'evaluation.setting'
    values: tuple
    unit: str = ""  # of the values: the quantity's own (the FMU variable's)


@dataclass(frozen=True)
class RandomParameter:
    name: str
    distribution: str  # normal, uniform, truncnormal, integers
    args: dict  # mean, sd, low, high (SI)

    def draw(self, rng: np.random.Generator):
        a = self.args
        if self.distribution == "normal":
            return float(rng.normal(a["mean"], a["sd"]))
        if self.distribution == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.distribution == "integers":
            return int(rng.integers(a["low"], a["high"], endpoint=True))
        while True:  # truncated normal, by rejection (the bounds keep at least 1e-3 of the mass)
            x = float(rng.normal(a["mean"], a["sd"]))
            if a["low"] <= x <= a["high"]:
                return x


@dataclass(frozen=True)
class StudyCase:
    """One case: its number, the values it sets (as written in the table) and the scenario."""

    index: int
    values: dict  # name -> value (SI)
    scenario: Scenario


@dataclass(frozen=True)
class Study:
    title: str
    base: Scenario
    base_path: Path
    varied: tuple[Varied, ...] = ()
    combine: str = "grid"
    random: tuple[RandomParameter, ...] = ()
    n_random: int = 0
    seed: int = 0
    derived: dict = field(default_factory=dict)  # name -> expression
    path: Path | None = None

    @property
    def names(self) -> list[str]:
        """The table's columns of values: varied, random, derived."""
        return [v.name for v in self.varied] + [r.name for r in self.random] + list(self.derived)

    def points(self) -> list[dict]:
        """The values of the varied quantities, case by case (before the random draws)."""
        if not self.varied:
            return [{}]
        if self.combine == "zip":
            return [dict(zip([v.name for v in self.varied], vals)) for vals in zip(*[v.values for v in self.varied])]
        out = [{}]
        for v in self.varied:
            out = [{**p, v.name: x} for p in out for x in v.values]
        return out

    def __len__(self) -> int:
        """The number of cases."""
        v = self.varied
        points = (len(v[0].values) if self.combine == "zip" else math.prod(len(x.values) for x in v)) if v else 1
        return points * max(1, self.n_random)

    def iter_cases(self):
        """Every case in turn, numbered from 0, with its resolved scenario (case k's random
        draws come from the generator seeded with (seed, k), whatever the number of cases)."""
        k = 0
        for p in self.points():
            for _ in range(max(1, self.n_random)):
                values = dict(p)
                if self.n_random:
                    rng = np.random.default_rng([self.seed, k])
                    for r in self.random:
                        values[r.name] = r.draw(rng)
                for name, expr in self.derived.items():
                    values[name] = _evaluate(expr, values, f"[derived] {name!r}")
                yield StudyCase(k, values, apply(self.base, values))
                k += 1

    def cases(self) -> list[StudyCase]:
        """Every case, numbered from 0, with its resolved scenario."""
        return list(self.iter_cases())


def apply(base: Scenario, values: dict) -> Scenario:
    """The base scenario with the case's values: 'run.x' and 'evaluation.x' settings and
    instance parameters."""
    run = {k[4:]: v for k, v in values.items() if k.startswith("run.")}
    ev = {k[11:]: v for k, v in values.items() if k.startswith("evaluation.")}
    params = {k: v for k, v in values.items() if k.split(".", 1)[0] not in _SETTINGS}
    sc = base.with_parameters(params) if params else base
    try:
        sc = sc.with_run(**run) if run else sc
        return sc.with_evaluation(**ev) if ev else sc
    except InputError as exc:
        raise StudyError(str(exc)) from None


# --- reading --------------------------------------------------------------------------------------

_TOP = {"title", "base", "combine", "vary", "random", "derived"}


def load_study(path: str | Path) -> Study:
    """Read and check a study file, or a shipped study by name (the base scenario and its FMUs'
    variables included)."""
    p = resolve(path, "study", error=StudyError)
    data = read_toml(p, "study file", StudyError)
    return parse_study(data, p.resolve().parent, where=f"'{p.name}'", path=p)


def parse_study(data: dict, base_dir: Path, where: str = "study", path: Path | None = None,
                variables: dict | None = None) -> Study:
    """A :class:`Study` from parsed TOML. ``variables``: {instance: {name: fmi.Variable}} of the
    base scenario's FMUs, to check names and units (found from the base when not given)."""
    bad = sorted(set(data) - _TOP)
    if bad:
        raise StudyError(f"{where}: unknown key(s) {bad}; valid keys are {sorted(_TOP)}")
    if not isinstance(data.get("base"), str):
        raise StudyError(f"{where}: 'base' must name a scenario file (got {data.get('base')!r})")
    base_path = resolve(data["base"], "scenario", base_dir, error=StudyError).resolve()
    if not base_path.is_file():
        raise StudyError(f"{where}: base scenario '{data['base']}' does not exist")
    base = load_system(base_path)
    if variables is None:
        variables = _variables(base)
    combine = data.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise StudyError(f"{where}: 'combine' must be 'grid' or 'zip' (got {combine!r})")
    vary = data.get("vary", [])
    if not isinstance(vary, list) or not all(isinstance(v, dict) for v in vary):
        raise StudyError(f"{where}: 'vary' must be an array of tables [[vary]]")
    varied = tuple(_varied(v, i, where, base, variables) for i, v in enumerate(vary))
    names = [v.name for v in varied]
    if len(set(names)) != len(names):
        raise StudyError(f"{where}: a quantity is varied twice ({names})")
    if combine == "zip" and len({len(v.values) for v in varied}) > 1:
        raise StudyError(f"{where}: combine = 'zip' needs lists of one length (got "
                         f"{[len(v.values) for v in varied]})")
    rnd = data.get("random", {})
    if not isinstance(rnd, dict):
        raise StudyError(f"{where}: 'random' must be a table [random]")
    bad = sorted(set(rnd) - {"n", "seed", "parameters"})
    if bad:
        raise StudyError(f"{where}: unknown key(s) {bad} in [random]; valid keys are ['n', 'parameters', 'seed']")
    n = rnd.get("n", 0)
    seed = rnd.get("seed", 0)
    if rnd and not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= _MAX_CASES):
        raise StudyError(f"{where}: [random] n must be an integer in [1, {_MAX_CASES}] (got {n!r})")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise StudyError(f"{where}: [random] seed must be an integer >= 0 (got {seed!r})")
    params = rnd.get("parameters", [])
    if not isinstance(params, list) or not all(isinstance(r, dict) for r in params):
        raise StudyError(f"{where}: [random] parameters must be an array of tables [[random.parameters]]")
    random = tuple(_random(r, i, where, base, variables) for i, r in enumerate(params))
    if random and not rnd.get("n"):
        raise StudyError(f"{where}: [random] needs n, the number of cases to draw")
    derived = data.get("derived", {})
    if not isinstance(derived, dict) or not all(isinstance(e, str) for e in derived.values()):
        raise StudyError(f"{where}: [derived] must map names to expressions in quotes")
    known = set(names) | {r.name for r in random}
    for name, expr in derived.items():
        _target(name, f"{where} [derived]", base, variables)
        _check_expression(expr, known, f"{where} [derived] {name!r}")
        known.add(name)
    if len(set(names) | {r.name for r in random} | set(derived)) != len(names) + len(random) + len(derived):
        raise StudyError(f"{where}: a quantity is both varied, drawn or derived")
    points = (len(varied[0].values) if combine == "zip" else math.prod(len(v.values) for v in varied)) \
        if varied else 1
    total = points * max(1, int(n) if rnd else 0)  # counted before any case is made
    if total > _MAX_CASES:
        raise StudyError(f"{where}: {_count(total)} cases ({' x '.join(_case_factors(varied, combine, rnd, n))}): "
                         f"at most {_MAX_CASES} in one study")
    return Study(title=str(data.get("title", "")), base=base, base_path=base_path, varied=varied, combine=combine,
                 random=random, n_random=int(n) if rnd else 0, seed=int(seed), derived=dict(derived), path=path)


def _count(x: float) -> str:
    """A count for a message: as an integer up to 1e15, else as a power of ten."""
    if not math.isfinite(x):
        return "more than 1e308"
    return f"{int(x)}" if x < 1e15 else f"{x:.1e}"


def _case_factors(varied, combine: str, rnd, n) -> list[str]:
    out = [f"{len(varied[0].values)} zipped"] if varied and combine == "zip" else \
        [f"{len(v.values)} {v.name}" for v in varied]
    return out + ([f"{n} random"] if rnd else [])


def _variables(sc: Scenario) -> dict:
    """{instance: {name: Variable}} of the scenario's FMUs (built when needed)."""
    from ..build import resolve_fmus
    from ..fmi import model_info
    paths = resolve_fmus(sc)
    return {i.name: model_info(paths[i.name])[2] for i in sc.instances}


def _target(name, where: str, base: Scenario, variables: dict) -> str:
    """The unit of the quantity ``name`` ('instance.parameter', 'run.setting' or
    'evaluation.setting')."""
    if not isinstance(name, str) or "." not in name:
        raise StudyError(f"{where}: name must be 'instance.parameter', 'run.setting' or 'evaluation.setting' "
                         f"(got {name!r})")
    inst, var = name.split(".", 1)
    if inst in _SETTINGS:
        if var not in _SETTINGS[inst]:
            raise StudyError(f"{where}: '{inst}.{var}' is not a setting a study can vary; they are "
                             f"{sorted(f'{inst}.{k}' for k in _SETTINGS[inst])}")
        return _SETTINGS[inst][var]
    if inst not in variables:
        raise StudyError(f"{where}: no instance '{inst}' in the base scenario; instances are {sorted(variables)}")
    v = variables[inst].get(var)
    if v is None or v.causality != "parameter":
        params = sorted(n for n, x in variables[inst].items() if x.causality == "parameter")
        raise StudyError(f"{where}: instance '{inst}' has no parameter '{var}'; its parameters are {params}")
    return v.unit or ""


def _number(where: str, key: str, x) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise StudyError(f"{where}: '{key}' must be a finite number (got {x!r})")
    return float(x)


def _to(unit: str, target_unit: str, where: str) -> float:
    """The factor taking a value in ``unit`` to ``target_unit``."""
    return value_factor(unit, target_unit, where, StudyError)


def _varied(t: dict, i: int, where: str, base: Scenario, variables: dict) -> Varied:
    w = f"{where} [[vary]] #{i + 1}"
    bad = sorted(set(t) - {"name", "values", "range", "unit"})
    if bad:
        raise StudyError(f"{w}: unknown key(s) {bad}; valid keys are ['name', 'range', 'unit', 'values']")
    name = t.get("name")
    unit = _target(name, w, base, variables)
    w = f"{w} ({name})"
    if ("values" in t) == ("range" in t):
        raise StudyError(f"{w}: give either 'values' (a list) or 'range' {{start, stop, step}}")
    if "values" in t:
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            raise StudyError(f"{w}: 'values' must be a non-empty list (got {vals!r})")
        f = _to(t.get("unit", unit), unit, w)
        out = tuple(v if isinstance(v, (str, bool)) or (isinstance(v, int) and f == 1.0) else
                    _number(w, "values", v) * f for v in vals)
        return Varied(name, out, unit)
    r = t["range"]
    if not isinstance(r, dict) or set(r) - {"start", "stop", "step", "unit"} or not {"start", "stop", "step"} <= set(r):
        raise StudyError(f"{w}: 'range' must be {{start, stop, step[, unit]}} (got {r!r})")
    a, b, h = (_number(w, k, r[k]) for k in ("start", "stop", "step"))
    span = (b - a) / h if h != 0 else math.nan  # inf where the step is too small to count with
    if h == 0 or span < -1e-9:
        raise StudyError(f"{w}: the range from {a:g} to {b:g} in steps of {h:g} is empty")
    if not span + 1 <= _MAX_CASES:
        raise StudyError(f"{w}: the range from {a:g} to {b:g} in steps of {h:g} has "
                         f"{_count(span + 1)} values: at most {_MAX_CASES}")
    n = int(math.floor(span + 1e-9)) + 1
    f = _to(r.get("unit", t.get("unit", unit)), unit, w)
    return Varied(name, tuple((a + k * h) * f for k in range(n)), unit)


_DISTRIBUTIONS = {"normal": ("mean", "sd"), "uniform": ("low", "high"), "truncnormal": ("mean", "sd", "low", "high"),
                  "integers": ("low", "high")}


def _random(t: dict, i: int, where: str, base: Scenario, variables: dict) -> RandomParameter:
    w = f"{where} [[random.parameters]] #{i + 1}"
    name = t.get("name")
    unit = _target(name, w, base, variables)
    w = f"{w} ({name})"
    dist = t.get("distribution")
    if dist not in _DISTRIBUTIONS:
        raise StudyError(f"{w}: distribution must be one of {sorted(_DISTRIBUTIONS)} (got {dist!r})")
    need = _DISTRIBUTIONS[dist]
    bad = sorted(set(t) - {"name", "distribution", "unit", *need})
    missing = [k for k in need if k not in t]
    if bad or missing:
        raise StudyError(f"{w}: a {dist} distribution takes {list(need)}" + (f"; unknown {bad}" if bad else "")
                         + (f"; missing {missing}" if missing else ""))
    if dist == "integers":
        if not all(isinstance(t[k], int) and not isinstance(t[k], bool) for k in need) or t["low"] > t["high"]:
            raise StudyError(f"{w}: low and high must be integers, low <= high (got {t['low']!r}, {t['high']!r})")
        return RandomParameter(name, dist, {"low": t["low"], "high": t["high"]})
    f = _to(t.get("unit", unit), unit, w)
    args = {k: _number(w, k, t[k]) * f for k in need}
    if "sd" in args and not args["sd"] > 0:
        raise StudyError(f"{w}: sd must be > 0 (got {t['sd']!r})")
    if "low" in args and not args["low"] < args["high"]:
        raise StudyError(f"{w}: low must be below high (got {t['low']!r}, {t['high']!r})")
    if dist == "truncnormal":
        from scipy.stats import norm
        mass = norm.cdf((args["high"] - args["mean"]) / args["sd"]) - norm.cdf((args["low"] - args["mean"]) / args["sd"])
        if mass < 1e-3:
            raise StudyError(f"{w}: [low, high] holds {mass:.1e} of the normal distribution: at least 1e-3")
    return RandomParameter(name, dist, args)


# --- expressions of [derived] ------------------------------------------------------------------

def _power(a, b):
    """a ** b, computed in floating point first: an integer power of integers can have more
    digits than there is time or memory for (10 ** 10 ** 10), a float one overflows at once
    (OverflowError). Integers whose power is below 2^53 get the exact integer power."""
    x = float(a) ** float(b)
    exact = isinstance(a, int) and isinstance(b, int) and not isinstance(a, bool) and not isinstance(b, bool)
    return a ** b if exact and b >= 0 and abs(x) < 2.0 ** 53 else x


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.Pow: _power, ast.USub: operator.neg, ast.UAdd: operator.pos}

#: The longest expression of [derived] [characters]: far more than a formula needs, and few
#: enough terms that checking and evaluating it stays within Python's recursion limit
MAX_EXPRESSION = 500
_FUNCS = {"sqrt": math.sqrt, "abs": abs, "min": min, "max": max, "round": round, "pi": math.pi}


def _dotted(node) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        head = _dotted(node.value)
        return f"{head}.{node.attr}" if head else None
    return None


def _parse(expr: str, where: str):
    if len(expr) > MAX_EXPRESSION:
        raise StudyError(f"{where}: the expression has {len(expr)} characters: at most {MAX_EXPRESSION}")
    try:
        return ast.parse(expr, mode="eval").body
    except (SyntaxError, RecursionError, MemoryError):  # nested too deep for Python's parser
        raise StudyError(f"{where}: {expr[:60]!r}{'...' if len(expr) > 60 else ''} is not an expression") from None


def _check_expression(expr: str, known: set, where: str) -> None:
    """Refuse what an expression may not hold: only numbers, + - * / **, the functions
    {sqrt, abs, min, max, round, pi} and the names of quantities set before it."""
    def check(node):
        name = _dotted(node)
        if name is not None:
            if name in _FUNCS:
                return
            if "." not in name:
                raise StudyError(f"{where}: unknown name {name!r}; names are 'instance.parameter', "
                                 f"'run.setting' or 'evaluation.setting', functions {sorted(_FUNCS)}")
            if name not in known:
                raise StudyError(f"{where}: {name!r} is not varied, drawn or derived before it; known: "
                                 f"{sorted(known)}")
            return
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise StudyError(f"{where}: {node.value!r} is not a number")
            return
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            check(node.left)
            check(node.right)
        elif isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            check(node.operand)
        elif isinstance(node, ast.Call) and _dotted(node.func) in _FUNCS and not node.keywords:
            for a in node.args:
                check(a)
        else:
            raise StudyError(f"{where}: {type(node).__name__} is not allowed in an expression")
    check(_parse(expr, where))


def _evaluate(expr: str, values: dict, where: str):
    def ev(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return node.value
        name = _dotted(node)
        if name is not None:
            return values[name] if name in values else _FUNCS[name]
        if isinstance(node, ast.BinOp):
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp):
            return _OPS[type(node.op)](ev(node.operand))
        if isinstance(node, ast.Call):
            return ev(node.func)(*[ev(a) for a in node.args])
        raise StudyError(f"{where}: cannot evaluate {ast.dump(node)}")
    try:
        out = ev(_parse(expr, where))
    except OverflowError:
        raise StudyError(f"{where}: {expr!r} overflows for {values}: a value must be finite") from None
    except (ArithmeticError, ValueError, TypeError) as exc:
        raise StudyError(f"{where}: {expr!r} cannot be evaluated for {values}: {exc}") from None
    if isinstance(out, float) and not math.isfinite(out):
        raise StudyError(f"{where}: {expr!r} is {out} for {values}: a value must be finite")
    return out
