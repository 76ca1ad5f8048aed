"""The co-simulation master through fmpy: validation, runs checked against the closed form,
a drop-in pantograph, faults and interruption."""
import json
import subprocess
import sys

import numpy as np
import pytest
from tests.helpers import TEST_FMUS
from orchestrator.apps.closed_form import compare

from orchestrator.build import FmuSpec, build_fmu, resolve_fmus
from orchestrator.apps.cli import main
from orchestrator.run import run_scenario
from orchestrator.scenario import ScenarioError, load_scenario, parse_scenario
from pantograph_model import PantographParameters
from orchestrator.shipped import SCENARIO_DIR

SINGLE = SCENARIO_DIR / "asm2_single.toml"
DOUBLE = SCENARIO_DIR / "asm2_double.toml"


def _edit(tmp_path, text, old, new):
    assert old in text
    p = tmp_path / "s.toml"
    p.write_text(text.replace(old, new))
    return p


@pytest.mark.parametrize("old,new,message", [
    ("[run]\n", "[run]\nstepsize = 2\n", "unknown key(s) ['stepsize'] in 's.toml' [run]; valid keys are"),
    ('"catenary.z_wire_1", "pantograph.z_wire"', '"catenary.z_wire_9", "pantograph.z_wire"',
     "instance 'catenary' has no variable 'z_wire_9'; its outputs are ['w_1..8', 'x_1..8', 'z_wire_1..8'] and 64 "
     "step derivatives d<output>_d<input>"),
    ('"catenary.z_wire_1", "pantograph.z_wire"', '"catenary.x_1", "pantograph.z_wire"', None),
    ('"pantograph.F_contact", "catenary.F_contact_1"', '"pantograph.F_contact", "catenary.x_1"',
     "'catenary.x_1' is output, not an input"),
    ('"pantograph.F_contact", "catenary.F_contact_1"', '"pantograph.z_head", "catenary.F_contact_1"',
     "units differ ('m' -> 'N')"),
    ('fmu = "Pantograph3Mass"', 'fmu = "nowhere/Panto.fmu"', "FMU file"),
    ("F_static = 157.3", "F_statik = 157.3", "no parameter 'F_statik'; its parameters are"),
    ('algorithm = "iterative"', 'algorithm = "newton"', "[run] algorithm must be one of"),
])
def test_scenario_errors_name_what_is_wrong(tmp_path, fmu_dir, old, new, message):
    p = _edit(tmp_path, SINGLE.read_text(), old, new)
    if message is None:  # connecting x_1 (m) to z_wire (m) is legal: units match
        sc = load_scenario(p)
        sc.validate(resolve_fmus(sc, fmu_dir))
        return
    with pytest.raises(ScenarioError) as exc:
        sc = load_scenario(p)
        sc.validate(resolve_fmus(sc, fmu_dir))
    assert message in str(exc.value)


def test_cli_errors_exit_2(tmp_path, fmu_dir, capsys):
    code = main(["run", str(SINGLE), "--out", str(tmp_path), "--build-dir", str(fmu_dir),
                 "--set", "catenary.T=-5", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.strip() == "pcosim: error: instance 'catenary': parameter 'T' must be > 0 (got -5)"
    code = main(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path)])
    assert code == 2 and "does not exist" in capsys.readouterr().err


def _check_against_closed_form(res, tol_amp=0.01, tol_phase=0.01, tol_sigma=0.01, pantograph=None,
                               t_start=None):
    """Harmonics above 2 % of the largest: amplitude and phase; sigma (Eq. 45) of each."""
    out, _ = compare(res, pantograph, t_start)
    report = {}
    for name, (n, got, ref, sig, sig_ref, mean) in out.items():
        big = np.abs(ref) > 0.02 * np.abs(ref).max()
        amp = np.abs(np.abs(got[big]) / np.abs(ref[big]) - 1)
        ph = np.abs(np.angle(got[big] / ref[big]))
        report[name] = (amp.max(), ph.max(), abs(sig / sig_ref - 1))
        assert amp.max() < tol_amp, (name, n[big], amp)
        assert ph.max() < tol_phase, (name, n[big], ph)
        assert abs(sig / sig_ref - 1) < tol_sigma
    return report


