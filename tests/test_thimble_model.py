"""The fingertip thimble's cable kinematics: geometry, Jacobian, Newton inverse,
the three forms, and bad input.

See docs/models.md#operator.
"""

from __future__ import annotations

import math
from types import ModuleType

import casadi as ca
import numpy as np
import pytest
from helpers import assert_close

import haptic_codegen.generated.thimble as generated_python
from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
    ParameterError,
)
from haptic_codegen.generated.native import thimble as native
from haptic_codegen.modeling.registry import system
from haptic_codegen.modeling.team.thimble.kinematics import (
    ATTACHMENT_ANGLES,
    DISPLACEMENT_RANGE,
    TILT_MAX,
    ThimbleGeometry,
    newton_inverse,
    tilt_angle,
)

THIMBLE = system("thimble")
P = native.DEFAULT_PARAMETERS
SAMPLES = 40
# Newton converges quadratically; from rest it reaches rounding level in <= 5 of the 8 steps
# (measured max pose error 5e-16 over 2000 random poses), so 1e-12 is a 1000x margin.
ATOL_ROUND_TRIP = 1e-12
# Central differences, h = 1e-7: truncation ~h^2 |l'''| and rounding ~eps |l| / h ~ 1e-9 rel.
RTOL_FINITE_DIFFERENCES = 1e-7
RTOL_FORMS = 1e-12


def reference_lengths(pose: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """Independent numpy form of l_i = |b_i - (R q_i + [0, 0, h0 - d])|, (3,) [m]."""
    roll, pitch, displacement = pose
    r_base, r_platform, h0 = geometry
    about_x = np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)],
                        [0, np.sin(roll), np.cos(roll)]])
    about_y = np.array([[np.cos(pitch), 0, np.sin(pitch)], [0, 1, 0],
                        [-np.sin(pitch), 0, np.cos(pitch)]])
    lengths = []
    for angle in ATTACHMENT_ANGLES:
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        platform = r_platform * (about_y @ about_x @ direction) + [0.0, 0.0, h0 - displacement]
        lengths.append(np.linalg.norm(r_base * direction - platform))
    return np.array(lengths)


def workspace_poses(count: int, seed: int) -> np.ndarray:
    """Uniform roll, pitch with tilt <= TILT_MAX, and displacement in the range, (count, 3)."""
    rng = np.random.default_rng(seed)
    poses: list[np.ndarray] = []
    while len(poses) < count:
        roll, pitch = rng.uniform(-TILT_MAX, TILT_MAX, 2)
        if tilt_angle(roll, pitch) <= TILT_MAX:
            poses.append(np.array([roll, pitch, rng.uniform(*DISPLACEMENT_RANGE)]))
    return np.array(poses)


def boundary_poses() -> np.ndarray:
    """Tilt exactly TILT_MAX in 12 directions at both ends of the displacement range."""
    poses = []
    for azimuth in np.linspace(0.0, 2 * np.pi, 12, endpoint=False):
        # normal (cos r sin p, -sin r, cos r cos p) at polar angle TILT_MAX, azimuth
        normal = np.array([np.sin(TILT_MAX) * np.cos(azimuth), np.sin(TILT_MAX) * np.sin(azimuth),
                           np.cos(TILT_MAX)])
        roll = -math.asin(normal[1])
        pitch = math.atan2(normal[0], normal[2])
        poses += [np.array([roll, pitch, d]) for d in DISPLACEMENT_RANGE]
    return np.array(poses)


def test_geometry_defaults_and_constants() -> None:
    assert native.PARAMETER_NAMES == generated_python.PARAMETER_NAMES == ("r_base", "r_platform",
                                                                         "h0")
    np.testing.assert_array_equal(P, [0.012, 0.010, 0.020])  # assumed: 12 mm, 10 mm, 20 mm
    np.testing.assert_array_equal(P, ThimbleGeometry().as_vector())
    assert native.TILT_MAX[0] == pytest.approx(math.radians(30.0), rel=1e-15)
    np.testing.assert_array_equal(native.DISPLACEMENT_RANGE, DISPLACEMENT_RANGE)
    for pose in boundary_poses():
        assert tilt_angle(pose[0], pose[1]) == pytest.approx(TILT_MAX, rel=1e-12)


def test_cable_lengths_follow_the_spec_formula() -> None:
    geometry = np.array([0.015, 0.008, 0.025])  # a non-default geometry is read from p
    for pose in np.vstack([workspace_poses(SAMPLES, seed=1), boundary_poses()]):
        for p in (P, geometry):
            assert_close(native.cable_lengths(pose, p), reference_lengths(pose, p), 1e-14,
                         "lengths")
    # at rest every cable spans sqrt((r_base - r_platform)^2 + h0^2) = sqrt(4 + 400) mm
    np.testing.assert_allclose(native.cable_lengths(np.zeros(3), P), math.sqrt(404e-6),
                               rtol=1e-15)


def test_cable_jacobian_matches_finite_differences() -> None:
    step = 1e-7
    for pose in np.vstack([workspace_poses(SAMPLES, seed=2), boundary_poses()]):
        expected = np.column_stack([
            (native.cable_lengths(pose + step * e, P) - native.cable_lengths(pose - step * e, P))
            / (2 * step) for e in np.eye(3)
        ])
        assert_close(native.cable_jacobian(pose, P), expected, RTOL_FINITE_DIFFERENCES, "dl/dx")
        assert abs(np.linalg.det(native.cable_jacobian(pose, P))) > 1e-6  # invertible


