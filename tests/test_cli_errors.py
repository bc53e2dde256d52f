"""Invalid command lines: exit status 2, the flag named, no traceback (issue 15's list and more).

Each invocation runs the real entry point in this process; a refusal must happen before any
simulation starts, so the whole file takes a few seconds.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from haptic_codegen.runtime.cli import main


def _refuse(argv: list[str], flag: str, capsys: pytest.CaptureFixture[str]) -> str:
    try:
        status = main(argv)
    except SystemExit as exit_:
        status = exit_.code  # type: ignore[assignment]
    error = capsys.readouterr().err
    assert status == 2, (argv, status, error)
    assert flag in error, (argv, error)
    assert "Traceback" not in error
    return error


PANTOGRAPH = ["pantograph", "force-feeling", "--out", "OUT"]
TEAM = ["team", "coop-rotation", "--out", "OUT"]
STUDY = ["study", "run", "--out", "OUT"]
POWER = ["study", "power", "--out", "OUT", "--calibration", "/nonexistent"]

INVALID = [
    # values out of range or not numbers, at parse time
    ([*PANTOGRAPH, "--gain", "1e6"], "--gain"),
    ([*PANTOGRAPH, "--gain", "-3"], "--gain"),
    ([*PANTOGRAPH, "--gain", "abc"], "--gain"),
    ([*PANTOGRAPH, "--gain", "nan"], "--gain"),
    ([*PANTOGRAPH, "--rate", "7"], "--rate"),
    ([*PANTOGRAPH, "--rate", "0"], "--rate"),
    ([*PANTOGRAPH, "--rate", "inf"], "--rate"),
    ([*PANTOGRAPH, "--plant-step", "0"], "--plant-step"),
    ([*PANTOGRAPH, "--plant-step", "1e-9"], "--plant-step"),
    ([*PANTOGRAPH, "--hand-frequency", "0"], "--hand-frequency"),
    ([*PANTOGRAPH, "--hand-frequency", "1e3"], "--hand-frequency"),
    ([*PANTOGRAPH, "--velocity-cutoff", "-1"], "--velocity-cutoff"),
    ([*PANTOGRAPH, "--acceleration-cutoff", "1e6"], "--acceleration-cutoff"),
    ([*PANTOGRAPH, "--law", "magic"], "--law"),
    ([*PANTOGRAPH, "--observer", "oracle"], "--observer"),
    (["pantograph", "force-generation", "--out", "OUT", "--seed", "-5"], "--seed"),
    (["pantograph", "force-generation", "--out", "OUT", "--sensor-noise", "-0.1"],
     "--sensor-noise"),
    # relations between options, reported under the flag that set the field
    ([*PANTOGRAPH, "--gain", "4000"], "--gain"),
    ([*PANTOGRAPH, "--acceleration-cutoff", "600"], "--acceleration-cutoff"),
    ([*PANTOGRAPH, "--velocity-cutoff", "500"], "--velocity-cutoff"),
    ([*PANTOGRAPH, "--plant-step", "3e-5"], "--plant-step"),
    # options that do not apply to the chosen experiment
    ([*PANTOGRAPH, "--quick"], "--quick"),
    ([*PANTOGRAPH, "--sensor-noise", "0.01"], "--sensor-noise"),
    ([*PANTOGRAPH, "--jobs", "2"], "--jobs"),
    (["pantograph", "sweep", "--out", "OUT", "--law", "none"], "--law"),
    (["pantograph", "transparency", "--out", "OUT", "--law", "inertia"], "--law"),
    (["pantograph", "transparency", "--out", "OUT", "--jobs", "0"], "--jobs"),
    (["pantograph", "sweep", "--out", "OUT", "--gain", "20"], "--gain"),
    (["pantograph", "observer", "--out", "OUT", "--hand-frequency", "3"], "--hand-frequency"),
    ([*TEAM, "--feedback", "CF"], "--feedback"),
    (["team", "pick-and-place", "--out", "OUT", "--duration", "3"], "--duration"),
    (["team", "three-arm-carry", "--out", "OUT", "--duration", "3"], "--duration"),
    (["team", "three-arm-carry", "--out", "OUT", "--feedback", "NF"], "--feedback"),
    ([*TEAM, "--place-yaw", "0.3"], "--place-yaw"),
    (["team", "pick-and-place", "--out", "OUT", "--place-yaw", "2"], "--place-yaw"),
    ([*TEAM, "--servo-law", "torque"], "--servo-law"),
    ([*TEAM, "--backend", "rk4"], "--backend"),
    # what the default generated backend cannot run asks for --backend numpy
    ([*TEAM, "--servo-law", "lwr_joint_impedance"], "--backend numpy"),
    ([*TEAM, "--plant-step", "1e-4"], "--backend numpy"),
    # the team's ranges
    ([*TEAM, "--duration", "1e9"], "--duration"),
    ([*TEAM, "--duration", "0"], "--duration"),
    ([*TEAM, "--torque-noise", "1e3"], "--torque-noise"),
    ([*TEAM, "--servo-bandwidth", "1e6"], "--servo-bandwidth"),
    ([*TEAM, "--plant-step", "1e-9"], "--plant-step"),
    ([*TEAM, "--plant-step", "3e-4"], "--plant-step"),
    ([*TEAM, "--seed", "-5"], "--seed"),
    ([*TEAM, "--seed", "1.5"], "--seed"),
    # the study and its campaign
    ([*STUDY, "--subjects", "0"], "--subjects"),
    ([*STUDY, "--trials", "2.5"], "--trials"),
    ([*STUDY, "--seed", "-1"], "--seed"),
    ([*STUDY, "--jobs", "0"], "--jobs"),
    ([*STUDY, "--workers", "0"], "--workers"),
    ([*STUDY, "--scheduler", "foo"], "--scheduler"),
    ([*STUDY, "--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "--workers"),
    # study calibrate and study power (issue 16)
    ([*POWER, "--subjects-per-group", "1..5"], "--subjects-per-group"),
    ([*POWER, "--subjects-per-group", "30..4"], "--subjects-per-group"),
    ([*POWER, "--subjects-per-group", "4-30"], "--subjects-per-group"),
    ([*POWER, "--effect", "-1"], "--effect"),
    ([*POWER, "--effect", "nan"], "--effect"),
    ([*POWER, "--replicates", "0"], "--replicates"),
    ([*POWER, "--step", "0"], "--step"),
    ([*POWER, "--measure", "speed"], "--measure"),
    ([*POWER, "--jobs", "0"], "--jobs"),
    ([*POWER, "--bank", "somewhere"], "--bank"),
    (["study", "power", "--out", "OUT"], "--calibration"),
    (["study", "calibrate", "--out", "OUT"], "--bank"),
    (["study", "calibrate", "--out", "OUT", "--bank", "/nonexistent"], "--bank"),
    (["study", "calibrate", "--out", "OUT", "--bank", "B", "--pool-subjects", "3"],
     "--pool-subjects"),
    (["study", "calibrate", "--out", "OUT", "--bank", "B", "--measure", "work"], "--measure"),
    ([*STUDY, "--measure", "work"], "--measure"),
    ([*STUDY, "--calibration", "/nonexistent"], "--calibration"),
    # the fault campaign
    (["faults", "--out", "OUT", "--system", "drone"], "--system"),
    # empty output folders
    (["pantograph", "observer", "--out", ""], "--out"),
    (["team", "coop-rotation", "--out", " "], "--out"),
]


@pytest.mark.parametrize(("argv", "flag"), INVALID,
                         ids=[" ".join(argv[:2] + argv[4:]) for argv, _ in INVALID])
def test_invalid_options_exit_2_naming_the_flag(
        argv: list[str], flag: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "out")
    _refuse([out if token == "OUT" else token for token in argv], flag, capsys)
    assert not (tmp_path / "out").exists() or flag == "--system"  # nothing was written


def test_out_on_a_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "a_file"
    target.write_text("x")
    _refuse(["pantograph", "observer", "--out", str(target)], "--out", capsys)
    _refuse(["team", "coop-rotation", "--out", "/dev/null"], "--out", capsys)


def test_out_where_nothing_can_be_written_is_refused(
        capsys: pytest.CaptureFixture[str]) -> None:
    """/proc refuses new folders even to root (a read-only folder would not stop root)."""
    _refuse(["pantograph", "observer", "--out", "/proc/haptic-codegen-out"], "--out", capsys)


def test_out_below_a_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A path that cannot be created (its parent is a file) gets one line, not an OSError."""
    parent = tmp_path / "file"
    parent.write_text("x")
    _refuse(["pantograph", "observer", "--out", str(parent / "out")], "--out", capsys)


def test_a_folder_with_foreign_files_is_refused(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    error = _refuse(["pantograph", "observer", "--out", str(tmp_path)], "--out", capsys)
    assert "files not written by us" in error
    assert (tmp_path / "notes.txt").read_text() == "mine"  # never overwritten


def test_another_experiments_output_is_never_mixed_in(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from haptic_codegen.runtime.core.options import MARKER

    (tmp_path / MARKER).write_text('{"command": "pantograph force-feeling"}\n')
    (tmp_path / "summary.json").write_text("{}")
    error = _refuse(["pantograph", "observer", "--out", str(tmp_path), "--overwrite"], "--out",
                    capsys)
    assert "pantograph force-feeling" in error
    error = _refuse(["pantograph", "force-feeling", "--out", str(tmp_path)], "--out", capsys)
    assert "--overwrite" in error
