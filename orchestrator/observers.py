"""Observers of an execution: they look at it after every step, read-only.

An observer has ``observe(exe, step_index)`` (step 0: after initialisation) and
``close(exe, steps)`` (at the end of the run, however it ended).
"""
from __future__ import annotations

import sys

import numpy as np

__all__ = ["Recorder", "ProgressBar"]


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
    """A progress bar of the steps on stderr (tqdm), updated every 256 steps."""

    EVERY = 256

    def __init__(self, n_steps: int):
        from tqdm import tqdm
        self._bar = tqdm(total=n_steps, unit="step", file=sys.stderr, mininterval=0.5, leave=False)
        self._shown = 0

    def observe(self, exe, step_index: int) -> None:
        if step_index % self.EVERY == 0 and step_index > self._shown:
            self._bar.update(step_index - self._shown)
            self._shown = step_index

    def close(self, exe, steps: int) -> None:
        self._bar.update(steps - self._shown)
        self._bar.close()
