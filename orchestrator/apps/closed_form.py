"""A co-simulation of the ``CatenaryASM2`` FMU against the closed form: the steady
harmonics and sigma of its contact forces (Eqs. 24-30, 45), pantograph by pantograph."""
from __future__ import annotations

import numpy as np

import catenary_model as cm
from pantograph_model import LumpedPantograph, PantographParameters

from ..stats import harmonics_of_record

__all__ = ["scenario_profile", "compare", "closed_form_sigma", "closed_form_columns"]


def scenario_profile(sc) -> cm.HeightProfile:
    """The initial height of a scenario's ``catenary`` instance given by ``z0_harmonics``
    (with the FMU's defaults for what the scenario leaves out)."""
    p = sc.instance("catenary").parameters
    amps = cm.parse_harmonics(p["z0_harmonics"])
    return cm.harmonic_profile(p.get("span_length", cm.analytic.profile.DEFAULT_SPAN_LENGTH), amps,
                               mean=p.get("z0_mean", 5.3), samples=max(520, 4 * max(amps) + 8))


def compare(result, pantograph=None, t_start=None):
    """Per pantograph: (n, cosim harmonics, closed-form harmonics, sigma cosim, sigma closed form)."""
    sc = result.scenario
    prof = scenario_profile(sc)
    cat = sc.instance("catenary").parameters
    v = cat["speed"]
    two = cat.get("n_pantographs", 1) == 2
    names = [r.name for r in sc.pantographs]
    Hp = LumpedPantograph(pantograph or PantographParameters())
    ref = cm.steady_contact_forces(prof, v, cm.SEED_ASM2, Hp, separation=cat["L"] if two else None)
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


_PANTOGRAPH_FMUS = {"Pantograph3Mass": 3, "Pantograph2Mass": 2}


def closed_form_sigma(sc) -> dict:
    """{pantograph: sigma [N]} of the closed form (Eq. 45) for a scenario of the
    ``CatenaryASM2`` FMU with ``z0_harmonics`` and pcosim's lumped pantographs, with the
    scenario's string, speed and pantograph parameters; {} for any other scenario."""
    try:
        cat = sc.instance("catenary")
    except Exception:
        return {}
    p = cat.parameters
    if cat.fmu != "CatenaryASM2" or p.get("z0_file") or "speed" not in p:
        return {}
    names = [i.name for i in sc.instances if i.name != "catenary"]
    pans = [sc.instance(n) for n in names]
    if not pans or any(i.fmu not in _PANTOGRAPH_FMUS for i in pans) or len({i.fmu for i in pans}) > 1:
        return {}
    n = _PANTOGRAPH_FMUS[pans[0].fmu]
    defaults = _default_pantograph(pans[0].fmu).to_dict()
    q = pans[0].parameters
    if any(q != i.parameters for i in pans[1:]):
        return {}
    params = PantographParameters(m=tuple(q.get(f"m[{i + 1}]", defaults["m"][i]) for i in range(n)),
                                  c=tuple(q.get(f"c[{i + 1}]", defaults["c"][i]) for i in range(n)),
                                  k=tuple(q.get(f"k[{i + 1}]", defaults["k"][i]) for i in range(n)),
                                  k_h=q.get("k_h", defaults["k_h"]))
    string = cm.ASM2Parameters(**{k: float(p.get(k, getattr(cm.SEED_ASM2, k))) for k in ("T", "k", "mu", "alpha",
                                                                                        "beta")})
    two = p.get("n_pantographs", 1) == 2
    ref = cm.steady_contact_forces(scenario_profile(sc), float(p["speed"]), string, LumpedPantograph(params),
                                   separation=float(p["L"]) if two else None)
    return {role.name: float(ref.sigma[row]) for row, role in enumerate(sc.pantographs[: ref.sigma.size])}


def _default_pantograph(fmu_name: str) -> PantographParameters:
    from pantograph_model import EN50318_PANTOGRAPH, SEED_PANTOGRAPH
    return SEED_PANTOGRAPH if fmu_name == "Pantograph3Mass" else EN50318_PANTOGRAPH


def closed_form_columns(sc) -> dict:
    """A study's extra columns for a case: each pantograph's closed-form sigma, as
    '<pantograph>.std_closed_form_N' ({} where the closed form does not apply)."""
    return {f"{name}.std_closed_form_N": sigma for name, sigma in closed_form_sigma(sc).items()}
