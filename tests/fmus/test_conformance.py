"""FMI 2.0 conformance of the built FMUs, driven as an importing tool drives them: fmpy's
low-level API (``FMU2Slave`` and the bare FMI functions), one call sequence per fresh
process (``conformance_driver.py``).

Every legal and illegal sequence asserts the status of each call and what the FMU logs for
a refused one. Each process must exit with status 0 (no signal, no glibc abort), and no
Python object of the model class may be left alive once every instance is freed. The life
cycle is repeated over varied heap layouts: environment size, allocator, objects allocated
and import order before the FMU loads, extraction folder. A fault of the FMU library at
process exit shows only in some layouts and with some thread timings, so one life cycle
also runs under valgrind (when it is installed), which reports it every time. More layouts,
and more sequences under valgrind, are marked slow.

pythonfmu 0.7's wrapper turns every Python exception into fmi2Fatal and a ``do_step``
returning False into fmi2Discard, and has no path to fmi2Error (fmus/pcosim_fmu_support.py).
So a refused step is fmi2Discard and any other refused call is fmi2Fatal. The instance
survives both: later calls work or are refused again, and it can still be freed.

The selected cases' processes run concurrently, one per core, when the first test needs
them; each test then checks its own case.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
DRIVER = Path(__file__).with_name("conformance_driver.py")
TIMEOUT = 300.0  # seconds for one process (the ASM2 fit, a loaded machine)
H = 1e-3  # communication step [s]

#: what the sequences need of each FMU: an input with a good value, an output, a Real
#: parameter (set to NaN to be refused when initialisation ends), an Integer and a String
#: parameter (None: the FMU has none), whether every step must be as long as the first
FMUS = {
    "Pantograph3Mass": dict(inp="z_wire", good=5.3, unit="m", out="F_contact", real="F_static",
                            integer="input_interpolation", string=None),
    "Pantograph2Mass": dict(inp="z_wire", good=5.3, unit="m", out="F_contact", real="F_static",
                            integer="input_interpolation", string=None),
    "CatenaryASM2": dict(inp="F_contact_1", good=150.0, unit="N", out="z_wire_1", real="T",
                         integer="n_pantographs", string="z0_harmonics"),
    "CatenaryFE": dict(inp="F_contact_1", good=150.0, unit="N", out="z_wire_1", real="x_start",
                       integer="n_pantographs", string="design"),
}

START = [(["instantiate"], OK), (["setup", 0.0], OK), (["enter"], OK), (["exit"], OK)]
END = [(["terminate"], OK), (["free"], None)]
FAILED = "the instance failed"


# --- the sequences: (call, status[, logged text[, value check]]) --------------------------------

def life_cycle(f):
    return START + [(["steps", 10, H], OK), (["get", f["out"]], OK)] + END


def refused_parameter(f):
    """A parameter refused when initialisation ends; then the calls a tool makes anyway,
    and fmi2Reset to start again."""
    p = f["real"]
    return [(["instantiate"], OK), (["setup", 0.0], OK), (["enter"], OK),
            (["set", p, "nan"], OK),
            (["exit"], FATAL, f"parameter '{p}' must be a finite number (got nan)"),
            (["gc"], None),  # what a release too many left unreferenced goes now
            (["step", 0.0, H], DISCARD, FAILED),
            (["get", f["out"]], OK),
            (["step", 0.0, H], DISCARD, FAILED),
            (["terminate"], OK),
            (["reset"], OK),
            (["setup", 0.0], OK), (["enter"], OK), (["exit"], OK),
            (["step", 0.0, H], OK)] + END


def refused_steps(f):
    """Steps refused for their size or their inputs, each leaving the instance as it was."""
    i, u = f["inp"], f["unit"]
    seq = START + [
        (["step", 0.0, 0.0], DISCARD, "step size must be finite and > 0 s (got 0.0)"),
        (["step", 0.0, -H], DISCARD, "step size must be finite and > 0 s (got -0.001)"),
        (["step", 0.0, "nan"], DISCARD, "step size must be finite and > 0 s (got nan)"),
        (["step", 0.0, "inf"], DISCARD, "step size must be finite and > 0 s (got inf)"),
        (["step", 0.0, H], OK)]
    seq += [(["step", H, 2 * H], OK), (["lastsuccess"], OK, None, lambda t: t == pytest.approx(3 * H)),
            (["step", 3 * H, H], OK)]  # every FMU here takes steps of any size
    t = 4 * H
    return seq + [
        (["set", i, "nan"], OK),
        (["get", f["out"]], OK),
        (["step", t, H], DISCARD, f"input '{i}' = nan {u} is not finite"),
        (["set", i, 1e300], OK),
        (["step", t, H], DISCARD, f"input '{i}' = 1e+300 {u} is beyond \u00b11e+06 {u}"),
        (["set", i, "-inf"], OK),
        (["step", t, H], DISCARD, f"input '{i}' = -inf {u} is not finite"),
        (["set", i, f["good"]], OK),
        (["step", t, H], OK),
        (["get", f["out"]], OK)] + END


def communication_points(f):
    """The first step from the start time, each from where the last ended, except after
    fmi2SetFMUstate (from where the state was saved)."""
    t0 = 0.5
    t1 = t0 + H
    t2 = t1 + H
    return [(["instantiate"], OK), (["setup", t0], OK), (["enter"], OK), (["exit"], OK),
            (["step", 0.0, H], DISCARD, "t = 0.0 s does not continue from the start time, t = 0.5 s"),
            (["step", t0, H], OK),
            (["step", t1 + H, H], DISCARD, "does not continue from the end of the last step"),  # ahead
            (["step", t0, H], DISCARD, "does not continue from the end of the last step"),  # back
            (["step", t1, H], OK),
            (["getstate", 0], OK),
            (["step", t2, H], OK), (["step", t2 + H, H], OK),
            (["setstate", 0], OK),
            (["step", t2 + 2 * H, H], DISCARD, "does not continue from the end of the last step"),
            (["step", t2, H], OK),
            (["freestate", 0], OK),
            (["getstate", 1], OK),
            (["serialsize", 1], OK, None, lambda n: n == 0),  # canSerializeFMUstate = false
            (["freestate", 1], OK)] + END


def wrong_states(f):
    """Calls the FMI state machine does not allow where they are made, and variables that
    cannot be set once initialisation has ended."""
    not_yet, in_init = "the instance is not initialised yet", "the instance is in initialisation mode"
    done = "the instance is initialised already"
    out, p, n = f["out"], f["real"], f["integer"]
    seq = [(["instantiate"], OK),
           (["step", 0.0, H], DISCARD, not_yet),
           (["exit"], FATAL, not_yet),
           (["gc"], None),
           (["get", out], OK),
           (["setup", 0.0], OK), (["enter"], OK),
           (["setup", 0.0], FATAL, in_init),
           (["enter"], FATAL, in_init),
           (["step", 0.0, H], DISCARD, in_init),
           (["exit"], OK),
           (["exit"], FATAL, done), (["enter"], FATAL, done), (["setup", 0.0], FATAL, done),
           (["set", out, 1.0], FATAL, f"'{out}' is an output: only inputs and parameters can be set"),
           (["get", out], OK, None, lambda v: v != 1.0),
           (["set", p, 1.0], FATAL, f"parameter '{p}' is fixed"),
           (["set", n, 1], FATAL, f"parameter '{n}' is fixed"),
           (["set_as", "Real", n, 1.0], FATAL, f"'{n}' (value reference"),
           (["set_as", "Real", 9999, 1.0], FATAL, "value reference 9999 is not a variable")]
    if f["string"]:
        seq += [(["set", f["string"], "x"], FATAL, f"parameter '{f['string']}' is fixed")]
    return seq + [
        (["set", f["inp"], f["good"]], OK),
        (["step", 0.0, H], OK),
        (["terminate"], OK),
        (["step", H, H], DISCARD, "the instance is terminated"),
        (["set", f["inp"], f["good"]], FATAL, "the instance is terminated"),
        (["get", out], OK),
        (["terminate"], OK),
        (["free"], None)]


def instances_independent(f):
    """One instance refused, another of the same FMU in the same process runs on."""
    return [(["a.instantiate"], OK), (["b.instantiate"], OK),
            (["a.setup", 0.0], OK), (["a.enter"], OK), (["a.set", f["real"], "nan"], OK),
            (["a.exit"], FATAL, f"parameter '{f['real']}'"),
            (["gc"], None),
            (["b.setup", 0.0], OK), (["b.enter"], OK), (["b.exit"], OK),
            (["b.steps", 5, H], OK),
            (["a.step", 0.0, H], DISCARD, FAILED),
            (["a.free"], None),
            (["gc"], None),
            (["b.steps", 5, H], OK),
            (["b.terminate"], OK), (["b.free"], None)]


def model_failure_rolled_back(f):
    """A step the model fails part-way (the contact point leaves the line): refused, and so
    is every later step, until a state saved before is restored."""
    return [(["instantiate"], OK), (["setup", 0.0], OK), (["enter"], OK),
            (["set", "x_start", 1949.85], OK),  # 0.15 m before the end of the 1950 m line
            (["exit"], OK),
            (["getstate", 0], OK),
            (["step", 0.0, H], OK),
            (["step", H, H], DISCARD, "has left the line"),
            (["step", H, H], DISCARD, FAILED),
            (["get", "w_1"], OK),
            (["setstate", 0], OK),
            (["step", 0.0, H], OK),
            (["freestate", 0], OK)] + END


SEQUENCES = {fn.__name__: fn for fn in (life_cycle, refused_parameter, refused_steps, communication_points,
                                         wrong_states, instances_independent)}
EXTRA = {"CatenaryFE": {"model_failure_rolled_back": model_failure_rolled_back}}


def _sequence(fmu: str, name: str):
    return {**SEQUENCES, **EXTRA.get(fmu, {})}[name](FMUS[fmu])


# --- heap layouts --------------------------------------------------------------------------------

#: names of the folders each FMU is extracted into (their length moves the heap too)
FOLDERS = ("u", "u" * 23, "u" * 47)


def layout(k: int) -> dict:
    """The k-th heap layout: environment size, allocator, objects allocated and import order
    before the FMU loads, extraction folder."""
    return dict(pad=(k * 613) % 4000, malloc=k % 2 == 1, jitter=(k * 37) % 300 + 1 if k % 3 == 2 else 0,
                numpy_first=k % 4 == 3, folder=k % len(FOLDERS))


LAYOUTS = {"Pantograph3Mass": 3, "Pantograph2Mass": 1, "CatenaryASM2": 1, "CatenaryFE": 1}  # default suite
ALL_LAYOUTS = {"Pantograph3Mass": 46, "Pantograph2Mass": 42, "CatenaryASM2": 42, "CatenaryFE": 42}  # the rest slow


#: sequences also run under valgrind: in the default suite, then marked slow (CatenaryASM2's
#: fit takes minutes under valgrind; its wrapper and support code are those of the others)
VALGRIND = [("Pantograph3Mass", "life_cycle")]
SLOW_VALGRIND = [("Pantograph3Mass", "refused_parameter"), ("Pantograph3Mass", "wrong_states"),
                 ("Pantograph3Mass", "instances_independent"), ("Pantograph2Mass", "life_cycle"),
                 ("CatenaryFE", "life_cycle"), ("CatenaryFE", "model_failure_rolled_back")]


def _cases():
    """(FMU, sequence, heap layout or None, None or "valgrind") of every test."""
    slow = pytest.mark.slow
    out = []
    for fmu in FMUS:
        for name in {**SEQUENCES, **EXTRA.get(fmu, {})}:
            out.append(pytest.param((fmu, name, None, None), id=f"{fmu}-{name}"))
        for k in range(ALL_LAYOUTS[fmu]):
            out.append(pytest.param((fmu, "life_cycle", k, None), id=f"{fmu}-life_cycle-layout{k}",
                                    marks=[slow] if k >= LAYOUTS[fmu] else []))
    for fmu, name in VALGRIND + SLOW_VALGRIND:
        out.append(pytest.param((fmu, name, None, "valgrind"), id=f"{fmu}-{name}-valgrind",
                                marks=[slow] if (fmu, name) in SLOW_VALGRIND else []))
    return out


# --- running the driver --------------------------------------------------------------------------

def _command(fmu_path: Path, folders, calls, k: int | None, prefix=()):
    """The driver's command line and environment for ``calls`` on the FMU extracted into
    ``folders`` (one per name in FOLDERS), in heap layout ``k`` (None: the plain one)."""
    lay = layout(k) if k is not None else None
    unzip = folders[lay["folder"] if lay else 0]
    args = [*prefix, sys.executable, str(DRIVER), str(fmu_path), json.dumps(calls), "--unzip", str(unzip)]
    env = {key: v for key, v in os.environ.items() if key not in ("PYTHONMALLOC", "PCOSIM_HEAP_PAD")}
    if lay:
        env["PCOSIM_HEAP_PAD"] = "x" * lay["pad"]
        if lay["malloc"]:
            env["PYTHONMALLOC"] = "malloc"
        if lay["jitter"]:
            args += ["--heap-jitter", str(lay["jitter"])]
        if lay["numpy_first"]:
            args.append("--numpy-first")
    return args, env


def _run(args, env, timeout=TIMEOUT):
    try:
        p = subprocess.run(args, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        return None, exc.stdout or "", exc.stderr or ""
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def unzipped(fmu_dir, tmp_path_factory):
    """Each FMU extracted once into each folder of FOLDERS: {name: [folder, ...]}."""
    from fmpy import extract
    root = tmp_path_factory.mktemp("unzipped")
    return {n: [Path(extract(str(fmu_dir / f"{n}.fmu"), str(root / n / f))) for f in FOLDERS] for n in FMUS}


VALGRIND_ARGS = ("valgrind", "--undef-value-errors=no", "--error-limit=no", "--num-callers=30")


@pytest.fixture(scope="module")
def outcomes(request, fmu_dir, unzipped, tmp_path_factory):
    """(exit status, stdout, stderr, valgrind's log or None) of every selected case, one
    process per core, the longest first."""
    cases = {item.callspec.params["case"] for item in request.session.items
             if getattr(item, "module", None) is sys.modules[__name__] and hasattr(item, "callspec")
             and "case" in item.callspec.params}
    has_valgrind = shutil.which("valgrind") is not None
    logs = tmp_path_factory.mktemp("valgrind")

    def one(case):
        fmu, name, k, tool = case
        calls = [c[0] for c in _sequence(fmu, name)]
        if tool is None:
            return (*_run(*_command(fmu_dir / f"{fmu}.fmu", unzipped[fmu], calls, None if k is None else k)), None)
        log = logs / f"{fmu}-{name}.log"
        args, env = _command(fmu_dir / f"{fmu}.fmu", unzipped[fmu], calls, None,
                             prefix=(*VALGRIND_ARGS, f"--log-file={log}"))
        env["PYTHONMALLOC"] = "malloc"  # every Python object a block of its own that valgrind tracks
        rc, out, err = _run(args, env, timeout=1200.0)
        return rc, out, err, log.read_text() if log.exists() else ""

    order = sorted((c for c in cases if c[3] is None or has_valgrind), key=lambda c: (c[3] is None, str(c)))
    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as ex:
        futures = {case: ex.submit(one, case) for case in order}
    return {case: f.result() for case, f in futures.items()}


def _records(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def _exit_text(rc) -> str:
    if rc is None:
        return f"did not end within {TIMEOUT:g} s"
    if rc < 0:
        return f"was killed by {signal.Signals(-rc).name}"
    return f"ended with status {rc}"


def check(sequence, rc, out, err) -> None:
    """Each call's status and logged reason as the sequence expects; exit status 0; no
    instance's Python object left alive."""
    records = _records(out)
    end = records.pop() if records and records[-1].get("end") else None
    rows, problems = [], []
    for i, (call, status, *more) in enumerate(sequence):
        got = records[i] if i < len(records) else None
        text = None if got is None else got.get("status")
        mark = ""
        if got is None:
            mark = "  <- not reached"
        elif text != status:
            mark = f"  <- expected {status}"
        elif more and more[0] and not any(more[0] in m for s, m in got.get("log", []) if s >= ERROR):
            mark = f"  <- no logged error containing {more[0]!r}"
        elif len(more) > 1 and not more[1](got["value"]):
            mark = f"  <- unexpected value {got['value']!r}"
        if mark:
            problems.append(i)
        log = "" if got is None else "; ".join(m for _, m in got.get("log", []))[:200]
        rows.append(f"{i:3d} {json.dumps(call):45s} {text!s:5s}{mark}  {log}")
    table = "\n".join(rows)
    assert not problems and len(records) == len(sequence), f"statuses:\n{table}"
    assert rc == 0, f"the driver process {_exit_text(rc)}\n{table}\nstderr:\n{err[-3000:]}"
    assert end is not None and end["live"] == 0, f"instances left alive after free: {end}\n{table}"


#: valgrind's false alarm in the dynamic loader (SSE2 strncmp reading past an rpath string)
_LOADER_ALARM = re.compile(r"strncmp.*\n(.*\n)*?.*is_dst \(dl-load\.c")


def memory_errors(log: str) -> list[str]:
    """valgrind's reports of invalid reads, writes and frees, and fatal signals, except the
    loader's false alarm."""
    blocks = re.split(r"\n==\d+== \n", log)
    found = [b for b in blocks if re.search(r"==\d+== (Invalid (read|write|free)|Mismatched free|"
                                            r"Process terminating)", b)]
    return [b for b in found if not _LOADER_ALARM.search(b)]


@pytest.mark.parametrize("case", _cases())
def test_call_sequence(outcomes, case):
    """Under valgrind every use of a released object, and the library's write to freed
    memory at exit, is reported whatever the heap layout: the faults that otherwise show
    only in some layouts."""
    fmu, name, _, tool = case
    if tool == "valgrind" and shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    rc, out, err, log = outcomes[case]
    check(_sequence(fmu, name), rc, out, err)
    if tool == "valgrind":
        errors = memory_errors(log)
        assert not errors, f"valgrind reports {len(errors)} memory errors, the first:\n{errors[0][:4000]}"
