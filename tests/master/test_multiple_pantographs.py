"""N pantographs in co-simulation: the CatenaryASM2 FMU with three and four Pantograph3Mass
FMUs (our master, fmpy) against the closed form with the N x N receptances
(``catenary_model.steady_contact_forces(..., offsets=...)``).

The pantographs are 37 m apart, close enough for each to feel every other's waves strongly
(the interference is 10-80 % of a single pantograph's sigma). 300 km/h, 4 ms, iterative
coupling, 40 s, evaluated from 20 s (the start-up transient has decayed; the Hann-weighted
fit of the span harmonics keeps the moving-frame resonance's remaining ring out). The
agreement asked for is 1 % on every harmonic (relative to the pantograph's largest) and on
sigma; the realisation's fitted receptances (1e-3) and the coupling's error at 4 ms
(third order, ~0.4 %) bound it.
"""
from dataclasses import replace

import numpy as np
import pytest

import catenary_model as cm

from orchestrator.run import run_scenario
from orchestrator.scenario import Connection, Instance, PantographRole, load_scenario
from orchestrator.stats import harmonics_of_record
from pantograph_model import LumpedPantograph, PantographParameters
from orchestrator.shipped import SCENARIO_DIR

ASM2_DOUBLE = SCENARIO_DIR / "asm2_double.toml"


def n_pantograph_scenario(n: int, L: float = 37.0, stop: float = 40.0, offsets: str = "", z0_harmonics=None):
    """The shipped asm2_double with n Pantograph3Mass FMUs L apart (or at ``offsets``)."""
    sc = load_scenario(ASM2_DOUBLE)
    cat = sc.instance("catenary")
    pars = {**cat.parameters, "n_pantographs": n, "L": L, "offsets": offsets}
    if z0_harmonics is not None:
        pars["z0_harmonics"] = z0_harmonics
    insts = [replace(cat, parameters=pars)]
    conns, roles = [], []
    for i in range(1, n + 1):
        insts.append(Instance(f"p{i}", "Pantograph3Mass", {"F_static": pars["F_mean"]}))
        conns += [Connection(f"p{i}.F_contact", f"catenary.F_contact_{i}"),
                  Connection(f"catenary.z_wire_{i}", f"p{i}.z_wire")]
        roles.append(PantographRole(f"p{i}", f"p{i}.F_contact", f"catenary.x_{i}", f"catenary.z_wire_{i}"))
    sc = replace(sc, instances=tuple(insts), connections=tuple(conns), pantographs=tuple(roles))
    return sc.with_run(stop_time=stop, error_estimate=False)


def closed_form_agreement(sc, res):
    """Per pantograph: (largest harmonic difference / its largest harmonic, sigma from the
    record's harmonics / the closed form's - 1)."""
    p = sc.instance("catenary").parameters
    prof = cm.harmonic_profile(p["span_length"], cm.parse_harmonics(p["z0_harmonics"]), mean=p["z0_mean"],
                               samples=520)
    d = cm.contact_offsets(p["n_pantographs"], p["L"], p["offsets"])
    ref = cm.steady_contact_forces(prof, p["speed"], cm.SEED_ASM2, LumpedPantograph(PantographParameters()),
                                   offsets=d)
    sel = res.time >= sc.evaluation.start
    x = res.data[sc.pantographs[-1].position][sel]  # the closed form's phases: the trailing point's x
    out = []
    for i, role in enumerate(sc.pantographs):
        got, _ = harmonics_of_record(x, res.data[role.force][sel], prof.span_length, ref.n)
        sig = np.sqrt(0.5 * np.sum(np.abs(got) ** 2))
        out.append((float(np.abs(got - ref.F[i]).max() / np.abs(ref.F[i]).max()), float(sig / ref.sigma[i] - 1)))
    return out, ref


@pytest.mark.parametrize("n", [4, pytest.param(3, marks=pytest.mark.slow)])
def test_n_pantographs_on_asm2_are_the_closed_form(fmu_dir, n):
    """25 s, evaluated from 20 s (the scenario's start): the steady state is periodic, and
    the 5 s window gives the agreement of a 20 s one to the printed digits. Measured: four
    pantographs, harmonics within 0.15-0.24 %, sigma within 0.07 %; three, harmonics within
    0.22-0.25 %, sigma within 0.07 %."""
    sc = n_pantograph_scenario(n, stop=25.0)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    agreement, ref = closed_form_agreement(sc, res)
    print(f"\n{n} pantographs 37 m apart: " + "; ".join(
        f"p{i + 1}: harmonics {100 * h:.3f} %, sigma {100 * s:+.3f} % (closed form {ref.sigma[i]:.2f} N)"
        for i, (h, s) in enumerate(agreement)))
    for h, s in agreement:
        assert h < 0.01 and abs(s) < 0.01
    # they interfere: the closed form's sigma differs between them by far more than the tolerance
    assert np.ptp(ref.sigma) > 0.1 * ref.sigma.mean()
    # the x outputs are the offsets: point i at the trailing point's x + d_i
    for i, role in enumerate(sc.pantographs):
        assert np.allclose(res.data[role.position] - res.data[sc.pantographs[-1].position], 37.0 * (n - 1 - i))


@pytest.mark.slow
def test_unequal_offsets_follow_the_parameter(fmu_dir):
    """offsets = '90, 20, 0': the x outputs sit there and the run agrees with the closed form
    for that arrangement. The trailing two interfere so strongly there (sigma ~ 110 N for
    the shipped profile) that they would lose contact, which the linear closed form does not
    know: the profile is the shipped one at a third of its amplitude. 30 s from 15 s."""
    sc = n_pantograph_scenario(3, stop=30.0, offsets="90, 20, 0",
                               z0_harmonics="1:0.13:20,2:0.2:-40,3:0.1:75,7:1.0:0,8:0.83:110,14:0.17:-60,15:0.13:30")
    sc = replace(sc, evaluation=replace(sc.evaluation, start=15.0))
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    assert all(res.data[r.force][res.time >= 15.0].min() > 0 for r in sc.pantographs)  # in contact: linear
    x3 = res.data["catenary.x_3"]
    assert np.allclose(res.data["catenary.x_1"] - x3, 90.0) and np.allclose(res.data["catenary.x_2"] - x3, 20.0)
    agreement, _ = closed_form_agreement(sc, res)
    print("\noffsets 90, 20, 0: " + "; ".join(f"harmonics {100 * h:.3f} %, sigma {100 * s:+.3f} %" for h, s in agreement))
    for h, s in agreement:
        assert h < 0.01 and abs(s) < 0.01


@pytest.mark.slow
def test_the_shipped_four_pantograph_scenario_is_the_closed_form(fmu_dir):
    """The shipped asm2_multiple as it is (four pantographs 200 m apart, 250 km/h: the
    receptances 600 m apart are a long, little-damped delay line) and its summary's
    closed_form block: every harmonic and sigma within 1 %. Measured: harmonics <= 0.26 %,
    sigma (the record's harmonics) <= 0.06 %, the ring 0.004 N."""
    res = run_scenario(SCENARIO_DIR / "asm2_multiple.toml", build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    cf = res.summary["closed_form"]
    assert cf["applies"] and cf["offsets_m"] == [600.0, 400.0, 200.0, 0.0]
    assert cf["largest_harmonic_difference"]["value"] < 0.01
    assert abs(cf["largest_sigma_difference"]["value"]) < 0.01
    assert set(cf["pantographs"]) == {"p1", "p2", "p3", "p4"}
