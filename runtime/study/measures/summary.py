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
shape (n,); signals shape (n,) or (n, d),
:mod:`~haptic_codegen.runtime.study.measures.signals`) from a simulator or a log. The filter
is :mod:`~haptic_codegen.runtime.study.measures.filtering`, the force measures
:mod:`~haptic_codegen.runtime.study.measures.force`, the effort, work and absement
:mod:`~haptic_codegen.runtime.study.measures.kinematic`; this module gathers them per trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from haptic_codegen.runtime.core.errors import ArgumentRangeError
from haptic_codegen.runtime.study.measures.filtering import (
    CUTOFF_HZ,
    FILTER_ORDER,
    lowpass_zero_phase,
    sample_rate_hz,
)
from haptic_codegen.runtime.study.measures.force import max_relative_force, mean_relative_force
from haptic_codegen.runtime.study.measures.kinematic import absement, power_effort, work
from haptic_codegen.runtime.study.measures.signals import (
    FloatArray,
    Form,
    as_signal,
    as_time,
    check_form,
)

__all__ = ["MEASURE_NAMES", "TrialMeasures", "trial_measures"]

#: The five measures of paper T eqs. 25-28, as named in TrialMeasures (the study statistics use
#: these).
MEASURE_NAMES = ("mean_relative_force", "max_relative_force", "power_effort", "work", "absement")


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
        check_form("TrialMeasures.value", form)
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
    t = as_time(function, time, min_samples=10)
    rate = sample_rate_hz(t, uniform_rtol)
    f_r = as_signal(function, "relative_force", relative_force, t.size)
    v = as_signal(function, "velocity", velocity, t.size)
    f_m = as_signal(function, "measured_force", measured_force, t.size)
    x = as_signal(function, "position", position, t.size)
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
