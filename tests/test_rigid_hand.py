"""The rigid hand beside the grasp spring (runtime/pantograph/hardware/rigid_hand.py).

The rigid-hand plant is checked against the generated plant on a device whose distal link 2
carries the hand's mass at E (a point mass at the end of a link is an exact change of its
mass, centre of mass and inertia) and whose Nano17 spring-damper, anchored at the hand's
still reference, is the hand's impedance: the two are the same mechanical system. Its felt
force is checked against the handle's acceleration by finite differences. Then the runtime
and ``pantograph transparency --hand`` use it.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ConfigurationError
from haptic_codegen.generated.layouts import PANTOGRAPH_PLANT_ENVIRONMENT as ENVIRONMENT
from haptic_codegen.generated.native import pantograph
from haptic_codegen.runtime.device.hardware.hand import HandConfig, Sinusoid
from haptic_codegen.runtime.pantograph import transparency
from haptic_codegen.runtime.pantograph.estimator import simulate_estimator
from haptic_codegen.runtime.pantograph.fast_loop import simulate_fast
from haptic_codegen.runtime.pantograph.hardware.rigid_hand import (
    rigid_hand_derivative,
    rigid_hand_step_repeat,
)
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

HOME = np.array([-0.0125, 0.080])
P = pantograph.DEFAULT_PARAMETERS
NAMES = list(pantograph.PARAMETER_NAMES)
MASS, STIFFNESS, DAMPING = 0.2, 200.0, 3.5  # the default hand [kg, N/m, N s/m]


def _environment(**changes: float) -> np.ndarray:
    values = dict(hand_engaged=1.0, hand_mass_kg=MASS, hand_stiffness_n_per_m=STIFFNESS,
                  hand_damping_n_s_per_m=DAMPING, grasp_stiffness_n_per_m=2000.0,
                  grasp_damping_n_s_per_m=10.0, sensor_engaged=0.0,
                  sensor_stiffness_n_per_m=STIFFNESS, sensor_damping_n_s_per_m=DAMPING,
                  sensor_anchor_x_m=HOME[0] + 0.01, sensor_anchor_y_m=HOME[1] + 0.005,
                  viscous_friction_nm_s_per_rad=1e-4, coulomb_friction_nm=2e-4,
                  friction_velocity_scale_rad_s=1e-2)
    values.update(changes)
    return ENVIRONMENT.pack(**values)


def _hand_on_link_2() -> np.ndarray:
    """The parameters with the hand's mass as a point mass at E, the distal end of link 2."""
    p = P.copy()
    m2, c2, inertia2, l2 = (p[NAMES.index(name)] for name in ("m2", "c2", "Ic2", "l2"))
    mass = m2 + MASS
    centre = (m2 * c2 + MASS * l2) / mass
    p[NAMES.index("m2")], p[NAMES.index("c2")] = mass, centre
    p[NAMES.index("Ic2")] = inertia2 + m2 * (centre - c2) ** 2 + MASS * (l2 - centre) ** 2
    return p


