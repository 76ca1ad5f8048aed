"""The adaptive communication step (algorithm 'adaptive'), through the real FMUs."""
import numpy as np
import pytest


from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

SINGLE = SCENARIO_DIR / "asm2_single.toml"


@pytest.fixture(scope="module")
def runs(fmu_dir):
    """asm2_single for 3 s: adaptive at a tolerance of 1e-4 from a 4 ms first step, and
    iterative at a fixed 1 ms."""
    sc = load_scenario(SINGLE).with_run(stop_time=3.0, error_estimate=False).with_evaluation(start=1.5)
    adaptive = run_scenario(sc.with_run(algorithm="adaptive", error_tolerance=1e-4), build_dir=fmu_dir,
                            progress=False, write_plots=False)
    fixed = run_scenario(sc.with_run(step=0.001), build_dir=fmu_dir, progress=False, write_plots=False)
    return adaptive, fixed


def test_steps_are_rolled_back_and_retried_and_the_run_ends_on_time(runs):
    """The start-up from rest asks for short steps, then they grow until one is too long:
    it is rejected, the FMUs' states restored and the step retried shorter; every accepted
    step's defect is within the tolerance, and the last ends at the stop time."""
    adaptive, _ = runs
    assert adaptive.outcome.status == "completed", adaptive.outcome.message
    a = adaptive.summary["adaptive"]
    assert a["rejected_steps"] >= 1
    assert a["fmu_steps"] == a["accepted_steps"] + a["rejected_steps"] == adaptive.summary["steps"] + a["rejected_steps"]
    assert a["largest_defect"] <= 1e-4
    assert a["smallest_step_s"] < a["largest_step_s"]
    t = adaptive.time
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(3.0, abs=1e-12)
    assert np.unique(np.round(np.diff(t), 9)).size > 10  # the step did change
    assert "adaptive:" in adaptive.summary["settings"]["coupling"]


def test_the_adaptive_result_agrees_with_a_fine_fixed_step(runs):
    """sigma of the low-passed force (the record resampled onto a uniform grid) within 0.5 %
    of iterative coupling at 1 ms (0.1 % measured)."""
    adaptive, fixed = runs
    s_a = adaptive.summary["pantographs"]["pantograph"]["std"]
    s_f = fixed.summary["pantographs"]["pantograph"]["std"]
    assert s_a == pytest.approx(s_f, rel=5e-3)


def test_an_fmu_that_cannot_change_its_step_refuses_it_clearly(fmu_dir):
    """CatenaryASM2 with two pantographs (delay lines of equal steps): the first changed step
    fails with the reason, what was computed kept."""
    sc = load_scenario(SCENARIO_DIR / "asm2_double.toml").with_run(
        stop_time=1.0, algorithm="adaptive", error_estimate=False).with_evaluation(start=0.5)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    assert res.outcome.status == "failed"
    assert "instance 'catenary'" in res.outcome.message and "cannot change" in res.outcome.message
    assert res.time.size >= 2  # the steps before it are kept


def test_bad_settings_are_refused_in_one_line():
    sc = load_scenario(SINGLE)
    with pytest.raises(ValueError, match=r"\[run\] error_tolerance must be in \(0, 1\) \(got 0\)"):
        sc.with_run(error_tolerance=0)
    with pytest.raises(ValueError, match=r"\[run\] max_step must be in \[step, stop_time\] s \(got 0.001\)"):
        sc.with_run(max_step=0.001)
