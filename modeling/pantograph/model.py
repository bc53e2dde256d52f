"""Symbolic model of the 5-bar Pantograph (docs/models.md#pantograph; paper P section III).

Kinematics from the circle intersection (paper P eq. 5, generalised to l2 != l3),
the exact closed-chain Euler-Lagrange dynamics reduced onto the motor angles, and the
task-space inertia M_n and Coriolis matrix C_n, all as CasADi SX graphs of the motor angles
theta = [theta1, theta5] [rad], their rates, and the (18,) parameter vector p of
:mod:`haptic_codegen.modeling.pantograph.parameters`.

Frame: origin at motor 1 (joint 1), motor 2 at (-l5, 0), x right, y up; every position and
force here is in this base frame. Assembly mode: elbows out, E above the base.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.modeling.mechanics.lagrange import (
    JointSpaceModel,
    joint_space_model,
    project_to_task_space,
    reduce_closed_chain,
    time_derivative,
)
from haptic_codegen.modeling.pantograph.parameters import PARAMETER_NAMES

__all__ = ["PantographSymbols", "build_pantograph"]


def _unit_and_normal(vector: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Unit vector u of a 2-vector, its clockwise normal (u_y, -u_x), and the length."""
    length = ca.sqrt(ca.sumsqr(vector))
    unit = vector / length
    return unit, ca.vertcat(unit[1], -unit[0]), length


def _circle_intersection(
    centre_a: ca.SX, radius_a: ca.SX, centre_b: ca.SX, radius_b: ca.SX, clockwise: bool
) -> ca.SX:
    """The intersection of two circles on the chosen side of the line from a to b.

    Args:
        centre_a: Centre of the first circle, SX (2,) [m].
        radius_a: Its radius, SX scalar [m].
        centre_b: Centre of the second circle, SX (2,) [m].
        radius_b: Its radius, SX scalar [m].
        clockwise: Take the point on the clockwise normal of a->b (True) or the other one.

    Returns:
        The point, SX (2,) [m]; NaN where the circles do not intersect.
    """
    unit, normal, distance = _unit_and_normal(centre_b - centre_a)
    along = (radius_a**2 - radius_b**2 + distance**2) / (2.0 * distance)
    across = ca.sqrt(radius_a**2 - along**2)
    side = 1.0 if clockwise else -1.0
    return centre_a + along * unit + side * across * normal


@dataclass(frozen=True)
class PantographSymbols:
    """The Pantograph's symbolic inputs and derived quantities.

    Attributes:
        theta: Motor angles [theta1, theta5], SX (2, 1) [rad].
        thetadot: Motor rates, SX (2, 1) [rad/s].
        parameters: Parameter vector p, SX (18, 1), order of PARAMETER_NAMES.
        position: End effector E = FK(theta) in the base frame, SX (2, 1) [m].
        passive_angles: [theta2, theta3] = [arg(E - P2), arg(E - P4)], SX (2, 1) [rad].
        jacobian: J = dE/dtheta, SX (2, 2) [m/rad].
        velocity_map: S = dq/dtheta with q = [theta1, theta2, theta3, theta5], SX (4, 2).
        joint: Reduced model on theta: I_red [kg m^2] and Christoffel C_red [kg m^2/s].
        task_inertia: M_n = J^-T I_red J^-1, SX (2, 2) [kg].
        task_coriolis: C_n, SX (2, 2) [kg/s], C_n xdot in N.
        task_inertia_paper: J^-T diag(I11, I44) J^-1 (paper P eqs. 13, 16, 17 as printed) [kg].
        kinetic_energy: T(theta, thetadot), SX scalar [J].
        transmission_angles: Folded angles in [0, pi/2] between links 1-2 (at P2),
            4-3 (at P4), 2-3 (at E), SX (3, 1) [rad]; 0 at a singularity.
    """

    theta: ca.SX
    thetadot: ca.SX
    parameters: ca.SX
    position: ca.SX
    passive_angles: ca.SX
    jacobian: ca.SX
    velocity_map: ca.SX
    joint: JointSpaceModel
    task_inertia: ca.SX
    task_coriolis: ca.SX
    task_inertia_paper: ca.SX
    kinetic_energy: ca.SX
    transmission_angles: ca.SX

    @property
    def task_inertia_rate(self) -> ca.SX:
        """dM_n/dt along thetadot, SX (2, 2) [kg/s] (the corrected observer's term)."""
        return time_derivative(self.task_inertia, self.theta, self.thetadot)


def _named(p: ca.SX) -> dict[str, ca.SX]:
    return {name: p[index] for index, name in enumerate(PARAMETER_NAMES)}


def _angle(vector: ca.SX) -> ca.SX:
    return ca.atan2(vector[1], vector[0])


def _folded_angle(difference: ca.SX) -> ca.SX:
    """Angle between two link directions folded into [0, pi/2]: asin|sin(difference)|."""
    return ca.asin(ca.fabs(ca.sin(difference)))


