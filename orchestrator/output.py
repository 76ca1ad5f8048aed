"""An output folder written whole or not at all, by one run at a time.

:class:`OutputFolder` creates the folder (and its parents) when it is entered, locks it
against a second run (``flock`` on the folder itself, released when the process ends however
it ends), and writes every file under a temporary name first: only when all of them are
written are they renamed to their names, the last one given (the summary) last (temporary
files that a run killed while writing left behind are removed when the next run enters the
folder). A failure
while writing (a full disk, a read-only folder, a file size limit) removes the temporary
files and leaves the folder as it was, with an :class:`OutputError` naming the file and the
cause. A folder that the run created and left empty is removed again.
"""
from __future__ import annotations

import errno
import fcntl
import os
import re
from pathlib import Path
from typing import Callable

from pcosim_base import InputError

__all__ = ["OutputError", "OutputFolder", "make_folder", "write_csv", "CSV_ROWS_PER_WRITE"]

#: The temporary name of a file being written: ``.<name>.partial-<process id>``
_STALE = re.compile(r"\..+\.partial-\d+")

#: The rows of a CSV file formatted by one operation (a block of text of some megabytes)
CSV_ROWS_PER_WRITE = 20_000


class OutputError(InputError):
    """The output folder cannot be used or a file in it cannot be written (the message names it)."""


def make_folder(path: Path, what: str) -> None:
    """Create the folder ``path`` and its parents; ``what`` names it in the error (e.g. "--out")."""
    for parent in (path, *path.parents):
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{what} '{path}' cannot be created: '{parent}' is a file")
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} '{path}' cannot be created: {exc.strerror or exc}") from None


def write_csv(path: Path, names: list[str], columns, fmt: str = "%.10g") -> None:
    """A CSV file of equally long numeric ``columns`` under the header ``names``, each value
    written with ``fmt``: as ``numpy.savetxt`` writes it, a block of rows at a time (one
    string formatting of CSV_ROWS_PER_WRITE rows, no Python work per row)."""
    import numpy as np

    table = np.column_stack([np.asarray(c, dtype=float) for c in columns]) if columns else np.zeros((0, 0))
    row = ",".join([fmt] * table.shape[1]) + "\n"
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for i in range(0, table.shape[0], CSV_ROWS_PER_WRITE):
            block = table[i:i + CSV_ROWS_PER_WRITE]
            f.write((row * block.shape[0]) % tuple(block.ravel().tolist()))


class OutputFolder:
    """``with OutputFolder(path, "--out") as out: out.add(name, writer); out.commit()``.

    ``writer(path)`` writes one file at the temporary ``path`` it is given; ``commit`` renames
    the written files in the order they were added."""

    def __init__(self, path: str | Path, what: str = "--out"):
        self.path = Path(path)
        self.what = what
        self._fd: int | None = None
        self._created = False
        self._pending: list[tuple[Path, Path]] = []  # (temporary, final)

    def __enter__(self) -> "OutputFolder":
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"{self.what} '{p}' exists and is not a folder")
        self._created = not p.exists()
        make_folder(p, self.what)
        try:
            self._fd = os.open(p, os.O_RDONLY | os.O_DIRECTORY)
        except OSError as exc:
            raise OutputError(f"{self.what} '{p}' cannot be opened: {exc.strerror}") from None
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._fd)
            self._fd = None
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputError(f"{self.what} '{p}' is in use by another pcosim run: wait for it to end "
                                  "or give another folder") from None
            raise OutputError(f"{self.what} '{p}' cannot be locked: {exc.strerror}") from None
        if not os.access(p, os.W_OK):
            self._release()
            raise OutputError(f"{self.what} '{p}' is not writable")
        self._remove_stale()
        return self

    def _remove_stale(self) -> None:
        """Remove the temporary files a run that was killed while writing left behind: with
        the folder locked by this run, no other run is writing there."""
        for f in self.path.iterdir():
            if _STALE.fullmatch(f.name) and f.is_file():
                try:
                    f.unlink()
                except OSError:
                    pass

    def add(self, name: str, writer: Callable[[Path], object]) -> None:
        """Write ``name`` through ``writer`` at a temporary name in the folder."""
        final = self.path / name
        tmp = self.path / f".{name}.partial-{os.getpid()}"
        self._pending.append((tmp, final))
        try:
            writer(tmp)
        except OSError as exc:
            self.discard()
            raise OutputError(f"cannot write '{final}': {exc.strerror or exc}") from None

    def settle(self, wait: Callable[[], object]) -> None:
        """Wait for the files whose writers handed the work on (``wait`` returns when they
        are written, or raises an OSError whose ``filename`` is the file's name)."""
        try:
            wait()
        except OSError as exc:
            self.discard()
            raise OutputError(f"cannot write '{self.path / (exc.filename or '')}': {exc.strerror or exc}") from None

    def commit(self) -> list[str]:
        """Give the written files their names; returns the names in order."""
        names = []
        for tmp, final in self._pending:
            os.replace(tmp, final)
            names.append(final.name)
        self._pending = []
        return names

    def discard(self) -> None:
        """Remove the files written but not committed."""
        for tmp, _ in self._pending:
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
        self._pending = []

    def _release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor releases the lock
            self._fd = None

    def __exit__(self, *exc) -> None:
        self.discard()
        if self._created:
            try:
                self.path.rmdir()  # only succeeds when nothing was written
            except OSError:
                pass
        self._release()
