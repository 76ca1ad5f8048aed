"""pcosim's CatenaryASM2 FMU driven by fmpy's simulate_fmu alone: a prescribed contact force
(the mean force plus a 10 N, 2 Hz oscillation) moving at 300 km/h, and the wire's height
under it. No pcosim code runs in the simulation: only fmpy and the FMU.

    python examples/fmpy_catenary.py [--stop-time 5] [--fmu CatenaryASM2.fmu]

(Without --fmu the script uses pcosim's CatenaryASM2, built into the cache if need be.)
"""
import argparse
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=5.0, help="simulated time [s]")
    ap.add_argument("--fmu", default=None, help="a CatenaryASM2 FMU file (default: pcosim's, from the cache)")
    args = ap.parse_args()
    if args.fmu:
        fmu = Path(args.fmu)
    else:
        from orchestrator.build import build_fmus
        fmu = build_fmus(names=["CatenaryASM2"], log=None)["CatenaryASM2"]
    step, F_mean = 1e-3, 157.3
    t = np.arange(0.0, args.stop_time + step / 2, step)
    F = F_mean + 10.0 * np.sin(2 * np.pi * 2.0 * t)
    # fmpy wants a signal for every input: the FMU has a force input per pantograph slot, and
    # with one pantograph (n_pantographs = 1) only F_contact_1 acts; the others are given the
    # same force, which acts nowhere
    inputs = [v.name for v in read_model_description(str(fmu)).modelVariables if v.causality == "input"]
    force = np.array([(ti,) + (Fi,) * len(inputs) for ti, Fi in zip(t, F)],
                     dtype=[("time", np.float64)] + [(name, np.float64) for name in inputs])
    result = simulate_fmu(str(fmu), stop_time=args.stop_time, step_size=step, output_interval=step, input=force,
                          start_values={"speed": 300 / 3.6, "F_mean": F_mean, "z0_harmonics": "7:3.0,8:2.5"},
                          output=["z_wire_1", "w_1", "x_1"])
    w = result["w_1"]
    print(f"{len(result)} samples to x = {result['x_1'][-1]:.1f} m: wire displacement under the force "
          f"{1e3 * w.mean():.2f} mm on average, {1e3 * np.ptp(w[len(w) // 2:]):.2f} mm peak to peak "
          f"(second half); wire height {result['z_wire_1'].min():.4f}-{result['z_wire_1'].max():.4f} m")


if __name__ == "__main__":
    main()
