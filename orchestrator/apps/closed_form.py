"""A co-simulation of the ``CatenaryASM2`` FMU against the closed form: the steady
harmonics and sigma of its contact forces (Eqs. 24-30, 45), pantograph by pantograph."""
from __future__ import annotations

import numpy as np

import catenary_model as cm
from pantograph_model import LumpedPantograph, PantographParameters

from ..stats import harmonics_of_record

__all__ = ["scenario_profile", "compare"]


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
