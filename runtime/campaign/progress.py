"""The campaign's progress bar: jobs done/total, rate and ETA, on any executor (tqdm).

The bar counts the jobs already stored (a resumed campaign starts at them) and estimates the
time left from this run's rate only. It draws on stderr when stderr is a terminal (or when
asked), and never starts tqdm's monitor thread, so no thread runs when local workers fork.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm

__all__ = ["CampaignProgress"]

tqdm.monitor_interval = 0  # no monitor thread (forked workers would copy a running thread)


class CampaignProgress:
    """``label  37/480 [00:12<02:31, 2.9 job/s]``; :meth:`advance` per stored job.

    Args:
        label: What runs (e.g. ``"study"``).
        total: Jobs of the campaign.
        done: Jobs already stored.
        enabled: Draw it; None draws when ``stream`` is a terminal.
        stream: Where to draw (stderr).
    """

    def __init__(self, label: str, total: int, done: int = 0, enabled: bool | None = None,
                 stream: TextIO | None = None) -> None:
        stream = sys.stderr if stream is None else stream
        show = stream.isatty() if enabled is None else enabled
        self._bar = tqdm(total=total, initial=done, desc=label, unit="job", file=stream,
                         disable=not show, dynamic_ncols=True, smoothing=0.1, mininterval=0.2)

    def advance(self, jobs: int = 1) -> None:
        """Count ``jobs`` more stored jobs."""
        self._bar.update(jobs)

    def close(self) -> None:
        """Finish the line."""
        self._bar.close()
