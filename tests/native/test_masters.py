"""The shipped ASM2 scenarios with the native FMUs swapped in, in four masters: ours,
libcosim, Ecos and fmpy's SSP runner, each from the SSP archive `pcosim export --native`
writes (ours from the scenario). In each master the native run is compared step by step with
the run of the same archive made with the pythonfmu FMUs: the contact forces agree to 1e-9
of the largest (the FMUs agree to round-off, about 1e-14, and the masters are
deterministic). libcosim's run is also compared with our master's, as for the Python FMUs.
Our master runs the shipped scenarios as they are, and once with loss of contact.

Ecos and fmpy's runner set no String parameter from an archive (and Ecos, with four
pantographs, no parameter at all: they are set here through its API): the scenarios here use
the FMU's default height profile so that the pythonfmu FMUs, which rely on those settings,
run the same line; the native FMUs carry every value fixed at export as a start value and
would run the scenario's profile without them."""
import importlib
from types import SimpleNamespace

import numpy as np
import pytest

from orchestrator.build import resolve_fmus
from orchestrator.native import native_scenario
from orchestrator.run import run_scenario
from orchestrator.ssp import export_ssp

from tests.helpers import ecos_run

from .conftest import SCENARIOS

STEP, N = 1e-3, 3000
TOL = 1e-9
DEFAULT_PROFILE = "7:3.0,8:2.5"


def _scenario(name, algorithm="jacobi"):
    from orchestrator.scenario import load_scenario
    sc = load_scenario(SCENARIOS / f"{name}.toml").with_run(algorithm=algorithm, step=STEP, stop_time=N * STEP,
                                                            error_estimate=False)
    return sc.with_parameters({"catenary.z0_harmonics": DEFAULT_PROFILE})


def _archives(tmp_path, fmu_dir, native_dir, sc):
    nat = native_scenario(sc, native_dir / "masters")
    return (export_ssp(sc, tmp_path / "python.ssp", paths=resolve_fmus(sc, fmu_dir)),
            export_ssp(nat, tmp_path / "native.ssp", paths=resolve_fmus(nat)), nat)


def _agree(a, b, what, vary=10.0):
    a, b = np.asarray(a), np.asarray(b)
    err = np.max(np.abs(a - b))
    assert err <= TOL * np.max(np.abs(a)), f"{what}: {err:.3g} N apart"
    assert np.ptp(a) > vary, what  # it really varies (the parameters reached the FMUs)
    return err


SLOW = pytest.mark.slow
NAMES = ["asm2_single", pytest.param("asm2_double", marks=SLOW), pytest.param("asm2_multiple", marks=SLOW)]


def _ours_both_ways(sc, fmu_dir, native_dir):
    nat = native_scenario(sc, native_dir / "masters")
    py = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    na = run_scenario(nat, progress=False, write_plots=False)
    assert py.outcome.status == na.outcome.status == "completed"
    for role in sc.pantographs:
        _agree(py.data[role.force], na.data[role.force], f"{role.name}")
        _agree(py.data[role.height], na.data[role.height], f"{role.name} wire height", vary=1e-3)
    return py, na


@pytest.mark.parametrize("name,stop", [("asm2_single", 6.0), pytest.param("asm2_single", None, marks=SLOW),
                                       pytest.param("asm2_double", None, marks=SLOW),
                                       pytest.param("asm2_multiple", None, marks=SLOW)])
def test_our_master_runs_the_shipped_scenarios_with_the_native_fmus_as_with_the_python_ones(
        fmu_dir, native_dir, name, stop):
    """As shipped (profile, iterative coupling, step), over the whole run in the slow set."""
    from orchestrator.scenario import load_scenario
    sc = load_scenario(SCENARIOS / f"{name}.toml").with_run(error_estimate=False)
    _ours_both_ways(sc.with_run(stop_time=stop) if stop else sc, fmu_dir, native_dir)


def test_our_master_agrees_through_loss_of_contact(fmu_dir, native_dir):
    """asm2_single at 90 N: the contact is lost on some steps, and the runs still agree."""
    from orchestrator.scenario import load_scenario
    sc = load_scenario(SCENARIOS / "asm2_single.toml").with_run(stop_time=6.0, error_estimate=False)
    py, _ = _ours_both_ways(sc.with_parameters({"pantograph.F_static": 90.0, "catenary.F_mean": 90.0}),
                            fmu_dir, native_dir)
    force = py.data[sc.pantographs[0].force]
    assert 0.0 < np.mean(force == 0.0) < 0.5


@pytest.mark.parametrize("name", NAMES)
def test_libcosim_runs_the_native_archive_as_the_python_one_and_as_our_master(tmp_path, fmu_dir, native_dir, name):
    pytest.importorskip("libcosimpy", reason="libcosimpy (Open Simulation Platform) is not installed")
    from tests.fmus.test_ssp_masters import _libcosim
    sc = _scenario(name)
    py_ssp, nat_ssp, _ = _archives(tmp_path, fmu_dir, native_dir, sc)
    refs = [r.force for r in sc.pantographs]
    py, nat = _libcosim(py_ssp, refs), _libcosim(nat_ssp, refs)
    ours = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    for ref in refs:
        _agree(py[ref], nat[ref], f"libcosim {name} {ref}")
        _agree(ours.data[ref][1:], nat[ref], f"ours and libcosim {name} {ref}")


@pytest.mark.parametrize("name", NAMES)
def test_ecos_runs_the_native_archive_as_the_python_one(tmp_path, fmu_dir, native_dir, name):
    try:
        importlib.import_module("ecospy")
    except (ImportError, OSError) as exc:  # OSError: libtbb.so.12 missing
        pytest.skip(f"Ecos (ecospy) cannot be loaded here: {exc}")
    sc = _scenario(name)
    py_ssp, nat_ssp, _ = _archives(tmp_path, fmu_dir, native_dir, sc)
    refs = [r.force for r in sc.pantographs]
    py, nat = ecos_run(py_ssp, sc, refs, STEP, N), ecos_run(nat_ssp, sc, refs, STEP, N)
    for ref in refs:
        _agree(py[ref], nat[ref], f"Ecos {name} {ref}")


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_simulate_ssp_runs_the_native_archive_as_the_python_one(tmp_path, fmu_dir, native_dir, name):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd, read_ssv
    sc = _scenario(name)
    py_ssp, nat_ssp, _ = _archives(tmp_path, fmu_dir, native_dir, sc)
    refs = [r.force for r in sc.pantographs]
    runs = []
    for ssp in (py_ssp, nat_ssp):
        params = []  # fmpy applies no parameter binding of an archive by itself: handed over here
        for comp in read_ssd(str(ssp)).system.elements:
            for binding in comp.parameterBindings:
                for p in read_ssv(str(ssp), binding.source).parameters:
                    if p.type != "String":  # fmpy cannot set String parameters
                        params.append(SimpleNamespace(name=f"{comp.name}.{p.name}", value=float(p.value)))
        r = simulate_ssp(str(ssp), stop_time=N * STEP, step_size=STEP, parameter_set=SimpleNamespace(parameters=params))
        runs.append(r)
    for ref in refs:
        _agree(runs[0][ref], runs[1][ref], f"fmpy simulate_ssp {name} {ref}")
