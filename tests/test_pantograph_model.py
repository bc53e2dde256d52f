"""The Pantograph model checked three ways: an independent sympy derivation, finite
differences, and physics invariants (docs/models.md#pantograph; issue 2 item 6)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close, workspace_configurations

from haptic_codegen.generated.native import pantograph as native
from haptic_codegen.modeling.registry import casadi_functions
from haptic_codegen.modeling.sympy_reference import pantograph as reference
from haptic_codegen.runtime.pantograph.model_summary import (
    workspace_grid,
    worst_direction_underestimate,
)

CASADI = casadi_functions("pantograph")
CONFIGURATIONS = workspace_configurations(50, seed=2)
RATES = np.random.default_rng(3).uniform(-3.0, 3.0, (50, 2))  # [rad/s]

# The sympy reference evaluates at 40 digits and rounds once, so the tolerance bounds only
# the float64 rounding of the CasADi graph: ~1e-15 per operation over a few thousand
# operations on well-conditioned quantities (cond(J) <= 3.7 on the workspace).
RTOL_REFERENCE = 1e-12


def casadi(name: str, *arguments: np.ndarray) -> np.ndarray:
    return np.asarray(CASADI[name](*arguments).full()).squeeze()


@pytest.mark.parametrize("index", range(len(CONFIGURATIONS)))
def test_casadi_matches_sympy(index: int, parameter_set: tuple[str, np.ndarray]) -> None:
    _, p = parameter_set
    theta, thetadot = CONFIGURATIONS[index], RATES[index]
    assert_close(casadi("forward_kinematics", theta, p),
                 reference.forward_kinematics(theta, p), RTOL_REFERENCE, "E")
    assert_close(casadi("passive_angles", theta, p),
                 reference.passive_angles(theta, p), RTOL_REFERENCE, "passive angles")
    assert_close(casadi("jacobian", theta, p), reference.jacobian(theta, p), RTOL_REFERENCE, "J")
    assert_close(casadi("velocity_map", theta, p),
                 reference.velocity_map(theta, p), RTOL_REFERENCE, "S")
    assert_close(casadi("joint_inertia", theta, p),
                 reference.joint_inertia(theta, p), RTOL_REFERENCE, "I_red")
    assert_close(casadi("joint_coriolis", theta, thetadot, p) @ thetadot,
                 reference.joint_bias(theta, thetadot, p), RTOL_REFERENCE, "h_red")
    assert_close(casadi("task_inertia", theta, p),
                 reference.task_inertia(theta, p), RTOL_REFERENCE, "M_n")
    xdot = reference.jacobian(theta, p) @ thetadot
    assert_close(casadi("task_coriolis", theta, thetadot, p) @ xdot,
                 reference.task_coriolis_force(theta, thetadot, p), RTOL_REFERENCE, "C_n xdot")
    # In 2-D the skew condition fixes C_n uniquely, so the matrices must agree too.
    assert_close(casadi("task_coriolis", theta, thetadot, p),
                 reference.task_coriolis_matrix(theta, thetadot, p), RTOL_REFERENCE, "C_n")
    assert_close(casadi("task_inertia_paper", theta, p),
                 reference.task_inertia_paper(theta, p), RTOL_REFERENCE, "M_n paper")
    assert_close(casadi("kinetic_energy", theta, thetadot, p),
                 reference.kinetic_energy(theta, thetadot, p), RTOL_REFERENCE, "T")
    position = reference.forward_kinematics(theta, p)
    assert_close(casadi("inverse_kinematics", position, p),
                 reference.inverse_kinematics(position, p), RTOL_REFERENCE, "IK")


def test_default_set_reproduces_spec_reference_magnitudes() -> None:
    """docs/models.md#dynamics: M_n at home ~ diag(35, 23) g; E at home = (-12.5, 80.0) mm."""
    p = native.DEFAULT_PARAMETERS
    home = np.deg2rad([37.59, 142.41])
    np.testing.assert_allclose(native.forward_kinematics(home, p), [-0.0125, 0.0800], atol=5e-5)
    # 0.5 g: the spec rounds the diagonal to whole grams.
    np.testing.assert_allclose(native.task_inertia(home, p),
                               [[0.0354, 0.0006], [0.0006, 0.0233]], atol=5e-4)


