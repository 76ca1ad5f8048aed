"""``pcosim check RUN_DIR``: a finished run against the closed form, as its summary holds it
(the ``closed_form`` block :mod:`orchestrator.evaluation.closed_form` writes)."""
from __future__ import annotations

import json
from pathlib import Path

from pcosim_base import InputError

__all__ = ["cmd_check", "read_block", "format_block"]

#: Harmonics smaller than this share of the largest, in the record and the closed form, are
#: counted instead of listed
_SHOWN = 1e-4


def read_block(run: str | Path) -> tuple[Path, dict]:
    """(the summary file, its ``closed_form`` block) of a run's folder (or of its summary.json)."""
    p = Path(run)
    path = p if p.is_file() else p / "summary.json"
    if not p.exists():
        raise InputError(f"RUN_DIR '{p}' does not exist")
    if not path.is_file():
        raise InputError(f"'{p}' holds no summary.json: not the folder of a finished run (pcosim run writes it last)")
    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"'{path}' cannot be read as JSON: {exc}".splitlines()[0]) from None
    if not isinstance(summary, dict) or "closed_form" not in summary:
        raise InputError(f"'{path}' has no closed_form block (a summary of a pcosim run writes one)")
    return path, summary["closed_form"]


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:+.3g} %"


def _n(x) -> str:
    return "-" if x is None else f"{x:.4g}"


def _sigma_lines(kind: str, s: dict) -> list[str]:
    label = "ideal band limit" if kind == "ideal" else f"Butterworth order {s['order']}"
    return [f"  sigma, {label}: closed form {_n(s['closed_form_N'])} N; record's harmonics "
            f"{_n(s['record_harmonics_N'])} N ({_pct(s['record_harmonics_vs_closed_form'])})",
            f"    record {_n(s['record_N'])} N ({_pct(s['record_vs_closed_form'])}); the closed form in the same "
            f"window {_n(s['closed_form_in_window_N'])} N (record {_pct(s['record_vs_closed_form_in_window'])}; "
            f"the window's own effect {_pct(s['window_effect'])})"]


def _pantograph_lines(name: str, p: dict) -> list[str]:
    h = p["harmonics"]
    lines = [f"pantograph '{name}': contact point {p['port']}, {p['offset_m']:g} m ahead of the trailing one; "
             f"receptance from {p['receptance']}; force {p['record_force']}",
             f"  {'n':>4} {'f [Hz]':>8} {'|F| record':>11} {'|F| closed':>11} {'phase rec':>10} {'phase cf':>9} "
             f"{'difference':>11}"]
    top = max(max(h["record_N"]), max(h["closed_form_N"])) or 1.0
    hidden = 0
    for i, n in enumerate(h["n"]):
        if max(h["record_N"][i], h["closed_form_N"][i]) < _SHOWN * top:
            hidden += 1
            continue
        lines.append(f"  {n:>4} {h['f_hz'][i]:>8.3f} {h['record_N'][i]:>9.4g} N {h['closed_form_N'][i]:>9.4g} N "
                     f"{h['record_phase_deg'][i]:>8.2f}° {h['closed_form_phase_deg'][i]:>7.2f}° "
                     f"{100 * h['difference'][i]:>9.3g} %")
    if hidden:
        lines.append(f"  ({hidden} more harmonics below {_SHOWN:g} of the largest in both)")
    lines += [line for kind, s in p["sigma"].items() for line in _sigma_lines(kind, s)]
    r = p["ring"]
    if r.get("amplitude_N") is not None:
        lines.append(f"  ring at {r['frequency_hz']:.4g} Hz: {r['amplitude_N']:.3g} N mid-window "
                     f"({r['amplitude_start_N']:.3g} N at its start, {r['amplitude_end_N']:.3g} N at its end)")
    return lines


def format_block(block: dict, where: str = "") -> str:
    """The ``closed_form`` block as a readable table."""
    d = block
    head = (f"closed form (Eqs. 24-30, 45) against the record{' of ' + where if where else ''}: "
            f"instance '{d['catenary']}' (CatenaryASM2), {3.6 * d['speed_m_s']:.4g} km/h, "
            f"{len(d['offsets_m'])} pantograph(s), {d['profile']}; window {d['window_s'][0]:g}-{d['window_s'][1]:g} s, "
            f"harmonics below {d['cutoff_hz']:g} Hz")
    lines = [head, f"difference = {d['difference']}; phases of {d['phase_reference']}", ""]
    for name, p in d["pantographs"].items():
        lines += _pantograph_lines(name, p) + [""]
    h, s = d["largest_harmonic_difference"], d["largest_sigma_difference"]
    lines.append(f"largest difference: {100 * h['value']:.3g} % (pantograph '{h['pantograph']}', n = {h['n']}); "
                 f"largest sigma difference: {100 * s['value']:.3g} % (pantograph '{s['pantograph']}', {s['sigma']}, "
                 f"{s['compared'].replace('_', ' ')})")
    lines.append("ring: " + d["ring"]["statement"])
    return "\n".join(lines)


def cmd_check(a) -> int:
    """``pcosim check RUN_DIR [--json]``: 0 when the block is there, else a one-line error (2)."""
    path, block = read_block(a.run_dir)
    if a.json:
        print(json.dumps(block, indent=2))
    if not block.get("applies"):
        raise InputError(f"the closed form does not apply to the run in '{path.parent}': "
                         f"{block.get('reason', 'no reason given')}")
    if not a.json:
        print(format_block(block, str(path.parent)))
    return 0
