"""Figures of paper P's experiments in the style of its Figs. 8-13, TRUE felt force drawn.

Each figure plots the quantity the paper plots (the observer's F_hat_h) beside what the
operator really feels (the simulated hand-handle force F_h), so that the estimate can never
be mistaken for the felt force (docs/models.md#dobc).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.results import ExperimentResult
from haptic_codegen.runtime.pantograph.safety import WORKSPACE_X_M

__all__ = ["save_figures"]

_MN = 1e3  # N -> mN


def _force_generation(result: ExperimentResult, folder: Path) -> list[Path]:
    figure, axis = plt.subplots(figsize=(7, 3.5))
    for label, log in result.logs.items():
        axis.plot(log["time"], log["sensor_reading"][:, 0] * _MN, label=f"Nano17 reading ({label})")
    first = next(iter(result.logs.values()))
    axis.plot(first["time"], first["force_reference"][:, 0] * _MN, "k--", label="F_ref")
    axis.set(xlabel="time [s]", ylabel="F_x [mN]", title="A. Force generation (cf. Fig. 8)")
    axis.legend(fontsize=8)
    return [save_figure(figure, folder / "force_generation.png")]


def _observer(result: ExperimentResult, folder: Path) -> list[Path]:
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for label, log in result.logs.items():
        axes[0].plot(log["time"], log["force_estimate"][:, 0] * _MN, label=label)
        axes[1].plot(log["time"], log["inertia_force"][:, 0] * _MN, label=label)
    axes[0].axhline(0.0, color="k", lw=0.8, label="true F_h = 0")
    axes[0].set(xlabel="time [s]", ylabel="F_hat_h,x [mN]",
                title="B(a). Estimate, no operator (cf. Fig. 9a)")
    axes[1].set(xlabel="time [s]", ylabel="F_inertia,x [mN]",
                title="B(b). Inertia force -> F_ref (cf. Fig. 9b)")
    for axis in axes:
        axis.legend(fontsize=7)
    return [save_figure(figure, folder / "observer.png")]


def _force_feeling(result: ExperimentResult, folder: Path) -> list[Path]:
    paths = []
    for speed in ("slow", "fast"):
        labels = [label for label in result.logs if label.startswith(speed)]
        figure, axes = plt.subplots(len(labels), 1, figsize=(8, 2.4 * len(labels)), sharex=True)
        for axis, label in zip(np.atleast_1d(axes), labels, strict=True):
            log = result.logs[label]
            axis.plot(log["time"], log["felt_force"][:, 0] * _MN, label="TRUE felt F_h,x")
            axis.plot(log["time"], log["force_estimate"][:, 0] * _MN, alpha=0.8,
                      label="estimate F_hat_h,x (paper's plot)")
            axis.plot(log["time"], log["force_reference"][:, 0] * _MN, "k--", label="F_ref")
            axis.set(ylabel="[mN]", title=label.replace("_", ", law "))
            _steady_limits(axis, log, log["felt_force"][:, 0] * _MN)
            axis.legend(fontsize=7, loc="upper right")
        np.atleast_1d(axes)[-1].set(xlabel="time [s]")
        number = "10" if speed == "slow" else "11"
        figure.suptitle(f"C. Force feeling, {speed} motion (cf. Fig. {number})")
        paths.append(save_figure(figure, folder / f"force_feeling_{speed}.png"))
    return paths


def _positioning(result: ExperimentResult, folder: Path) -> list[Path]:
    paths = []
    for speed, log in result.logs.items():
        x_mm = (log["position"][:, 0] - WORKSPACE_X_M[0]) * 1e3
        figure, axis = plt.subplots(figsize=(8, 3.5))
        axis.plot(x_mm, log["felt_force"][:, 1] * _MN, ".", ms=1.5, label="TRUE felt F_h,y")
        axis.plot(x_mm, log["force_estimate"][:, 1] * _MN, ".", ms=1.5, alpha=0.6,
                  label="estimate F_hat_h,y")
        axis.plot(x_mm, log["force_reference"][:, 1] * _MN, "k.", ms=1, label="F_ref")
        number = "12" if speed == "slow" else "13"
        axis.set(xlabel="X_E from the workspace's left edge [mm]", ylabel="F_y [mN]",
                 title=f"D. Positioning by force, {speed} sweep (cf. Fig. {number})")
        axis.legend(fontsize=7, markerscale=6)
        paths.append(save_figure(figure, folder / f"positioning_{speed}.png"))
    return paths


def _steady_limits(axis: plt.Axes, log: object, values: np.ndarray) -> None:
    """y-limits from the samples after 0.5 s (the start transient would squash the plot)."""
    settled = values[log["time"] >= 0.5]  # type: ignore[index]
    if settled.size:
        low, high = np.nanpercentile(settled, [0.5, 99.5])
        margin = 0.2 * (high - low) + 5.0
        axis.set_ylim(low - margin, high + margin)


_PLOTTERS = {"force-generation": _force_generation, "observer": _observer,
             "force-feeling": _force_feeling, "positioning": _positioning}


def save_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """Write the experiment's PNG figures into ``folder``; return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    return _PLOTTERS[result.name](result, folder)
