"""Identification in the runtime (docs/identification.md): excitation, files, CLI, recovery.

Fast: the excitation's closed-form derivatives against finite differences and its limits, the
parameter file's round trip and refusals, the CLI's refusals (exit 2, one line), the
simulated device's ``plant_parameters`` (the same vector changes nothing; another changes the
motion). Slow: a device perturbed by 15-30 % identified from quantised data (100k CPR
encoders, 16-bit DAC) recovers its base parameters to < 1 %, and the EKF rendering with the
identified model feels less than with the nominal one.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.layouts import PANTOGRAPH_PARAMETERS as PARAMETERS
from haptic_codegen.generated.native import pantograph, pantograph_identification
from haptic_codegen.runtime.cli import main
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.core.parameter_file import read_parameter_file, write_parameter_file
from haptic_codegen.runtime.device.hardware.hand import Sinusoid
from haptic_codegen.runtime.identification.excitation import (
    WORKSPACE_M,
    FourierTrajectory,
    design_excitation,
    excitation_cost,
)
from haptic_codegen.runtime.identification.fit import identify
from haptic_codegen.runtime.identification.study import (
    excitation_config,
    perturbed_parameters,
)
from haptic_codegen.runtime.identification.tracking import track_excitation
from haptic_codegen.runtime.pantograph.simulation import SimulationConfig, simulate

NOMINAL = pantograph.DEFAULT_PARAMETERS.copy()
TRAJECTORY = FourierTrajectory(0.5, (0.7, 2.4), ((0.3, -0.2, 0.1), (0.2, 0.1, -0.15)),
                               ((-0.1, 0.2, 0.05), (0.25, -0.1, 0.1)))


def test_fourier_derivatives_match_finite_differences() -> None:
    time = np.linspace(0.0, 2.0, 9)
    step = 1e-6
    theta, rate, acceleration = TRAJECTORY.evaluate(time)
    later, earlier = TRAJECTORY.evaluate(time + step), TRAJECTORY.evaluate(time - step)
    assert np.allclose((later[0] - earlier[0]) / (2 * step), rate, rtol=1e-7, atol=1e-7)
    assert np.allclose((later[1] - earlier[1]) / (2 * step), acceleration, rtol=1e-6,
                       atol=1e-6)
    assert np.allclose(TRAJECTORY.evaluate(time + TRAJECTORY.period_s)[0], theta, atol=1e-12)


def test_designed_excitation_stays_inside_the_workspace_and_torque_limit() -> None:
    limit = 0.5 * 16.1e-3 * 1.5
    trajectory = design_excitation(NOMINAL, limit, iterations=200)
    condition, violation = excitation_cost(trajectory, NOMINAL, limit)
    assert violation == 0.0 and 10**condition < 200
    theta, rate, acceleration = trajectory.evaluate(np.linspace(0, trajectory.period_s, 400))
    beta = pantograph_identification.base_parameters(NOMINAL)
    for k in range(len(theta)):
        x, y = pantograph.forward_kinematics(theta[k], NOMINAL)
        assert WORKSPACE_M[0] < x < WORKSPACE_M[1] and WORKSPACE_M[2] < y < WORKSPACE_M[3]
        torque = pantograph_identification.regressor(theta[k], rate[k], acceleration[k],
                                                     NOMINAL) @ beta
        assert np.max(np.abs(torque)) < 1.05 * limit  # between the design's samples


def test_parameter_file_round_trip_and_refusals(tmp_path: Path) -> None:
    path = write_parameter_file(tmp_path / "p.json", "pantograph", PARAMETERS, NOMINAL,
                                {"note": 1})
    assert np.array_equal(read_parameter_file(path, "pantograph", PARAMETERS), NOMINAL)
    with pytest.raises(ConfigurationError, match="for system 'lwr4'"):
        read_parameter_file(path, "lwr4", PARAMETERS)
    document = json.loads(path.read_text())
    document["parameters"]["m2"] = -1.0
    path.write_text(json.dumps(document))
    with pytest.raises(ConfigurationError, match="'m2'"):
        read_parameter_file(path, "pantograph", PARAMETERS)
    del document["parameters"]["Ic3"]
    path.write_text(json.dumps(document))
    with pytest.raises(ConfigurationError, match="missing \\['Ic3'\\]"):
        read_parameter_file(path, "pantograph", PARAMETERS)
    with pytest.raises(ConfigurationError, match="readable JSON"):
        read_parameter_file(tmp_path / "none.json", "pantograph", PARAMETERS)


@pytest.mark.parametrize(("argv", "flag"), [
    (["identify", "robot", "--log", "x.npz", "--out", "p.json"], "PACKAGE"),
    (["identify", "pantograph", "--log", "missing.npz", "--out", "p.json"], "--log"),
    (["identify", "pantograph", "--log", "x.npz", "--out", "p.json", "--cutoff", "-1"],
     "--cutoff"),
    (["identify", "pantograph", "--log", "x.npz", "--out", "p.json", "--parameters",
      "missing.json"], "--parameters"),
    (["pantograph", "transparency", "--out", "o", "--parameters", "missing.json"],
     "--parameters"),
    (["pantograph", "force-feeling", "--out", "o", "--parameters", "p.json"], "--parameters"),
    (["identification", "study", "--out", "o", "--plant-parameters", "p.json"],
     "--plant-parameters"),
])
def test_cli_refuses_with_the_flag(argv: list[str], flag: str, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str],
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    last = error.strip().splitlines()[-1]  # argparse's "argument --flag:" or our "--flag:"
    assert (f"error: {flag}:" in last or f"error: argument {flag}:" in last)
    assert "Traceback" not in error


def test_plant_parameters_move_only_the_device() -> None:
    base = SimulationConfig(duration_s=0.2, hand_trajectory=Sinusoid(
        np.array([-0.0125, 0.080]), np.array([0.02, 0.0]), 2.0),
        force_reference=lambda _t, _e: np.array([0.05, 0.0]))
    same = replace(base, plant_parameters=base.parameters)
    other = replace(base, plant_parameters=tuple(perturbed_parameters(NOMINAL, 3).tolist()))
    runs = [simulate(config).log for config in (base, same, other)]
    assert np.array_equal(runs[0]["felt_force"], runs[1]["felt_force"])
    assert np.max(np.abs(runs[0]["felt_force"] - runs[2]["felt_force"])) > 1e-3
    with pytest.raises(ConfigurationError, match="'Ic2'"):
        replace(base, plant_parameters=tuple(np.where(np.arange(18) == 14, -1.0, NOMINAL)))


def test_perturbation_is_15_to_30_percent_and_seeded() -> None:
    true = perturbed_parameters(NOMINAL, 27)
    assert np.array_equal(true, perturbed_parameters(NOMINAL, 27))
    change = np.abs(true / NOMINAL - 1.0)
    inertial = [PARAMETERS.index(name) for name in PARAMETERS.names if name[0] != "l"]
    assert np.all((change[inertial] >= 0.15) & (change[inertial] <= 0.30))
    assert np.all(change[[PARAMETERS.index(f"l{i}") for i in range(1, 6)]] == 0.0)


@pytest.mark.slow
def test_identification_recovers_a_perturbed_device_and_the_felt_force() -> None:
    from haptic_codegen.runtime.identification.study import felt_force_rms

    true = perturbed_parameters(NOMINAL, 27)
    config = excitation_config(NOMINAL, true)
    trajectory = design_excitation(NOMINAL, 0.5 * 16.1e-3 * 1.5)
    log = track_excitation(config, trajectory, periods=2)
    assert log.metadata["clipped_ticks"] == 0
    result = identify(log, NOMINAL)
    reference = pantograph_identification.base_parameters(true)
    nominal_error = np.abs(pantograph_identification.base_parameters(NOMINAL) / reference - 1)
    error = np.abs(result.consistent / reference - 1)
    assert np.max(nominal_error) > 0.15  # the device is off by more than 15 % somewhere
    assert np.max(error) < 0.01  # measured 0.2 % (docs/results.md)
    assert np.all(np.abs(result.least_squares - reference) < 5 * result.standard_errors
                  + 1e-3 * np.abs(reference))
    assert result.residual_rms_nm < 0.01 * result.torque_rms_nm
    PARAMETERS.validate(result.parameters)
    for frequency, target in ((2.0, 0.005), (3.0, 0.010)):
        before = felt_force_rms("ekf_fc18", NOMINAL, true, frequency, "grasp")
        after = felt_force_rms("ekf_fc18", result.parameters, true, frequency, "grasp")
        assert after < before and after < target


def test_a_log_at_rest_is_refused() -> None:
    from haptic_codegen.runtime.core.log import RunLog

    log = RunLog(2000)
    for name, unit, width in (("time", "s", 1), ("theta_measured", "rad", 2),
                              ("motor_current", "A", 2)):
        log.add(name, unit, width)
    log["time"][:] = np.arange(2000) * 1e-3
    log["theta_measured"][:] = pantograph.inverse_kinematics(np.array([-0.0125, 0.08]), NOMINAL)
    log.metadata["torque_constant_nm_per_a"] = 16.1e-3
    with pytest.raises(ConfigurationError, match="excites every base parameter"):
        identify(log, NOMINAL)
    del log.metadata["torque_constant_nm_per_a"]
    with pytest.raises(ConfigurationError, match="K_t"):
        identify(log, NOMINAL)
