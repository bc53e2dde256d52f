"""The Pantograph through the device-generic runtime: paper P's experiments A-D on the package
of devices/pantograph.toml (its TABLE II parameters and hardware) with the generic loop, against
the Pantograph's own runtime (runtime/pantograph) on the built-in model: the same metrics.

Measured on the development VM: felt force equal to 1.1e-13 N over a 4 s force-feeling run,
every metric to 8e-14 relative. The bound here, 1e-9 relative, leaves room for a different
rounding of the two models (joint-space vs task-space rigid hand, the description's model vs
the built-in one agree to 1.3e-14) flipping an encoder count on another CPU.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY
from haptic_codegen.runtime.device import experiments as device_experiments
from haptic_codegen.runtime.device.hardware.force_sensor import ForceSensorConfig
from haptic_codegen.runtime.device.hardware.safety import WORKSPACE_X_M
from haptic_codegen.runtime.device.package import load_device
from haptic_codegen.runtime.device.simulation import DeviceRun
from haptic_codegen.runtime.pantograph import experiments
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig

RELATIVE = 1e-9


@pytest.fixture(scope="module")
def generic(tmp_path_factory: pytest.TempPathFactory) -> DeviceRun:
    """The generic run with the Pantograph's settings: home, 50 us plant steps, the Nano17."""
    out = tmp_path_factory.mktemp("pantograph_toml")
    subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", "codegen",
                    "--description", str(REPOSITORY / "devices" / "pantograph.toml"), "--dobc",
                    "--out", str(out)], check=True, capture_output=True, timeout=900)
    package = load_device(out / "pantograph_toml")
    return replace(device_experiments.default_run(package), start_position_m=experiments.HOME_M,
                   substeps=20, force_sensor=ForceSensorConfig())


@pytest.mark.slow
def test_force_generation_and_feeling_equal_the_pantograph_runtime(generic: DeviceRun) -> None:
    own = SimulationConfig(duration_s=1.0)
    generation = device_experiments.force_generation(generic).summary["none"]["x"]  # type: ignore[index]
    expected = experiments.force_generation(own).summary
    for key in ("force_error_mean_N", "force_error_max_step_mean_N", "response_time_90_s"):
        assert generation[key] == pytest.approx(expected[key], rel=RELATIVE)  # type: ignore[index]
    feeling = device_experiments.force_feeling(generic, frequencies=(0.5, 2.0), hands=("grasp",))
    reference = experiments.force_feeling(own)
    for speed, frequency in (("slow", 0.5), ("fast", 2.0)):
        for law in ("without_compensation", "with_inertia", "with_literal"):
            ours = feeling.summary[f"grasp_{frequency:g}_Hz"][law]["felt_force_rms_N"]  # type: ignore[index]
            theirs = reference.summary[speed][law]["felt_force_rms_N"]  # type: ignore[index]
            assert ours == pytest.approx(theirs, rel=RELATIVE), (speed, law)
    np.testing.assert_allclose(feeling.logs["grasp_2Hz_inertia"]["felt_force"],
                               reference.logs["fast_inertia"]["felt_force"], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_observer_without_operator_equals_the_pantograph_runtime(generic: DeviceRun) -> None:
    ours = device_experiments.observer_without_operator(
        replace(generic, start_position_m=(-0.080, 0.070))).summary
    theirs = experiments.observer_without_operator(SimulationConfig(duration_s=1.0)).summary
    for level in ("F_ref_0.01_N", "F_ref_0.05_N", "F_ref_0.10_N"):
        for observer in ("corrected", "printed"):
            for key in ("observer_bias_N", "inertia_estimate_ratio", "duration_s"):
                assert ours[level][observer][key] == pytest.approx(  # type: ignore[index]
                    theirs[level][observer][key], rel=RELATIVE, abs=1e-12)  # type: ignore[index]


@pytest.mark.slow
def test_positioning_equals_the_pantograph_runtime(generic: DeviceRun) -> None:
    """Experiment D (positioning by force, the zones of X_E) through the generic loop."""
    from haptic_codegen.runtime.device.hardware.hand import Sweep
    from haptic_codegen.runtime.device.simulation import simulate

    theirs = experiments.positioning(SimulationConfig(duration_s=1.0)).summary
    left = WORKSPACE_X_M[0]
    start, end = np.array([left + 0.005, 0.070]), np.array([left + 0.115, 0.070])
    for speed, velocity in (("slow", 0.02), ("fast", 0.08)):
        trajectory = Sweep(start, end, velocity)
        run = replace(generic, duration_s=float(trajectory.period_s),
                      start_position_m=tuple(start), hand_trajectory=trajectory,
                      force_reference=experiments.zone_force)
        log = simulate(run).log
        felt = np.linalg.norm(log["felt_force"] - log["force_reference"], axis=1)
        ours = float(np.mean(felt < 0.005))
        assert ours == pytest.approx(theirs[speed]["within_5mN_fraction"],  # type: ignore[index]
                                     rel=RELATIVE, abs=1e-12), speed
