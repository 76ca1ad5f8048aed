"""Drive one FMU through one FMI 2.0 call sequence, as an importing tool would, and report
the status of every call (run in a process of its own by ``test_conformance.py``).

    python conformance_driver.py FMU SEQUENCE [--unzip DIR] [--heap-jitter N] [--numpy-first]

``SEQUENCE`` is a JSON list of calls, each a list ``[op, *args]``; ``op`` may carry an
instance name, ``"b.step"``, to drive a second instance of the same FMU (default ``"a"``):

    ["instantiate"]            fmi2Instantiate(loggingOn=True); status 0, or 4 for NULL
    ["setup", t0]              fmi2SetupExperiment(startTime=t0)
    ["enter"] / ["exit"]       fmi2Enter/ExitInitializationMode
    ["set", name, value]       fmi2SetReal/Integer/String by the variable's declared type
    ["set_as", kind, var, x]   fmi2Set<kind> (Real, Integer, String) whatever the variable's
                               type; ``var`` a name or a bare value reference
    ["get", name]              fmi2GetReal/Integer/String; the value is reported too
    ["step", t, h]             fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint=True)
    ["steps", n, h]            n steps of h from the end of the last step (or t = 0)
    ["getstate", k] / ["setstate", k] / ["freestate", k]   fmi2Get/Set/FreeFMUstate, slot k
    ["serialsize", k]          fmi2SerializedFMUstateSize of slot k
    ["terminate"] / ["reset"]  fmi2Terminate / fmi2Reset
    ["lastsuccess"]            fmi2GetRealStatus(fmi2LastSuccessfulTime); the value too
    ["free"]                   fmi2FreeInstance (no status)
    ["gc"]                     collect the host's garbage (what a release too many left
                               unreferenced is freed now, not at some later moment)

Numbers may be given as the strings "nan", "inf", "-inf". The calls go to the bare ctypes
functions (fmpy's ``FMU2Slave`` wrappers would raise on a bad status). Output, one JSON
object a line: one per call (``op``, ``status``, ``value``, ``log``: what the FMU logged
during the call), then ``{"end": true, "live": n}`` with ``n`` the FMU's Python objects of
the model class still alive after every instance was freed and the garbage collected.
``--heap-jitter`` and ``--numpy-first`` change the heap layout the FMU meets.
"""
from __future__ import annotations

import argparse
import ctypes
import gc
import json
import random
import sys


