"""A Pinocchio model built from the same DH table and inertial parameters (test helper)."""

from __future__ import annotations

import numpy as np


def _dh_placement(pin: object, a: float, d: float, alpha: float) -> object:
    """SE3 of Tz(d) Tx(a) Rx(alpha)."""
    c, s = np.cos(alpha), np.sin(alpha)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return pin.SE3(rotation, np.array([a, 0.0, d]))  # type: ignore[attr-defined]


def build_pinocchio_arm(dh_a: np.ndarray, dh_d: np.ndarray, dh_alpha: np.ndarray,
                        inertial: np.ndarray) -> tuple[object, object]:
    """Pinocchio (model, data) of a standard-DH revolute arm; frame n is the frame 'flange'.

    Joint i turns about z of frame i-1, so its placement in joint i-1's frame is the DH
    transform Tz(d) Tx(a) Rx(alpha) of link i-1; link i's inertia is given in frame i, which
    is that transform of link i from joint i.
    """
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i in range(len(dh_a)):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        body = _dh_placement(pin, dh_a[i], dh_d[i], dh_alpha[i])
        k = inertial[10 * i: 10 * i + 10]
        tensor = np.array([[k[4], k[5], k[6]], [k[5], k[7], k[8]], [k[6], k[8], k[9]]])
        model.appendBodyToJoint(parent, pin.Inertia(k[0], k[1:4], tensor), body)
        placement = body
    model.addFrame(pin.Frame("flange", parent, 0, placement, pin.FrameType.OP_FRAME))
    return model, model.createData()
