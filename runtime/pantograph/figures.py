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
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_X_M

__all__ = ["save_figures"]

_MN = 1e3  # N -> mN


def _force_generation(result: ExperimentResult, folder: Path) -> list[Path]:
    """A: the rendered steps, a zoom on one step (the response time), the variant apart.

    A run whose reading leaves 10x the reference range (the inertia law on the stiff
    clamp) gets its own panel, so it cannot swamp the scale of the claim.
    """
    first = next(iter(result.logs.values()))
    span = float(np.abs(first["force_reference"][:, 0]).max()) * _MN
    swamping = {label for label, log in result.logs.items()
                if np.nanmax(np.abs(log["sensor_reading"][:, 0])) * _MN > 10 * span}
    panels = 2 + bool(swamping)
    figure, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 3.6))
    step_start = 0.5  # [s] the first step of the experiment's profile
    for label, log in result.logs.items():
        if label in swamping:
            continue
        for axis in axes[:2]:
            axis.step(log["time"], log["sensor_reading"][:, 0] * _MN, where="post", lw=1.0,
                      label=f"Nano17 reading, law {label}")
    for axis in axes[:2]:
        axis.step(first["time"], first["force_reference"][:, 0] * _MN, "k--", where="post",
                  lw=1.0, label="F_ref")
        axis.set(xlabel="time [s]", ylabel="F_x [mN]")
    axes[0].set_title("A. Force generation (cf. paper P Fig. 8)")
    level = float(first["force_reference"][first["time"] >= step_start][0, 0]) * _MN
    axes[1].axhline(0.9 * level, color="k", lw=0.6, ls=":", label="90 % of the step")
    axes[1].set(xlim=(step_start - 0.002, step_start + 0.012), ylim=(-5.0, 2.2 * level),
                title="zoom on the first step: 90 % within ms")
    axes[1].legend(fontsize=7, loc="upper right")
    axes[0].legend(fontsize=7, loc="upper right")
    if swamping:
        for label in sorted(swamping):
            log = result.logs[label]
            axes[2].plot(log["time"], log["sensor_reading"][:, 0] * _MN, "C3", lw=0.6,
                         label=f"law {label} (unstable on the clamp)")
        axes[2].set(xlabel="time [s]", ylabel="F_x [mN]", title="variant on its own scale")
        axes[2].legend(fontsize=7, loc="upper right")
    return [save_figure(figure, folder / "force_generation.png")]


def _observer(result: ExperimentResult, folder: Path) -> list[Path]:
    """B: one column per F_ref, both observers in each, estimate (top) and F_inertia."""
    references = sorted({label.rsplit("_", 1)[1] for label in result.logs})
    figure, axes = plt.subplots(2, len(references), figsize=(4.2 * len(references), 6.0),
                                sharex=True, squeeze=False)
    styles = {"corrected": ("C0", "-"), "printed": ("C3", "--"), "momentum": ("C2", ":")}
    for column, reference in enumerate(references):
        for label, log in result.logs.items():
            observer, level = label.rsplit("_", 1)
            if level != reference:
                continue
            color, style = styles.get(observer, ("C7", "-."))
            name = "paper P eq. 22 as printed" if observer == "printed" else observer
            axes[0, column].plot(log["time"], log["force_estimate"][:, 0] * _MN, color=color,
                                 ls=style, lw=1.2, label=name)
            axes[1, column].plot(log["time"], log["inertia_force"][:, 0] * _MN, color=color,
                                 ls=style, lw=1.2, label=name)
        axes[0, column].axhline(0.0, color="k", lw=0.8, label="true F_h = 0")
        level_mn = float(reference.rstrip("N")) * _MN
        axes[1, column].axhline(level_mn, color="k", lw=0.8, label="F_ref")
        axes[0, column].set(title=f"F_ref = {level_mn:.0f} mN", ylabel="F_hat_h,x [mN]")
        axes[1, column].set(xlabel="time [s]", ylabel="F_inertia,x [mN]")
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    figure.suptitle("B. Observer without operator: estimate -> 0 (top), inertia force -> "
                    "F_ref (bottom) (cf. paper P Fig. 9)")
    return [save_figure(figure, folder / "observer.png")]


def _force_feeling(result: ExperimentResult, folder: Path) -> list[Path]:
    paths = []
    for speed in ("slow", "fast"):
        labels = [label for label in result.logs if label.startswith(speed)]
        figure, axes = plt.subplots(len(labels), 1, figsize=(8, 2.4 * len(labels) + 0.6),
                                    sharex=True)
        for axis, label in zip(np.atleast_1d(axes), labels, strict=True):
            log = result.logs[label]
            axis.plot(log["time"], log["felt_force"][:, 0] * _MN, label="TRUE felt F_h,x")
            # drawn wide under F_ref's dashes: where the two coincide (the literal law) it
            # shows between the dashes instead of hiding
            axis.plot(log["time"], log["force_estimate"][:, 0] * _MN, alpha=0.8, lw=2.2,
                      label="estimate F_hat_h,x (paper's plot)")
            axis.plot(log["time"], log["force_reference"][:, 0] * _MN, "k--", lw=1.0,
                      label="F_ref")
            axis.set(ylabel="[mN]", title=label.replace("_", ", law "))
            _steady_limits(axis, log, log["felt_force"][:, 0] * _MN)
        handles, names = np.atleast_1d(axes)[0].get_legend_handles_labels()
        figure.legend(handles, names, loc="lower center", ncol=3, fontsize=8, frameon=False)
        np.atleast_1d(axes)[-1].set(xlabel="time [s]")
        number = "10" if speed == "slow" else "11"
        figure.suptitle(f"C. Force feeling, {speed} motion (cf. paper P Fig. {number})")
        paths.append(save_figure(figure, folder / f"force_feeling_{speed}.png",
                                 rect=(0, 0.05, 1, 1)))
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
