"""The Pantograph runtime (issue 3): observer dynamics, control laws, fused tick against the
step-by-step path, saturation, the experiments' headline figures, and the CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.pantograph import experiments
from haptic_codegen.runtime.pantograph.controller import (
    LAWS,
    OBSERVERS,
    Controller,
    ControllerConfig,
    initial_state,
    step_by_step_tick,
)
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

P = pantograph.DEFAULT_PARAMETERS
HOME_THETA = pantograph.inverse_kinematics(np.array([-0.0125, 0.080]), P)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("observer", OBSERVERS)
def test_fused_tick_equals_the_step_by_step_path(law: str, observer: str) -> None:
    """One generated C call per tick == separate generated calls + numpy, over 300 ticks."""
    config = ControllerConfig(law=law, observer=observer)  # type: ignore[arg-type]
    controller = Controller(config, P)
    rng = np.random.default_rng(7)
    theta = HOME_THETA.copy()
    fused = reference = initial_state(theta)
    for k in range(300):
        theta = theta + 2e-4 * np.array([np.sin(k / 25), np.cos(k / 40)]) + rng.normal(0, 2e-5, 2)
        force = np.array([0.05 * np.sin(k / 50), 0.02])
        a = controller.tick(theta, fused, force)
        b = step_by_step_tick(theta, reference, force, config, P)
        for x, y in ((a.currents, b.currents), (a.state, b.state),
                     (a.force_estimate, b.force_estimate), (a.inertia_force, b.inertia_force),
                     (a.motor_force, b.motor_force)):
            # same operations in C and numpy; the state feeds back, so rounding accumulates
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-15)
        fused, reference = a.state, b.state


def _observer_step_response(gain: float, rate: float) -> float:
    """90 % time of F_hat_h after a step of the force applied to a device at rest."""
    config = ControllerConfig(law="none", observer="corrected", observer_gain_radps=gain,
                              rate_hz=rate)
    controller = Controller(config, P)
    state = initial_state(HOME_THETA)
    state[10:12] = [0.05, 0.0]  # the device is held: the applied force is all disturbance
    for k in range(1, int(2.0 * rate)):
        state = controller.tick(HOME_THETA, state, np.zeros(2)).state
        state[10:12] = [0.05, 0.0]
        if state[14] >= 0.9 * 0.05:
            return k / rate
    return math.inf


@pytest.mark.parametrize(("gain", "rate"), [(20.0, 1000.0), (25.0, 1000.0), (23.0, 10000.0)])
def test_observer_90_percent_time_is_2_3_over_g(gain: float, rate: float) -> None:
    """Exact ZOH: F_hat_k = (1 - e^{-g k T}) F, so the 90 % time is ln(10)/g within a tick."""
    measured = _observer_step_response(gain, rate)
    assert abs(measured - math.log(10) / gain) <= 1.0 / rate
    assert abs(measured - 2.3 / gain) <= 0.1 * 2.3 / gain


def test_saturation_keeps_the_force_direction() -> None:
    config = ControllerConfig(law="none")
    result = Controller(config, P).tick(HOME_THETA, initial_state(HOME_THETA),
                                        np.array([3.0, -2.0]))  # far beyond 0.39 N
    assert result.saturation_scale < 0.2
    assert max(abs(result.currents)) == pytest.approx(config.current_limit_a, rel=1e-12)
    applied = result.state[10:12]
    np.testing.assert_allclose(applied / np.linalg.norm(applied), np.array([3.0, -2.0])
                               / np.hypot(3.0, 2.0), atol=1e-12)


@pytest.fixture(scope="module")
def observer_experiment() -> experiments.ExperimentResult:
    return experiments.observer_without_operator()


@pytest.mark.slow
def test_corrected_observer_is_unbiased_without_operator_where_eq_22_is_not(
    observer_experiment: experiments.ExperimentResult,
) -> None:
    """: paper P eq. 22 estimates F_h - dM_n/dt xdot; the corrected observer does not.

    See docs/models.md#dobc.
    """
    row = observer_experiment.summary["F_ref_0.10_N"]
    assert row["corrected"]["observer_bias_N"] < 1e-3  # type: ignore[index]
    assert row["printed"]["observer_bias_N"] > 1e-2  # type: ignore[index]
    for key in ("F_ref_0.01_N", "F_ref_0.05_N", "F_ref_0.10_N"):
        ratio = observer_experiment.summary[key]["corrected"]["inertia_estimate_ratio"]  # type: ignore[index]
        assert 0.95 < ratio < 1.06  # F_inertia -> F_ref (paper Fig. 9b)


@pytest.fixture(scope="module")
def feeling() -> experiments.ExperimentResult:
    return experiments.force_feeling()


@pytest.mark.slow
def test_literal_law_estimate_equals_f_ref_by_construction(
    feeling: experiments.ExperimentResult,
) -> None:
    for speed in ("slow", "fast"):
        log = feeling.logs[f"{speed}_literal"]
        np.testing.assert_allclose(log["force_estimate"], log["force_reference"], atol=1e-12)
        literal = feeling.summary[speed]["with_literal"]  # type: ignore[index]
        assert literal["estimate_error_rms_N"] < 1e-12
        assert literal["felt_force_rms_N"] > 5e-3  # what the paper's plot cannot show


@pytest.mark.slow
def test_inertia_compensation_reduces_the_true_felt_error(
    feeling: experiments.ExperimentResult,
) -> None:
    fast = feeling.summary["fast"]
    without = fast["without_compensation"]["felt_force_rms_N"]  # type: ignore[index]
    with_inertia = fast["with_inertia"]["felt_force_rms_N"]  # type: ignore[index]
    # measured: 93.0 mN without, 7.0 mN with the default law, at 2 Hz, 20 mm, F_ref 50 mN
    assert without > 0.08
    assert with_inertia < 0.010


@pytest.mark.slow
def test_force_generation_meets_the_paper_claim() -> None:
    result = experiments.force_generation()
    assert result.summary["force_error_mean_N"] < 0.007
    assert result.summary["response_time_90_s"] < 0.1


def test_configuration_errors_name_the_field() -> None:
    with pytest.raises(ConfigurationError, match="'law'"):
        ControllerConfig(law="magic")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match=r"'velocity_cutoff_hz'.*Nyquist"):
        ControllerConfig(velocity_cutoff_hz=600.0)
    with pytest.raises(ConfigurationError, match="'observer_gain_radps'"):
        ControllerConfig(observer_gain_radps=-1.0)
    with pytest.raises(ConfigurationError, match="'plant_step_s'"):
        SimulationConfig(duration_s=1.0, plant_step_s=3e-4)
    with pytest.raises(ConfigurationError, match="'start_position_m'"):
        SimulationConfig(duration_s=1.0, start_position_m=(0.0, 0.3))
    with pytest.raises(ConfigurationError, match="'duration_s'"):
        replace(SimulationConfig(duration_s=1.0), duration_s=-1.0)


@pytest.mark.slow
def test_cli_writes_summary_log_and_figures(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "haptic_codegen.runtime.cli", "pantograph", "observer",
         "--out", str(tmp_path),
         "--gain", "25"], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["configuration"]["controller"]["observer_gain_radps"] == 25.0
    assert "observer_bias_N" in summary["metrics"]["F_ref_0.10_N"]["corrected"]
    assert (tmp_path / "observer.png").stat().st_size > 10_000
    from haptic_codegen.runtime.core.log import load

    log = load(tmp_path / "logs" / "corrected_0.10N" / "log.npz")
    assert log.units["felt_force"] == "N" and log.rows > 100


def test_fast_path_equals_the_device_loop_bit_for_bit() -> None:
    """closed_loop_tick_scan (one C call) == the device-object loop, same plant step."""
    from haptic_codegen.runtime.device.hardware.hand import Sinusoid
    from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast

    config = SimulationConfig(
        duration_s=1.5, plant_step_s=2.5e-4,
        hand_trajectory=Sinusoid(np.array([-0.0125, 0.080]), np.array([0.02, 0.0]), 2.0),
        force_reference=lambda t, _e: np.array([0.05, 0.02 * np.sin(3 * t)]))
    device, fast = simulate(config), simulate_fast(config)
    for name in ("felt_force", "force_estimate", "inertia_force", "currents", "position"):
        np.testing.assert_array_equal(fast.log[name], device.log[name])
    assert fast.fault_counts == device.fault_counts


def test_fast_path_refuses_what_it_does_not_model() -> None:
    from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast

    with pytest.raises(ConfigurationError, match="'controller'"):
        simulate_fast(SimulationConfig(duration_s=0.1, plant_step_s=2.5e-4,
                                       controller=ControllerConfig(law="literal")))
    with pytest.raises(ConfigurationError, match="'plant_step_s'"):
        simulate_fast(SimulationConfig(duration_s=0.1, plant_step_s=5e-5))
