"""Hostile inputs to the ``pcosim`` command line: the table (:mod:`tests.apps.hostile_table`)
and its runner. :func:`run_case` runs one case through the real command line in a process of
its own and reports what happened; ``python -m tests.apps.hostile FMU_DIR`` runs the whole
table and prints the counts by family as JSON.
"""
from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from tests.apps.hostile_table import CASES, FAMILIES, TIMEOUT, Case

__all__ = ["CASES", "FAMILIES", "Case", "Outcome", "run_case", "check", "main"]



@dataclass
class Outcome:
    code: int | None  # None: it hung (killed after TIMEOUT)
    stderr: str
    traceback: bool
    lines: int
    partial: list  # files of the run found where it wrote (none expected after an error)


def _fill(text: str, tmp: Path, fmu_dir: Path) -> str:
    return text.replace("{S}", str(tmp / "s.toml")).replace("{out}", str(tmp / "out")).replace(
        "{fmus}", str(fmu_dir)).replace("{tmp}", str(tmp))


def run_case(case: Case, tmp: Path, fmu_dir: Path) -> Outcome:
    """Write the case's files into ``tmp`` and run its command line there."""
    for name, content in case.files.items():
        path = tmp / ("s.toml" if name == "S" else name)
        if callable(content):
            content(path, fmu_dir)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        elif content is not None:
            path.write_text(_fill(content, tmp, fmu_dir))
    argv = [_fill(a, tmp, fmu_dir) for a in case.argv]
    try:
        done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", *argv], capture_output=True,
                              text=True, timeout=TIMEOUT, cwd=str(tmp))
        code, err = done.returncode, done.stderr
    except subprocess.TimeoutExpired as exc:
        code, err = None, (exc.stderr or b"").decode(errors="replace") if isinstance(exc.stderr, bytes) else ""
    out = tmp / "out"
    partial = sorted(p.name for p in out.rglob("*")) if out.is_dir() else []
    return Outcome(code, err, "Traceback" in err, err.count("\n"), partial)


def check(case: Case, o: Outcome, tmp: Path, fmu_dir: Path) -> list[str]:
    """What is wrong with the outcome of a case (empty: as promised)."""
    problems = []
    expect = _fill(case.expect, tmp, fmu_dir)
    if o.code is None:
        return [f"hung (no exit within {TIMEOUT} s)"]
    if o.traceback:
        problems.append("printed a traceback")
    if o.code != case.code:
        problems.append(f"exit status {o.code}, expected {case.code}")
    if expect not in o.stderr:
        problems.append(f"expected {expect!r} in the message")
    if case.warning:
        if not (o.stderr and all(line.startswith("pcosim: warning: ") for line in o.stderr.splitlines())):
            problems.append("expected warnings only on stderr")
        if "summary.json" not in o.partial or any(p.startswith(".") for p in o.partial):
            problems.append(f"expected the run's files, found {o.partial}")
    else:
        if o.lines != 1:
            problems.append(f"{o.lines} lines on stderr, expected 1")
        if o.partial:
            problems.append(f"wrote {o.partial}")
    return problems


def main(argv=None) -> int:
    """Run the whole table (FMUs from the folder given) and print the counts as JSON."""
    import tempfile

    from orchestrator.build import build_fmus
    args = sys.argv[1:] if argv is None else argv
    fmu_dir = Path(args[0]) if args else Path(tempfile.mkdtemp(prefix="pcosim-hostile-"))
    build_fmus(fmu_dir, log=None)
    keys = ("tried", "one_line_errors", "warnings", "tracebacks", "crashes", "hangs", "partial_files",
            "other_problems")
    counts = {k: 0 for k in keys}
    by_family = {f: {k: 0 for k in keys} for f in FAMILIES}
    failures = {}
    for case in CASES:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            o = run_case(case, tmp, fmu_dir)
            problems = check(case, o, tmp, fmu_dir)
        crashed = o.code is not None and o.code < 0  # ended by a signal
        seen = {"tried": 1, "hangs": o.code is None, "tracebacks": o.traceback, "crashes": crashed,
                "partial_files": bool(o.partial) and not case.warning}
        if not problems:
            seen["warnings" if case.warning else "one_line_errors"] = 1
        elif not (o.code is None or o.traceback or crashed or seen["partial_files"]):
            seen["other_problems"] = 1
        for k, v in seen.items():
            counts[k] += int(v)
            by_family[case.family][k] += int(v)
        if problems:
            failures[f"{case.family}: {case.name}"] = problems + [o.stderr.strip()[-300:]]
    counts["by_family"] = by_family
    print(json.dumps({"counts": counts, "failures": failures}, indent=2))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
