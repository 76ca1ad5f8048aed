"""Helpers the command-line applications share."""
from __future__ import annotations

from pathlib import Path

from pcosim_base import InputError

__all__ = ["out_dir", "cx"]


def out_dir(path: str | Path) -> Path:
    """The output folder ``--out``, created if missing; an existing file is refused."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out '{out}' exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out '{out}' cannot be created: {exc.strerror}") from None
    return out


def cx(z) -> list[float]:
    """A complex number as [re, im] for JSON."""
    z = complex(z)
    return [z.real, z.imag]
