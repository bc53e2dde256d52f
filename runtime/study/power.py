"""Power analysis of paper T's study design (docs/experiments.md#power).

The power of the one-way ANOVA (and of each Tukey-Kramer pair) at n subjects per group is
the fraction of simulated studies in which it is significant at alpha = 0.05. A simulated
study is :func:`~haptic_codegen.runtime.study.synthetic.simulate_study` (subjects drawn from
the calibrated population, the measure model of
:mod:`haptic_codegen.runtime.study.measure_model` in place of the physics); the replicates run
as jobs of a campaign (:mod:`haptic_codegen.runtime.campaign`, keyed (n, block), so an
interrupted analysis resumes and runs on the local processes or a Dask cluster). The Monte
Carlo error of an estimate p from R replicates is sqrt(p (1 - p) / R).

:func:`analytic_anova_power` is the exact power for normal groups with a common standard
deviation (the noncentral F of ``scipy.stats.ncf``, noncentrality n sum (mu_g - mu)^2 /
sigma^2): the check of the Monte Carlo machinery (tests/test_study_planning.py).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np
from scipy import stats

from haptic_codegen.runtime.campaign.executors import Executor
from haptic_codegen.runtime.campaign.runner import run_campaign
from haptic_codegen.runtime.campaign.spec import CampaignSpec, Job
from haptic_codegen.runtime.campaign.store import ResultStore, Schema
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.study.runner import GROUPS

__all__ = ["ALPHA", "PAIRS", "PowerJob", "analytic_anova_power", "anova_and_tukey",
           "count_significant",
           "power_table", "run_power", "subjects_for_power"]

ALPHA = 0.05
#: The Tukey pairs, in the order of the result columns.
PAIRS: tuple[tuple[str, str], ...] = tuple(combinations(GROUPS, 2))
_PAIR_COLUMNS = tuple(f"tukey_{a}_{b}" for a, b in PAIRS)
POWER_FILE = "power.csv"
SCHEMA = Schema(columns=(("subjects", int), ("block", int), ("replicates", int),
                         ("anova", int), *((name, int) for name in _PAIR_COLUMNS)),
                key=("subjects", "block"))

Simulator = Callable[[np.random.Generator, int], Mapping[str, np.ndarray]]


def analytic_anova_power(means: Sequence[float], std: float, subjects: int,
                         alpha: float = ALPHA) -> float:
    """Power of the one-way ANOVA for normal groups of equal size and standard deviation.

    P(F > F_crit) with F ~ noncentral F(k - 1, k (n - 1), lambda = n sum (mu_g - mu)^2 /
    sigma^2) (Cohen 1988, ch. 8), ``scipy.stats.ncf``.

    Args:
        means: (k,) group means [unit of the measure].
        std: Common within-group standard deviation of the subject means [same unit], > 0.
        subjects: n per group, >= 2.
        alpha: Significance level in (0, 1).

    Returns:
        The power in [0, 1].
    """
    mu = np.asarray(means, dtype=float)
    if not (std > 0.0 and subjects >= 2 and 0.0 < alpha < 1.0 and mu.size >= 2):
        raise ConfigurationError("analytic_anova_power", (std, subjects, alpha),
                                 "std > 0, subjects >= 2, alpha in (0, 1), >= 2 groups")
    dfn, dfd = mu.size - 1, mu.size * (subjects - 1)
    noncentrality = subjects * float(np.sum((mu - mu.mean()) ** 2)) / std**2
    critical = stats.f.isf(alpha, dfn, dfd)
    return float(stats.ncf.sf(critical, dfn, dfd, noncentrality))


@functools.lru_cache(maxsize=256)
def _tukey_critical(groups: int, dof: int, alpha: float) -> float:
    """q_crit of the studentized range (``scipy.stats.studentized_range``), cached per dof."""
    return float(stats.studentized_range.ppf(1.0 - alpha, groups, dof))


def anova_and_tukey(samples: Sequence[np.ndarray], alpha: float = ALPHA
                    ) -> tuple[float, float, np.ndarray]:
    """One-way ANOVA F, its p, and the Tukey-Kramer significance of every pair.

    The same tests as :func:`haptic_codegen.runtime.study.statistics.analyse_measure`
    (``scipy.stats.f_oneway``, ``scipy.stats.tukey_hsd``) in the form a Monte Carlo can
    afford: F = MSB / MSW and p = ``scipy.stats.f.sf``; a pair is significant when
    |mean_i - mean_j| / sqrt(MSW / 2 (1 / n_i + 1 / n_j)) exceeds the studentized-range
    quantile q(1 - alpha; k, N - k) (``tukey_hsd`` computes a p-value by integrating the same
    distribution, ~1 s a call here). tests/test_study_planning.py checks both against scipy.

    Args:
        samples: k groups of subject means, each (n_g,), n_g >= 2.
        alpha: Significance level.

    Returns:
        (F, p, (k, k) boolean matrix of significant pairs).
    """
    sizes = np.array([sample.size for sample in samples], dtype=float)
    means = np.array([sample.mean() for sample in samples])
    total = float(sizes.sum())
    k = len(samples)
    grand = float(np.sum(sizes * means) / total)
    within = sum(float(np.sum((sample - mean) ** 2)) for sample, mean in
                 zip(samples, means, strict=True))
    dof = int(total) - k
    msw = within / dof
    f_value = float(np.sum(sizes * (means - grand) ** 2) / (k - 1) / msw)
    p_value = float(stats.f.sf(f_value, k - 1, dof))
    scale = np.sqrt(msw / 2.0 * (1.0 / sizes[:, None] + 1.0 / sizes[None, :]))
    q = np.abs(means[:, None] - means[None, :]) / scale
    return f_value, p_value, q > _tukey_critical(k, dof, alpha)


def count_significant(simulate: Simulator, subjects: int, replicates: int,
                      rng: np.random.Generator, alpha: float = ALPHA) -> dict[str, int]:
    """Simulate ``replicates`` studies; count significant ANOVAs and Tukey pairs.

    The tests of :func:`anova_and_tukey`.

    Args:
        simulate: (rng, n) -> group -> (n_g,) subject means (the groups of :data:`GROUPS`).
        subjects: n per group.
        replicates: Studies to simulate (>= 1).
        rng: The generator of the replicates.
        alpha: Significance level.

    Returns:
        {"anova": count, "tukey_NF_DF": count, ...} out of ``replicates``.
    """
    counts = dict.fromkeys(("anova", *_PAIR_COLUMNS), 0)
    for _ in range(replicates):
        groups = simulate(rng, subjects)
        samples = [np.asarray(groups[name], dtype=float) for name in GROUPS]
        if any(sample.size < 2 for sample in samples):
            continue  # a study that cannot be analysed counts as not significant
        _, p_value, pairs = anova_and_tukey(samples, alpha)
        counts["anova"] += int(p_value < alpha)
        for (a, b), column in zip(PAIRS, _PAIR_COLUMNS, strict=True):
            counts[column] += int(pairs[GROUPS.index(a), GROUPS.index(b)])
    return counts


@dataclass(frozen=True)
class PowerJob:
    """One job of a power campaign: ``replicates`` studies at ``subjects`` per group."""

    subjects: int
    block: int
    replicates: int
    seed: int


def _job_row(simulator: Callable[[], Simulator], job: PowerJob) -> dict[str, object]:
    """A job's row (module level: it pickles for the process and Dask executors)."""
    rng = np.random.default_rng(np.random.SeedSequence([job.seed, job.subjects, job.block]))
    counts = count_significant(simulator(), job.subjects, job.replicates, rng)
    return {"subjects": job.subjects, "block": job.block, "replicates": job.replicates,
            **counts}


