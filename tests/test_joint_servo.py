"""The joint servo laws: the PD and the LWR 4+ joint-impedance law (docs/models.md#arms)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.native import lwr4
from haptic_codegen.runtime.team.control.arms import HOME_JOINT_POSITIONS_RAD, facing_pair
from haptic_codegen.runtime.team.control.joint_servo import JointServo, ServoConfig
from haptic_codegen.runtime.team.simulation import (
    SafeStopError,
    TeamSimulation,
    TeamSimulationConfig,
)

HOME = np.array(HOME_JOINT_POSITIONS_RAD)
LWR = ServoConfig(law="lwr_joint_impedance", damping_ratio=0.7, torque_noise_std_nm=0.0)


def test_joint_impedance_torque_is_the_documented_law() -> None:
    servo = JointServo(LWR, HOME, period_s=1e-3)
    rng = np.random.default_rng(2)
    q, qdot = HOME + rng.normal(0, 0.005, 7), rng.normal(0, 0.2, 7)
    q_ref, rate_before = HOME + rng.normal(0, 0.005, 7), rng.normal(0, 0.2, 7)
    rate = rate_before + rng.normal(0, 1e-4, 7)  # qddot_ref ~ 0.1 rad/s^2
    servo.torque(q, qdot, q_ref, rate_before)  # sets the state qdot_ref(k-1)
    tau, clipped = servo.torque(q, qdot, q_ref, rate)
    mass = lwr4.mass_matrix(q)
    stiffness = np.minimum(1000.0, (2 * math.pi * 80.0) ** 2 * np.diag(lwr4.mass_matrix(HOME)))
    damping = 2 * 0.7 * np.sqrt(stiffness * np.diag(mass))
    expected = (stiffness * (q_ref - q) + damping * (rate - qdot)
                + mass @ ((rate - rate_before) / 1e-3) + lwr4.bias_forces(q, qdot))
    assert not clipped
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)


def test_the_stiffness_cap_binds_on_the_wrist_joint_only() -> None:
    servo = JointServo(LWR, HOME)
    assert servo.joint_stiffness[:6].tolist() == [1000.0] * 6
    assert servo.joint_stiffness[6] == pytest.approx(
        (2 * math.pi * 80.0) ** 2 * lwr4.mass_matrix(HOME)[6, 6])


def test_uncapped_documented_stiffness_diverges_at_1_khz_on_the_rigid_model() -> None:
    """The measurement behind the cap: 1000 N m/rad on joint 7 (omega T = 2.2) rings up."""
    uncapped = ServoConfig(law="lwr_joint_impedance", damping_ratio=0.7,
                           torque_noise_std_nm=0.0, max_joint_frequency_hz=1e4)
    simulation = TeamSimulation(TeamSimulationConfig(duration_s=1.0, box=None, table=None,
                                                     arms=facing_pair(uncapped), backend="numpy"))
    with pytest.raises(SafeStopError, match="servo_divergence"):
        for k in range(100):
            simulation.tick(k * 1e-3)
    capped = TeamSimulation(TeamSimulationConfig(duration_s=1.0, box=None, table=None,
                                                 arms=facing_pair(LWR), backend="numpy"))
    for k in range(300):
        capped.tick(k * 1e-3)
    assert max(float(np.abs(rate).max()) for rate in capped.qdot) < 1e-3


def test_bad_servo_configuration_is_rejected_naming_the_field() -> None:
    with pytest.raises(ConfigurationError, match="law"):
        ServoConfig(law="torque")
    with pytest.raises(ConfigurationError, match="stiffness_nm_per_rad"):
        ServoConfig(stiffness_nm_per_rad=(1.0,) * 6)
    with pytest.raises(ConfigurationError, match="max_joint_frequency_hz"):
        ServoConfig(max_joint_frequency_hz=0.0)
