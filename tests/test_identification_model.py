"""The identification regressors (docs/identification.md): exact, minimal, cross-checked.

Pantograph: Y_b beta(p) equals the generated closed-chain inverse dynamics I_red thetaddot +
C_red thetadot at random states and random parameter vectors; the power balance dT/dt =
thetadot . tau by finite differences along a motion; the numerical QR of the stacked standard
regressor finds rank 5, the base set's size; the three generated forms agree with CasADi.
Serial devices: the RNEA regressor against Pinocchio's computeJointTorqueRegressor on the
UR5 and against the tree's own RNEA.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated import pantograph_identification as python_form
from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.modeling.identification.pantograph import (
    BASE_PARAMETER_NAMES,
    build_pantograph_regressor,
)
from haptic_codegen.modeling.identification.regressor import base_parameters

RNG_SEED = 27


def _states(rng: np.random.Generator, p: np.ndarray, count: int
            ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    states = []
    for _ in range(count):
        position = np.array([rng.uniform(-0.07, 0.05), rng.uniform(0.05, 0.095)])
        theta = pantograph.inverse_kinematics(position, p)
        states.append((theta, rng.normal(scale=3.0, size=2), rng.normal(scale=50.0, size=2)))
    return states


def _random_parameters(rng: np.random.Generator) -> np.ndarray:
    p = pantograph.DEFAULT_PARAMETERS * rng.uniform(0.8, 1.2, 18)
    p[9:13] = np.minimum(p[9:13], 0.95 * p[0:4])  # centres on their links
    return p


@pytest.fixture(scope="module")
def model() -> ca.Function:
    r = build_pantograph_regressor()
    return ca.Function("identification", [r.theta, r.thetadot, r.thetaddot, r.parameters],
                       [r.standard_regressor, r.base_regressor, r.base_of_p, r.standard_of_p,
                        r.torque])


def test_base_regressor_is_the_closed_chain_inverse_dynamics() -> None:
    rng = np.random.default_rng(RNG_SEED)
    worst = 0.0
    for p in [pantograph.DEFAULT_PARAMETERS, *(_random_parameters(rng) for _ in range(4))]:
        beta = pantograph_identification.base_parameters(p)
        for theta, rate, acceleration in _states(rng, p, 25):
            torque = pantograph_identification.regressor(theta, rate, acceleration, p) @ beta
            reference = (pantograph.joint_inertia(theta, p) @ acceleration
                         + pantograph.joint_coriolis(theta, rate, p) @ rate)
            worst = max(worst, float(np.max(np.abs(torque - reference))
                                     / np.max(np.abs(reference))))
    assert worst < 1e-12  # two float64 evaluations of one dynamics: rounding only


def test_standard_and_base_regressors_agree_and_are_linear(model: ca.Function) -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    p = _random_parameters(rng)
    for theta, rate, acceleration in _states(rng, p, 10):
        full, base, beta, pi, torque = (np.array(v) for v in model(theta, rate, acceleration, p))
        assert np.allclose(full @ pi, torque, rtol=1e-12, atol=1e-16)
        assert np.allclose(base @ beta, full @ pi, rtol=1e-12, atol=1e-16)
        # Y pi = Y_b C pi for ANY pi (not only pi(p)): the grouping of the docstring
        other = rng.normal(size=pi.shape)
        assert np.allclose(full @ other, base @ (_grouping(p) @ other), rtol=1e-10,
                           atol=1e-12 * np.max(np.abs(full)))


def _grouping(p: np.ndarray) -> np.ndarray:
    """C with beta = C pi, written from docs/identification.md#base-parameters."""
    l1, l2, l3, l4 = p[0:4]
    names = ("J1", "mc1", "m1", "J2", "mc2", "m2", "J3", "mc3", "m3", "J4", "mc4", "m4",
             "I_motor")
    rows = [{"J1": 1, "I_motor": 1, "m2": l1**2, "mc3": l1**2 / l3},
            {"J4": 1, "I_motor": 1, "m3": l4**2, "mc3": -(l4**2) / l3},
            {"J2": 1, "mc3": l2**2 / l3}, {"mc2": 1, "mc3": l2 / l3}, {"J3": 1, "mc3": -l3}]
    return np.array([[row.get(name, 0.0) for name in names] for row in rows])


