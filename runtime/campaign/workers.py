"""What a local worker process does when it starts: ignore Ctrl-C, die with its parent.

Ctrl-C in a terminal sends SIGINT to the whole foreground process group; a worker that took
it would print a ``KeyboardInterrupt`` traceback and go on or die mid-job. The parent alone
handles it (:mod:`haptic_codegen.runtime.campaign.runner`) and stops the workers itself.

A worker must not outlive its parent: a ``ProcessPoolExecutor`` worker whose parent was
killed (SIGKILL: no clean-up runs) waits on its queue for ever. On Linux the kernel sends the
worker SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread
also polls ``os.getppid()`` twice a second and exits the worker when the parent changed.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time

__all__ = ["PARENT_POLL_S", "start_worker"]

#: Interval of the parent-liveness poll [s] (the fallback where prctl is not available).
PARENT_POLL_S = 0.5
_PR_SET_PDEATHSIG = 1


def _die_with_parent_linux() -> bool:
    """Ask the kernel for SIGKILL when the parent thread exits; True when it accepted."""
    if not sys.platform.startswith("linux"):
        return False
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        return bool(libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0)
    return False


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(PARENT_POLL_S)


def start_worker(parent_pid: int) -> None:
    """Initializer of every local worker process (module-level: it pickles).

    Args:
        parent_pid: The campaign process's pid, read in the parent before the workers start.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent_linux()
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="parent-watch",
                     daemon=True).start()
