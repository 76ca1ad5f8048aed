"""The per-user cache of built FMUs.

Built FMUs never go into the installation or a checkout: they go to the platform's cache
folder for pcosim (``platformdirs.user_cache_dir``, e.g. ``~/.cache/pcosim`` on Linux), or to
the folder the environment variable ``PCOSIM_CACHE`` names. Each FMU has a folder of its
own there, named by the digest of what it was built from (its sources and, for a native FMU,
the parameters fixed at export), so FMUs of different versions or parameters never replace
one another and an up-to-date one is found without rebuilding::

    <cache>/fmus/<digest>/Pantograph3Mass.fmu       pythonfmu FMUs
    <cache>/native/<digest>/CatenaryASM2.fmu        native FMUs
    <cache>/fits/fit-<digest>.npz                  CatenaryASM2's receptance fits

The runs name the ``fits`` folder to the FMUs they start (``PCOSIM_FIT_STORE``, see
:data:`pcosim_fmus.FIT_STORE_ENV`): a fit made once, for one set of catenary parameters and
one speed, is read by every later run and study case instead of being made again.

``pcosim cache`` prints where it is and what it holds; ``pcosim cache --clear`` empties it.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from pcosim_base import InputError

__all__ = ["CACHE_ENV", "cache_root", "cache_folder", "cache_contents", "clear_cache", "offer_fit_store"]

#: The environment variable that overrides the cache folder.
CACHE_ENV = "PCOSIM_CACHE"

#: The characters of a digest that name its folder: 64 bits, no collision in practice.
_KEY_CHARS = 16


def cache_root() -> Path:
    """The cache folder: ``$PCOSIM_CACHE`` if set, else the platform's cache folder for pcosim."""
    env = os.environ.get(CACHE_ENV, "").strip()
    if env:
        return Path(env).expanduser()
    import platformdirs
    return Path(platformdirs.user_cache_dir("pcosim", appauthor=False))


def _unwritable(folder: Path, exc: OSError) -> InputError:
    why = exc.strerror or str(exc)
    return InputError(f"the cache folder '{cache_root()}' cannot be written ({why}: '{folder}'); set "
                      f"{CACHE_ENV} to a folder that can be")


def cache_folder(kind: str, digest: str) -> Path:
    """The folder of one cached FMU (``kind``: "fmus" or "native"), created; a cache that
    cannot be written raises InputError naming it and ``PCOSIM_CACHE``."""
    folder = cache_root() / kind / digest[:_KEY_CHARS]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise _unwritable(folder, exc) from None
    return folder


def offer_fit_store() -> None:
    """Name the cache's ``fits`` folder to the catenary FMUs of this process and of the
    processes it starts (``PCOSIM_FIT_STORE``), unless the environment names a folder already
    (or sets it empty: no store)."""
    from pcosim_fmus import FIT_STORE_ENV
    if FIT_STORE_ENV not in os.environ:
        os.environ[FIT_STORE_ENV] = str(cache_root() / "fits")


def cache_contents() -> list[tuple[Path, int]]:
    """(FMU file, size in bytes) of every FMU in the cache, sorted by path."""
    root = cache_root()
    if not root.is_dir():
        return []
    return [(p, p.stat().st_size) for p in sorted(root.glob("*/*/*.fmu")) if p.is_file()]


def clear_cache() -> tuple[int, int]:
    """Remove every cached FMU and fit (the folders this module makes, nothing else in the
    cache folder); returns (FMUs removed, bytes freed by them)."""
    root = cache_root()
    items = cache_contents()
    for kind in ("fmus", "native", "fits"):
        folder = root / kind
        if folder.is_dir():
            try:
                shutil.rmtree(folder)
            except OSError as exc:
                raise _unwritable(folder, exc) from None
    return len(items), sum(size for _, size in items)
