"""What a run costs besides its stepping: what it imports, where the companion runs of the
error estimate and the figures are made, and the timing the summary reports."""
import json
import subprocess
import sys

import numpy as np
import pytest

from orchestrator import companions as companions_module
from orchestrator import forking
from orchestrator.figure_jobs import FigureJobs
from orchestrator.output import OutputError, OutputFolder, write_csv
from orchestrator.plots import pixel_envelope
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

from tests.helpers import REPO_ROOT

SINGLE = SCENARIO_DIR / "asm2_single.toml"
PHASES = ("before_s", "setup_s", "stepping_s", "error_estimate_s", "evaluation_s", "writing_s")


def _python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=REPO_ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_command_line_and_the_model_packages_load_no_heavy_library():
    """Building the command line's parser (all of ``pcosim --help``) and importing the model
    packages with the names it uses loads neither scipy, matplotlib nor fmpy."""
    out = _python("import sys, catenary_model, pantograph_model\n"
                  "from catenary_model.analytic import SEED_ASM2\n"
                  "from catenary_model.fe import PRESETS, DEFAULT_MESH_SIZE\n"
                  "from orchestrator.apps.cli import build_parser\n"
                  "build_parser().format_help()\n"
                  "print([m for m in ('scipy', 'matplotlib', 'fmpy') if m in sys.modules])")
    assert out == "[]"


def test_lazy_names_are_there_and_unknown_ones_are_attribute_errors():
    import catenary_model as cm
    import catenary_model.fe as fe
    assert "FEDynamics" in dir(cm) and "load_design" in dir(fe)
    assert cm.fe is fe and cm.FEModel is fe.FEModel
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        cm.nothing


@pytest.mark.parametrize("native", [True, False], ids=["native", "pythonfmu"])
def test_an_asm2_run_loads_no_scipy(native):
    """A run of asm2_single (6 s: the closed form needs 4 spans in the window) with the native
    FMUs (exported first) or with the pythonfmu ones, which run in this process, its
    statistics, error estimate and closed-form check included, never imports scipy."""
    from orchestrator.native import native_scenario
    if native:
        native_scenario(load_scenario(SINGLE))  # exported into the session's cache here
    swap = "native_scenario" if native else ""
    out = _python("import sys\n"
                  "from orchestrator.native import native_scenario\n"
                  "from orchestrator.run import run_scenario\n"
                  "from orchestrator.scenario import load_scenario\n"
                  f"sc = {swap}(load_scenario({str(SINGLE)!r})).with_run(stop_time=6.0)\n"
                  "sc = sc.with_evaluation(start=2.0)\n"
                  "r = run_scenario(sc, progress=False, write_plots=False)\n"
                  "assert r.summary['closed_form']['applies'] and 'error_estimate' in r.summary, r.summary\n"
                  "print([m for m in sys.modules if m.split('.')[0] == 'scipy'][:3])")
    assert out == "[]"


def test_pixel_envelope_keeps_each_columns_extremes():
    x = np.linspace(0.0, 1.0, 10_001)
    y = np.sin(40 * x) + np.random.default_rng(0).normal(scale=0.1, size=x.size)
    assert pixel_envelope(x[:400], y[:400], 100)[1] is not None and pixel_envelope(x[:400], y[:400], 100)[0].size == 400
    xe, ye = pixel_envelope(x, y, 500)
    assert xe.size == 2 * 500 + 10_001 % 500 and np.all(np.diff(xe) >= 0)
    per = x.size // 500
    for c in (0, 137, 499):
        col = y[c * per:(c + 1) * per]
        assert {col.min(), col.max()} == set(ye[2 * c:2 * c + 2])
    assert ye.max() == y.max() and ye.min() == y.min()


def test_write_csv_writes_what_numpy_savetxt_writes(tmp_path):
    cols = [np.arange(50_001) * 0.004] + [np.random.default_rng(k).normal(size=50_001) * 100 for k in range(3)]
    write_csv(tmp_path / "a.csv", ["time", "a", "b", "c"], cols)
    np.savetxt(tmp_path / "b.csv", np.column_stack(cols), delimiter=",", header="time,a,b,c", comments="",
               fmt="%.10g")
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def _disk_full(path):
    raise OSError(28, "No space left on device")


