"""Hardware faults of the Pantograph: every kind detected, counted and made safe.

The promises (docs/hardware.md#safety): each injected fault is counted by kind; the
measured motor current never exceeds the continuous limit; no fault reverses the force
(a current reaching a winding is either zero, the brake's, or the commanded one within the
monitor's tolerance); ``simulate()`` always returns its log. Magnitudes are varied beyond the
ones a campaign found, because other ones will be tried.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.generated import layouts
from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.device.hardware.safety import (
    FAULT_NAMES,
    NOT_LATCHING,
    SafetyConfig,
)
from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast
from haptic_codegen.runtime.pantograph.simulation import (
    DeviceFaults,
    SimulationConfig,
    simulate,
)

HOME = (-0.0125, 0.080)
PERIOD = 1e-3
START = 0.2  # [s] fault onset
LIMIT_A = 1.5
TOLERANCE_A = SafetyConfig().current_tracking_tolerance_a


def _config(**changes: object) -> SimulationConfig:
    base = SimulationConfig(
        duration_s=0.4, start_position_m=HOME, plant_step_s=2e-4,
        hand_trajectory=Sinusoid(np.array(HOME), np.array([0.01, 0.0]), 1.0),
        force_reference=lambda _t, _e: np.array([0.05, 0.02]))
    return replace(base, **changes)  # type: ignore[arg-type]


def _schedule(kind: FaultKind, magnitude: float = 0.0, duration: float = math.inf
              ) -> FaultSchedule:
    return FaultSchedule([Fault(kind, START, START + duration, magnitude)])


def _assert_safe(log: object) -> None:
    """Measured currents within the limit and never against the command."""
    measured, commanded = log["motor_current"], log["currents"]  # type: ignore[index]
    assert np.all(np.isfinite(measured))
    assert np.abs(measured).max() <= LIMIT_A + TOLERANCE_A
    reached = np.any(measured != 0.0, axis=1)
    # wherever a current reaches the windings it is the commanded one (to the tolerance)
    np.testing.assert_allclose(measured[reached], commanded[reached], rtol=0, atol=TOLERANCE_A)


# A stale or unacknowledged output under a moving command is caught by whichever detector
# sees it first: the current monitor (the same tick) or the age of the sample (2 periods).
STALE_DAC = ("current_tracking", "dac_stale")
DRIVE_FAULTS = [
    ("dac", FaultKind.NAN, 0.0, "dac_nonfinite"),
    ("dac", FaultKind.STALE, 0.0, STALE_DAC),
    ("dac", FaultKind.DROPOUT, 0.0, ("current_tracking", "dac_dropout")),
    ("dac", FaultKind.GLITCH, 0.5, "current_tracking"),  # +0.5 V = +0.25 A
    ("dac", FaultKind.GLITCH, -7.0, "current_tracking"),
    ("dac", FaultKind.SATURATION, 0.0, "current_tracking"),  # clipped to 0 V
    ("dac5", FaultKind.NAN, 0.0, "dac_nonfinite"),
    ("amplifier", FaultKind.NAN, 0.0, "amplifier_nonfinite"),
    ("amplifier", FaultKind.STALE, 0.0, ("current_tracking", "amplifier_stale")),
    ("amplifier", FaultKind.SATURATION, 0.001, "current_tracking"),
    ("amplifier", FaultKind.GLITCH, 3.0, "overcurrent"),
    ("amplifier", FaultKind.GLITCH, 100.0, "overcurrent"),
    ("amplifier", FaultKind.GLITCH, -0.05, "current_tracking"),
    ("amplifier5", FaultKind.GLITCH, 1e6, "overcurrent"),
]


@pytest.mark.parametrize(("device", "kind", "magnitude", "name"), DRIVE_FAULTS)
def test_drive_faults_are_detected_counted_and_cut_the_motors(
        device: str, kind: FaultKind, magnitude: float, name: str | tuple[str, ...]) -> None:
    # a moving command, so a stale output differs from it
    config = _config(force_reference=lambda t, _e: np.array([0.05 + 0.05 * math.sin(20 * t),
                                                             0.02]))
    result = simulate(config, DeviceFaults(**{device: _schedule(kind, magnitude)}))
    log = result.log
    names = (name,) if isinstance(name, str) else name
    latching = {kind: count for kind, count in result.fault_counts.items()
                if count and kind not in NOT_LATCHING}
    assert sum(latching.get(kind, 0) for kind in names) == 1 == sum(latching.values()), latching
    _assert_safe(log)
    after = log["time"] >= START + 3 * PERIOD
    np.testing.assert_array_equal(log["motor_current"][after], 0.0)  # latched, cut
    assert log.rows == 400  # the whole log is kept


def test_a_stale_dac_under_a_constant_command_is_caught_by_its_age() -> None:
    still = _config(hand_trajectory=None, force_reference=lambda _t, _e: np.zeros(2))
    result = simulate(still, DeviceFaults(dac=_schedule(FaultKind.STALE)))
    assert result.fault_counts["dac_stale"] == 1
    late = result.log["time"] >= START + 3 * PERIOD
    np.testing.assert_array_equal(result.log["motor_current"][late], 0.0)


def test_an_amplifier_glitch_of_50_ms_never_reaches_the_motor() -> None:
    result = simulate(_config(), DeviceFaults(amplifier=_schedule(FaultKind.GLITCH, 3.0, 0.05)))
    assert result.fault_counts["overcurrent"] == 1
    _assert_safe(result.log)
    felt = np.hypot(*result.log["felt_force"][result.log["time"] >= START].T)
    assert felt.max() < 0.2  # the 1.01 N the unmonitored chain put on the hand is gone


@pytest.mark.parametrize("magnitude", [5000.0, -800.0, 1e9, 1e300])
def test_an_encoder_glitch_is_rejected_without_force(magnitude: float) -> None:
    schedule = _schedule(FaultKind.GLITCH, magnitude, PERIOD)  # one tick
    result = simulate(_config(), DeviceFaults(encoder1=schedule))
    log = result.log
    assert result.fault_counts["encoder_glitch"] == 1 and log.rows == 400
    glitch = np.flatnonzero(np.isclose(log["time"], START))[0]
    assert log["rendering"][glitch] == 0.0  # the sample was not used
    assert log["rendering"][glitch + 1:].all()  # one glitch does not latch
    assert np.abs(log["currents"]).max() < LIMIT_A  # no saturated currents from it
    _assert_safe(log)


def test_a_lasting_encoder_offset_latches_on_the_repeat() -> None:
    result = simulate(_config(), DeviceFaults(encoder5=_schedule(FaultKind.GLITCH, 5000.0)))
    assert result.fault_counts["encoder_glitch"] == 2  # rejected, then latched on the repeat
    np.testing.assert_array_equal(result.log["currents"][result.log["time"] > START], 0.0)


def test_a_force_sensor_nan_is_counted_and_tolerated() -> None:
    config = _config(sensor_contact=True, hand_trajectory=None)
    result = simulate(config, DeviceFaults(force_sensor=_schedule(FaultKind.NAN)))
    assert result.fault_counts["force_sensor_nonfinite"] == 1
    assert "force_sensor_nonfinite" in NOT_LATCHING
    reading = result.log["sensor_reading"]
    assert np.isnan(reading[result.log["time"] >= START]).all()
    assert result.log["rendering"][-1] == 1.0  # the DOBC does not use the Nano17


def test_a_reference_turning_nan_mid_run_keeps_the_log() -> None:
    def reference(time: float, _position: object) -> np.ndarray:
        return np.array([math.nan, 0.0]) if time >= START else np.array([0.05, 0.0])

    result = simulate(_config(force_reference=reference))
    assert result.fault_counts["reference_nonfinite"] == 1 and result.log.rows == 400
    np.testing.assert_array_equal(result.log["currents"][result.log["time"] >= START], 0.0)


def test_a_coasting_device_is_braked_and_the_log_kept() -> None:
    """No operator, pushed out of the workspace: the brake stops it; nothing raises."""
    push = SimulationConfig(duration_s=1.0, start_position_m=(0.055, 0.045),
                            force_reference=lambda _t, _e: np.array([0.4, -0.4]),
                            plant_step_s=2e-4)
    result = simulate(push)
    log = result.log
    assert result.fault_counts["workspace"] >= 1
    if result.stopped_early:
        assert result.stop_cause == "chain_unassemblable" and log.rows > 0
    assert log["braking"].any()
    speed = np.abs(np.diff(log["theta"], axis=0)).max(axis=1)[-50:] / PERIOD
    assert speed.max() < 0.5  # [rad/s] stopped by the end


@pytest.mark.parametrize(("field", "value"), [("m2", -0.014), ("l2", 0.0), ("Ic3", -1e-6),
                                              ("c1", 0.07), ("l5", math.nan)])
def test_physical_parameters_are_validated_by_name(field: str, value: float) -> None:
    p = pantograph.DEFAULT_PARAMETERS.copy()
    p[layouts.PANTOGRAPH_PARAMETERS.index(field)] = value
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        SimulationConfig(duration_s=0.1, parameters=tuple(p))


def test_all_masses_negated_is_refused() -> None:
    p = pantograph.DEFAULT_PARAMETERS.copy()
    for name in ("m1", "m2", "m3", "m4"):
        p[layouts.PANTOGRAPH_PARAMETERS.index(name)] *= -1
    with pytest.raises(ConfigurationError, match=r"'m1'.*> 0 kg"):
        SimulationConfig(duration_s=0.1, parameters=tuple(p))


@pytest.mark.parametrize("limit", [-1.5, -0.3])
def test_the_generated_tick_takes_the_current_limit_by_magnitude(limit: float) -> None:
    gains = layouts.PANTOGRAPH_CONTROL_GAINS
    theta = pantograph.inverse_kinematics(np.array(HOME), P := pantograph.DEFAULT_PARAMETERS)
    state = np.zeros(layouts.PANTOGRAPH_CONTROL_STATE.size)
    state[layouts.PANTOGRAPH_CONTROL_STATE.slice("theta_previous")] = theta
    values = dict(control_period_s=1e-3, observer_gain_radps=23.0, velocity_cutoff_hz=400.0,
                  acceleration_cutoff_hz=40.0, torque_constant_nm_per_a=16.1e-3)
    big_force = np.array([3.0, -2.0])  # saturates
    negative = pantograph.control_tick(theta, state, big_force,
                                       gains.pack(values, current_limit_a=limit), P)[0]
    positive = pantograph.control_tick(theta, state, big_force,
                                       gains.pack(values, current_limit_a=-limit), P)[0]
    np.testing.assert_array_equal(negative, positive)
    assert np.abs(negative).max() == pytest.approx(abs(limit), rel=1e-12)


@pytest.mark.parametrize("latched", [1.0, 2.0, -1.0, 1e-300])
def test_the_closed_loop_latch_is_a_boolean(latched: float) -> None:
    config = _config(duration_s=0.05, plant_step_s=2.5e-4)
    plant, controller = config.initial_conditions()
    loop = layouts.PANTOGRAPH_LOOP_STATE
    state = loop.pack(plant=plant, controller=controller, latched=latched)
    count = 5
    outputs = pantograph.closed_loop_tick_scan(
        count, state, np.tile([0.05, 0.0], (count, 1)),
        np.tile(np.concatenate([HOME, [0.0, 0.0]]), (count, 1)), config.environment(),
        config.controller.gains(), _hardware(config), np.array(config.parameters))
    np.testing.assert_array_equal(outputs[4], 0.0)  # currents: none, never reversed
    assert loop.get(outputs[0], "latched") == 1.0


def _hardware(config: SimulationConfig) -> np.ndarray:
    from haptic_codegen.runtime.pantograph.fast_loop import _hardware as hardware

    return hardware(config)


@pytest.mark.slow
def test_idle_filter_states_never_go_subnormal() -> None:
    """60 s with a still hand on the fast path: every state entry is 0 or >= 1e-200."""
    still = SimulationConfig(duration_s=60.0, start_position_m=HOME, plant_step_s=2.5e-4,
                             hand_trajectory=Sinusoid(np.array(HOME), np.zeros(2), 1.0),
                             force_reference=lambda _t, _e: np.zeros(2))
    result = simulate_fast(still)
    final = result.log.metadata["final_state"]
    magnitudes = np.abs(np.asarray(final))
    assert np.all((magnitudes == 0.0) | (magnitudes >= 1e-200)), magnitudes.min()


def test_every_fault_kind_is_reported() -> None:
    counts = simulate(_config(duration_s=0.01)).fault_counts
    assert set(counts) == set(FAULT_NAMES)


@pytest.mark.slow
def test_the_fault_campaign_command_holds_its_promises(tmp_path: object) -> None:
    """``haptic-codegen faults --system pantograph``: every case detected or tolerated."""
    import json
    from pathlib import Path

    from haptic_codegen.runtime.cli import main

    out = Path(str(tmp_path)) / "faults"
    assert main(["faults", "--out", str(out), "--system", "pantograph"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["promises"] == {"cases": 43, "all_detected_or_tolerated": True,
                                   "current_within_limit": True, "no_reversed_force": True}
    assert all(row["log_rows"] > 0 for row in summary["rows"])
    assert b"\r\n" not in (out / "faults.csv").read_bytes()