@pytest.mark.parametrize("module", [generated_python, native], ids=["python", "native"])
def test_newton_inverse_round_trips_from_rest(module: ModuleType) -> None:
    for pose in np.vstack([workspace_poses(SAMPLES, seed=3), boundary_poses()]):
        lengths = module.cable_lengths(pose, P)
        recovered, residual = module.inverse_kinematics(lengths, np.zeros(3), P)
        np.testing.assert_allclose(recovered, pose, rtol=0, atol=ATOL_ROUND_TRIP)
        np.testing.assert_allclose(residual, 0.0, rtol=0, atol=ATOL_ROUND_TRIP)
        np.testing.assert_allclose(module.cable_lengths(recovered, P), lengths, rtol=0,
                                   atol=ATOL_ROUND_TRIP)


def test_newton_inverse_round_trips_from_the_previous_pose() -> None:
    """The control-loop use: start from the last pose, 1 kHz steps of up to ~1 deg, 0.1 mm."""
    rng = np.random.default_rng(4)
    for pose in workspace_poses(SAMPLES, seed=5):
        previous = pose + rng.uniform(-1.0, 1.0, 3) * [0.02, 0.02, 1e-4]
        recovered, residual = native.inverse_kinematics(native.cable_lengths(pose, P),
                                                        previous, P)
        np.testing.assert_allclose(recovered, pose, rtol=0, atol=ATOL_ROUND_TRIP)
        assert np.abs(residual).max() <= ATOL_ROUND_TRIP


def test_unreachable_lengths_show_in_the_residual() -> None:
    """Lengths no pose produces leave a finite pose and a residual of the size of the miss."""
    _, residual = native.inverse_kinematics(np.zeros(3), np.zeros(3), P)
    assert np.abs(residual).min() > 0.01  # [m]: the platform cannot reach the base exits


@pytest.mark.parametrize("quantity", [f.quantity for f in THIMBLE.functions])
def test_generated_python_and_native_equal_casadi(quantity: str) -> None:
    exported = THIMBLE.function(quantity)
    function = exported.casadi_function()
    rng = np.random.default_rng(6)
    for pose in workspace_poses(10, seed=7):
        values = {"pose": pose, "p": P, "lengths": native.cable_lengths(pose, P),
                  "initial_pose": rng.uniform(-0.1, 0.1, 3) * [1.0, 1.0, 0.01]}
        arguments = [values[port.name] for port in exported.inputs]
        expected = function(*arguments)
        expected = expected if isinstance(expected, tuple | list) else [expected]
        python = getattr(generated_python, quantity)(*arguments)
        compiled = getattr(native, quantity)(*arguments)
        if len(exported.outputs) == 1:
            python, compiled = (python,), (compiled,)
        for port, reference, a, b in zip(exported.outputs, expected, python, compiled,
                                         strict=True):
            reference = np.asarray(reference.full()).reshape(port.shape, order="F")
            assert_close(a, reference, RTOL_FORMS, f"python {quantity}")
            assert_close(b, reference, RTOL_FORMS, f"native {quantity}")


# --- bad input -----------------------------------------------------------------------------

@pytest.fixture(params=[generated_python, native], ids=["python", "native"])
def module(request: pytest.FixtureRequest) -> ModuleType:
    return request.param  # type: ignore[no-any-return]


def test_wrong_shapes_name_the_argument(module: ModuleType) -> None:
    with pytest.raises(InputShapeError, match=r"'pose' has shape \(2,\), expected \(3,\)"):
        module.cable_lengths(np.zeros(2), P)
    with pytest.raises(ParameterError, match=r"'p' has shape \(4,\), expected \(3,\)"):
        module.cable_jacobian(np.zeros(3), np.zeros(4))
    with pytest.raises(InputShapeError, match="'initial_pose'"):
        module.inverse_kinematics(np.full(3, 0.02), np.zeros((3, 1)), P)


def test_non_finite_input_names_the_argument(module: ModuleType) -> None:
    with pytest.raises(NonFiniteInputError, match=r"'lengths'.*NaN or inf"):
        module.inverse_kinematics(np.array([0.02, np.nan, 0.02]), np.zeros(3), P)


def test_a_collapsed_cable_is_a_domain_error(module: ModuleType) -> None:
    """r_base = r_platform and displacement = h0 put every attachment on its exit: l = 0."""
    with pytest.raises(DomainError, match="zero length"):
        module.cable_jacobian(np.array([0.0, 0.0, 0.02]), np.array([0.01, 0.01, 0.02]))


@pytest.mark.parametrize(("field", "value"), [("r_base", 0.0), ("r_platform", -0.01),
                                              ("h0", float("nan"))])
def test_geometry_rejects_bad_fields(field: str, value: float) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'.*finite length > 0"):
        ThimbleGeometry(**{field: value})


def test_geometry_vector_round_trip_and_length_check() -> None:
    assert ThimbleGeometry.from_vector(P) == ThimbleGeometry()
    with pytest.raises(ParameterError, match=r"'vector' has shape \(2,\)"):
        ThimbleGeometry.from_vector(np.zeros(2))


@pytest.mark.parametrize("steps", [0, -1, 2.0])
def test_newton_needs_at_least_one_step(steps: object) -> None:
    x = ca.SX.sym("x", 3)
    with pytest.raises(ConfigurationError, match="'steps'"):
        newton_inverse(x, x, x, steps)  # type: ignore[arg-type]
