"""Cross-check of the LWR 4+ model against Pinocchio (PyPI package ``pin``), built from the
same DH table and inertial parameters (issue 4 item 5; CI installs ``pin``)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close
from pinocchio_model import build_pinocchio_arm
from test_lwr4_model import CONFIGURATIONS, INERTIAL_SETS, RATES

from haptic_codegen.generated.native import lwr4

pin = pytest.importorskip("pinocchio")
pytestmark = pytest.mark.pinocchio
# Two float64 implementations of the same algorithms (CRBA, RNEA): rounding-level agreement.
RTOL = 1e-12


@pytest.mark.parametrize("name", sorted(INERTIAL_SETS))
def test_dynamics_match_pinocchio(name: str) -> None:
    inertial = INERTIAL_SETS[name]
    model, data = build_pinocchio_arm(np.array(lwr4.DH_A), np.array(lwr4.DH_D),
                                      np.array(lwr4.DH_ALPHA), inertial)
    for q, qdot in zip(CONFIGURATIONS, RATES, strict=True):
        upper = pin.crba(model, data, q)  # Pinocchio fills the upper triangle only
        inertia = np.triu(upper) + np.triu(upper, 1).T
        assert_close(lwr4.mass_matrix_parametric(q, inertial), inertia, RTOL, "M")
        assert_close(lwr4.bias_forces_parametric(q, qdot, inertial),
                     pin.nonLinearEffects(model, data, q, qdot), RTOL, "nle")
        assert_close(lwr4.gravity_torques_parametric(q, inertial),
                     pin.computeGeneralizedGravity(model, data, q), RTOL, "g")


def test_kinematics_match_pinocchio() -> None:
    model, data = build_pinocchio_arm(np.array(lwr4.DH_A), np.array(lwr4.DH_D),
                                      np.array(lwr4.DH_ALPHA), INERTIAL_SETS["default"])
    flange = model.getFrameId("flange")
    for q in CONFIGURATIONS:
        pin.framesForwardKinematics(model, data, q)
        assert_close(lwr4.forward_kinematics(q), data.oMf[flange].homogeneous, RTOL, "T")
        jacobian = pin.computeFrameJacobian(model, data, q, flange, pin.LOCAL_WORLD_ALIGNED)
        assert_close(lwr4.jacobian(q), jacobian, RTOL, "J")
