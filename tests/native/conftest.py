"""Fixtures of the native-FMU tests: the FMUs exported once per session."""
import pytest


from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

SCENARIOS = SCENARIO_DIR


@pytest.fixture(scope="session")
def native_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("native")


@pytest.fixture(scope="session")
def native_pantographs(native_dir):
    """{name: path} of the native lumped pantographs, exported with their defaults."""
    from orchestrator.native import export_native
    return {n: export_native(n, out_dir=native_dir / "pantographs") for n in ("Pantograph3Mass", "Pantograph2Mass")}


@pytest.fixture(scope="session")
def single_scenario():
    return load_scenario(SCENARIOS / "asm2_single.toml")


@pytest.fixture(scope="session")
def native_single(native_dir, single_scenario):
    """asm2_single with the native catenary and pantograph swapped in."""
    from orchestrator.native import native_scenario
    return native_scenario(single_scenario, native_dir / "single")
