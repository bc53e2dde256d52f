"""The N = 2 team and the pick-and-place stay bit for bit what they were.

See docs/experiments.md#paper-t.

The stored logs in ``tests/data`` were written by :func:`held_box_run` and
:func:`pick_and_place_run` at commit 438eef7, before the team was generalised to N robots,
the hand rotation was added to the command mapping and the joint servo was given the LWR 4+
joint-impedance law as an option. The pick-and-place log was re-recorded once since, on
purpose, when the loop's operator side changed: eq. 23's default share (each finger feels
the force its own pad carries), the thimble QP solved in C and the safety-margin operator
model (docs/deviations.md, docs/models.md#operator); the held-box log is the original.
Every column must be equal exactly (``==``, not a
tolerance): the N = 2 defaults of the numpy reference (``backend="numpy"``, chosen explicitly
here; the default generated backend is compared with it in tests/test_team_loop.py) must run
the same floating-point operations as before. Regenerate only on a deliberate change of the
N = 2 model, saying so in the commit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.core.log import RunLog
from haptic_codegen.runtime.team.pick_and_place import pick_and_place
from haptic_codegen.runtime.team.simulation import TeamSimulationConfig, simulate

DATA = Path(__file__).parent / "data"
#: Columns of the pick-and-place log that are stored (every 10th row).
PICK_AND_PLACE_COLUMNS = ("coop_velocity", "coop_velocity_desired",
                          "coop_angular_velocity_desired", "box_position", "grip_force",
                          "thimble_force_index", "joint_positions", "fingertips")


def _command(time: float) -> tuple[np.ndarray, np.ndarray]:
    """Cooperative translation and rotation and a relative oscillation [m/s | rad/s]."""
    v_c = np.zeros(6)
    v_c[1] = 0.05 * math.sin(2.0 * math.pi * time)
    v_c[5] = -0.07 * math.sin(2.0 * math.pi * time / 0.6)
    v_r = np.zeros(6)
    v_r[1] = 0.01 * math.sin(2.0 * math.pi * time / 0.3)
    return v_c, v_r


def held_box_run() -> RunLog:
    """0.3 s of the held box (24 N grip) under :func:`_command`, seed 3, 50 ms settling."""
    config = TeamSimulationConfig(duration_s=0.3, command=_command,
                                  box_position_m=(0.0, 0.0, 0.305), pad_gap_m=-24.0 / 2.0e4,
                                  grip_force_n=24.0, held=True, settle_s=0.05, seed=3,
                                  backend="numpy")
    return simulate(config).log


def pick_and_place_run() -> RunLog:
    """Experiment (iv) with DF feedback and the default (N = 2) team, numpy reference."""
    base = TeamSimulationConfig(duration_s=1.0, backend="numpy")
    return pick_and_place(base, feedback="DF").logs["pick_and_place"]


def test_two_arm_closed_loop_is_bit_identical_to_the_stored_log() -> None:
    reference = np.load(DATA / "team_n2_reference.npz")
    log = held_box_run()
    assert sorted(reference.files) == sorted(log.names())
    for name in reference.files:
        np.testing.assert_array_equal(log[name], reference[name], err_msg=name)


def test_pick_and_place_is_bit_identical_to_the_stored_log() -> None:
    reference = np.load(DATA / "pick_and_place_df_reference.npz")
    log = pick_and_place_run()
    assert len(log["time"]) == int(reference["rows"])
    for name in PICK_AND_PLACE_COLUMNS:
        np.testing.assert_array_equal(log[name][::10], reference[name], err_msg=name)
