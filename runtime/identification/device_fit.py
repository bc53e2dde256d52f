"""Identification of a user device package (docs/identification.md#user-devices).

``haptic-codegen identify DIR --log LOG --out PARAMS`` for a package written by ``haptic-codegen
codegen ... --identification``: the log's measured joint coordinates (``q_measured``) are
differentiated without phase as for the Pantograph (:func:`~.fit.differentiate`), the joint
forces (``torque``) filtered alike; the package's base regressor gives the ordinary least
squares with standard errors, and the physically consistent fit parametrises every body's
pseudo-inertia J = [[S, h], [h^T, m]] (S = 1/2 tr(I) 1 - I, h = m c, I about the body origin)
by its log-Cholesky factor, J = U U^T, U = e^a [[e^d1, s12, s13, t1], [0, e^d2, s23, t2],
[0, 0, e^d3, t3], [0, 0, 0, 1]] (C. Rucker and P. M. Wensing, "Smooth parameterization of
rigid-body inertia", IEEE RA-L 2022, eq. 9): every value is a body with positive mass and a
positive-definite J (which implies the triangle inequalities of the inertia), and scipy's
``least_squares`` fits beta = C pi(theta) with a small pull of theta to the description's
values for the directions the data cannot see.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.identification.fit import differentiate, require_excitation

__all__ = ["identify_device", "load_device_package", "pseudo_inertia_parameters",
           "standard_from_log_cholesky"]

_PRIOR_WEIGHT = 1e-4
_EXCHANGE = np.eye(4)[::-1]


def load_device_package(folder: Path) -> ModuleType:
    """The module of a device package with identification functions: native, else Python.

    Raises:
        ConfigurationError: not a package folder, or one generated without --identification.
    """
    manifest = Path(folder) / "MANIFEST.json"
    try:
        device = json.loads(manifest.read_text())["device"]
    except (OSError, ValueError, KeyError) as error:
        raise ConfigurationError("PACKAGE", str(folder), "'pantograph' or a package folder "
                                 "written by haptic-codegen codegen (with MANIFEST.json)"
                                 ) from error
    if not device.get("identification"):
        raise ConfigurationError("PACKAGE", str(folder), "a package generated with "
                                 "haptic-codegen codegen ... --identification")
    parent = str(Path(folder).resolve().parent)
    if parent not in sys.path:
        sys.path.insert(0, parent)
    name = Path(folder).resolve().name
    try:  # the compiled form when the package was built, else the generated Python
        return importlib.import_module(f"{name}.native")
    except (ImportError, RuntimeError):  # not built: the package's NativeLibraryError
        return importlib.import_module(name)


def _pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    mass, first = pi[0], pi[1:4]
    xx, xy, yy, xz, yz, zz = pi[4:10]
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    second = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    return np.block([[second, first[:, None]], [first[None, :], np.array([[mass]])]])


def standard_from_log_cholesky(theta: np.ndarray) -> np.ndarray:
    """Pi (10,) of one body from its log-Cholesky parameters theta (10,) (module docstring).

    theta = [a, d1, d2, d3, s12, s23, s13, t1, t2, t3]; pi in the order m, m c, I_xx, I_xy,
    I_yy, I_xz, I_yz, I_zz (I about the body origin).
    """
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = theta
    factor = math.exp(a) * np.array([[math.exp(d1), s12, s13, t1], [0.0, math.exp(d2), s23, t2],
                                     [0.0, 0.0, math.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
    pseudo = factor @ factor.T
    second, first, mass = pseudo[:3, :3], pseudo[:3, 3], pseudo[3, 3]
    inertia = np.trace(second) * np.eye(3) - second
    return np.array([mass, *first, inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2],
                     inertia[1, 2], inertia[2, 2]])


def pseudo_inertia_parameters(pi: np.ndarray) -> np.ndarray:
    """The log-Cholesky theta (10,) of one body: standard_from_log_cholesky(theta) = pi.

    A singular J (a massless or flat body of the description) is regularised by 1e-12 1,
    which starts the fit at the nearest body.
    """
    pseudo = _pseudo_inertia(np.asarray(pi, dtype=np.float64))
    try:
        lower = np.linalg.cholesky(_EXCHANGE @ pseudo @ _EXCHANGE)
    except np.linalg.LinAlgError:
        lower = np.linalg.cholesky(_EXCHANGE @ (pseudo + 1e-12 * np.eye(4)) @ _EXCHANGE)
    factor = _EXCHANGE @ lower @ _EXCHANGE  # upper triangular, pseudo = factor factor^T
    scale = factor[3, 3]
    u = factor / scale
    return np.array([math.log(scale), math.log(u[0, 0]), math.log(u[1, 1]), math.log(u[2, 2]),
                     u[0, 1], u[1, 2], u[0, 2], u[0, 3], u[1, 3], u[2, 3]])


def identify_device(package: ModuleType, log: RunLog, cutoff_hz: float = 20.0,
                    trim_s: float = 0.25) -> dict[str, object]:
    """Identify a device package's base parameters from a log (module docstring).

    Args:
        package: The package's generated module (:func:`load_device_package`).
        log: Columns ``time`` [s], ``q_measured`` (n) [rad or m], ``torque`` (n) [N m or N].
        cutoff_hz: Low-pass cut-off of the differentiation [Hz].
        trim_s: Time discarded at each end [s].

    Returns:
        The report: base parameters (least squares with standard errors, consistent), the
        bodies (mass [kg], centre of mass [m] and inertia about it [kg m^2], body frame),
        residual RMS and the condition number.
    """
    from scipy.optimize import least_squares

    for name in ("time", "q_measured", "torque"):
        if name not in log.names():
            raise ConfigurationError("log", log.names(), f"a run log with the column '{name}'")
    nominal = np.array(package.STANDARD_PARAMETERS)
    combination = np.array(package.BASE_COMBINATION).reshape(-1, len(nominal))
    time = np.asarray(log["time"], dtype=np.float64)
    q, rate, acceleration = differentiate(time, np.asarray(log["q_measured"]).reshape(
        len(time), -1), cutoff_hz)
    torque, _, _ = differentiate(time, np.asarray(log["torque"]).reshape(len(time), -1),
                                 cutoff_hz)
    kept = np.flatnonzero((time >= time[0] + trim_s) & (time <= time[-1] - trim_s))
    if len(kept) < 50:
        raise ConfigurationError("log", f"{len(time)} rows", "a longer log (50 ticks kept)")
    matrix = np.vstack([package.regressor(q[k], rate[k], acceleration[k]) for k in kept])
    target = torque[kept].reshape(-1)
    singular = require_excitation(matrix, np.array(package.BASE_PARAMETERS))
    estimate, *_ = np.linalg.lstsq(matrix, target, rcond=None)
    residual = target - matrix @ estimate
    variance = float(residual @ residual) / (matrix.shape[0] - matrix.shape[1])
    errors = np.sqrt(np.diag(variance * np.linalg.inv(matrix.T @ matrix)))
    bodies = len(nominal) // 10
    start = np.concatenate([pseudo_inertia_parameters(nominal[10 * i:10 * i + 10])
                            for i in range(bodies)])
    norm = max(float(np.sqrt(np.mean(target**2))), 1e-12) * math.sqrt(len(target))

    def standard(values: np.ndarray) -> np.ndarray:
        return np.concatenate([standard_from_log_cholesky(values[10 * i:10 * i + 10])
                               for i in range(bodies)])

    def residuals(values: np.ndarray) -> np.ndarray:
        data = (matrix @ (combination @ standard(values)) - target) / norm
        return np.concatenate([data, _PRIOR_WEIGHT * (values - start)])

    solution = least_squares(residuals, start, method="lm", xtol=1e-14, ftol=1e-14,
                             gtol=1e-14, max_nfev=20000)
    pi = standard(solution.x)
    consistent = combination @ pi
    names = list(package.BASE_PARAMETER_NAMES)
    report_bodies = []
    for i in range(bodies):
        block = pi[10 * i:10 * i + 10]
        mass, centre = float(block[0]), block[1:4] / block[0]
        skew = np.array([[0, -centre[2], centre[1]], [centre[2], 0, -centre[0]],
                         [-centre[1], centre[0], 0]])
        about = _pseudo_inertia(block)
        inertia = np.trace(about[:3, :3]) * np.eye(3) - about[:3, :3] - mass * skew.T @ skew
        report_bodies.append({"name": package.STANDARD_PARAMETER_NAMES[10 * i].split(".")[0],
                              "mass": mass, "com": centre.tolist(), "inertia": inertia.tolist()})
    return {
        "base_parameters": dict(zip(names, consistent.tolist(), strict=True)),
        "least_squares_base_parameters": {
            name: {"value": float(v), "standard_error": float(s),
                   "relative_standard_error": float(s / abs(v)) if v else math.inf}
            for name, v, s in zip(names, estimate, errors, strict=True)},
        "standard_parameters": dict(zip(package.STANDARD_PARAMETER_NAMES, pi.tolist(),
                                        strict=True)),
        "bodies": report_bodies,
        "residual_rms_Nm": float(np.sqrt(np.mean(residual**2))),
        "consistent_residual_rms_Nm": float(np.sqrt(np.mean(
            (target - matrix @ consistent) ** 2))),
        "torque_rms_Nm": float(np.sqrt(np.mean(target**2))),
        "condition_number": float(singular[0] / singular[-1]), "samples": len(kept)}
