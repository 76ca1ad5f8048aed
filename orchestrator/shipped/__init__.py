"""The scenarios and studies that ship with pcosim, found by name.

They are package data (``scenarios/*.toml``, ``studies/*.toml`` beside this module), so an
installed pcosim finds them wherever it runs. A command or a function that takes a scenario
or a study accepts a shipped name (``asm2_single``) as well as a path; a path that exists
wins, so a user's own file of that name is never shadowed (a folder of that name, such as a
run's output folder, does not count).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from pcosim_base import InputError

__all__ = ["SCENARIO_DIR", "STUDY_DIR", "shipped_names", "shipped_titles", "resolve"]

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
STUDY_DIR = Path(__file__).resolve().parent / "studies"

_FOLDERS = {"scenario": SCENARIO_DIR, "study": STUDY_DIR}


def shipped_names(kind: str) -> list[str]:
    """The names of the shipped files of ``kind`` ("scenario" or "study"), sorted."""
    return sorted(p.stem for p in _FOLDERS[kind].glob("*.toml"))


def shipped_titles(kind: str) -> dict[str, str]:
    """{name: the file's ``title``} of the shipped files of ``kind``."""
    out = {}
    for name in shipped_names(kind):
        data = tomllib.loads((_FOLDERS[kind] / f"{name}.toml").read_text())
        out[name] = str(data.get("title", ""))
    return out


def resolve(name_or_path: str | Path, kind: str, base_dir: Path | None = None,
            error: type[InputError] = InputError) -> Path:
    """The file a scenario or study argument means: the path if it is a file (relative to
    ``base_dir`` when given, else to the working folder), else the shipped file of that
    name. A bare name (no folder, no suffix) that is neither raises ``error`` listing the
    shipped names; any other path is returned as it is, for the reader to report."""
    p = Path(name_or_path)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    if p.is_file():
        return p
    text = str(name_or_path)
    if text in shipped_names(kind):
        return _FOLDERS[kind] / f"{text}.toml"
    if Path(text).name == text and not Path(text).suffix:
        raise error(f"unknown shipped {kind} '{text}'; the shipped {_PLURAL[kind]} are "
                    f"{', '.join(shipped_names(kind))} (or give a {kind} file)")
    return p


_PLURAL = {"scenario": "scenarios", "study": "studies"}
