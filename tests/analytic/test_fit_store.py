"""The receptance fits kept in a folder (use_fit_store) for other processes: read back
exactly, refitted when a file is damaged, never used when the folder cannot be written, and
found by a run in another process (the FMU reads the folder PCOSIM_FIT_STORE names)."""
import os
import subprocess
import sys

import numpy as np
import pytest

from catenary_model.analytic import SEED_ASM2
from catenary_model.realization import clear_fit_cache, fit_receptance, use_fit_store
from catenary_model.realization import fit as fit_module

V = 250 / 3.6


@pytest.fixture
def store(tmp_path):
    old = fit_module._STORE[0]  # the test run's own store, given back after
    use_fit_store(tmp_path / "fits")
    clear_fit_cache()
    yield tmp_path / "fits"
    use_fit_store(old)
    clear_fit_cache()


def _same(a, b):
    return (a.which == b.which and np.array_equal(a.model.poles, b.model.poles)
            and np.array_equal(a.model.residues, b.model.residues) and a.model.d == b.model.d
            and (a.delay, a.max_error, a.max_mag_error, a.max_phase_error)
            == (b.delay, b.max_error, b.max_mag_error, b.max_phase_error))


def test_a_stored_fit_is_read_back_bit_for_bit(store, monkeypatch):
    made = fit_receptance(SEED_ASM2, V)
    (path,) = store.glob("fit-*.npz")
    clear_fit_cache()
    monkeypatch.setattr(fit_module, "_fit", lambda *a: pytest.fail("fitted again although stored"))
    assert _same(fit_receptance(SEED_ASM2, V), made)
    assert not list(store.glob(".fit-*"))  # no temporary file left


def test_a_damaged_file_is_fitted_again_and_replaced(store):
    made = fit_receptance(SEED_ASM2, V)
    (path,) = store.glob("fit-*.npz")
    path.write_bytes(path.read_bytes()[:100])  # truncated
    clear_fit_cache()
    assert _same(fit_receptance(SEED_ASM2, V), made)
    clear_fit_cache()
    assert fit_module._load(path, "11") is not None  # rewritten whole


def test_other_arguments_are_other_files(store):
    fit_receptance(SEED_ASM2, V)
    fit_receptance(SEED_ASM2, V, tol=2e-3)
    assert len(list(store.glob("fit-*.npz"))) == 2


def test_a_folder_that_cannot_be_written_is_not_used(store, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    use_fit_store(blocker / "fits")  # below a file: cannot be made
    assert fit_receptance(SEED_ASM2, V).max_error < 1e-3


def test_a_run_in_another_process_reads_the_fits_of_this_one(tmp_path, fmu_dir):
    """Two processes run the same short scenario with one store: the second makes no fit."""
    code = ("import sys, time\n"
            "from catenary_model.realization import fit\n"
            "made = []\n"
            "real = fit._fit\n"
            "fit._fit = lambda *a: made.append(a) or real(*a)\n"
            "from orchestrator.run import run_scenario\n"
            "from orchestrator.scenario import load_scenario\n"
            "from orchestrator.shipped import SCENARIO_DIR\n"
            "sc = load_scenario(SCENARIO_DIR / 'asm2_single.toml').with_run(stop_time=0.2, error_estimate=False)\n"
            f"sc = sc.with_parameters({{'catenary.speed': {V!r}}}).with_evaluation(start=0.1)\n"
            f"run_scenario(sc, build_dir={str(fmu_dir)!r}, progress=False)\n"
            "print(len(made))\n")
    env = {**os.environ, "PCOSIM_FIT_STORE": str(tmp_path / "fits")}
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
            for _ in range(2)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr + runs[1].stderr
    assert [r.stdout.split()[-1] for r in runs] == ["1", "0"]
