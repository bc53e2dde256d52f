"""The Pantograph's inverse-dynamics regressor and base parameters (docs/identification.md).

The closed-chain dynamics of docs/models.md#dynamics (paper P section III, eqs. 11-13 corrected),
tau = I_red(theta) thetaddot + C_red(theta, thetadot) thetadot, is linear in the standard
inertial parameters of the four moving links, per link i: J_i = Ic_i + m_i c_i^2 (inertia about
the proximal joint), m_i c_i, m_i, and the rotor inertia I_motor (13 in all,
:data:`STANDARD_PARAMETER_NAMES`). In the horizontal plane, without gravity, only five
combinations act (:data:`BASE_PARAMETER_NAMES`):

    beta = [J1 + I_motor + m2 l1^2 + m3 c3 l1^2 / l3,   J4 + I_motor + m3 l4^2 - m3 c3 l4^2 / l3,
            J2 + m3 c3 l2^2 / l3,   m2 c2 + m3 c3 l2 / l3,   J3 - m3 c3 l3].

Links 1 and 4 turn about fixed axes (m1, m1 c1, m4, m4 c4 never act); the mass of link 2 (3)
acts only through the speed of P2 (P4), l1 w1 (l4 w5), like an inertia on motor 1 (2);
I_motor sits on both motors (Gautier and Khalil's grouping rules for the open tree: "Direct
calculation of minimum set of inertial parameters of serial robots", IEEE Trans. Robotics and
Automation 6(3), 1990). The loop adds one more: with l3 e3 = P2 + l2 e2 - P4 (e_i the unit
vector of link i), the kinetic-energy term of link 3's first moment, m3 c3 (v_P4 . de3/dt),
is a combination of the others' terms,

    col(m3 c3) = (l1^2 col(J1) - l4^2 col(J4) + l2^2 col(J2) + l2 col(m2 c2)) / l3 - l3 col(J3),

so m3 c3 is grouped into the five columns J1, J4, J2, m2 c2, J3
(docs/identification.md#base-parameters). The tests find the same rank, 5, from the numerical QR of
:func:`haptic_codegen.modeling.identification.regressor.base_parameters` and check
Y pi = Y_b beta at random states and parameter vectors.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from haptic_codegen.modeling.identification.regressor import regressor
from haptic_codegen.modeling.mechanics.lagrange import joint_space_model, reduce_closed_chain
from haptic_codegen.modeling.pantograph.model import build_pantograph
from haptic_codegen.modeling.pantograph.parameters import PARAMETER_NAMES

__all__ = ["BASE_PARAMETER_NAMES", "BASE_PARAMETER_UNITS", "STANDARD_PARAMETER_NAMES",
           "PantographRegressor", "build_pantograph_regressor"]

#: The standard inertial parameters pi, SI units (J [kg m^2], mc [kg m], m [kg]).
STANDARD_PARAMETER_NAMES: tuple[str, ...] = (
    *(name for i in range(1, 5) for name in (f"J{i}", f"mc{i}", f"m{i}")), "I_motor")
#: The base parameters beta (module docstring), in this order.
BASE_PARAMETER_NAMES: tuple[str, ...] = (
    "J1+I_motor+m2*l1^2+m3*c3*l1^2/l3", "J4+I_motor+m3*l4^2-m3*c3*l4^2/l3",
    "J2+m3*c3*l2^2/l3", "m2*c2+m3*c3*l2/l3", "J3-m3*c3*l3")
BASE_PARAMETER_UNITS: tuple[str, ...] = ("kg m^2", "kg m^2", "kg m^2", "kg m", "kg m^2")
#: Columns of the standard regressor kept as the base regressor (beta's leading entries).
BASE_COLUMNS: tuple[int, ...] = tuple(STANDARD_PARAMETER_NAMES.index(name) for name in (
    "J1", "J4", "J2", "mc2", "J3"))


@dataclass(frozen=True)
class PantographRegressor:
    """The symbols and expressions of the Pantograph's identification model.

    Attributes:
        theta, thetadot, thetaddot: Motor angles [rad], rates [rad/s], accelerations
            [rad/s^2], SX (2, 1) each.
        parameters: The (18,) parameter vector p (the geometry l1..l5 is read from it).
        standard: Symbolic standard parameters pi, SX (13, 1).
        standard_of_p: pi(p), SX (13, 1).
        standard_regressor: Y(theta, thetadot, thetaddot; l), SX (2, 13) [m^0..2/s^2].
        base_of_p: beta(p), SX (5, 1) (module docstring).
        base_regressor: Y_b, SX (2, 5), with Y pi = Y_b beta.
        torque: tau = Y pi(p), SX (2, 1) [N m], the inverse dynamics of the model.
    """

    theta: ca.SX
    thetadot: ca.SX
    thetaddot: ca.SX
    parameters: ca.SX
    standard: ca.SX
    standard_of_p: ca.SX
    standard_regressor: ca.SX
    base_of_p: ca.SX
    base_regressor: ca.SX
    torque: ca.SX


def _direction(angle: ca.SX) -> ca.SX:
    return ca.vertcat(ca.cos(angle), ca.sin(angle))


def _kinetic_energy(q: ca.SX, qdot: ca.SX, lengths: dict[str, ca.SX], pi: ca.SX) -> ca.SX:
    """T of the open tree q = [theta1, theta2, theta3, theta5], linear in pi [J].

    Link 2: T = 1/2 J2 w2^2 + 1/2 m2 |v_P2|^2 + m2 c2 w2 (v_P2 . e_perp(theta2)), the kinetic
    energy of docs/models.md#dynamics with Ic2 + m2 c2^2 = J2; link 3 likewise about P4.
    """
    k = {name: pi[index] for index, name in enumerate(STANDARD_PARAMETER_NAMES)}
    joint2 = lengths["l1"] * _direction(q[0])
    joint4 = ca.vertcat(-lengths["l5"], 0.0) + lengths["l4"] * _direction(q[3])
    velocity2, velocity4 = ca.jtimes(joint2, q, qdot), ca.jtimes(joint4, q, qdot)

    def normal(angle: ca.SX) -> ca.SX:
        return ca.vertcat(-ca.sin(angle), ca.cos(angle))

    return (0.5 * (k["J1"] + k["I_motor"]) * qdot[0] ** 2
            + 0.5 * (k["J4"] + k["I_motor"]) * qdot[3] ** 2
            + 0.5 * k["J2"] * qdot[1] ** 2 + 0.5 * k["m2"] * ca.sumsqr(velocity2)
            + k["mc2"] * qdot[1] * ca.dot(velocity2, normal(q[1]))
            + 0.5 * k["J3"] * qdot[2] ** 2 + 0.5 * k["m3"] * ca.sumsqr(velocity4)
            + k["mc3"] * qdot[2] * ca.dot(velocity4, normal(q[2])))


def _standard_of_p(p: ca.SX) -> ca.SX:
    k = {name: p[index] for index, name in enumerate(PARAMETER_NAMES)}
    entries = []
    for i in range(1, 5):
        mass, centre = k[f"m{i}"], k[f"c{i}"]
        entries += [k[f"Ic{i}"] + mass * centre**2, mass * centre, mass]
    return ca.vertcat(*entries, k["I_motor"])


def _base_of_p(p: ca.SX) -> ca.SX:
    k = {name: p[index] for index, name in enumerate(PARAMETER_NAMES)}
    pi = _standard_of_p(p)
    s = {name: pi[index] for index, name in enumerate(STANDARD_PARAMETER_NAMES)}
    moment = s["mc3"] / k["l3"]  # link 3's first moment, grouped through the loop
    return ca.vertcat(s["J1"] + s["I_motor"] + s["m2"] * k["l1"] ** 2 + moment * k["l1"] ** 2,
                      s["J4"] + s["I_motor"] + s["m3"] * k["l4"] ** 2 - moment * k["l4"] ** 2,
                      s["J2"] + moment * k["l2"] ** 2, s["mc2"] + moment * k["l2"],
                      s["J3"] - s["mc3"] * k["l3"])


def build_pantograph_regressor() -> PantographRegressor:
    """The regressor of the Pantograph's closed-chain inverse dynamics (module docstring).

    The open tree's Euler-Lagrange model in q = [theta1, theta2, theta3, theta5] is reduced
    onto theta through the closure q(theta) of the model (docs/models.md#dynamics:
    I_red = S^T M_q S, C_red its Christoffel form), exactly as the exported dynamics, but with
    symbolic standard parameters pi; Y = d tau / d pi.

    Returns:
        The symbols and expressions; see :class:`PantographRegressor`.
    """
    model = build_pantograph()
    theta, thetadot, p = model.theta, model.thetadot, model.parameters
    thetaddot = ca.SX.sym("thetaddot", 2)
    pi = ca.SX.sym("pi", len(STANDARD_PARAMETER_NAMES))
    lengths = {name: p[PARAMETER_NAMES.index(name)] for name in ("l1", "l4", "l5")}
    q, qdot = ca.SX.sym("q", 4), ca.SX.sym("qdot", 4)
    tree = joint_space_model(_kinetic_energy(q, qdot, lengths, pi), 0.0, q, qdot)
    coordinates = ca.vertcat(theta[0], model.passive_angles[0], model.passive_angles[1],
                             theta[1])
    joint = reduce_closed_chain(tree, coordinates, theta, thetadot)
    torque_of_pi = ca.mtimes(joint.inertia, thetaddot) + ca.mtimes(joint.coriolis, thetadot)
    standard_regressor = regressor(torque_of_pi, pi)
    standard_of_p = _standard_of_p(p)
    return PantographRegressor(
        theta=theta, thetadot=thetadot, thetaddot=thetaddot, parameters=p, standard=pi,
        standard_of_p=standard_of_p, standard_regressor=standard_regressor,
        base_of_p=_base_of_p(p), base_regressor=standard_regressor[:, list(BASE_COLUMNS)],
        torque=ca.mtimes(standard_regressor, standard_of_p))
