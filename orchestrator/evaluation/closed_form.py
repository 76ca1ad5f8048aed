"""A run of the ``CatenaryASM2`` FMU against its closed form (Eqs. 24-30, 45).

When every pantograph's receptance is known -- pcosim's lumped pantograph FMUs, or any FMU
whose ``[[pantographs]]`` role carries a ``[pantographs.lumped]`` table -- the steady contact
forces of the run's string, speed, contact points, height profile and pantographs are known
in closed form. :func:`closed_form_summary` compares them with the record over the
evaluation window, harmonic by harmonic and in sigma both ways (the ideal band limit and the
zero-phase Butterworth), and estimates what is left of the start-up ring at the moving-frame
resonance (not a span harmonic). It reads the FMUs' model descriptions and the record only:
nothing is simulated again. :func:`closed_form_figure` plots the result.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import catenary_model as cm
from catenary_model.contacts import contact_offsets
from catenary_model.realization.fit import resonance_frequency_hz
from pantograph_model import LumpedPantograph, PantographParameters
from pcosim_base import InputError

from ..fmi import model_info
from ..stats import en50317_statistics, filter_gain, harmonic_std, harmonics_of_record, uniform

__all__ = ["NotApplicable", "Port", "ClosedFormModel", "fmu_values", "closed_form_model", "ring_fit",
           "compare_port", "closed_form_block", "closed_form_summary", "closed_form_figure", "may_apply", "LUMPED_FMUS", "MIN_SPANS",
           "MAX_FIT_SAMPLES"]

#: pcosim's lumped pantograph FMUs: their parameters m[i], c[i], k[i], k_h give the receptance
LUMPED_FMUS = ("Pantograph3Mass", "Pantograph2Mass")
#: The fewest passes of a span the evaluation window must hold for the comparison
MIN_SPANS = 4
#: The most samples of the window the fits use (the last ones): the harmonics of a long run
#: are as well determined by its last few hundred thousand samples
MAX_FIT_SAMPLES = 200_000
#: The Butterworth sigma of the closed form sums its harmonics up to where the filter's gain
#: falls below this
_GAIN_FLOOR = 1e-3
#: The closed form's own record starts this long before the window [s]: the Butterworth's
#: start transient stays outside it
_FILTER_MARGIN_S = 2.0


class NotApplicable(Exception):
    """The closed form does not apply to the run (the message says why, in one line)."""


@dataclass(frozen=True)
class Port:
    """Catenary contact point ``index`` (1 leads) and the pantograph pressing on it."""

    index: int
    name: str  # the [[pantographs]] role's name (the instance's, without a role)
    instance: str  # the pantograph's instance
    force: str  # the connection's source feeding the catenary's F_contact_<index>
    factor: float  # the catenary's input = factor * force + offset (units and transformation)
    offset: float
    params: PantographParameters  # its lumped chain
    origin: str  # where the chain's values come from


@dataclass(frozen=True)
class ClosedFormModel:
    """What the closed form of a run is made of."""

    catenary: str  # the CatenaryASM2 instance
    string: cm.ASM2Parameters
    speed: float  # [m/s]
    offsets: tuple[float, ...]  # [m] of the contact points ahead of the trailing one (1 first)
    x_start: float  # [m] the trailing point at t = 0
    profile: cm.HeightProfile
    profile_text: str  # z0_file or z0_harmonics, as given
    ports: tuple[Port, ...]


# --- the model of a run -----------------------------------------------------------------

def _typed(var, text):
    """A start value of the model description (text) as the variable's type."""
    if text is None:
        return None
    if var.type == "Real":
        return float(text)
    if var.type in ("Integer", "Enumeration"):
        return int(text)
    if var.type == "Boolean":
        return str(text).lower() in ("true", "1")
    return str(text)


def fmu_values(path, parameters: dict) -> dict:
    """The parameters of an instance: the scenario's ``parameters`` over the FMU's start values."""
    out = {name: _typed(v, v.start) for name, v in model_info(path)[2].items() if v.causality == "parameter"}
    out.update(parameters)
    return out


