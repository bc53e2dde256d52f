"""Performance measures of one trial of the user study (eqs. 25-28 of paper T).

See docs/experiments.md#paper-t.

Paper T (section V-C) rates a pick-and-place trial by the mean and the maximum relative
(grip) force (paper T eq. 25), a power-based effort (paper T eq. 26), a work (paper T eq. 27) and
the absement of the
object's height (paper T eq. 28), after a 2nd-order Butterworth low-pass at 6 Hz. Each measure is
computed in two forms, chosen by ``form``:

- ``"paper"``: the equation as printed, with its frame and sampling dependences;
- ``"invariant"``: a variant that does not depend on the choice of the world frame (origin
  and orientation) nor on the sampling. Where the printed form already is origin-independent
  (paper T eqs. 25-27 take no position), the variant removes the remaining frame or sampling
  dependence; each function's docstring says exactly what differs.

The measures are independent of the simulation: they take sampled time series (time [s],
shape (n,); signals shape (n,) or (n, d)) from a simulator or a log.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import trapezoid
from scipy.signal import butter, filtfilt

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    InputShapeError,
    NonFiniteInputError,
)

__all__ = [
    "CUTOFF_HZ",
    "FILTER_ORDER",
    "MEASURE_NAMES",
    "Form",
    "TrialMeasures",
    "absement",
    "lowpass_zero_phase",
    "max_relative_force",
    "mean_relative_force",
    "power_effort",
    "sample_rate_hz",
    "trial_measures",
    "work",
]

FloatArray = NDArray[np.float64]
Form = Literal["paper", "invariant"]

#: Cut-off [Hz] and order of the Butterworth low-pass of paper T, section V-C ("Data analysis").
CUTOFF_HZ = 6.0
FILTER_ORDER = 2

#: The five measures of paper T eqs. 25-28, as named in TrialMeasures (the study statistics use
#: these).
MEASURE_NAMES = ("mean_relative_force", "max_relative_force", "power_effort", "work", "absement")

_FORMS = ("paper", "invariant")


def _array(function: str, argument: str, value: ArrayLike) -> FloatArray:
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


def _time(function: str, time: ArrayLike, min_samples: int = 2) -> FloatArray:
    """Sample times as a finite, strictly increasing (n,) array with n >= ``min_samples``."""
    array = _array(function, "time", time)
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


def _signal(function: str, argument: str, value: ArrayLike, samples: int) -> FloatArray:
    """A finite signal of shape (n,) or (n, d), n = ``samples``, as float64."""
    array = _array(function, argument, value)
    if array.ndim not in (1, 2) or array.shape[0] != samples or array.size == 0:
        expected = (samples,) if array.ndim != 2 else (samples, max(array.shape[1], 1))
        raise InputShapeError(function, argument, array.shape, expected)
    return array


def _form(function: str, form: str) -> None:
    """Raise ArgumentRangeError unless ``form`` is "paper" or "invariant"."""
    if form not in _FORMS:
        raise ArgumentRangeError(function, "form", form, "'paper' or 'invariant'")


def _component(function: str, argument: str, signal: FloatArray, axis: int) -> FloatArray:
    """Column ``axis`` (named ``argument``) of an (n, d) signal; an (n,) signal is returned."""
    if signal.ndim == 1:
        return signal
    if isinstance(axis, bool) or not isinstance(axis, int) or not 0 <= axis < signal.shape[1]:
        raise ArgumentRangeError(
            function, argument, axis, f"an integer in [0, {signal.shape[1] - 1}] (a column)"
        )
    return signal[:, axis]


def _norm(signal: FloatArray) -> FloatArray:
    """Per-sample Euclidean norm, shape (n,) (the absolute value of an (n,) signal)."""
    return np.abs(signal) if signal.ndim == 1 else np.linalg.norm(signal, axis=1)


def _time_average(time: FloatArray, signal: FloatArray) -> float:
    """(1/T) integral of ``signal`` over ``time`` (trapezoidal rule), T = t_n - t_1."""
    return float(trapezoid(signal, time) / (time[-1] - time[0]))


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
    t = _time(function, time)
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
    t = _time(function, time, min_samples=10)
    x = _signal(function, "signal", signal, t.size)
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


def mean_relative_force(
    time: ArrayLike, relative_force: ArrayLike, *, form: Form = "paper", force_axis: int = 1
) -> float:
    """Mean relative (grip) force (eq. 25 of paper T).

    - ``"paper"``: f_bar_r,y = (1/N) sum_i f_r,y,i, the sample mean of the component along the
      world y axis (the grasp axis of paper T's setup): it changes when the world frame is
      rotated, and it weighs samples, not time.
    - ``"invariant"``: (1/T) integral ||f_r|| dt (trapezoidal rule), independent of the world
      frame's orientation and of the sampling. Neither form depends on the world origin.

    Args:
        time: Sample times, shape (n,), strictly increasing [s].
        relative_force: f_r, shape (n,) (already the grasp-axis component) or (n, d) [N].
        form: "paper" or "invariant".
        force_axis: Column of an (n, d) ``relative_force`` that is paper T's y axis.

    Returns:
        The mean relative force [N].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "mean_relative_force"
    _form(function, form)
    t = _time(function, time)
    f = _signal(function, "relative_force", relative_force, t.size)
    if form == "paper":
        return float(np.mean(_component(function, "force_axis", f, force_axis)))
    return _time_average(t, _norm(f))


def max_relative_force(
    time: ArrayLike, relative_force: ArrayLike, *, form: Form = "paper", force_axis: int = 1
) -> float:
    """Maximum relative force f_r,y^max = max(f_r,y) (paper T, after paper T eq. 25).

    The paper takes it over the lifting stage: pass that stage's samples (or use
    :func:`trial_measures` with ``lifting_window``).

    - ``"paper"``: the largest sample of the world-y component (frame-orientation dependent).
    - ``"invariant"``: the largest sample of ||f_r||.

    Args:
        time: Sample times, shape (n,), strictly increasing [s].
        relative_force: f_r, shape (n,) or (n, d) [N].
        form: "paper" or "invariant".
        force_axis: Column of an (n, d) ``relative_force`` that is paper T's y axis.

    Returns:
        The maximum relative force [N].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "max_relative_force"
    _form(function, form)
    t = _time(function, time)
    f = _signal(function, "relative_force", relative_force, t.size)
    if form == "paper":
        return float(np.max(_component(function, "force_axis", f, force_axis)))
    return float(np.max(_norm(f)))


def power_effort(
    time: ArrayLike, velocity: ArrayLike, measured_force: ArrayLike, *, form: Form = "paper"
) -> float:
    """Power-based effort (eq. 26 of paper T).

    - ``"paper"``: P = pdot_bar f_bar_m, the product of the sample means of ||pdot_i|| and
      ||f_m,i||. It is a product of averages, not an average power: a force and a speed that
      peak at different times count as much as if they peaked together.
    - ``"invariant"``: (1/T) integral ||pdot(t)|| ||f_m(t)|| dt (trapezoidal rule), the time
      average of the instantaneous product. Both forms use norms of velocities and forces, so
      both are independent of the world origin and orientation; the variant also does not
      weigh samples unevenly under non-uniform sampling.

    Args:
        time: Sample times, shape (n,), strictly increasing [s].
        velocity: pdot, object or end-effector translational velocity, shape (n,) or (n, d) [m/s].
        measured_force: f_m, the force measured by the robots, shape (n,) or (n, d) [N].
        form: "paper" or "invariant".

    Returns:
        The effort [W].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "power_effort"
    _form(function, form)
    t = _time(function, time)
    speed = _norm(_signal(function, "velocity", velocity, t.size))
    force = _norm(_signal(function, "measured_force", measured_force, t.size))
    if form == "paper":
        return float(np.mean(speed) * np.mean(force))
    return _time_average(t, speed * force)


def work(
    time: ArrayLike, velocity: ArrayLike, measured_force: ArrayLike, *, form: Form = "paper"
) -> float:
    """Work over the object manipulation stage, W = integral_0^T P dt (eq. 27 of paper T).

    Pass the manipulation stage's samples (T = t_n - t_1 is its duration).

    - ``"paper"``: P of paper T eq. 26 is one number per stage, so the integral is P T (computed as
    the
      trapezoidal integral of the constant P).
    - ``"invariant"``: integral ||pdot(t)|| ||f_m(t)|| dt, the integral of the instantaneous
      product (= T times the invariant effort). Both forms are origin-independent.

    Args:
        time: Sample times, shape (n,), strictly increasing [s].
        velocity: pdot, shape (n,) or (n, d) [m/s].
        measured_force: f_m, shape (n,) or (n, d) [N].
        form: "paper" or "invariant".

    Returns:
        The work [J].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "work"
    _form(function, form)
    t = _time(function, time)
    speed = _norm(_signal(function, "velocity", velocity, t.size))
    force = _norm(_signal(function, "measured_force", measured_force, t.size))
    if form == "paper":
        power = np.full(t.size, np.mean(speed) * np.mean(force))
        return float(trapezoid(power, t))
    return float(trapezoid(speed * force, t))


def absement(
    time: ArrayLike, position: ArrayLike, *, form: Form = "paper", vertical_axis: int = 2
) -> float:
    """Absement of the object's height, A = integral_0^T x_c,z dt (eq. 28 of paper T).

    - ``"paper"``: the integral of the absolute height x_c,z in the world frame. Translating the
      world origin by c along z changes it by c T, so it measures where the table is as much as
      how the object moved.
    - ``"invariant"``: integral (x_c,z(t) - x_c,z(t_1)) dt, the absement of the displacement
      from the start pose: invariant to any translation of the world origin.

    Args:
        time: Sample times, shape (n,), strictly increasing [s].
        position: Object position x_c, shape (n,) (already the height) or (n, d) [m].
        form: "paper" or "invariant".
        vertical_axis: Column of an (n, d) ``position`` that is the world z (vertical) axis.

    Returns:
        The absement [m s].

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "absement"
    _form(function, form)
    t = _time(function, time)
    x = _signal(function, "position", position, t.size)
    height = _component(function, "vertical_axis", x, vertical_axis)
    if form == "invariant":
        height = height - height[0]
    return float(trapezoid(height, t))


@dataclass(frozen=True)
class TrialMeasures:
    """The measures of eqs. 25-28 of paper T for one trial, in both forms (see the functions)."""

    mean_relative_force: float  # [N] eq. 25 as printed: sample mean of f_r,y, whole trial
    mean_relative_force_invariant: float  # [N] time average of ||f_r||, whole trial
    max_relative_force: float  # [N] max f_r,y over the lifting window
    max_relative_force_invariant: float  # [N] max ||f_r|| over the lifting window
    power_effort: float  # [W] eq. 26 as printed, manipulation window
    power_effort_invariant: float  # [W] time average of ||pdot|| ||f_m||, manipulation window
    work: float  # [J] eq. 27 as printed (P T), manipulation window
    work_invariant: float  # [J] integral of ||pdot|| ||f_m||, manipulation window
    absement: float  # [m s] eq. 28 as printed (absolute height), manipulation window
    absement_invariant: float  # [m s] of the height change from the window's start
    duration_s: float  # [s] whole trial
    manipulation_duration_s: float  # [s] T of paper T eqs. 27-28
    sample_rate_hz: float  # [Hz] actual sample rate used by the filter

    def value(self, measure: str, form: Form = "paper") -> float:
        """The measure named in MEASURE_NAMES, in the given form [N, W, J or m s]."""
        if measure not in MEASURE_NAMES:
            raise ArgumentRangeError("TrialMeasures.value", "measure", measure,
                                     f"one of {MEASURE_NAMES}")
        _form("TrialMeasures.value", form)
        return float(getattr(self, measure if form == "paper" else f"{measure}_invariant"))


def _window(
    function: str, argument: str, time: FloatArray, window: tuple[float, float] | None
) -> NDArray[np.bool_]:
    """Boolean mask of the samples with t0 <= t <= t1 (all samples if ``window`` is None)."""
    if window is None:
        return np.ones(time.size, dtype=bool)
    try:
        start, stop = (float(bound) for bound in window)
    except (TypeError, ValueError):
        raise ArgumentRangeError(function, argument, window, "a pair (t0, t1) in s") from None
    mask = (time >= start) & (time <= stop)
    if not (math.isfinite(start) and math.isfinite(stop) and start < stop) or mask.sum() < 2:
        raise ArgumentRangeError(
            function, argument, window,
            f"finite t0 < t1 in s holding at least 2 samples of [{time[0]}, {time[-1]}] s",
        )
    return mask


def trial_measures(
    time: ArrayLike,
    relative_force: ArrayLike,
    velocity: ArrayLike,
    measured_force: ArrayLike,
    position: ArrayLike,
    *,
    lifting_window: tuple[float, float] | None = None,
    manipulation_window: tuple[float, float] | None = None,
    force_axis: int = 1,
    vertical_axis: int = 2,
    cutoff_hz: float | None = CUTOFF_HZ,
    uniform_rtol: float = 1e-3,
) -> TrialMeasures:
    """All measures of eqs. 25-28 of paper T for one trial, in both forms.

    The force signals (``relative_force``, ``measured_force``) are low-passed over the whole
    trial first (:func:`lowpass_zero_phase`, 2nd order, ``cutoff_hz``, the trial's sample
    rate), then cut to the stage windows, so the filter's edge transients stay out of the
    windows where possible. Velocity and position are used as given.

    Args:
        time: Sample times, shape (n,), uniformly sampled, n >= 10 [s].
        relative_force: f_r, shape (n,) or (n, d) [N].
        velocity: pdot, object or end-effector velocity, shape (n,) or (n, d) [m/s].
        measured_force: f_m, shape (n,) or (n, d) [N].
        position: Object position x_c, shape (n,) (height) or (n, d) [m].
        lifting_window: (t0, t1) of the lifting stage for the maximum force [s]; None: all.
        manipulation_window: (t0, t1) of the manipulation stage for paper T eqs. 26-28 [s]; None:
            all.
        force_axis: Column of an (n, d) ``relative_force`` that is paper T's y axis.
        vertical_axis: Column of an (n, d) ``position`` that is the vertical axis.
        cutoff_hz: Filter cut-off [Hz]; None skips the filter.
        uniform_rtol: See :func:`sample_rate_hz`.

    Returns:
        The trial's TrialMeasures.

    Raises:
        InputShapeError, NonFiniteInputError, ArgumentRangeError: Bad inputs, named.
    """
    function = "trial_measures"
    t = _time(function, time, min_samples=10)
    rate = sample_rate_hz(t, uniform_rtol)
    f_r = _signal(function, "relative_force", relative_force, t.size)
    v = _signal(function, "velocity", velocity, t.size)
    f_m = _signal(function, "measured_force", measured_force, t.size)
    x = _signal(function, "position", position, t.size)
    if cutoff_hz is not None:
        f_r = lowpass_zero_phase(t, f_r, cutoff_hz, FILTER_ORDER, uniform_rtol)
        f_m = lowpass_zero_phase(t, f_m, cutoff_hz, FILTER_ORDER, uniform_rtol)
    lift = _window(function, "lifting_window", t, lifting_window)
    manip = _window(function, "manipulation_window", t, manipulation_window)
    t_m, v_m, f_m_m, x_m = t[manip], v[manip], f_m[manip], x[manip]
    return TrialMeasures(
        mean_relative_force=mean_relative_force(t, f_r, form="paper", force_axis=force_axis),
        mean_relative_force_invariant=mean_relative_force(t, f_r, form="invariant"),
        max_relative_force=max_relative_force(t[lift], f_r[lift], form="paper",
                                              force_axis=force_axis),
        max_relative_force_invariant=max_relative_force(t[lift], f_r[lift], form="invariant"),
        power_effort=power_effort(t_m, v_m, f_m_m, form="paper"),
        power_effort_invariant=power_effort(t_m, v_m, f_m_m, form="invariant"),
        work=work(t_m, v_m, f_m_m, form="paper"),
        work_invariant=work(t_m, v_m, f_m_m, form="invariant"),
        absement=absement(t_m, x_m, form="paper", vertical_axis=vertical_axis),
        absement_invariant=absement(t_m, x_m, form="invariant", vertical_axis=vertical_axis),
        duration_s=float(t[-1] - t[0]),
        manipulation_duration_s=float(t_m[-1] - t_m[0]),
        sample_rate_hz=rate,
    )
