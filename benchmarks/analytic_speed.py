"""Speed of the vectorised closed form; prints one JSON object.

    python benchmarks/analytic_speed.py

Targets: a sigma-vs-speed curve of 50 speeds x 20 harmonics "well under a second".
"""
from __future__ import annotations

import json
import time

import numpy as np

import catenary_model as cm
from pantograph_model import LumpedPantograph


def best_of(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main() -> None:
    p, Hp = cm.SEED_ASM2, LumpedPantograph()
    rng = np.random.default_rng(0)
    amps = {n: 1e-3 * rng.random() * np.exp(2j * np.pi * rng.random()) for n in range(1, 21)}
    prof = cm.harmonic_profile(65.0, amps, samples=520)
    speeds = np.linspace(200, 350, 50) / 3.6
    om = 2 * np.pi * np.linspace(0.5, 20, 20)[None, :]
    v = speeds[:, None]

    res = {}
    res["H11_grid_50x20_s"] = best_of(lambda: cm.H11(om, v, p))
    res["receptances_grid_50x20_s"] = best_of(lambda: cm.receptances(om, v, 25.0, p))
    res["sigma_vs_speed_single_50_speeds_s"] = best_of(lambda: cm.sigma_vs_speed(prof, speeds, p, Hp))
    res["sigma_vs_speed_double_50_speeds_s"] = best_of(
        lambda: cm.sigma_vs_speed(prof, speeds, p, Hp, separation=25.0))
    loop = lambda: [cm.steady_contact_forces(prof, s, p, Hp).sigma for s in speeds]  # noqa: E731
    res["sigma_loop_of_50_steady_calls_s"] = best_of(loop, repeat=3)
    out = {k: {"best": round(b, 6), "median": round(m, 6)} for k, (b, m) in res.items()}
    out["target"] = "sigma_vs_speed 50 speeds x 20 harmonics well under 1 s"
    out["met"] = res["sigma_vs_speed_double_50_speeds_s"][1] < 0.1
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