def _model_name(path) -> str:
    return model_info(path)[0].modelName


def _catenary(sc, paths):
    """The scenario's one instance whose FMU is ``CatenaryASM2``."""
    names = {i.name: _model_name(paths[i.name]) for i in sc.instances}
    asm2 = [n for n, m in names.items() if m == "CatenaryASM2"]
    if not asm2:
        raise NotApplicable(f"no instance is the CatenaryASM2 FMU (the models are {sorted(set(names.values()))}): "
                            "the closed form is ASM2's")
    if len(asm2) > 1:
        raise NotApplicable(f"instances {asm2} are all CatenaryASM2: the closed form is that of one string")
    return sc.instance(asm2[0])


def may_apply(sc, paths: dict) -> bool:
    """Whether the scenario has the one ASM2 catenary a closed form needs (the model
    description alone is read; :func:`closed_form_model` checks the rest)."""
    try:
        _catenary(sc, paths)
    except NotApplicable:
        return False
    return True


def _profile(p: dict) -> tuple[cm.HeightProfile, str]:
    """The initial height the FMU builds from its parameters ``p`` (a file or harmonics)."""
    if p.get("z0_file"):
        return cm.read_profile(p["z0_file"]), f"z0_file '{p['z0_file']}'"
    amps = cm.parse_harmonics(p["z0_harmonics"])
    if not amps:
        raise NotApplicable("the height profile has no harmonics (z0_harmonics is empty): nothing to compare")
    prof = cm.harmonic_profile(float(p["span_length"]), amps, mean=float(p["z0_mean"]),
                               samples=cm.harmonic_samples(amps))
    return prof, f"z0_harmonics '{p['z0_harmonics']}'"


def _chain(values: dict) -> PantographParameters:
    """The chain of a lumped pantograph FMU from its parameters m[1].., c[1].., k[1].., k_h."""
    n = sum(1 for key in values if key.startswith("m["))
    return PantographParameters(m=tuple(values[f"m[{i + 1}]"] for i in range(n)),
                                c=tuple(values[f"c[{i + 1}]"] for i in range(n)),
                                k=tuple(values[f"k[{i + 1}]"] for i in range(n)), k_h=values["k_h"])


def _role(sc, cat: str, index: int, source: str):
    """The [[pantographs]] role of the pantograph feeding contact point ``index``, or None."""
    target = f"{cat}.F_contact_{index}"
    inst = source.split(".", 1)[0]
    for match in (lambda r: r.force in (source, target), lambda r: r.position == f"{cat}.x_{index}",
                  lambda r: r.force.split(".", 1)[0] == inst):
        found = [r for r in sc.pantographs if match(r)]
        if len(found) == 1:
            return found[0]
    return None


def _chain_of(sc, paths, inst: str, name: str, lumped: dict | None, index: int):
    """(the lumped chain of pantograph instance ``inst``, where it comes from): its role's
    ``lumped`` table, else the parameters of a pcosim lumped FMU."""
    model = _model_name(paths[inst])
    if lumped:
        return PantographParameters.from_dict(dict(lumped)), f"[pantographs.lumped] of '{name}'"
    if model in LUMPED_FMUS:
        return _chain(fmu_values(paths[inst], sc.instance(inst).parameters)), f"the parameters of its {model} FMU"
    raise NotApplicable(f"pantograph '{name}' (FMU {model}) on contact point {index}: its receptance is unknown; "
                        "give its chain in a [pantographs.lumped] table (m, c, k, k_h) of its [[pantographs]] role")


def _port(sc, paths, couplings, cat: str, index: int) -> Port:
    """Contact point ``index``: its pantograph and that pantograph's receptance."""
    target = f"{cat}.F_contact_{index}"
    feed = [k for k in couplings if k.target == target]
    if not feed:
        raise NotApplicable(f"{target} is not connected: the force on contact point {index} is unknown")
    k = feed[0]
    inst = k.source.split(".", 1)[0]
    role = _role(sc, cat, index, k.source)
    name = role.name if role is not None else inst
    try:
        params, origin = _chain_of(sc, paths, inst, name, getattr(role, "lumped", None), index)
    except InputError as exc:
        raise NotApplicable(f"pantograph '{name}': {exc}".splitlines()[0]) from None
    return Port(index, name, inst, k.source, k.factor, k.offset, params, origin)


def closed_form_model(sc, paths: dict, couplings=None) -> ClosedFormModel:
    """The closed-form model of a scenario on the FMUs at ``paths`` ({instance: file});
    ``couplings`` as :meth:`Scenario.couplings` (made from ``paths`` when not given).
    Raises :class:`NotApplicable` with the reason when the closed form is not known."""
    inst = _catenary(sc, paths)
    p = fmu_values(paths[inst.name], inst.parameters)
    couplings = sc.couplings(paths) if couplings is None else couplings
    try:
        string = cm.ASM2Parameters(**{k: float(p[k]) for k in ("T", "k", "mu", "alpha", "beta")})
        offsets = contact_offsets(int(p["n_pantographs"]), float(p["L"]), str(p.get("offsets", "")))
        profile, text = _profile(p)
        ports = tuple(_port(sc, paths, couplings, inst.name, i + 1) for i in range(len(offsets)))
    except InputError as exc:
        raise NotApplicable(f"instance '{inst.name}': {exc}".splitlines()[0]) from None
    return ClosedFormModel(inst.name, string, float(p["speed"]), offsets, float(p.get("x_start", 0.0)),
                           profile, text, ports)


# --- the record against it --------------------------------------------------------------

def _columns(x, span: float, n) -> list:
    cols = [np.ones_like(x)]
    for k in n:
        cols += [np.cos(2 * np.pi * k * x / span), np.sin(2 * np.pi * k * x / span)]
    return cols


def ring_fit(t, x, F, span: float, n, f_ring: float, refine: int = 3):
    """The span harmonics (as :func:`~.stats.harmonics_of_record`, Hann-weighted) fitted
    together with a ring near ``f_ring`` [Hz] whose complex amplitude a(t) changes linearly
    over the window (a slow decay; a small offset of its frequency). The frequency is then
    corrected ``refine`` times by the phase slope of a(t), by at most half the window's
    resolution each time. Returns (F_n, the ring's frequency [Hz], its amplitude at the
    window's start, middle and end [N])."""
    tm, half = 0.5 * (t[0] + t[-1]), 0.5 * (t[-1] - t[0])
    s = (t - tm) / half
    base = _columns(x, span, n)
    w = np.sqrt(np.hanning(x.size) + 1e-12)
    f = f_ring
    for i in range(refine + 1):
        c, si = np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)
        coef = np.linalg.lstsq(np.column_stack(base + [c, si, s * c, s * si]) * w[:, None], F * w, rcond=None)[0]
        a0, a1 = coef[-4] - 1j * coef[-3], coef[-2] - 1j * coef[-1]
        if i < refine and abs(a0) > 0:
            # a(t) = A exp(i 2 pi df t) ~ a0 + a1 (t - tm) / half with a1 / a0 ~ i 2 pi df half
            f += float(np.clip((a1 / a0).imag / (2 * np.pi * half), -0.25 / half, 0.25 / half))
    Fn = coef[1:-4:2] - 1j * coef[2:-4:2]
    return Fn, f, (abs(a0 - a1), abs(a0), abs(a0 + a1))


def _butterworth_band(cutoff: float, order: int) -> float:
    """The frequency [Hz] above which the Butterworth's gain is below ``_GAIN_FLOOR`` (at most
    1000 times the cut-off)."""
    f = cutoff * np.geomspace(1.0, 1000.0, 3001)
    below = np.flatnonzero(filter_gain(f, cutoff, "butterworth", order) < _GAIN_FLOOR)
    return float(f[below[0]]) if below.size else float(f[-1])


