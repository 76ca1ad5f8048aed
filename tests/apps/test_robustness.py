"""Hostile input through the real command line (the table in :mod:`tests.apps.hostile`),
each case in a process of its own: exit 2 and one line naming the key or the path (or the
documented warning on a run that completes), no traceback, no hang, nothing written.

The cases' processes run concurrently, one per core, when the module starts; each test then
checks one case's outcome. The default set takes the first four cases of each family, the
slow set every case."""
import os
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.apps.hostile import CASES, FAMILIES, check, run_case


def test_the_table_covers_every_family():
    counts = {f: sum(c.family == f for c in CASES) for f in FAMILIES}
    assert len(CASES) >= 80 and all(n >= 5 for n in counts.values()), counts


#: cases of each family in the default set (the first ones of the table); every case: slow
PER_FAMILY = 4


def _default(k: int) -> bool:
    family = CASES[k].family
    return sum(c.family == family for c in CASES[:k]) < PER_FAMILY


@pytest.fixture(scope="module")
def outcomes(request, tmp_path_factory, fmu_dir):
    """The outcome of every case the session runs, {k: (outcome, folder)}."""
    wanted = sorted({item.callspec.params["k"] for item in request.session.items
                     if getattr(item, "originalname", "") == "test_hostile_input"})
    folders = [tmp_path_factory.mktemp("hostile") for _ in wanted]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        done = list(pool.map(lambda kt: run_case(CASES[kt[0]], kt[1], fmu_dir), zip(wanted, folders)))
    return dict(zip(wanted, zip(done, folders)))


@pytest.mark.parametrize("k", [k if _default(k) else pytest.param(k, marks=pytest.mark.slow) for k in range(len(CASES))],
                         ids=[f"{c.family}: {c.name}" for c in CASES])
def test_hostile_input(outcomes, fmu_dir, k):
    case, (outcome, folder) = CASES[k], outcomes[k]
    assert not check(case, outcome, folder, fmu_dir), outcome.stderr
