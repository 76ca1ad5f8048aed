"""`pcosim fe static`: the static analyses of any catenary design (preset or TOML file).

Writes the initial configuration (z0 profile of the middle span for the closed form and the
``CatenaryASM2`` FMU, wire shapes, dropper lengths and tensions), the vertical stiffness
k_z(x) along the middle span with its mean and the ASM2 support stiffness k it implies
(Eq. 32), a plot, and ``fe_static.json``.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import catenary_model as cm
from catenary_model.fe import CatenaryDesign, assemble, check_mesh_size, load_design, span_stiffness

from ..plots import pyplot
from .common import out_dir

__all__ = ["fe_static", "cmd_fe_static"]


def fe_static(design, out: Path, mesh_size: float) -> dict:
    """Run the static analyses of ``design`` (a name, a file or a loaded design) into ``out``;
    returns the summary."""
    check_mesh_size(mesh_size, "--mesh-size")
    d = design if isinstance(design, CatenaryDesign) else load_design(design)
    model = assemble(d, mesh_size)
    conf = model.config
    files = []
    summary = {"design": d.name, "spans": d.spans, "span_length_m": d.span_length, "mesh_size_m": mesh_size,
               "n_dof": int(model.n_dof)}
    a, xs, kz, kz_mean = span_stiffness(model)
    T = d.contact_wire.T
    summary["kz"] = {"mean_N_per_m": kz_mean, "min_N_per_m": float(kz.min()), "max_N_per_m": float(kz.max()),
                     "asm2_k_N_per_m2": float(cm.support_stiffness_from_vertical_stiffness(kz_mean, T))}
    np.savetxt(out / "kz.csv", np.column_stack([xs - a, kz]), delimiter=",", header="x_from_support_m,kz_N_per_m",
               comments="", fmt="%.9g")
    files.append("kz.csv")
    if d.messenger is not None:
        files += conf.write(out)
        n = len(d.droppers.positions)
        mid = slice(conf.span_index * n, conf.span_index * n + n)
        summary["droppers_middle_span"] = {"x_m": (conf.dropper_x[mid] - a).tolist(),
                                           "length_m": conf.dropper_length[mid].tolist(),
                                           "tension_N": conf.dropper_tension[mid].tolist()}
        summary["dropper_tension_min_N"] = float(conf.dropper_tension.min())
    prof = conf.z0_profile()
    cm.write_profile(out / "z0_profile.txt", prof, comment=f"z0 of the middle span of design '{d.name}' "
                                                        f"(pcosim fe static, mesh {mesh_size:g} m)")
    files.append("z0_profile.txt")
    summary["z0"] = {"min_m": float(prof.z.min()), "max_m": float(prof.z.max())}
    n_h, _, Z = prof.harmonics(20)
    summary["z0"]["largest_harmonics"] = [int(n_h[i]) for i in np.argsort(-np.abs(Z))[:2]]
    files.append(_plot(out, d.name, xs - a, kz, kz_mean, prof))
    summary["files"] = files + ["fe_static.json"]
    (out / "fe_static.json").write_text(json.dumps(summary, indent=2))
    return summary


def cmd_fe_static(a) -> int:
    """``pcosim fe static``: run :func:`fe_static` and print its summary (a bad design or mesh
    size is refused before the output folder is made)."""
    check_mesh_size(a.mesh_size, "--mesh-size")
    design = load_design(a.design)
    out = out_dir(a.out)
    s = fe_static(design, out, a.mesh_size)
    k = s["kz"]
    print(f"design '{s['design']}' ({s['spans']} spans of {s['span_length_m']:g} m, {s['n_dof']} dofs): "
          f"k_z mean {k['mean_N_per_m']:.1f} N/m ({k['min_N_per_m']:.1f}-{k['max_N_per_m']:.1f}), "
          f"ASM2 k = {k['asm2_k_N_per_m2']:.3f} N/m2; z0 {s['z0']['min_m']:.4f}-{s['z0']['max_m']:.4f} m"
          + (f"; droppers in tension (min {s['dropper_tension_min_N']:.1f} N)" if "dropper_tension_min_N" in s else ""))
    print(f"  wrote {', '.join(s['files'])} to {out}")
    return 0


def _plot(out: Path, name: str, x, kz, kz_mean, prof) -> str:
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), layout="constrained", sharex=True)
    ax[0].plot(x, kz, lw=1.2, label="k_z(x)")
    ax[0].axhline(kz_mean, ls="--", color="k", lw=0.8, label=f"mean {kz_mean:.1f} N/m")
    ax[0].set_ylabel("k_z [N/m]")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"design '{name}': static stiffness and height of the contact wire, middle span", fontsize=9)
    ax[1].plot(prof.x, 1e3 * prof.z, lw=1.2)
    ax[1].set_ylabel("z0 [mm]")
    ax[1].set_xlabel("x from the support [m]")
    fig.savefig(out / "fe_static.png", dpi=110)
    plt.close(fig)
    return "fe_static.png"