def _closed_form(m: ClosedFormModel, f_max: float):
    """The closed-form harmonics below ``f_max`` [Hz] (fewer when the profile resolves fewer)."""
    _, kn, _ = m.profile.harmonics()
    f_top = kn[-1] * m.speed / (2 * np.pi)
    Hp = [LumpedPantograph(p.params) for p in m.ports]
    return cm.steady_contact_forces(m.profile, m.speed, m.string, Hp, offsets=m.offsets,
                                    f_max_hz=min(f_max, f_top * (1 - 1e-9)))


def _rel(a: float | None, b: float | None) -> float | None:
    return float(a / b - 1.0) if a is not None and b is not None and b > 0 else None


def _in_window(t, x, ref, row: int, span: float, a: float, b: float, cutoff: float, order: int) -> dict | None:
    """The sigmas (:func:`~.stats.en50317_statistics`) of the closed form's force at the
    record's times ``t`` and trailing positions ``x`` over the window [a, b]: what the record
    would give were it the closed form exactly (the same window, the same filters); None when
    that record would be longer than ``MAX_FIT_SAMPLES``."""
    near = (t >= a - _FILTER_MARGIN_S) & (t <= b)
    if near.sum() > MAX_FIT_SAMPLES:
        return None
    F = ref.mean_force + (ref.F[row] * np.exp(2j * np.pi * np.outer(x[near], ref.n) / span)).real.sum(axis=1)
    return en50317_statistics(t[near], F, a, b, cutoff, "butterworth", order)


def compare_port(t, x, F, ref, row: int, span: float, cutoff: float, order: int, f_ring: float | None,
                 window_sigma: dict) -> dict:
    """One pantograph's record ``F`` (time ``t``, trailing position ``x``: uniformly sampled
    over the fit window) against row ``row`` of the closed form ``ref``: harmonics below the
    cut-off, sigma both ways, and the ring. ``window_sigma`` holds the sigmas over the
    evaluation window from :func:`~.stats.en50317_statistics` (``std_ideal``,
    ``std_butterworth``) of the record (``"record"``) and of the closed form's force at the
    record's positions (``"closed_form"``, None when not made)."""
    f = ref.omega / (2 * np.pi)
    Fr, mean = harmonics_of_record(x, F, span, ref.n)
    Fc = ref.F[row]
    low = f < cutoff
    scale = float(np.abs(Fc[low]).max()) or 1.0
    diff = np.abs(Fr - Fc) / scale
    rec, cf = window_sigma["record"], window_sigma["closed_form"] or {}
    sig = {"ideal": {"record_N": rec.get("std_ideal"),
                     "record_harmonics_N": float(harmonic_std(Fr, f, cutoff, "ideal")),
                     "closed_form_N": float(harmonic_std(Fc, f, cutoff, "ideal")),
                     "closed_form_in_window_N": cf.get("std_ideal")},
           "butterworth": {"order": order, "record_N": rec.get("std_butterworth"),
                           "record_harmonics_N": float(harmonic_std(Fr, f, cutoff, "butterworth", order)),
                           "closed_form_N": float(harmonic_std(Fc, f, cutoff, "butterworth", order)),
                           "closed_form_in_window_N": cf.get("std_butterworth")}}
    for s in sig.values():
        s["record_vs_closed_form"] = _rel(s["record_N"], s["closed_form_N"])
        s["record_harmonics_vs_closed_form"] = _rel(s["record_harmonics_N"], s["closed_form_N"])
        s["record_vs_closed_form_in_window"] = _rel(s["record_N"], s["closed_form_in_window_N"])
        s["window_effect"] = _rel(s["closed_form_in_window_N"], s["closed_form_N"])
    out = {"harmonics": {"n": ref.n[low].tolist(), "f_hz": f[low].tolist(),
                         "record_N": np.abs(Fr[low]).tolist(), "closed_form_N": np.abs(Fc[low]).tolist(),
                         "record_phase_deg": np.degrees(np.angle(Fr[low])).tolist(),
                         "closed_form_phase_deg": np.degrees(np.angle(Fc[low])).tolist(),
                         "difference": diff[low].tolist()},
           "largest_difference": float(diff[low].max()), "record_mean_N": float(mean), "sigma": sig}
    out["ring"] = _ring(t, x, F, span, ref.n, f, f_ring, Fr, low, scale)
    return out


