"""Hostile input through the real command line, each case in a process of its own: exit 2,
one line naming the key or the path, no traceback, no hang, nothing written."""
import subprocess
import sys
import zipfile

import pytest

from orchestrator.build import REPO_ROOT

SINGLE = (REPO_ROOT / "scenarios" / "asm2_single.toml").read_text()


def _scenario(old: str, new: str) -> str:
    assert old in SINGLE
    return SINGLE.replace(old, new)


def _fmu_file(kind: str):
    def make(path):
        if kind == "not a zip":
            path.write_text("hello")
        else:
            with zipfile.ZipFile(path, "w") as z:
                z.writestr("modelDescription.xml" if kind == "bad xml" else "readme.txt", "<fmi")
    return make


SCENARIOS = [
    ("stop_time = 20.0 ", "stop_time = inf ", "[run] stop_time must be in (0, 86400] s (got inf)"),
    ("stop_time = 20.0 ", "stop_time = 1e12 ", "[run] stop_time must be in (0, 86400] s"),
    ("step = 0.004 ", "step = nan ", "[run] step must be in (0, stop_time] s (got nan)"),
    ("tolerance = 1e-9", "tolerance = 0", "[run] tolerance must be in (0, 1) (got 0)"),
    ("tolerance = 1e-9", "tolerance = nan", "[run] tolerance must be in (0, 1) (got nan)"),
    ("max_iterations = 20", "max_iterations = true", "[run] max_iterations must be an integer >= 1 (got True)"),
    ("[run]\n", "[[run]]\n", "'run' must be a table [run] (got list)"),
    ("lowpass_hz = 20.0", 'lowpass_hz = "twenty"', "[evaluation] lowpass_hz must be a finite number (got 'twenty')"),
    ("lowpass_hz = 20.0", "lowpass_hz = nan", "[evaluation] lowpass_hz must be a finite number (got nan)"),
    ("lowpass_hz = 20.0", "lowpass_hz = true", "[evaluation] lowpass_hz must be a finite number (got True)"),
    ("lowpass_hz = 20.0", "lowpass_hz = 1e-6", "[evaluation] lowpass_hz must be in [0.1, 10000] Hz (got 1e-06)"),
    ("start = 10.0 ", "start = -5.0 ", "[evaluation] start must be >= 0 s (got -5.0)"),
    ("start = 10.0 ", "start = 10.0\nend = 5.0\n", "[evaluation] end must be after start (10.0 s) (got 5.0)"),
    ('title = "ASM2', 'record = "x"\ntitle = "ASM2', "'record' must be an array (record = [...]) (got str)"),
]


@pytest.mark.parametrize("old,new,message", SCENARIOS, ids=[c[1].strip()[:30] for c in SCENARIOS])
def test_bad_scenarios(tmp_path, old, new, message):
    p = tmp_path / "s.toml"
    p.write_text(_scenario(old, new))
    _refused(tmp_path, ["run", str(p), "--out", str(tmp_path / "out"), "--no-progress"], message)


@pytest.mark.parametrize("kind,message", [("not a zip", "cannot be read: File is not a zip file"),
                                          ("no model description", "There is no item named 'modelDescription.xml'"),
                                          ("bad xml", "cannot be read")])
def test_bad_fmu_files(tmp_path, kind, message):
    fmu = tmp_path / "x.fmu"
    _fmu_file(kind)(fmu)
    p = tmp_path / "s.toml"
    p.write_text(_scenario('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"'))
    _refused(tmp_path, ["run", str(p), "--out", str(tmp_path / "out"), "--no-progress"], f"FMU file '{fmu}'")
    _refused(tmp_path, ["run", str(p), "--out", str(tmp_path / "out"), "--no-progress"], message)


def test_a_record_that_would_not_fit_in_memory_is_refused_with_its_size(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(_scenario("stop_time = 20.0 ", "stop_time = 86000.0 ").replace("step = 0.004 ", "step = 0.0001 "))
    _refused(tmp_path, ["run", str(p), "--out", str(tmp_path / "out"), "--no-progress"],
             "[run] the record of 860000001 samples of 3 variables and the time would take 25.6 GiB (limit 4 GiB): "
             "set record_every >= 7 or a shorter stop_time")


def test_toml_nested_too_deeply(tmp_path):
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    _refused(tmp_path, ["run", str(p), "--out", str(tmp_path / "out")], "is nested too deeply to be read")


def test_build_folder_under_a_file(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    _refused(tmp_path, ["build", "--dir", str(f / "x")], f"the FMU folder '{f / 'x'}' cannot be created")


def _refused(tmp_path, argv, message):
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", *argv], capture_output=True, text=True,
                          timeout=120, cwd=str(tmp_path))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert message in done.stderr, done.stderr
    assert not (tmp_path / "out" / "summary.json").exists()
