"""Where a campaign's jobs run: this process, local worker processes, or a Dask cluster.

Every executor maps a picklable job function over :class:`~.spec.Job` payloads and yields
``(job, result)`` as each finishes (in any order: the store keys the results). A job that
raises stops the campaign with :class:`~.errors.JobFailedError` naming its key; the finished
jobs are already stored. :meth:`Executor.abort` (on Ctrl-C) stops at once: queued jobs are
cancelled and running ones killed, since a campaign re-runs every unstored job anyway.

* :class:`InlineExecutor`: this process, one job at a time (``--jobs 1``).
* :class:`ProcessExecutor`: ``--jobs N`` local worker processes (the default). They ignore
  Ctrl-C and die with the parent, even after SIGKILL (:mod:`.workers`).
* :class:`DaskExecutor`: Dask distributed. ``scheduler="tcp://HOST:PORT"`` (``--scheduler``)
  uses a running cluster whose workers have the same haptic-codegen installed (checked:
  package version and generated-manifest hash); ``workers=N`` (``--workers``) starts a
  ``LocalCluster`` of N single-threaded worker processes bound to 127.0.0.1 and stops it on
  close. Dask's worker processes exit when their parent dies (within ~2 s of a SIGKILL,
  measured; tested in tests/test_campaign_dask.py).

Every worker process runs one job at a time with its BLAS threads pinned to one
(:func:`~.workers.pin_blas_threads`); :meth:`Executor.prepare` runs a campaign's setup (its
imports and caches) once in every worker before the first job, so that a cluster's spawned
workers start warm like the forked local ones.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import logging
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import uuid
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from types import TracebackType
from typing import Any

from haptic_codegen.runtime.campaign.errors import ExecutorError, JobFailedError
from haptic_codegen.runtime.campaign.spec import Job, code_version
from haptic_codegen.runtime.campaign.workers import pin_blas_threads, run_prepared, start_worker

__all__ = ["LOCAL_CLUSTER_CONFIG", "DaskExecutor", "Executor", "InlineExecutor", "ProcessExecutor",
           "scheduler_address"]

JobFunction = Callable[[Any], Any]

#: Dask settings of a LocalCluster this module starts (its scheduler runs in this process).
#: Idle, a 2-worker cluster took 5.9 % of a core in this process and 4.4 % in each worker
#: with distributed's defaults, 2.2 % and 0.85 % with these (measured here, 20 s each):
#: no statistical profiler in the workers (it samples the running task's stack every 10 ms)
#: and the event loops' health tick every 0.5 s instead of 20 ms (it only times how long a
#: loop was blocked, for a warning).
LOCAL_CLUSTER_CONFIG: dict[str, object] = {"distributed.worker.profile.enabled": False,
                                           "distributed.admin.tick.interval": "500ms"}


class Executor(ABC):
    """Runs job functions; a context manager that releases its workers on exit.

    Attributes:
        description: What runs the jobs, for messages (e.g. ``"2 local processes"``).
        workers: How many jobs run at once.
    """

    description: str = ""
    workers: int = 1

    @abstractmethod
    def map_unordered(self, function: JobFunction, jobs: Sequence[Job]
                      ) -> Iterator[tuple[Job, Any]]:
        """Run ``function(job.payload)`` for every job; yield ``(job, result)`` as they finish.

        Raises:
            JobFailedError: a job raised (naming its key and the error).
        """

    def prepare(self, setup: Callable[[], object]) -> None:
        """Run ``setup()`` once in every worker before its first job (warm-up).

        Args:
            setup: A picklable callable without arguments (imports, caches); what it returns
                is ignored. In this process (inline) it runs at once.
        """
        setup()

    def abort(self) -> None:  # noqa: B027 (optional hook: the inline executor has nothing)
        """Stop at once: cancel queued jobs, kill running ones (called on Ctrl-C)."""

    def close(self) -> None:  # noqa: B027
        """Release the workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        if error is not None:
            self.abort()
        self.close()


class InlineExecutor(Executor):
    """Every job in this process, in order (no pickling: any callable works)."""

    description = "this process"

    def map_unordered(self, function: JobFunction, jobs: Sequence[Job]
                      ) -> Iterator[tuple[Job, Any]]:
        """See :meth:`Executor.map_unordered`."""
        for job in jobs:
            try:
                result = function(job.payload)
            except Exception as error:
                raise JobFailedError(job.key, error) from error
            yield job, result


