"""A dependency-free progress bar on stderr for long runs (disabled when not a terminal)."""

from __future__ import annotations

import sys
import time

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(done, total)`` redraws ``label [#####.....] 50 % 1.2 s``; call ``close`` at the end."""

    def __init__(self, label: str, width: int = 30, enabled: bool | None = None) -> None:
        """Create a bar; ``enabled`` defaults to whether stderr is a terminal."""
        self.label, self.width = label, width
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._start = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        """Redraw at ``done`` of ``total`` steps."""
        if not self.enabled or total <= 0:
            return
        filled = round(self.width * done / total)
        elapsed = time.perf_counter() - self._start
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
                         f"{100 * done / total:3.0f} % {elapsed:.1f} s")
        sys.stderr.flush()

    def close(self) -> None:
        """Finish the line."""
        if self.enabled:
            sys.stderr.write("\n")
