"""``haptic-codegen study run --out DIR``: the simulated user study of paper T.

See docs/experiments.md#paper-t.

Writes ``DIR/campaign.json`` (the study's spec: sizes, seed, trial settings, code version),
``DIR/trials.csv`` (one row per trial with a CRC-32, stored as trials finish, so an
interrupted study resumes; another spec is refused unless ``--new``), ``DIR/summary.json``
(F, p and d per measure, pairwise Tukey results, exclusions, the hypotheses H1-H3, and paper
T's printed F/p beside ours) and the figures ``DIR/measures.png`` and ``DIR/learning.png``
(paper T Figs. 12-13 style). ``--jobs N`` local processes (default), ``--workers N`` a Dask
LocalCluster, ``--scheduler tcp://HOST:PORT`` a running Dask cluster; Ctrl-C keeps every
finished trial (exit 130) and the same command resumes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from haptic_codegen.runtime.campaign import cli as campaign_cli
from haptic_codegen.runtime.core import options
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.study.analysis import analyse, save_figures, write_summary
from haptic_codegen.runtime.study.runner import StudyConfig, run_trials
from haptic_codegen.runtime.study.statistics import check_paper_t

__all__ = ["add_arguments", "main", "paper_comparison"]

#: paper T's measures in the order of its printed F tests, by our measure names.
_PAPER_ORDER = ("mean_relative_force", "max_relative_force", "power_effort", "work", "absement")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``study run``."""
    parser.add_argument("action", choices=("run",))
    parser.add_argument("--out", type=options.text, required=True,
                        help="study folder (its results store)")
    parser.add_argument("--subjects", type=options.number("", 1, 10000, strict=False,
                                                          integer=True),
                        default=12, help="subjects per group (paper T: 12)")
    parser.add_argument("--trials", type=options.number("", 1, 1000, strict=False,
                                                        integer=True),
                        default=10, help="trials per subject (paper T: 10)")
    parser.add_argument("--seed", type=options.number("", 0, 2**63 - 1, strict=False,
                                                      integer=True),
                        default=0, help="seed of the simulated subjects and trials")
    campaign_cli.add_arguments(parser, jobs=2)


def paper_comparison(summary: dict[str, object]) -> list[dict[str, object]]:
    """Paper T's printed F (3, 44) and p beside the simulated ones, per measure."""
    measures = summary["measures"]
    rows = []
    for name, (printed, verdict) in zip(_PAPER_ORDER, check_paper_t(), strict=True):
        ours = measures[name]  # type: ignore[index]
        rows.append({"measure": name, "paper_F": float(printed.printed_f),
                     "paper_p": printed.printed_p, "paper_p_consistent_with_F": verdict.consistent,
                     "paper_d": float(printed.printed_d), "simulated_F": ours["f_statistic"],
                     "simulated_p": ours["p_value"],
                     "simulated_df": [ours["df_between"], ours["df_within"]]})
    return rows


def main(arguments: argparse.Namespace) -> int:
    """Entry of ``haptic-codegen study run``: 0, 2 for a refusal (``--flag: ...``), 130."""
    return campaign_cli.run_command(lambda: _run(arguments))


def _run(arguments: argparse.Namespace) -> int:
    from haptic_codegen.runtime.study.trial import TRIAL_SETTINGS, run_trial

    campaign_cli.check_arguments(arguments)
    try:
        config = StudyConfig(subjects=arguments.subjects, trials=arguments.trials,
                             seed=arguments.seed, jobs=max(1, arguments.jobs))
    except ConfigurationError as error:
        print(f"--{error.field}: {error}", file=sys.stderr)
        return campaign_cli.USAGE
    records = run_trials(Path(arguments.out), config, run_trial,
                         show_progress=not arguments.no_progress,
                         executor=lambda: campaign_cli.executor_from(arguments),
                         fresh=arguments.new, settings=TRIAL_SETTINGS)
    summary = analyse(records)
    summary["paper_comparison"] = paper_comparison(summary)
    summary["configuration"] = {"subjects": config.subjects, "trials": config.trials,
                                "seed": config.seed, "groups": list(config.groups),
                                "campaign": "campaign.json"}
    save_figures(records, Path(arguments.out))
    print(write_summary(summary, Path(arguments.out)))
    return 0
