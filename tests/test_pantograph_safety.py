"""Safety of the Pantograph loop (issue 3 item 7): each injected fault leaves the
device in the safe state (zero current) within one tick, latched until reset, and counted.

See docs/hardware.md#safety.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.device.hardware.safety import SafetyConfig
from haptic_codegen.runtime.pantograph.controller import ControllerConfig
from haptic_codegen.runtime.pantograph.simulation import DeviceFaults, SimulationConfig, simulate

HOME = (-0.0125, 0.080)
PERIOD = 1e-3
FAULT_TIME = 0.3


def _config(**changes: object) -> SimulationConfig:
    base = SimulationConfig(
        duration_s=0.6, start_position_m=HOME, plant_step_s=2e-4,
        hand_trajectory=Sinusoid(np.array(HOME), np.array([0.01, 0.0]), 1.0),
        force_reference=lambda _t, _e: np.array([0.05, 0.0]))
    return replace(base, **changes)  # type: ignore[arg-type]


def _encoder_fault(kind: FaultKind) -> DeviceFaults:
    return DeviceFaults(encoder1=FaultSchedule([Fault(kind, FAULT_TIME, np.inf)]))


@pytest.mark.parametrize(("kind", "name", "delay_ticks"), [
    (FaultKind.NAN, "encoder_nonfinite", 0),
    (FaultKind.STALE, "encoder_stale", 3),  # older than 2 periods at the third tick
    (FaultKind.DROPOUT, "encoder_dropout", 3),  # invalid for longer than 2 periods
])
def test_encoder_faults_render_zero_current_and_latch(kind: FaultKind, name: str,
                                                      delay_ticks: int) -> None:
    result = simulate(_config(), _encoder_fault(kind))
    log = result.log
    before = log["time"] < FAULT_TIME
    after = log["time"] >= FAULT_TIME + delay_ticks * PERIOD
    assert np.abs(log["currents"][before]).max() > 0.0
    np.testing.assert_array_equal(log["currents"][after], 0.0)
    assert result.fault_counts[name] == 1
    if kind is not FaultKind.NAN:  # a stale reading is used for at most 2 periods
        assert np.abs(log["currents"][log["time"] >= FAULT_TIME + 3 * PERIOD]).max() == 0.0


def test_a_glitch_is_not_a_fault_but_a_transient_fault_still_latches() -> None:
    brief = DeviceFaults(encoder5=FaultSchedule([Fault(FaultKind.NAN, 0.2, 0.201)]))
    result = simulate(_config(), brief)
    log = result.log
    np.testing.assert_array_equal(log["currents"][log["time"] >= 0.2], 0.0)  # latched
    assert result.fault_counts["encoder_nonfinite"] == 1


def test_reset_after_a_fault_restarts_the_observer_from_rest() -> None:
    brief = DeviceFaults(encoder5=FaultSchedule([Fault(FaultKind.NAN, 0.2, 0.201)]))
    result = simulate(_config(watchdog_reset_s=0.4), brief)
    log = result.log
    resumed = np.flatnonzero(log["time"] >= 0.4)[0]
    assert np.abs(log["currents"][resumed:]).max() > 0.0
    np.testing.assert_array_equal(log["currents"][(log["time"] >= 0.2) & (log["time"] < 0.4)], 0)
    # the observer starts from F_hat_h = 0 after the reset (one tick of filtering)
    assert np.abs(log["force_estimate"][resumed]).max() < 0.01


def test_hand_force_beyond_the_limit_latches() -> None:
    config = _config(safety=SafetyConfig(hand_force_limit_n=0.06),
                     controller=ControllerConfig(law="none"),
                     hand_trajectory=Sinusoid(np.array(HOME), np.array([0.02, 0.0]), 3.0))
    result = simulate(config)
    assert result.fault_counts["hand_force_limit"] == 1
    latched = np.flatnonzero(np.hypot(*result.log["felt_force"].T) > 0.06)[0]
    np.testing.assert_array_equal(result.log["currents"][latched + 1:], 0.0)


def test_leaving_the_workspace_brakes_until_back_inside() -> None:
    # a hand moving 60 mm to the left of home crosses x = -87 mm... and comes back
    config = _config(duration_s=1.0, start_position_m=(-0.060, 0.080),
                     hand_trajectory=Sinusoid(np.array([-0.060, 0.080]), np.array([0.04, 0.0]),
                                              1.0))
    result = simulate(config)
    log = result.log
    outside = log["position"][:, 0] < -0.087 - 2e-4  # beyond a count's worth of margin
    inside = log["position"][:, 0] > -0.087 + 2e-4
    assert outside.sum() > 50 and result.fault_counts["workspace"] == 1
    rendering = log["rendering"] > 0
    assert not rendering[outside].any()
    assert rendering[inside].all()  # no latch: rendering resumes once back inside
    braking = log["braking"] > 0
    assert braking[outside].all() and not (braking & rendering).any()
    # the brake opposes the joint motion measured over the tick before: it only dissipates
    rate = np.diff(log["theta_measured"], axis=0, prepend=log["theta_measured"][:1]) / PERIOD
    brake = log["currents"][braking]
    assert np.all(brake * rate[braking] <= 0.0) and np.abs(brake).max() > 0.0
    assert np.abs(brake).max() <= 1.5


def test_current_saturation_is_counted() -> None:
    config = _config(force_reference=lambda _t, _e: np.array([2.0, 0.0]),
                     safety=SafetyConfig(hand_force_limit_n=50.0))
    result = simulate(config)
    assert result.fault_counts["current_saturation"] > 0
    assert np.abs(result.log["currents"]).max() <= 1.5 + 1e-12
