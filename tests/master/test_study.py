"""Studies through the real FMUs: a sweep on local processes and on a real Dask LocalCluster
(identical numbers), resume, failure isolation, reproducible random cases, Ctrl-C and bad
study files."""
import csv
import json
import subprocess
import sys

import pytest

from orchestrator.build import FmuSpec, build_fmu
from orchestrator.study import load_study, run_study
from orchestrator.study.spec import StudyError
from tests.helpers import TEST_FMUS
from orchestrator.shipped import SCENARIO_DIR

#: asm2_single for 2 s, without the error estimate (a study's table does not show it; its
#: companion runs would cost each case three quarters of its time again)
BASE = (SCENARIO_DIR / "asm2_single.toml").read_text().replace("stop_time = 20.0 ", "stop_time = 2.0 ") \
    .replace("start = 10.0 ", "start = 1.0 ").replace("[run]\n", "[run]\nerror_estimate = false\n", 1)

SWEEP = '''title = "sweep"
base = "base.toml"
[[vary]]
name = "catenary.speed"
range = { start = 250, stop = 300, step = 25, unit = "km/h" }
[derived]
"catenary.F_mean" = "0.00097 * (catenary.speed * 3.6)**2 + 70"
"pantograph.F_static" = "catenary.F_mean"
'''

RANDOM = '''title = "random"
base = "base.toml"
[random]
n = 5
seed = 11
[[random.parameters]]
name = "pantograph.F_static"
distribution = "truncnormal"
mean = 157.3
sd = 10.0
low = 140.0
high = 175.0
[[random.parameters]]
name = "catenary.speed"
distribution = "uniform"
low = 250.0
high = 300.0
unit = "km/h"
'''


def _study(tmp_path, text, base=BASE, name="study.toml"):
    (tmp_path / "base.toml").write_text(base)
    p = tmp_path / name
    p.write_text(text)
    return p


def _table(out):
    with open(out / "cases.csv") as f:
        return list(csv.DictReader(f))


def test_processes_and_a_dask_cluster_give_the_same_table(tmp_path, fmu_dir):
    p = _study(tmp_path, SWEEP)
    a = run_study(p, tmp_path / "procs", jobs=2, build_dir=fmu_dir, progress=False)
    b = run_study(p, tmp_path / "dask", dask_local=2, build_dir=fmu_dir, progress=False)
    assert (a.executor, a.workers, b.executor, b.workers) == ("processes", 2, "dask", 2)
    ta, tb = _table(tmp_path / "procs"), _table(tmp_path / "dask")
    assert len(ta) == 3 and all(r["status"] == "completed" for r in ta + tb)
    stats = [c for c in ta[0] if c.startswith("pantograph.")]
    assert len(stats) >= 7
    for x, y in zip(ta, tb):  # the same numbers to the last digit
        assert [x[c] for c in stats] == [y[c] for c in stats]
    assert [float(r["catenary.speed"]) for r in ta] == pytest.approx([250 / 3.6, 275 / 3.6, 300 / 3.6])
    assert float(ta[2]["catenary.F_mean"]) == pytest.approx(0.00097 * 300 ** 2 + 70)  # Eq. 41
    s = json.loads((tmp_path / "dask" / "cases" / ta[0]["key"] / "summary.json").read_text())
    assert s["instances"]["catenary"]["parameters"]["speed"] == pytest.approx(250 / 3.6)
    assert "pcosim-worker-" in s["instances"]["catenary"]["fmu"]  # the worker's own copy of the FMU
    assert (tmp_path / "procs" / "against_catenary_speed.png").stat().st_size > 10_000


def test_a_study_resumes_and_isolates_failures(tmp_path, fmu_dir):
    text = SWEEP.replace('range = { start = 250, stop = 300, step = 25, unit = "km/h" }',
                         "values = [250.0, 275.0]\nunit = \"km/h\"") + '''
[[vary]]
name = "pantograph.k_h"
values = [50000.0, -1.0]
'''
    p = _study(tmp_path, text)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "study", str(p), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 1, done.stderr
    rows = _table(out)
    assert [r["status"] for r in rows] == ["completed", "refused", "completed", "refused"]
    assert "parameter 'k_h' must be > 0 (got -1)" in rows[1]["message"]
    assert done.stderr.count("pcosim: failed: case") == 2
    again = run_study(p, out, build_dir=fmu_dir, progress=False)
    assert again.ran == 2  # the completed cases skipped, the failed ones tried again
    forced = run_study(p, out, build_dir=fmu_dir, progress=False, force=True)
    assert forced.ran == 4
    assert [r["pantograph.std_N"] for r in _table(out) if r["status"] == "completed"] == \
        [r["pantograph.std_N"] for r in rows if r["status"] == "completed"]


