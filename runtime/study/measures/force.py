"""The relative (grip) force measures of one trial (paper T eq. 25).

See docs/experiments.md#paper-t.

The mean and the maximum of the relative force f_r, each in the printed form (the world-y
component, sample statistics) or the invariant one (its norm, time statistics); neither
depends on the world origin.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from haptic_codegen.runtime.study.measures.signals import (
    Form,
    as_signal,
    as_time,
    check_form,
    component,
    sample_norm,
    time_average,
)

__all__ = ["max_relative_force", "mean_relative_force"]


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
    check_form(function, form)
    t = as_time(function, time)
    f = as_signal(function, "relative_force", relative_force, t.size)
    if form == "paper":
        return float(np.mean(component(function, "force_axis", f, force_axis)))
    return time_average(t, sample_norm(f))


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
    check_form(function, form)
    t = as_time(function, time)
    f = as_signal(function, "relative_force", relative_force, t.size)
    if form == "paper":
        return float(np.max(component(function, "force_axis", f, force_axis)))
    return float(np.max(sample_norm(f)))