def test_power_balance_by_finite_differences() -> None:
    """dT/dt = thetadot . tau along a motion (T: the generated kinetic energy)."""
    p = pantograph.DEFAULT_PARAMETERS
    beta = pantograph_identification.base_parameters(p)
    theta0 = pantograph.inverse_kinematics(np.array([-0.0125, 0.075]), p)
    frequency = np.array([1.3, 2.1])

    def motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2 * np.pi * frequency
        return (theta0 + 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t),
                -0.2 * w**2 * np.sin(w * t))

    step = 1e-5
    for t in np.linspace(0.0, 1.0, 7):
        energies = [pantograph.kinetic_energy(*motion(t + s)[:2], p) for s in (-step, step)]
        rate_of_energy = (energies[1] - energies[0]) / (2 * step)
        theta, rate, acceleration = motion(t)
        power = rate @ (pantograph_identification.regressor(theta, rate, acceleration, p) @ beta)
        assert rate_of_energy == pytest.approx(power, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("geometry", ["nominal", "random"])
def test_numerical_qr_finds_the_five_base_parameters(model: ca.Function, geometry: str) -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    p = pantograph.DEFAULT_PARAMETERS if geometry == "nominal" else _random_parameters(rng)
    states = _states(rng, p, 60)
    stacked = np.vstack([np.array(model(*state, p)[0]) for state in states])
    found = base_parameters(stacked)
    assert found.count == len(BASE_PARAMETER_NAMES) == 5
    gap = found.singular_values[4] / found.singular_values[0]
    assert gap > 1e-4 and found.singular_values[5] / found.singular_values[0] < 1e-12
    base = np.vstack([pantograph_identification.regressor(*state, p) for state in states])
    assert np.linalg.matrix_rank(base) == 5
    # the grouping K reproduces every dependent column from the independent ones
    independent = stacked[:, list(found.independent)]
    assert np.allclose(independent @ found.grouping, stacked[:, list(found.dependent)],
                       atol=1e-10 * np.max(np.abs(stacked)))
    # and beta = C pi spans the same torques as the closed-form base parameters
    pi = np.array(model(*states[0], p)[3]).ravel()
    assert np.allclose(independent @ (found.combination() @ pi), stacked @ pi,
                       rtol=1e-10, atol=1e-14)


def test_three_forms_agree(model: ca.Function) -> None:
    rng = np.random.default_rng(RNG_SEED + 3)
    p = _random_parameters(rng)
    for theta, rate, acceleration in _states(rng, p, 5):
        reference = np.array(model(theta, rate, acceleration, p)[1])
        for form in (pantograph_identification, python_form):
            assert np.allclose(form.regressor(theta, rate, acceleration, p), reference,
                               rtol=1e-13, atol=1e-16)
            assert np.allclose(form.base_parameters(p),
                               np.array(model(theta, rate, acceleration, p)[2]).ravel(),
                               rtol=1e-13)


@pytest.mark.pinocchio
def test_serial_regressor_matches_pinocchio() -> None:
    pin = pytest.importorskip("pinocchio")
    pytest.importorskip("cmeel")
    from haptic_codegen.modeling.devices.urdf import example_robot_urdf, read_urdf
    from haptic_codegen.modeling.identification.serial import (
        build_serial_regressor,
        standard_parameters,
    )
    from haptic_codegen.modeling.mechanics.rigid_body import rnea

    urdf = read_urdf(example_robot_urdf("ur5"), "tool0", mimic="independent")
    symbols = build_serial_regressor(urdf.tree)
    function = ca.Function("serial", [symbols.q, symbols.qdot, symbols.qddot, symbols.standard],
                           [symbols.regressor, symbols.torque,
                            rnea(urdf.tree, symbols.q, symbols.qdot, symbols.qddot)])
    model = pin.buildModelFromUrdf(str(urdf.path))
    data = model.createData()
    pi = standard_parameters(urdf.tree)
    reference_pi = np.concatenate([model.inertias[j].toDynamicParameters()
                                   for j in range(1, model.njoints)])
    assert np.allclose(pi, reference_pi, rtol=1e-12, atol=1e-15)
    rng = np.random.default_rng(RNG_SEED + 4)
    for _ in range(20):
        q, qdot, qddot = (rng.uniform(-np.pi, np.pi, model.nv), rng.normal(size=model.nv),
                          rng.normal(size=model.nv))
        ours, torque, direct = (np.array(v) for v in function(q, qdot, qddot, pi))
        configuration = urdf.pinocchio_configuration(q)
        theirs = pin.computeJointTorqueRegressor(model, data, configuration, qdot, qddot)
        scale = np.max(np.abs(theirs))
        assert np.max(np.abs(ours - theirs)) < 1e-10 * scale
        assert np.allclose(torque, direct, rtol=1e-10, atol=1e-12 * np.max(np.abs(direct)))
