"""A run's files are written whole or not at all, by one run at a time: a failing write
leaves nothing of the new run behind, a second run on a folder in use is refused, and a
signal arriving while the files are written waits until they are."""
import fcntl
import json
import os
import resource
import signal
import subprocess
import sys

import numpy as np
import pytest

from orchestrator import run as run_module

from orchestrator.output import OutputError, OutputFolder
from orchestrator.run import run_scenario
from orchestrator.shipped import SCENARIO_DIR

SINGLE = SCENARIO_DIR / "asm2_single.toml"


def _cli(argv, **kw):
    return subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", *argv], capture_output=True, text=True,
                          timeout=300, **kw)


def _file_size_limit(size: int):
    """Files limited to ``size`` bytes (RLIMIT_FSIZE), as a full disk would refuse them."""
    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))
    return limit


@pytest.mark.slow
def test_a_write_that_fails_leaves_nothing_behind(tmp_path, fmu_dir):
    """Files limited to 1 MB, more than any file of the FMUs and less than the record of 200 s:
    one line naming the file and the cause, exit 2, no file of the run, no temporary one."""
    out = tmp_path / "out"
    done = _cli(["run", str(SINGLE), "--out", str(out), "--build-dir", str(fmu_dir), "--no-progress",
                 "--stop-time", "200"], preexec_fn=_file_size_limit(1_000_000))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert f"pcosim: error: cannot write '{out / 'results.csv'}': File too large" in done.stderr
    assert not out.exists()  # the run created the folder and wrote nothing in it


def test_an_fmu_that_cannot_be_unpacked(tmp_path, fmu_dir):
    """Files limited to 64 kB, less than the FMU's binary: the unpacking is refused by name."""
    done = _cli(["run", str(SINGLE), "--out", str(tmp_path / "out"), "--build-dir", str(fmu_dir)],
                preexec_fn=_file_size_limit(64_000))
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "cannot be unpacked into the temporary folder: File too large" in done.stderr


def test_a_failed_write_keeps_the_previous_run_whole(tmp_path, fmu_dir, monkeypatch):
    out = tmp_path / "out"
    first = run_scenario(SINGLE, out_dir=out, build_dir=fmu_dir, progress=False, write_plots=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def full(path, *a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_module, "write_csv", full)
    with pytest.raises(OutputError, match=r"cannot write '.*results\.csv': No space left on device"):
        run_scenario(SINGLE, out_dir=out, build_dir=fmu_dir, progress=False, write_plots=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert first.summary["status"] == "completed"


def test_a_second_run_on_a_folder_in_use_is_refused(tmp_path, fmu_dir):
    out = tmp_path / "out"
    out.mkdir()
    with OutputFolder(out):  # a run holding the folder (its lock is the folder's flock)
        done = _cli(["run", str(SINGLE), "--out", str(out), "--build-dir", str(fmu_dir), "--no-progress"])
        assert done.returncode == 2 and done.stderr.count("\n") == 1
        assert f"--out '{out}' is in use by another pcosim run: wait for it to end or give another folder" \
            in done.stderr
        assert list(out.iterdir()) == []
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # released when the holder ended
    finally:
        os.close(fd)


def test_a_signal_while_the_files_are_written_waits_for_them(tmp_path, fmu_dir, monkeypatch):
    """SIGINT arrives while the files are written (the CSV record), after the last step:
    every file is written whole, the summary says completed, and the signal is reported
    afterwards."""
    real = run_module.write_csv

    def interrupted(path, *args):
        os.kill(os.getpid(), signal.SIGINT)
        real(path, *args)

    monkeypatch.setattr(run_module, "write_csv", interrupted)
    out = tmp_path / "out"
    res = run_scenario(SINGLE, out_dir=out, build_dir=fmu_dir, progress=False)
    assert res.late_signal == signal.SIGINT and res.outcome.status == "completed"
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and set(s["files"]) == {p.name for p in out.iterdir()}
    t = np.load(out / "results.npz")["time"]
    csv = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert csv.shape[0] == t.size == s["steps"] + 1


def test_bad_input_touches_no_folder(tmp_path):
    """A scenario refused before the run creates no output folder."""
    p = tmp_path / "s.toml"
    p.write_text(SINGLE.read_text().replace("step = 0.004 ", "step = -1.0 "))
    done = _cli(["run", str(p), "--out", str(tmp_path / "out")])
    assert done.returncode == 2 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("scenario", ["asm2_single", pytest.param("asm2_double", marks=pytest.mark.slow)])
def test_two_runs_give_bit_identical_records(tmp_path, fmu_dir, scenario):
    """The same scenario run twice, each in a process of its own: every recorded array is
    bit for bit the same (the master keeps integer time and a fixed call order)."""
    arrays = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        done = _cli(["run", str(SCENARIO_DIR / f"{scenario}.toml"), "--out", str(out),
                     "--build-dir", str(fmu_dir), "--no-progress", "--stop-time", "4"])
        assert done.returncode == 0, done.stderr
        arrays.append(dict(np.load(out / "results.npz")))
    assert arrays[0].keys() == arrays[1].keys() and len(arrays[0]) >= 4
    for key in arrays[0]:
        assert arrays[0][key].tobytes() == arrays[1][key].tobytes(), key


def test_the_temporary_files_of_a_killed_run_are_removed_by_the_next(tmp_path):
    """A process killed (SIGKILL) while it writes its first file leaves that temporary file;
    the next run entering the folder removes it, and nothing else that is there."""
    out = tmp_path / "out"
    code = ("import os, signal, sys\n"
            "from orchestrator.output import OutputFolder\n"
            "def dies(path):\n"
            "    path.write_bytes(b'half a file')\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n"
            f"with OutputFolder({str(out)!r}) as f:\n"
            "    f.add('results.npz', dies)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120)
    assert done.returncode == -9
    (left,) = [p.name for p in out.iterdir()]
    assert left.startswith(".results.npz.partial-")
    (out / "notes.txt").write_text("mine")
    (out / ".results.npz.partial").write_text("not of pcosim's naming")
    with OutputFolder(out) as folder:
        folder.add("a.txt", lambda p: p.write_text("x"))
        folder.commit()
    assert sorted(p.name for p in out.iterdir()) == [".results.npz.partial", "a.txt", "notes.txt"]
