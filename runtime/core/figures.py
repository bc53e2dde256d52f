"""Saving the runtime's figures: one place for the layout, resolution and closing of a figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["FIGURE_DPI", "save_figure"]

#: Resolution of every PNG the runtime writes [dots per inch].
FIGURE_DPI = 120


def save_figure(figure: plt.Figure, path: Path,
                rect: tuple[float, float, float, float] | None = None) -> Path:
    """Lay out ``figure``, write it to ``path`` (PNG) and close it; return ``path``.

    Args:
        figure: The figure.
        path: Where to write the PNG.
        rect: The part of the figure (fractions) the axes may fill, leaving room for a
            figure-level legend outside them; None for the whole figure.
    """
    figure.tight_layout(rect=rect)
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)
    return path
