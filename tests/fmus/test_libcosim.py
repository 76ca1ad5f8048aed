"""The built FMUs in libcosim (Open Simulation Platform, through libcosimpy) agree with our master.

The single-pantograph ASM2 scenario runs in libcosim's fixed-step algorithm (a Jacobi
scheme: every FMU steps from the values transferred at the end of the previous step) and in
``run_scenario(..., algorithm="jacobi")`` at the same 1 ms step; the contact force and the
wire height must agree at every communication point.

How the two masters line up (read from libcosim 0.11's ``fixed_step_algorithm``,
``slave_simulator`` and ``execution``, and checked by the tests below):

* Initialisation. libcosim sets the initial values, enters initialisation mode in every FMU,
  exchanges the connected values N times *in initialisation mode* (N = number of FMUs) and
  then exits initialisation in all FMUs together. CatenaryASM2 therefore computes its
  outputs when they are first read in initialisation mode, so the pantograph leaves
  initialisation in static contact with the real wire height (our master instead exits the
  catenary first and hands its outputs on; both give the same start).
* Sampling. libcosim reads every exposed output right after each step, before the
  transfer sets the new inputs, and its observers sample those values; our recorder also
  reads the outputs after the step and before the next inputs are set. So sample k is the
  state at t_k in both. Step 0 is the state after initialisation.

Tolerance. The runs are not bit-identical because libcosim passes fmi2DoStep the step size
as a difference of doubles, ``double(t_{k+1}) - double(t_k)`` (t counted in integer ns),
which differs from 0.001 by up to 1.1e-16 s; we pass ``step_ticks / 1e9`` = 0.001 every
step. Measured over 3 s: max |dF| ~ 1e-10 N on ~200 N. The test asks for 1e-9 relative to
the largest value: about 2000 times the round-off, and many orders of magnitude below any
real difference in the scheme (a one-step misalignment of the wire height changes the force
by several newtons).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

libcosimpy = pytest.importorskip("libcosimpy", reason="libcosimpy (Open Simulation Platform) is not installed")

from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402
from libcosimpy._internal import get_last_error_message  # noqa: E402

from orchestrator.run import run_scenario  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402
from orchestrator.shipped import SCENARIO_DIR  # noqa: E402

SCENARIO = SCENARIO_DIR / "asm2_single.toml"
STEP = 1e-3  # s
STEP_NS = 1_000_000
STOP = 3.0  # s
N_STEPS = 3000
REL_TOL = 1e-9


class _LibcosimRun:
    """The scenario's two FMUs in a libcosim execution with a time-series observer."""

    def __init__(self, scenario, fmu_dir: Path, n_samples: int, connect_z_wire: bool) -> None:
        log_output_level(CosimLogLevel.WARNING)
        self.exe = CosimExecution.from_step_size(STEP_NS)
        self.slaves = {}  # keep the local slaves alive as long as the execution
        self.index, self.vars = {}, {}
        for inst in scenario.instances:
            slave = CosimLocalSlave(str(fmu_dir / f"{inst.fmu}.fmu"), inst.name)
            i = self.exe.add_local_slave(slave)
            assert i >= 0, get_last_error_message()
            self.slaves[inst.name], self.index[inst.name] = slave, i
            self.vars[inst.name] = {v.name.decode(): (v.reference, CosimVariableType(v.type))
                                    for v in self.exe.slave_variables(i)}
            self._set_parameters(inst.name, inst.parameters)
        self.connected = []
        for c in scenario.connections:
            if c.target == "pantograph.z_wire" and not connect_z_wire:
                continue
            self.connect(c.source, c.target)
        self.observer = CosimObserver.create_time_series(buffer_size=n_samples + 16)
        assert self.exe.add_observer(self.observer)
        self.manipulator = CosimManipulator.create_override()
        assert self.exe.add_manipulator(self.manipulator)

    def ref(self, name: str):
        inst, var = name.split(".", 1)
        vr, typ = self.vars[inst][var]
        return self.index[inst], vr, typ

    def _set_parameters(self, inst: str, params: dict) -> None:
        setters = {CosimVariableType.REAL: (self.exe.real_initial_value, float),
                   CosimVariableType.INTEGER: (self.exe.integer_initial_value, int),
                   CosimVariableType.BOOLEAN: (self.exe.boolean_initial_value, bool),
                   CosimVariableType.STRING: (self.exe.string_initial_value, str)}
        for name, value in params.items():
            i, vr, typ = self.ref(f"{inst}.{name}")
            setter, cast = setters[typ]
            assert setter(i, vr, cast(value)), f"{inst}.{name}: {get_last_error_message()}"

    def set_initial(self, name: str, value: float) -> None:
        i, vr, _ = self.ref(name)
        assert self.exe.real_initial_value(i, vr, value), get_last_error_message()

    def connect(self, source: str, target: str) -> None:
        (si, svr, _), (ti, tvr, _) = self.ref(source), self.ref(target)
        assert self.exe.connect_real_variables(si, svr, ti, tvr) == 0, get_last_error_message()
        self.connected.append((source, target))

    def observe(self, *names: str) -> None:
        for name in names:
            i, vr, typ = self.ref(name)
            assert self.observer.start_time_series(i, vr, typ), get_last_error_message()

    def step(self, n: int = 1) -> None:
        assert self.exe.step(n), get_last_error_message()

    def samples(self, name: str, first: int, last: int):
        """(time [ns], step, value) of steps first..last. libcosimpy trims its result by counting
        step numbers equal to 0, which drops one sample whenever step 0 is asked for, so step 0
        is fetched on its own (two slots: one is the trimmed 0)."""
        i, vr, _ = self.ref(name)
        if first == 0:
            t0, s0, v0 = self.observer.time_series_real_samples(i, vr, from_step=0, sample_count=2)
            assert list(s0) == [0]
            if last == 0:
                return np.array(t0), np.array(s0), np.array(v0)
            t, s, v = self.samples(name, 1, last)
            return np.r_[t0, t], np.r_[s0, s], np.r_[v0, v]
        t, s, v = self.observer.time_series_real_samples(i, vr, from_step=first, sample_count=last - first + 1)
        return np.array(t, dtype=np.int64), np.array(s, dtype=np.int64), np.array(v)

    def close(self) -> None:
        del self.exe  # the execution first: it owns the FMU instances
        self.observer = self.manipulator = None
        self.slaves.clear()


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIO).with_run(error_estimate=False)


