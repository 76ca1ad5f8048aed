"""A pcosim system in libcosim (Open Simulation Platform) through SSP: export a shipped
scenario as an .ssp archive with `pcosim export`, load it with libcosim's SSP loader, run
it at a fixed step and print the contact force's statistics.

    python examples/libcosim_ssp.py [--scenario asm2_single] [--stop-time 20]
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="asm2_single", help="a shipped scenario or a scenario file")
    ap.add_argument("--stop-time", type=float, default=20.0, help="simulated time [s]")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ssp = Path(tmp) / "system.ssp"
        subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "export", args.scenario, "--out", str(ssp),
                        "--stop-time", str(args.stop_time)], check=True)
        log_output_level(CosimLogLevel.WARNING)
        step_ns = round(args.step * 1e9)
        n = round(args.stop_time / args.step)
        exe = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
        index = {i.name.decode(): i.index for i in exe.slave_infos()}
        vr = {v.name.decode(): v.reference for v in exe.slave_variables(index["pantograph"])}["F_contact"]
        observer = CosimObserver.create_time_series(buffer_size=n + 16)
        exe.add_observer(observer)
        observer.start_time_series(index["pantograph"], vr, CosimVariableType.REAL)
        exe.simulate_until(n * step_ns)
        _, _, F = observer.time_series_real_samples(index["pantograph"], vr, from_step=1, sample_count=n)
        F = np.array(F)[n // 2:]
        print(f"libcosim, {n} steps of {args.step:g} s: contact force over the second half mean {F.mean():.1f} N, "
              f"std {F.std():.2f} N (raw, no low-pass), min {F.min():.1f} N, max {F.max():.1f} N")
        del exe


if __name__ == "__main__":
    main()
