"""Registration of the KUKA LWR 4+ functions (docs/models.md#arms) in the codegen choke point."""

from __future__ import annotations

import casadi as ca

from haptic_codegen.modeling.lwr4.model import (
    DEFAULT_INERTIAL_PARAMETERS,
    DH,
    INERTIAL_PARAMETER_NAMES,
    LINK_MASSES,
    POSITION_LIMITS,
    TORQUE_LIMITS,
)
from haptic_codegen.modeling.mechanics.serial_arm import SerialArmSymbols, build_serial_arm
from haptic_codegen.modeling.registry import (
    ExportedFunction,
    Port,
    SystemExport,
    exported,
    register_system,
)

__all__ = ["lwr4_export"]

_N = DH.dof
_Q = Port("q", (_N,), "rad", "joint angles (DH theta)")
_QDOT = Port("qdot", (_N,), "rad/s", "joint rates")
_INERTIAL = Port("inertial_parameters", (10 * _N,), "SI",
                 "per link [m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz], frame i",
                 kind="parameters")
_FINITE = "the kinematics is finite for every finite q: report this as a bug"
_DYNAMICS = ("M(q) is singular: check the inertial parameters (positive masses, positive "
             "definite inertia tensors)")
_SINGULAR = ("J M^-1 J^T is singular: the arm is at a kinematic singularity (e.g. q4 = 0, "
             "stretched elbow, or q2 = q6 = 0 with aligned wrist); move away from it")


def _functions(model: SerialArmSymbols, suffix: str, extra: tuple[tuple[Port, ca.SX], ...],
               kinematics: bool) -> list[ExportedFunction]:
    def export(quantity: str, summary: str, reference: str,
               inputs: tuple[tuple[Port, ca.SX], ...], output: tuple[Port, ca.SX],
               hint: str) -> ExportedFunction:
        return exported("lwr4", quantity + suffix, summary, reference, inputs, (output,), hint)

    q, qdot = (_Q, model.q), (_QDOT, model.qdot)
    functions = []
    if kinematics:
        functions += [
            export("forward_kinematics", "Flange pose T_{0,7} in the base frame.",
                   "standard DH, docs/models.md#arms", (q,),
                   (Port("flange_pose", (4, 4), "m", "homogeneous transform"),
                    model.flange_pose), _FINITE),
            export("jacobian", "Geometric Jacobian of the flange, [linear; angular].",
                   "[Siciliano2009] eq. 3.30, base frame", (q,),
                   (Port("jacobian", (6, _N), "m/rad, 1", "[v; omega] = J qdot"),
                    model.jacobian), _FINITE),
            export("jacobian_rate_times_qdot", "Jdot qdot of the flange.",
                   "d/dt(J) qdot, base frame", (q, qdot),
                   (Port("jacobian_rate_times_qdot", (6,), "m/s^2, rad/s^2", "Jdot qdot"),
                    model.jacobian_rate_times_qdot), _FINITE),
        ]
    functions += [
        export("mass_matrix", "Joint-space inertia matrix M(q).",
               "CRBA [Featherstone2008] 6.2", (q, *extra),
               (Port("mass_matrix", (_N, _N), "kg m^2", "M(q)"), model.mass_matrix), _DYNAMICS),
        export("bias_forces", "Coriolis, centrifugal and gravity torques c(q, qdot) + g(q).",
               "RNEA with qddot = 0 [Siciliano2009] 7.5", (q, qdot, *extra),
               (Port("bias_forces", (_N,), "N m", "c + g"), model.bias_forces), _DYNAMICS),
        export("gravity_torques", "Gravity torques g(q), gravity -9.81 m/s^2 along base z.",
               "RNEA with qdot = qddot = 0", (q, *extra),
               (Port("gravity_torques", (_N,), "N m", "g(q)"), model.gravity_torques),
               _DYNAMICS),
    ]
    if kinematics:
        functions += [
            export("cartesian_inertia", "Cartesian inertia Lambda = (J M^-1 J^T)^-1 at the flange.",
                   "[Khatib1987]; docs/models.md#arms", (q,),
                   (Port("cartesian_inertia", (6, 6), "kg, kg m, kg m^2", "Lambda"),
                    model.cartesian_inertia), _SINGULAR),
            export("dynamically_consistent_inverse", "Dynamically consistent inverse of J.",
                   "J# = M^-1 J^T Lambda [Khatib1987]", (q,),
                   (Port("dynamically_consistent_inverse", (_N, 6), "rad/m, rad", "J#"),
                    model.dynamically_consistent_inverse), _SINGULAR),
        ]
    return functions


@register_system("lwr4")
def lwr4_export() -> SystemExport:
    """The LWR 4+ functions.

    Kinematics and dynamics with the default inertial parameters folded in, and
    ``*_parametric`` dynamics that take an inertial-parameter vector.
    """
    default = build_serial_arm(DH, DEFAULT_INERTIAL_PARAMETERS)
    symbol = ca.SX.sym("inertial_parameters", 10 * _N)
    parametric = build_serial_arm(DH, symbol)
    functions = _functions(default, "", (), kinematics=True)
    functions += _functions(parametric, "_parametric", ((_INERTIAL, symbol),), kinematics=False)
    constants: dict[str, tuple[str, ...] | tuple[float, ...]] = {
        "DH_A": DH.a, "DH_D": DH.d, "DH_ALPHA": DH.alpha,
        "POSITION_LIMITS": POSITION_LIMITS, "TORQUE_LIMITS": TORQUE_LIMITS,
        "LINK_MASSES": LINK_MASSES,
        "INERTIAL_PARAMETER_NAMES": INERTIAL_PARAMETER_NAMES,
        "DEFAULT_INERTIAL_PARAMETERS": tuple(DEFAULT_INERTIAL_PARAMETERS.tolist()),
    }
    return SystemExport(
        name="lwr4",
        summary="Generated KUKA LWR 4+ model (docs/models.md#arms): FK, Jacobian, M, bias, "
                "gravity.",
        functions=tuple(functions),
        constants=constants,
    )
