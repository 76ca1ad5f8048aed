"""Observers of an execution: they look at it after every step, read-only.

An observer has ``observe(exe, step_index)`` (step 0: after initialisation) and
``close(exe, steps)`` (at the end of the run, however it ended).
"""
from __future__ import annotations

import math
import sys

import numpy as np

from .execution import RunDiverged

__all__ = ["Recorder", "ProgressBar", "Guard", "Bound"]


class Recorder:
    """Records chosen variables (as 'instance.variable') every ``every`` steps, in memory.

    The variables must have been given to the :class:`Execution` as ``observed``: outputs are
    read with the coupled outputs after every step, so recording costs no FMI call; an input
    fed by a connection is recorded as the value the connection carries to it (its source
    output, units converted and transformed)."""

    def __init__(self, exe, variables: list[str], n_steps: int, every: int = 1):
        self.variables = list(dict.fromkeys(variables))
        self.every = every
        index = {n: i for i, n in enumerate(exe.names)}
        self._refs = []
        for ref in self.variables:
            if ref in exe.inputs:
                j, k, f, o = exe.inputs[ref]
                self._refs.append((exe.nodes[j], k, f, o))
                continue
            inst, var = ref.split(".", 1)
            node = exe.nodes[index[inst]]
            self._refs.append((node, node.out_names.index(var), None, None))
        n_rec = n_steps // every + 1
        self.t = np.full(n_rec, np.nan)
        self.data = np.full((n_rec, len(self.variables)), np.nan)
        self.n = 0

    def observe(self, exe, step_index: int) -> None:
        if step_index % self.every:
            return
        if self.n == self.t.size:  # an adaptive algorithm took more steps than the run's step makes
            grow = max(16, self.n)
            self.t = np.concatenate([self.t, np.full(grow, np.nan)])
            self.data = np.concatenate([self.data, np.full((grow, self.data.shape[1]), np.nan)])
        self.data[self.n] = [node.out[k] if f is None else f * node.out[k] + o for node, k, f, o in self._refs]
        self.t[self.n] = exe.time
        self.n += 1

    def column(self, ref: str) -> np.ndarray:
        return self.data[: self.n, self.variables.index(ref)]

    @property
    def times(self) -> np.ndarray:
        return self.t[: self.n]

    def close(self, exe, steps: int) -> None:
        """Nothing to release: the records stay in memory."""


class ProgressBar:
    """A progress bar of the run on stderr (tqdm), in steps of the run's step (what an
    adaptive algorithm advanced counts as the steps it spans), updated every 256 of them."""

    EVERY = 256

    def __init__(self, n_steps: int, step_ticks: int = 0):
        from tqdm import tqdm
        self._bar = tqdm(total=n_steps, unit="step", file=sys.stderr, mininterval=0.5, leave=False)
        self._shown = 0
        self._ticks = step_ticks

    def _done(self, exe, step_index: int) -> int:
        return exe.tick // self._ticks if self._ticks else step_index

    def observe(self, exe, step_index: int) -> None:
        done = self._done(exe, step_index)
        if done >= self._shown + self.EVERY:
            self._bar.update(done - self._shown)
            self._shown = done

    def close(self, exe, steps: int) -> None:
        self._bar.update(self._done(exe, steps) - self._shown)
        self._bar.close()


class Bound:
    """A limit on the magnitude of one output: ``|value| <= limit`` (in the output's unit)."""

    def __init__(self, ref: str, limit: float, unit: str, setting: str, si_limit: float, si_unit: str):
        self.ref, self.limit, self.unit = ref, float(limit), unit
        self.setting, self.si_limit, self.si_unit = setting, si_limit, si_unit


class Guard:
    """Stops a diverging run: after initialisation and every step it checks that every value
    the master reads is finite and that the bounded outputs (forces, wire heights) stay
    within their limits, else raises :class:`~.execution.RunDiverged` naming the instance,
    the variable, the value and the time. Put it after the recorder, so the offending
    sample is kept with the rest."""

    def __init__(self, exe, bounds: list[Bound] = ()):
        index = {n: i for i, n in enumerate(exe.names)}
        self._nodes = list(zip(exe.names, exe.nodes))
        self._bounds = []
        for b in bounds:
            inst, var = b.ref.split(".", 1)
            node = exe.nodes[index[inst]]
            if var in node.out_names:
                self._bounds.append((node, node.out_names.index(var), b))

    def observe(self, exe, step_index: int) -> None:
        for name, node in self._nodes:
            if not math.isfinite(sum(node.out)):
                for var, value in zip(node.out_names, node.out):
                    if not math.isfinite(value):
                        raise RunDiverged(name, var, exe.time, f"instance '{name}': {var} = {value} at "
                                          f"t = {exe.time:.6g} s: the run diverged")
        for node, k, b in self._bounds:
            value = node.out[k]
            if abs(value) > b.limit:
                unit = f" {b.unit}" if b.unit else ""
                si = f" ({b.si_limit:g} {b.si_unit})" if b.unit != b.si_unit else ""
                raise RunDiverged(b.ref.split(".", 1)[0], b.ref.split(".", 1)[1], exe.time,
                                  f"instance '{b.ref.split('.', 1)[0]}': {b.ref.split('.', 1)[1]} = {value:.4g}{unit} "
                                  f"at t = {exe.time:.6g} s is beyond {b.limit:g}{unit}{si} ([run] {b.setting}): "
                                  "the run diverged")

    def close(self, exe, steps: int) -> None:
        """Nothing to release."""
