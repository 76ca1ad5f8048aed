"""The summary's a-posteriori error estimate (orchestrator.accuracy): checked as
benchmarks/coupling_convergence.py checks it, on a shorter run, against the error measured
against a fine run; and how it reports what it could not do."""
import importlib.util

import pytest


from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from tests.helpers import REPO_ROOT
from orchestrator.shipped import SCENARIO_DIR

SPAN = 65.0  # m: the span of the shipped ASM2 scenarios' initial height


def _benchmark():
    spec = importlib.util.spec_from_file_location("coupling_convergence",
                                                  REPO_ROOT / "benchmarks" / "coupling_convergence.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def short(fmu_dir):
    """asm2_single for 8 s, evaluated from 4 s, and its fine reference (iterative, 0.25 ms:
    an error of ~1e-6, under 2 % of the smallest error checked here), run with the native
    FMUs (the same models, within 1e-9 of the Python ones step by step: tests/native), in a
    tenth of the time."""
    from orchestrator.native import native_scenario
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_run(stop_time=8.0)
    sc = sc.with_evaluation(start=4.0, span_length=SPAN)
    fine = run_scenario(native_scenario(sc.with_run(step=0.00025, algorithm="iterative", error_estimate=False)),
                        progress=False, write_plots=False)
    return sc, fine


@pytest.mark.parametrize("algorithm, step", [("gauss-seidel", 0.001), ("iterative", 0.002)])
def test_the_estimate_is_within_a_factor_3_of_the_error(fmu_dir, short, algorithm, step):
    """The benchmark's check on a shorter run: the estimated errors of the largest harmonics
    and of sigma within a factor of 3 of those measured (the benchmark's table: 0.96-1.25
    for both from 2 ms down for Gauss-Seidel and from 4 ms down for iterative coupling)."""
    sc, fine = short
    res = run_scenario(sc.with_run(step=step, algorithm=algorithm), build_dir=fmu_dir, progress=False,
                       write_plots=False)
    info = res.summary["error_estimate"]
    assert info["steps_s"] == pytest.approx([step, 2 * step, 4 * step]) and info["missing"] is None
    est = res.summary["pantographs"]["pantograph"]["error_estimate"]
    assert est["order_observed"] and abs(est["order"] - (1 if algorithm == "gauss-seidel" else 3)) < 0.5
    check = _benchmark().estimate_check(res, fine, SPAN)
    assert check["within_3x"], check


def test_off_or_impossible_it_says_so(fmu_dir):
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_evaluation(start=1.0, span_length=SPAN)
    res = run_scenario(sc.with_run(stop_time=2.0, error_estimate=False), build_dir=fmu_dir, progress=False,
                       write_plots=False)
    assert "error_estimate" not in res.summary
    assert "error_estimate" not in res.summary["pantographs"]["pantograph"]
    # 2.008 s is 251 steps of 8 ms but not a whole number of 16 ms: the nominal order stands in
    res = run_scenario(sc.with_run(stop_time=2.008), build_dir=fmu_dir, progress=False, write_plots=False)
    info = res.summary["error_estimate"]
    assert info["missing"] == "stop_time is not a whole number of steps of 0.016 s"
    assert info["steps_s"] == [0.004, 0.008]
    est = res.summary["pantographs"]["pantograph"]["error_estimate"]
    assert not est["order_observed"] and est["order"] == 3.0
    # not a whole number of 8 ms: no estimate, and why
    res = run_scenario(sc.with_run(stop_time=2.004), build_dir=fmu_dir, progress=False, write_plots=False)
    assert res.summary["error_estimate"]["method"] == "none: stop_time is not a whole number of steps of 0.008 s"
    assert "error_estimate" not in res.summary["pantographs"]["pantograph"]


def test_a_bad_setting_is_refused_in_one_line():
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml")
    with pytest.raises(ValueError, match=r"\[run\] error_estimate must be true or false \(got 'yes'\)"):
        sc.with_run(error_estimate="yes")