def test_single_pantograph_matches_closed_form(tmp_path, fmu_dir):
    """Shipped scenario, its default settings (iterative, 4 ms): harmonics and sigma within 1 %."""
    res = run_scenario(SINGLE, out_dir=tmp_path, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed"
    rep = _check_against_closed_form(res)
    assert max(rep["pantograph"][:2]) < 6e-3  # measured 4.5e-3 at 4 ms
    s = json.loads((tmp_path / "summary.json").read_text())
    st = s["pantographs"]["pantograph"]
    assert set(st) >= {"mean", "std", "max", "min", "stat_max", "stat_min", "contact_loss_pct"}
    assert st["stat_max"] == pytest.approx(st["mean"] + 3 * st["std"])
    assert s["iterations_per_step"]["mean"] >= 1 and s["wall_time_s"] > 0
    for f in ("results.npz", "results.csv", "contact_force.png", "summary.json"):
        assert (tmp_path / f).stat().st_size > 0
    npz = np.load(tmp_path / "results.npz")
    assert npz["time"].size == 5001 and np.all(np.diff(npz["time"]) > 0)


@pytest.mark.parametrize("L", [pytest.param(25.0, marks=pytest.mark.slow), 200.0])
def test_two_pantographs_match_closed_form(tmp_path, fmu_dir, L):
    sc = load_scenario(DOUBLE).with_parameters({"catenary.L": L}).with_run(error_estimate=False)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    _check_against_closed_form(res)


@pytest.mark.slow
@pytest.mark.parametrize("vk", [200, 250, 300, 350])
@pytest.mark.parametrize("L", [None, 25.0, 200.0])
def test_closed_form_all_speeds(fmu_dir, vk, L):
    """Steady state at 200-350 km/h with the scenarios' default coupling (iterative, 4 ms).

    240 s, evaluated over the last 120 s: at 200 km/h the first span harmonic (0.855 Hz) lies
    0.015 Hz from the moving-frame resonance (0.87 Hz), whose start-up ring decays over
    ~75 s and cannot be told apart from it in a shorter record."""
    sc = load_scenario(SINGLE if L is None else DOUBLE)
    over = {"catenary.speed": vk / 3.6, "catenary.F_mean": 0.00097 * vk**2 + 70}
    for role in sc.pantographs:
        over[f"{role.name}.F_static"] = 0.00097 * vk**2 + 70
    if L is not None:
        over["catenary.L"] = L
    res = run_scenario(sc.with_parameters(over).with_run(stop_time=240.0), build_dir=fmu_dir, progress=False)
    _check_against_closed_form(res, t_start=120.0)


def test_a_different_pantograph_is_a_drop_in(tmp_path, fmu_dir):
    """Swap in the 2-mass FMU by name in the scenario: its closed form (with its own Hp) holds."""
    text = SINGLE.read_text().replace('fmu = "Pantograph3Mass"', 'fmu = "Pantograph2Mass"')
    p = tmp_path / "two_mass.toml"
    p.write_text(text)
    res = run_scenario(load_scenario(p).with_run(error_estimate=False), build_dir=fmu_dir, progress=False)
    two = PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0))
    _check_against_closed_form(res, pantograph=two)
    three = compare(run_scenario(load_scenario(SINGLE).with_run(error_estimate=False), build_dir=fmu_dir,
                                 progress=False))[0]["pantograph"][3]
    assert abs(compare(res, two)[0]["pantograph"][3] / three - 1) > 0.02  # really another pantograph




@pytest.mark.parametrize("sig,code,who", [("SIGINT", 130, "the user"), ("SIGTERM", 143, "SIGTERM"),
                                          ("SIGHUP", 129, "SIGHUP")])
def test_ctrl_c_ends_cleanly_with_data_saved(tmp_path, fmu_dir, sig, code, who):
    """A real SIGINT (Ctrl-C), SIGTERM or SIGHUP arrives while the FMUs step at t = 1 s (sent
    by a test FMU to its own process): the run ends between two steps with 128 + the signal,
    what was recorded written."""
    fmu, _ = build_fmu(FmuSpec("InterruptingPantograph", str(TEST_FMUS / "pcosim_test_interrupting.py"),
                               ("pantograph_model",)), tmp_path)
    p = tmp_path / "interrupted.toml"
    p.write_text(SINGLE.read_text().replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"'))
    out = tmp_path / "out"
    import os
    proc = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(p), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--stop-time", "3000", "--no-progress"],
                          capture_output=True, text=True, timeout=600, env={**os.environ, "PCOSIM_TEST_SIGNAL": sig})
    assert proc.returncode == code, proc.stderr
    assert f"interrupted by {who}" in proc.stderr and "recorded data kept" in proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["steps"] == 250  # stopped after the step ending at 1 s
    assert np.load(out / "results.npz")["time"].size == s["steps"] + 1


def test_ctrl_c_during_the_set_up_exits_130_with_a_clear_message(tmp_path, fmu_dir):
    """A SIGINT while an FMU leaves initialisation (sent by a test FMU to its own process):
    the set-up completes without breaking the FMU, then the run ends, exit 130, one line."""
    fmu, _ = build_fmu(FmuSpec("InterruptingSetupPantograph", str(TEST_FMUS / "pcosim_test_interrupting_setup.py"),
                               ("pantograph_model",)), tmp_path)
    p = tmp_path / "interrupted.toml"
    p.write_text(SINGLE.read_text().replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"'))
    proc = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(p), "--out", str(tmp_path / "o"),
                           "--build-dir", str(fmu_dir), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == ("pcosim: interrupted during the set-up of the FMUs, before the first step: "
                           "nothing was run\n")


def test_parse_scenario_requires_instances():
    with pytest.raises(ScenarioError, match="declares no"):
        parse_scenario({"run": {}})


@pytest.mark.slow
def test_observed_coupling_orders(fmu_dir):
    """Jacobi is first order, iterative coupling (parabolic inputs) third order."""
    sc = load_scenario(SINGLE).with_run(stop_time=12.0)
    fine = compare(run_scenario(sc.with_run(step=0.00025), build_dir=fmu_dir, progress=False), t_start=6.0)[0]
    ref = fine["pantograph"][1]

    def err(algo, h):
        got = compare(run_scenario(sc.with_run(step=h, algorithm=algo), build_dir=fmu_dir, progress=False),
                      t_start=6.0)[0]["pantograph"][1]
        big = np.abs(ref) > 0.02 * np.abs(ref).max()
        return np.max(np.abs(got[big] - ref[big]) / np.abs(ref[big]))

    assert 0.8 < np.log2(err("jacobi", 0.002) / err("jacobi", 0.001)) < 1.4
    assert 2.5 < np.log2(err("iterative", 0.004) / err("iterative", 0.002)) < 3.5
