"""What a worker of a Dask LocalCluster started by pcosim does first (a Dask preload): its log
shows errors only, and Ctrl-C, which a terminal sends to every process of the command, is left
to the client, which cancels the cases and closes the cluster."""
from __future__ import annotations

import logging
import signal
import threading

#: The loggers of Dask's that a study's terminal shows only errors of.
QUIET = ("distributed", "tornado", "asyncio")


def quiet() -> None:
    for name in QUIET:
        logging.getLogger(name).setLevel(logging.ERROR)


def dask_setup(worker) -> None:
    quiet()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
