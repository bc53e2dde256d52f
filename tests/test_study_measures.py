"""Measures of the user study (eqs. 25-28 of paper T): known solutions, invariances, errors."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.study.measures.filtering import lowpass_zero_phase, sample_rate_hz
from haptic_codegen.runtime.study.measures.force import max_relative_force, mean_relative_force
from haptic_codegen.runtime.study.measures.kinematic import absement, power_effort, work
from haptic_codegen.runtime.study.measures.summary import (
    MEASURE_NAMES,
    TrialMeasures,
    trial_measures,
)

RATE = 1000.0  # [Hz] the team controller's rate (docs/models.md#arms)
DURATION = 4.0  # [s] four full periods of a 1 Hz signal


def uniform_time(duration: float = DURATION, rate: float = RATE) -> np.ndarray:
    """Uniform samples over [0, duration] at ``rate`` (both ends included)."""
    return np.linspace(0.0, duration, round(duration * rate) + 1)


def filtfilt_gain(frequency: float, rate: float, cutoff: float = 6.0, order: int = 2) -> float:
    """|H|^2 of the bilinear Butterworth low-pass applied twice (forward and backward)."""
    ratio = math.tan(math.pi * frequency / rate) / math.tan(math.pi * cutoff / rate)
    return 1.0 / (1.0 + ratio ** (2 * order))


def fitted_sine(t: np.ndarray, x: np.ndarray, frequency: float) -> tuple[float, float]:
    """Least-squares (sine, cosine) amplitudes of ``x`` at ``frequency``."""
    basis = np.column_stack([np.sin(2 * np.pi * frequency * t), np.cos(2 * np.pi * frequency * t)])
    coefficients = np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(coefficients[0]), float(coefficients[1])


def rotation_z(angle: float) -> np.ndarray:
    """A rotation of the world frame about z, (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# --- the Butterworth low-pass (paper T, section V-C) ---------------------------------------------

@pytest.mark.parametrize("rate", [1000.0, 200.0])
@pytest.mark.parametrize("frequency", [1.0, 30.0])
def test_filter_gain_is_the_analytic_butterworth_squared_at_the_trial_rate(
    rate: float, frequency: float
) -> None:
    t = uniform_time(10.0, rate)
    filtered = lowpass_zero_phase(t, np.sin(2 * np.pi * frequency * t))
    middle = (t > 2.0) & (t < 8.0)  # away from filtfilt's edge transients (tau ~ 0.04 s)
    in_phase, quadrature = fitted_sine(t[middle], filtered[middle], frequency)
    expected = filtfilt_gain(frequency, rate)
    # 1e-6 absolute: the residual edge transient after 2 s is far below that
    np.testing.assert_allclose(in_phase, expected, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(quadrature, 0.0, atol=1e-6)  # zero phase
    if frequency == 1.0:
        assert in_phase > 0.999  # 1 Hz passes nearly unchanged
    else:
        assert in_phase < 0.03  # 30 Hz: 1.6e-3 at 1 kHz, 2.5e-2 at 200 Hz


def test_filter_uses_the_actual_sample_rate() -> None:
    slow, fast = uniform_time(10.0, 200.0), uniform_time(10.0, 1000.0)
    gains = []
    for t in (slow, fast):
        filtered = lowpass_zero_phase(t, np.sin(2 * np.pi * 30.0 * t))
        middle = (t > 2.0) & (t < 8.0)
        gains.append(fitted_sine(t[middle], filtered[middle], 30.0)[0])
    # bilinear prewarping: the same 6 Hz cut-off passes 30 Hz 16x more at 200 Hz than at 1 kHz
    np.testing.assert_allclose(gains, [filtfilt_gain(30.0, 200.0), filtfilt_gain(30.0, 1000.0)],
                               rtol=1e-4)


def test_filter_keeps_constants_and_filters_columns_independently() -> None:
    t = uniform_time()
    signal = np.column_stack([np.full(t.size, 3.0), np.sin(2 * np.pi * 30.0 * t)])
    filtered = lowpass_zero_phase(t, signal)
    assert filtered.shape == signal.shape
    np.testing.assert_allclose(filtered[:, 0], 3.0, rtol=1e-12)  # DC gain 1, rounding only
    np.testing.assert_allclose(filtered[:, 1], lowpass_zero_phase(t, signal[:, 1]), atol=1e-15)


def test_sample_rate_of_a_uniform_trial() -> None:
    np.testing.assert_allclose(sample_rate_hz(uniform_time()), RATE, rtol=1e-12)


# --- paper T eq. 25 and the maximum relative force
# -------------------------------------------------------

def test_mean_and_max_of_a_constant_grip_force() -> None:
    t = uniform_time()
    force = np.tile([0.0, 12.0, 0.0], (t.size, 1))  # [N] along the grasp axis y
    for form in ("paper", "invariant"):
        np.testing.assert_allclose(mean_relative_force(t, force, form=form), 12.0, rtol=1e-14)
        np.testing.assert_allclose(max_relative_force(t, force, form=form), 12.0, rtol=1e-14)


def test_mean_and_max_of_a_linear_ramp() -> None:
    t = uniform_time()
    force = 5.0 * t  # [N], 5 N/s
    # uniform samples of a ramp: the sample mean is the midpoint; the trapezoid rule is exact
    for form in ("paper", "invariant"):
        np.testing.assert_allclose(mean_relative_force(t, force, form=form), 10.0, rtol=1e-12)
        np.testing.assert_allclose(max_relative_force(t, force, form=form), 20.0, rtol=1e-14)


def test_mean_of_a_sinusoid_paper_versus_invariant() -> None:
    t = uniform_time()
    force = np.column_stack([np.zeros(t.size), 8.0 * np.sin(2 * np.pi * t), np.zeros(t.size)])
    # over full periods the signed y mean is 0, the mean of |f| is 2 F / pi
    np.testing.assert_allclose(mean_relative_force(t, force), 0.0, atol=1e-12)
    np.testing.assert_allclose(mean_relative_force(t, force, form="invariant"), 16.0 / np.pi,
                               rtol=1e-5)  # trapezoid on |sin|: O(dt^2) at the kinks


def test_force_measures_paper_form_depends_on_frame_orientation_invariant_does_not() -> None:
    t = uniform_time()
    force = np.column_stack([np.zeros(t.size), 10.0 + 2.0 * t, np.zeros(t.size)])
    rotated = force @ rotation_z(math.radians(30.0)).T
    for measure in (mean_relative_force, max_relative_force):
        paper, paper_rotated = measure(t, force), measure(t, rotated)
        np.testing.assert_allclose(paper_rotated, math.cos(math.radians(30.0)) * paper, rtol=1e-12)
        np.testing.assert_allclose(measure(t, rotated, form="invariant"),
                                   measure(t, force, form="invariant"), rtol=1e-12)


# --- paper T eqs. 26-27
# ----------------------------------------------------------------------------------

def test_effort_and_work_of_constant_speed_and_force() -> None:
    t = uniform_time()
    velocity = np.tile([0.0, 0.03, 0.04], (t.size, 1))  # |v| = 0.05 m/s
    force = np.tile([0.0, 3.0, 4.0], (t.size, 1))  # |f| = 5 N
    for form in ("paper", "invariant"):
        np.testing.assert_allclose(power_effort(t, velocity, force, form=form), 0.25, rtol=1e-12)
        np.testing.assert_allclose(work(t, velocity, force, form=form), 0.25 * DURATION,
                                   rtol=1e-12)


def test_effort_and_work_of_in_phase_sinusoids_product_of_means_versus_mean_of_product() -> None:
    t = uniform_time()
    speed, force = 0.1 * np.sin(2 * np.pi * t), 6.0 * np.sin(2 * np.pi * t)  # V, F
    # paper: mean|V sin| mean|F sin| = 4 V F / pi^2; invariant: mean(V F sin^2) = V F / 2
    rtol = 1e-5  # sample mean / trapezoid of |sin| over full periods: O(dt^2)
    # the sample means count N = 4001 samples, the last (t = T, where sin = 0) adds nothing:
    # each mean is 4000/4001 of the time average (paper T eq. 26 weighs samples, not time)
    paper = (4000 / 4001) ** 2 * 2.4 / np.pi**2
    np.testing.assert_allclose(power_effort(t, speed, force), paper, rtol=rtol)
    np.testing.assert_allclose(power_effort(t, speed, force, form="invariant"), 0.3, rtol=rtol)
    np.testing.assert_allclose(work(t, speed, force), paper * DURATION, rtol=rtol)
    np.testing.assert_allclose(work(t, speed, force, form="invariant"), 0.3 * DURATION,
                               rtol=rtol)


def test_effort_and_work_are_frame_independent_in_both_forms() -> None:
    rng = np.random.default_rng(6)
    t = uniform_time()
    velocity, force = rng.normal(size=(t.size, 3)), rng.normal(size=(t.size, 3))
    rotation = rotation_z(0.7)
    for form in ("paper", "invariant"):
        for measure in (power_effort, work):
            np.testing.assert_allclose(
                measure(t, velocity @ rotation.T, force @ rotation.T, form=form),
                measure(t, velocity, force, form=form), rtol=1e-12)


# --- paper T eq. 28
# --------------------------------------------------------------------------------------

def test_absement_of_a_lift_over_full_periods() -> None:
    t = uniform_time()
    base, lift = 0.8, 0.05  # [m] table height in the world frame, lift amplitude
    height = base + lift * (1.0 - np.cos(2 * np.pi * t))
    # paper: (z0 + A) T, invariant: A T; trapezoid on a smooth periodic signal: spectral accuracy
    np.testing.assert_allclose(absement(t, height), (base + lift) * DURATION, rtol=1e-12)
    np.testing.assert_allclose(absement(t, height, form="invariant"), lift * DURATION,
                               rtol=1e-12)


def test_absement_invariant_to_a_translation_of_the_world_origin_literal_is_not() -> None:
    rng = np.random.default_rng(28)
    t = uniform_time()
    walk = np.cumsum(rng.normal(scale=1e-4, size=(t.size, 3)), axis=0)  # [m]
    position = walk + np.array([0.1, 0.2, 0.8])
    shift = np.array([0.3, -1.2, 0.75])  # [m] a new world origin
    paper, paper_shifted = absement(t, position), absement(t, position + shift)
    np.testing.assert_allclose(paper_shifted - paper, shift[2] * DURATION, rtol=1e-9)
    assert abs(paper_shifted - paper) > 1.0  # the literal form moved by 3 m s
    np.testing.assert_allclose(absement(t, position + shift, form="invariant"),
                               absement(t, position, form="invariant"), rtol=1e-9, atol=1e-12)


# --- trial_measures ------------------------------------------------------------------------------

class Trial(NamedTuple):
    """The time series of trial_measures, in its argument order."""

    time: np.ndarray
    relative_force: np.ndarray
    velocity: np.ndarray
    measured_force: np.ndarray
    position: np.ndarray


def synthetic_trial() -> Trial:
    """A 6 s trial at 1 kHz: grip ramps up, the object is lifted 5 cm and moved."""
    t = uniform_time(6.0)
    rng = np.random.default_rng(2025)
    grip = np.clip(10.0 * (t - 0.5), 0.0, 24.0)  # [N]
    grip_noisy = grip + 2.0 * np.sin(2 * np.pi * 40.0 * t)  # 40 Hz disturbance
    relative_force = np.column_stack([np.zeros(t.size), grip_noisy, np.zeros(t.size)])
    velocity = np.column_stack([0.05 * np.sin(np.pi * t / 6.0), np.zeros(t.size),
                                np.zeros(t.size)])
    measured = np.column_stack([rng.normal(scale=0.01, size=t.size), grip, np.full(t.size, 9.81)])
    position = np.column_stack([np.zeros(t.size), np.zeros(t.size),
                                0.8 + 0.025 * (1.0 - np.cos(2 * np.pi * t / 6.0))])
    return Trial(t, relative_force, velocity, measured, position)


def test_trial_measures_filters_forces_and_windows_stages() -> None:
    trial = synthetic_trial()
    t = trial.time
    filtered = trial_measures(*trial, lifting_window=(2.0, 4.0), manipulation_window=(3.0, 6.0))
    raw = trial_measures(*trial, lifting_window=(2.0, 4.0), manipulation_window=(3.0, 6.0),
                         cutoff_hz=None)
    assert isinstance(filtered, TrialMeasures)
    # 40 Hz is attenuated to 3.6e-4 by filtfilt: what is left of the 2 N ripple is < 1e-3 N;
    # the max is that of the filtered clean grip (which overshoots 24 N by 0.02 N at the corner)
    clean = lowpass_zero_phase(t, np.clip(10.0 * (t - 0.5), 0.0, 24.0))
    lifting = (t >= 2.0) & (t <= 4.0)
    np.testing.assert_allclose(filtered.max_relative_force, clean[lifting].max(), atol=1e-3)
    np.testing.assert_allclose(filtered.max_relative_force, 24.0, atol=5e-2)
    np.testing.assert_allclose(raw.max_relative_force, 26.0, atol=1e-2)
    np.testing.assert_allclose(filtered.sample_rate_hz, RATE, rtol=1e-12)
    np.testing.assert_allclose(filtered.duration_s, 6.0, rtol=1e-12)
    np.testing.assert_allclose(filtered.manipulation_duration_s, 3.0, rtol=1e-12)
    window = (t >= 3.0) & (t <= 6.0)
    height = trial.position[window, 2]
    np.testing.assert_allclose(filtered.absement, absement(t[window], height), rtol=1e-14)
    np.testing.assert_allclose(filtered.absement_invariant,
                               absement(t[window], height, form="invariant"), rtol=1e-14)
    for name in MEASURE_NAMES:
        assert filtered.value(name) == getattr(filtered, name)
        assert filtered.value(name, "invariant") == getattr(filtered, f"{name}_invariant")


def test_trial_measures_invariant_forms_ignore_a_new_world_origin() -> None:
    trial = synthetic_trial()
    shifted = trial._replace(position=trial.position + np.array([1.0, 2.0, -0.5]))
    a, b = trial_measures(*trial), trial_measures(*shifted)
    for name in MEASURE_NAMES:
        np.testing.assert_allclose(b.value(name, "invariant"), a.value(name, "invariant"),
                                   rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.absement - a.absement, -0.5 * 6.0, rtol=1e-9)


# --- bad inputs ----------------------------------------------------------------------------------

def test_bad_time_inputs() -> None:
    t = uniform_time()
    f = np.ones(t.size)
    with pytest.raises(InputShapeError, match="argument 'time' has shape"):
        mean_relative_force(t.reshape(-1, 1), f)
    with pytest.raises(InputShapeError, match="argument 'time'"):
        mean_relative_force([0.0], [1.0])
    with pytest.raises(ArgumentRangeError, match=r"'time'.*strictly increasing"):
        mean_relative_force(t[::-1], f)
    with pytest.raises(NonFiniteInputError, match="argument 'time'"):
        mean_relative_force(np.where(t == t[3], np.nan, t), f)
    with pytest.raises(InputShapeError, match="argument 'time'"):
        mean_relative_force("not a number", f)
    uneven = t.copy()
    uneven[10] += 0.4e-3
    with pytest.raises(ArgumentRangeError, match=r"'time'.*uniform sampling"):
        sample_rate_hz(uneven)
    with pytest.raises(ArgumentRangeError, match="'uniform_rtol'"):
        sample_rate_hz(t, uniform_rtol=0.0)
    with pytest.raises(InputShapeError, match="lowpass_zero_phase: argument 'time'"):
        lowpass_zero_phase(t[:5], f[:5])


def test_bad_signal_inputs() -> None:
    t = uniform_time()
    with pytest.raises(InputShapeError, match="argument 'relative_force' has shape"):
        mean_relative_force(t, np.ones(t.size - 1))
    with pytest.raises(InputShapeError, match="argument 'velocity'"):
        power_effort(t, np.ones((t.size, 3, 1)), np.ones(t.size))
    with pytest.raises(NonFiniteInputError, match="argument 'measured_force'"):
        work(t, np.ones(t.size), np.full(t.size, np.inf))
    with pytest.raises(InputShapeError, match="argument 'position'"):
        absement(t, 1.0)
    with pytest.raises(ArgumentRangeError, match="'force_axis' = 3"):
        max_relative_force(t, np.ones((t.size, 3)), force_axis=3)
    with pytest.raises(ArgumentRangeError, match="'vertical_axis' = -1"):
        absement(t, np.ones((t.size, 3)), vertical_axis=-1)
    with pytest.raises(ArgumentRangeError, match="'form' = 'literal'"):
        absement(t, np.ones(t.size), form="literal")  # type: ignore[arg-type]


def test_bad_filter_and_window_inputs() -> None:
    trial = synthetic_trial()
    t = trial.time
    with pytest.raises(ArgumentRangeError, match="'cutoff_hz' = 600"):
        lowpass_zero_phase(t, np.ones(t.size), cutoff_hz=600.0)
    with pytest.raises(ArgumentRangeError, match="'order' = 0"):
        lowpass_zero_phase(t, np.ones(t.size), order=0)
    with pytest.raises(ArgumentRangeError, match="'lifting_window'"):
        trial_measures(*trial, lifting_window=(4.0, 2.0))
    with pytest.raises(ArgumentRangeError, match=r"'manipulation_window'.*at least 2 samples"):
        trial_measures(*trial, manipulation_window=(7.0, 8.0))
    with pytest.raises(ArgumentRangeError, match="'manipulation_window'"):
        trial_measures(*trial, manipulation_window=(1.0,))  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="trial_measures: argument 'position'"):
        trial_measures(*trial._replace(position=trial.position[:-1]))
    measures = trial_measures(*trial)
    with pytest.raises(ArgumentRangeError, match="'measure' = 'grip'"):
        measures.value("grip")
