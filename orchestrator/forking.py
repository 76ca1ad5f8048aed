"""Helper processes forked from a run: when it may fork, and the fork context.

A run forks copies of itself for work beside it (the error estimate's companion runs, the
figures). Forking is safe where the system has fork and the process has a single thread
(a thread holding a lock at the fork would leave the copy waiting on it for ever) and is not
a daemonic worker (which may not have children).
"""
from __future__ import annotations

import multiprocessing
import sys
import threading

__all__ = ["can_fork", "fork_context"]


def can_fork() -> bool:
    """Whether this process may fork helpers."""
    return ("fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1
            and not multiprocessing.current_process().daemon)


def fork_context():
    """multiprocessing's fork context, with this process's standard streams flushed first
    (what is buffered here must not be written again by a copy)."""
    sys.stdout.flush()
    sys.stderr.flush()
    return multiprocessing.get_context("fork")