def run_power(out: Path, spec: Mapping[str, object], simulator: Callable[[], Simulator],
              sizes: Sequence[int], replicates: int, block: int = 50, seed: int = 0,
              executor: Executor | Callable[[], Executor] | None = None, fresh: bool = False,
              show_progress: bool = False) -> list[dict[str, object]]:
    """Run a power campaign in ``out`` (``power.csv``): blocks of replicates per group size.

    Args:
        out: The campaign folder.
        spec: What the results depend on (model, measure, effect, ...), stored and compared.
        simulator: A picklable function returning the study simulator (built once a worker).
        sizes: Subjects per group to evaluate (each >= 2).
        replicates: Simulated studies per size (rounded up to whole blocks).
        block: Replicates per job.
        seed: Seed of the replicates.
        executor: Where the jobs run (default: this process).
        fresh: Start over.
        show_progress: Draw the progress bar.

    Returns:
        power_table(rows): per size, the probabilities and their Monte Carlo errors.
    """
    blocks = max(1, math.ceil(replicates / block))
    jobs = [Job((n, b), PowerJob(n, b, block, seed)) for n in sizes for b in range(blocks)]
    campaign = CampaignSpec("power", {**dict(spec), "sizes": list(sizes),
                                      "replicates": blocks * block, "block": block,
                                      "seed": seed})
    with ResultStore.open(out, campaign, SCHEMA, POWER_FILE, ("power.json", "power.png"),
                          fresh=fresh) as store:
        run = run_campaign(store, jobs, functools.partial(_job_row, simulator), executor,
                           label="power", show_progress=show_progress)
    return power_table(run.rows)


