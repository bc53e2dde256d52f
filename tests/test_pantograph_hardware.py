"""Simulated Pantograph hardware and its fault injection.

See docs/hardware.md#pantograph, docs/hardware.md#safety.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, NonFiniteInputError
from haptic_codegen.runtime.pantograph import (
    CurrentAmplifier,
    CurrentAmplifierConfig,
    Dac,
    DacConfig,
    Encoder,
    EncoderConfig,
    Fault,
    FaultKind,
    FaultSchedule,
    ForceSensor,
    ForceSensorConfig,
    HandConfig,
    HandState,
    HumanHand,
    Motor,
    MotorConfig,
    Sample,
    Sinusoid,
    Stationary,
    Sweep,
    counts_to_angle,
)
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

# ------------------------------------------------------------------------------- encoder


def test_encoder_counts_are_the_floor_of_the_angle_in_counts() -> None:
    encoder = Encoder()
    # 0.5 rad / (2 pi) * 1e5 = 7957.747...; -1e-9 rad is just below zero -> -1
    assert encoder.read(0.5, 0.0).value == 7957.0
    assert encoder.read(-1e-9, 0.001).value == -1.0
    assert encoder.read(2.0 * math.pi + 1e-9, 0.002).value == 100_000.0


def test_encoder_quantisation_error_is_at_most_half_a_count() -> None:
    config = EncoderConfig()
    encoder = Encoder(config)
    angles = np.random.default_rng(0).uniform(-2.0 * math.pi, 2.0 * math.pi, 2000)
    errors = [counts_to_angle(encoder.read(a, 0.0).value, config) - a for a in angles]
    half_count = math.pi / 100_000
    # 1e-12 rad: the rounding of angle / (2 pi) * N at |angle| <= 2 pi
    assert np.max(np.abs(errors)) <= half_count + 1e-12
    assert np.max(np.abs(errors)) > 0.99 * half_count  # the bound is attained, not loose


def test_encoder_x4_quadrature_quadruples_the_counts() -> None:
    plain, x4 = EncoderConfig(), EncoderConfig(quadrature_x4=True)
    assert x4.counts_per_turn == 400_000
    quarter_turn = math.pi / 2.0 + 1e-9
    assert Encoder(plain).read(quarter_turn, 0.0).value == 25_000.0
    assert Encoder(x4).read(quarter_turn, 0.0).value == 100_000.0
    # x4 quarters the count angle: the error bound is pi / 400 000
    angles = np.random.default_rng(1).uniform(-1.0, 1.0, 500)
    encoder = Encoder(x4)
    errors = [counts_to_angle(encoder.read(a, 0.0).value, x4) - a for a in angles]
    assert np.max(np.abs(errors)) <= math.pi / 400_000 + 1e-12


@pytest.mark.parametrize("config", [EncoderConfig(), EncoderConfig(offset_rad=0.6561),
                                    EncoderConfig(quadrature_x4=True, offset_rad=-2.4855)])
def test_counts_to_angle_round_trip(config: EncoderConfig) -> None:
    encoder = Encoder(config)
    for counts in np.random.default_rng(2).integers(-300_000, 300_000, 200):
        angle = counts_to_angle(float(counts), config)
        assert encoder.counts(angle) == counts
    assert encoder.counts(config.offset_rad) == 0  # the counter reads 0 at the offset angle


def test_encoder_rejects_a_non_finite_angle() -> None:
    with pytest.raises(NonFiniteInputError, match="angle_rad"):
        Encoder().read(math.nan, 0.0)


# ----------------------------------------------------------------------------------- DAC

STEP_V = 20.0 / 65536.0


def test_dac_step_and_quantisation() -> None:
    dac = Dac()
    assert dac.config.step_v == STEP_V
    sample = dac.write(0.3, 0.0)
    # 0.3 / step = 983.04 -> code 983
    assert sample.value == 983 * STEP_V
    assert not sample.clipped
    volts = np.random.default_rng(3).uniform(-9.99, 9.99, 1000)
    outputs = np.array([dac.quantise(v)[0] for v in volts])
    np.testing.assert_allclose(outputs / STEP_V, np.round(outputs / STEP_V), atol=1e-9)
    assert np.max(np.abs(outputs - volts)) <= STEP_V / 2.0 + 1e-15  # 1e-15: float rounding


@pytest.mark.parametrize(("volts", "expected", "clipped"), [
    (12.0, 10.0 - STEP_V, True),  # top code 32767
    (10.0, 10.0 - STEP_V, True),  # +10 V itself is one code beyond the grid
    (-12.0, -10.0, True),  # bottom code -32768
    (-10.0, -10.0, False),
    (5.0, 5.0, False),
])
def test_dac_clips_to_the_code_range(volts: float, expected: float, clipped: bool) -> None:
    sample = Dac().write(volts, 0.0)
    assert sample.value == expected
    assert sample.clipped is clipped


def test_dac_rejects_a_non_finite_command() -> None:
    with pytest.raises(NonFiniteInputError, match="volts"):
        Dac().write(math.inf, 0.0)


# ----------------------------------------------------------------- amplifier and motor


@pytest.mark.parametrize(("volts", "current", "clipped"), [
    (2.0, 1.0, False), (3.0, 1.5, False), (4.0, 1.5, True), (-10.0, -1.5, True),
])
def test_amplifier_gain_and_current_limit(volts: float, current: float, clipped: bool) -> None:
    sample = CurrentAmplifier().write(volts, 0.0)
    assert sample.value == current
    assert sample.clipped is clipped


def test_amplifier_with_another_gain_and_limit() -> None:
    amplifier = CurrentAmplifier(CurrentAmplifierConfig(gain_a_per_v=0.2, current_limit_a=1.0))
    assert amplifier.current(3.0) == (pytest.approx(0.6), False)
    assert amplifier.current(-6.0) == (-1.0, True)


def test_motor_torque_constant() -> None:
    motor = Motor()
    assert motor.write(1.0, 0.0).value == pytest.approx(16.1e-3, rel=1e-15)
    # Kt x 1.5 A = 24.15 mN m, the datasheet's nominal 24.2 mN m to 0.25 %
    assert motor.torque(1.5) == pytest.approx(motor.config.nominal_torque_nm, rel=2.5e-3)
    assert motor.config.rotor_inertia_kg_m2 == pytest.approx(9.11e-3 * 1e-4)  # g cm^2 -> SI


def test_motor_friction_opposes_the_motion() -> None:
    motor = Motor(MotorConfig(viscous_friction_nm_s_per_rad=1e-4, coulomb_friction_nm=2e-3,
                              friction_velocity_scale_rad_s=1e-2))
    for w in (0.5, 0.003):
        expected = 1e-4 * w + 2e-3 * math.tanh(w / 1e-2)
        assert motor.friction_torque(w) == pytest.approx(-expected, rel=1e-14)
        assert motor.friction_torque(-w) == pytest.approx(expected, rel=1e-14)
    assert motor.friction_torque(0.0) == 0.0
    # docs/hardware.md#pantograph: friction defaults to 0
    assert Motor().friction_torque(3.0) == 0.0


def test_drive_chain_saturates_at_the_continuous_torque() -> None:
    dac, amplifier, motor = Dac(), CurrentAmplifier(), Motor()
    volts = dac.write(9.0, 0.0).value
    current = amplifier.write(volts, 0.0)
    assert current.clipped and current.value == 1.5
    assert motor.write(current.value, 0.0).value == pytest.approx(16.1e-3 * 1.5)


# -------------------------------------------------------------------------- force sensor

ORIGIN = np.zeros(2)


def test_force_sensor_spring_law_and_resolution() -> None:
    sensor = ForceSensor()
    handle, velocity = np.array([1e-3, -5e-4]), np.array([0.01, 0.0])
    true = sensor.contact_force(handle, velocity, ORIGIN, ORIGIN)
    np.testing.assert_allclose(true, [1e4 * 1e-3 + 2.0 * 0.01, -1e4 * 5e-4], rtol=1e-14)
    sample = sensor.read(handle, velocity, ORIGIN, ORIGIN, 0.0)
    # 10.02 N x 320 = 3206.4 -> 3206 counts of 1/320 N; -5 N is exactly -1600 counts
    # 1e-15 N: one ulp between code x (1/320) and code / 320
    np.testing.assert_allclose(sample.value, [3206 / 320, -1600 / 320], rtol=0, atol=1e-15)
    assert not sample.clipped


def test_force_sensor_reading_is_a_multiple_of_its_resolution() -> None:
    sensor = ForceSensor()
    forces = np.random.default_rng(4).uniform(-11.0, 11.0, (500, 2))
    readings = np.array([sensor.measure(force)[0] for force in forces])
    np.testing.assert_allclose(readings * 320.0, np.round(readings * 320.0), atol=1e-9)
    assert np.max(np.abs(readings - forces)) <= 1.0 / 640.0 + 1e-14  # float rounding
    assert sensor.measure(np.array([0.4 / 320, 0.6 / 320]))[0].tolist() == [0.0, 1 / 320]


def test_force_sensor_range_clips() -> None:
    reading, clipped = ForceSensor().measure(np.array([13.0, -0.5]))
    np.testing.assert_array_equal(reading, [12.0, -0.5])
    assert clipped


def test_force_sensor_noise_is_seeded_and_reset_reproduces_it() -> None:
    config = ForceSensorConfig(noise_std_n=0.05, noise_seed=7)
    sensor, force = ForceSensor(config), np.array([1.0, -2.0])
    first = [sensor.measure(force)[0] for _ in range(3)]
    rng = np.random.default_rng(7)
    for reading in first:
        expected_counts = np.round((force + rng.normal(0.0, 0.05, 2)) * 320.0)
        np.testing.assert_array_equal(np.round(reading * 320.0), expected_counts)
    sensor.reset()
    np.testing.assert_array_equal(sensor.measure(force)[0], first[0])


def test_force_sensor_sample_is_read_only() -> None:
    sample = ForceSensor().read(ORIGIN, ORIGIN, ORIGIN, ORIGIN, 0.0)
    with pytest.raises(ValueError, match="read-only"):
        sample.value[0] = 1.0


# ---------------------------------------------------------------------- fault injection

Drive = Callable[[Any, int, float], Sample[Any]]


def _force_sensor_read(sensor: ForceSensor, k: int, t: float) -> Sample[np.ndarray]:
    handle = np.array([1e-4 * (k + 1), -2e-4 * (k + 1)])  # 1 N, -2 N per step
    return sensor.read(handle, ORIGIN, ORIGIN, ORIGIN, t)


#: name -> (factory(schedule), drive(device, k, t): its k-th read/write with a changing input)
DEVICES: dict[str, tuple[Callable[[FaultSchedule | None], Any], Drive]] = {
    "encoder": (lambda s: Encoder(schedule=s), lambda d, k, t: d.read(0.1 * (k + 1), t)),
    "dac": (lambda s: Dac(schedule=s), lambda d, k, t: d.write(1.0 * (k + 1), t)),
    "amplifier": (lambda s: CurrentAmplifier(schedule=s),
                  lambda d, k, t: d.write(0.5 * (k + 1), t)),
    "motor": (lambda s: Motor(schedule=s), lambda d, k, t: d.write(0.2 * (k + 1), t)),
    "force_sensor": (lambda s: ForceSensor(schedule=s), _force_sensor_read),
}
PERIOD = 1e-3  # [s] reads at k * PERIOD, k = 0..4; faults cover k = 2, 3
WINDOW = (1.5e-3, 3.5e-3)


def _run(name: str, faults: list[Fault]) -> tuple[list[Sample[Any]], list[Sample[Any]]]:
    """The five samples of device ``name`` under ``faults``, and those of a fault-free twin."""
    factory, drive = DEVICES[name]
    faulty, twin = factory(FaultSchedule(faults)), factory(None)
    times = [k * PERIOD for k in range(5)]
    return ([drive(faulty, k, t) for k, t in enumerate(times)],
            [drive(twin, k, t) for k, t in enumerate(times)])


devices = pytest.mark.parametrize("name", sorted(DEVICES))


@devices
def test_no_fault_numbers_fresh_samples(name: str) -> None:
    samples, _ = _run(name, [])
    assert [s.sequence for s in samples] == [1, 2, 3, 4, 5]
    assert [s.time_s for s in samples] == [k * PERIOD for k in range(5)]
    assert all(s.valid for s in samples)


@devices
def test_stale_returns_the_previous_sample_unchanged(name: str) -> None:
    samples, clean = _run(name, [Fault(FaultKind.STALE, *WINDOW)])
    assert samples[2] is samples[1] and samples[3] is samples[1]
    assert (samples[3].sequence, samples[3].time_s, samples[3].valid) == (2, PERIOD, True)
    np.testing.assert_array_equal(samples[3].value, clean[1].value)
    assert (samples[4].sequence, samples[4].time_s) == (3, 4 * PERIOD)  # fresh again
    np.testing.assert_array_equal(samples[4].value, clean[4].value)


@devices
def test_dropout_returns_the_previous_sample_flagged_invalid(name: str) -> None:
    samples, clean = _run(name, [Fault(FaultKind.DROPOUT, *WINDOW)])
    for k in (2, 3):
        assert (samples[k].sequence, samples[k].time_s, samples[k].valid) == (2, PERIOD, False)
        np.testing.assert_array_equal(samples[k].value, clean[1].value)
    assert (samples[4].sequence, samples[4].valid) == (3, True)


@devices
def test_nan_fault_gives_nan(name: str) -> None:
    samples, clean = _run(name, [Fault(FaultKind.NAN, *WINDOW)])
    assert np.all(np.isnan(samples[2].value)) and np.all(np.isnan(samples[3].value))
    assert (samples[2].sequence, samples[2].time_s, samples[2].valid) == (3, 2 * PERIOD, True)
    np.testing.assert_array_equal(samples[4].value, clean[4].value)


@devices
def test_glitch_adds_its_magnitude(name: str) -> None:
    samples, clean = _run(name, [Fault(FaultKind.GLITCH, *WINDOW, magnitude=0.25)])
    for k in (2, 3):
        np.testing.assert_array_equal(samples[k].value, np.asarray(clean[k].value) + 0.25)
    np.testing.assert_array_equal(samples[4].value, clean[4].value)


@devices
def test_saturation_clips_at_its_magnitude(name: str) -> None:
    _, clean = _run(name, [])
    level = 0.5 * float(np.min(np.abs(clean[2].value)))  # below |value| at k = 2: clips
    samples, _ = _run(name, [Fault(FaultKind.SATURATION, *WINDOW, magnitude=level)])
    expected = np.clip(clean[2].value, -level, level)
    np.testing.assert_array_equal(samples[2].value, expected)
    assert np.all(np.abs(samples[2].value) == level)
    np.testing.assert_array_equal(samples[4].value, clean[4].value)


def test_force_sensor_fault_on_one_channel() -> None:
    faults = [Fault(FaultKind.NAN, *WINDOW, channel=1),
              Fault(FaultKind.GLITCH, *WINDOW, magnitude=0.5, channel=0)]
    samples, clean = _run("force_sensor", faults)
    assert samples[2].value[0] == clean[2].value[0] + 0.5
    assert math.isnan(samples[2].value[1])


def test_fault_precedence_and_glitches_sum() -> None:
    faults = [Fault(FaultKind.GLITCH, *WINDOW, magnitude=3.0),
              Fault(FaultKind.GLITCH, *WINDOW, magnitude=4.0),
              Fault(FaultKind.SATURATION, *WINDOW, magnitude=1000.0)]
    samples, clean = _run("encoder", faults)
    assert samples[2].value == min(clean[2].value + 7.0, 1000.0)  # glitch, then saturation
    stale_wins, _ = _run("encoder", [Fault(FaultKind.STALE, *WINDOW),
                                     Fault(FaultKind.DROPOUT, *WINDOW),
                                     Fault(FaultKind.NAN, *WINDOW)])
    assert stale_wins[2] is stale_wins[1] and stale_wins[2].valid


def test_stale_before_any_fresh_sample_is_invalid_no_data() -> None:
    encoder = Encoder(schedule=FaultSchedule([Fault(FaultKind.STALE, 0.0, 1.0)]))
    sample = encoder.read(0.5, 0.0)
    assert (sample.sequence, sample.time_s, sample.valid) == (0, -math.inf, False)
    assert math.isnan(sample.value)
    assert encoder.read(0.5, 1.0).sequence == 1


def test_a_non_finite_time_is_rejected() -> None:
    with pytest.raises(NonFiniteInputError, match="time_s"):
        Motor().write(1.0, math.nan)


def test_schedule_lists_the_active_faults() -> None:
    a, b = Fault(FaultKind.NAN, 0.0, 1.0), Fault(FaultKind.STALE, 0.5, math.inf)
    schedule = FaultSchedule([a, b])
    assert schedule.active(0.25) == [a]
    assert schedule.active(0.75) == [a, b]
    assert schedule.active(1.0) == [b]  # end_s is exclusive
    assert schedule.active(-0.1) == []


def test_a_fault_on_a_missing_channel_is_rejected() -> None:
    schedule = FaultSchedule([Fault(FaultKind.NAN, 0.0, 1.0, channel=1)])
    with pytest.raises(ConfigurationError, match=r"'faults\[0\]\.channel'"):
        Encoder(schedule=schedule)
    ForceSensor(schedule=schedule)  # channel 1 = Fy exists


# ---------------------------------------------------------------------------- human hand


def _rk4_step(hand: HumanHand, state: np.ndarray, t: float, h: float) -> np.ndarray:
    def f(x: np.ndarray, time_s: float) -> np.ndarray:
        return hand.free_derivative(HandState.from_vector(x), time_s)

    k1 = f(state, t)
    k2 = f(state + 0.5 * h * k1, t + 0.5 * h)
    k3 = f(state + 0.5 * h * k2, t + 0.5 * h)
    k4 = f(state + h * k3, t + h)
    return state + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@pytest.mark.slow
@pytest.mark.parametrize("frequency_hz", [0.5, 2.5])  # paper P's slow and fast motions
def test_free_hand_tracks_a_sinusoid_with_the_second_order_response(frequency_hz: float) -> None:
    m, k, b = 0.2, 200.0, 3.5
    centre, amplitude = np.array([-0.0125, 0.08]), np.array([0.01, -0.02])
    trajectory = Sinusoid(centre, amplitude, frequency_hz, phase_rad=0.3)
    hand = HumanHand(trajectory, HandConfig(mass_kg=m, stiffness_n_per_m=k, damping_n_s_per_m=b))
    state, h = HandState(centre, np.zeros(2)).as_vector(), 1e-3
    settle = 3.0  # transient decays as exp(-b/(2m) t) = exp(-26) by then
    times = np.arange(0.0, settle + 2.0 / frequency_hz, h)
    history = []
    for t in times:
        history.append(state[:2].copy())
        state = _rk4_step(hand, state, t, h)
    omega = 2.0 * math.pi * frequency_hz
    # m xddot + b xdot + k x = b rdot + k r:  H(j w) = (k + j b w) / (k - m w^2 + j b w)
    H = (k + 1j * b * omega) / (k - m * omega**2 + 1j * b * omega)
    late = times >= settle
    expected = centre + np.outer(np.sin(omega * times[late] + 0.3 + np.angle(H)),
                                 abs(H) * amplitude)
    # 1e-9 m: RK4 error (w h)^4 ~ 1e-7 of 20 mm, plus the residual transient
    np.testing.assert_allclose(np.array(history)[late], expected, rtol=0, atol=1e-9)
    # the amplitude ratio itself, against the analytical |H| (1.18 at 2.5 Hz, ~1.003 at 0.5 Hz)
    swing = np.array(history)[late] - centre
    np.testing.assert_allclose(np.max(np.abs(swing), axis=0) / np.abs(amplitude), abs(H),
                               rtol=1e-4)  # sampling of the peak at 1 kHz: (w h)^2 / 8


def test_grasp_force_is_the_force_the_handle_exerts_on_the_hand() -> None:
    hand = HumanHand(Stationary(np.array([0.0, 0.08])))
    state = hand.initial_state()
    handle, velocity = np.array([0.001, 0.08]), np.array([0.0, -0.02])
    force = hand.interaction_force_on_hand(state, handle, velocity)
    # k_g = 2000 N/m, b_g = 10 N s/m: handle 1 mm to the right pulls the hand right with 2 N
    np.testing.assert_allclose(force, [2.0, -0.2], rtol=1e-14)
    coupled = hand.derivative(state, handle, velocity, 0.0)
    free = hand.free_derivative(state, 0.0)
    np.testing.assert_allclose(coupled - free, [0.0, 0.0, 2.0 / 0.2, -0.2 / 0.2], rtol=1e-14)


def test_hand_state_vector_round_trip() -> None:
    state = HandState(np.array([0.01, 0.02]), np.array([-0.3, 0.4]))
    vector = state.as_vector()
    np.testing.assert_array_equal(vector, [0.01, 0.02, -0.3, 0.4])
    np.testing.assert_array_equal(HandState.from_vector(vector).velocity, [-0.3, 0.4])


def test_default_hand_is_warning_free_and_out_of_range_warns() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        HandConfig()
    with pytest.warns(UserWarning, match="mass_kg"):
        HandConfig(mass_kg=0.5)


# -------------------------------------------------------------------------- trajectories


def test_stationary_trajectory() -> None:
    still = Stationary(np.array([0.01, 0.07]))
    np.testing.assert_array_equal(still.position(3.0), [0.01, 0.07])
    np.testing.assert_array_equal(still.velocity(3.0), [0.0, 0.0])


def test_sinusoid_velocity_is_the_derivative_of_its_position() -> None:
    wave = Sinusoid(np.array([0.0, 0.08]), np.array([0.02, 0.01]), 2.5, phase_rad=1.0)
    for t in np.random.default_rng(5).uniform(0.0, 2.0, 20):
        derivative = (wave.position(t + 1e-6) - wave.position(t - 1e-6)) / 2e-6
        # central difference: (w dt)^2 / 6 relative error, plus 1e-10 of round-off
        np.testing.assert_allclose(wave.velocity(t), derivative, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(wave.position(0.0), [0.02 * math.sin(1.0),
                                                    0.08 + 0.01 * math.sin(1.0)])


@pytest.mark.slow
def test_sweep_cruises_at_constant_speed_and_turns_smoothly() -> None:
    start, end = np.array([-0.087, 0.04]), np.array([0.013, 0.04])  # 100 mm along x
    speed, turn = 0.05, 0.2
    sweep = Sweep(start, end, speed, turnaround_s=turn)
    d = speed * turn / math.pi  # 3.18 mm covered in half a reversal
    cruise = (0.1 - 2.0 * d) / speed
    assert sweep.period_s == pytest.approx(2 * turn + 2 * cruise, rel=1e-12)
    np.testing.assert_allclose(sweep.position(0.0), start, atol=1e-15)
    np.testing.assert_allclose(sweep.velocity(0.0), [0.0, 0.0], atol=1e-15)
    at_end = turn / 2 + cruise + turn / 2
    np.testing.assert_allclose(sweep.position(at_end), end, atol=1e-12)
    np.testing.assert_allclose(sweep.velocity(at_end), [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(sweep.velocity(turn / 2 + cruise / 2), [speed, 0.0], rtol=1e-12)
    np.testing.assert_allclose(sweep.velocity(at_end + turn / 2 + cruise / 2), [-speed, 0.0],
                               rtol=1e-12)
    h = 1e-4
    times = np.arange(0.0, 2 * sweep.period_s, h)
    positions = np.array([sweep.position(t) for t in times])
    velocities = np.array([sweep.velocity(t) for t in times])
    assert np.all(positions[:, 0] >= start[0] - 1e-12) and np.all(positions[:, 0] <= end[0] + 1e-12)
    np.testing.assert_allclose(positions[:, 1], 0.04, atol=1e-15)  # stays on the line
    # continuous velocity: no jump larger than the peak acceleration v pi / T times h
    assert np.max(np.abs(np.diff(velocities[:, 0]))) <= speed * math.pi / turn * h * 1.0001
    # velocity is the derivative of position (trapezoidal rule, error O(h^2 a'))
    np.testing.assert_allclose(np.diff(positions[:, 0]) / h,
                               0.5 * (velocities[1:, 0] + velocities[:-1, 0]), atol=1e-5)


# --------------------------------------------------------------------- bad configurations

BAD_CONFIGURATIONS: list[tuple[str, Callable[[], object]]] = [
    ("counts_per_revolution", lambda: EncoderConfig(counts_per_revolution=0)),
    ("counts_per_revolution", lambda: EncoderConfig(counts_per_revolution=1e5)),  # type: ignore[arg-type]
    ("quadrature_x4", lambda: EncoderConfig(quadrature_x4=1)),  # type: ignore[arg-type]
    ("offset_rad", lambda: EncoderConfig(offset_rad=math.nan)),
    ("bits", lambda: DacConfig(bits=0)),
    ("full_scale_v", lambda: DacConfig(full_scale_v=-10.0)),
    ("gain_a_per_v", lambda: CurrentAmplifierConfig(gain_a_per_v=0.0)),
    ("current_limit_a", lambda: CurrentAmplifierConfig(current_limit_a=math.inf)),
    ("torque_constant_nm_per_a", lambda: MotorConfig(torque_constant_nm_per_a=-16.1e-3)),
    ("rotor_inertia_kg_m2", lambda: MotorConfig(rotor_inertia_kg_m2=-1e-7)),
    ("coulomb_friction_nm", lambda: MotorConfig(coulomb_friction_nm=-1e-3)),
    ("friction_velocity_scale_rad_s", lambda: MotorConfig(friction_velocity_scale_rad_s=0.0)),
    ("stiffness_n_per_m", lambda: ForceSensorConfig(stiffness_n_per_m=0.0)),
    ("resolution_n", lambda: ForceSensorConfig(resolution_n=-1.0 / 320)),
    ("noise_std_n", lambda: ForceSensorConfig(noise_std_n=-0.1)),
    ("noise_seed", lambda: ForceSensorConfig(noise_seed=-1)),
    ("mass_kg", lambda: HandConfig(mass_kg=-0.2)),
    ("damping_n_s_per_m", lambda: HandConfig(damping_n_s_per_m=0.0)),
    ("grasp_stiffness_n_per_m", lambda: HandConfig(grasp_stiffness_n_per_m=math.nan)),
    ("end_s", lambda: Fault(FaultKind.NAN, 1.0, 0.5)),
    ("start_s", lambda: Fault(FaultKind.NAN, -math.inf, 0.5)),
    ("magnitude", lambda: Fault(FaultKind.SATURATION, 0.0, 1.0, magnitude=-1.0)),
    ("channel", lambda: Fault(FaultKind.GLITCH, 0.0, 1.0, channel=-1)),
    ("kind", lambda: Fault("nan", 0.0, 1.0)),  # type: ignore[arg-type]
    ("faults[1]", lambda: FaultSchedule([Fault(FaultKind.NAN, 0.0, 1.0), "stale"])),  # type: ignore[list-item]
    ("point", lambda: Stationary(np.array([[0.0, 0.08]]))),
    ("point", lambda: Stationary(np.array([0.0, math.inf]))),
    ("amplitude", lambda: Sinusoid(np.zeros(2), np.zeros(3), 0.5)),
    ("hand_trajectory", lambda: SimulationConfig(
        duration_s=0.1, hand_trajectory=Stationary(np.array([0.0, 0.08, 0.0])))),
    ("amplitude", lambda: Sinusoid(np.zeros(2), np.array([math.nan, 0.0]), 0.5)),
    ("frequency_hz", lambda: Sinusoid(np.zeros(2), np.ones(2), -0.5)),
    ("end", lambda: Sweep(np.zeros(2), np.zeros(2), 0.05)),
    ("speed_mps", lambda: Sweep(np.zeros(2), np.ones(2), 0.0)),
    ("turnaround_s", lambda: Sweep(np.zeros(2), np.array([0.01, 0.0]), 0.1, turnaround_s=1.0)),
]


@pytest.mark.parametrize(("field", "build"), BAD_CONFIGURATIONS,
                         ids=[f"{f}-{i}" for i, (f, _) in enumerate(BAD_CONFIGURATIONS)])
def test_bad_configuration_names_the_field(field: str, build: Callable[[], object]) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'".replace("[", r"\[")) as error:
        build()
    assert error.value.field == field
