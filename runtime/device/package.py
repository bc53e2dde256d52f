"""A generated device package as the simulation sees it: functions, layouts, hardware.

See docs/devices.md#simulating-a-device. :func:`load_device` imports a package folder written
by ``haptic-codegen codegen ... --dobc`` (its compiled form, ``<name>.native``, and its
``layouts``) and reads its MANIFEST.json: the joint names, the task axes, the hardware of each
actuated joint (the description's ``[hardware.<joint>]``) and the workspace box. The runtime
never imports CasADi: everything it evaluates is the package's generated C.
"""

from __future__ import annotations

import builtins
import importlib
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError, DomainError

__all__ = ["TASK_AXES", "DevicePackage", "JointDrive", "PackageLayout", "load_device"]

#: The functions the runtime calls, beside the DOBC ticks.
_REQUIRED = ("task_position", "plant_step_repeat", "closed_loop_tick_scan", "jacobian",
             "forward_kinematics")
#: Workspace bound of a task axis the description leaves open [m] (finite for the layouts).
OPEN_BOUND_M = 1e3
#: Every task axis a device may have, in the order of the geometric Jacobian's rows.
TASK_AXES = ("x", "y", "z", "rx", "ry", "rz")
#: Radius at which the hand's mass and springs act on a rotational task axis [m]: a
#: fingertip grip on a 10 cm knob (inertia m r^2, torsion stiffness k r^2).
HAND_RADIUS_M = 0.05


class PackageLayout(Protocol):
    """A layout of a device package (its own copy of the toolkit's ``Layout`` class)."""

    @property
    def name(self) -> str:
        """``<package>.<layout>``."""
        ...

    @property
    def size(self) -> int:
        """Number of entries."""
        ...

    def pack(self, values: object = None, **named: object) -> np.ndarray:
        """A vector from every field's value, by name."""
        ...

    def slice(self, name: str) -> builtins.slice:
        """The entries of one field."""
        ...

    def slices(self) -> dict[str, builtins.slice]:
        """Every field's entries, by name."""
        ...


@dataclass(frozen=True)
class JointDrive:
    """The drive of one actuated joint, from the package's MANIFEST.json (SI units).

    Attributes:
        torque_constant: K_t of the motor [N m/A].
        gear_ratio: Motor turns per joint turn G; the joint torque is G K_t I.
        current_limit: I_max [A].
        decoded_counts: Encoder counts per joint turn, N (4 if x4) G.
        dac_bits: DAC resolution [bit].
        dac_range: (low, high) [V].
        amplifier_gain: Current per DAC volt [A/V].
    """

    torque_constant: float
    gear_ratio: float
    current_limit: float
    decoded_counts: int
    dac_bits: int
    dac_range: tuple[float, float]
    amplifier_gain: float

    @property
    def joint_torque_constant(self) -> float:
        """G K_t: joint torque per ampere [N m/A]."""
        return self.gear_ratio * self.torque_constant

    @property
    def resolution(self) -> float:
        """Joint angle per decoded count, 2 pi / decoded_counts [rad]."""
        return 2.0 * math.pi / self.decoded_counts

    @property
    def dac_step_v(self) -> float:
        """Volts per DAC code, range / 2^bits [V]."""
        low, high = self.dac_range
        return (high - low) / 2**self.dac_bits


def _drive(joint: str, entry: dict[str, Any]) -> JointDrive:
    counts = float(entry["counts_per_turn"]) * (4 if entry["quadrature_x4"] else 1)
    decoded = counts * float(entry["gear_ratio"])
    if abs(decoded - round(decoded)) > 1e-6 * decoded:
        raise ConfigurationError(
            f"hardware.{joint}.gear_ratio", entry["gear_ratio"],
            f"a gear ratio that gives a whole number of encoder counts per joint turn "
            f"({counts:g} counts per motor turn x G = {decoded:g})")
    dac_range = entry["dac_range"]
    assert isinstance(dac_range, list | tuple)
    low, high = float(dac_range[0]), float(dac_range[1])
    if not math.isclose(low, -high):
        raise ConfigurationError(f"hardware.{joint}.dac_range", entry["dac_range"],
                                 "a symmetric range [-V, V] (bipolar current command)")
    return JointDrive(
        torque_constant=float(entry["torque_constant"]),
        gear_ratio=float(entry["gear_ratio"]),
        current_limit=float(entry["current_limit"]),
        decoded_counts=round(decoded), dac_bits=int(entry["dac_bits"]),
        dac_range=(low, high),
        amplifier_gain=float(entry["amplifier_gain"]))