@pytest.mark.slow
def test_random_cases_are_the_same_on_any_number_of_workers(tmp_path, fmu_dir):
    p = _study(tmp_path, RANDOM)
    cases = [c.values for c in load_study(p).cases()]
    assert len(cases) == 5 and len({c["pantograph.F_static"] for c in cases}) == 5
    assert all(140 <= c["pantograph.F_static"] <= 175 and 250 / 3.6 <= c["catenary.speed"] <= 300 / 3.6 for c in cases)
    one = run_study(p, tmp_path / "one", jobs=1, build_dir=fmu_dir, progress=False)
    two = run_study(p, tmp_path / "two", jobs=2, build_dir=fmu_dir, progress=False)
    cols = ["pantograph.F_static", "catenary.speed", "pantograph.std_N"]
    assert [[r[c] for c in cols] for r in one.rows] == [[r[c] for c in cols] for r in two.rows]
    assert (tmp_path / "one" / "histograms.png").exists() and (tmp_path / "one" / "scatter_catenary_speed.png").exists()


def test_ctrl_c_keeps_the_finished_cases(tmp_path, fmu_dir):
    """The second case's pantograph sends SIGINT to its own process at t = 1 s: the study stops
    (the third case is not run), the first case is kept, exit 130."""
    fmu, _ = build_fmu(FmuSpec("InterruptingPantograph", str(TEST_FMUS / "pcosim_test_interrupting.py"),
                               ("pantograph_model",)), tmp_path)
    base = BASE.replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"')
    p = _study(tmp_path, 'base = "base.toml"\n[[vary]]\nname = "run.stop_time"\nvalues = [0.5, 2.0, 0.6]\n', base=base)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "study", str(p), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 130, done.stderr
    assert "the finished ones kept" in done.stderr
    assert [r["status"] for r in _table(out)] == ["completed", "interrupted", "not run"]


@pytest.mark.parametrize("text,message", [
    ('base = "base.toml"\n[[vary]]\nname = "catenary.sped"\nvalues = [1.0]\n',
     "instance 'catenary' has no parameter 'sped'; its parameters are"),
    ('base = "base.toml"\n[[vary]]\nname = "catenary.speed"\nrange = { start = 300, stop = 200, step = 10 }\n',
     "the range from 300 to 200 in steps of 10 is empty"),
    ('base = "base.toml"\n[[vary]]\nname = "catenary.speed"\nvalues = [300.0]\nunit = "kN"\n',
     "unit 'kN' (force) does not convert to 'm/s' (speed)"),
    ('base = "base.toml"\n[random]\nn = 3\nseed = 1.5\n', "[random] seed must be an integer >= 0 (got 1.5)"),
    ('base = "base.toml"\n[random]\nn = 0\n', "[random] n must be an integer in [1, 100000] (got 0)"),
    ('base = "nowhere.toml"\n', "base scenario 'nowhere.toml' does not exist"),
    ('base = "base.toml"\ncolour = 1\n', "unknown key(s) ['colour']"),
    ('base = "base.toml"\n[derived]\n"catenary.F_mean" = "__import__(\'os\')"\n', "is not allowed in an expression"),
    ('base = "base.toml"\n[derived]\n"catenary.F_mean" = "catenary.speed * 2"\n',
     "'catenary.speed' is not varied, drawn or derived before it"),
    ('base = "base.toml"\n[random]\nn = 2\n[[random.parameters]]\nname = "catenary.speed"\ndistribution = "cauchy"\n',
     "distribution must be one of"),
    ('base = "base.toml"\n[[vary]]\nname = "run.algorithm"\nvalues = ["jacobi"]\n',
     "'run.algorithm' is not a setting a study can vary"),
    ('base = "base.toml"\n[[vary]]\nname = "evaluation.colour"\nvalues = [1.0]\n',
     "'evaluation.colour' is not a setting a study can vary; they are ['evaluation.end', "),
    ('base = "base.toml"\n[[vary]]\nname = "evaluation.start"\nvalues = [1.0]\nunit = "m"\n',
     "unit 'm' (length) does not convert to 's' (time)"),
])
def test_bad_study_files(tmp_path, fmu_dir, text, message):
    p = _study(tmp_path, text)
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "study", str(p), "--out",
                           str(tmp_path / "out"), "--build-dir", str(fmu_dir)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert message in done.stderr and not (tmp_path / "out").exists()


