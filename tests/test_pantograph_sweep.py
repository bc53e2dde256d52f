"""The Pantograph settings sweep as a campaign (issue 13): --quick measures what the full sweep
measures within its stated tolerance, and the sweep's folder is a campaign store."""

from __future__ import annotations

from pathlib import Path

import pytest

from haptic_codegen.runtime.campaign.errors import SpecMismatchError
from haptic_codegen.runtime.pantograph import sweep
from haptic_codegen.runtime.pantograph.sweep import (
    FULL_DURATION_S,
    QUICK_DURATION_S,
    QUICK_TOLERANCE_N,
    QUICK_TOLERANCE_RELATIVE,
    SCHEMA,
    Setting,
    evaluate,
)

METRICS = [name for name, kind in SCHEMA.columns if name.endswith("_N")]


@pytest.mark.slow
@pytest.mark.parametrize("law", ["none", "literal"])  # the setting; the largest gap
def test_quick_measures_the_full_sweeps_quantities_within_the_tolerance(law: str) -> None:
    setting = Setting(23.0, 1000.0, law, "corrected", 100_000)
    full, quick = evaluate(setting, FULL_DURATION_S), evaluate(setting, QUICK_DURATION_S)
    assert sorted(quick) == sorted(full) == sorted(name for name, _ in SCHEMA.columns)
    for name in METRICS:
        bound = QUICK_TOLERANCE_N + QUICK_TOLERANCE_RELATIVE * abs(float(full[name]))  # type: ignore[arg-type]
        assert abs(float(quick[name]) - float(full[name])) <= bound, name  # type: ignore[arg-type]
    assert quick["reproduces_claims"] == full["reproduces_claims"]
    if law == "none":  # was 73.7 mN (the 2 Hz error) in the old quick sweep
        assert float(quick["estimate_error_mean_slow_N"]) < 0.007  # type: ignore[arg-type]


def _fake_row(payload: tuple[Setting, float]) -> dict[str, object]:
    setting, duration = payload
    row: dict[str, object] = dict(zip(SCHEMA.key, setting.key, strict=True))
    row |= {name: duration * setting.gain_radps * 1e-4 for name, kind in SCHEMA.columns
            if kind is float and name not in row}
    return row | {"reproduces_claims": setting.law == "inertia"}


def test_the_sweep_folder_is_a_campaign_that_resumes_and_refuses_another_grid(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[object, ...]] = []

    def counting(payload: tuple[Setting, float]) -> dict[str, object]:
        calls.append(payload[0].key)
        return _fake_row(payload)

    monkeypatch.setattr(sweep, "_job", counting)
    rows = sweep.run_sweep(tmp_path, quick=True, jobs=1, show_progress=False)
    assert [row["law"] for row in rows] == ["none", "literal", "inertia"] and len(calls) == 3
    assert sweep.run_sweep(tmp_path, quick=True, jobs=1, show_progress=False) == rows
    assert len(calls) == 3  # nothing re-run
    with pytest.raises(SpecMismatchError, match=r"parameters\.grid: quick -> full"):
        sweep.run_sweep(tmp_path, quick=False, jobs=1, show_progress=False)
    assert (tmp_path / "sweep.csv").read_text().splitlines()[0].endswith(",crc32")