def _ring(t, x, F, span, n, f, f_ring, Fr, low, scale) -> dict:
    """What is left of the start-up ring at ``f_ring`` and how much it moves the harmonics."""
    half = t >= 0.5 * (t[0] + t[-1])
    second = harmonics_of_record(x[half], F[half], span, n)[0]
    out = {"frequency_hz": f_ring,
           "harmonics_change_second_half": float(np.abs(second - Fr)[low].max() / scale)}
    if f_ring is None:
        out["note"] = "above the critical speed there is no moving-frame resonance"
        return out
    with_ring, f_fit, (a_start, a_mid, a_end) = ring_fit(t, x, F, span, n, f_ring)
    out.update({"fitted_frequency_hz": f_fit, "amplitude_N": float(a_mid), "amplitude_start_N": float(a_start),
                "amplitude_end_N": float(a_end), "sigma_N": float(a_mid / np.sqrt(2.0)),
                "harmonics_change_with_ring_fitted": float(np.abs(with_ring - Fr)[low].max() / scale),
                "nearest_harmonic_hz": float(np.abs(f - f_ring).min()),
                "resolution_hz": float(1.0 / (t[-1] - t[0]))})
    return out


def _window(t, ev, stop_time: float) -> tuple[float, float]:
    end = min(ev.end if ev.end is not None else stop_time, float(t[-1]) if t.size else 0.0)
    return max(ev.start, float(t[0]) if t.size else 0.0), end


def closed_form_block(m: ClosedFormModel, ev, stop_time: float, t, data: dict) -> dict:
    """The comparison of the record (``t``, ``data``: 'instance.variable' -> array) with the
    closed form ``m`` over the evaluation window ``ev``; raises :class:`NotApplicable` when
    the window is too short or the record not finite."""
    t = np.asarray(t, dtype=float)
    a, b = _window(t, ev, stop_time)
    if t.size and b <= a:
        raise NotApplicable(f"the record ends at {t[-1]:g} s, before the evaluation window starts ({ev.start:g} s)")
    span = m.profile.span_length
    spans = (b - a) * m.speed / span
    if spans < MIN_SPANS:
        raise NotApplicable(f"the evaluation window [{a:g}, {b:g}] s of the record holds {max(spans, 0):.3g} passes "
                            f"of the {span:g} m span: at least {MIN_SPANS} are needed")
    sel = (t >= a) & (t <= b)
    xkey = f"{m.catenary}.x_{len(m.offsets)}"
    x_all = np.asarray(data[xkey], dtype=float) if xkey in data else m.x_start + m.speed * t
    f_all = [p.factor * np.asarray(data[p.force], dtype=float) + p.offset for p in m.ports]
    x, forces = x_all[sel], [y[sel] for y in f_all]
    if not all(np.isfinite(y).all() for y in [x] + forces):
        raise NotApplicable(f"the record holds values that are not finite in the evaluation window [{a:g}, {b:g}] s")
    tu, xu, *Fu = uniform(t[sel], x, *forces)
    if tu.size > MAX_FIT_SAMPLES:
        tu, xu, Fu = tu[-MAX_FIT_SAMPLES:], xu[-MAX_FIT_SAMPLES:], [y[-MAX_FIT_SAMPLES:] for y in Fu]
    cutoff = ev.lowpass_hz
    order = ev.filter_order if ev.filter == "butterworth" else 4  # the record's std_butterworth uses the same
    nyquist = 0.5 / float(np.median(np.diff(tu)))
    ref = _closed_form(m, min(_butterworth_band(cutoff, order), 0.8 * nyquist))
    f_ring = resonance_frequency_hz(m.string, m.speed)
    pans = {}
    for row, port in enumerate(m.ports):
        sigmas = {"record": en50317_statistics(t, f_all[row], a, b, cutoff, "butterworth", order),
                  "closed_form": _in_window(t, x_all, ref, row, span, a, b, cutoff, order)}
        res = compare_port(tu, xu, Fu[row], ref, row, span, cutoff, order, f_ring, sigmas)
        pans[port.name] = {"port": port.index, "instance": port.instance, "offset_m": m.offsets[row],
                           "receptance": port.origin, "lumped": {k: v for k, v in port.params.to_dict().items()
                                                                 if k in ("m", "c", "k", "k_h")},
                           "record_force": _force_text(m, port), **res}
    return _summary_block(m, pans, [a, b], [float(tu[0]), float(tu[-1])], cutoff, order, float(ref.f_max_hz))


