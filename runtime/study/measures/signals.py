"""Sampled signals of one trial: the checks and reductions the study's measures share.

See docs/experiments.md#paper-t.

A trial is a time vector (n,) [s], finite and strictly increasing, and signals of shape (n,)
or (n, d) in any unit; every check raises the package's errors naming the function and the
argument. ``Form`` selects a measure's printed (``"paper"``) or frame- and
sampling-invariant (``"invariant"``) form.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import trapezoid

from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    InputShapeError,
    NonFiniteInputError,
)

__all__ = ["FORMS", "FloatArray", "Form", "as_array", "as_signal", "as_time", "check_form",
           "component", "sample_norm", "time_average"]

FloatArray = NDArray[np.float64]
Form = Literal["paper", "invariant"]
FORMS = ("paper", "invariant")


def as_array(function: str, argument: str, value: ArrayLike) -> FloatArray:
    """``value`` as a finite float64 array, or InputShapeError / NonFiniteInputError."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputShapeError(function, argument, (), (-1,)) from None
    if not np.all(np.isfinite(array)):
        bad = np.flatnonzero(~np.isfinite(array.ravel()))
        raise NonFiniteInputError(
            function, argument, f"{bad.size} non-finite entries (first at flat index {bad[0]})"
        )
    return array


def as_time(function: str, time: ArrayLike, min_samples: int = 2) -> FloatArray:
    """Sample times as a finite, strictly increasing (n,) array with n >= ``min_samples``."""
    array = as_array(function, "time", time)
    if array.ndim != 1 or array.size < min_samples:
        raise InputShapeError(function, "time", array.shape, (max(min_samples, array.size),))
    steps = np.diff(array)
    if np.any(steps <= 0.0):
        index = int(np.flatnonzero(steps <= 0.0)[0])
        raise ArgumentRangeError(
            function, "time", f"t[{index}] = {array[index]}, t[{index + 1}] = {array[index + 1]}",
            "strictly increasing sample times in s (sort the log and drop duplicate samples)",
        )
    return array


def as_signal(function: str, argument: str, value: ArrayLike, samples: int) -> FloatArray:
    """A finite signal of shape (n,) or (n, d), n = ``samples``, as float64."""
    array = as_array(function, argument, value)
    if array.ndim not in (1, 2) or array.shape[0] != samples or array.size == 0:
        expected = (samples,) if array.ndim != 2 else (samples, max(array.shape[1], 1))
        raise InputShapeError(function, argument, array.shape, expected)
    return array


def check_form(function: str, form: str) -> None:
    """Raise ArgumentRangeError unless ``form`` is "paper" or "invariant"."""
    if form not in FORMS:
        raise ArgumentRangeError(function, "form", form, "'paper' or 'invariant'")


def component(function: str, argument: str, signal: FloatArray, axis: int) -> FloatArray:
    """Column ``axis`` (named ``argument``) of an (n, d) signal; an (n,) signal is returned."""
    if signal.ndim == 1:
        return signal
    if isinstance(axis, bool) or not isinstance(axis, int) or not 0 <= axis < signal.shape[1]:
        raise ArgumentRangeError(
            function, argument, axis, f"an integer in [0, {signal.shape[1] - 1}] (a column)"
        )
    return signal[:, axis]


def sample_norm(signal: FloatArray) -> FloatArray:
    """Per-sample Euclidean norm, shape (n,) (the absolute value of an (n,) signal)."""
    return np.abs(signal) if signal.ndim == 1 else np.linalg.norm(signal, axis=1)


def time_average(time: FloatArray, signal: FloatArray) -> float:
    """(1/T) integral of ``signal`` over ``time`` (trapezoidal rule), T = t_n - t_1."""
    return float(trapezoid(signal, time) / (time[-1] - time[0]))
