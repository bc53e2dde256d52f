"""Saving the runtime's figures: one place for the layout, resolution and closing of a figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["FIGURE_DPI", "save_figure"]

#: Resolution of every PNG the runtime writes [dots per inch].
FIGURE_DPI = 120


def save_figure(figure: plt.Figure, path: Path) -> Path:
    """Lay out ``figure``, write it to ``path`` (PNG) and close it; return ``path``."""
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)
    return path
