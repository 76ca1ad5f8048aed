"""A study outlives its workers and ends them: a worker killed mid-case costs only that case
(run once more, then reported failed), a signalled client ends its workers and keeps the
finished cases, and Ctrl-C on a Dask LocalCluster shows pcosim's lines only."""
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.study.execute import _died, _init_worker
from orchestrator.study.workers import RUNS_PER_CASE, LocalWorkers
from tests.master.test_study import _study, _table


def _dying(task, blobs):
    """A task that kills its worker: always ('always'), or on its first run only ('once',
    which leaves a marker file for the second)."""
    marker = Path(task["marker"])
    if task["kind"] == "always" or (task["kind"] == "once" and not marker.exists()):
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return {"index": task["index"], "pid": os.getpid()}


def test_a_killed_worker_costs_only_its_case(tmp_path):
    """Four tasks on two workers, one killing its worker at every run, one at its first run
    only: the first is reported failed after RUNS_PER_CASE runs, naming the signal; the other
    three give their outcomes; dead workers are replaced (the pool still has two)."""
    kinds = ["fine", "always", "once", "fine"]
    tasks = [{"index": i, "kind": k, "marker": str(tmp_path / f"m{i}")} for i, k in enumerate(kinds)]
    pool = LocalWorkers(2, multiprocessing.get_context("fork"), _init_worker, (str(tmp_path),))
    try:
        first = pool.pids()
        out = {o["index"]: o for o in pool.map_unordered(_dying, tasks, _died)}
        assert len(pool.pids()) == 2 and pool.pids() != first
    finally:
        pool.close(10.0, now=True)
    assert sorted(out) == [0, 1, 2, 3]
    assert out[1]["status"] == "failed"
    assert out[1]["message"] == f"its worker process was ended by SIGKILL, in each of its {RUNS_PER_CASE} runs"
    assert all("pid" in out[i] for i in (0, 2, 3))


def _children(pid: int) -> set[int]:
    try:
        return {int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()}
    except OSError:
        return set()


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _wait(cond, what: str, timeout: float = 300.0):
    deadline = time.monotonic() + timeout
    while not cond():  # polling for a state, not a fixed wait
        assert time.monotonic() < deadline, f"not within {timeout} s: {what}"
        time.sleep(0.05)


def _start(tmp_path, fmu_dir, values: str, *extra):
    """The study command in a session of its own, its temporary files in tmp_path/tmp."""
    p = _study(tmp_path, f'base = "base.toml"\n[[vary]]\nname = "run.stop_time"\nvalues = [{values}]\n')
    out = tmp_path / "out"
    (tmp_path / "tmp").mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.apps.cli", "study", str(p), "--out", str(out),
                             "--build-dir", str(fmu_dir), "--no-progress", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=dict(os.environ, TMPDIR=str(tmp_path / "tmp")))
    return proc, out


def _first_case_done(out: Path) -> bool:
    return (out / "cases").is_dir() and any((c / "summary.json").exists() for c in (out / "cases").iterdir())


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads worker processes from /proc")
def test_a_worker_killed_by_another_program_reruns_its_case(tmp_path, fmu_dir):
    """SIGKILL to one of `--jobs 2` workers while both hold one of the two long cases: every
    case completes, exit 0, and the killed worker's case ran on a process that was not there
    at the start."""
    proc, out = _start(tmp_path, fmu_dir, "20.0, 20.0, 1.0", "--jobs", "2")
    try:
        _wait(lambda: len(_children(proc.pid)) >= 2 or proc.poll() is not None, "two workers")
        workers = _children(proc.pid)
        # each running case has a temporary folder in the executor's: both workers in one
        _wait(lambda: len(list(tmp_path.glob("tmp/pcosim-blobs-*/tmp*"))) == 2 or proc.poll() is not None,
              "both workers running a case")
        assert proc.poll() is None, proc.communicate()
        os.kill(min(workers), signal.SIGKILL)
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    rows = _table(out)
    assert [r["status"] for r in rows] == ["completed"] * 3
    ran_on = {int(json.loads((out / "cases" / r["key"] / "summary.json").read_text())["study_case"]["worker"]
                  .rsplit(":", 1)[1]) for r in rows}
    assert ran_on - workers, (ran_on, workers)  # a replacement worker ran the killed one's case


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads worker processes from /proc")
def test_sigterm_to_the_client_ends_its_workers(tmp_path, fmu_dir):
    """SIGTERM to the client alone (not its process group) once a case has finished: exit 143,
    the finished case kept, no traceback, and both workers gone."""
    proc, out = _start(tmp_path, fmu_dir, "1.0, 1.5, 400.0, 400.0, 400.0", "--jobs", "2")
    try:
        _wait(lambda: _first_case_done(out) or proc.poll() is not None, "a finished case")
        workers = _children(proc.pid)
        assert len(workers) == 2
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=300)
        _wait(lambda: not any(_alive(w) for w in workers), "the workers ended", 60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "the finished ones kept" in err
    assert "completed" in [r["status"] for r in _table(out)]


def test_ctrl_c_on_a_dask_local_cluster_shows_pcosim_lines_only(tmp_path, fmu_dir):
    """SIGINT to the whole process group (Ctrl-C in a terminal) with `--dask-local 2` once a
    case has finished: exit 130, and every line on stderr is pcosim's (no Dask log lines, no
    worker tracebacks)."""
    proc, out = _start(tmp_path, fmu_dir, "1.0, 400.0, 400.0, 400.0", "--dask-local", "2")
    try:
        _wait(lambda: _first_case_done(out) or proc.poll() is not None, "a finished case")
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert err.strip() and all(line.startswith("pcosim: ") for line in err.splitlines()), err
    assert "completed" in [r["status"] for r in _table(out)]


def test_ctrl_c_on_local_processes_keeps_the_finished_cases(tmp_path, fmu_dir):
    """SIGINT to the command's whole process group (what Ctrl-C in a terminal does: the
    client and its 2 worker processes) once a case has finished: exit 130, no traceback, the
    finished case kept, the cases not started marked 'not run'."""
    proc, out = _start(tmp_path, fmu_dir, "1.0, 1.5, 400.0, 400.0, 400.0, 400.0", "--jobs", "2")
    try:
        _wait(lambda: _first_case_done(out) or proc.poll() is not None, "a finished case")
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "the finished ones kept" in err
    status = [r["status"] for r in _table(out)]
    assert "completed" in status[:2] and status.count("not run") >= 3  # the first to finish: either short case
    assert set(status) <= {"completed", "interrupted", "not run"}
