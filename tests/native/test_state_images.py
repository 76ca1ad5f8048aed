"""Native FMUs never trust a state image: random and structured damage, truncation and the
images of other FMUs are refused with fmi2Error and a logged reason, the instance unchanged;
what the checks let through steps without a memory error (valgrind, for a sample)."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _paths(native_pantographs, native_single):
    return [str(native_pantographs["Pantograph3Mass"]), str(native_pantographs["Pantograph2Mass"]),
            str(native_single.instance("catenary").fmu)]


def _fuzz(paths, *args, prefix=()):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([*prefix, sys.executable, "-m", "tests.native.state_images", *args, *paths],
                          capture_output=True, text=True, env=env, timeout=1800)
    assert done.returncode == 0, done.stderr[-4000:]  # a crash shows as a signal
    return {r["fmu"]: r for r in map(json.loads, done.stdout.splitlines())}, done.stderr


def test_damaged_images_are_refused_and_change_nothing(native_pantographs, native_single):
    """600 random images of 1-3 changed bytes per FMU, every field overwritten four ways with
    the checksum made right, 8 truncations and extensions, the other FMUs' images."""
    paths = _paths(native_pantographs, native_single)
    results, _ = _fuzz(paths, "2026", "600")
    assert set(results) == {"Pantograph3Mass", "Pantograph2Mass", "CatenaryASM2"}
    for name, r in results.items():
        c = r["counts"]
        for kind in ("random", "truncated", "foreign"):  # the checksum, size and GUID refuse these whole
            assert c[kind]["deserialise"] == c[kind]["tried"] > 0, (name, kind, c[kind])
        s = c["structured"]
        offsets = len(range(0, r["image_bytes"] - 3, 4)) - 2  # the checksum's own two words left out
        assert s["tried"] == 4 * offsets and s["set"] > 0, (name, s)


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("stride", [pytest.param(23, id="every-23rd-field"),
                                    pytest.param(1, id="every-field", marks=pytest.mark.slow)])
def test_images_the_checks_let_through_make_no_memory_error(native_pantographs, native_single, tmp_path, stride):
    """A sample of the structured images (every ``stride``-th field) and 10 random ones under
    valgrind: no invalid read or write."""
    from tests.fmus.test_conformance import VALGRIND_ARGS, memory_errors
    log = tmp_path / "valgrind.log"
    paths = [str(native_pantographs["Pantograph3Mass"]), str(native_single.instance("catenary").fmu)]
    _fuzz(paths, f"--stride={stride}", "7", "10", prefix=(*VALGRIND_ARGS, f"--log-file={log}"))
    errors = memory_errors(log.read_text())
    assert not errors, f"valgrind reports {len(errors)} memory errors, the first:\n{errors[0][:4000]}"
