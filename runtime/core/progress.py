"""Progress of long runs on stderr, one named bar per run, through tqdm.

An experiment runs several simulations with one ``progress(done, total)`` callback; each
simulation reports from ``done = 0``. :class:`ProgressBar` opens a new bar, named
``<label>, run <n>``, whenever a run starts, and completes the previous one to 100 %, so a
bar never restarts silently and every bar ends full. Bars are drawn only on a terminal
(tqdm's ``disable=None``), so logs and CI output stay clean.
"""

from __future__ import annotations

from tqdm import tqdm

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(done, total)`` per simulation step report; ``close()`` at the end.

    Args:
        label: Name of what runs (the experiment).
        enabled: Draw bars: None (default) only on a terminal, True always, False never.
    """

    def __init__(self, label: str, enabled: bool | None = None) -> None:
        self.label = label
        self._disable = None if enabled is None else not enabled
        self._bar: tqdm | None = None
        self._runs = 0

    def __call__(self, done: int, total: int) -> None:
        """Report ``done`` of ``total`` steps of the current run (``done = 0``: a new run)."""
        if self._bar is None or done == 0 or total != self._bar.total:
            self._finish()
            self._runs += 1
            self._bar = tqdm(total=total, desc=f"{self.label}, run {self._runs}",
                             unit="tick", unit_scale=True, leave=True, disable=self._disable,
                             dynamic_ncols=True)
        self._bar.update(max(0, done - self._bar.n))

    def _finish(self) -> None:
        if self._bar is not None:
            self._bar.update(self._bar.total - self._bar.n)  # the run ran to its end
            self._bar.close()
            self._bar = None

    def close(self) -> None:
        """Complete and close the current bar."""
        self._finish()
