"""Time and peak memory of building the FE catenary, against the number of spans; prints JSON.

    python benchmarks/fe_assembly.py [--design seed] [--spans 10,100,1000] [--mesh-size M]
                                     [--no-dynamics]

Builds the model as the CatenaryFE FMU and the ``pcosim`` commands do: the design loaded and
checked (with ``spans`` replaced), the static initial configuration solved on its mesh, K and M
assembled about it; then, as the FMU does next, the HHT stepper set up (``FEDynamics``: the
banded factor of K_eff and the droppers' local responses). Reported per case: the time of
each stage, the peak resident memory of the process above its size after the imports, the
node, element, dropper and dof counts (and the estimate the size limits are checked with), and
the build time per span with its ratio to that of the first case (1 for a build whose cost
grows linearly with the line). A case beyond the size limits reports the error it is refused
with.

Every case runs in its own Python process, so its peak memory (ru_maxrss) is its own.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_case(design: str, spans: int, mesh: float, dynamics: bool) -> dict:
    """Build one line in this process; the timings [s], memory [MiB] and sizes."""
    import numpy as np

    from catenary_model.fe import FEDynamics, assemble, design_from_dict, initial_configuration
    from catenary_model.fe.design import DESIGN_DIR, PRESETS, estimated_dofs
    from catenary_model.fe.elements import line_mesh
    from pcosim_base import read_toml

    path = DESIGN_DIR / f"{design}.toml" if design in PRESETS else design
    base_rss = _rss_mib()
    t = {}
    t0 = time.perf_counter()
    data = read_toml(path, "design file")
    data["spans"] = spans
    d = design_from_dict(data, where=str(path))
    t["load_s"] = time.perf_counter() - t0
    # the contact wire's mesh alone (the statics build it again, as part of their stage)
    t0 = time.perf_counter()
    supports = d.span_length * np.arange(d.spans + 1)
    pts = [supports] if d.droppers is None else [
        supports, (supports[:-1, None] + np.asarray(d.droppers.positions)).ravel()]
    x = line_mesh(np.concatenate(pts), mesh)
    t["mesh_s"] = time.perf_counter() - t0
    conf = None
    t0 = time.perf_counter()
    if d.messenger is not None:
        conf = initial_configuration(d, mesh)
    t["statics_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    m = assemble(d, mesh, config=conf)
    t["assembly_s"] = time.perf_counter() - t0
    t["build_s"] = t["load_s"] + t["statics_s"] + t["assembly_s"]
    build_rss = _rss_mib()
    out = {"spans": spans, "line_length_m": d.length, "contact_nodes": int(x.size),
           "contact_elements": int(x.size - 1), "droppers": int(m.dropper_dofs.shape[0]),
           "n_dof": int(m.n_dof), "estimated_dofs": estimated_dofs(d, mesh), "nnz_K": int(m.K.nnz)}
    out.update({k: round(v, 4) for k, v in t.items()})
    out["build_peak_MiB"] = round(build_rss - base_rss, 1)
    if dynamics:
        t0 = time.perf_counter()
        FEDynamics(m, h=1e-3, v=300 / 3.6, x0=1.0, initial_forces=[150.0])
        out["dynamics_setup_s"] = round(time.perf_counter() - t0, 4)
        out["with_dynamics_peak_MiB"] = round(_rss_mib() - base_rss, 1)
    out["process_peak_MiB"] = round(_rss_mib(), 1)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--design", default="seed", help="preset or design TOML file (default: seed)")
    ap.add_argument("--spans", default="10,100,1000", help="comma-separated span counts")
    ap.add_argument("--mesh-size", type=float, default=None, help="element length [m] (default: the FMU's)")
    ap.add_argument("--no-dynamics", action="store_true", help="leave out the FEDynamics set-up")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)  # internal: one case in this process
    a = ap.parse_args(argv)
    if a.mesh_size is None:
        from catenary_model.fe import DEFAULT_MESH_SIZE
        a.mesh_size = DEFAULT_MESH_SIZE
    if a.one is not None:
        print(json.dumps(run_case(a.design, a.one, a.mesh_size, not a.no_dynamics)))
        return 0
    cases = []
    for n in (int(s) for s in a.spans.split(",")):
        print(f"fe_assembly: {n} spans ...", file=sys.stderr, flush=True)
        cmd = [sys.executable, __file__, "--one", str(n), "--design", a.design, "--mesh-size", str(a.mesh_size)]
        p = subprocess.run(cmd + (["--no-dynamics"] if a.no_dynamics else []), capture_output=True, text=True)
        if p.returncode != 0:
            err = p.stderr.strip().splitlines()
            cases.append({"spans": n, "error": err[-1] if err else f"exit {p.returncode}"})
        else:
            cases.append(json.loads(p.stdout.strip().splitlines()[-1]))
    ok = [c for c in cases if "error" not in c]
    for c in ok:
        c["build_ms_per_span"] = round(1e3 * c["build_s"] / c["spans"], 3)
        c["per_span_ratio"] = round(c["build_ms_per_span"] / ok[0]["build_ms_per_span"], 3)
    from catenary_model.fe.design import MAX_DOFS, MAX_SPANS
    out = {"design": a.design, "mesh_size_m": a.mesh_size, "limits": {"MAX_SPANS": MAX_SPANS, "MAX_DOFS": MAX_DOFS},
           "per_span_ratio": "build time per span over that of the first case", "cases": cases}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
