"""The N = 2 team and the pick-and-place stay what they were, to the rounding of the CPU.

See docs/experiments.md#paper-t.

The stored logs in ``tests/data`` were written by :func:`references.held_box_run` and
:func:`references.pick_and_place_run` at commit 438eef7, before the team was generalised to
N robots, the hand rotation was added to the command mapping and the joint servo was given
the LWR 4+ joint-impedance law as an option. The pick-and-place log was re-recorded once
since, on purpose, when the loop's operator side changed: eq. 23's default share (each
finger feels the force its own pad carries), the thimble QP solved in C and the
safety-margin operator model (docs/deviations.md, docs/models.md#operator); the held-box log
is the original. Regenerate only on a deliberate change of the N = 2 model, saying so in the
commit (``python tests/references.py record``, then ``spread``).

The logs were recorded on one CPU. On another, the BLAS kernel and numpy's SIMD loops round
differently and the closed loop carries the difference along, so each column is compared
with its own tolerance: ten times the largest difference measured when the runs were
repeated under OpenBLAS's Haswell, SkylakeX, Zen and Prescott kernels and with numpy's SIMD
dispatch limited to its baseline (``tests/data/reference_spread.json``, written by
``python tests/references.py spread``). Measured on an x86-64 AMD EPYC (default kernel
SkylakeX): the held box differs by at most 2.0e-11 (Prescott's kernel; 1.5e-11 under
Haswell and Zen, 0 under SkylakeX and the baseline SIMD loops), the pick-and-place by at most
the figures in that file. A 1e-6 relative change of one physical parameter (the box mass)
moves the held-box log by orders of magnitude more, and is caught
(:func:`test_a_one_ppm_heavier_box_fails_the_comparison`).
"""

from __future__ import annotations

import pytest
from references import (
    REFERENCES,
    SMALLEST_SCALE,
    SPREAD_FACTOR,
    Tolerances,
    held_box_run,
    scale,
    violations,
)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_the_run_equals_the_stored_log_within_the_measured_spread(name: str) -> None:
    reference = REFERENCES[name]
    stored = reference.stored()
    produced = reference.run()
    assert sorted(produced) == sorted(stored)
    assert violations(produced, stored, Tolerances.of(name)) == {}


def test_the_tolerances_are_a_small_multiple_of_a_measured_spread() -> None:
    """Every column's tolerance comes from the spread file, none is zero, none is loose."""
    for name, reference in REFERENCES.items():
        tolerances, stored = Tolerances.of(name), reference.stored()
        assert sorted(tolerances.absolute) == sorted(stored)
        for column, tolerance in tolerances.absolute.items():
            size = scale(stored[column])
            assert tolerance >= SPREAD_FACTOR * tolerances.measured[column], column
            # Rounding-level: at most 1e-7 of the column's scale (the spread is ~1e-11 of it).
            assert tolerance <= 1e-7 * max(size, SMALLEST_SCALE), (name, column, tolerance, size)


@pytest.mark.slow
def test_a_one_ppm_heavier_box_fails_the_comparison() -> None:
    """The tolerances are not so loose that a real change passes: box mass x (1 + 1e-6)."""
    stored = REFERENCES["held_box"].stored()
    failed = violations(held_box_run(box_mass_kg=1.0 + 1e-6), stored, Tolerances.of("held_box"))
    assert {"box_position", "box_velocity", "pad_normal_force", "joint_positions",
            "joint_torques"} <= set(failed), failed
    # Each failing column misses by far more than its tolerance, not by a hair.
    worst = max(difference / tolerance for difference, tolerance in failed.values())
    assert worst > 100.0, failed
