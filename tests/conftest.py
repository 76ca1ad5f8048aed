"""Shared fixtures: the FMUs are really built with pythonfmu once per test session, and every
test's builds go to a cache of the session's own (``PCOSIM_CACHE``), never the user's."""
import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory):
    """A cache folder for the session, inherited by every process a test starts."""
    old = os.environ.get("PCOSIM_CACHE")
    os.environ["PCOSIM_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield os.environ["PCOSIM_CACHE"]
    if old is None:
        os.environ.pop("PCOSIM_CACHE", None)
    else:
        os.environ["PCOSIM_CACHE"] = old


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from orchestrator.build import build_fmus
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out, log=None)
    return out
