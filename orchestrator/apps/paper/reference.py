"""The paper's values, our targets and the settings of ``pcosim paper``, and the helpers
every part uses to report (check rows, JSON-ready values)."""
from __future__ import annotations

import numpy as np

from pcosim_base import ParameterError

__all__ = ["PAPER", "FIT_RANGES_HZ", "DYNAMIC", "SCENARIO", "JOBS_RANGE", "check_row", "rel_ok",
           "check_jobs", "pearson", "jsonable"]

#: The paper's values (Sec. 3.3, Sec. 4, Figs. 7-13, Table 1) and our targets.
PAPER = {
    "kz_mean_N_per_m": 2538.7,  # Sec. 4.1
    "kz_band_N_per_m": (2200.0, 2800.0),  # Fig. 7
    "kz_mean_rel_tol": 0.02,
    "wavelength_10Hz_m": 14.52,  # Fig. 10
    "wavelength_rel_tol": 0.03,
    "mu_fit_kg_per_m": {"10-40": 1.4735, "5-20": 1.4652, "10-20": 1.4790},  # Table 1
    "mu_rel_tol": 0.03,
    "critical_speed_m_per_s": 146.0,  # Sec. 3.3 ("about 146 m/s")
    "critical_speed_rel_tol": 0.03,
    "z0_band_m": (5.292, 5.302),  # Fig. 12
    "largest_harmonics": (7, 8),  # Fig. 13
}

FIT_RANGES_HZ = {"10-40": (10.0, 40.0), "5-20": (5.0, 20.0), "10-20": (10.0, 20.0)}  # Table 1

#: Settings of the dynamic part (Figs. 14-16 and 18). Positions along the seed line [m] (its
#: supports are at multiples of 65 m from x = 0; 30 spans, anchored at 0 and 1950 m).
DYNAMIC = {
    "speeds_kmh": tuple(range(200, 351, 10)),  # Fig. 16
    "detail_speeds_kmh": (200, 250, 300, 350),  # Figs. 14, 15 and 18
    "separations_m": tuple(float(L) for L in range(10, 201, 10)),  # Fig. 18, FE
    "asm2_separations_m": (5.0, 200.0, 0.5),  # Fig. 18, closed form: first, last, step
    "quick_speeds_kmh": (200, 300, 350),  # --quick (tests): the same code paths, fewer runs
    "quick_separations_m": (20.0, 60.0),
    "quick_separation_speeds_kmh": (300, 350),  # --quick: Fig. 18 at these only
    "x_start_m": 130.0,  # the (trailing) pantograph's start: the start of span 3
    "x_end_m": 1820.0,  # where the (leading) pantograph stops: the end of span 28
    "window_m": (455.0, 1625.0),  # evaluated positions: spans 8-25, 18 whole spans
    "dt_s": 1e-3,  # the paper's HHT step, also the communication step
    "lowpass_hz": 20.0,  # EN 50317
    "filter_order": 4,  # the zero-phase Butterworth's (EN 50317's practice; the summaries' default)
    "butterworth_harmonics_upto": 4.0,  # ASM2's Butterworth sigma: its harmonics up to 4 x the cut-off
    "force_levels": (0.7, 0.8, 0.9, 1.0),  # Fig. 16: the FE at these shares of F_m of Eq. 41
    "quick_force_levels": (0.7, 1.0),  # --quick: 100 % at every speed, 70 % at these only:
    "quick_force_level_speeds_kmh": (350,),
    "record_decimation": 4,  # the records kept for Fig. 15 / paper.json: every 4th step
}
SCENARIO = "fe_single"  # the shipped scenario of the co-simulations of Figs. 14-16
JOBS_RANGE = (1, 64)


def check_row(quantity: str, ours, paper, target: str, ok, unit: str = "") -> dict:
    """One row of the comparison table (ours vs the paper and the target); ``ok`` is None for
    a value compared with the paper that has no target."""
    return {"quantity": quantity, "ours": ours, "paper": paper, "target": target,
            "pass": None if ok is None else bool(ok), "unit": unit}


def rel_ok(value: float, ref: float, tol: float) -> bool:
    return bool(abs(value / ref - 1.0) <= tol)


def check_jobs(jobs) -> int:
    lo, hi = JOBS_RANGE
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or not lo <= jobs <= hi:
        raise ParameterError(f"jobs must be an integer in [{lo}, {hi}] (got {jobs!r})")
    return int(jobs)


def pearson(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 3 or a.std() == 0 or b.std() == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def jsonable(obj):
    """numpy scalars and arrays to plain Python, for json.dumps."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj
