"""The feedback mapping of paper T eqs. 21-24 per call: generated against its numpy reference.

See docs/models.md#operator. One tick of :meth:`FeedbackMapping.update` (the generated
``feedback.n{N}_mapping*`` call, its argument checks and the result's construction) and of
:meth:`FeedbackMapping.update_reference` (the numpy step-by-step path), side by side in one
run on the same 400 noisy held-box wrenches; median over the ticks, best of 3 passes. Also the
raw generated native call alone. Rows: DF (the default), CF with the literal tilt, DF with
given thimble frames, and three robots.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from haptic_codegen.runtime.team.haptics.feedback_config import (
    FeedbackMappingConfig,
    FeedbackType,
    TiltMapping,
)
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping, thimble_rotations

__all__ = ["measure"]

_TIPS = np.array([[0.0, 0.03, 0.0], [0.0, -0.03, 0.0]])


def _scene(robots: int, ticks: int) -> tuple[np.ndarray, list[np.ndarray]]:
    rng = np.random.default_rng(robots)
    if robots == 2:
        positions = np.array([[0.55, 0.05, 0.2], [0.55, -0.05, 0.2]])
    else:
        angles = np.radians([90.0, 210.0, 330.0])
        positions = np.column_stack([0.55 + 0.1 * np.cos(angles), 0.1 * np.sin(angles),
                                     np.full(3, 0.2)])
    inward = -(positions - positions.mean(axis=0)) * 200.0
    weight = np.array([0.0, 0.0, 9.81 / robots])
    base = np.concatenate([np.concatenate([f + weight, np.zeros(3)]) for f in inward])
    return positions, [base + rng.normal(0.0, 0.2, 6 * robots) for _ in range(ticks)]


def _median_us(call: Callable[[np.ndarray], object], wrenches: list[np.ndarray]) -> float:
    best = [math.inf] * len(wrenches)
    for _ in range(3):
        for k, wrench in enumerate(wrenches):
            start = time.perf_counter()
            call(wrench)
            best[k] = min(best[k], time.perf_counter() - start)
    return float(np.median(best)) * 1e6


def _row(label: str, config: FeedbackMappingConfig, given: bool, ticks: int
         ) -> dict[str, object]:
    mapping = FeedbackMapping(config)
    positions, wrenches = _scene(config.robots, ticks)
    frames = thimble_rotations(_TIPS) if given else None
    generated = _median_us(lambda h: mapping.update(h, positions, _TIPS, frames), wrenches)
    reference = _median_us(lambda h: mapping.update_reference(h, positions, _TIPS, frames),
                           wrenches)
    native = mapping._generated
    assert native is not None
    identity, settings = np.eye(6 * config.robots), native._settings
    if frames is not None:
        stacked = frames.reshape(6, 3)
        raw = _median_us(lambda h: native._given(h, positions, _TIPS, stacked, identity,
                                                 settings), wrenches)
    else:
        raw = _median_us(lambda h: native._default(h, positions, _TIPS, native._along,
                                                   identity, settings), wrenches)
    return {"case": label, "generated_us": generated, "reference_us": reference,
            "speedup": reference / generated, "raw_native_us": raw}


def measure(ticks: int = 400) -> list[dict[str, object]]:
    """Rows (case, generated us, numpy reference us, ratio, raw native call us)."""
    cases = [("DF, default frames (the default)", FeedbackMappingConfig(), False),
             ("CF, literal tilt", FeedbackMappingConfig(feedback_type=FeedbackType.CF,
                                                       tilt_mapping=TiltMapping.LITERAL), False),
             ("DF, thimble frames given", FeedbackMappingConfig(), True),
             ("DF, three robots", FeedbackMappingConfig(robots=3), False)]
    return [_row(label, config, given, ticks) for label, config, given in cases]


if __name__ == "__main__":
    print("| feedback mapping (paper T eqs. 21-24) | generated | numpy reference | speed-up "
          "| raw native call |")
    print("|---|---:|---:|---:|---:|")
    for row in measure():
        print(f"| {row['case']} | {float(row['generated_us']):.1f} us | "  # type: ignore[arg-type]
              f"{float(row['reference_us']):.1f} us | {float(row['speedup']):.1f}x | "  # type: ignore[arg-type]
              f"{float(row['raw_native_us']):.1f} us |")  # type: ignore[arg-type]
