"""Malformed URDFs and package names at ``haptic-codegen codegen`` (issue 24 item 1): one line
``--urdf: FILE:LINE: ...`` naming the element, the attribute and the value as written, or
``--name: ...`` naming the module it would shadow; exit status 2, no traceback, nothing written.

Each invocation runs the real entry point in this process; a refusal happens before Pinocchio
reads the file and before any symbolic model is built, so the file takes a few seconds (the
one valid URDF is generated without compiling).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import ArgumentRangeError, ConfigurationError
from haptic_codegen.runtime.cli import main

# A 2-joint arm; every value a case replaces is a {placeholder} on a line of its own element.
URDF = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="{com}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="{ixy}" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="fore">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="{origin}" rpy="{rpy}"/>
    <axis xyz="{axis}"/>
    <limit lower="{lower}" upper="1.5" effort="5" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="5" velocity="2"/>
    <mimic joint="shoulder" multiplier="{multiplier}" offset="0"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 0 0"/>
  </joint>
</robot>
"""
VALID = {"com": "0.15 0 0", "mass": "0.5", "ixx": "0.0004", "ixy": "0", "origin": "0 0 0.1",
         "rpy": "0 0 0", "axis": "0 0 1", "lower": "-1.5", "multiplier": "1"}
# The fixed joint's axis "0 0 0" (what URDF exporters write) is unused and accepted.


def _line(placeholder: str) -> int:
    return next(number for number, text in enumerate(URDF.splitlines(), 1)
                if "{" + placeholder + "}" in text)


def _write(folder: Path, **values: str) -> Path:
    path = folder / "arm.urdf"
    path.write_text(URDF.format(**{**VALID, **values}))
    return path


def _codegen(arguments: list[str], out: Path, capsys: pytest.CaptureFixture[str]
             ) -> tuple[int, str]:
    try:
        status = main(["codegen", *arguments, "--out", str(out), "--no-build"])
    except SystemExit as exit_:
        status = exit_.code  # type: ignore[assignment]
    return status, capsys.readouterr().err


# (placeholder, as written, the element and attribute, what the message says)
BAD = [
    ("mass", "nan", "<mass value=", "not finite"),
    ("mass", "inf", "<mass value=", "not finite"),
    ("mass", "-Infinity", "<mass value=", "not finite"),
    ("mass", "heavy", "<mass value=", "not a decimal number"),
    ("mass", "0.5 kg", "<mass value=", "2 values where 1 number is expected"),
    ("mass", "-0.5", "<mass value=", "a negative mass"),
    ("ixx", "nan", "<inertia ixx=", "not finite"),
    ("ixx", "1e400", "<inertia ixx=", "not finite"),  # overflows to inf
    ("ixx", "0,0004", "<inertia ixx=", "not a decimal number"),
    ("ixx", "-0.0004", "<inertia ixx=", "not positive semi-definite"),
    ("ixy", "0.01", "<inertia ixx=", "not positive semi-definite"),
    ("com", "nan 0 0", "<origin xyz=", "not finite"),
    ("origin", "0 0 nan", "<origin xyz=", "not finite"),
    ("origin", "0 0", "<origin xyz=", "2 values where 3 numbers are expected"),
    ("rpy", "0 inf 0", 'rpy="0 inf 0"', "not finite"),
    ("axis", "0 0 0", "<axis xyz=", "zero-length axis"),
    ("axis", "0 0 0.0e0", "<axis xyz=", "zero-length axis"),
    ("axis", "nan 0 1", "<axis xyz=", "not finite"),
    ("axis", "z", "<axis xyz=", "1 value where 3 numbers are expected"),
    ("lower", "-inf", "<limit lower=", "not finite"),
    ("multiplier", "NaN", "<mimic multiplier=", "not finite"),
]


@pytest.mark.parametrize(("placeholder", "written", "key", "problem"), BAD,
                         ids=[f"{p}={w}" for p, w, _, _ in BAD])
def test_bad_numbers_name_the_attribute_the_value_and_the_line(
        placeholder: str, written: str, key: str, problem: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, **{placeholder: written})
    status, error = _codegen(["--urdf", str(path), "--tip", "tool", "--name", "arm",
                              "--mimic", "independent"], tmp_path / "out", capsys)
    assert status == 2, error
    assert error.count("\n") == 1 and "Traceback" not in error, error
    assert error.startswith(f"--urdf: {path}:{_line(placeholder)}: "), error
    owner = "joint 'shoulder'" if placeholder in ("origin", "rpy", "axis", "lower") else (
        "joint 'elbow'" if placeholder == "multiplier" else "link 'upper'")
    assert f"{owner} " in error and key in error and f'"{written}"' in error, error
    assert problem in error and "e.g." in error, error  # the fix
    assert "np.float64" not in error
    assert not (tmp_path / "out").exists()


