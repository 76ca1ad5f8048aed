"""The CatenaryFE FMU through fmpy and the master."""
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from orchestrator.build import resolve_fmus
from orchestrator.fmi import FmuError, FmuInstance
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR


def test_valid(fmu_dir):
    assert validate_fmu(str(fmu_dir / "CatenaryFE.fmu")) == []


def test_state_restore_exact(fmu_dir, short_design):
    inst = FmuInstance("fe", fmu_dir / "CatenaryFE.fmu")
    inst.enter_initialization(0.0)
    inst.set_parameters({"design": str(short_design), "x_start": 70.0, "F_mean": 150.0})
    inst.exit_initialization()
    get, _ = inst.real_accessor(["z_wire_1", "uplift_max"])
    _, set_ = inst.real_accessor(["F_contact_1"])
    rng = np.random.default_rng(4)
    t = 0.0
    for _ in range(50):
        set_([150 + 20 * rng.standard_normal()])
        inst.do_step(t, 1e-3)
        t += 1e-3
    s = inst.get_state()
    u = 150 + 20 * rng.standard_normal(40)

    def run(t):
        out = []
        for x in u:
            set_([x])
            inst.do_step(t, 1e-3)
            t += 1e-3
            out.append(get())
        return np.array(out)

    a = run(t)
    inst.set_state(s)
    b = run(t)
    inst.close()
    assert np.array_equal(a, b)


def test_bad_design_refused(fmu_dir):
    inst = FmuInstance("bad", fmu_dir / "CatenaryFE.fmu")
    inst.enter_initialization(0.0)
    inst.set_parameters({"design": "seedy"})
    with pytest.raises(FmuError, match="unknown design preset 'seedy'"):
        inst.exit_initialization()
    inst.close()


def test_fe_scenario_runs_with_iterative_coupling(fmu_dir, short_design, tmp_path):
    sc = load_scenario(SCENARIO_DIR / "fe_single.toml")
    sc = sc.with_parameters({"catenary.design": str(short_design), "catenary.x_start": 70.0})
    sc = sc.with_run(stop_time=1.0, error_estimate=False)
    res = run_scenario(sc, out_dir=tmp_path, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    F = res.data["pantograph.F_contact"]
    assert 100 < F.mean() < 220 and F.min() > 0
    assert res.summary["iterations_per_step"]["mean"] < 6


def test_fe_run_reports_uplift_window_check_and_dropper_forces(fmu_dir, short_design, tmp_path):
    """EN 50317 figures of an FE run: per pantograph the statistics, the
    raw max/min, the steady-arm uplift maximum and how sigma moves when one more span is
    left out; the droppers' smallest force is recorded and never negative."""
    sc = load_scenario(SCENARIO_DIR / "fe_single.toml")
    sc = sc.with_parameters({"catenary.design": str(short_design), "catenary.x_start": 5.0})
    sc = sc.with_run(stop_time=3.0, error_estimate=False)
    from dataclasses import replace
    sc = replace(sc, evaluation=replace(sc.evaluation, start=0.2, end=2.9))
    res = run_scenario(sc, out_dir=tmp_path, build_dir=fmu_dir, progress=False)
    st = res.statistics["pantograph"]
    assert st["max_raw"] >= st["max"] and st["min_raw"] <= st["min"]
    up = res.data["catenary.uplift_1"]
    assert st["uplift_max_m"] == pytest.approx(up[(res.time >= 0.2) & (res.time <= 2.9)].max())
    assert 0.005 < st["uplift_max_m"] < 0.2  # a steady arm does lift as the pantograph passes
    wc = st["window_check"]
    assert wc["span_time_s"] == pytest.approx(65.0 / (300 / 3.6), rel=1e-6)
    assert set(wc) >= {"one_more_span_at_start_pct", "one_more_span_at_end_pct", "under_1_pct"}
    assert res.data["catenary.dropper_force_min"].min() >= 0.0


def test_record_refuses_an_unknown_output(fmu_dir):
    from dataclasses import replace
    from orchestrator.scenario import ScenarioError
    sc = load_scenario(SCENARIO_DIR / "fe_single.toml")
    sc = replace(sc, record=("catenary.uplift_maxx",))
    with pytest.raises(ScenarioError, match="record: 'catenary.uplift_maxx' is not an output.*uplift_max"):
        sc.validate(resolve_fmus(sc, fmu_dir))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fe_single.toml", "fe_double.toml"])
def test_shipped_fe_scenarios_have_no_dropper_in_compression(fmu_dir, name, tmp_path):
    """No dropper in compression on the shipped scenarios as they are (about 25 s each): the smallest
    force in a taut dropper over the whole run is >= 0, the windows pass their own check."""
    res = run_scenario(SCENARIO_DIR / name, out_dir=tmp_path, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed"
    assert res.data["catenary.dropper_force_min"].min() >= 0.0
    assert res.data["catenary.n_slack_droppers"].max() >= 1  # droppers do slacken at 300 km/h
    for st in res.statistics.values():
        assert st["window_check"]["under_1_pct"]


def test_a_first_step_retried_at_another_step_size_starts_from_rest(fmu_dir, short_design):
    """The FMU is factorised for 1 ms at initialisation and again at a first step of another
    size; a state saved before that first step and restored (iterative coupling's retry)
    must bring back the model it belongs to, so the retry starts from rest as the first try."""
    def first_step(retry):
        inst = FmuInstance("fe", fmu_dir / "CatenaryFE.fmu")
        inst.enter_initialization(0.0)
        inst.set_parameters({"design": str(short_design), "x_start": 70.0, "F_mean": 150.0})
        inst.exit_initialization()
        get, _ = inst.real_accessor(["w_1"])
        _, set_ = inst.real_accessor(["F_contact_1"])
        w0 = get()[0]  # the static uplift under F_mean
        s = inst.get_state()
        if retry:
            set_([400.0])
            inst.do_step(0.0, 2e-3)
            inst.set_state(s)
        set_([160.0])
        inst.do_step(0.0, 2e-3)
        w = get()[0] - w0
        inst.free_state(s)
        inst.close()
        return w
    w = first_step(retry=False)
    assert abs(w) < 1e-3  # 10 N more and 17 cm on along the static shape: a fraction of a millimetre
    assert first_step(retry=True) == w


def test_simulated_twice_in_one_process_each_instance_reads_its_own_resources(fmu_dir):
    """fmpy's simulate_fmu twice in one process: each extracts the FMU to a folder of its own
    and removes it afterwards. The package is imported once, from the first folder; the
    second instance reads its design preset from its own resources, and gives the same."""
    import subprocess
    import sys
    code = ("import sys\nfrom fmpy import simulate_fmu\nfor k in range(2):\n"
            "    r = simulate_fmu(sys.argv[1], stop_time=0.01, step_size=1e-3, start_values={'x_start': 5.0})\n"
            "    print(repr(float(r['z_wire_1'][-1])))\n")
    done = subprocess.run([sys.executable, "-c", code, str(fmu_dir / "CatenaryFE.fmu")], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    first, second = done.stdout.split()
    assert first == second and 5.0 < float(first) < 5.6
