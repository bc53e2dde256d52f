"""A 6-DoF device with rotational task axes in the device runtime (devices/arm6.toml: a 3-DoF
arm and a gimbal wrist, task x y z rx ry rz): a torque rendered on a still hand, force
feeling about rx, and the RK4 substeps its light wrist needs."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.device import experiments
from haptic_codegen.runtime.device.controller import ControllerSettings
from haptic_codegen.runtime.device.hardware.hand import Sinusoid, Stationary
from haptic_codegen.runtime.device.package import DevicePackage, load_device
from haptic_codegen.runtime.device.simulation import DeviceRun, simulate, simulate_scan

RX = 3


@pytest.fixture(scope="module")
def package(tmp_path_factory: pytest.TempPathFactory) -> DevicePackage:
    out = tmp_path_factory.mktemp("arm6")
    subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", "codegen",
                    "--description", str(REPOSITORY / "devices" / "arm6.toml"), "--dobc",
                    "--out", str(out)], check=True, capture_output=True, timeout=900)
    return load_device(out / "arm6")


@pytest.mark.slow
def test_a_torque_reaches_a_still_hand(package: DevicePackage) -> None:
    """Law none on a hand held still: the felt torque about rx settles to F_ref's 2.5 mN m,
    the other axes to zero (the operator's torsion spring holds the wrist)."""
    reference = np.zeros(6)
    reference[RX] = 2.5e-3
    centre = package.workspace_centre_m
    run = DeviceRun(package, 1.5, hand_trajectory=Stationary(centre),
                    controller=ControllerSettings(law="none"),
                    force_reference=lambda _t, _x: reference)
    result = simulate(run)
    assert result.latched is None and not result.stopped_early
    settled = result.log["time"] >= 1.0
    felt = result.log["felt_force"][settled].mean(axis=0)
    np.testing.assert_allclose(felt[RX], 2.5e-3, rtol=0.05)
    assert np.all(np.abs(felt[[0, 1, 2]]) < 2e-3)  # gravity held: no force on x y z
    assert np.all(np.abs(felt[[4, 5]]) < 2e-4)


@pytest.mark.slow
def test_force_feeling_about_rx_is_compensated(package: DevicePackage) -> None:
    result = experiments.force_feeling(experiments.default_run(package), frequencies=(2.0,),
                                       hands=("grasp",), axis=RX)
    row = result.summary["grasp_2_Hz"]
    without = row["without_compensation"]["felt_torque_rms_Nm"]  # type: ignore[index]
    compensated = row["with_inertia"]["felt_torque_rms_Nm"]  # type: ignore[index]
    assert compensated < 0.5 * without, row
    assert result.summary["axis"] == "rx"


@pytest.mark.slow
def test_light_wrist_needs_more_substeps_than_the_generated_loop(package: DevicePackage
                                                                   ) -> None:
    motion = np.zeros(6)
    motion[RX] = 0.2
    run = DeviceRun(package, 0.2, hand_trajectory=Sinusoid(package.workspace_centre_m, motion,
                                                           2.0))
    assert run.plant_substeps > 4  # the grasp's damping on the pen's 5e-7 kg m^2 about x
    assert replace(run, hand_trajectory=None).plant_substeps == 4
    with pytest.raises(ConfigurationError, match="substeps"):
        simulate_scan(run)