def test_workspace_rectangle_properties() -> None:
    """Properties over the 30-degree rectangle: transmission >= 30 deg, cond(J) in 1.0-3.7,
    lambda_min(M_n) in 20-28 g and lambda_max in 28-98 g.

    See docs/models.md#kinematics.
    """
    p = native.DEFAULT_PARAMETERS
    grid = workspace_grid(60, 40)
    transmission = np.array([native.transmission_angles(t, p).min() for t in grid])
    condition = np.array([np.linalg.cond(native.jacobian(t, p)) for t in grid])
    eigenvalues = np.array([np.linalg.eigvalsh(native.task_inertia(t, p)) for t in grid])
    assert np.rad2deg(transmission.min()) >= 30.0
    assert 1.0 <= condition.min() < 1.01 and 3.6 < condition.max() < 3.75
    assert 0.0195 < eigenvalues[:, 0].min() and eigenvalues[:, 0].max() < 0.0285
    assert 0.028 < eigenvalues[:, 1].min() and eigenvalues[:, 1].max() < 0.0985


def test_jacobian_equals_finite_differences_of_forward_kinematics() -> None:
    p = native.DEFAULT_PARAMETERS
    step = 1e-6  # [rad]; central differences: truncation ~ step^2 |E'''| ~ 1e-14 m
    for theta in CONFIGURATIONS[:20]:
        columns = [
            (native.forward_kinematics(theta + step * e, p)
             - native.forward_kinematics(theta - step * e, p)) / (2 * step)
            for e in np.eye(2)
        ]
        # rounding of E (1e-17 m) / step dominates: 1e-11 m/rad against |J| ~ 0.1 m/rad
        assert_close(native.jacobian(theta, p), np.column_stack(columns), 1e-8, "J")


def test_coriolis_equals_christoffel_symbols_of_finite_differenced_inertia() -> None:
    """C_ij = sum_k 1/2 (dI_ij/dq_k + dI_ik/dq_j - dI_jk/dq_i) qdot_k with dI/dq numerical."""
    p = native.DEFAULT_PARAMETERS
    step = 1e-6
    for theta, thetadot in zip(CONFIGURATIONS[:20], RATES[:20], strict=True):
        derivative = np.array([
            (native.joint_inertia(theta + step * e, p) - native.joint_inertia(theta - step * e, p))
            / (2 * step)
            for e in np.eye(2)
        ])  # derivative[k] = dI/dq_k
        christoffel = 0.5 * (np.einsum("kij->ijk", derivative) + np.einsum("jik->ijk", derivative)
                             - np.einsum("ijk->ijk", derivative))
        expected = np.einsum("ijk,k->ij", christoffel, thetadot)
        assert_close(native.joint_coriolis(theta, thetadot, p), expected, 1e-7, "C_red")


