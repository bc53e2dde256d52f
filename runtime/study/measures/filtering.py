"""The low-pass filter of the study's force signals (paper T section V-C, "Data analysis").

See docs/experiments.md#paper-t.

Paper T filters the trial's signals with a 2nd-order Butterworth low-pass at 6 Hz; here it
runs forward and backward (zero phase) at the trial's actual, checked-uniform sample rate.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import butter, filtfilt

from haptic_codegen.runtime.core.errors import ArgumentRangeError, InputShapeError
from haptic_codegen.runtime.study.measures.signals import FloatArray, as_signal, as_time

__all__ = ["CUTOFF_HZ", "FILTER_ORDER", "lowpass_zero_phase", "sample_rate_hz"]

#: Cut-off [Hz] and order of the Butterworth low-pass of paper T, section V-C ("Data analysis").
CUTOFF_HZ = 6.0
FILTER_ORDER = 2


def sample_rate_hz(time: ArrayLike, uniform_rtol: float = 1e-3) -> float:
    """The actual sample rate of a uniformly sampled trial, (n - 1) / (t_n - t_1).

    Args:
        time: Sample times, shape (n,), n >= 2, strictly increasing [s].
        uniform_rtol: Largest accepted deviation of a sample step from the mean step, relative
            to the mean step (a zero-phase IIR filter assumes uniform sampling).

    Returns:
        The sample rate [Hz].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: ``time`` is not a finite,
            strictly increasing (n,) array, or it is not uniformly sampled.
    """
    function = "sample_rate_hz"
    t = as_time(function, time)
    if not (math.isfinite(uniform_rtol) and uniform_rtol > 0.0):
        raise ArgumentRangeError(function, "uniform_rtol", uniform_rtol, "a finite value > 0")
    steps = np.diff(t)
    mean_step = (t[-1] - t[0]) / (t.size - 1)
    worst = float(np.max(np.abs(steps - mean_step)) / mean_step)
    if worst > uniform_rtol:
        raise ArgumentRangeError(
            function, "time", f"sample steps deviating by {worst:.3g} of the mean step",
            f"uniform sampling within {uniform_rtol:g} (resample the trial onto a uniform grid)",
        )
    return float(1.0 / mean_step)


def lowpass_zero_phase(
    time: ArrayLike,
    signal: ArrayLike,
    cutoff_hz: float = CUTOFF_HZ,
    order: int = FILTER_ORDER,
    uniform_rtol: float = 1e-3,
) -> FloatArray:
    """Butterworth low-pass applied forward and backward (paper T, section V-C "Data analysis").

    ``scipy.signal.butter(order, cutoff_hz, fs=f_s)`` with the trial's actual sample rate f_s,
    run by ``scipy.signal.filtfilt`` along time: zero phase, and the magnitude response is
    |H(f)|^2 = 1 / (1 + (tan(pi f / f_s) / tan(pi f_c / f_s))^(2 order)).

    Args:
        time: Sample times, shape (n,), uniformly sampled, n >= 10 (filtfilt's padding) [s].
        signal: The signal, shape (n,) or (n, d), any unit (the output has the same).
        cutoff_hz: The -3 dB frequency f_c of one pass, 0 < f_c < f_s / 2 [Hz].
        order: Filter order (paper T: 2).
        uniform_rtol: See :func:`sample_rate_hz`.

    Returns:
        The filtered signal, same shape as ``signal``.

    Raises:
        InputShapeError, NonFiniteInputError: Bad shapes or NaN/inf in ``time`` or ``signal``.
        ArgumentRangeError: Non-increasing or non-uniform ``time``, or ``cutoff_hz`` / ``order``
            out of range.
    """
    function = "lowpass_zero_phase"
    t = as_time(function, time, min_samples=10)
    x = as_signal(function, "signal", signal, t.size)
    rate = sample_rate_hz(t, uniform_rtol)
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 8:
        raise ArgumentRangeError(function, "order", order, "an integer in [1, 8]")
    if not (math.isfinite(cutoff_hz) and 0.0 < cutoff_hz < rate / 2.0):
        raise ArgumentRangeError(
            function, "cutoff_hz", cutoff_hz,
            f"in (0, f_s / 2 = {rate / 2.0:.6g}) Hz for the trial's sample rate {rate:.6g} Hz",
        )
    padding = 3 * (order + 1)
    if t.size <= padding:
        raise InputShapeError(function, "time", t.shape, (padding + 1,))
    b, a = butter(order, cutoff_hz, btype="low", fs=rate)
    return np.asarray(filtfilt(b, a, x, axis=0), dtype=np.float64)
