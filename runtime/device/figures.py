"""Figures of a device's experiments, the TRUE felt force drawn (docs/devices.md#experiments).

As the Pantograph's figures: every plot of an estimate has the simulated hand-handle force
F_h beside it, so that the estimate is never mistaken for what the operator feels.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.core.results import ExperimentResult

__all__ = ["save_figures"]

_MN = 1e3  # N -> mN


def _force_generation(result: ExperimentResult, folder: Path) -> list[Path]:
    """The sensor reading and F_ref of every clamp run, one panel per run."""
    labels = list(result.logs)
    figure, axes = plt.subplots(1, len(labels), figsize=(3.6 * len(labels), 3.2),
                                squeeze=False)
    for axis, label in zip(axes[0], labels, strict=True):
        log = result.logs[label]
        task = int(np.argmax(np.abs(np.nan_to_num(log["force_reference"])).max(axis=0)))
        axis.step(log["time"], log["sensor_reading"][:, task] * _MN, where="post", lw=1.0,
                  label="sensor reading")
        axis.step(log["time"], log["force_reference"][:, task] * _MN, "k--", where="post",
                  lw=1.0, label="F_ref")
        axis.set(xlabel="time [s]", ylabel=f"F, axis {task} [mN]", title=label)
        span = 3 * max(float(np.abs(log["force_reference"][:, task]).max()) * _MN, 1.0)
        axis.set_ylim(-0.5 * span, span)
    axes[0, 0].legend(fontsize=7)
    figure.suptitle("Force generation on the clamp (cf. paper P Fig. 8)")
    return [save_figure(figure, folder / "force_generation.png")]


def _observer(result: ExperimentResult, folder: Path) -> list[Path]:
    """The observer's estimate (the true F_h is 0) of every run."""
    figure, axis = plt.subplots(figsize=(6.0, 3.6))
    for label, log in result.logs.items():
        axis.plot(log["time"], log["force_estimate"][:, 0] * _MN, lw=1.0, label=label)
    axis.axhline(0.0, color="k", lw=0.8, label="true F_h = 0")
    axis.set(xlabel="time [s]", ylabel="F_hat_h, first axis [mN]",
             title="Observer without operator (cf. paper P Fig. 9)")
    axis.legend(fontsize=6)
    return [save_figure(figure, folder / "observer.png")]


def _felt(result: ExperimentResult, folder: Path, name: str) -> list[Path]:
    """TRUE felt force over the last second of the fastest hand motion, per run."""
    frequencies = {label: float(match.group(1)) for label in result.logs
                   if (match := re.search(r"_([0-9.]+)Hz", label))}
    frequency = max(frequencies.values())
    labels = [label for label, value in frequencies.items() if value == frequency]
    figure, axis = plt.subplots(figsize=(7.0, 3.8))
    for label in labels:
        log = result.logs[label]
        last = log["time"] >= log["time"][-1] - 1.0
        axis.plot(log["time"][last], log["felt_force"][last, 0] * _MN, lw=0.9, label=label)
    reference = result.logs[labels[0]]["force_reference"][0, 0] * _MN
    axis.axhline(reference, color="k", ls="--", lw=0.8, label="F_ref")
    axis.set(xlabel="time [s]", ylabel="TRUE felt force, first axis [mN]",
             title=f"Felt force, hand at {frequency:g} Hz (cf. paper P Figs. 10-11)")
    axis.legend(fontsize=6, ncol=2)
    return [save_figure(figure, folder / name)]


def _transparency(result: ExperimentResult, folder: Path) -> list[Path]:
    """Felt-force RMS against the hand frequency, per method, one panel per hand model."""
    methods = cast(list[str], result.summary["methods"])
    table = {method: cast(dict[str, dict[str, float]], result.summary[method])
             for method in methods}
    hands = [key for key in table[methods[0]] if key != "clamp"]
    figure, axes = plt.subplots(1, len(hands), figsize=(5.0 * len(hands), 3.8), squeeze=False,
                                sharey=True)
    for axis, hand in zip(axes[0], hands, strict=True):
        for method in methods:
            row = table[method][hand]
            frequencies = [float(key.split("_")[2]) for key in row]
            axis.semilogy(frequencies, [value * _MN for value in row.values()], "o-",
                          label=method)
        axis.set(xlabel="hand frequency [Hz]", title=f"hand: {hand}")
        axis.grid(True, which="both", lw=0.3)
    axes[0, 0].set_ylabel("RMS of TRUE felt force - F_ref [mN]")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle("Transparency: what the operator feels, per method")
    return [save_figure(figure, folder / "felt_force_vs_frequency.png")]


def save_figures(result: ExperimentResult, folder: Path) -> list[Path]:
    """The figures of one device experiment into ``folder``; their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    if result.name == "force-generation":
        return _force_generation(result, folder)
    if result.name == "observer":
        return _observer(result, folder)
    if result.name == "force-feeling":
        return _felt(result, folder, "force_feeling.png")
    if result.name == "transparency":
        return _transparency(result, folder) + _felt(result, folder, "felt_force_traces.png")
    return []
