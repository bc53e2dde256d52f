"""Bad input raises a typed error naming the argument; never a silent NaN (issue 2 item 6)."""

from __future__ import annotations

from types import ModuleType

import numpy as np
import pytest

import haptic_codegen.generated.pantograph as generated_python
from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
    ParameterError,
)
from haptic_codegen.generated.native import pantograph as native
from haptic_codegen.modeling.pantograph.parameters import PARAMETER_SETS, PantographParameters

HOME = np.deg2rad([37.59, 142.41])
P = native.DEFAULT_PARAMETERS


@pytest.fixture(params=[generated_python, native], ids=["python", "native"])
def module(request: pytest.FixtureRequest) -> ModuleType:
    return request.param  # type: ignore[no-any-return]


def test_wrong_shape_names_the_argument(module: ModuleType) -> None:
    with pytest.raises(InputShapeError, match=r"'theta' has shape \(3,\), expected \(2,\)"):
        module.task_inertia(np.zeros(3), P)
    with pytest.raises(InputShapeError, match=r"'thetadot' has shape \(2, 1\)"):
        module.task_coriolis(HOME, np.zeros((2, 1)), P)
    with pytest.raises(InputShapeError, match="'theta'"):
        module.task_inertia("not a number", P)


def test_wrong_parameter_length_is_a_parameter_error(module: ModuleType) -> None:
    with pytest.raises(ParameterError, match=r"'p' has shape \(17,\), expected \(18,\)"):
        module.task_inertia(HOME, P[:17])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_names_the_argument(module: ModuleType, bad: float) -> None:
    with pytest.raises(NonFiniteInputError, match=r"'thetadot'.*NaN or inf"):
        module.task_coriolis(HOME, np.array([0.0, bad]), P)
    p = P.copy()
    p[5] = bad
    with pytest.raises(NonFiniteInputError, match="'p'"):
        module.joint_inertia(HOME, p)


def test_unassemblable_configuration_is_a_domain_error(module: ModuleType) -> None:
    """theta1 = 0, theta5 = pi puts P2 and P4 151 mm apart: the 75 mm links cannot meet."""
    with pytest.raises(DomainError, match="cannot be assembled"):
        module.forward_kinematics(np.array([0.0, np.pi]), P)
    with pytest.raises(DomainError, match="workspace rectangle"):
        module.task_inertia(np.array([0.0, np.pi]), P)


def test_unreachable_position_is_a_domain_error(module: ModuleType) -> None:
    with pytest.raises(DomainError, match="out of reach"):
        module.inverse_kinematics(np.array([0.0, 0.5]), P)


def test_array_likes_are_accepted(module: ModuleType) -> None:
    np.testing.assert_array_equal(module.task_inertia(list(HOME), tuple(P)),
                                  module.task_inertia(HOME, P))


def test_integer_arrays_are_converted(module: ModuleType) -> None:
    theta = np.array([1, 2])
    expected = module.jacobian(theta.astype(float), P)
    np.testing.assert_array_equal(module.jacobian(theta, P), expected)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [("m2", -0.01, "'m2' = -0.01: expected a finite value > 0 kg"), ("l5", 0.0, "'l5' = 0.0"),
     ("c3", 0.2, "'c3' = 0.2: expected .*at most l3 .*centre of mass of link 3"),
     ("Ic1", -1e-6, r"'Ic1'.*centre of mass \(joint value - m c\^2\)"),
     ("I_motor", float("nan"), "'I_motor'.*finite")],
)
def test_parameter_dataclass_rejects_bad_fields(field: str, value: float, message: str) -> None:
    values = dict(PARAMETER_SETS["default"].__dict__)
    values[field] = value
    with pytest.raises(ConfigurationError, match=message):
        PantographParameters(**values)


def test_parameter_vector_round_trip_and_length_check() -> None:
    parameters = PantographParameters.from_vector(P)
    assert parameters == PARAMETER_SETS["default"]
    with pytest.raises(ParameterError, match=r"'vector' has shape \(3,\)"):
        PantographParameters.from_vector(np.zeros(3))


def test_as_printed_set_differs_only_in_distal_inertias() -> None:
    default, printed = PARAMETER_SETS["default"], PARAMETER_SETS["as_printed"]
    assert printed.Ic1 == default.Ic1 and printed.Ic4 == default.Ic4
    np.testing.assert_allclose(printed.Ic2 - default.Ic2, default.m2 * default.c2**2, rtol=1e-12)
    # TABLE II: 27660.59 g mm^2 read about the centre of mass
    assert printed.Ic2 == pytest.approx(27660.59e-9, rel=1e-12)
