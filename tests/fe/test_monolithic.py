"""The monolithic FE catenary + pantograph solver, and the co-simulation checked against it."""
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

from catenary_model.fe.design import load_design
from catenary_model.fe.assembly import assemble
from catenary_model.fe.monolithic import FEMonolithic

from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from pantograph_model.parameters import PantographParameters
from tests.helpers import REPO_ROOT
from orchestrator.shipped import SCENARIO_DIR

V = 300 / 3.6
F_M = 0.00097 * 300**2 + 70  # Eq. 41 at 300 km/h [N]
SPANS = 8


def _run_monolithic(model, v, x0, n_steps, offsets=(0.0,), h=1e-3):
    S = FEMonolithic(model, PantographParameters(F_static=F_M), h=h, v=v, x0=x0, offsets=offsets)
    out = np.array([S.step(h) for _ in range(n_steps)])
    return S, out


@lru_cache(maxsize=1)
def _monolithic_force(design: str, x0: float, n_steps: int) -> np.ndarray:
    """The monolithic solver's contact force over the run every acceleration is compared
    with (computed once for the three)."""
    _, out = _run_monolithic(assemble(load_design(design)), V, x0, n_steps)
    return out[:, 0]


def test_static_start_stays_static():
    """v = 0: the line and the pantograph start in equilibrium under F_s; nothing moves."""
    m = assemble(replace(load_design("seed"), spans=3))
    S, out = _run_monolithic(m, 0.0, 97.5, 100)
    assert np.allclose(out[:, 0], F_M, rtol=1e-10)
    assert np.max(np.abs(S.cat.vel)) < 1e-9 and np.max(np.abs(S._yv)) < 1e-9


def test_contact_is_lost_and_no_dropper_pushes():
    """A pantograph with a small uplift at high speed on a short line leaves the wire at
    times; the contact force is then exactly 0 and never negative, and no dropper is ever in
    compression."""
    m = assemble(replace(load_design("seed"), spans=4))
    S = FEMonolithic(m, PantographParameters(F_static=40.0), v=400 / 3.6, x0=65.0)
    F, T_min = [], np.inf
    for _ in range(1000):
        F.append(S.step(1e-3)[0])
        T_min = min(T_min, S.cat.dropper_tension().min())
    F = np.array(F)
    assert F.min() == 0.0 and np.count_nonzero(F == 0.0) > 5
    assert T_min >= 0.0


@pytest.fixture(scope="module")
def design8(tmp_path_factory):
    p = tmp_path_factory.mktemp("designs") / "seed8.toml"
    p.write_text((REPO_ROOT / "catenary_model" / "fe" / "designs" / "seed.toml").read_text()
                 .replace("spans = 30", f"spans = {SPANS}"))
    return p


@pytest.mark.parametrize("acceleration", ["jacobian", "iqn-ils", "aitken"])
def test_cosimulation_agrees_with_the_monolithic_solver(fmu_dir, design8, acceleration):
    """Iterative co-simulation (CatenaryFE + Pantograph3Mass FMUs, the default
    1 ms step) with each update of the torn inputs against the monolithic solver, seed line of
    8 spans at 300 km/h, F_m of Eq. 41: sigma over spans 3-6 within 1e-4 relative (the two
    differ only in the pantograph's integrator, exact against HHT: 1e-5 measured), the
    histories within 1 % of sigma; with the interface Jacobian, 2 sweeps a step."""
    x0, end = 65.0, SPANS * 65.0 - 130.0
    n = int(round((end - x0) / V / 1e-3))
    sc = load_scenario(SCENARIO_DIR / "fe_single.toml")
    sc = sc.with_parameters({"catenary.design": str(design8), "catenary.x_start": x0,
                             "catenary.F_mean": F_M, "pantograph.F_static": F_M})
    sc = sc.with_run(stop_time=n * 1e-3, acceleration=acceleration, error_estimate=False)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    assert res.outcome.status == "completed", res.outcome.message
    assert res.summary["settings"]["acceleration"] == acceleration
    sweeps = res.summary["iterations_per_step"]
    assert sweeps["unconverged_steps"] == 0
    if acceleration == "jacobian":
        assert sweeps["mean"] == 2.0
    F_co = res.data["pantograph.F_contact"][1:]
    x = res.data["catenary.x_1"][1:]
    F_mono = _monolithic_force(str(design8), x0, n)
    w = (x > 130.0) & (x < end)
    s_co, s_mono = F_co[w].std(), F_mono[w].std()
    assert s_mono > 10.0  # a real dynamic response, not a flat line
    assert s_co == pytest.approx(s_mono, rel=1e-4)
    assert np.abs(F_co - F_mono).max() < 0.01 * s_mono
