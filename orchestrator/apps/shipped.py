"""``pcosim list`` and ``pcosim cache``: what ships with pcosim, and the cache of built FMUs."""
from __future__ import annotations

from catenary_model.fe.design import preset_descriptions

from ..cache import CACHE_ENV, cache_contents, cache_root, clear_cache
from ..shipped import shipped_titles

__all__ = ["cmd_list", "cmd_cache"]


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return ""


def cmd_list(a) -> int:
    """The shipped scenarios, studies and designs with a line each; each name can be given
    where a file is asked for (``pcosim run NAME``, ``pcosim study NAME``, ``--design NAME``)."""
    groups = (("scenarios", "pcosim run NAME --out DIR", shipped_titles("scenario")),
              ("studies", "pcosim study NAME --out DIR", shipped_titles("study")),
              ("designs", "--design NAME, or design = NAME in a scenario", preset_descriptions()))
    width = max(len(name) for _, _, items in groups for name in items)
    for i, (what, usage, items) in enumerate(groups):
        print(("\n" if i else "") + f"{what} ({usage}):")
        for name, text in items.items():
            print(f"  {name:<{width}}  {text}")
    return 0


def cmd_cache(a) -> int:
    """Where the cache is and what it holds; with ``--clear``, empty it."""
    root = cache_root()
    if a.clear:
        n, size = clear_cache()
        print(f"removed {n} FMU(s), {_size(size)}, from {root}")
        return 0
    items = cache_contents()
    print(f"cache: {root} (set {CACHE_ENV} to use another folder)")
    print(f"{len(items)} FMU(s), {_size(sum(s for _, s in items))}" + (":" if items else ""))
    for path, size in items:
        print(f"  {path.relative_to(root)}  {_size(size)}")
    return 0
