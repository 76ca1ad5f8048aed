"""The paper's parts and :func:`write_paper`, which runs them into one output folder and
gathers their dicts in ``paper.json``.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Callable

from catenary_model.fe import DEFAULT_MESH_SIZE, check_mesh_size
from pcosim_base import ParameterError

from .dynamic import paper_dynamic
from .reference import check_jobs
from .static import paper_static

__all__ = ["PARTS", "write_paper"]

#: The parts of the paper: name -> function(out_dir, mesh_size=..., progress=..., model=None,
#: jobs=..., quick=..., results=..., scheduler=..., dask_local=...) -> dict (``results``: the parts already computed in the
#: same :func:`write_paper` call). They run in this order.
PARTS: dict[str, Callable[..., dict]] = {"static": paper_static, "dynamic": paper_dynamic}


def write_paper(out_dir, parts=("static", "dynamic"), mesh_size: float = DEFAULT_MESH_SIZE,
                progress: bool = True, model=None, jobs: int = 2, quick: bool = False,
                scheduler: str | None = None, dask_local: int | None = None) -> dict:
    """Run the given parts (names in :data:`PARTS`, run in that order) into ``out_dir`` and
    write ``paper.json`` (indent 2): {part name: its dict}. Results of other parts already in
    an existing ``paper.json`` are kept, so parts can be run one at a time (the dynamic part
    reuses the static part's fitted ASM2 values only when both run in the same call, else it
    recomputes them). ``model``: an FE model of the seed line shared by the parts (else each
    builds its own with ``mesh_size`` [m]); ``jobs``: local worker processes of the dynamic
    part's FE runs, or ``scheduler`` (a Dask scheduler's address) or ``dask_local`` (workers of
    a Dask LocalCluster started for them); ``quick``: the dynamic part's reduced set of runs
    (tests)."""
    parts = list(parts)
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise ParameterError(f"paper parts must be among {sorted(PARTS)} (got {parts})")
    mesh_size = check_mesh_size(mesh_size)
    jobs = check_jobs(jobs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "paper.json"
    doc = {}
    if path.exists():
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            warnings.warn(f"'{path}' cannot be read ({exc}); it is written anew", RuntimeWarning, stacklevel=2)
            doc = {}
        if not isinstance(doc, dict):
            warnings.warn(f"'{path}' holds no parts; it is written anew", RuntimeWarning, stacklevel=2)
            doc = {}
    fresh: dict = {}
    for name in [p for p in PARTS if p in parts]:
        fresh[name] = PARTS[name](out, mesh_size=mesh_size, progress=progress, model=model, jobs=jobs,
                                  quick=quick, results=fresh, scheduler=scheduler, dask_local=dask_local)
        doc[name] = fresh[name]
        path.write_text(json.dumps(doc, indent=2, allow_nan=False))  # after every part
    return doc
