"""What is legal but probably not meant gets a warning: a record step longer than the run,
a pantograph role whose force has the other sign (a contact force is > 0 in contact)."""
import json

from orchestrator.build import resolve_fmus
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario, parse_scenario
from orchestrator.shipped import SCENARIO_DIR


def test_a_record_step_longer_than_the_run_is_warned_of(fmu_dir):
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_run(stop_time=0.5, record_every=1000)  # steps of 4 ms: 125
    w = sc.warnings(resolve_fmus(sc, fmu_dir))
    assert "[run] record_every = 1000 is more than the run's 125 steps: only t = 0 is recorded" in w
    assert not any("record_every" in x for x in sc.with_run(record_every=125).warnings(resolve_fmus(sc, fmu_dir)))


def test_a_force_of_the_other_sign_is_warned_of(fmu_dir, tmp_path):
    """The role's force names an output that is < 0 in contact (here the contact stiffness
    dF_contact/dz_wire, about -5e4 N/m): the statistics are computed, with a warning."""
    text = (SCENARIO_DIR / "asm2_single.toml").read_text().replace(
        'force = "pantograph.F_contact"', 'force = "pantograph.dF_contact_dz_wire"')
    import tomllib
    sc = parse_scenario(tomllib.loads(text), base_dir=SCENARIO_DIR).with_run(stop_time=1.0, error_estimate=False)
    sc = sc.with_evaluation(start=0.5)
    res = run_scenario(sc, out_dir=tmp_path / "o", build_dir=fmu_dir, progress=False, write_plots=False)
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert res.statistics["pantograph"]["mean"] < 0
    assert any("its force 'pantograph.dF_contact_dz_wire' has a negative mean" in w for w in s["warnings"]), s["warnings"]
