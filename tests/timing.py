"""Wall-clock bounds measured on the machine that runs the test, in the same test.

A test that proves responsiveness (Ctrl-C stops a campaign within 1 s, a scan within 0.1 s)
cannot compare a wall time with a fixed number on a shared machine: under load every process
start, signal delivery and thread wake-up takes longer. These helpers measure, right before
the assertion, how long the same kind of action takes *without* the code under test on this
machine now; the tests allow the requirement plus a small multiple of it. The tests that use
them carry the ``timing`` marker (``pytest -m "not timing"`` leaves them out).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

#: The bound is the requirement plus this many times the measured baseline.
BASELINE_FACTOR = 3.0

_IDLE_CHILD = """
import sys, time
{imports}
print("ready", flush=True)
try:
    time.sleep(60)
except KeyboardInterrupt:
    sys.exit(130)
"""


def signal_exit_baseline_s(imports: str = "") -> float:
    """Seconds for an idle Python process (after ``imports``) to exit on Ctrl-C.

    The process is started in its own session and interrupted like a terminal does (SIGINT
    to its process group); the time runs from the signal to ``wait()`` returning, as in the
    tests that compare with it. The shortest of three tries (the machine's own latency, not
    a random stall).
    """
    tries = []
    for _ in range(3):
        process = subprocess.Popen([sys.executable, "-c", _IDLE_CHILD.format(imports=imports)],
                                   stdout=subprocess.PIPE, text=True, start_new_session=True)
        assert process.stdout is not None
        assert process.stdout.readline().strip() == "ready"
        start = time.perf_counter()
        os.killpg(process.pid, signal.SIGINT)
        process.wait(timeout=60)
        tries.append(time.perf_counter() - start)
        process.stdout.close()
    return min(tries)


def bound_s(requirement_s: float, baseline_s: float) -> float:
    """The allowed wall time: the requirement plus :data:`BASELINE_FACTOR` baselines [s]."""
    return requirement_s + BASELINE_FACTOR * baseline_s
