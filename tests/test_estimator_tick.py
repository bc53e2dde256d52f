"""The per-tick EKF for real hardware (runtime/pantograph/ekf.py, docs/models.md#estimator).

What it promises beyond the generated tick: gains from a hardware description; the measured
current replacing the commanded torque in the prediction, so a clip or a fault does not
desynchronise the state; an initial state with a velocity; a filtered force output of a
documented bandwidth; and the device loop with fault injection driven by it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.generated.layouts import PANTOGRAPH_ESTIMATOR_GAINS as GAINS
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.device.hardware.drive import (
    CurrentAmplifierConfig,
    DacConfig,
    EncoderConfig,
)
from haptic_codegen.runtime.device.hardware.hand import HandConfig, Sinusoid
from haptic_codegen.runtime.device.hardware.safety import NOT_LATCHING, SafetyConfig
from haptic_codegen.runtime.pantograph.ekf import (
    FORCE_OUTPUT_SECTION_RATIO,
    Estimator,
    EstimatorConfig,
)
from haptic_codegen.runtime.pantograph.estimator import simulate_estimator
from haptic_codegen.runtime.pantograph.hardware.description import PantographHardware
from haptic_codegen.runtime.pantograph.simulation import DeviceFaults, SimulationConfig, simulate

HOME = np.array([-0.0125, 0.080])
P = pantograph.DEFAULT_PARAMETERS
PERIOD = 1e-3
PUSH = np.array([0.05, 0.0])  # [N] F_ref of the loop runs


def _theta(position: np.ndarray = HOME) -> np.ndarray:
    return np.asarray(pantograph.inverse_kinematics(position, P))


def _loop(duration_s: float, hand: str = "grasp", at_rest: bool = False,
          **changes: object) -> SimulationConfig:
    """A 2 Hz, 20 mm hand motion about home pushed with 50 mN, EKF in the device loop.

    ``at_rest``: the motion starts at its turning point (the hand and device at rest).
    """
    motion = (Sinusoid(HOME - [0.02, 0.0], np.array([0.02, 0.0]), 2.0, math.pi / 2)
              if at_rest else Sinusoid(HOME, np.array([0.02, 0.0]), 2.0))
    config = SimulationConfig(duration_s=duration_s, start_position_m=tuple(HOME),
                              plant_step_s=PERIOD / 4, hand_trajectory=motion,
                              hand=HandConfig(model=hand),  # type: ignore[arg-type]
                              force_reference=lambda _t, _e: PUSH,
                              estimator=EstimatorConfig())
    return replace(config, **changes)  # type: ignore[arg-type]


# --- gains from the hardware -------------------------------------------------------------------

def test_gains_from_the_hardware_are_those_of_the_simulation_config() -> None:
    config = SimulationConfig(duration_s=1.0)
    estimator = EstimatorConfig()
    np.testing.assert_array_equal(estimator.gains(config), estimator.gains(PantographHardware()))
    gains = GAINS.unpack(estimator.gains(PantographHardware()))
    assert gains["control_period_s"] == 1e-3
    assert gains["encoder_step"] == 2 * math.pi / 100_000
    assert gains["torque_constant_nm_per_a"] == 16.1e-3
    assert gains["current_limit_a"] == 1.5
    assert gains["current_resolution_a"] == 0.5 * 20.0 / 65536
    x4 = replace(config, encoder=EncoderConfig(quadrature_x4=True))
    assert GAINS.unpack(estimator.gains(x4))["encoder_step"] == 2 * math.pi / 400_000


def test_a_gear_multiplies_the_torque_constant_and_divides_the_encoder_step() -> None:
    gains = GAINS.unpack(EstimatorConfig().gains(PantographHardware(gear_ratio=8.0,
                                                                    rate_hz=4000.0)))
    assert gains["torque_constant_nm_per_a"] == pytest.approx(8 * 16.1e-3, rel=1e-15)
    assert gains["encoder_step"] == pytest.approx(2 * math.pi / 800_000, rel=1e-15)
    assert gains["control_period_s"] == 2.5e-4
    assert gains["compensation_lead_s"] == 2.5e-4  # one period


@pytest.mark.parametrize(("field", "value"), [
    ("torque_constant_nm_per_a", 0.0), ("gear_ratio", -2.0), ("rate_hz", math.nan),
    ("current_limit_a", math.inf), ("current_resolution_a", 0.0), ("counts_per_turn", 0),
    ("counts_per_turn", 1.5), ("gear_ratio", True)])
def test_bad_hardware_is_refused_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ConfigurationError, match=field):
        PantographHardware(**{field: value})  # type: ignore[arg-type]


def test_settings_beyond_the_tick_rate_are_refused() -> None:
    slow = PantographHardware(rate_hz=50.0)
    for name in ("compensation_cutoff_hz", "force_output_bandwidth_hz"):
        with pytest.raises(ConfigurationError, match=f"{name}.*Nyquist"):
            EstimatorConfig(**{name: 30.0}).gains(slow)  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="torque_feedback"):
        EstimatorConfig(torque_feedback="guessed")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="force_output_bandwidth_hz"):
        EstimatorConfig(force_output_bandwidth_hz=0.0)
    with pytest.raises(ConfigurationError, match="law"):
        Estimator(EstimatorConfig(), PantographHardware(), P, law="literal")  # type: ignore[arg-type]


# --- one tick ----------------------------------------------------------------------------------

def _readings(count: int) -> list[np.ndarray]:
    """Quantised angles of a handle moving about home (one encoder count: 2 pi / 1e5)."""
    step, theta = 2 * math.pi / 100_000, _theta()
    return [step * np.floor((theta + 0.02 * np.sin([0.01 * k, 0.013 * k])) / step) + step / 2
            for k in range(count)]


@pytest.mark.parametrize("force_model", ["random_walk", "integrated"])
def test_a_tick_is_one_generated_call_and_the_measured_current_its_stored_torque(
        force_model: str) -> None:
    config = EstimatorConfig(force_model=force_model)
    estimator = Estimator(config, PantographHardware(), P)
    tick = getattr(pantograph, f"estimator_tick_inertia_{force_model}")
    layout, gains = estimator.layout, estimator.gains
    torque = layout.slice("torque_applied_previous")
    rng = np.random.default_rng(7)
    readings = _readings(40)
    state = estimator.initial_state(readings[0])
    for theta in readings[1:]:
        measured = rng.uniform(-0.3, 0.3, 2)
        native = state[:layout.size].copy()
        native[torque] = 16.1e-3 * measured
        expected = tick(theta, native, PUSH, gains, P)
        result = estimator.tick(theta, state, PUSH, measured)
        np.testing.assert_array_equal(result.currents, expected[0])
        np.testing.assert_array_equal(result.state[:layout.size], expected[1])
        np.testing.assert_array_equal(result.force_estimate, expected[2])
        # without a measurement (or under torque_feedback="commanded"): the generated tick
        plain = tick(theta, state[:layout.size], PUSH, gains, P)
        np.testing.assert_array_equal(estimator.tick(theta, state, PUSH).state[:layout.size],
                                      plain[1])
        state = result.state
    commanded = Estimator(replace(config, torque_feedback="commanded"), PantographHardware(), P)
    np.testing.assert_array_equal(commanded.tick(readings[1], state, PUSH, np.ones(2)).state,
                                  estimator.tick(readings[1], state, PUSH).state)


def test_bad_tick_arguments_are_refused_naming_them() -> None:
    estimator = Estimator(EstimatorConfig(), PantographHardware(), P)
    state = estimator.initial_state(_theta())
    with pytest.raises(InputShapeError, match="state"):
        estimator.tick(_theta(), state[:-1], PUSH)
    with pytest.raises(InputShapeError, match="measured_current"):
        estimator.tick(_theta(), state, PUSH, np.zeros(3))
    with pytest.raises(ValueError, match=r"measured_current.*NaN or inf"):
        estimator.tick(_theta(), state, PUSH, np.array([0.0, math.nan]))
    with pytest.raises(InputShapeError, match="thetadot"):
        estimator.initial_state(_theta(), np.zeros(4))


def test_an_initial_state_with_the_velocity_starts_in_step() -> None:
    """A device coasting at 4 rad/s: started at rest, the force state explains the motion."""
    rate = np.array([4.0, -3.0])  # [rad/s]
    plant = np.concatenate([_theta(), rate, HOME, np.zeros(2)])
    environment = SimulationConfig(duration_s=1.0).environment()  # no hand, no contact
    step = 2 * math.pi / 100_000
    readings = []
    for _ in range(30):
        plant = pantograph.plant_step_repeat(4, plant, np.zeros(2), np.zeros(4), environment,
                                             PERIOD / 4, P)[0]
        readings.append(step * np.floor(plant[0:2] / step) + step / 2)
    worst = {}
    law_free = Estimator(EstimatorConfig(), PantographHardware(), P, law="none")
    for label, velocity in (("moving", rate), ("at rest", None)):
        state = law_free.initial_state(_theta(), velocity)
        estimates = []
        for theta in readings:
            result = law_free.tick(theta, state, np.zeros(2), np.zeros(2))
            state = result.state
            estimates.append(np.hypot(*result.force_estimate))
        worst[label] = max(estimates)
    # no force acts on it: moving, the estimate stays within its quantisation noise (measured
    # 0.12 N peak, ~55 mN RMS); at rest, it explains the motion by a force (measured 16.7 N)
    assert worst["moving"] < 0.25 and worst["at rest"] > 10.0, worst


@pytest.mark.parametrize("force_model", ["random_walk", "integrated"])
def test_a_restart_takes_the_motion_from_the_encoders_and_keeps_the_force(
        force_model: str) -> None:
    estimator = Estimator(EstimatorConfig(force_model=force_model), PantographHardware(), P)
    state = estimator.initial_state(_theta())
    for theta in _readings(30):
        state = estimator.tick(theta, state, PUSH, np.zeros(2)).state
    theta, rate = _theta() + 1e-3, np.array([0.5, -0.25])
    restarted = estimator.restart(state, theta, rate)
    fresh = estimator.initial_state(theta, rate)
    layout = estimator.layout
    kept = [name for name in ("force_estimate", "force_rate_estimate", "compensation_filter")
            if name in layout.slices()]
    for name in layout.slices():
        source = state if name in kept else fresh
        np.testing.assert_array_equal(restarted[layout.slice(name)],
                                      source[layout.slice(name)], err_msg=name)
    np.testing.assert_array_equal(restarted[-4:], state[-4:])  # the output low-pass
    assert np.any(state[layout.slice("force_estimate")] != 0.0)
    with pytest.raises(InputShapeError, match="state"):
        estimator.restart(state[:10], theta, rate)


def _documented_low_pass(values: np.ndarray, bandwidth_hz: float, rate_hz: float
                         ) -> np.ndarray:
    """The output low-pass as EstimatorConfig.force_output_bandwidth_hz documents it."""
    pole = math.exp(-2 * math.pi * bandwidth_hz / math.sqrt(math.sqrt(2) - 1) / rate_hz)
    first, second, out = np.zeros(2), np.zeros(2), np.empty_like(values)
    for index, value in enumerate(values):
        first = pole * first + (1 - pole) * value
        second = pole * second + (1 - pole) * first
        out[index] = second
    return out


def test_the_filtered_force_is_the_documented_low_pass_of_the_estimate() -> None:
    estimator = Estimator(EstimatorConfig(), PantographHardware(), P)
    assert FORCE_OUTPUT_SECTION_RATIO == pytest.approx(1.554, abs=5e-4)
    state = estimator.initial_state(_theta())
    raw, filtered = [], []
    for theta in _readings(200):
        result = estimator.tick(theta, state, PUSH, np.zeros(2))
        state = result.state
        raw.append(result.force_estimate)
        filtered.append(result.filtered_force)
    np.testing.assert_allclose(filtered, _documented_low_pass(np.array(raw), 20.0, 1000.0),
                               rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(("bandwidth_hz", "rate_hz"), [(20.0, 1000.0), (20.0, 10_000.0),
                                                       (5.0, 1000.0)])
def test_the_output_low_pass_is_3_db_down_at_its_bandwidth(bandwidth_hz: float,
                                                           rate_hz: float) -> None:
    """Steady-state sine response of the recursion: -3 dB within 2 % of f_b, unity at 0 Hz."""
    def gain(frequency: float) -> float:
        time = np.arange(int(6 * rate_hz)) / rate_hz
        sine = np.sin(2 * math.pi * frequency * time)
        out = _documented_low_pass(np.column_stack([sine, sine]), bandwidth_hz, rate_hz)[:, 0]
        settled = time >= 3.0  # the steady state: a sinusoid, fitted by least squares
        phase = 2 * math.pi * frequency * time[settled]
        basis = np.column_stack([np.sin(phase), np.cos(phase)])
        (a, b), *_ = np.linalg.lstsq(basis, out[settled], rcond=None)
        return float(np.hypot(a, b))

    assert gain(bandwidth_hz * 0.98) > 1 / math.sqrt(2) > gain(bandwidth_hz * 1.02)
    assert gain(0.05 * bandwidth_hz) == pytest.approx(1.0, abs=0.01)
    step = _documented_low_pass(np.ones((int(rate_hz), 2)), bandwidth_hz, rate_hz)[:, 0]
    assert np.all(np.diff(step) >= 0.0) and step[-1] == pytest.approx(1.0, abs=1e-6)


# --- the device loop ---------------------------------------------------------------------------

def test_the_device_loop_with_commanded_torque_is_the_generated_scan() -> None:
    """Fault-free, from rest: the per-tick path and the one-call C scan are the same run."""
    config = _loop(0.5, at_rest=True)
    scan = simulate_estimator(config)
    for feedback, tolerance in (("commanded", 1e-12), ("measured", 2e-3)):
        run = simulate(replace(config, estimator=EstimatorConfig(torque_feedback=feedback)))
        assert run.log.rows == scan.log.rows == 500
        # measured: the DAC's 153 uA steps reach the prediction (measured 0.85 mN apart)
        np.testing.assert_allclose(run.log["felt_force"], scan.log["felt_force"], rtol=0,
                                   atol=tolerance)
    commanded = simulate(replace(config, estimator=EstimatorConfig(torque_feedback="commanded")))
    np.testing.assert_allclose(commanded.log["force_estimate"], scan.log["force_estimate"],
                               rtol=0, atol=1e-9)


TOLERANCE_A = SafetyConfig().current_tracking_tolerance_a
FAULTS = [
    ("dac", FaultKind.NAN, 0.0, "dac_nonfinite"),
    ("dac", FaultKind.SATURATION, 0.0, "current_tracking"),
    ("amplifier", FaultKind.SATURATION, 0.01, "current_tracking"),  # a current clip
    ("amplifier", FaultKind.GLITCH, 3.0, "overcurrent"),
    ("amplifier5", FaultKind.STALE, 0.0, ("current_tracking", "amplifier_stale")),
    ("encoder1", FaultKind.NAN, 0.0, "encoder_nonfinite"),
]


@pytest.mark.parametrize(("device", "kind", "magnitude", "name"), FAULTS)
def test_the_estimator_drives_the_device_loop_with_faults_safely(
        device: str, kind: FaultKind, magnitude: float, name: str | tuple[str, ...]) -> None:
    """Each fault is counted once, the drive cut, and no current is against the command."""
    schedule = FaultSchedule([Fault(kind, 0.2, math.inf, magnitude)])
    result = simulate(_loop(0.4), DeviceFaults(**{device: schedule}))
    log = result.log
    assert log.rows == 400 and log.metadata["observer"] == "ekf_random_walk"
    latching = {fault: count for fault, count in result.fault_counts.items()
                if count and fault not in NOT_LATCHING}
    names = (name,) if isinstance(name, str) else name
    assert sum(latching.get(fault, 0) for fault in names) == 1 == sum(latching.values())
    measured, commanded = log["motor_current"], log["currents"]
    assert np.all(np.isfinite(measured)) and np.abs(measured).max() <= 1.5 + TOLERANCE_A
    reached = np.any(measured != 0.0, axis=1)
    np.testing.assert_allclose(measured[reached], commanded[reached], rtol=0, atol=TOLERANCE_A)
    after = log["time"] >= 0.2 + 3 * PERIOD
    np.testing.assert_array_equal(measured[after], 0.0)
    assert not log["rendering"][after].any()
    before = log["time"] < 0.2
    assert log["rendering"][before].all()


def test_a_rejected_encoder_glitch_restarts_the_estimator_without_a_jolt() -> None:
    """One reading 5000 counts off: no force that tick, then a restart on the next reading.

    The restart keeps the force estimate and the law's filter: the felt force stays within
    20 mN of F_ref (measured 12.0 mN; 90 mN when the restart zeroed them, 4.7 mN before).
    """
    schedule = FaultSchedule([Fault(FaultKind.GLITCH, 0.2, 0.2 + PERIOD, 5000.0)])
    result = simulate(_loop(0.4), DeviceFaults(encoder1=schedule))
    log = result.log
    glitch = int(np.flatnonzero(np.isclose(log["time"], 0.2))[0])
    assert result.fault_counts["encoder_glitch"] == 1 and result.latched is None
    assert log["rendering"][glitch] == 0.0 and log["rendering"][glitch + 1:].all()
    felt = np.hypot(*(log["felt_force"] - log["force_reference"])[glitch:].T)
    assert felt.max() < 0.02, felt.max()


def _clip_run(feedback: str, hand: str = "grasp") -> dict[str, float]:
    """A 100 ms amplifier clip at 10 mA on joint 1 from 0.3 s, the watchdog reset at 0.5 s.

    Returns the counts and, from the log, the estimator against the truth: the estimate at
    tick k is that of the instant t_k, the plant row k - 1 (its end) the truth then.
    """
    faults = DeviceFaults(amplifier=FaultSchedule([Fault(FaultKind.SATURATION, 0.3, 0.4,
                                                         0.01)]))
    config = _loop(0.8, hand, watchdog_reset_s=0.5,
                   estimator=EstimatorConfig(torque_feedback=feedback))  # type: ignore[arg-type]
    result = simulate(config, faults)
    log = result.log
    time = log["time"][1:]
    bias = log["force_estimate"][1:] - log["felt_force"][:-1]
    rate = np.abs(log["thetadot_estimate"][1:] - log["thetadot"][:-1]).max(axis=1)
    cut = (time >= 0.35) & (time < 0.5)  # latched: the drive cut, the estimator still ticking
    resumed = log["time"] >= 0.5
    felt = np.hypot(*(log["felt_force"] - log["force_reference"])[log["time"] >= 0.55].T)
    return {"clips": result.fault_counts["current_tracking"],
            "latched_rendering": float(log["rendering"][(log["time"] >= 0.31)
                                                         & (log["time"] < 0.5)].max()),
            "resumed_rendering": float(log["rendering"][resumed].min()),
            "bias_x_N": float(bias[cut, 0].mean()), "bias_y_N": float(bias[cut, 1].mean()),
            "rate_error_radps": float(rate[cut].max()),
            "felt_after_rms_N": float(np.sqrt(np.mean(felt**2)))}


def test_the_measured_current_keeps_the_state_in_step_through_a_current_clip() -> None:
    """The clip latches the monitor and cuts the drive; the estimator goes on ticking.

    Fed the measured (cut) current its force estimate stays on the true felt force (mean
    error measured 0.8 mN); fed its own command it absorbs the ~93 mN motor force it
    believes it applies (measured 98 mN off), a desynchronised state.
    """
    measured, commanded = _clip_run("measured"), _clip_run("commanded")
    for run in (measured, commanded):
        assert run["clips"] == 1 and run["latched_rendering"] == 0.0
        assert run["resumed_rendering"] == 1.0  # the reset resumes without re-initialising
        assert run["rate_error_radps"] < 0.1  # the encoders keep the motion in step
        assert run["felt_after_rms_N"] < 0.015  # measured 9.9 / 9.5 mN
    assert abs(measured["bias_x_N"]) < 0.003 and abs(measured["bias_y_N"]) < 0.003, measured
    assert commanded["bias_x_N"] > 0.05, commanded


@pytest.mark.parametrize("clipping", ["dac", "amplifier"])
def test_a_persistent_clip_the_monitor_tolerates_desynchronises_only_the_commanded_torque(
        clipping: str) -> None:
    """A drive that clips at 50 mA (DAC range +-0.1 V, or the amplifier's limit), a monitor
    tolerating it: the law's currents are clipped in ~95 % of the ticks for 1 s.

    Fed the measured current the force estimate stays on the true felt force (measured mean
    error -0.1 mN); fed its command it is 67 mN off. The felt force (100 mN RMS from F_ref:
    the drive cannot render the law) is within 2 mN in both (measured 1.98 mN; the law's
    inertia force J^-T tau - F_hat is fixed by the encoders whatever tau is assumed, only the
    torque noise's covariance differs): what desynchronises is the force estimate.
    """
    drive = ({"dac": DacConfig(full_scale_v=0.1)} if clipping == "dac"
             else {"amplifier": CurrentAmplifierConfig(current_limit_a=0.05)})
    runs = {}
    for feedback in ("measured", "commanded"):
        config = _loop(1.0, safety=SafetyConfig(current_tracking_tolerance_a=2.0),
                       estimator=EstimatorConfig(torque_feedback=feedback),  # type: ignore[arg-type]
                       **drive)
        result = simulate(config)
        assert not any(result.fault_counts.values()), result.fault_counts
        log = result.log
        settled = log["time"][1:] >= 0.3
        runs[feedback] = {
            "clipped": float(np.mean(np.abs(log["currents"] - log["motor_current"]).max(axis=1)
                                     > 1e-3)),
            "bias": (log["force_estimate"][1:] - log["felt_force"][:-1])[settled].mean(axis=0),
            "felt": log["felt_force"]}
    for run in runs.values():
        assert run["clipped"] > 0.9
    assert np.abs(runs["measured"]["bias"]).max() < 0.002, runs["measured"]["bias"]
    assert runs["commanded"]["bias"][0] > 0.04, runs["commanded"]["bias"]
    np.testing.assert_allclose(runs["measured"]["felt"], runs["commanded"]["felt"], rtol=0,
                               atol=5e-3)


@pytest.mark.slow
def test_the_measured_current_keeps_the_rigid_hand_run_in_step_too() -> None:
    measured, commanded = _clip_run("measured", "rigid"), _clip_run("commanded", "rigid")
    assert measured["clips"] == commanded["clips"] == 1
    assert abs(measured["bias_x_N"]) < 0.005, measured  # measured 3.1 mN
    assert commanded["bias_x_N"] > 0.05, commanded  # measured 95 mN


@pytest.mark.slow
@pytest.mark.parametrize("hand", ["grasp", "rigid"])
def test_the_raw_estimate_carries_broadband_noise_the_filter_removes(hand: str) -> None:
    """docs/models.md#estimator: ~55 mN RMS, >99 % of its power above 50 Hz; 20 Hz output.

    Measured (2 Hz motion, after the first second): raw 57.4 / 55.2 mN RMS with 99.98 /
    99.65 % above 50 Hz, the filtered output 1.2 / 3.2 mN RMS from the true felt force
    (grasp / rigid hand).
    """
    log = simulate(_loop(3.0, hand)).log
    keep = log["time"][1:] >= 1.0
    truth = log["felt_force"][:-1][keep]
    error = log["force_estimate"][1:][keep] - truth
    rms = float(np.sqrt(np.mean(np.sum(error**2, axis=1))))
    power = np.abs(np.fft.rfft(error - error.mean(axis=0), axis=0)) ** 2
    above = np.fft.rfftfreq(len(error), PERIOD) > 50.0
    filtered = log["force_estimate_filtered"][1:][keep] - truth
    assert 0.045 < rms < 0.065, rms
    assert power[above].sum() / power.sum() > 0.99
    assert float(np.sqrt(np.mean(np.sum(filtered**2, axis=1)))) < 0.005