def test_workers_elsewhere_get_everything_with_the_tasks(tmp_path, fmu_dir):
    """A Dask scheduler and worker started as processes of their own in another folder: the
    study's base names a height-profile file by a path relative to the client's folder; the
    tasks carry no path of the client's, and the worker runs on its own copies of the FMUs
    and of the file."""
    import re
    import time as _time

    import catenary_model as cm
    from orchestrator.study.execute import make_task

    cm.write_profile(tmp_path / "z0.txt", cm.harmonic_profile(65.0, {7: 3e-3, 8: 2.5e-3j}, mean=5.3))
    base = BASE.replace('z0_harmonics = "1:0.4:20,2:0.6:-40,3:0.3:75,7:3.0:0,8:2.5:110,14:0.5:-60,15:0.4:30"',
                        'z0_file = "z0.txt"')
    p = _study(tmp_path, 'base = "base.toml"\n[[vary]]\nname = "catenary.speed"\nvalues = [250.0, 300.0]\nunit = "km/h"\n',
               base=base)
    elsewhere = tmp_path.parent / (tmp_path.name + "-elsewhere")
    elsewhere.mkdir()
    sched_file = elsewhere / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--scheduler-file",
                               str(sched_file), "--port", "0", "--no-dashboard"], cwd=elsewhere,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = _time.monotonic() + 120
        while not sched_file.exists() and _time.monotonic() < deadline:
            _time.sleep(0.1)  # polling for the scheduler's file, not a fixed wait
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                                       "1", "--nworkers", "1", "--no-dashboard", "--local-directory",
                                       str(elsewhere)], cwd=elsewhere, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        st = load_study(p)
        blobs: dict = {}
        tasks = [make_task(c.index, c.scenario, {"catenary": fmu_dir / "CatenaryASM2.fmu",
                                                 "pantograph": fmu_dir / "Pantograph3Mass.fmu"}, blobs)
                 for c in st.cases()]
        assert str(tmp_path) not in json.dumps(tasks) and str(fmu_dir) not in json.dumps(tasks)
        res = run_study(p, tmp_path / "out", scheduler=address, build_dir=fmu_dir, progress=False)
    finally:
        for pr in procs[::-1]:
            pr.terminate()
            pr.wait(timeout=60)
    assert [r["status"] for r in res.rows] == ["completed", "completed"], res.failures
    for r in res.rows:
        s = json.loads((tmp_path / "out" / "cases" / r["key"] / "summary.json").read_text())
        used = s["instances"]["catenary"]
        assert re.search(r"pcosim-worker-\w+/\w+/CatenaryASM2\.fmu$", used["fmu"])
        assert re.search(r"pcosim-worker-\w+/\w+/z0\.txt$", used["parameters"]["z0_file"])
        assert not used["fmu"].startswith(str(tmp_path)) and s["study_case"]["worker"] != ""


def test_evaluation_settings_are_varied_and_derived(tmp_path, fmu_dir):
    """The evaluation window as a study's quantities: its start varied, its end derived from
    the speed (a fixed stretch of line), in the cases' scenarios and their summaries."""
    text = SWEEP.replace('range = { start = 250, stop = 300, step = 25, unit = "km/h" }',
                         'values = [250.0, 300.0]\nunit = "km/h"\n[[vary]]\nname = "evaluation.start"\n'
                         'values = [500.0, 800.0]\nunit = "ms"') + \
        '"evaluation.end" = "evaluation.start + 100.0 / catenary.speed"\n'
    p = _study(tmp_path, text)
    cases = load_study(p).cases()
    assert [(c.scenario.evaluation.start, c.scenario.evaluation.end) for c in cases[:2]] == \
        [(0.5, 0.5 + 100.0 / (250 / 3.6)), (0.8, 0.8 + 100.0 / (250 / 3.6))]
    res = run_study(p, tmp_path / "out", build_dir=fmu_dir, progress=False)
    assert [r["status"] for r in res.rows] == ["completed"] * 4
    for r in res.rows:
        s = json.loads((tmp_path / "out" / "cases" / r["key"] / "summary.json").read_text())
        assert s["settings"]["evaluation_window_s"] == [r["evaluation.start"], r["evaluation.end"]]


