"""The walk-through of docs/devices.md, end to end: a 3-DoF serial arm from a URDF and its
hardware description -> codegen -> check -> ``device simulate --experiment transparency``,
run as written in a folder outside the repository, and the claims the page makes of its
table."""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY

PAGE = REPOSITORY / "docs" / "devices.md"


def _commands() -> list[list[str]]:
    section = PAGE.read_text().split("## Walk-through", 1)[1].split("\n## ", 1)[0]
    block = re.findall(r"```sh\n(.*?)```", section, flags=re.S)[0]
    return [line.split()[1:] for line in block.strip().splitlines()]


@pytest.mark.slow
def test_walkthrough_runs_and_its_table_holds(tmp_path: Path) -> None:
    (tmp_path / "devices").mkdir()
    for name in ("arm3.toml", "arm3.urdf"):
        shutil.copy(REPOSITORY / "devices" / name, tmp_path / "devices" / name)
    commands = _commands()
    assert [command[0] for command in commands] == ["codegen", "check", "device"]
    for command in commands:
        done = subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", *command],
                              cwd=tmp_path, capture_output=True, text=True, timeout=1200,
                              check=False)
        assert done.returncode == 0, (command, done.stdout[-2000:], done.stderr[-2000:])
    out = tmp_path / "out" / "arm3"
    assert (out / "felt_force_vs_frequency.png").is_file()
    with (out / "transparency.csv").open() as handle:
        rows = {(row["method"], row["case"], row["frequency_hz_or_metric"]):
                float(row["value_SI"]) for row in csv.DictReader(handle)}
    for hand in ("grasp", "rigid"):  # the EKF within 5 mN at 2 Hz with both hands
        assert rows[("ekf", hand, "2")] < 0.005
        assert rows[("ekf", hand, "2")] < rows[("default", hand, "2")]
    assert rows[("ekf", "clamp", "stable")] == 1.0 and rows[("none", "clamp", "stable")] == 1.0
    assert rows[("default", "clamp", "stable")] == 0.0  # the DOBC diverges on the clamp
    # the rigid hand feels the default DOBC's quantisation noise: worse than no compensation
    assert rows[("default", "rigid", "0.5")] > rows[("none", "rigid", "0.5")]
    assert rows[("default", "grasp", "2")] < 0.1 * rows[("none", "grasp", "2")]
