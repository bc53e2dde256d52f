"""Registration of the Pantograph's identification functions in the codegen choke point.

System ``pantograph_identification``; see docs/identification.md.
"""

from __future__ import annotations

from haptic_codegen.modeling.identification.pantograph import (
    BASE_PARAMETER_NAMES,
    STANDARD_PARAMETER_NAMES,
    build_pantograph_regressor,
)
from haptic_codegen.modeling.pantograph.parameters import PARAMETER_NAMES
from haptic_codegen.modeling.registry import (
    ExportedFunction,
    Port,
    SystemExport,
    exported,
    register_system,
)

__all__ = ["pantograph_identification_export"]

_SYSTEM = "pantograph_identification"
_SINGULAR = (
    "the configuration is singular (P2, E, P4 collinear or a link pair stretched out) or "
    "cannot be assembled; keep E inside the workspace rectangle x in [-87, 62] mm, "
    "y in [39, 101] mm")
_LINEAR = "the expression is polynomial in p: a non-finite result means a non-finite p"
_REFERENCE = ("docs/identification.md#regressor; paper P section III dynamics "
              "(docs/models.md#dynamics) linear in the inertial parameters")


@register_system(_SYSTEM)
def pantograph_identification_export() -> SystemExport:
    """The Pantograph's regressors (standard and base) and its parameter maps."""
    model = build_pantograph_regressor()
    p = (Port("p", (len(PARAMETER_NAMES),), "SI", "parameter vector, order of PARAMETER_NAMES "
              "(only l1..l5 enter the regressors)", kind="parameters"), model.parameters)
    state = ((Port("theta", (2,), "rad", "motor angles [theta1, theta5]"), model.theta),
             (Port("thetadot", (2,), "rad/s", "motor rates"), model.thetadot),
             (Port("thetaddot", (2,), "rad/s^2", "motor accelerations"), model.thetaddot), p)
    functions: tuple[ExportedFunction, ...] = (
        exported(_SYSTEM, "regressor",
                 "Base regressor Y_b: tau = Y_b beta, tau the motor torques [N m].",
                 _REFERENCE + "; base parameters by Gautier and Khalil's grouping", state,
                 ((Port("regressor", (2, len(BASE_PARAMETER_NAMES)), "SI",
                        "Y_b, columns in the order of BASE_PARAMETER_NAMES"),
                   model.base_regressor),), _SINGULAR),
        exported(_SYSTEM, "standard_regressor",
                 "Standard regressor Y: tau = Y pi [N m].", _REFERENCE, state,
                 ((Port("standard_regressor", (2, len(STANDARD_PARAMETER_NAMES)), "SI",
                        "Y, columns in the order of STANDARD_PARAMETER_NAMES"),
                   model.standard_regressor),), _SINGULAR),
        exported(_SYSTEM, "base_parameters", "Base parameters beta(p).",
                 "docs/identification.md#base-parameters", (p,),
                 ((Port("base_parameters", (len(BASE_PARAMETER_NAMES),), "kg m^2, kg m",
                        "beta, order of BASE_PARAMETER_NAMES"), model.base_of_p),), _LINEAR),
        exported(_SYSTEM, "standard_parameters", "Standard inertial parameters pi(p).",
                 "docs/identification.md#regressor: J_i = Ic_i + m_i c_i^2, m_i c_i, m_i, "
                 "I_motor", (p,),
                 ((Port("standard_parameters", (len(STANDARD_PARAMETER_NAMES),),
                        "kg m^2, kg m, kg", "pi, order of STANDARD_PARAMETER_NAMES"),
                   model.standard_of_p),), _LINEAR),
    )
    return SystemExport(
        name=_SYSTEM,
        summary="Generated identification model of the Pantograph (docs/identification.md): "
                "regressors and base parameters.",
        functions=functions,
        constants={"BASE_PARAMETER_NAMES": BASE_PARAMETER_NAMES,
                   "STANDARD_PARAMETER_NAMES": STANDARD_PARAMETER_NAMES},
    )
