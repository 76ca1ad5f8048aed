"""Work-arounds for the faults of pythonfmu 0.7's native wrapper (``libpythonfmu-export``,
the FMU's shared library) that crash or corrupt a host.

* Its loader (``findClass``) releases the FMU script's module dict once more than it
  acquired it, on every instantiation: :func:`pin_globals`, called at the end of each
  script, adds the reference it takes away.
* When a Python method it calls raises, it releases the instance, its class and its log
  queue (``cleanPyObject``) but keeps the pointers, uses them in every later call and
  releases them again in ``fmi2FreeInstance``. Every exception leaving an FMI entry point
  first adds one reference to each of the three (:func:`balance_failed_call`, called by
  :mod:`pcosim_fmus.call_rules`), so that release leaves the instance intact.
* Its library destructor, run at process exit, assigns to a ``std::shared_ptr`` that the
  C++ static destructors have already destroyed, which writes into freed heap memory (the
  host then aborts: "corrupted double-linked list", or crashes, depending on the heap
  layout). :func:`pin_globals` registers an ``atexit`` hook that empties that pointer
  (``finalizePythonInterpreter``) while it is still alive, so the late assignment finds
  nothing to release.
"""
from __future__ import annotations

import atexit
import ctypes
import glob
import os
import sys

__all__ = ["pin_globals", "guard_library_exit", "balance_failed_call"]

_incref = ctypes.pythonapi.Py_IncRef
_incref.argtypes = [ctypes.py_object]
_incref.restype = None

#: shared libraries whose ``finalizePythonInterpreter`` runs at exit, by path
_EXIT_HOOKS: dict = {}
_SEARCHED: set = set()


def pin_globals(module_globals: dict) -> None:
    """Add one reference to an FMU script's module dict, never released; and arrange for the
    FMU's shared library (if this script was loaded by it) to be made safe for process exit.

    pythonfmu's loader executes the script against the module's dict and releases that dict
    once more than it acquired it, on every instantiation. A script calls this function at
    its end, which runs on every instantiation too and balances that release (the first
    instantiation runs the script twice, import and execution: one reference is surplus).
    """
    _incref(module_globals)
    script = module_globals.get("__file__")
    if script:
        guard_library_exit(os.path.dirname(os.path.abspath(script)))


def guard_library_exit(resources: str) -> None:
    """Register the ``finalizePythonInterpreter`` of the loaded FMU library next to the
    ``resources`` folder (``<fmu>/binaries/<platform>/*.so``) to run at exit.

    The wrapper keeps its Python-state object in a static ``std::shared_ptr`` and empties it
    in a library destructor that the C runtime calls after the C++ static destructors, once
    the pointer is destroyed: the assignment then releases a freed control block. Emptied
    beforehand, it holds nothing and the late assignment does nothing. In a Python host,
    Python's exit handlers run before the C runtime's; where the wrapper started Python
    itself (a C host), they run inside the static destructor's release of that object,
    where emptying the pointer once more only drops a count already at zero. Only a
    library already loaded is registered."""
    if not sys.platform.startswith("linux") or resources in _SEARCHED:
        return
    _SEARCHED.add(resources)
    for lib in sorted(glob.glob(os.path.join(os.path.dirname(resources), "binaries", "*", "*.so"))):
        if lib in _EXIT_HOOKS:
            continue
        try:
            fn = ctypes.CDLL(lib, mode=os.RTLD_NOLOAD | os.RTLD_LAZY).finalizePythonInterpreter
        except (OSError, AttributeError):  # not loaded in this process, or not pythonfmu's
            continue
        fn.argtypes, fn.restype = [], None
        if not _EXIT_HOOKS:
            atexit.register(_release_python_states)
        _EXIT_HOOKS[lib] = fn


def _release_python_states() -> None:
    for fn in _EXIT_HOOKS.values():
        fn()


def balance_failed_call(slave) -> None:
    """One more reference to what the wrapper releases when a call raises: the instance,
    its class and its log queue (only for an instance the wrapper created)."""
    if slave.__dict__.get("_pcosim_native"):
        for obj in (slave, type(slave), slave.__dict__.get("log_queue")):
            if obj is not None:
                _incref(obj)