def _passive_joints(theta: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    joint2 = p[0] * np.array([np.cos(theta[0]), np.sin(theta[0])])
    joint4 = np.array([-p[4], 0.0]) + p[3] * np.array([np.cos(theta[1]), np.sin(theta[1])])
    return joint2, joint4


def test_loop_closure(parameter_set: tuple[str, np.ndarray]) -> None:
    _, p = parameter_set
    for theta in workspace_grid(30, 20):
        joint2, joint4 = _passive_joints(theta, p)
        position = native.forward_kinematics(theta, p)
        assert abs(np.linalg.norm(position - joint2) - p[1]) < 1e-12
        assert abs(np.linalg.norm(position - joint4) - p[2]) < 1e-12


def test_loop_closure_with_unequal_distal_links() -> None:
    """The general circle intersection, not paper P eq. 5's l2 = l3 special case."""
    p = native.DEFAULT_PARAMETERS.copy()
    p[1], p[2] = 0.078, 0.070
    theta = np.deg2rad([40.0, 140.0])
    joint2, joint4 = _passive_joints(theta, p)
    position = native.forward_kinematics(theta, p)
    np.testing.assert_allclose(
        [np.linalg.norm(position - joint2), np.linalg.norm(position - joint4)], [0.078, 0.070],
        rtol=0, atol=1e-15,
    )
    assert_close(position, reference.forward_kinematics(theta, p), RTOL_REFERENCE, "E")


def test_task_inertia_is_symmetric_positive_definite(parameter_set: tuple[str, np.ndarray]) -> None:
    _, p = parameter_set
    for theta in workspace_grid(30, 20):
        inertia = native.task_inertia(theta, p)
        np.testing.assert_array_equal(inertia, inertia.T)
        assert np.linalg.eigvalsh(inertia).min() > 0.015  # [kg]


def test_inertia_rate_minus_twice_coriolis_is_skew_along_a_trajectory() -> None:
    p = native.DEFAULT_PARAMETERS
    times = np.linspace(0.0, 2.0, 41)
    for t in times:
        theta = np.deg2rad([37.59, 142.41]) + 0.3 * np.array([np.sin(2 * t), np.sin(3 * t + 1)])
        thetadot = 0.3 * np.array([2 * np.cos(2 * t), 3 * np.cos(3 * t + 1)])
        rate = native.task_inertia_rate(theta, thetadot, p)
        skew = rate - 2.0 * native.task_coriolis(theta, thetadot, p)
        assert np.abs(skew + skew.T).max() <= 1e-13 * np.abs(rate).max()
        # and the symbolic dM_n/dt equals the finite difference along the trajectory
        step = 1e-6
        numeric = (native.task_inertia(theta + step * thetadot, p)
                   - native.task_inertia(theta - step * thetadot, p)) / (2 * step)
        assert_close(rate, numeric, 1e-7, "dM_n/dt")


def _free_acceleration(theta: np.ndarray, thetadot: np.ndarray, p: np.ndarray) -> np.ndarray:
    inertia = native.joint_inertia(theta, p)
    return -np.linalg.solve(inertia, native.joint_coriolis(theta, thetadot, p) @ thetadot)


def test_kinetic_energy_is_conserved_in_free_motion() -> None:
    """RK4 over 1 s of free motion (tau = 0, no friction): relative drift < 1e-8.

    See docs/models.md#dynamics.
    """
    p = native.DEFAULT_PARAMETERS
    theta, thetadot = np.deg2rad([37.59, 142.41]), np.array([0.4, -0.3])
    dt = 1e-3
    energy_start = native.kinetic_energy(theta, thetadot, p)
    for _ in range(1000):
        k1 = thetadot, _free_acceleration(theta, thetadot, p)
        k2 = (thetadot + 0.5 * dt * k1[1],
              _free_acceleration(theta + 0.5 * dt * k1[0], thetadot + 0.5 * dt * k1[1], p))
        k3 = (thetadot + 0.5 * dt * k2[1],
              _free_acceleration(theta + 0.5 * dt * k2[0], thetadot + 0.5 * dt * k2[1], p))
        k4 = (thetadot + dt * k3[1],
              _free_acceleration(theta + dt * k3[0], thetadot + dt * k3[1], p))
        theta = theta + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        thetadot = thetadot + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    drift = abs(native.kinetic_energy(theta, thetadot, p) / energy_start - 1.0)
    assert drift < 1e-8
    assert np.linalg.norm(theta - np.deg2rad([37.59, 142.41])) > 0.2  # it really moved


@pytest.mark.parametrize(
    ("name", "worst_range"),
    [("as_printed", (0.258, 0.534)), ("default", (0.158, 0.480))],
)
def test_paper_task_inertia_underestimates_the_exact_one(
    name: str, worst_range: tuple[float, float]
) -> None:
    """: paper P eqs. 16-17 as printed underestimate M_n by 25-53 % over the workspace.

    Measured here (60 x 40 grid of the 30-degree rectangle) as the worst-direction
    underestimate 1 - min_u u^T M_paper u / u^T M_n u: 25.8-53.4 % with the paper's own
    reading of TABLE II (the spec's figure) and 15.8-48.0 % with the default reading; in the
    best direction the paper's M_n is up to 46 % too large with the default reading.
    """
    from haptic_codegen.modeling.pantograph.parameters import PARAMETER_SETS

    p = PARAMETER_SETS[name].as_vector()
    worst = np.array([worst_direction_underestimate(t, p) for t in workspace_grid(60, 40)])
    np.testing.assert_allclose([worst.min(), worst.max()], worst_range, atol=0.002)