def _number(x):
    if isinstance(x, str) and x in ("nan", "inf", "-inf"):
        return float(x)
    return x


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("fmu")
    ap.add_argument("sequence", help="JSON list of calls")
    ap.add_argument("--unzip", help="an extracted copy of the FMU to use")
    ap.add_argument("--heap-jitter", type=int, default=0,
                    help="allocate this many objects of random sizes before loading the FMU")
    ap.add_argument("--numpy-first", action="store_true", help="import numpy before fmpy")
    args = ap.parse_args(argv)

    keep = []
    if args.heap_jitter:
        rng = random.Random(args.heap_jitter)
        keep = [bytearray(rng.randrange(1, 4096)) for _ in range(args.heap_jitter)]
        del keep[::3]  # holes of assorted sizes in the heap
    if args.numpy_first:
        __import__("numpy")  # numpy loaded before the FMU: another heap layout

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                           fmi2FMUstate, fmi2Integer, fmi2LastSuccessfulTime, fmi2Real, fmi2String,
                           fmi2ValueReference)

    md = read_model_description(args.fmu)
    unzip = args.unzip or extract(args.fmu)
    variables = {v.name: v for v in md.modelVariables}
    model_class = md.coSimulation.modelIdentifier

    log: list = []

    def logger(env, instance, status, category, message):
        log.append([status, (message or b"").decode("utf-8", "replace")])

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    try:
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(ctypes.byref(callbacks))
    except ImportError:  # pragma: no cover
        pass

    instances: dict = {}
    states: dict = {}
    next_time: dict = {}

    def emit(**record):
        print(json.dumps(record), flush=True)

    for call in json.loads(args.sequence):
        op, *a = call
        name, _, op = op.rpartition(".")
        name = name or "a"
        a = [_number(x) for x in a]
        log.clear()
        status, value = None, None
        if op == "gc":
            emit(op=op, collected=gc.collect())
            continue
        if op == "instantiate":
            f = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=model_class,
                          instanceName=name)
            try:
                f.instantiate(callbacks=callbacks, loggingOn=True)
                status = 0
            except Exception:  # fmpy raises when fmi2Instantiate returns NULL
                status = 4
            instances[name] = f
            next_time[name] = 0.0
            emit(op=op, inst=name, status=status, log=list(log))
            continue
        f = instances[name]
        fn = f._functions
        c = f.component
        if op == "setup":
            status = fn["fmi2SetupExperiment"](c, 0, 0.0, a[0] if a else 0.0, 0, 0.0)
            next_time[name] = a[0] if a else 0.0
        elif op == "enter":
            status = fn["fmi2EnterInitializationMode"](c)
        elif op == "exit":
            status = fn["fmi2ExitInitializationMode"](c)
        elif op == "set_as":
            ctype = {"Real": fmi2Real, "Integer": fmi2Integer, "String": fmi2String}[a[0]]
            ref = a[1] if isinstance(a[1], int) else variables[a[1]].valueReference
            x = a[2].encode() if a[0] == "String" else a[2]
            status = fn[f"fmi2Set{a[0]}"](c, (fmi2ValueReference * 1)(ref), 1, (ctype * 1)(x))
        elif op in ("set", "get"):
            v = variables[a[0]]
            vr = (fmi2ValueReference * 1)(v.valueReference)
            kind = {"Real": ("Real", fmi2Real), "Integer": ("Integer", fmi2Integer),
                    "Enumeration": ("Integer", fmi2Integer), "Boolean": ("Integer", fmi2Integer),
                    "String": ("String", fmi2String)}[v.type]
            suffix = "Boolean" if v.type == "Boolean" else kind[0]
            if op == "set":
                x = a[1].encode() if kind[0] == "String" else a[1]
                buf = (kind[1] * 1)(x)
                status = fn[f"fmi2Set{suffix}"](c, vr, 1, buf)
            else:
                buf = (kind[1] * 1)()
                status = fn[f"fmi2Get{suffix}"](c, vr, 1, buf)
                value = buf[0].decode() if kind[0] == "String" and buf[0] is not None else buf[0]
        elif op == "step":
            status = fn["fmi2DoStep"](c, a[0], a[1], 1)
            if status == 0:
                next_time[name] = a[0] + a[1]
        elif op == "steps":
            for _ in range(int(a[0])):
                t = next_time[name]
                status = fn["fmi2DoStep"](c, t, a[1], 1)
                if status != 0:
                    break
                next_time[name] = t + a[1]
        elif op == "getstate":
            states[a[0]] = fmi2FMUstate()
            status = fn["fmi2GetFMUstate"](c, ctypes.byref(states[a[0]]))
        elif op == "setstate":
            status = fn["fmi2SetFMUstate"](c, states[a[0]])
        elif op == "freestate":
            status = fn["fmi2FreeFMUstate"](c, ctypes.byref(states.pop(a[0])))
        elif op == "serialsize":
            size = ctypes.c_size_t()
            status = fn["fmi2SerializedFMUstateSize"](c, states[a[0]], ctypes.byref(size))
            value = size.value
        elif op == "terminate":
            status = fn["fmi2Terminate"](c)
        elif op == "reset":
            status = fn["fmi2Reset"](c)
            next_time[name] = 0.0
        elif op == "lastsuccess":
            x = fmi2Real()
            status = fn["fmi2GetRealStatus"](c, fmi2LastSuccessfulTime, ctypes.byref(x))
            value = x.value
        elif op == "free":
            fn["fmi2FreeInstance"](c)
            del instances[name]
        else:
            raise SystemExit(f"unknown call {op!r}")
        emit(op=op, inst=name, args=a, status=status, value=value, log=list(log))

    del keep
    gc.collect()
    live = sum(1 for o in gc.get_objects() if type(o).__name__ == model_class)
    emit(end=True, live=live)
    return 0


if __name__ == "__main__":
    sys.exit(main())