@dataclass(frozen=True, eq=False)
class DevicePackage:
    """A loaded device package (module docstring).

    Attributes:
        name: The package name.
        folder: Its folder.
        native: The compiled functions (``<name>.native``).
        layouts: The layouts module (``<name>.layouts``), by short name:
            ``control_state``, ``control_gains``, ``plant_state``, ``plant_environment``,
            ``loop_hardware``, ``loop_state`` and the estimator's when generated.
        joint_names: The package's ``JOINT_NAMES``.
        task_axes: The package's ``TASK_AXES``.
        drives: One :class:`JointDrive` per joint, in JOINT_NAMES order.
        workspace_min_m: The workspace box's low corner on the task axes [m, or rad on a
            rotational axis] (an open side, every rotational axis, is -OPEN_BOUND_M).
        workspace_max_m: Its high corner (+OPEN_BOUND_M where open).
        reference_q: The joint coordinates of the description's reference pose (zeros for a
            URDF device) [rad or m], the start of :meth:`joint_coordinates`.
        estimator: Whether the package has the EKF ticks.
        revolute: Per joint, whether it is revolute (its angle is wrapped to (-pi, pi]).
        domain_errors: The DomainError classes its functions raise (the package's own copy
            of the toolkit's, and the toolkit's), for ``except``.
    """

    name: str
    folder: Path
    native: ModuleType
    layouts: dict[str, PackageLayout]
    joint_names: tuple[str, ...]
    task_axes: tuple[str, ...]
    drives: tuple[JointDrive, ...]
    workspace_min_m: np.ndarray
    workspace_max_m: np.ndarray
    reference_q: np.ndarray
    estimator: bool
    revolute: np.ndarray
    domain_errors: tuple[type[Exception], ...] = (DomainError,)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    @property
    def m(self) -> int:
        """Number of task axes."""
        return len(self.task_axes)

    @property
    def rotational(self) -> np.ndarray:
        """Per task axis, whether it is rotational (rx, ry, rz: an orientation error)."""
        return np.array([axis.startswith("r") for axis in self.task_axes])

    @property
    def reference_rotation(self) -> np.ndarray:
        """R_ref (3, 3): the tip orientation at the reference pose, zero orientation error."""
        return np.asarray(self.native.forward_kinematics(self.reference_q))[:3, :3]

    def task_jacobian(self, q: np.ndarray) -> np.ndarray:
        """The geometric Jacobian's rows on the task axes at q (n,), (m, n)."""
        rows = [TASK_AXES.index(axis) for axis in self.task_axes]
        return np.asarray(self.native.jacobian(q))[rows]

    def task_position(self, q: np.ndarray) -> np.ndarray:
        """Task coordinates (m,) [m or rad] at the joint coordinates q (n,).

        The tip on x y z, the orientation error w.r.t. :attr:`reference_rotation` on rx ry rz
        (the package's ``task_position``).
        """
        return np.asarray(self.native.task_position(q, self.reference_rotation))

    @property
    def workspace_centre_m(self) -> np.ndarray:
        """The centre of the workspace box (m,) [m] (the reference pose's tip on open axes)."""
        tip = self.task_position(self.reference_q)
        closed = (self.workspace_min_m > -OPEN_BOUND_M) & (self.workspace_max_m < OPEN_BOUND_M)
        return np.where(closed, 0.5 * (self.workspace_min_m + self.workspace_max_m), tip)

    def inside(self, position: np.ndarray | None) -> bool:
        """Whether a task position (m,) [m] is inside the workspace box (None: outside)."""
        return (position is not None and bool(np.all(np.isfinite(position)))
                and bool(np.all(position >= self.workspace_min_m))
                and bool(np.all(position <= self.workspace_max_m)))

    def joint_coordinates(self, position: np.ndarray) -> np.ndarray:
        """Joint coordinates (n,) that put the tip at ``position`` (m,) [m].

        The package's generated ``inverse_kinematics`` when it has one (closed chains);
        otherwise damped Newton on ``task_position`` and ``jacobian`` (Wampler, "Manipulator
        inverse kinematic solutions based on vector formulations and damped least-squares
        methods", IEEE SMC 1986) to 1e-12 m from the reference pose and 8 seeds about it:
        of the solutions, the one nearest the reference pose (its working mode).

        Raises:
            ConfigurationError: the position is out of reach.
        """
        target = np.asarray(position, dtype=np.float64)
        if hasattr(self.native, "inverse_kinematics"):
            try:
                return np.asarray(self.native.inverse_kinematics(target))
            except self.domain_errors as error:
                raise ConfigurationError("start_position_m", target.tolist(),
                                         "a position the device reaches") from error
        best: np.ndarray | None = None
        residual = math.inf
        for seed in self._seeds():
            q, residual_seed = self._newton(seed, target)
            residual = min(residual, residual_seed)
            if residual_seed < 1e-12 and (best is None or self._distance(q) < self._distance(best)):
                best = q
        if best is None:
            raise ConfigurationError(
                "start_position_m", target.tolist(),
                f"a position the device '{self.name}' reaches (damped Newton from the "
                f"reference pose and 8 perturbed seeds ended {residual:.2e} m away)")
        return best

    def _seeds(self) -> list[np.ndarray]:
        """The reference pose and 8 deterministic perturbations of it (0.5 rad or m)."""
        pattern = np.random.default_rng(0).choice([-0.5, 0.5], size=(8, self.n))
        return [self.reference_q, *(self.reference_q + row for row in pattern)]

    def _distance(self, q: np.ndarray) -> float:
        return float(np.linalg.norm(q - self.reference_q))

    def _newton(self, seed: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
        """Damped Newton (steps of at most 0.2) from ``seed``; (q, the residual [m])."""
        q = seed.copy()
        error = np.full(self.m, np.inf)
        for _ in range(100):
            error = target - self.task_position(q)
            if float(np.max(np.abs(error))) < 1e-12:
                break
            jacobian = self.task_jacobian(q)
            damping = 1e-6 if float(np.max(np.abs(error))) < 1e-4 else 1e-3
            step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T
                                                + damping**2 * np.eye(self.m), error)
            q = q + step * min(1.0, 0.2 / max(float(np.linalg.norm(step)), 1e-300))
        wrapped = np.where(self.revolute, np.angle(np.exp(1j * q)), q)
        return wrapped, float(np.max(np.abs(target - self.task_position(wrapped))))