class ProcessExecutor(Executor):
    """``workers`` local processes that ignore Ctrl-C and die with this process.

    Args:
        workers: Number of processes (>= 1).

    Raises:
        ExecutorError: ``workers`` < 1 (flag ``--jobs``).
    """

    def __init__(self, workers: int) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ExecutorError("--jobs", f"{workers!r} processes: expected an integer >= 1")
        self.workers, self.description = workers, f"{workers} local processes"
        # fork keeps the parent's imports (CasADi, the generated modules): no start-up cost
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._pool = ProcessPoolExecutor(max_workers=workers,
                                         mp_context=multiprocessing.get_context(method),
                                         initializer=start_worker, initargs=(os.getpid(),))
        self._setups: list[tuple[str, Callable[[], object]]] = []
        self._futures: dict[Future[Any], Job] = {}

    def prepare(self, setup: Callable[[], object]) -> None:
        """Run ``setup`` once in every worker process, before its next job.

        A worker that started before (or after) the setup was given runs it once, before
        the first job it takes (:func:`~.workers.run_prepared`).
        """
        self._setups.append((uuid.uuid4().hex, setup))

    def map_unordered(self, function: JobFunction, jobs: Sequence[Job]
                      ) -> Iterator[tuple[Job, Any]]:
        """See :meth:`Executor.map_unordered`."""
        if self._setups:
            function = functools.partial(run_prepared, tuple(self._setups), function)
        self._futures = {self._pool.submit(function, job.payload): job for job in jobs}
        for future in as_completed(list(self._futures)):
            job = self._futures.pop(future)
            try:
                result = future.result()
            except Exception as error:
                raise JobFailedError(job.key, error) from error
            yield job, result

    def abort(self) -> None:
        """Cancel the queue, kill the worker processes (SIGKILL), do not wait for jobs."""
        for future in self._futures:
            future.cancel()
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        for process in processes:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                process.kill()
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            with contextlib.suppress(OSError, ValueError, AssertionError, AttributeError):
                process.join(0.5)
        # The pool's manager thread closes its wake-up pipe when it sees the workers gone;
        # concurrent.futures' exit hook writes to that pipe. Let the thread finish first, or
        # the hook can write to the closing pipe and print a traceback at exit (EBADF, a race
        # of CPython 3.11's ProcessPoolExecutor, seen about once in a few dozen Ctrl-Cs).
        manager = getattr(self._pool, "_executor_manager_thread", None)
        if isinstance(manager, threading.Thread):
            manager.join(2.0)
        # The join narrows the race but does not close it (CI saw it again): the exit hook
        # calls this executor's wake-up, whose pipe the dying manager may have closed. The
        # wake-up of an aborted pool has nothing left to wake, so an OSError there is moot.
        wakeup = getattr(self._pool, "_executor_manager_thread_wakeup", None)
        if wakeup is not None and hasattr(wakeup, "wakeup"):
            wakeup.wakeup = _quiet(wakeup.wakeup)

    def close(self) -> None:
        """Shut the pool down (its processes are idle or already gone)."""
        self._pool.shutdown(wait=True, cancel_futures=True)


def _quiet(wake: Callable[[], None]) -> Callable[[], None]:
    """``wake`` with an OSError (a closed pipe) suppressed."""
    def quiet() -> None:
        with contextlib.suppress(OSError):
            wake()

    return quiet


def scheduler_address(address: str) -> str:
    """``tcp://HOST:PORT`` checked, or :class:`ExecutorError` naming ``--scheduler``."""
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls") or not host or not port.isdigit() or not (
            0 < int(port) < 65536):
        raise ExecutorError("--scheduler", f"{address!r} is not a scheduler address: expected "
                                           f"tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786, as "
                                           f"printed by `dask scheduler`)")
    return address


