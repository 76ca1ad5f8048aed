"""A thin driver of one FMU instance through fmpy's FMI 2.0 API, by variable name, with the
FMU's log captured (tests of the native FMUs against the pythonfmu ones)."""
from __future__ import annotations

import ctypes

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE


#: the messages of every instance, by instance name; one logger for all (fmpy's logger proxy
#: keeps the last logger registered in a global: each must outlive every instance)
_LOGS: dict = {}
_KEEP: list = []


def _logger(env, instance, status, category, message):
    name = (instance or b"").decode("utf-8", "replace")
    _LOGS.setdefault(name, []).append((status, (message or b"").decode("utf-8", "replace")))


_LOGGER = fmi2CallbackLoggerTYPE(_logger)


class Driver:
    """One instance of the FMU at ``path``; ``log`` holds (status, message) of every message."""

    def __init__(self, path, name: str = "inst", unzip=None):
        self.md = read_model_description(str(path))
        self.unzip = unzip or extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        name = f"{name}-{len(_KEEP)}"
        self.log = _LOGS.setdefault(name, [])
        cb = fmi2CallbackFunctions()
        cb.logger = _LOGGER
        cb.allocateMemory = defaultCallbacks.allocateMemory
        cb.freeMemory = defaultCallbacks.freeMemory
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(ctypes.byref(cb))
        _KEEP.append(cb)  # the instance may keep a pointer to its callbacks
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=cb)
        self.t = 0.0

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def set_many(self, values: dict) -> None:
        self.set(**values)

    def init(self, parameters: dict | None = None, inputs: dict | None = None) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.set_many(parameters or {})
        self.fmu.enterInitializationMode()
        self.set_many(inputs or {})
        self.fmu.exitInitializationMode()

    def reals(self, names) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vars[n].valueReference for n in names]))

    def step(self, h: float, **inputs) -> None:
        self.set_many(inputs)
        self.fmu.doStep(self.t, h)
        self.t += h

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