def _a_bug(path):
    raise ZeroDivisionError("in the figure")


def _figure_failures(tmp_path) -> list[str]:
    """The two failures of a figure, through an output folder: an OSError (a full disk) is an
    OutputError naming the figure; anything else (a bug) is an error that says so."""
    jobs = FigureJobs(["f.png"])
    seen = []
    try:
        for fn, error, match in ((_disk_full, OutputError, r"cannot write '.*f\.png': No space left on device"),
                                 (_a_bug, (RuntimeError, ZeroDivisionError), r"the figure f\.png could not be drawn"
                                                                             r"|in the figure")):
            with OutputFolder(tmp_path / fn.__name__) as folder:
                with pytest.raises(error, match=match) as exc:
                    folder.add("f.png", lambda path: jobs.draw("f.png", fn, path))
                    folder.settle(jobs.wait)
                seen.append(type(exc.value).__name__)
            jobs.close()
            jobs = FigureJobs(["f.png"])
        return seen + [str(jobs.beside)]
    finally:
        jobs.close()


def test_a_figure_that_cannot_be_written_is_an_output_error_naming_it(tmp_path):
    """Drawn here (a process with threads, as a pytest-xdist worker, forks no helper) and by
    a helper (a fresh process with one thread)."""
    here = _figure_failures(tmp_path / "here")
    beside = _python("import sys, pathlib, tempfile\n"
                     "from tests.master.test_run_cost import _figure_failures\n"
                     "print(_figure_failures(pathlib.Path(tempfile.mkdtemp())))")
    assert beside == "['OutputError', 'RuntimeError', 'True']"
    assert here[:1] == ["OutputError"] and here[1] in ("RuntimeError", "ZeroDivisionError")


def _estimate(summary):
    return summary["error_estimate"], summary["pantographs"]["pantograph"]["error_estimate"]


@pytest.fixture(scope="module")
def short_single():
    return load_scenario(SINGLE).with_run(stop_time=6.0).with_evaluation(start=2.0)


def test_the_command_line_run_forks_its_companions_draws_beside_and_reports_its_time(tmp_path, fmu_dir,
                                                                                       short_single):
    """``pcosim run`` (one thread): the companion runs in a forked copy, the figures by
    helpers; the summary's timing adds up and its real-time factors are the simulated time
    over the stepping's and the whole run's; the console says it; the estimate is the one
    the companions give when run here, one after the other, or each in a fresh process."""
    scenario = tmp_path / "s.toml"
    scenario.write_text(SINGLE.read_text().replace("stop_time = 20.0", "stop_time = 6.0")
                        .replace("start = 10.0", "start = 2.0"))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(scenario), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--no-progress"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    s = json.loads((out / "summary.json").read_text())
    tm = s["timing"]
    assert s["error_estimate"]["companion_mode"] == tm["companion_runs"] == "forked"
    assert s["error_estimate"]["companion_runs"] == companions_module.MODES["forked"]
    assert all(tm[k] >= 0 for k in PHASES) and sum(tm[k] for k in PHASES) <= tm["whole_run_s"] + 1e-6
    assert tm["stepping_s"] == s["wall_time_s"]
    assert tm["real_time_stepping"] == pytest.approx(6.0 / tm["stepping_s"], rel=1e-9)
    assert tm["real_time_whole_run"] == pytest.approx(6.0 / tm["whole_run_s"], rel=1e-9)
    assert "  time: whole run" in done.stdout and "error estimate" in done.stdout.splitlines()[-1]
    for name in ("contact_force.png", "closed_form.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    forked = _estimate(s)

    for mode, target, patch in (("here", forking, ("can_fork", lambda: False)),
                                ("fresh", companions_module, ("in_process_safe", lambda p: False))):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(target, *patch)
            r = run_scenario(short_single, build_dir=fmu_dir, progress=False, write_plots=False)
        info, est = _estimate(r.summary)
        assert info["companion_mode"] == mode
        assert {k: v for k, v in info.items() if not k.startswith("companion")} == \
            {k: v for k, v in forked[0].items() if not k.startswith("companion")}
        assert est == forked[1], mode
