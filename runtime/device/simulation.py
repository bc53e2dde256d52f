"""The closed-loop simulation of any generated device: hardware, controller, plant, safety, log.

See docs/devices.md#simulating-a-device. One control tick at T, for n joints and m task axes,
the Pantograph's loop (docs/hardware.md#pantograph) made generic: the encoders read the joint
coordinates (counts of each joint's resolution), the watchdog checks them, the workspace guard
checks the measured tip against the description's box, the package's fused DOBC tick
computes the currents, each joint's DAC and current amplifier turn them into motor currents
(the current monitor cuts every motor on a fault), and the package's generated plant
(``plant_step_repeat``: the device, the operator's hand, grasp spring or rigid, and the
clamp) advances T in ``substeps`` RK4 steps. Every tick is logged (the TRUE felt force beside
the estimate) in the run-log format of :mod:`haptic_codegen.runtime.core.log`.

:func:`simulate` is the reference path, with fault injection; :func:`simulate_scan` runs the
same loop, fault-free, as one call of the package's generated ``closed_loop_tick_scan``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.faults import FaultSchedule
from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.device.controller import ControllerSettings, DeviceController
from haptic_codegen.runtime.device.ekf import DeviceEstimator
from haptic_codegen.runtime.device.estimator import (
    EstimatorConfig,
    EstimatorTickResult,
    LoopEstimator,
)
from haptic_codegen.runtime.device.hardware.drive import (
    CurrentAmplifier,
    CurrentAmplifierConfig,
    Dac,
    DacConfig,
    Encoder,
    EncoderConfig,
    counts_to_angle,
)
from haptic_codegen.runtime.device.hardware.force_sensor import ForceSensor, ForceSensorConfig
from haptic_codegen.runtime.device.hardware.hand import HandConfig, HandTrajectory, Stationary
from haptic_codegen.runtime.device.hardware.safety import SafetyConfig, Watchdog
from haptic_codegen.runtime.device.package import HAND_RADIUS_M, DevicePackage
from haptic_codegen.runtime.device.stiffness import stable_substeps

__all__ = ["DeviceFaults", "DeviceRun", "DeviceRunResult", "simulate", "simulate_scan"]

#: F_ref(time [s], measured tip (m,) [m] or None) -> (m,) [N] on the task axes.
#: RK4 steps per period of the generated ``closed_loop_tick``
#: (:data:`haptic_codegen.modeling.dobc.device_loop.PLANT_SUBSTEPS`).
GENERATED_SUBSTEPS = 4
ForceProfile = Callable[[float, np.ndarray | None], np.ndarray]


@dataclass(frozen=True)
class DeviceFaults:
    """Fault schedules of the devices, each optional: per joint index, and the clamp's sensor."""

    encoder: dict[int, FaultSchedule] = field(default_factory=dict)
    dac: dict[int, FaultSchedule] = field(default_factory=dict)
    amplifier: dict[int, FaultSchedule] = field(default_factory=dict)
    force_sensor: FaultSchedule | None = None