def _reference(source: dict[str, object], joints: tuple[str, ...]) -> np.ndarray:
    """The actuated joints' reference values of a description (zeros without one)."""
    import tomllib

    text = source.get("text")
    if not isinstance(text, str):
        return np.zeros(len(joints))
    table = {joint.get("name"): joint.get("reference", 0.0)
             for joint in tomllib.loads(text).get("joint", [])}
    return np.array([float(table.get(joint, 0.0)) for joint in joints])


def _revolute(source: dict[str, object], joints: tuple[str, ...]) -> np.ndarray:
    """Per joint, whether it is revolute (a tree's joint kinds; a description's types)."""
    kinds: dict[str, str] = {}
    tree = source.get("tree")
    if isinstance(tree, dict):
        kinds = {body["joint"]: body["kind"] for body in tree["bodies"]}
    text = source.get("text")
    if isinstance(text, str):
        import tomllib

        kinds = {joint["name"]: joint.get("type", "revolute")
                 for joint in tomllib.loads(text).get("joint", [])}
    return np.array([kinds.get(joint, "revolute") == "revolute" for joint in joints])


def load_device(folder: str | Path) -> DevicePackage:
    """Import the package in ``folder`` (module docstring).

    Raises:
        ConfigurationError: not a package folder, a package without the simulation
            functions (written without ``--dobc``, or by an older haptic-codegen), or one
            without hardware (a URDF given directly: write a description with
            ``[device] urdf`` and its ``[hardware.<joint>]`` tables).
    """
    folder = Path(folder).resolve()
    manifest_path = folder / "MANIFEST.json"
    if not manifest_path.is_file():
        raise ConfigurationError("package", str(folder), "a package folder written by "
                                 "`haptic-codegen codegen` (it has a MANIFEST.json)")
    device = json.loads(manifest_path.read_text())["device"]
    if not device.get("simulation"):
        raise ConfigurationError(
            "package", str(folder), "a package written with --dobc (it has no plant_step or "
            "closed_loop_tick): run `haptic-codegen codegen ... --dobc` again")
    joints, axes = tuple(device["joint_names"]), tuple(device["task_axes"])
    source = device["source"]
    hardware = source.get("hardware") or {}
    missing = [joint for joint in joints if joint not in hardware]
    if missing:
        raise ConfigurationError(
            "package", str(folder), f"hardware for every actuated joint (none for {missing}): "
            f"describe the device in a description file with [hardware.{missing[0]}] "
            f"(a URDF device: [device] urdf = ..., docs/descriptions.md) and generate again")
    workspace = source.get("workspace") or {}
    low = np.array([workspace.get(axis, (-OPEN_BOUND_M, OPEN_BOUND_M))[0] for axis in axes])
    high = np.array([workspace.get(axis, (-OPEN_BOUND_M, OPEN_BOUND_M))[1] for axis in axes])
    name = folder.name
    sys.path.insert(0, str(folder.parent))
    try:
        native = importlib.import_module(f"{name}.native")
        layout_module = importlib.import_module(f"{name}.layouts")
        exceptions = importlib.import_module(f"{name}.exceptions")
    finally:
        sys.path.remove(str(folder.parent))
    prefix = f"{name.upper()}_"
    layouts = {key[len(prefix):].lower(): getattr(layout_module, key)
               for key in dir(layout_module) if key.startswith(prefix)}
    environment = layouts.get("plant_environment")
    if (environment is None or "hand_mass" not in environment.slices()
            or not all(hasattr(native, f) for f in _REQUIRED)):
        raise ConfigurationError(
            "package", str(folder), "a package written by this version of haptic-codegen "
            "(it lacks the simulation functions and layouts of this runtime: "
            f"{', '.join(_REQUIRED)}); generate it again with `haptic-codegen codegen ... --dobc`")
    return DevicePackage(
        name=name, folder=folder, native=native, layouts=layouts, joint_names=joints,
        task_axes=axes, drives=tuple(_drive(joint, hardware[joint]) for joint in joints),
        workspace_min_m=low, workspace_max_m=high,
        reference_q=_reference(source, joints), estimator=bool(device.get("estimator")),
        revolute=_revolute(source, joints),
        domain_errors=(DomainError, exceptions.DomainError))
