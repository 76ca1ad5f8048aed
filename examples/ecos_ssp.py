"""A pcosim system in Ecos (ecospy) through SSP: export a shipped scenario as an .ssp archive
with `pcosim export`, load it in Ecos, run it at a fixed step and print the contact force's
statistics. Ecos needs the Debian package libtbb12 (`apt-get install libtbb12`).

    python examples/ecos_ssp.py [--scenario asm2_single] [--stop-time 20]
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from ecospy import EcosSimulation

from orchestrator.ssp import load_ssp

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="asm2_single", help="a shipped scenario or a scenario file")
    ap.add_argument("--stop-time", type=float, default=20.0, help="simulated time [s]")
    ap.add_argument("--step", type=float, default=5e-4, help="communication step [s]")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ssp = Path(tmp) / "system.ssp"
        subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "export", args.scenario, "--out", str(ssp),
                        "--stop-time", str(args.stop_time)], check=True)
        sim = EcosSimulation(ssp_path=str(ssp), step_size=args.step)
        # Ecos does not apply the archive's parameter sets: give it the parameters itself
        for inst in load_ssp(ssp).instances:
            for key, value in inst.parameters.items():
                if isinstance(value, int) and not isinstance(value, bool):
                    sim.set_integer(f"{inst.name}::{key}", value)
                elif isinstance(value, float):
                    sim.set_real(f"{inst.name}::{key}", value)
                elif isinstance(value, str):
                    sim.set_string(f"{inst.name}::{key}", value)
        sim.init()
        n = round(args.stop_time / args.step)
        F = np.empty(n)
        for k in range(n):
            sim.step()
            F[k] = sim.get_real("pantograph::F_contact")
        sim.terminate()
        sim.free()
        F = F[n // 2:]
        print(f"Ecos, {n} steps of {args.step:g} s: contact force over the second half mean {F.mean():.1f} N, "
              f"std {F.std():.2f} N (raw, no low-pass), min {F.min():.1f} N, max {F.max():.1f} N")


if __name__ == "__main__":
    main()