def power_table(rows: Sequence[Mapping[str, object]]) -> list[dict[str, object]]:
    """Per group size: P(significant ANOVA) and P(significant pair), with MC errors."""
    table = []
    for n in sorted({int(row["subjects"]) for row in rows}):  # type: ignore[call-overload]
        mine = [row for row in rows if row["subjects"] == n]
        total = sum(int(row["replicates"]) for row in mine)  # type: ignore[call-overload]
        entry: dict[str, object] = {"subjects": n, "replicates": total}
        for column in ("anova", *_PAIR_COLUMNS):
            p = sum(int(row[column]) for row in mine) / total  # type: ignore[call-overload]
            entry[column] = p
            entry[f"{column}_mc_error"] = math.sqrt(max(p * (1.0 - p), 0.25 / total) / total)
        table.append(entry)
    return table


def subjects_for_power(table: Sequence[Mapping[str, object]], column: str = "anova",
                       target: float = 0.8) -> int | None:
    """Smallest evaluated n whose power in ``column`` reaches ``target`` (None: none does)."""
    for entry in table:
        if float(entry[column]) >= target:  # type: ignore[arg-type]
            return int(entry["subjects"])  # type: ignore[call-overload]
    return None


def write_power(table: Sequence[Mapping[str, object]], out: Path, title: str) -> list[Path]:
    """``out/power.json`` and the figure ``out/power.png`` (power vs subjects per group)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from haptic_codegen.runtime.core.figures import save_figure

    (out / "power.json").write_text(json.dumps(list(table), indent=2) + "\n")
    sizes = [int(e["subjects"]) for e in table]  # type: ignore[call-overload]
    figure, axis = plt.subplots(figsize=(6.4, 4.0))
    for column, style in (("anova", "k-"), *((c, "--") for c in _PAIR_COLUMNS)):
        values = np.array([float(e[column]) for e in table])  # type: ignore[arg-type]
        errors = np.array([float(e[f"{column}_mc_error"]) for e in table])  # type: ignore[arg-type]
        label = "ANOVA" if column == "anova" else column.removeprefix("tukey_").replace("_", "-")
        axis.errorbar(sizes, values, yerr=errors, fmt=style, lw=2 if column == "anova" else 1,
                      capsize=2, label=label)
    axis.axhline(0.8, color="grey", lw=0.8, ls=":")
    axis.set(xlabel="subjects per group", ylabel="P(significant at 0.05)", ylim=(0, 1.02),
             title=title)
    axis.legend(fontsize=7, ncol=2)
    return [out / "power.json", save_figure(figure, out / "power.png")]
