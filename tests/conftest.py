"""Shared fixtures: the FMUs are really built with pythonfmu once per test session."""
import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from orchestrator.build import build_fmus
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out, log=None)
    return out