def _force_text(m: ClosedFormModel, port: Port) -> str:
    text = f"{m.catenary}.F_contact_{port.index}"
    if port.force == text:
        return text
    if (port.factor, port.offset) == (1.0, 0.0):
        return f"{text} = {port.force}"
    return f"{text} = {port.factor:g} x {port.force}" + (f" + {port.offset:g}" if port.offset else "")


def _summary_block(m, pans: dict, window, fit_window, cutoff, order, band) -> dict:
    worst = max(pans, key=lambda k: pans[k]["largest_difference"])
    h = pans[worst]["harmonics"]
    i = int(np.argmax(h["difference"]))
    s_worst = max(_like_with_like(pans))
    rings = [p["ring"] for p in pans.values()]
    return {"applies": True, "catenary": m.catenary, "string": {k: getattr(m.string, k) for k in
                                                                ("T", "k", "mu", "alpha", "beta")},
            "speed_m_s": m.speed, "offsets_m": list(m.offsets), "span_length_m": m.profile.span_length,
            "profile": m.profile_text, "window_s": window, "fit_window_s": fit_window, "cutoff_hz": cutoff,
            "butterworth_order": order, "butterworth_band_hz": band,
            "phase_reference": f"exp(i 2 pi n x / span), x the trailing contact point's position "
                               f"({m.catenary}.x_{len(m.offsets)})",
            "difference": "|F_n record - F_n closed form| / the largest |F_n closed form| of the pantograph",
            "pantographs": pans,
            "largest_harmonic_difference": {"value": h["difference"][i], "pantograph": worst, "n": h["n"][i]},
            "largest_sigma_difference": {"value": s_worst[0], "pantograph": s_worst[1], "sigma": s_worst[2],
                                         "compared": s_worst[3]},
            "ring": _ring_statement(rings)}


def _like_with_like(pans: dict) -> list:
    """(|difference|, pantograph, sigma, comparison) of the record's sigmas against the closed
    form's that share their window and filter: the record's harmonics against Eq. 45 (or its
    Butterworth sum), the record against the closed form's own record in the window (against
    Eq. 45 when that was not made)."""
    out = []
    for name, p in pans.items():
        for kind, s in p["sigma"].items():
            direct = "record_vs_closed_form_in_window" if s["record_vs_closed_form_in_window"] is not None \
                else "record_vs_closed_form"
            out += [(abs(s[key]), name, kind, key) for key in ("record_harmonics_vs_closed_form", direct)
                    if s[key] is not None]
    return out


def _ring_statement(rings: list) -> dict:
    """The ring of all pantographs in one line and its largest figures."""
    f = rings[0]["frequency_hz"]
    half = max(r["harmonics_change_second_half"] for r in rings)
    if f is None:
        return {"frequency_hz": None, "harmonics_change_second_half": half,
                "statement": "no moving-frame resonance above the critical speed; the harmonics change by "
                             f"{100 * half:.2g} % of the largest when only the second half of the window is used"}
    amp = max(r["amplitude_N"] for r in rings)
    fitted = max(r["harmonics_change_with_ring_fitted"] for r in rings)
    return {"frequency_hz": f, "largest_amplitude_N": amp, "harmonics_change_with_ring_fitted": fitted,
            "harmonics_change_second_half": half,
            "statement": f"the start-up ring at the moving-frame resonance ({f:.3g} Hz, not a span harmonic) is "
                         f"{amp:.3g} N in the window (fitted beside the harmonics, Hann-weighted); fitting it changes "
                         f"the harmonics by {100 * fitted:.2g} % of the largest, using only the window's second half "
                         f"by {100 * half:.2g} %"}


