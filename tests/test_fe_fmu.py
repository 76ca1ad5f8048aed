"""The CatenaryFE FMU through fmpy and the master (issue 4, point 5, first part)."""
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from orchestrator.build import REPO_ROOT
from orchestrator.fmi import FmuError, FmuInstance
from orchestrator.run import run_scenario
from orchestrator.system import load_scenario


@pytest.fixture(scope="module")
def short_design(tmp_path_factory):
    p = tmp_path_factory.mktemp("designs") / "seed4.toml"
    text = (REPO_ROOT / "catenary_model" / "designs" / "seed.toml").read_text()
    p.write_text(text.replace("spans = 30", "spans = 4"))
    return p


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
    sc = load_scenario(REPO_ROOT / "scenarios" / "fe_single.toml")
    sc = sc.with_parameters({"catenary.design": str(short_design), "catenary.x_start": 70.0})
    sc = sc.with_run(stop_time=1.0)
    res = run_scenario(sc, out_dir=tmp_path, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    F = res.data["pantograph.F_contact"]
    assert 100 < F.mean() < 220 and F.min() > 0
    assert res.summary["iterations_per_step"]["mean"] < 6
