"""Every shipped scenario is valid against the built FMUs; the EN 50318 case runs ."""
import json

import pytest

from orchestrator.build import resolve_fmus
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

SCENARIOS = sorted((SCENARIO_DIR).glob("*.toml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.name for p in SCENARIOS])
def test_shipped_scenario_is_valid(fmu_dir, path):
    sc = load_scenario(path)
    paths = sc.validate(resolve_fmus(sc, fmu_dir))
    assert set(paths) == {i.name for i in sc.instances}
    assert sc.pantographs, "a shipped scenario names its pantographs (statistics and plots)"


@pytest.mark.slow
@pytest.mark.parametrize("speed", [250, 300])
def test_en50318_reference_case_runs(fmu_dir, speed, tmp_path):
    """The EN 50318:2002 case (secondary-source data) at 250 and 300 km/h: the run completes
    and reports every figure the README places against the acceptance ranges. Not a
    compliance test: the ranges are not asserted (the data are unverified)."""
    res = run_scenario(SCENARIO_DIR / f"en50318_2002_{speed}.toml", out_dir=tmp_path,
                       build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed"
    st = res.statistics["pantograph"]
    for key in ("mean", "std", "stat_max", "stat_min", "max", "min", "uplift_max_m", "contact_loss_pct"):
        assert key in st and st[key] == st[key]  # present and not NaN
    assert res.data["catenary.dropper_force_min"].min() >= 0.0
    print(json.dumps({k: st[k] for k in ("mean", "std", "stat_max", "stat_min", "max", "min",
                                           "uplift_max_m", "contact_loss_pct")}))
