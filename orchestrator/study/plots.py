"""A study's plots: each statistic against each varied quantity (one line per value of the
other varied quantities), and for random studies the histogram of each statistic and its
scatter against each drawn quantity."""
from __future__ import annotations

import math
from pathlib import Path

from ..plots import pyplot

__all__ = ["study_figures"]

_SHOWN = (("mean_N", "mean [N]"), ("std_N", "σ [N]"), ("max_N", "max [N]"), ("min_N", "min [N]"),
          ("contact_loss_pct", "contact loss [%]"), ("uplift_max_m", "uplift max [m]"))


def _pantographs(rows) -> list[str]:
    return sorted({k.rsplit(".", 1)[0] for r in rows for k in r if k.endswith(".std_N")})


def _stats(rows, pan) -> list[tuple[str, str]]:
    return [(f"{pan}.{c}", label) for c, label in _SHOWN if any(f"{pan}.{c}" in r for r in rows)]


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def study_figures(study, rows) -> list:
    """(file name, writer(path)) for every figure of the study's completed rows."""
    done = [r for r in rows if r["status"] == "completed"]
    pans = _pantographs(done)
    if not done or not pans:
        return []
    out = []
    for v in study.varied:
        if all(_num(r.get(v.name)) for r in done):
            out.append((f"against_{_safe(v.name)}.png", lambda p, v=v: _against(p, study, done, pans, v.name)))
    if study.n_random:
        out.append(("histograms.png", lambda p: _histograms(p, done, pans)))
        for r in study.random:
            out.append((f"scatter_{_safe(r.name)}.png", lambda p, n=r.name: _scatter(p, done, pans, n)))
    return out


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name)


def _panels(rows, pans):
    """A figure with one panel per (pantograph, statistic) shown: (plt, fig, [(ax, pan, (col, label))])."""
    plt = pyplot()
    stats = [(pan, s) for pan in pans for s in _stats(rows, pan)]
    nc = min(3, len(stats))
    nr = math.ceil(len(stats) / nc)
    fig, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.2 * nr), squeeze=False)
    for ax in list(axes.flat)[len(stats):]:
        ax.axis("off")
    return plt, fig, [(ax, pan, st) for ax, (pan, st) in zip(axes.flat, stats)]


def _save(plt, fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def _against(path: Path, study, rows, pans, name: str) -> None:
    others = [v.name for v in study.varied if v.name != name]
    unit = next(v.unit for v in study.varied if v.name == name)
    plt, fig, panels = _panels(rows, pans)
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r.get(o) for o in others), []).append(r)
    for ax, pan, (col, label) in panels:
        for g, rs in sorted(groups.items(), key=lambda kv: str(kv[0])):
            rs = sorted((r for r in rs if col in r), key=lambda r: r[name])
            tag = ", ".join(f"{o} = {x:.4g}" if isinstance(x, float) else f"{o} = {x}" for o, x in zip(others, g))
            line, = ax.plot([r[name] for r in rs], [r[col] for r in rs], "o-", ms=3, label=tag or None)
            ref = col.replace(".std_N", ".std_closed_form_N")
            if ref != col and any(ref in r for r in rs):
                ax.plot([r[name] for r in rs if ref in r], [r[ref] for r in rs if ref in r], "--",
                        color=line.get_color(), label="closed form (Eq. 45)" if not others else None)
        ax.set_xlabel(f"{name} [{unit}]" if unit else name)
        ax.set_ylabel(f"{pan}: {label}")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0] and len(groups) <= 8:
            ax.legend(fontsize=7)
    fig.suptitle(f"{study.title or 'study'}: against {name}")
    _save(plt, fig, path)


def _histograms(path: Path, rows, pans) -> None:
    plt, fig, panels = _panels(rows, pans)
    for ax, pan, (col, label) in panels:
        vals = [r[col] for r in rows if col in r]
        ax.hist(vals, bins=max(5, min(30, len(vals) // 3)))
        n = len(vals)
        mean = sum(vals) / n
        sd = math.sqrt(sum((x - mean) ** 2 for x in vals) / (n - 1)) if n > 1 else 0.0
        ax.set_title(f"{pan}: {label}: {mean:.4g} ± {sd:.2g} ({n} cases)", fontsize=8)
        ax.set_xlabel(label)
    _save(plt, fig, path)


def _scatter(path: Path, rows, pans, name: str) -> None:
    plt, fig, panels = _panels(rows, pans)
    for ax, pan, (col, label) in panels:
        ax.scatter([r[name] for r in rows if col in r], [r[col] for r in rows if col in r], s=8)
        ax.set_xlabel(name)
        ax.set_ylabel(f"{pan}: {label}")
        ax.grid(alpha=0.3)
    _save(plt, fig, path)