def test_the_rigid_hand_is_the_hand_mass_on_link_2_pulled_to_its_reference() -> None:
    anchor = HOME + np.array([0.01, 0.005])  # the still reference
    reference = np.concatenate([anchor, np.zeros(2)])
    theta = pantograph.inverse_kinematics(HOME, P)
    rigid = np.concatenate([theta, [0.3, -0.2], HOME, np.zeros(2)])
    carried = rigid.copy()
    # the generated plant: no hand, the hand's impedance as a "sensor" at the reference
    folded = _environment(hand_engaged=0.0, sensor_engaged=1.0)
    p_folded = _hand_on_link_2()
    for k in range(200):
        torque = 2e-3 * np.array([math.sin(0.05 * k), math.cos(0.03 * k)])
        carried = pantograph.plant_step_repeat(4, carried, torque, reference, folded, 2.5e-4,
                                               p_folded)[0]
        rigid = rigid_hand_step_repeat(4, rigid, torque, reference, _environment(), 2.5e-4,
                                       P)[0]
    assert abs(rigid[0] - theta[0]) > 0.05  # it moved (0.071 rad)
    np.testing.assert_allclose(rigid[0:4], carried[0:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rigid[4:6], pantograph.forward_kinematics(rigid[0:2], P),
                               rtol=0, atol=1e-15)


def test_the_felt_force_is_the_hand_mass_times_the_handle_acceleration_minus_the_pull() -> None:
    theta = pantograph.inverse_kinematics(HOME, P)
    state = np.concatenate([theta, [2.0, -1.5]])
    reference = np.array([HOME[0] + 0.004, HOME[1], 0.1, -0.05])
    torque = np.array([3e-3, -1e-3])
    named = {name: float(value) for name, value in ENVIRONMENT.unpack(_environment()).items()}
    _, felt, sensor = rigid_hand_derivative(state, torque, reference, named, P)
    np.testing.assert_array_equal(sensor, 0.0)

    def handle_velocity(time: float) -> np.ndarray:  # along the motion under the held torque
        x = state.copy()
        steps = 64
        for _ in range(steps):
            x = x + time / steps * rigid_hand_derivative(x, torque, reference, named, P)[0]
        return pantograph.jacobian(x[0:2], P) @ x[2:4]

    h = 1e-6
    acceleration = (handle_velocity(h) - handle_velocity(-h)) / (2 * h)
    velocity = pantograph.jacobian(theta, P) @ state[2:4]
    pull = (STIFFNESS * (reference[0:2] - pantograph.forward_kinematics(theta, P))
            + DAMPING * (reference[2:4] - velocity))
    np.testing.assert_allclose(felt, MASS * acceleration - pull, rtol=0, atol=2e-6)


def test_bad_hand_models_and_steps_are_refused() -> None:
    with pytest.raises(ConfigurationError, match="model"):
        HandConfig(model="soft")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="count"):
        rigid_hand_step_repeat(0, np.zeros(8), np.zeros(2), np.zeros(4), _environment(),
                               1e-4, P)
    rigid = SimulationConfig(duration_s=0.1, hand=HandConfig(model="rigid"),
                             plant_step_s=2.5e-4,
                             hand_trajectory=Sinusoid(HOME, np.array([0.01, 0.0]), 1.0))
    for one_call in (simulate_fast, simulate_estimator):
        with pytest.raises(ConfigurationError, match=r"hand\.model.*simulate"):
            one_call(rigid)


def test_the_device_loop_runs_the_rigid_hand() -> None:
    """Today's default renders 50 mN on a rigid hand moving 20 mm at 2 Hz, no fault."""
    config = SimulationConfig(duration_s=0.3, hand=HandConfig(model="rigid"),
                              start_position_m=tuple(HOME), plant_step_s=2.5e-4,
                              hand_trajectory=Sinusoid(HOME, np.array([0.02, 0.0]), 2.0),
                              force_reference=lambda _t, _e: np.array([0.05, 0.0]))
    result = simulate(config)
    log = result.log
    assert log.rows == 300 and log.metadata["hand_model"] == "rigid"
    assert log["rendering"].all() and result.fault_counts["hand_force_limit"] == 0
    # the handle is carried by the hand (200 N/m on ~0.35 kg: resonant near 3.8 Hz)
    assert np.ptp(log["position"][:, 0]) > 0.02
    felt = np.hypot(*(log["felt_force"] - log["force_reference"])[log["time"] >= 0.1].T)
    assert felt.max() < 0.06  # today's default: within a few tens of mN of F_ref


def test_the_summary_puts_the_two_hands_side_by_side() -> None:
    rows: list[dict[str, object]] = [
        {"kind": "feel", "method": "ekf", "frequency_hz": 2.0, "grasp_n_per_m": grasp,
         "rate_hz": 1000.0, "counts_per_turn": 100_000, "hand": hand, "felt_rms_N": value}
        for grasp, hand, value in ((2000.0, "grasp", 0.0015), (0.0, "rigid", 0.0028),
                                   (5000.0, "grasp", 0.5))]
    assert transparency._side_by_side(rows) == {
        "ekf": {"2Hz": {"grasp_2kN_per_m": 0.0015, "rigid": 0.0028}}}
    table = transparency.format_table(rows)
    assert "1.5 | 2.8" in table and "- | -" in table  # 2 Hz given, 0.5 Hz not run


