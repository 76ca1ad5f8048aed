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


def test_two_pantographs_on_the_asm2_catenary_take_steps_of_any_size(fmu_dir):
    """CatenaryASM2 with two pantographs: once the step changes, its delay lines keep each
    sample's time and each delayed response integrates the hold's pieces exactly; adaptive
    runs to the end with rejected steps (states restored across step changes), each
    pantograph's sigma within 1 % of iterative coupling at a fixed 0.25 ms (measured: +0.5 %
    leading, +0.1 % trailing; the fixed-step runs themselves move the leading sigma by 2 %
    from 1 ms to 0.25 ms in this 1 s window)."""
    sc = load_scenario(SCENARIO_DIR / "asm2_double.toml").with_run(stop_time=2.0, error_estimate=False) \
        .with_evaluation(start=1.0)
    adaptive = run_scenario(sc.with_run(algorithm="adaptive", error_tolerance=1e-4), build_dir=fmu_dir,
                            progress=False, write_plots=False)
    fixed = run_scenario(sc.with_run(step=0.00025), build_dir=fmu_dir, progress=False, write_plots=False)
    assert adaptive.outcome.status == "completed", adaptive.outcome.message
    assert adaptive.summary["adaptive"]["rejected_steps"] >= 1
    assert np.unique(np.round(np.diff(adaptive.time), 9)).size > 10
    for name, st in fixed.summary["pantographs"].items():
        assert adaptive.summary["pantographs"][name]["std"] == pytest.approx(st["std"], rel=1e-2)


def test_bad_settings_are_refused_in_one_line():
    sc = load_scenario(SINGLE)
    with pytest.raises(ValueError, match=r"\[run\] error_tolerance must be in \(0, 1\) \(got 0\)"):
        sc.with_run(error_tolerance=0)
    with pytest.raises(ValueError, match=r"\[run\] max_step must be in \[step, stop_time\] s \(got 0.001\)"):
        sc.with_run(max_step=0.001)
