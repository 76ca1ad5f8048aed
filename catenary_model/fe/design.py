"""Catenary design data for the finite-element model: typed parameters (SI units) and TOML.

A design file describes the line: spans and dropper positions, the wires with their
sections, materials and tensions, stitch wires, steady arms, clamps, supports, heights,
pre-sag and damping, and optionally the installation tolerances (random dropper length
errors, :class:`Tolerances`). Presets live in ``catenary_model/fe/designs/`` (``seed``,
``uniform_string``, ``en50318_2002``); :func:`load_design` takes a preset name or a path,
:func:`with_tolerances` gives a copy with other tolerances. Every value is checked; errors
name the key, the value and the valid range.
"""
from __future__ import annotations

import itertools
import math
import numbers
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from pcosim_base import ParameterError, read_toml

from .elements import element_count


__all__ = ["WireSection", "Droppers", "StitchWire", "SteadyArm", "Foundation", "Damping", "Tolerances",
           "CatenaryDesign", "DesignError", "load_design", "preset_descriptions", "design_from_dict", "with_tolerances",
           "PRESETS",
           "DESIGN_DIR", "MAX_SPANS", "MAX_DOFS", "MAX_DROPPER_LENGTH_SD", "estimated_dofs", "check_size"]

DESIGN_DIR = Path(__file__).resolve().parent / "designs"
PRESETS = ("seed", "uniform_string", "en50318_2002")
G = 9.81  # gravity [m/s^2]

#: Most spans a design may have: tens of kilometres at usual span lengths, more than any run
#: the model is meant for covers (the set-up and every time step grow with the line's length).
#: benchmarks/fe_assembly.py measures the set-up against the number of spans.
MAX_SPANS = 1000

#: Most degrees of freedom the FE model may have, as :func:`estimated_dofs` counts them before
#: meshing (about the wires' dofs per node times the line's length over the mesh size). The
#: statics, the assembly and the stepper's banded factor grow linearly with it: at this size
#: they stay within a few GiB of memory and well under a minute on a 2-core machine with
#: 24 GiB, and MAX_SPANS spans of the seed line fit at the default mesh size (finer meshes
#: allow fewer spans). benchmarks/fe_assembly.py gives the measured times and memory.
MAX_DOFS = 2_000_000

#: Largest standard deviation of the droppers' length errors a design takes [m] (installation
#: tolerances are some millimetres; the statics refuse errors that make a dropper slack).
MAX_DROPPER_LENGTH_SD = 0.05


class DesignError(ParameterError):
    """A catenary design value is missing, out of range or inconsistent."""