@pytest.mark.parametrize(("value", "parsed"), [("rigid", ("rigid",)),
                                               ("grasp, rigid", ("grasp", "rigid")),
                                               ("rigid,rigid", ("rigid",))])
def test_the_hand_option_reads_one_or_both_models(value: str, parsed: tuple[str, ...]) -> None:
    assert transparency.hand_models(value) == parsed


@pytest.mark.slow
def test_the_console_command_runs_the_rigid_hand_alone(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """``haptic-codegen pantograph transparency --hand rigid``: no grasp runs, one table."""
    from haptic_codegen.runtime import cli

    monkeypatch.setattr(transparency, "METHODS", ("ekf_fc18",))
    monkeypatch.setattr(transparency, "FREQUENCIES_HZ", (3.0,))
    out = tmp_path / "rigid"
    assert cli.main(["pantograph", "transparency", "--out", str(out), "--quick", "--hand",
                     "rigid", "--jobs", "1"]) == 0
    felt = json.loads((out / "summary.json").read_text())["felt_rms_N"]
    assert list(felt["ekf_fc18"]["3Hz"]) == ["rigid"]
    assert felt["ekf_fc18"]["3Hz"]["rigid"] < 0.010  # the 3 Hz target (measured 8.3 mN)
    assert "8.3" in capsys.readouterr().out.split("ekf_fc18")[-1]


@pytest.mark.parametrize("argv", [
    ["pantograph", "transparency", "--out", "OUT", "--hand", "soft"],
    ["pantograph", "transparency", "--out", "OUT", "--hand", ""],
    ["pantograph", "force-feeling", "--out", "OUT", "--hand", "rigid"]])
def test_a_bad_or_inapplicable_hand_option_exits_2_naming_it(argv: list[str],
                                                             tmp_path: Path) -> None:
    out = str(tmp_path / "out")
    run = subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli",
                          *[out if token == "OUT" else token for token in argv]],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 2, run.stderr
    assert "--hand: " in run.stderr or "--hand" in run.stderr.splitlines()[-1], run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / "out").exists()


@pytest.mark.slow
def test_transparency_runs_both_hands_and_reports_them_side_by_side(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """Two methods at 2 Hz: the grasp and the rigid hand in the CSV, summary and table.

    The rigid hand feels more of today's default than the grasp does (measured 15.1 against
    7.0 mN) and about as little of the EKF (2.8 against 1.5 mN).
    """
    monkeypatch.setattr(transparency, "METHODS", ("default", "ekf"))
    monkeypatch.setattr(transparency, "FREQUENCIES_HZ", (2.0,))
    out = tmp_path / "study"
    assert transparency.main(["--out", str(out), "--quick", "--jobs", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    felt = summary["felt_rms_N"]
    assert set(felt) == {"default", "ekf"}
    for method in felt:
        assert set(felt[method]["2Hz"]) == {"grasp_2kN_per_m", "rigid"}
    assert felt["default"]["2Hz"]["rigid"] > 1.5 * felt["default"]["2Hz"]["grasp_2kN_per_m"]
    assert felt["ekf"]["2Hz"]["rigid"] < 0.005 and felt["ekf"]["2Hz"]["grasp_2kN_per_m"] < 0.005
    rows = (out / "transparency.csv").read_text().splitlines()
    assert sum(",rigid," in row for row in rows) == 2
    printed = capsys.readouterr().out
    assert "grasp 2 kN/m | rigid hand" in printed and (out / "felt_force_vs_frequency.png").exists()


@pytest.mark.slow
def test_a_rigid_hand_case_matches_the_summary_figures() -> None:
    """The rigid hand at 0.5 Hz under today's default: 12.1 mN (docs/results.md)."""
    row = transparency.run_case(transparency.Case("default", 0.5, 0.0, hand="rigid"),
                                duration_s=3.0)
    assert row["hand"] == "rigid"
    assert float(row["felt_rms_N"]) == pytest.approx(0.0121, abs=5e-4)  # type: ignore[arg-type]
