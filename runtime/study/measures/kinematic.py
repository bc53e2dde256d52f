"""The effort, work and absement measures of one trial (paper T eqs. 26-28).

See docs/experiments.md#paper-t.

The power-based effort (paper T eq. 26) and the work (paper T eq. 27) combine the object's
speed with the measured force; the absement (paper T eq. 28) integrates the object's height.
Each in the printed form or the invariant one (see each function).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import trapezoid

from haptic_codegen.runtime.study.measures.signals import (
    Form,
    as_signal,
    as_time,
    check_form,
    component,
    sample_norm,
    time_average,
)

__all__ = ["absement", "power_effort", "work"]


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
    check_form(function, form)
    t = as_time(function, time)
    speed = sample_norm(as_signal(function, "velocity", velocity, t.size))
    force = sample_norm(as_signal(function, "measured_force", measured_force, t.size))
    if form == "paper":
        return float(np.mean(speed) * np.mean(force))
    return time_average(t, speed * force)


def work(
    time: ArrayLike, velocity: ArrayLike, measured_force: ArrayLike, *, form: Form = "paper"
) -> float:
    """Work over the object manipulation stage, W = integral_0^T P dt (eq. 27 of paper T).

    Pass the manipulation stage's samples (T = t_n - t_1 is its duration).

    - ``"paper"``: P of paper T eq. 26 is one number per stage, so the integral is P T
      (computed as the trapezoidal integral of the constant P).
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
    check_form(function, form)
    t = as_time(function, time)
    speed = sample_norm(as_signal(function, "velocity", velocity, t.size))
    force = sample_norm(as_signal(function, "measured_force", measured_force, t.size))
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
    check_form(function, form)
    t = as_time(function, time)
    x = as_signal(function, "position", position, t.size)
    height = component(function, "vertical_axis", x, vertical_axis)
    if form == "invariant":
        height = height - height[0]
    return float(trapezoid(height, t))
