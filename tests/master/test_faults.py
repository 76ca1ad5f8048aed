"""Faults injected into a run: an FMU that fails, returns NaN or absurd forces, discards a
step or hangs; a system wired back on itself. Each run ends cleanly with exit 1, a message
naming the instance, the time and the variable, and everything recorded up to the fault
written whole. Every case runs the real command line in a process of its own."""
import json
import random
import subprocess
import sys

import numpy as np
import pytest

from orchestrator.build import FmuSpec, build_fmu
from tests.helpers import TEST_FMUS
from orchestrator.shipped import SCENARIO_DIR

SINGLE = (SCENARIO_DIR / "asm2_single.toml").read_text()
STEP = 0.004  # the scenario's communication step [s]


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    """The fault-injecting pantograph FMU, built once."""
    out = tmp_path_factory.mktemp("faulty")
    fmu, _ = build_fmu(FmuSpec("FaultyPantograph", str(TEST_FMUS / "pcosim_test_faulty.py"),
                               ("pantograph_model",)), out)
    return fmu


def _run(tmp_path, fmu_dir, text, *extra, timeout=120):
    p = tmp_path / "s.toml"
    p.write_text(text)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(p), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--no-progress", *extra],
                          capture_output=True, text=True, timeout=timeout)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    return proc, summary, out


def _with_fault(faulty, fault: str, fault_time: float) -> str:
    return SINGLE.replace('fmu = "Pantograph3Mass"', f'fmu = "{faulty}"').replace(
        "F_static = 157.3", f'F_static = 157.3\nfault = "{fault}"\nfault_time = {fault_time!r}')


def _kept(out, summary, last_time):
    """Everything up to ``last_time`` was recorded and written, and nothing after it."""
    t = np.load(out / "results.npz")["time"]
    assert t[-1] == pytest.approx(last_time, abs=1e-12) and t.size == summary["steps"] + 1
    assert np.all(np.diff(t) > 0)
    assert not [f.name for f in out.iterdir() if f.name.startswith(".")]  # no temporary file left


# three steps drawn at random, once, from a fixed seed: failures at arbitrary moments
FAIL_STEPS = sorted(random.Random(20261216).sample(range(1, 2000), 3))


@pytest.mark.parametrize("k", FAIL_STEPS)
def test_an_fmu_failing_at_a_random_step(tmp_path, fmu_dir, faulty, k):
    proc, s, out = _run(tmp_path, fmu_dir, _with_fault(faulty, "raise", k * STEP))
    assert proc.returncode == 1, proc.stderr
    assert "the head sensor broke" in proc.stderr and "recorded data kept" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert s["status"] == "failed" and s["failure"]["instance"] == "pantograph"
    assert s["failure"]["time_s"] == pytest.approx((k + 1) * STEP)
    _kept(out, s, k * STEP)


@pytest.mark.parametrize("fault,words", [
    ("nan", "instance 'pantograph': F_contact = nan at t = "),
    ("absurd", "instance 'pantograph': F_contact = 1e+09 N at t = "),
])
def test_non_finite_or_absurd_outputs_stop_the_run(tmp_path, fmu_dir, faulty, fault, words):
    """Coupled explicitly, so that the master sees the output before the catenary gets it."""
    proc, s, out = _run(tmp_path, fmu_dir, _with_fault(faulty, fault, 0.5), "--algorithm", "jacobi")
    assert proc.returncode == 1, proc.stderr
    assert words in proc.stderr and "the run diverged" in proc.stderr
    assert s["status"] == "failed" and s["failure"] == {"instance": "pantograph", "time_s": pytest.approx(0.504)}
    _kept(out, s, 0.504)  # the offending sample is kept with the rest
    assert not np.isfinite(np.load(out / "results.npz")["pantograph.F_contact"][-1]) or fault == "absurd"


def test_a_discarded_step_ends_the_run(tmp_path, fmu_dir, faulty):
    proc, s, out = _run(tmp_path, fmu_dir, _with_fault(faulty, "discard", 1.0))
    assert proc.returncode == 1, proc.stderr
    assert "instance 'pantograph' at t = 1.004 s: it could not complete the step from t = 1 s " \
           "(fmi2DoStep returned fmi2Discard)" in proc.stderr
    _kept(out, s, 1.0)


@pytest.mark.parametrize("fault", ["hang", "stubborn"])
def test_a_hanging_fmu_call_times_out(tmp_path, fmu_dir, faulty, fault):
    """A ``doStep`` that never returns: after ``--call-timeout`` the master interrupts it (a
    Python FMU) and ends the run; one that swallows the interruption ends the process after a
    second timeout, with the files written first."""
    proc, s, out = _run(tmp_path, fmu_dir, _with_fault(faulty, fault, 0.2), "--call-timeout", "0.5")
    assert proc.returncode == 1, proc.stderr
    assert ("instance 'pantograph': its doStep call in the step from t = 0.2 s did not return within 0.5 s "
            "([run] call_timeout)") in proc.stderr
    if fault == "stubborn":
        assert "could not be interrupted: the process ends here" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert s["status"] == "failed" and s["failure"]["instance"] == "pantograph"
    _kept(out, s, 0.2)


def test_a_self_loop_and_an_unconnected_catenary_are_warned_about(tmp_path, fmu_dir):
    """The pantograph's head height wired back into its own wire input, the catenary left
    unconnected: legal, so it runs, with both warnings printed and in the summary."""
    text = SINGLE.replace('''connections = [
  ["pantograph.F_contact", "catenary.F_contact_1"],
  ["catenary.z_wire_1", "pantograph.z_wire"],
]''', '''connections = [["pantograph.z_head", "pantograph.z_wire"]]''')
    proc, s, out = _run(tmp_path, fmu_dir, text, "--algorithm", "jacobi")
    assert proc.returncode == 0, proc.stderr
    warnings = ["connection pantograph.z_head -> pantograph.z_wire feeds an output of 'pantograph' back to "
                "its own input",
                "instance 'catenary': none of its inputs ['F_contact_1'] is connected: they keep "
                "their start values"]
    assert s["warnings"] == warnings
    assert [f"pcosim: warning: {w}" for w in warnings] == [x for x in proc.stderr.splitlines() if "warning" in x]


def test_a_diverging_coupling_is_stopped(tmp_path, fmu_dir):
    """A contact 2000 times stiffer than the seed's (1e8 N/m), coupled explicitly (Jacobi) at
    4 ms: the coupling is unstable and the force grows without bound; the run stops at the
    limit."""
    proc, s, out = _run(tmp_path, fmu_dir, SINGLE, "--algorithm", "jacobi", "--set", "pantograph.k_h=1e8")
    assert proc.returncode == 1, proc.stderr
    assert "instance 'pantograph': F_contact = " in proc.stderr
    assert "is beyond 100000 N ([run] force_limit): the run diverged (recorded data kept)" in proc.stderr
    F = np.load(out / "results.npz")["pantograph.F_contact"]
    assert abs(F[-1]) > 1e5 and np.all(np.abs(F[:-1]) <= 1e5) and F.size == s["steps"] + 1


def test_the_force_limit_is_a_setting(tmp_path, fmu_dir):
    """A limit below the physics stops a healthy run at its first excess, by the setting's name."""
    proc, s, out = _run(tmp_path, fmu_dir, SINGLE.replace("max_iterations = 20", "max_iterations = 20\n"
                                                                                 "force_limit = 200.0"))
    assert proc.returncode == 1 and "([run] force_limit)" in proc.stderr
    F = np.load(out / "results.npz")["pantograph.F_contact"]
    assert F[-1] > 200 and np.all(F[:-1] <= 200)
