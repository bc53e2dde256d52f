"""Statistics and figures of a simulated study (paper T section V-D, Figs. 12-13).

See docs/experiments.md#paper-t.

Excluded trials (lost tracking, fingers closed before lifting, dropped) are counted and left
out; each subject's valid trials are averaged; the 4 groups' subject means go to a one-way
ANOVA (F(3, 44) for 12 subjects per group), Tukey-Kramer and Cohen's d
(:mod:`haptic_codegen.runtime.study.statistics`). The hypotheses of paper T: H1 feedback lowers the
grip
force (mean and max relative force), H2 feedback lowers the effort (power, work), H3 feedback
improves the placement (absement). A hypothesis is supported by a feedback group when the
ANOVA is significant and the group's Tukey pair with NF is significant in the hypothesised
direction for every measure of the hypothesis.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from haptic_codegen.runtime.core.figures import save_figure
from haptic_codegen.runtime.study.runner import GROUPS, MEASURE_COLUMNS, TrialRecord
from haptic_codegen.runtime.study.statistics import analyse_measure, group_subject_means

__all__ = ["HYPOTHESES", "analyse", "save_figures", "write_summary"]

#: Measures of each hypothesis of paper T, and the direction feedback should move them.
HYPOTHESES: dict[str, tuple[tuple[str, ...], str]] = {
    "H1": (("mean_relative_force", "max_relative_force"), "feedback lowers the grip force"),
    "H2": (("power_effort", "work"), "feedback lowers the effort"),
    "H3": (("absement",), "feedback lowers the absement (better placement)"),
}


def analyse(records: list[TrialRecord], groups: tuple[str, ...] = GROUPS) -> dict[str, object]:
    """ANOVA, post hoc and effect sizes per measure; exclusions; hypothesis verdicts.

    Args:
        records: All trials of the study.
        groups: Feedback groups in order.

    Returns:
        A JSON-serialisable summary.
    """
    valid = [record for record in records if not record.excluded]
    exclusions = Counter(record.excluded for record in records if record.excluded)
    measures: dict[str, dict[str, object]] = {}
    for measure, column in MEASURE_COLUMNS.items():
        values = np.array([getattr(record, column) for record in valid])
        subjects = [f"{record.group}-{record.subject}" for record in valid]
        group_of = [record.group for record in valid]
        per_group = group_subject_means(values, subjects, group_of, groups)
        result = analyse_measure(measure, per_group)
        entry = asdict(result)
        entry["column"] = column
        measures[measure] = entry
    verdicts = {}
    for name, (names, claim) in HYPOTHESES.items():
        supporting = [group for group in groups if group != "NF"
                      and all(_significantly_below_nf(measures[m], group) for m in names)]
        verdicts[name] = {"claim": claim, "measures": names, "supported_by": supporting,
                          "supported": bool(supporting)}
    return {"trials": len(records), "valid_trials": len(valid),
            "excluded": dict(exclusions), "measures": measures, "hypotheses": verdicts}


def _significantly_below_nf(entry: dict[str, object], group: str) -> bool:
    """ANOVA p < 0.05 and the Tukey pair (NF, group) significant with group's mean lower."""
    if not float(entry["p_value"]) < 0.05:  # type: ignore[arg-type]
        return False
    for pair in entry["pairwise"]:  # type: ignore[attr-defined]
        if {pair["first"], pair["second"]} == {"NF", group}:
            below = (pair["mean_difference"] > 0) == (pair["first"] == "NF")
            return bool(pair["p_value"] < 0.05 and below)
    return False


def write_summary(summary: dict[str, object], out: Path) -> Path:
    """``out/summary.json``."""
    path = out / "summary.json"
    path.write_text(json.dumps(summary, indent=2, sort_keys=True, default=float) + "\n")
    return path


def save_figures(records: list[TrialRecord], out: Path, groups: tuple[str, ...] = GROUPS
                 ) -> list[Path]:
    """Figures of the study: ``measures.png`` and ``learning.png``.

    Box plots of the subject means per group (paper T Fig. 12) and the learning curve of the
    mean relative force over trials (Fig. 13 style).
    """
    valid = [record for record in records if not record.excluded]
    figure, axes = plt.subplots(1, len(MEASURE_COLUMNS), figsize=(3.2 * len(MEASURE_COLUMNS), 3.6))
    for axis, (measure, column) in zip(axes, MEASURE_COLUMNS.items(), strict=True):
        per_group = group_subject_means(
            np.array([getattr(r, column) for r in valid]),
            [f"{r.group}-{r.subject}" for r in valid], [r.group for r in valid], groups)
        axis.boxplot([per_group[g] for g in groups], tick_labels=list(groups))
        axis.set_title(measure.replace("_", " "), fontsize=9)
        unit = column.removeprefix(f"{measure}_").replace("_", " ")  # absement_m_s -> "m s"
        axis.set_ylabel(f"{measure.replace('_', ' ')} [{unit}]", fontsize=8)
    figure.suptitle("Subject means per feedback group (cf. paper T Fig. 12)")
    paths = [save_figure(figure, out / "measures.png")]
    figure, axis = plt.subplots(figsize=(6, 3.6))
    for group in groups:
        trials = sorted({r.trial for r in valid if r.group == group})
        means = [np.mean([r.mean_relative_force_N for r in valid
                          if r.group == group and r.trial == t]) for t in trials]
        axis.plot(np.array(trials) + 1, means, marker="o", label=group)
    axis.set(xlabel="trial", ylabel="mean relative force [N]",
             title="Learning across trials (cf. paper T Fig. 13)")
    axis.xaxis.set_major_locator(MaxNLocator(integer=True))  # trials are counted
    axis.legend()
    paths.append(save_figure(figure, out / "learning.png"))
    return paths
