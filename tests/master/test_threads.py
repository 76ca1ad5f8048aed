"""An FMU's numbers do not depend on the host's BLAS threads: the same scenarios run in fresh
processes with OPENBLAS_NUM_THREADS=1 and =2, pcosim's own one-thread limit lifted (as in a
master that sets none) and fresh caches (every receptance fit made anew), give bit-identical
records."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import REPO_ROOT

DRIVER = '''
import sys
import numpy as np
import orchestrator.execution as ex
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR
ex.BLAS_THREADS = None  # no limit: the host's threads
name, design, out = sys.argv[1:4]
sc = load_scenario(SCENARIO_DIR / f"{name}.toml").with_run(stop_time=0.6, error_estimate=False)
sc = sc.with_evaluation(start=0.1, end=0.6)
if name.startswith("fe"):
    sc = sc.with_parameters({"catenary.design": design, "catenary.x_start": 5.0})
run_scenario(sc, out_dir=out, progress=False, write_plots=False, build_dir=sys.argv[4])
'''


@pytest.mark.parametrize("name", ["asm2_double", "fe_single"])
def test_records_are_the_same_with_one_and_two_blas_threads(tmp_path, fmu_dir, name):
    design = tmp_path / "seed4.toml"
    design.write_text((REPO_ROOT / "catenary_model" / "fe" / "designs" / "seed.toml").read_text()
                      .replace("spans = 30", "spans = 4"))
    records = []
    for threads in (1, 2):
        env = {k: v for k, v in os.environ.items() if k != "PCOSIM_FIT_STORE"}
        env.update(OPENBLAS_NUM_THREADS=str(threads), OMP_NUM_THREADS=str(threads),
                   PCOSIM_CACHE=str(tmp_path / f"cache{threads}"), PYTHONPATH=str(REPO_ROOT))
        out = tmp_path / f"out{threads}"
        done = subprocess.run([sys.executable, "-c", DRIVER, name, str(design), str(out), str(fmu_dir)], env=env,
                              capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, done.stderr[-3000:]
        with np.load(out / "results.npz") as d:
            records.append({k: d[k] for k in d.files})
    assert records[0].keys() == records[1].keys()
    for k in records[0]:
        assert np.array_equal(records[0][k], records[1][k]), k