def closed_form_summary(sc, paths: dict, t, data: dict, couplings=None) -> dict:
    """The summary's ``closed_form`` block of a run (:func:`closed_form_block`), or
    {"applies": false, "reason": ...} when the closed form is unknown or cannot be compared."""
    try:
        m = closed_form_model(sc, paths, couplings)
        return closed_form_block(m, sc.evaluation, sc.run.stop_time, t, data)
    except NotApplicable as exc:
        return {"applies": False, "reason": str(exc)}
    except InputError as exc:
        return {"applies": False, "reason": str(exc).splitlines()[0]}


# --- the plot ---------------------------------------------------------------------------

def closed_form_figure(path: Path, block: dict) -> None:
    """Per pantograph: the amplitude of each harmonic (record and closed form, bars) and its
    phase (markers), sigma both ways in the title."""
    from ..plots import DPI, PNG_OPTIONS, pyplot
    plt = pyplot()
    pans = block["pantographs"]
    height = 3.2 * len(pans) + 0.5
    fig, axes = plt.subplots(len(pans), 2, figsize=(11, height), squeeze=False)
    # fixed margins (no layout engine: fast), in inches: the titles' two lines above each row
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.55 / height, top=1 - 0.8 / height,
                        hspace=1.1 / 3.2, wspace=0.16)
    for (name, p), (ax_a, ax_p) in zip(pans.items(), axes):
        h = p["harmonics"]
        n = np.asarray(h["n"], dtype=float)
        ax_a.bar(n - 0.2, h["record_N"], width=0.4, label="record")
        ax_a.bar(n + 0.2, h["closed_form_N"], width=0.4, label="closed form")
        ax_a.set_ylabel("|F_n| [N]")
        ax_a.set_title(f"{name}, sigma [N] (record, its harmonics, closed form, closed form in the window):\n"
                       + "; ".join(f"{'ideal' if kind == 'ideal' else 'Butterworth ' + str(s['order'])} "
                                   f"{_n(s['record_N'])}, {_n(s['record_harmonics_N'])}, {_n(s['closed_form_N'])}, "
                                   f"{_n(s['closed_form_in_window_N'])}" for kind, s in p["sigma"].items()),
                       fontsize=8)
        big = np.asarray(h["closed_form_N"]) > 0.02 * max(h["closed_form_N"])
        ax_p.plot(n[big], np.asarray(h["record_phase_deg"])[big], "o", label="record")
        ax_p.plot(n[big], np.asarray(h["closed_form_phase_deg"])[big], "x", ms=8, label="closed form")
        ax_p.set_ylim(-185, 185)
        ax_p.set_ylabel("phase [deg]")
        ax_p.set_title(f"largest difference {100 * p['largest_difference']:.2g} % of the largest harmonic; "
                       f"ring {_n(p['ring'].get('amplitude_N'))} N at {_n(p['ring']['frequency_hz'])} Hz", fontsize=8)
        for ax in (ax_a, ax_p):
            ax.set_xlabel("harmonic of the span n")
            ax.legend(fontsize=7)
    fig.suptitle(f"the record against the closed form (Eqs. 24-30, 45), window {block['window_s'][0]:g}-"
                 f"{block['window_s'][1]:g} s, below {block['cutoff_hz']:g} Hz", fontsize=9)
    fig.savefig(path, dpi=DPI, format="png", pil_kwargs=PNG_OPTIONS)
    plt.close(fig)


def _n(v) -> str:
    return "-" if v is None else f"{v:.4g}"
