"""Shared fixtures: the FMUs are really built with pythonfmu once per test run, and every
test's builds go to a cache of the run's own (``PCOSIM_CACHE``), never the user's.

With pytest-xdist the workers share both: the run's folder (the parent of each worker's
temporary folder) holds one cache and one folder of built FMUs, built by the first worker
that needs them while the others wait on a lock."""
import fcntl
import os
from contextlib import contextmanager
from pathlib import Path

import pytest


def _run_folder(tmp_path_factory) -> Path:
    """The folder every worker of this test run shares (the session's own without xdist)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@contextmanager
def _locked(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@pytest.fixture(scope="session", autouse=True)
def session_cache(tmp_path_factory):
    """A cache folder for the test run, inherited by every process a test starts, with the
    receptance fits of the run in its ``fits`` folder (for this process and the others)."""
    from catenary_model.realization import use_fit_store
    from pcosim_fmus import FIT_STORE_ENV
    saved = {k: os.environ.get(k) for k in ("PCOSIM_CACHE", FIT_STORE_ENV)}
    folder = _run_folder(tmp_path_factory) / "cache"
    folder.mkdir(exist_ok=True)
    os.environ["PCOSIM_CACHE"] = str(folder)
    os.environ[FIT_STORE_ENV] = str(folder / "fits")
    use_fit_store(folder / "fits")
    yield os.environ["PCOSIM_CACHE"]
    use_fit_store(None)
    for k, old in saved.items():
        if old is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = old


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """The pythonfmu FMUs, built once per test run."""
    from orchestrator.build import build_fmus
    out = _run_folder(tmp_path_factory) / "fmus"
    with _locked(out.parent / "fmus.lock"):
        build_fmus(out, log=None)
    return out