@dataclass(frozen=True, eq=False)
class DeviceRun:
    """One closed-loop run of a device (SI units).

    Attributes:
        package: The loaded device package.
        duration_s: Simulated time [s].
        start_position_m: Initial tip on the task axes (m,) [m]; None: the workspace centre.
            The device starts at rest (at the hand's velocity when a hand moves it).
        controller: Law, observer, rate and filter gains of the DOBC tick.
        force_reference: F_ref(t, measured tip) on the task axes, (m,) [N]; None: zero.
        hand_trajectory: The operator hand's reference, or None for no operator.
        hand: The hand model (``hand.model``: the grasp spring or the rigid hand).
        sensor_contact: True to clamp the handle to the force sensor at the start position.
        force_sensor: The clamp's sensor (stiffness, damping, resolution, range).
        substeps: Plant RK4 steps per control period, or None (default) for
            :meth:`stable_substeps`: at least 4 (250 us at 1 kHz, as the generated closed
            loop), more where the hand's or the clamp's springs on a light device need it.
        safety: Watchdog limits (its workspace fields are the Pantograph's; a device's box
            comes from its package).
        viscous_friction: Viscous joint friction of every joint [N m s/rad].
        coulomb_friction: Coulomb joint friction of every joint [N m].
        watchdog_reset_s: When an operator resets a latched watchdog, or None.
        stop_outside_workspace: End the run when the tip leaves the workspace box.
        estimator: The package's per-tick EKF and its ``inertia`` law instead of the DOBC
            (the rate of ``controller`` kept), fed the measured current; or None.
    """

    package: DevicePackage
    duration_s: float
    start_position_m: tuple[float, ...] | None = None
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    force_reference: ForceProfile | None = None
    hand_trajectory: HandTrajectory | None = None
    hand: HandConfig = field(default_factory=HandConfig)
    sensor_contact: bool = False
    force_sensor: ForceSensorConfig = field(default_factory=lambda: ForceSensorConfig(
        stiffness_n_per_m=2e4, damping_n_s_per_m=2.0))
    substeps: int | None = None
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    watchdog_reset_s: float | None = None
    stop_outside_workspace: bool = False
    estimator: EstimatorConfig | None = None

    def __post_init__(self) -> None:
        """Reject a duration, substeps, start or hand that cannot run, naming the field."""
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigurationError("duration_s", self.duration_s, "a finite time > 0 s")
        if self.substeps is not None and not (isinstance(self.substeps, int)
                                              and 1 <= self.substeps <= 1000):
            raise ConfigurationError("substeps", self.substeps, "an int in [1, 1000] or None")
        m = self.package.m
        if self.start_position_m is not None:
            start = np.asarray(self.start_position_m, dtype=float)
            if start.shape != (m,) or not self.package.inside(start):
                raise ConfigurationError(
                    "start_position_m", self.start_position_m,
                    f"a point ({m},) [m] inside the workspace box {self.package.workspace_min_m}"
                    f" .. {self.package.workspace_max_m} on the axes {self.package.task_axes}")
        if self.hand_trajectory is not None:
            shape = np.shape(self.hand_trajectory.position(0.0))
            if shape != (m,):
                raise ConfigurationError("hand_trajectory", f"positions of shape {shape}",
                                         f"positions ({m},) on the task axes "
                                         f"{self.package.task_axes}")
        for name in ("viscous_friction", "coulomb_friction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigurationError(name, value, ">= 0 (SI units)")

    @property
    def plant_substeps(self) -> int:
        """The RK4 steps per control period this run takes (``substeps`` or the stable one)."""
        return self.substeps if self.substeps is not None else self.stable_substeps()

    def stable_substeps(self) -> int:
        """The fewest stable RK4 steps per period (:func:`.stiffness.stable_substeps`)."""
        return stable_substeps(self.package, self.environment(), self.start,
                               self.hand_trajectory is not None, self.controller.period_s)

    @property
    def start(self) -> np.ndarray:
        """The start position (m,) [m]."""
        if self.start_position_m is None:
            return self.package.workspace_centre_m
        return np.asarray(self.start_position_m, dtype=float)

    @property
    def trajectory(self) -> HandTrajectory:
        """The hand's reference: the configured one, or the start held still."""
        return self.hand_trajectory or Stationary(self.start)

    def environment(self) -> np.ndarray:
        """The plant environment vector (layout ``<name>.plant_environment``).

        The hand's mass and springs and the clamp's per task axis: as configured on a
        translational axis; on a rotational one the same at the radius ``HAND_RADIUS_M``
        (inertia m r^2, torsion stiffness k r^2, damping b r^2).
        """
        package, hand, sensor = self.package, self.hand, self.force_sensor
        scale = np.where(package.rotational, HAND_RADIUS_M**2, 1.0)
        values: dict[str, object] = dict(
            hand_engaged=0.0 if self.hand_trajectory is None else 1.0,
            hand_rigid=1.0 if hand.model == "rigid" else 0.0,
            hand_mass=hand.mass_kg * scale, hand_stiffness=hand.stiffness_n_per_m * scale,
            hand_damping=hand.damping_n_s_per_m * scale,
            grasp_stiffness=hand.grasp_stiffness_n_per_m * scale,
            grasp_damping=hand.grasp_damping_n_s_per_m * scale,
            sensor_engaged=1.0 if self.sensor_contact else 0.0,
            sensor_stiffness=sensor.stiffness_n_per_m * scale,
            sensor_damping=sensor.damping_n_s_per_m * scale, sensor_anchor=self.start,
            viscous_friction=np.full(package.n, self.viscous_friction),
            coulomb_friction=np.full(package.n, self.coulomb_friction),
            friction_velocity_scale=1e-2)
        if package.rotational.any():
            values["reference_rotation"] = package.reference_rotation.ravel()
        return package.layouts["plant_environment"].pack(values)

    def hardware(self) -> np.ndarray:
        """The closed loop's hardware vector (layout ``<name>.loop_hardware``)."""
        package = self.package
        drives = package.drives
        return package.layouts["loop_hardware"].pack(
            encoder_resolution=[d.resolution for d in drives],
            dac_step_v=[d.dac_step_v for d in drives],
            dac_half_range_codes=[2.0 ** (d.dac_bits - 1) for d in drives],
            amplifier_gain_a_per_v=[d.amplifier_gain for d in drives],
            amplifier_limit_a=[d.current_limit for d in drives],
            workspace_min=package.workspace_min_m, workspace_max=package.workspace_max_m,
            hand_force_limit_n=self.safety.hand_force_limit_n,
            brake_damping=np.full(package.n, self.safety.brake_damping_nm_s_per_rad))

    def initial_plant(self) -> np.ndarray:
        """The plant state at t = 0: the tip at the start, moving with the hand."""
        package = self.package
        q = package.joint_coordinates(self.start)
        trajectory = self.trajectory
        hand, hand_velocity = trajectory.position(0.0), trajectory.velocity(0.0)
        qdot = np.zeros(package.n)
        if self.hand_trajectory is not None:
            jacobian = package.task_jacobian(q)
            qdot = np.linalg.lstsq(jacobian, hand_velocity, rcond=None)[0]
        return package.layouts["plant_state"].pack(
            q=q, qdot=qdot, hand_position=hand, hand_velocity=hand_velocity)


@dataclass(frozen=True)
class DeviceRunResult:
    """The log and the fault counts of a run (see the Pantograph's SimulationResult)."""

    log: RunLog
    fault_counts: dict[str, int]
    stopped_early: bool
    stop_cause: str | None = None
    fault_times: dict[str, float] = field(default_factory=dict)
    latched: str | None = None


def _new_log(rows: int, n: int, m: int) -> RunLog:
    log = RunLog(rows)
    for name, unit, width in (
        ("time", "s", 1), ("q", "rad or m", n), ("q_measured", "rad or m", n),
        ("position", "m", m), ("force_reference", "N", m), ("felt_force", "N", m),
        ("force_estimate", "N", m), ("inertia_force", "N", m), ("motor_force", "N", m),
        ("currents", "A", n), ("motor_current", "A", n), ("sensor_reading", "N", m),
        ("rendering", "1", 1), ("braking", "1", 1),
    ):
        log.add(name, unit, width)
    return log


def _metadata(run: DeviceRun, path: str) -> dict[str, object]:
    settings, estimator = run.controller, run.estimator
    return {"device": run.package.name, "rate_hz": settings.rate_hz,
            "law": settings.law if estimator is None else "inertia",
            "observer": (settings.observer if estimator is None
                         else f"ekf_{estimator.force_model}"), "hand_model": run.hand.model,
            "substeps": run.plant_substeps, "path": path, "task_axes": list(run.package.task_axes),
            "joint_names": list(run.package.joint_names)}


def simulate(run: DeviceRun, faults: DeviceFaults | None = None) -> DeviceRunResult:
    """The reference closed loop (module docstring), with fault injection; never raises.

    A fault leaves the device safe (no current; outside the workspace, the velocity brake)
    and is counted; a pose where the plant has no solution ends the run with that cause and
    keeps the log so far.

    Args:
        run: The run.
        faults: Fault schedules, or None.

    Returns:
        The log (one row per tick), the fault counts, whether (and why) it stopped early.
    """
    faults = faults or DeviceFaults()
    package, n, m = run.package, run.package.n, run.package.m
    controller = DeviceController(package, run.controller)
    period = run.controller.period_s
    ticks = round(run.duration_s / period)
    encoder_configs = [EncoderConfig(counts_per_revolution=d.decoded_counts)
                       for d in package.drives]
    encoders = [Encoder(config, faults.encoder.get(j)) for j, config in enumerate(encoder_configs)]
    dacs = [Dac(DacConfig(bits=d.dac_bits, full_scale_v=d.dac_range[1]), faults.dac.get(j))
            for j, d in enumerate(package.drives)]
    amplifiers = [CurrentAmplifier(CurrentAmplifierConfig(d.amplifier_gain, d.current_limit),
                                   faults.amplifier.get(j)) for j, d in enumerate(package.drives)]
    sensor = ForceSensor(run.force_sensor, faults.force_sensor, axes=m)
    torque_constants = np.array([d.joint_torque_constant for d in package.drives])
    watchdog = Watchdog(run.safety, period, min(d.decoded_counts for d in package.drives),
                        max(d.current_limit for d in package.drives), joints=n)
    substeps = run.plant_substeps
    environment, step = run.environment(), period / substeps
    plant = run.initial_plant()
    trajectory = run.trajectory
    q_slice = package.layouts["plant_state"].slice("q")
    qdot_slice = package.layouts["plant_state"].slice("qdot")
    state = controller.initial_state(plant[q_slice], plant[qdot_slice])
    tracker = (None if run.estimator is None else LoopEstimator(
        DeviceEstimator(run.estimator, package, run.controller.rate_hz), plant[q_slice],
        plant[qdot_slice]))
    log = _new_log(ticks, n, m)
    zero_force = np.zeros(m)
    stop_cause: str | None = None
    q_previous = plant[q_slice].copy()
    for k in range(ticks):
        time = k * period
        watchdog.time_s = time
        samples = tuple(encoders[j].read(float(plant[j]), time) for j in range(n))
        q = np.array([counts_to_angle(s.value, encoder_configs[j])
                      for j, s in enumerate(samples)])
        if run.watchdog_reset_s is not None and abs(time - run.watchdog_reset_s) < 0.5 * period:
            watchdog.reset()
            state = controller.initial_state(q)
        usable = watchdog.check_encoders(samples, time)
        position = None
        if usable:
            try:
                position = package.task_position(q)
            except package.domain_errors:
                position = None
        inside = watchdog.check_inside(package.inside(position)) if usable else False
        reference = (zero_force if run.force_reference is None
                     else np.asarray(run.force_reference(time, position), dtype=float))
        finite_reference = watchdog.check_reference(reference)
        rendering = usable and inside and finite_reference and watchdog.latched is None
        braking = usable and not inside and watchdog.latched is None
        estimated: EstimatorTickResult | None = None
        if tracker is not None and not watchdog.readings_plausible:
            tracker.miss()  # restart at the next plausible reading
        elif tracker is not None:  # in step, rendering or not
            estimated = tracker.tick(q, time, reference if finite_reference else zero_force)
            rendering = rendering and estimated is not None
            if estimated is not None:
                log["force_estimate"][k] = estimated.force_estimate
        if rendering:
            result = estimated or controller.tick(q, state, reference)
            currents = result.currents
            if tracker is None:
                state = result.state
                log["force_estimate"][k] = result.force_estimate
            watchdog.note_saturation(result.saturation_scale)
            log["inertia_force"][k] = result.inertia_force
            log["motor_force"][k] = result.motor_force
        else:  # safe state; the observer restarts from rest when force resumes
            currents = (watchdog.brake_currents(q, q_previous, torque_constants) if braking
                        else np.zeros(n))
            if usable and tracker is None:
                state = controller.initial_state(q)
        if usable:
            q_previous = q
        dac = tuple(dacs[j].write(currents[j] / package.drives[j].amplifier_gain, time)
                    for j in range(n))
        amplified = tuple(amplifiers[j].write(dac[j].value, time) for j in range(n))
        measured = np.array([sample.value for sample in amplified])
        if not watchdog.check_drive(dac, amplified, currents, time):
            measured = np.zeros(n)
        if tracker is not None:
            tracker.measured = measured
        try:
            hand = np.concatenate([trajectory.position(time), trajectory.velocity(time)])
            plant, felt, sensor_force = package.native.plant_step_repeat(
                substeps, plant, torque_constants * measured, hand, environment, step)
            true_position = package.task_position(plant[q_slice])
        except package.domain_errors:
            watchdog.note_unassemblable()
            stop_cause = "chain_unassemblable"
            log.truncate(k)
            break
        if run.hand_trajectory is not None:
            watchdog.check_hand_force(felt)
        log["time"][k] = time
        log["q"][k] = plant[q_slice]
        log["q_measured"][k] = q
        log["position"][k] = true_position
        log["force_reference"][k] = reference
        log["felt_force"][k] = felt
        log["currents"][k] = currents
        log["motor_current"][k] = measured
        log["rendering"][k] = float(rendering)
        log["braking"][k] = float(braking)
        if run.sensor_contact:
            reading = sensor.sample(-sensor_force, time)
            watchdog.check_force_sensor(reading, time)
            log["sensor_reading"][k] = reading.value
        if run.stop_outside_workspace and not inside and k > 0:
            stop_cause = "outside_workspace"
            log.truncate(k + 1)
            break
    log.metadata.update(_metadata(run, "reference") | {"stop_cause": stop_cause})
    return DeviceRunResult(log, dict(watchdog.counts), stop_cause is not None, stop_cause,
                           dict(watchdog.first_seen_s), watchdog.latched)


def simulate_scan(run: DeviceRun, force_reference: np.ndarray | None = None) -> RunLog:
    """The same loop, fault-free, as one call of the generated ``closed_loop_tick_scan``.

    Only the DOBC tick ``control_tick`` (law ``inertia``, observer ``corrected``) runs in the
    generated loop; the force reference is a table, not a function of the measured tip.

    Args:
        run: The run (its ``controller`` must be the default law and observer).
        force_reference: F_ref per tick, (ticks, m) [N]; None: zero.

    Returns:
        The log: time, position, felt force, force estimate, currents, rendering.

    Raises:
        ConfigurationError: another law or observer than the generated loop's.
    """
    package, settings = run.package, run.controller
    if (settings.law, settings.observer) != ("inertia", "corrected"):
        raise ConfigurationError("controller", (settings.law, settings.observer),
                                 "law 'inertia' and observer 'corrected' (the generated closed "
                                 "loop's tick); use simulate() for the others")
    if run.plant_substeps != GENERATED_SUBSTEPS:
        raise ConfigurationError("substeps", run.plant_substeps,
                                 f"{GENERATED_SUBSTEPS} RK4 steps per period (the generated loop's;"
                                 f" this device and hand need {run.stable_substeps()}): use "
                                 "simulate() for this run")
    ticks = round(run.duration_s / settings.period_s)
    times = np.arange(ticks) * settings.period_s
    references = (np.zeros((ticks, package.m)) if force_reference is None
                  else np.asarray(force_reference, dtype=float))
    trajectory = run.trajectory
    hand = np.array([np.concatenate([trajectory.position(t), trajectory.velocity(t)])
                     for t in times])
    controller = DeviceController(package, settings)
    plant = run.initial_plant()
    q_slice = package.layouts["plant_state"].slice("q")
    state = package.layouts["loop_state"].pack(
        plant=plant, controller=controller.initial_state(
            plant[q_slice], plant[package.layouts["plant_state"].slice("qdot")]), latched=0.0)
    outputs = package.native.closed_loop_tick_scan(
        ticks, state, references, hand, run.environment(), controller.gains, run.hardware())
    _, felt, estimate, currents, position, flags = outputs
    log = RunLog(ticks)
    for name, unit, values in (("time", "s", times), ("position", "m", position),
                               ("force_reference", "N", references), ("felt_force", "N", felt),
                               ("force_estimate", "N", estimate), ("currents", "A", currents),
                               ("rendering", "1", flags[:, 0])):
        log.add(name, unit, values.shape[1] if values.ndim > 1 else 1)[:] = values
    log.metadata.update(_metadata(run, "generated_scan"))
    return log
