"""Simulated motion capture and its hold-then-stop policy (paper T section V-A).

See docs/models.md#operator, docs/hardware.md#safety.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.team.operator.dropout import HoldConfig, HoldThenStop
from haptic_codegen.runtime.team.operator.mocap import MocapConfig, MocapFrame, MotionCapture

STEP_S = 0.001  # [s] simulation step driving the motion capture (1 kHz)


def _hand(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Amplitudes [m], frequencies [Hz], phases [rad] of a smooth random fingertip motion."""
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.005, 0.02, (2, 3, 4)), rng.uniform(0.3, 3.0, (2, 3, 4)),
            rng.uniform(0.0, 2.0 * math.pi, (2, 3, 4)))


def _positions(times: np.ndarray, seed: int) -> np.ndarray:
    """True positions (len(times), 2, 3) [m]: a sum of 4 sines per coordinate."""
    amplitude, frequency, phase = _hand(seed)
    angle = 2.0 * math.pi * frequency[None] * times[:, None, None, None] + phase[None]
    return np.array([[0.0, 0.04, 0.1], [0.0, -0.04, 0.1]]) + np.sum(amplitude * np.sin(angle),
                                                                   axis=-1)


def _run(mocap: MotionCapture, truth: np.ndarray, step_s: float = STEP_S) -> list[MocapFrame]:
    frames: list[MocapFrame] = []
    for index, positions in enumerate(truth):
        frames.extend(mocap.step(index * step_s, positions))
    return frames


@pytest.mark.parametrize("latency_s", [0.006, 0.008, 0.010])
def test_latency_measured_by_cross_correlation_is_the_configured_one(latency_s: float) -> None:
    times = np.arange(10_000) * STEP_S  # 10 s at 1 kHz
    truth = _positions(times, seed=1)
    frames = _run(MotionCapture(MocapConfig(latency_s=latency_s, seed=2)), truth)
    # 100 Hz from t = 0; a frame is delivered by t_k + latency <= 9.999 s, the last call
    assert len(frames) == sum(0.01 * k + latency_s <= 9.999 + 1e-9 for k in range(1000))
    delivered = np.array([round(frame.delivered_s / STEP_S) for frame in frames])
    values = np.array([frame.positions.ravel() for frame in frames])
    flat = truth.reshape(len(truth), -1)
    lags = np.arange(0, 31)  # [samples of 1 ms]
    score = [np.mean([np.corrcoef(values[5:, c], flat[delivered[5:] - lag, c])[0, 1]
                      for c in range(6)]) for lag in lags]
    measured_s = lags[int(np.argmax(score))] * STEP_S
    # within one simulation sample (1 ms): the delivery waits for the next 1 kHz call
    assert abs(measured_s - latency_s) <= STEP_S + 1e-12
    assert measured_s == pytest.approx(latency_s, abs=1e-9)  # the steps hit t_k + latency


def test_frames_are_at_100_hz_with_consecutive_sequence_numbers() -> None:
    frames = _run(MotionCapture(), _positions(np.arange(2000) * STEP_S, seed=3))
    stamps = np.array([frame.time_s for frame in frames])
    np.testing.assert_allclose(np.diff(stamps), 0.01, atol=1e-12)  # float time stamps
    assert [frame.sequence for frame in frames] == list(range(1, len(frames) + 1))
    np.testing.assert_allclose([f.delivered_s - f.time_s for f in frames], 0.008, atol=1e-9)
    assert frames[0].positions.flags.writeable is False


def test_capture_interpolates_the_truth_between_simulation_steps() -> None:
    # steps every 3 ms: the frame at 10 ms lies between the samples at 9 and 12 ms
    mocap = MotionCapture(MocapConfig(noise_std_m=0.0, latency_s=0.0))
    frames: list[MocapFrame] = []
    for k in range(6):
        time_s = 0.003 * k
        frames.extend(mocap.step(time_s, np.full((2, 3), time_s)))
    assert [f.time_s for f in frames] == pytest.approx([0.0, 0.01])
    np.testing.assert_allclose(frames[1].positions, 0.01, atol=1e-15)  # linear truth


@pytest.mark.parametrize("noise_std_m", [0.0001, 0.0003])
def test_noise_std_is_the_configured_one_over_ten_thousand_frames(noise_std_m: float) -> None:
    still = np.array([[0.01, 0.04, 0.1], [0.01, -0.04, 0.1]])
    mocap = MotionCapture(MocapConfig(noise_std_m=noise_std_m, seed=4))
    errors: list[np.ndarray] = []
    for k in range(10_001):  # stepped at the frame rate: each call delivers the previous frame
        errors.extend(frame.positions - still for frame in mocap.step(0.01 * k, still))
    samples = np.array(errors)
    assert samples.shape == (10_000, 2, 3)
    measured = samples.std(axis=0)
    # 6 coordinates x 1e4 samples: the std of a std estimate is sigma / sqrt(2e4) = 0.7 %
    np.testing.assert_allclose(measured, noise_std_m, rtol=0.10)
    assert abs(float(samples.std()) / noise_std_m - 1.0) < 0.03
    assert np.max(np.abs(samples.mean(axis=0))) < 4.0 * noise_std_m / math.sqrt(10_000)


@pytest.mark.slow
def test_random_dropouts_have_the_configured_rate_and_duration() -> None:
    config = MocapConfig(dropout_rate_hz=2.0, dropout_mean_duration_s=0.03, seed=5)
    mocap = MotionCapture(config)
    still = np.zeros((2, 3))
    valid = np.array([frame.valid for k in range(20_001)
                      for frame in mocap.step(0.01 * k, still)])
    lost = ~valid
    onsets = np.count_nonzero(lost[1:] & ~lost[:-1], axis=0) + lost[0]
    visible_s = np.count_nonzero(valid, axis=0) * 0.01
    rate = onsets / visible_s
    duration = np.count_nonzero(lost, axis=0) * 0.01 / onsets
    # ~390 onsets per marker: Poisson relative std 5 %; 15 % is 3 std
    np.testing.assert_allclose(rate, 2.0, rtol=0.15)
    np.testing.assert_allclose(duration, 0.03, rtol=0.15)
    assert mocap.counts["random_dropouts"] == int(onsets.sum())
    assert mocap.counts["marker_dropouts"] == int(onsets.sum())
    assert mocap.counts["invalid_marker_samples"] == int(lost.sum())


def test_scheduled_dropout_invalidates_one_marker_in_its_window() -> None:
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, 0.5, 0.55, channel=1)])
    mocap = MotionCapture(MocapConfig(latency_s=0.0), schedule)
    frames = [f for k in range(101) for f in mocap.step(0.01 * k, np.ones((2, 3)))]
    inside = [f for f in frames if 0.5 - 1e-9 <= f.time_s < 0.55 - 1e-9]
    assert len(inside) == 5
    assert all(f.valid.tolist() == [True, False] for f in inside)
    assert all(np.isnan(f.positions[1]).all() and np.isfinite(f.positions[0]).all()
               for f in inside)
    assert sum(not f.valid.all() for f in frames) == 5
    assert mocap.counts["marker_dropouts"] == 1


# ------------------------------------------------------------------------ hold-then-stop


def _policy_run(windows: list[tuple[float, float]], duration_s: float
                ) -> tuple[HoldThenStop, list[tuple[MocapFrame, bool, np.ndarray]]]:
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, a, b, channel=0) for a, b in windows])
    mocap = MotionCapture(MocapConfig(noise_std_m=0.0), schedule)
    policy = HoldThenStop(2)
    log = []
    for k in range(round(duration_s / STEP_S) + 1):
        time_s = k * STEP_S
        truth = np.array([[time_s, 0.04, 0.0], [time_s, -0.04, 0.0]])
        for frame in mocap.step(time_s, truth):
            held = policy.update(frame)
            log.append((frame, held.commanding, held.positions))
    return policy, log


def test_short_dropout_is_held_and_keeps_commanding() -> None:
    policy, log = _policy_run([(1.0, 1.05)], 1.5)
    in_window = [(f, c, p) for f, c, p in log if 1.0 - 1e-9 <= f.time_s < 1.05 - 1e-9]
    assert len(in_window) == 5 and all(commanding for _, commanding, _ in in_window)
    # the held thumb is the last valid sample, captured at 0.99 s (x = 0.99 m, no noise)
    assert all(p[0, 0] == pytest.approx(0.99, abs=1e-12) for _, _, p in in_window)
    assert policy.counts == {"holds": 1, "held_frames": 5, "stops": 0, "resumes": 0}


def test_long_dropout_stops_commanding_after_the_timeout_and_resumes() -> None:
    policy, log = _policy_run([(2.0, 2.3)], 2.6)
    stopped = [f.time_s for f, commanding, _ in log if not commanding]
    # last valid capture 1.99 s; a frame captured at t is judged at t + 8 ms: age > 0.1 s
    # first at t = 2.09 s (age 0.108 s); the marker returns at 2.30 s
    assert stopped[0] == pytest.approx(2.09, abs=1e-9)
    assert stopped[-1] == pytest.approx(2.29, abs=1e-9)
    assert len(stopped) == 21
    assert policy.counts["stops"] == 1 and policy.counts["resumes"] == 1
    assert policy.counts["holds"] == 1 and policy.counts["held_frames"] == 30
    assert policy.commanding


def test_poll_stops_when_frames_stop_arriving() -> None:
    mocap, policy = MotionCapture(MocapConfig(latency_s=0.0)), HoldThenStop(2)
    for k in range(11):
        for frame in mocap.step(0.01 * k, np.zeros((2, 3))):
            assert policy.update(frame).commanding
    assert policy.poll(0.19).commanding  # age 0.09 s
    held = policy.poll(0.21)  # age 0.11 s > 0.1 s
    assert not held.commanding and not held.fresh
    np.testing.assert_allclose(held.age_s, 0.11, atol=1e-12)
    assert policy.counts["stops"] == 1


def test_policy_does_not_command_before_every_marker_was_seen() -> None:
    schedule = FaultSchedule([Fault(FaultKind.DROPOUT, 0.0, 0.05, channel=1)])
    mocap, policy = MotionCapture(MocapConfig(latency_s=0.0), schedule), HoldThenStop(2)
    decisions = [policy.update(f).commanding for k in range(8)
                 for f in mocap.step(0.01 * k, np.zeros((2, 3)))]
    assert decisions == [False] * 5 + [True] * 3
    assert policy.counts["stops"] == 0 and policy.counts["resumes"] == 0


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(("field", "value"), [
    ("marker_names", ()), ("marker_names", ("a", "a")), ("rate_hz", 0.0),
    ("latency_s", -0.001), ("noise_std_m", math.nan), ("dropout_rate_hz", -1.0),
    ("dropout_mean_duration_s", 0.0), ("seed", -1), ("rate_hz", True),
])
def test_bad_mocap_configuration_is_rejected_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        MocapConfig(**{field: value})  # type: ignore[arg-type]


def test_bad_schedule_and_step_arguments_raise_typed_errors() -> None:
    with pytest.raises(ConfigurationError, match=r"'faults\[0\]\.kind'"):
        MotionCapture(schedule=FaultSchedule([Fault(FaultKind.GLITCH, 0.0, 1.0, 1.0)]))
    with pytest.raises(ConfigurationError, match=r"'faults\[0\]\.channel'"):
        MotionCapture(schedule=FaultSchedule([Fault(FaultKind.DROPOUT, 0.0, 1.0, channel=2)]))
    mocap = MotionCapture()
    with pytest.raises(InputShapeError, match="'true_positions'"):
        mocap.step(0.0, np.zeros((3, 3)))
    with pytest.raises(NonFiniteInputError, match="'true_positions'"):
        mocap.step(0.0, np.full((2, 3), np.nan))
    with pytest.raises(NonFiniteInputError, match="'time_s'"):
        mocap.step(math.inf, np.zeros((2, 3)))
    mocap.step(1.0, np.zeros((2, 3)))
    with pytest.raises(ConfigurationError, match="'time_s'"):
        mocap.step(0.5, np.zeros((2, 3)))
    with pytest.raises(ConfigurationError, match="'timeout_s'"):
        HoldConfig(timeout_s=0.0)
    with pytest.raises(ConfigurationError, match="'markers'"):
        HoldThenStop(0)
    frame = MotionCapture(MocapConfig(marker_names=("a", "b", "c"), latency_s=0.0)).step(
        0.0, np.zeros((3, 3)))[0]
    with pytest.raises(InputShapeError, match="'frame'"):
        HoldThenStop(2).update(frame)
    with pytest.raises(NonFiniteInputError, match="'time_s'"):
        HoldThenStop(2).poll(math.nan)
