"""Hostile input through the real command line (the table in :mod:`tests.apps.hostile`),
each case in a process of its own: exit 2 and one line naming the key or the path (or the
documented warning on a run that completes), no traceback, no hang, nothing written.

The cases' processes run concurrently, one per core, when the module starts; each test then
checks one case's outcome."""
import os
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.apps.hostile import CASES, FAMILIES, check, run_case


def test_the_table_covers_every_family():
    counts = {f: sum(c.family == f for c in CASES) for f in FAMILIES}
    assert len(CASES) >= 80 and all(n >= 5 for n in counts.values()), counts


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory, fmu_dir):
    folders = [tmp_path_factory.mktemp("hostile") for _ in CASES]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        done = list(pool.map(lambda ct: run_case(ct[0], ct[1], fmu_dir), zip(CASES, folders)))
    return list(zip(done, folders))


@pytest.mark.parametrize("k", range(len(CASES)), ids=[f"{c.family}: {c.name}" for c in CASES])
def test_hostile_input(outcomes, fmu_dir, k):
    case, (outcome, folder) = CASES[k], outcomes[k]
    assert not check(case, outcome, folder, fmu_dir), outcome.stderr