def _open_tree_kinetic_energy(q: ca.SX, qdot: ca.SX, k: dict[str, ca.SX]) -> ca.SX:
    """Kinetic energy of the four moving links in q = [theta1, theta2, theta3, theta5].

    T = 1/2 (Ip1 + I_motor) w1^2 + 1/2 (Ip4 + I_motor) w5^2
        + sum over links 2, 3 of (1/2 Ic w^2 + 1/2 m |v_G|^2),  Ip = Ic + m c^2
        (docs/models.md#dynamics).
    """
    theta1, theta2, theta3, theta5 = q[0], q[1], q[2], q[3]
    joint2 = k["l1"] * ca.vertcat(ca.cos(theta1), ca.sin(theta1))
    joint4 = ca.vertcat(-k["l5"], 0.0) + k["l4"] * ca.vertcat(ca.cos(theta5), ca.sin(theta5))
    centre2 = joint2 + k["c2"] * ca.vertcat(ca.cos(theta2), ca.sin(theta2))
    centre3 = joint4 + k["c3"] * ca.vertcat(ca.cos(theta3), ca.sin(theta3))
    velocity2 = ca.jtimes(centre2, q, qdot)
    velocity3 = ca.jtimes(centre3, q, qdot)
    rotor1 = k["Ic1"] + k["m1"] * k["c1"] ** 2 + k["I_motor"]
    rotor4 = k["Ic4"] + k["m4"] * k["c4"] ** 2 + k["I_motor"]
    return 0.5 * (
        rotor1 * qdot[0] ** 2
        + rotor4 * qdot[3] ** 2
        + k["Ic2"] * qdot[1] ** 2
        + k["m2"] * ca.sumsqr(velocity2)
        + k["Ic3"] * qdot[2] ** 2
        + k["m3"] * ca.sumsqr(velocity3)
    )


def build_pantograph() -> PantographSymbols:
    """Derive the whole Pantograph model symbolically (docs/models.md#pantograph).

    Returns:
        The symbols and every derived expression; see :class:`PantographSymbols`.
    """
    theta = ca.SX.sym("theta", 2)
    thetadot = ca.SX.sym("thetadot", 2)
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    k = _named(p)

    joint2 = k["l1"] * ca.vertcat(ca.cos(theta[0]), ca.sin(theta[0]))
    joint4 = ca.vertcat(-k["l5"], 0.0) + k["l4"] * ca.vertcat(ca.cos(theta[1]), ca.sin(theta[1]))
    # E is on the clockwise side of P2 -> P4: above the base in the elbows-out mode (paper P eq. 5).
    position = _circle_intersection(joint2, k["l2"], joint4, k["l3"], clockwise=True)
    passive = ca.vertcat(_angle(position - joint2), _angle(position - joint4))
    jacobian = ca.jacobian(position, theta)

    q = ca.SX.sym("q", 4)
    qdot = ca.SX.sym("qdot", 4)
    open_tree = joint_space_model(_open_tree_kinetic_energy(q, qdot, k), 0.0, q, qdot)
    coordinates = ca.vertcat(theta[0], passive[0], passive[1], theta[1])
    joint = reduce_closed_chain(open_tree, coordinates, theta, thetadot)
    task = project_to_task_space(joint, jacobian)

    rotor1 = k["Ic1"] + k["m1"] * k["c1"] ** 2 + k["I_motor"] + k["m2"] * k["l1"] ** 2
    rotor4 = k["Ic4"] + k["m4"] * k["c4"] ** 2 + k["I_motor"] + k["m3"] * k["l4"] ** 2
    jacobian_inverse = ca.inv(jacobian)
    paper = ca.mtimes([jacobian_inverse.T, ca.diag(ca.vertcat(rotor1, rotor4)), jacobian_inverse])

    transmission = ca.vertcat(
        _folded_angle(passive[0] - theta[0]),
        _folded_angle(passive[1] - theta[1]),
        _folded_angle(passive[0] - passive[1]),
    )
    energy = 0.5 * ca.bilin(joint.inertia, thetadot, thetadot)
    return PantographSymbols(
        theta=theta,
        thetadot=thetadot,
        parameters=p,
        position=position,
        passive_angles=passive,
        jacobian=jacobian,
        velocity_map=ca.jacobian(coordinates, theta),
        joint=joint,
        task_inertia=task.inertia,
        task_coriolis=task.coriolis,
        task_inertia_paper=0.5 * (paper + paper.T),
        kinetic_energy=energy,
        transmission_angles=transmission,
    )


def inverse_kinematics_expression(position: ca.SX, p: ca.SX) -> ca.SX:
    """Motor angles that put E at ``position`` in the elbows-out mode (docs/conventions.md).

    P2 is the intersection of the circle of radius l1 about joint 1 with the circle of radius
    l2 about E on the clockwise side of joint1 -> E; P4 likewise about joint 5 on the
    counter-clockwise side of joint5 -> E.

    Args:
        position: E in the base frame, SX (2, 1) [m].
        p: Parameter vector, SX (18, 1).

    Returns:
        theta = [theta1, theta5], SX (2, 1) [rad]; NaN outside the reachable set.
    """
    k = _named(p)
    origin1 = ca.SX.zeros(2, 1)
    origin5 = ca.vertcat(-k["l5"], 0.0)
    joint2 = _circle_intersection(origin1, k["l1"], position, k["l2"], clockwise=True)
    joint4 = _circle_intersection(origin5, k["l4"], position, k["l3"], clockwise=False)
    return ca.vertcat(_angle(joint2 - origin1), _angle(joint4 - origin5))