class DaskExecutor(Executor):
    """Dask distributed: a running cluster (``scheduler``) or a LocalCluster (``workers``).

    Args:
        scheduler: ``tcp://HOST:PORT`` of a running scheduler; None to start a LocalCluster.
        workers: LocalCluster size (>= 1; ignored with ``scheduler``).
        processes: LocalCluster workers as processes (True) or threads of this process.
        timeout_s: How long to wait for the scheduler [s].

    Raises:
        ExecutorError: an unreachable or malformed scheduler (``--scheduler``), workers that
            run another haptic-codegen build, or a bad ``workers`` (``--workers``).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 processes: bool = True, timeout_s: float = 10.0) -> None:
        from distributed import Client, LocalCluster

        self._cluster: Any = None
        self._futures: list[Any] = []
        self._aborted = False
        if scheduler is not None:
            address = scheduler_address(scheduler)
            try:
                self._client = Client(address, timeout=timeout_s, set_as_default=False)
            except (OSError, TimeoutError) as error:
                raise ExecutorError("--scheduler", f"cannot reach {address} ({error}); start "
                                                   f"`dask scheduler` and `dask worker "
                                                   f"{address}` there, or use --workers N for "
                                                   f"a cluster on this machine") from None
            self._check_workers(address)
            self._register(_pin_blas_threads, "haptic-codegen-blas-threads", "--scheduler")
            self.workers = max(1, sum(self._client.nthreads().values()))
            self.description = f"Dask cluster {address} ({self.workers} worker threads)"
            return
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ExecutorError("--workers", f"{workers!r} workers: expected an integer >= 1")
        # The worker processes inherit an ignored SIGINT: Ctrl-C reaches only this process
        # (which stops them); "port 8787 in use" is another cluster's HTTP server.
        import dask

        with warnings.catch_warnings(), _sigint_ignored(), dask.config.set(LOCAL_CLUSTER_CONFIG):
            warnings.simplefilter("ignore", UserWarning)
            self._cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=processes,
                host="127.0.0.1", protocol="tcp://", dashboard_address=None,
                worker_dashboard_address=None,
                silence_logs=logging.CRITICAL)
        self._client = Client(self._cluster, set_as_default=False)
        self._register(_pin_blas_threads, "haptic-codegen-blas-threads", "--workers")
        self.workers = workers
        kind = "processes" if processes else "threads"
        self.description = f"Dask LocalCluster ({workers} {kind})"

    def _register(self, setup: Callable[[], object], name: str, flag: str) -> None:
        """Run ``setup`` on every worker now and on every worker that joins later."""
        from haptic_codegen.runtime.campaign.dask_setup import WorkerSetup

        try:
            self._client.register_plugin(WorkerSetup(setup), name=name)
        except Exception as error:
            self.close()
            raise ExecutorError(flag, f"the workers' setup {name} failed ({type(error).__name__}"
                                      f": {error}); check that the workers run this "
                                      f"haptic-codegen build") from None

    def prepare(self, setup: Callable[[], object]) -> None:
        """Run ``setup`` once on every worker (a Dask worker plugin: also on later workers).

        Raises:
            ExecutorError: the setup raised on a worker.
        """
        # one name per setup (the same setup given twice replaces itself, never doubles)
        digest = hashlib.sha256(pickle.dumps(setup)).hexdigest()[:16]
        self._register(setup, f"haptic-codegen-setup-{digest}",
                       "--scheduler" if self._cluster is None else "--workers")

    def _check_workers(self, address: str) -> None:
        """Refuse workers whose haptic-codegen differs from this one (results would mix)."""
        try:
            versions = self._client.run(code_version)
        except Exception as error:
            self._client.close()
            raise ExecutorError("--scheduler", f"the workers of {address} cannot import "
                                               f"haptic-codegen ({error}); install it there "
                                               f"(the same version)") from None
        ours = code_version()
        for worker, theirs in sorted(versions.items()):
            if theirs != ours:
                self._client.close()
                raise ExecutorError("--scheduler", f"worker {worker} runs haptic-codegen "
                                                   f"{theirs}, this process {ours}; install "
                                                   f"the same build on every worker")

    def map_unordered(self, function: JobFunction, jobs: Sequence[Job]
                      ) -> Iterator[tuple[Job, Any]]:
        """See :meth:`Executor.map_unordered`."""
        from distributed import as_completed as dask_as_completed

        token = uuid.uuid4().hex[:12]
        keys = [f"campaign-{token}-{index}" for index in range(len(jobs))]
        by_key = dict(zip(keys, jobs, strict=True))
        self._futures = self._client.map(function, [job.payload for job in jobs], key=keys,
                                         pure=False) if jobs else []
        for future in dask_as_completed(self._futures, loop=self._client.loop):
            job = by_key[future.key]
            try:
                result = future.result()
            except Exception as error:
                raise JobFailedError(job.key, error) from None
            future.release()
            yield job, result

    def abort(self) -> None:
        """Cancel every queued or running job; kill a LocalCluster's worker processes."""
        with contextlib.suppress(Exception):
            self._client.cancel(self._futures, force=True)
        self._futures = []
        if self._cluster is not None:  # kill the workers at once (their jobs re-run later)
            self._aborted = True
            from distributed.core import Status

            for nanny in list(getattr(self._cluster, "workers", {}).values()):
                with contextlib.suppress(Exception):  # a nanny closing does not restart it
                    nanny.status = Status.closing_gracefully
                process = getattr(getattr(nanny, "process", None), "process", None)
                pid = getattr(process, "pid", None)
                if pid:
                    with contextlib.suppress(OSError):
                        os.kill(pid, signal.SIGKILL)

    def close(self) -> None:
        """Close the client; stop the LocalCluster if this executor started it."""
        with contextlib.suppress(Exception):
            self._client.close(timeout=2)
        if self._cluster is not None:
            if self._aborted:
                # The worker processes are gone; a graceful close would wait for them (and
                # distributed 10 s more at exit). The scheduler's thread ends with this process.
                self._cluster.shutdown_on_close = False
            else:
                with contextlib.suppress(Exception), _quiet_stderr():
                    self._cluster.close(timeout=5)
            self._cluster = None


def _pin_blas_threads() -> None:
    """Every Dask worker's first setup: BLAS threads pinned to one (module-level: pickles)."""
    pin_blas_threads()


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT while worker processes start (they keep it ignored), then restore."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Silence distributed's shutdown chatter (killed workers) on the terminal."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)
        sys.stderr.flush()
