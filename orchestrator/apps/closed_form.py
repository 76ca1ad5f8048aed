"""A co-simulation of the ``CatenaryASM2`` FMU against the closed form: the steady
harmonics and sigma of its contact forces (Eqs. 24-30, 45), pantograph by pantograph."""
from __future__ import annotations

import numpy as np

import catenary_model as cm
from catenary_model.contacts import contact_offsets
from pantograph_model import LumpedPantograph, PantographParameters
from pcosim_base import InputError

from ..build import resolve_fmus
from ..evaluation.closed_form import NotApplicable, closed_form_model
from ..stats import harmonics_of_record

__all__ = ["scenario_profile", "compare", "closed_form_sigma", "closed_form_columns"]


def scenario_profile(sc) -> cm.HeightProfile:
    """The initial height of a scenario's ``catenary`` instance given by ``z0_harmonics``
    (with the FMU's defaults for what the scenario leaves out)."""
    p = sc.instance("catenary").parameters
    amps = cm.parse_harmonics(p["z0_harmonics"])
    return cm.harmonic_profile(p.get("span_length", cm.analytic.profile.DEFAULT_SPAN_LENGTH), amps,
                               mean=p.get("z0_mean", 5.3), samples=cm.harmonic_samples(amps))


def compare(result, pantograph=None, t_start=None):
    """Per pantograph (the scenario's roles in the order of its contact points, all with the
    receptance of ``pantograph``, default the seed 3-mass one; the seed string): (n, cosim
    harmonics, closed-form harmonics, sigma cosim, sigma closed form, the record's mean)."""
    sc = result.scenario
    prof = scenario_profile(sc)
    cat = sc.instance("catenary").parameters
    v = cat["speed"]
    offsets = contact_offsets(cat.get("n_pantographs", 1), float(cat.get("L", 200.0)), str(cat.get("offsets", "")))
    names = [r.name for r in sc.pantographs]
    Hp = LumpedPantograph(pantograph or PantographParameters())
    ref = cm.steady_contact_forces(prof, v, cm.SEED_ASM2, Hp, offsets=offsets)
    t0 = sc.evaluation.start if t_start is None else t_start
    sel = result.time >= t0
    out = {}
    # the closed form's phases refer to the trailing (or only) pantograph's position x = v t
    x = result.data[sc.pantographs[-1].position][sel]
    for row, role in enumerate(sc.pantographs):
        F = result.data[role.force][sel]
        got, mean = harmonics_of_record(x, F, prof.span_length, ref.n)
        sig = float(np.sqrt(0.5 * np.sum(np.abs(got) ** 2)))
        out[role.name] = (ref.n, got, ref.F[row], sig, float(ref.sigma[row]), mean)
    return out, names


def closed_form_sigma(sc, build_dir=None) -> dict:
    """{pantograph: sigma [N]} of the closed form (Eq. 45, the harmonics below the evaluation's
    cut-off) for a scenario of the ``CatenaryASM2`` FMU whose pantographs' receptances are
    known (:func:`orchestrator.evaluation.closed_form.closed_form_model`: pcosim's lumped pantographs or
    roles with ``[pantographs.lumped]``), with the scenario's string, speed, contact points
    and height profile; {} for any other scenario. The FMUs named are found in (or built
    into) ``build_dir``."""
    try:
        m = closed_form_model(sc, resolve_fmus(sc, build_dir))
        ref = cm.steady_contact_forces(m.profile, m.speed, m.string, [LumpedPantograph(p.params) for p in m.ports],
                                       offsets=m.offsets, f_max_hz=sc.evaluation.lowpass_hz)
    except (NotApplicable, InputError):
        return {}
    return {port.name: float(sigma) for port, sigma in zip(m.ports, ref.sigma)}


def closed_form_columns(sc) -> dict:
    """A study's extra columns for a case: each pantograph's closed-form sigma, as
    '<pantograph>.std_closed_form_N' ({} where the closed form does not apply)."""
    return {f"{name}.std_closed_form_N": sigma for name, sigma in closed_form_sigma(sc).items()}