def test_usable_inertias_that_break_textbook_rules_are_accepted(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Principal moments 0.002, 0.002, 0.005 break the triangle inequality (PR2, ANYmal and
    Allegro ship such tensors) but M(q) stays positive definite; a root link's tensor with a
    negative moment (TIAGo's antennas) is merged into the fixed ground and never used."""
    pytest.importorskip("pinocchio")
    path = _write(tmp_path, ixx="0.005")
    text = path.read_text().replace(
        '<link name="base"/>', '<link name="base"><inertial><mass value="1e-6"/><inertia '
        'ixx="2e-8" ixy="6e-8" ixz="0" iyy="3e-8" iyz="0" izz="9e-8"/></inertial></link>')
    path.write_text(text)
    status, error = _codegen(["--urdf", str(path), "--tip", "tool", "--name", "arm",
                              "--mimic", "independent"], tmp_path / "out", capsys)
    assert status == 0, error


def test_xml_syntax_error_names_the_line(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path)
    lines = path.read_text().splitlines()
    lines[8] = lines[8].replace("</inertial>", "</inertia>")
    path.write_text("\n".join(lines))
    status, error = _codegen(["--urdf", str(path), "--tip", "tool", "--name", "arm"],
                             tmp_path / "out", capsys)
    assert status == 2 and error.startswith(f"--urdf: {path}:9: not well-formed XML: "), error
    assert "mismatched tag" in error


@pytest.mark.parametrize("name", ["os", "json", "sys", "numpy", "casadi", "pinocchio",
                                  "haptic_codegen"])
def test_names_that_shadow_a_module_are_refused(name: str, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path)
    status, error = _codegen(["--urdf", str(path), "--tip", "tool", "--name", name],
                             tmp_path / "out", capsys)
    assert status == 2 and error.startswith("--name: ") and error.count("\n") == 1, error
    module = {"os": "the standard library's module", "json": "the standard library's module",
              "sys": "the standard library's module",
              "haptic_codegen": "the installed package"}.get(name, "the module")  # editable
    assert f"would shadow {module} '{name}'" in error and f"'{name}_device'" in error, error
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["Arm", "_arm", "my-arm", "2arm"])
def test_names_that_are_not_identifiers_are_still_refused(
        name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, error = _codegen(["--urdf", str(_write(tmp_path)), "--tip", "tool", "--name", name],
                             tmp_path / "out", capsys)
    assert status == 2 and error.startswith("--name: ") and "identifier" in error, error


def test_a_plain_folder_of_that_name_is_not_a_module(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """A folder ``arm/`` (the device's meshes, say) on sys.path is a namespace package that
    the generated regular package wins over: not refused."""
    pytest.importorskip("pinocchio")
    (tmp_path / "arm").mkdir()
    monkeypatch.syspath_prepend(str(tmp_path))
    status, error = _codegen(["--urdf", str(_write(tmp_path)), "--tip", "tool", "--name", "arm",
                              "--mimic", "independent"], tmp_path / "out", capsys)
    assert status == 0, error


def test_model_route_refuses_a_shadowing_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "json_model.py").write_text(
        "import numpy as np\n"
        "from haptic_codegen.modeling.devices.model import device_from_dh\n"
        "def device():\n"
        "    link = [0.05, -0.04, 0, 0, 1e-6, 0, 0, 1e-5, 0, 1e-5]\n"
        "    return device_from_dh('json', a=[0.08, 0.07], d=[0, 0], alpha=[0, 0],\n"
        "                          inertial=np.array(link * 2))\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    status, error = _codegen(["--model", "json_model:device"], tmp_path / "out", capsys)
    assert status == 2 and error.startswith("--name: ") and "'json_device'" in error, error


def test_valid_urdf_still_generates_and_can_be_regenerated(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pinocchio")
    path, out = _write(tmp_path), tmp_path / "out"
    arguments = ["--urdf", str(path), "--tip", "tool", "--name", "arm", "--mimic", "independent"]
    for _ in range(2):  # the second run overwrites its own package: not a shadowing module
        status, error = _codegen(arguments, out, capsys)
        assert status == 0, error
    assert (out / "arm" / "__init__.py").is_file() and (out / "arm" / "MANIFEST.json").is_file()
    text = (out / "arm" / "__init__.py").read_text()
    assert "JOINT_NAMES = ('shoulder', 'elbow')" in text


def test_errors_show_numpy_values_as_plain_numbers() -> None:
    error = ConfigurationError("link.inertia", ((np.float64(-1.0), np.float64(0.5)),
                                                np.array([1.0, 2.0]), np.int64(3), "x"),
                               "a positive semi-definite tensor")
    assert str(error) == ("configuration field 'link.inertia' = ((-1.0, 0.5), [1.0, 2.0], 3, "
                          "'x'): expected a positive semi-definite tensor")
    assert str(ConfigurationError("mass", np.float64(np.nan), "finite")).endswith("= nan: "
                                                                                  "expected finite")
    assert "= (1.5,):" in str(ConfigurationError("axis", (np.float64(1.5),), "three"))
    assert "= paddle:" in str(ConfigurationError("--name", "paddle", "x"))
    assert "'rate' = 7.5, expected" in str(ArgumentRangeError("f", "rate", np.float64(7.5), "1"))
