"""The command-line options every campaign shares, and how its refusals are printed.

``--jobs N`` (local processes, the default executor), ``--workers N`` (a Dask LocalCluster of
N processes on this machine), ``--scheduler tcp://HOST:PORT`` (a running Dask cluster),
``--new`` (delete this campaign's stored results in ``--out`` and start over) and
``--no-progress``. :func:`run_command` turns a :class:`~.errors.CampaignError` into
``--flag: message`` on stderr and exit status 2, and Ctrl-C into one line and status 130,
never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from haptic_codegen.runtime.campaign.errors import (
    CampaignError,
    CampaignInterruptedError,
    ExecutorError,
)
from haptic_codegen.runtime.campaign.executors import (
    DaskExecutor,
    Executor,
    InlineExecutor,
    ProcessExecutor,
    scheduler_address,
)

__all__ = ["INTERRUPTED", "USAGE", "add_arguments", "check_arguments", "executor_from",
           "run_command"]

#: Exit status of a refused command line or campaign folder.
USAGE = 2
#: Exit status after Ctrl-C (128 + SIGINT).
INTERRUPTED = 130


def add_arguments(parser: argparse.ArgumentParser, jobs: int = 2, scope: str = "") -> None:
    """Add the campaign options to ``parser``.

    Args:
        parser: The subcommand's parser.
        jobs: Default of ``--jobs``.
        scope: A prefix for the help texts (e.g. ``"sweep: "`` where other subcommands share
            the parser).
    """
    group = parser.add_argument_group("campaign (results store in --out, executors)")
    group.add_argument("--jobs", type=int, default=jobs,
                       help=f"{scope}local processes (default {jobs}; 1 runs in this process)")
    group.add_argument("--workers", type=int, default=None, metavar="N",
                       help=f"{scope}start a Dask LocalCluster of N processes on 127.0.0.1")
    group.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help=f"{scope}run on a running Dask cluster (`dask scheduler`)")
    group.add_argument("--new", action="store_true",
                       help=f"{scope}delete this campaign's results in --out, start over")
    group.add_argument("--no-progress", action="store_true", help=f"{scope}no progress bar")


def check_arguments(arguments: argparse.Namespace) -> None:
    """Refuse bad executor options before anything is opened or started.

    Raises:
        ExecutorError: ``--jobs``/``--workers`` < 1, both ``--workers`` and ``--scheduler``,
            a ``--scheduler`` that is not ``tcp://HOST:PORT``.
    """
    if arguments.jobs < 1:
        raise ExecutorError("--jobs", f"{arguments.jobs} processes: expected an integer >= 1")
    if arguments.workers is not None and arguments.workers < 1:
        raise ExecutorError("--workers", f"{arguments.workers} workers: expected an integer "
                                         f">= 1")
    if arguments.scheduler is not None and arguments.workers is not None:
        raise ExecutorError("--workers", "give --workers N (a cluster on this machine) or "
                                         "--scheduler ADDRESS (a running one), not both")
    if arguments.scheduler is not None:
        scheduler_address(arguments.scheduler)


def executor_from(arguments: argparse.Namespace) -> Executor:
    """The executor the options name (local processes unless ``--workers``/``--scheduler``).

    Raises:
        ExecutorError: conflicting or out-of-range options, an unreachable scheduler.
    """
    check_arguments(arguments)
    if arguments.scheduler is not None:
        return DaskExecutor(scheduler=arguments.scheduler)
    if arguments.workers is not None:
        return DaskExecutor(workers=arguments.workers)
    if arguments.jobs == 1:
        return InlineExecutor()
    return ProcessExecutor(arguments.jobs)


def run_command(body: Callable[[], int]) -> int:
    """Run a campaign command; refusals as ``--flag: message`` (status 2), Ctrl-C as 130."""
    try:
        return body()
    except CampaignInterruptedError as error:
        print(error, file=sys.stderr)
        return INTERRUPTED
    except CampaignError as error:
        print(f"{error.flag}: {error}", file=sys.stderr)
        return USAGE
    except KeyboardInterrupt:
        print("interrupted before any job ran; nothing was lost", file=sys.stderr)
        return INTERRUPTED
