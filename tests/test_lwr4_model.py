"""The KUKA LWR 4+ model (docs/models.md#arms; issue 4 items 2, 3, 5): RNEA/CRBA against the
Euler-Lagrange toolkit, an independent sympy derivation, finite differences, invariants,
Pinocchio, and the generated forms."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from helpers import assert_close, assert_forms_agree

import haptic_codegen.generated.lwr4 as generated_python
from haptic_codegen.generated.exceptions import (
    DomainError,
    InputShapeError,
    NonFiniteInputError,
    ParameterError,
)
from haptic_codegen.generated.native import lwr4
from haptic_codegen.modeling.lwr4.model import DEFAULT_INERTIAL_PARAMETERS, DH, POSITION_LIMITS
from haptic_codegen.modeling.mechanics.serial_arm import lagrangian_model, rnea_mass_matrix
from haptic_codegen.modeling.registry import system
from haptic_codegen.modeling.sympy_reference import serial_arm as reference

DH_TABLE = np.column_stack([DH.a, DH.d, DH.alpha])
RNG = np.random.default_rng(11)
LIMITS = np.array(POSITION_LIMITS)
CONFIGURATIONS = RNG.uniform(-LIMITS, LIMITS, (20, 7))
RATES = RNG.uniform(-1.5, 1.5, (20, 7))
# float64 evaluation of O(10^3)-operation graphs against a 40-digit reference
RTOL = 1e-12


def random_inertial_parameters(rng: np.random.Generator) -> np.ndarray:
    """Random physically valid links: masses 0.5-5 kg, centres within 0.2 m, SPD tensors
    satisfying the triangle inequality (principal moments of a real body, rotated)."""
    rows = []
    for _ in range(7):
        principal = rng.uniform(0.005, 0.05, 3)
        principal[2] = rng.uniform(abs(principal[0] - principal[1]), principal[0] + principal[1])
        rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        tensor = rotation @ np.diag(principal) @ rotation.T
        rows.append([rng.uniform(0.5, 5.0), *rng.uniform(-0.2, 0.2, 3), tensor[0, 0],
                     tensor[0, 1], tensor[0, 2], tensor[1, 1], tensor[1, 2], tensor[2, 2]])
    return np.array(rows).ravel()


INERTIAL_SETS = {"default": DEFAULT_INERTIAL_PARAMETERS,
                 "random": random_inertial_parameters(np.random.default_rng(12))}


@pytest.mark.parametrize("index", range(20))
def test_generated_arm_matches_sympy(index: int) -> None:
    q, qdot = CONFIGURATIONS[index], RATES[index]
    assert_close(lwr4.forward_kinematics(q), reference.forward_kinematics(q, DH_TABLE), RTOL, "T")
    assert_close(lwr4.jacobian(q), reference.jacobian(q, DH_TABLE), RTOL, "J")
    for name, inertial in INERTIAL_SETS.items():
        assert_close(lwr4.mass_matrix_parametric(q, inertial),
                     reference.mass_matrix(q, DH_TABLE, inertial), RTOL, f"M {name}")
        assert_close(lwr4.bias_forces_parametric(q, qdot, inertial),
                     reference.bias_forces(q, qdot, DH_TABLE, inertial), RTOL, f"bias {name}")
        assert_close(lwr4.gravity_torques_parametric(q, inertial),
                     reference.gravity_torques(q, DH_TABLE, inertial), RTOL, f"g {name}")
    assert_close(lwr4.mass_matrix(q), lwr4.mass_matrix_parametric(q, DEFAULT_INERTIAL_PARAMETERS),
                 1e-14, "folded defaults")


def test_rnea_and_crba_match_the_euler_lagrange_toolkit() -> None:
    """The exported RNEA/CRBA against the Euler-Lagrange toolkit (Hessian of T, Christoffel C)."""
    q, qdot = ca.SX.sym("q", 7), ca.SX.sym("qdot", 7)
    inertial = ca.SX.sym("inertial", 70)
    lagrange = lagrangian_model(DH, q, qdot, inertial)
    check = ca.Function("check", [q, qdot, inertial],
                        [lagrange.inertia, lagrange.bias, rnea_mass_matrix(DH, q, inertial)])
    for index in range(5):
        for inertial_values in INERTIAL_SETS.values():
            q0, qdot0 = CONFIGURATIONS[index], RATES[index]
            inertia, bias, columns = (np.asarray(v.full()).squeeze()
                                      for v in check(q0, qdot0, inertial_values))
            crba = lwr4.mass_matrix_parametric(q0, inertial_values)
            assert_close(crba, inertia, RTOL, "CRBA vs Lagrange")
            assert_close(crba, columns, RTOL, "CRBA vs RNEA columns")
            assert_close(lwr4.bias_forces_parametric(q0, qdot0, inertial_values), bias, RTOL,
                         "RNEA vs Lagrange C qdot + g")


def _rotation_vector_rate(rotation: np.ndarray, rate: np.ndarray) -> np.ndarray:
    skew = rate @ rotation.T  # omega^ = Rdot R^T
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def test_jacobian_and_its_rate_equal_finite_differences() -> None:
    step = 1e-6
    for q, qdot in zip(CONFIGURATIONS[:10], RATES[:10], strict=True):
        numeric = []
        for e in np.eye(7):
            plus = lwr4.forward_kinematics(q + step * e)
            minus = lwr4.forward_kinematics(q - step * e)
            linear = (plus[:3, 3] - minus[:3, 3]) / (2 * step)
            angular = _rotation_vector_rate(lwr4.forward_kinematics(q)[:3, :3],
                                            (plus[:3, :3] - minus[:3, :3]) / (2 * step))
            numeric.append(np.concatenate([linear, angular]))
        # central differences: error ~ step^2 + eps/step ~ 1e-10 relative
        assert_close(lwr4.jacobian(q), np.column_stack(numeric), 1e-8, "J")
        rate = (lwr4.jacobian(q + step * qdot) - lwr4.jacobian(q - step * qdot)) / (2 * step)
        assert_close(lwr4.jacobian_rate_times_qdot(q, qdot), rate @ qdot, 1e-7, "Jdot qdot")


def test_mass_matrix_is_spd_and_mdot_minus_two_c_is_skew() -> None:
    q_symbol, qdot_symbol = ca.SX.sym("q", 7), ca.SX.sym("qdot", 7)
    lagrange = lagrangian_model(DH, q_symbol, qdot_symbol, ca.SX(DEFAULT_INERTIAL_PARAMETERS))
    coriolis = ca.Function("C", [q_symbol, qdot_symbol], [lagrange.coriolis])
    step = 1e-6
    for q, qdot in zip(CONFIGURATIONS, RATES, strict=True):
        inertia = lwr4.mass_matrix(q)
        np.testing.assert_array_equal(inertia, inertia.T)
        assert np.linalg.eigvalsh(inertia).min() > 1e-4  # [kg m^2], light wrist links
        rate = (lwr4.mass_matrix(q + step * qdot) - lwr4.mass_matrix(q - step * qdot)) / (2 * step)
        skew = rate - 2 * np.asarray(coriolis(q, qdot).full())
        # finite-difference Mdot: error ~1e-9 of |Mdot|
        assert np.abs(skew + skew.T).max() < 1e-7 * np.abs(rate).max()
        # and C qdot is what the RNEA bias holds beyond gravity
        assert_close(np.asarray(coriolis(q, qdot).full()) @ qdot,
                     lwr4.bias_forces(q, qdot) - lwr4.gravity_torques(q), RTOL, "C qdot")


def test_energy_is_conserved_in_gravity_free_free_motion() -> None:
    """RK4 over 1 s with tau = 0 and no gravity: qddot = -M^-1 (bias - g)."""

    def acceleration(q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        velocity_terms = lwr4.bias_forces(q, qdot) - lwr4.gravity_torques(q)
        return -np.linalg.solve(lwr4.mass_matrix(q), velocity_terms)

    def energy(q: np.ndarray, qdot: np.ndarray) -> float:
        return float(0.5 * qdot @ lwr4.mass_matrix(q) @ qdot)

    q, qdot, dt = np.array([0.3, 0.5, -0.2, 1.2, 0.4, -0.6, 0.1]), np.full(7, 0.8), 1e-3
    start = energy(q, qdot)
    for _ in range(1000):
        k1q, k1v = qdot, acceleration(q, qdot)
        k2q, k2v = qdot + 0.5 * dt * k1v, acceleration(q + 0.5 * dt * k1q, qdot + 0.5 * dt * k1v)
        k3q, k3v = qdot + 0.5 * dt * k2v, acceleration(q + 0.5 * dt * k2q, qdot + 0.5 * dt * k2v)
        k4q, k4v = qdot + dt * k3v, acceleration(q + dt * k3q, qdot + dt * k3v)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qdot = qdot + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    assert abs(energy(q, qdot) / start - 1.0) < 1e-8


@pytest.mark.parametrize("quantity", [f.quantity for f in system("lwr4").functions])
def test_generated_python_and_native_equal_casadi(quantity: str) -> None:
    exported = system("lwr4").function(quantity)
    for index in range(10):
        values = {"q": CONFIGURATIONS[index], "qdot": RATES[index],
                  "inertial_parameters": INERTIAL_SETS["random"]}
        assert_forms_agree("lwr4", quantity, [values[port.name] for port in exported.inputs])


def test_cartesian_inertia_and_dynamically_consistent_inverse() -> None:
    for q in CONFIGURATIONS[:10]:
        jacobian, inertia = lwr4.jacobian(q), lwr4.mass_matrix(q)
        operational = jacobian @ np.linalg.solve(inertia, jacobian.T)
        # random poses reach cond(J M^-1 J^T) ~ 1e7 (mixed units m and rad, light wrist):
        # forward errors of an inverse are bounded by ~ eps cond
        bound = 100 * np.finfo(float).eps * np.linalg.cond(operational)
        assert_close(lwr4.cartesian_inertia(q), np.linalg.inv(operational), bound, "Lambda")
        inverse = lwr4.dynamically_consistent_inverse(q)
        assert_close(jacobian @ inverse, np.eye(6), bound, "J J# = I")
        # Cholesky solves keep the residual at rounding level even at cond ~ 1e7 (measured
        # <= 8.1e-13); CasADi's unpivoted SX QR gave 1.7e-5 here (modeling/mechanics/linalg.py)
        assert np.abs(jacobian @ inverse - np.eye(6)).max() < 1e-11
        assert_close(inverse, np.linalg.solve(inertia, jacobian.T) @ lwr4.cartesian_inertia(q),
                     bound, "J# = M^-1 J^T Lambda")


def test_limits_are_data() -> None:
    degrees = [170, 120, 170, 120, 170, 120, 170]
    np.testing.assert_allclose(np.rad2deg(lwr4.POSITION_LIMITS), degrees)
    np.testing.assert_array_equal(lwr4.TORQUE_LIMITS, generated_python.TORQUE_LIMITS)
    np.testing.assert_array_equal(lwr4.TORQUE_LIMITS, [176, 176, 100, 100, 100, 38, 38])
    assert len(lwr4.INERTIAL_PARAMETER_NAMES) == 70 and lwr4.INERTIAL_PARAMETER_NAMES[:2] == (
        "m1", "cx1")
    np.testing.assert_allclose(lwr4.DEFAULT_INERTIAL_PARAMETERS[::10],
                               [4, 4, 3, 2.7, 1.7, 1.8, 0.3])


def test_bad_input_raises_typed_errors() -> None:
    with pytest.raises(InputShapeError, match=r"'q' has shape \(6,\), expected \(7,\)"):
        lwr4.mass_matrix(np.zeros(6))
    with pytest.raises(NonFiniteInputError, match="'qdot'"):
        lwr4.bias_forces(np.zeros(7), np.array([0, 0, np.nan, 0, 0, 0, 0.0]))
    with pytest.raises(ParameterError, match="'inertial_parameters'"):
        lwr4.mass_matrix_parametric(np.zeros(7), np.zeros(60))
    with pytest.raises(DomainError, match="singular"):
        lwr4.cartesian_inertia(np.zeros(7))  # stretched arm: J loses rank
    inertial = INERTIAL_SETS["random"].copy()
    inertial[13] = np.inf
    with pytest.raises(NonFiniteInputError, match="'inertial_parameters'"):
        generated_python.mass_matrix_parametric(np.zeros(7), inertial)