def _num(where: str, key: str, value, *, positive=False, nonnegative=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DesignError(f"{where}: '{key}' must be a number (got {value!r})")
    value = float(value)
    if not math.isfinite(value):
        raise DesignError(f"{where}: '{key}' must be finite (got {value})")
    if positive and value <= 0:
        raise DesignError(f"{where}: '{key}' must be > 0 (got {value:g})")
    if nonnegative and value < 0:
        raise DesignError(f"{where}: '{key}' must be >= 0 (got {value:g})")
    return value


@dataclass(frozen=True)
class WireSection:
    """A tensioned wire: Euler-Bernoulli beam with bending and geometric stiffness."""

    mass_per_length: float  # [kg/m]
    EA: float  # axial stiffness [N]
    EI: float  # bending stiffness [N m^2]
    T: float  # tension [N]

    @property
    def wave_speed(self) -> float:
        """Speed of transverse waves on the tensioned wire, sqrt(T / (rho A)) [m/s]."""
        return math.sqrt(self.T / self.mass_per_length)

    @classmethod
    def from_table(cls, where: str, t: dict) -> "WireSection":
        """From ``rho, E, A, I, T`` (the paper's Table A.4) or ``mass_per_length, EA, EI, T``."""
        _unknown(where, t, {"rho", "E", "A", "I", "T", "mass_per_length", "EA", "EI"})
        if "rho" in t or "A" in t:
            need = ["rho", "E", "A", "I", "T"]
            _require(where, t, need)
            rho = _num(where, "rho", t["rho"], positive=True)
            E = _num(where, "E", t["E"], positive=True)
            A = _num(where, "A", t["A"], positive=True)
            I = _num(where, "I", t["I"], nonnegative=True)  # noqa: E741
            return cls(rho * A, E * A, E * I, _num(where, "T", t["T"], positive=True))
        _require(where, t, ["mass_per_length", "EA", "EI", "T"])
        return cls(_num(where, "mass_per_length", t["mass_per_length"], positive=True),
                   _num(where, "EA", t["EA"], positive=True),
                   _num(where, "EI", t["EI"], nonnegative=True),
                   _num(where, "T", t["T"], positive=True))


@dataclass(frozen=True)
class Droppers:
    """Tension-only bars between messenger and contact wire (or stitch wire)."""

    positions: tuple[float, ...]  # from the start of the span [m]
    mass_per_length: float  # [kg/m]
    EA: float  # [N]
    clamp_mass_contact: float = 0.2  # [kg] on the contact wire
    clamp_mass_messenger: float = 0.2  # [kg] on the messenger
    stiffness: float | None = None  # axial stiffness of each dropper [N/m], when given instead of EA


@dataclass(frozen=True)
class StitchWire:
    """'Y' stitch wire centred on each support, carrying the droppers within it."""

    length: float  # [m]
    mass_per_length: float  # [kg/m]
    EA: float  # [N]
    T: float  # tension at the supports [N]


@dataclass(frozen=True)
class SteadyArm:
    mass: float = 1.0  # [kg] added at the contact wire at the support
    stiffness: float = 0.0  # vertical stiffness at the contact wire [N/m]


@dataclass(frozen=True)
class Foundation:
    """A continuous visco-elastic layer under the contact wire (the ASM2 idealisation)."""

    stiffness: float  # per unit length [N/m^2]


@dataclass(frozen=True)
class Damping:
    alpha: float = 0.0125  # mass-proportional Rayleigh coefficient [1/s]
    beta: float = 1e-4  # stiffness-proportional Rayleigh coefficient [s]


@dataclass(frozen=True)
class Tolerances:
    """Installation tolerances: every dropper is cut to its designed length plus an error,
    independent from dropper to dropper, normal with standard deviation ``dropper_length_sd``;
    the errors follow from ``dropper_seed`` alone (``statics.dropper_length_errors``)."""

    dropper_length_sd: float = 0.0  # [m], in [0, MAX_DROPPER_LENGTH_SD]; 0: every dropper as designed
    dropper_seed: int = 0  # seed of the random errors, >= 0


@dataclass(frozen=True)
class CatenaryDesign:
    """A catenary line: geometry, wires, droppers and their supports (SI units).

    ``messenger``, ``droppers`` and ``stitch_wire`` are None for a single wire on a
    ``foundation`` (the uniform_string preset).
    """

    name: str
    spans: int
    span_length: float  # [m]
    contact_wire: WireSection
    contact_wire_height: float  # at the supports [m]
    presag: float = 0.0  # of the contact wire at mid-span [m], >= 0
    system_height: float = 1.4  # messenger above the contact wire at the supports [m]
    messenger: WireSection | None = None
    droppers: Droppers | None = None
    stitch_wire: StitchWire | None = None
    steady_arm: SteadyArm = field(default_factory=SteadyArm)
    foundation: Foundation | None = None
    messenger_support_stiffness: float = math.inf  # vertical [N/m]; inf: fixed
    damping: Damping = field(default_factory=Damping)
    tolerances: Tolerances = field(default_factory=Tolerances)
    provenance: dict = field(default_factory=dict, compare=False)

    @property
    def length(self) -> float:
        return self.spans * self.span_length

    @property
    def dropper_count(self) -> int:
        return 0 if self.droppers is None else len(self.droppers.positions)

    def dropper_spacing(self) -> list[float]:
        """Distances SA-1, 1-2, ..., n-SA [m] (the paper's Table A.3)."""
        if self.droppers is None:
            return []
        p = [0.0, *self.droppers.positions, self.span_length]
        return [b - a for a, b in zip(p[:-1], p[1:])]


_TOP = {"name", "spans", "span_length", "contact_wire_height", "presag", "system_height",
        "contact_wire", "messenger", "droppers", "stitch_wire", "steady_arm", "foundation",
        "supports", "damping", "tolerances", "provenance"}


def _unknown(where: str, t: dict, valid) -> None:
    if not isinstance(t, dict):
        raise DesignError(f"{where} must be a table (got {type(t).__name__})")
    bad = sorted(set(t) - set(valid))
    if bad:
        raise DesignError(f"{where}: unknown key(s) {bad}; valid keys are {sorted(valid)}")


def _require(where: str, t: dict, keys) -> None:
    missing = [k for k in keys if k not in t]
    if missing:
        raise DesignError(f"{where}: missing {missing}")


def _tolerances(where: str, sd, seed, has_droppers: bool) -> Tolerances:
    """Checked :class:`Tolerances`: sd a number in [0, MAX_DROPPER_LENGTH_SD] m (0 without
    droppers), seed an integer >= 0."""
    sd = _num(where, "dropper_length_sd", sd)
    if not 0.0 <= sd <= MAX_DROPPER_LENGTH_SD:
        raise DesignError(f"{where}: 'dropper_length_sd' must be in [0, {MAX_DROPPER_LENGTH_SD:g}] m (got {sd:g})")
    if sd > 0 and not has_droppers:
        raise DesignError(f"{where}: 'dropper_length_sd' must be 0 for a line without droppers (got {sd:g} m)")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise DesignError(f"{where}: 'dropper_seed' must be an integer >= 0 (got {seed!r})")
    return Tolerances(sd, int(seed))


def with_tolerances(design: CatenaryDesign, dropper_length_sd: float | None = None,
                    dropper_seed: int | None = None) -> CatenaryDesign:
    """A copy of ``design`` with these installation tolerances (None: keep the design's),
    checked as in a design file: ``dropper_length_sd`` in [0, MAX_DROPPER_LENGTH_SD] m,
    ``dropper_seed`` an integer >= 0."""
    t = design.tolerances
    sd = t.dropper_length_sd if dropper_length_sd is None else dropper_length_sd
    seed = t.dropper_seed if dropper_seed is None else dropper_seed
    new = _tolerances(f"design '{design.name}'", sd, seed, design.droppers is not None)
    return replace(design, tolerances=new)


def design_from_dict(d: dict, where: str = "design") -> CatenaryDesign:
    """Build and check a :class:`CatenaryDesign` from a parsed TOML table."""
    _unknown(where, d, _TOP)
    _require(where, d, ["name", "spans", "span_length", "contact_wire", "contact_wire_height"])
    spans = d["spans"]
    if isinstance(spans, bool) or not isinstance(spans, int) or not 1 <= spans <= MAX_SPANS:
        raise DesignError(f"{where}: 'spans' must be an integer in [1, {MAX_SPANS}] (got {spans!r})")
    L = _num(where, "span_length", d["span_length"], positive=True)
    cw = WireSection.from_table(f"{where} [contact_wire]", d["contact_wire"])
    h = _num(where, "contact_wire_height", d["contact_wire_height"], positive=True)
    presag = _num(where, "presag", d.get("presag", 0.0), nonnegative=True)
    sys_h = _num(where, "system_height", d.get("system_height", 1.4), nonnegative=True)
    mess = drop = stitch = found = None
    if "messenger" in d:
        mess = WireSection.from_table(f"{where} [messenger]", d["messenger"])
    if "droppers" in d:
        t = d["droppers"]
        w = f"{where} [droppers]"
        _unknown(w, t, {"positions", "rho", "E", "A", "mass_per_length", "EA", "stiffness",
                        "clamp_mass_contact", "clamp_mass_messenger"})
        _require(w, t, ["positions"])
        pos = t["positions"]
        if not isinstance(pos, list) or not pos:
            raise DesignError(f"{w}: 'positions' must be a non-empty list of distances from the span start [m]")
        pos = tuple(_num(w, f"positions[{i}]", x) for i, x in enumerate(pos))
        for i, x in enumerate(pos):
            if not 0.0 < x < L:
                raise DesignError(f"{w}: dropper {i + 1} at {x:g} m lies outside its span (0, {L:g}) m")
        if any(b <= a for a, b in zip(pos[:-1], pos[1:])):
            raise DesignError(f"{w}: 'positions' must increase along the span (got {list(pos)})")
        if "rho" in t or "A" in t:
            _require(w, t, ["rho", "E", "A"])
            mpl = _num(w, "rho", t["rho"], positive=True) * _num(w, "A", t["A"], positive=True)
            EA = _num(w, "E", t["E"], positive=True) * float(t["A"])
        else:
            _require(w, t, ["mass_per_length"])
            mpl = _num(w, "mass_per_length", t["mass_per_length"], nonnegative=True)
            if "EA" in t:
                EA = _num(w, "EA", t["EA"], positive=True)
            else:
                _require(w, t, ["stiffness"])
                EA = math.nan  # a stiffness per dropper: resolved with the dropper lengths
                _num(w, "stiffness", t["stiffness"], positive=True)
        drop = Droppers(pos, mpl, EA,
                        _num(w, "clamp_mass_contact", t.get("clamp_mass_contact", 0.2), nonnegative=True),
                        _num(w, "clamp_mass_messenger", t.get("clamp_mass_messenger", 0.2), nonnegative=True),
                        float(t["stiffness"]) if "stiffness" in t else None)
    if (mess is None) != (drop is None):
        raise DesignError(f"{where}: a messenger needs droppers and droppers a messenger "
                          f"(got messenger={'yes' if mess else 'no'}, droppers={'yes' if drop else 'no'})")
    if mess is not None and sys_h <= presag:
        raise DesignError(f"{where}: the messenger lies below the contact wire: 'system_height' "
                          f"({sys_h:g} m) must exceed the pre-sag ({presag:g} m)")
    if "stitch_wire" in d:
        t = d["stitch_wire"]
        w = f"{where} [stitch_wire]"
        _unknown(w, t, {"length", "rho", "E", "A", "mass_per_length", "EA", "T"})
        if drop is None:
            raise DesignError(f"{w}: a stitch wire needs droppers to carry")
        _require(w, t, ["length", "T"])
        length = _num(w, "length", t["length"], positive=True)
        if "rho" in t:
            _require(w, t, ["rho", "E", "A"])
            A = _num(w, "A", t["A"], positive=True)
            mpl = _num(w, "rho", t["rho"], positive=True) * A
            EA = _num(w, "E", t["E"], positive=True) * A
        else:
            _require(w, t, ["mass_per_length", "EA"])
            mpl = _num(w, "mass_per_length", t["mass_per_length"], positive=True)
            EA = _num(w, "EA", t["EA"], positive=True)
        reach = min(drop.positions[0], L - drop.positions[-1])
        if length / 2 < max(drop.positions[0], L - drop.positions[-1]):
            raise DesignError(f"{w}: 'length' {length:g} m does not reach the droppers nearest the "
                              f"supports ({reach:g} m and {max(drop.positions[0], L - drop.positions[-1]):g} m "
                              "from them); it must be at least twice that")
        if length / 2 >= L / 2:
            raise DesignError(f"{w}: 'length' {length:g} m must be shorter than a span ({L:g} m)")
        stitch = StitchWire(length, mpl, EA, _num(w, "T", t["T"], positive=True))
    sa = d.get("steady_arm", {})
    _unknown(f"{where} [steady_arm]", sa, {"mass", "stiffness"})
    steady = SteadyArm(_num(f"{where} [steady_arm]", "mass", sa.get("mass", 1.0), nonnegative=True),
                       _num(f"{where} [steady_arm]", "stiffness", sa.get("stiffness", 0.0), nonnegative=True))
    if "foundation" in d:
        t = d["foundation"]
        _unknown(f"{where} [foundation]", t, {"stiffness"})
        found = Foundation(_num(f"{where} [foundation]", "stiffness", t.get("stiffness"), positive=True))
    if mess is None and found is None:
        raise DesignError(f"{where}: the contact wire needs a support: give a messenger with droppers, "
                          "or a [foundation]")
    sup = d.get("supports", {})
    _unknown(f"{where} [supports]", sup, {"messenger_stiffness"})
    ks = sup.get("messenger_stiffness", "fixed")
    ks = math.inf if ks == "fixed" else _num(f"{where} [supports]", "messenger_stiffness", ks, positive=True)
    dm = d.get("damping", {})
    _unknown(f"{where} [damping]", dm, {"alpha", "beta"})
    damping = Damping(_num(f"{where} [damping]", "alpha", dm.get("alpha", 0.0125), nonnegative=True),
                      _num(f"{where} [damping]", "beta", dm.get("beta", 1e-4), nonnegative=True))
    tl = d.get("tolerances", {})
    _unknown(f"{where} [tolerances]", tl, {"dropper_length_sd", "dropper_seed"})
    tol = _tolerances(f"{where} [tolerances]", tl.get("dropper_length_sd", 0.0), tl.get("dropper_seed", 0),
                      drop is not None)
    return CatenaryDesign(name=str(d["name"]), spans=spans, span_length=L, contact_wire=cw,
                          contact_wire_height=h, presag=presag, system_height=sys_h, messenger=mess,
                          droppers=drop, stitch_wire=stitch, steady_arm=steady, foundation=found,
                          messenger_support_stiffness=ks, damping=damping, tolerances=tol,
                          provenance=dict(d.get("provenance", {})))


def _dofs_per_element(EI: float) -> int:
    """A Hermite beam's free dofs per element: w and w' at a node; a string (EI = 0) releases
    the slopes element by element: w and two slopes."""
    return 2 if EI > 0 else 3


def _stitch_nodes(design: CatenaryDesign, mesh_size: float) -> int:
    """Nodes of one stitch wire around an interior support (the widest; 0 without stitch wires)."""
    st, L = design.stitch_wire, design.span_length
    if st is None:
        return 0
    p = [x for x in design.droppers.positions if x < st.length / 2]
    p += [x - L for x in design.droppers.positions if L - x < st.length / 2]
    return element_count([-st.length / 2, 0.0, st.length / 2, *p], mesh_size) + 1


def _dofs_per_span_and_support(design: CatenaryDesign, mesh_size: float) -> tuple[int, int]:
    """(the wires' dofs per span, a stitch wire's per support): bounds, counted without meshing."""
    L = design.span_length
    pts = [0.0, L]
    if design.droppers is not None:
        pts += list(design.droppers.positions)
    if design.stitch_wire is not None:
        pts += [e for e in (design.stitch_wire.length / 2, L - design.stitch_wire.length / 2) if 0 < e < L]
    n_el = element_count(pts, mesh_size)
    per_span = _dofs_per_element(design.contact_wire.EI) * n_el
    if design.messenger is not None:
        per_span += _dofs_per_element(design.messenger.EI) * n_el
    return per_span, _stitch_nodes(design, mesh_size)


def estimated_dofs(design: CatenaryDesign, mesh_size: float) -> int:
    """An upper bound of the FE model's free dofs at elements no longer than ``mesh_size`` [m],
    counted without meshing: per span the contact wire's elements between its special points
    (supports, droppers, stitch-wire ends), as many for the messenger, and one stitch wire's
    nodes per support."""
    per_span, per_support = _dofs_per_span_and_support(design, mesh_size)
    return design.spans * per_span + (design.spans + 1) * per_support


def check_size(design: CatenaryDesign, mesh_size: float) -> int:
    """:func:`estimated_dofs` if the design at ``mesh_size`` [m] is within :data:`MAX_SPANS`
    and :data:`MAX_DOFS`, else :class:`DesignError` naming the value, the limit and the spans
    this mesh size allows. Cheap: the FE model calls it before meshing."""
    if not 1 <= design.spans <= MAX_SPANS:
        raise DesignError(f"design '{design.name}': 'spans' must be in [1, {MAX_SPANS}] (got {design.spans})")
    n = estimated_dofs(design, mesh_size)
    if n <= MAX_DOFS:
        return n
    per_span, per_support = _dofs_per_span_and_support(design, mesh_size)
    fit = (MAX_DOFS - per_support) // (per_span + per_support)
    what = (f"at this mesh size 'spans' must be in [1, {fit}] (or the mesh_size coarser)" if fit >= 1 else
            f"'span_length' must be shorter (one span makes {per_span + 2 * per_support:.3g}) "
            "or the mesh_size coarser")
    raise DesignError(f"design '{design.name}': 'spans' = {design.spans} (of {design.span_length:g} m) at "
                      f"mesh_size {mesh_size:g} m makes about {n:.3g} dofs, more than the {MAX_DOFS:.3g} "
                      f"the FE model takes; {what}")


def preset_descriptions() -> dict[str, str]:
    """{preset: the first sentence of its file's leading comment} of the shipped designs."""
    out = {}
    for name in PRESETS:
        lines = (DESIGN_DIR / f"{name}.toml").read_text().splitlines()
        head = " ".join(ln.lstrip("#").strip() for ln in itertools.takewhile(lambda ln: ln.startswith("#"), lines))
        first = re.split(r"(?<=\.)\s+(?=[A-Z])", head, maxsplit=1)[0]
        out[name] = first if len(first) <= 100 else first[:97].rsplit(" ", 1)[0] + " ..."
    return out


def load_design(name_or_path: str | Path) -> CatenaryDesign:
    """A design TOML file, or a preset (``seed``, ``uniform_string``, ``en50318_2002``) by name;
    a file of that name wins over the preset."""
    p = Path(name_or_path)
    if p.is_file():
        pass
    elif str(name_or_path) in PRESETS:
        p = DESIGN_DIR / f"{name_or_path}.toml"
    elif not p.suffix:
        raise DesignError(f"unknown design preset '{name_or_path}'; presets are {list(PRESETS)} "
                          "(or give a .toml file)")
    data = read_toml(p, "design file", DesignError)
    return design_from_dict(data, where=f"'{p.name}'")