def test_libcosim_initialises_the_pantograph_on_the_real_wire(scenario, fmu_dir):
    """libcosim hands outputs over in initialisation mode: the catenary's are valid there."""
    lc = _LibcosimRun(scenario, fmu_dir, 2, connect_z_wire=True)
    try:
        lc.observe("pantograph.z_head", "pantograph.F_contact", "catenary.z_wire_1")
        lc.step(1)
        _, _, z_head = lc.samples("pantograph.z_head", 0, 1)
        _, _, force = lc.samples("pantograph.F_contact", 0, 1)
        _, _, z_wire = lc.samples("catenary.z_wire_1", 0, 0)
    finally:
        lc.close()
    pan = scenario.instance("pantograph").parameters
    k_h = 50_000.0  # Pantograph3Mass default, not set by the scenario
    assert z_wire[0] > 5.0
    assert z_head[0] == pytest.approx(z_wire[0] + pan["F_static"] / k_h, rel=1e-12)
    assert force[0] == pytest.approx(pan["F_static"], rel=1e-12) and force[1] > 0.0  # in contact


def test_libcosim_matches_jacobi_asm2_single(scenario, fmu_dir):
    ours = run_scenario(scenario.with_run(stop_time=STOP, step=STEP), build_dir=fmu_dir, progress=False,
                        algorithm="jacobi", write_plots=False)
    assert ours.outcome.status == "completed", ours.outcome.message
    assert ours.time.size == N_STEPS + 1

    t_wall = time.perf_counter()
    lc = _LibcosimRun(scenario, fmu_dir, N_STEPS + 1, connect_z_wire=True)
    try:
        lc.observe("pantograph.F_contact", "catenary.z_wire_1", "catenary.x_1")
        lc.step(N_STEPS)
        assert lc.exe.status().current_time == N_STEPS * STEP_NS
        got = {name: lc.samples(name, 0, N_STEPS) for name in ("pantograph.F_contact", "catenary.z_wire_1",
                                                               "catenary.x_1")}
    finally:
        lc.close()
    t_wall = time.perf_counter() - t_wall

    for name, (t_ns, steps, values) in got.items():
        np.testing.assert_array_equal(steps, np.arange(N_STEPS + 1))
        np.testing.assert_array_equal(t_ns, np.round(ours.time * 1e9).astype(np.int64))  # same t_k
        ref = ours.data[name]
        scale = float(np.max(np.abs(ref)))
        err = float(np.max(np.abs(values - ref)))
        assert err <= REL_TOL * scale, f"{name}: max |libcosim - ours| = {err:.3e} (scale {scale:.3g})"
    F = got["pantograph.F_contact"][2]
    # the comparison is not vacuous: the force really varies and stays in contact
    assert F.min() > 0.0 and F.max() - F.min() > 20.0
    assert t_wall < 60.0