def worker_facts(task, blobs):
    """What a worker is: its process and the environment it runs FMUs in (a task function of
    the executors' contract)."""
    import os

    from threadpoolctl import threadpool_info

    from orchestrator.execution import blas_threads
    with blas_threads():
        blas = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    return {"index": task["index"], "pid": os.getpid(), "blas_threads": blas,
            "MALLOC_TRIM_THRESHOLD_": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")}


@pytest.mark.parametrize("kind", ["processes", "dask"])
def test_one_executor_serves_a_study_and_other_tasks(tmp_path, fmu_dir, kind):
    """The executor a caller makes runs a study and then other tasks on the same workers (as
    ``pcosim paper`` does); its workers run FMUs with one BLAS thread, and a LocalCluster's
    without Dask's 64 KiB MALLOC_TRIM_THRESHOLD_."""
    from orchestrator.study import make_executor

    p = _study(tmp_path, SWEEP)
    with make_executor(**({"jobs": 2} if kind == "processes" else {"dask_local": 2})) as ex:
        res = run_study(p, tmp_path / "out", build_dir=fmu_dir, progress=False, executor=ex)
        facts = list(ex.map_unordered([{"index": i} for i in range(6)], {}, fn=worker_facts))
        again = run_study(p, tmp_path / "out2", build_dir=fmu_dir, progress=False, executor=ex)
    assert res.executor == again.executor == ("processes" if kind == "processes" else "dask")
    assert [r["status"] for r in res.rows + again.rows] == ["completed"] * 6
    assert [r["pantograph.std_N"] for r in res.rows] == [r["pantograph.std_N"] for r in again.rows]
    assert sorted(f["index"] for f in facts) == list(range(6))
    ran_on = {json.loads((tmp_path / "out" / "cases" / r["key"] / "summary.json").read_text())["study_case"]["worker"]
              .rsplit(":", 1)[1] for r in res.rows}
    assert len(ran_on | {str(f["pid"]) for f in facts}) <= 2  # the same two processes throughout
    assert all(f["blas_threads"] and set(f["blas_threads"]) == {1} for f in facts)
    if kind == "dask":
        assert all(f["MALLOC_TRIM_THRESHOLD_"] is None and f["OPENBLAS_NUM_THREADS"] == "1" for f in facts)


def test_an_ssp_archive_as_the_base(tmp_path, fmu_dir):
    """A study of an SSP archive (the base scenario exported with its FMUs) gives the table of
    the same study of the scenario file."""
    from orchestrator.build import resolve_fmus
    from orchestrator.scenario import load_scenario
    from orchestrator.ssp import export_ssp

    p = _study(tmp_path, SWEEP)
    sc = load_scenario(tmp_path / "base.toml")
    export_ssp(sc, tmp_path / "base.ssp", paths=resolve_fmus(sc, fmu_dir))
    q = tmp_path / "ssp_study.toml"
    q.write_text(SWEEP.replace('base = "base.toml"', 'base = "base.ssp"'))
    a = run_study(p, tmp_path / "toml", build_dir=fmu_dir, progress=False)
    b = run_study(q, tmp_path / "ssp", jobs=2, progress=False)
    assert [r["status"] for r in b.rows] == ["completed"] * 3, b.failures
    for x, y in zip(a.rows, b.rows):
        assert (x["catenary.speed"], x["pantograph.std_N"], x["pantograph.max_N"]) == \
            (y["catenary.speed"], y["pantograph.std_N"], y["pantograph.max_N"])


@pytest.mark.slow
def test_local_workers_fork_only_a_single_threaded_client():
    """Local workers are forked from a client that runs one thread (a consistent copy, no
    imports to repeat) and spawned from one that runs more."""
    code = ("import threading\nfrom orchestrator.study.execute import start_method\nprint(start_method())\n"
            "e = threading.Event()\nt = threading.Thread(target=e.wait)\nt.start()\nprint(start_method())\ne.set()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.split() == ["fork", "spawn"], done.stderr


def test_a_study_too_large_is_refused_before_any_case_is_made(tmp_path, fmu_dir, monkeypatch):
    """The cases are counted from the lengths of the varied lists: a grid of 1e8 is refused
    without the grid (or any case) being made, and so is a range of 1e308 values."""
    from orchestrator.study import spec
    monkeypatch.setattr(spec.Study, "points", lambda self: pytest.fail("the grid was made"))
    monkeypatch.setattr(spec.Study, "cases", lambda self: pytest.fail("the cases were made"))
    grid = "".join(f'[[vary]]\nname = "{n}"\nrange = {{ start = 1, stop = 100, step = 1 }}\n'
                   for n in ("catenary.T", "catenary.k", "pantograph.F_static", "pantograph.k_h"))
    with pytest.raises(StudyError, match=r"100000000 cases \(100 catenary.T x 100 catenary.k x 100 "
                                         r"pantograph.F_static x 100 pantograph.k_h\): at most 100000"):
        load_study(_study(tmp_path, 'base = "base.toml"\n' + grid))
    tiny = '[[vary]]\nname = "catenary.speed"\nrange = { start = 250, stop = 300, step = 5e-324 }\n'
    with pytest.raises(StudyError, match="has more than 1e308 values: at most 100000"):
        load_study(_study(tmp_path, 'base = "base.toml"\n' + tiny))


@pytest.mark.parametrize("expr, message", [
    ("10**10**10", "overflows"), ("2**2**2**2**2", "overflows"), ("1e308 * 10", "is inf"),
    ("+".join(["1"] * 5001), "the expression has 10001 characters: at most 500"),
    ("(" * 240 + "1" + ")" * 240, "is not an expression"),
], ids=["tower", "2^2^2^2^2", "inf", "5001 terms", "nested"])
def test_derived_expressions_are_bounded(tmp_path, fmu_dir, expr, message):
    """Powers are taken in floating point (an integer tower would never end), results must be
    finite, and an expression is at most MAX_EXPRESSION characters; exact integer powers
    stay integers."""
    from orchestrator.study.spec import _evaluate
    text = f'base = "base.toml"\n[derived]\n"catenary.F_mean" = "{expr}"\n'
    with pytest.raises(StudyError, match=message):
        load_study(_study(tmp_path, text)).cases()
    assert _evaluate("2**10", {}, "x") == 1024 and isinstance(_evaluate("2**10", {}, "x"), int)
    assert _evaluate("2**0.5", {}, "x") == pytest.approx(2 ** 0.5)


def test_a_parameter_in_a_unit_the_converter_does_not_know_is_varied_in_its_own_unit(tmp_path, fmu_dir):
    """catenary.k is in N/m2: values without a unit are in it, as the FMU takes them."""
    st = load_study(_study(tmp_path, 'base = "base.toml"\n[[vary]]\nname = "catenary.k"\nvalues = [30000.0, 40000.0]\n'))
    assert [c.values["catenary.k"] for c in st.cases()] == [30000.0, 40000.0]


def test_a_large_study_shows_its_preparation(tmp_path, fmu_dir, monkeypatch, capsys):
    """The cases are counted without being made, and their preparation (the check against the
    FMUs, the tasks and the keys) shows its progress; every case gets its own key."""
    from orchestrator.build import resolve_fmus
    from orchestrator.study import runner
    st = load_study(_study(tmp_path, RANDOM.replace("n = 5", "n = 7")))
    grid = load_study(_study(tmp_path, SWEEP))
    assert len(st) == len(st.cases()) == 7 and len(grid) == len(grid.cases()) == 3
    monkeypatch.setattr(runner, "PREPARATION_BAR", 5)
    cases, tasks, keys = runner._prepare(st, resolve_fmus(st.base, fmu_dir), {}, True)
    assert "preparing" in capsys.readouterr().err and len(set(keys)) == len(tasks) == len(cases) == 7
    runner._prepare(grid, resolve_fmus(grid.base, fmu_dir), {}, True)
    assert "preparing" not in capsys.readouterr().err  # fewer cases than PREPARATION_BAR
