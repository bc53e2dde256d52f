"""Statistics of the user study of paper T (section V-C/D; docs/experiments.md#paper-t).

Trials are reduced to per-subject means, the four feedback groups (NF, DF, CF, BF; 12
subjects each in paper T) are compared by a one-way ANOVA (F(3, 44)), a Tukey-Kramer post hoc
test and Cohen's d with the pooled standard deviation. :data:`PAPER_T_F_TESTS` transcribes
every F/p pair printed in paper T, and :func:`check_f_test` recomputes p from F and the
degrees of freedom to check them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from haptic_codegen.runtime.core.errors import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
    StudyDesignError,
)

__all__ = [
    "FEEDBACK_GROUPS",
    "PAPER_T_F_TESTS",
    "FTestConsistency",
    "MeasureAnalysis",
    "PairwiseComparison",
    "PrintedFTest",
    "StudyDesignError",
    "analyse_measure",
    "check_f_test",
    "check_paper_t",
    "cohens_d",
    "group_subject_means",
    "subject_means",
]

FloatArray = NDArray[np.float64]

#: The feedback groups of paper T, section V-C ("Independent variables"), in its order.
FEEDBACK_GROUPS = ("NF", "DF", "CF", "BF")


def _values(function: str, argument: str, value: ArrayLike, size: int | None = None) -> FloatArray:
    """A finite 1-D float64 array (of length ``size`` when given)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputShapeError(function, argument, (), (size or -1,)) from None
    if array.ndim != 1 or (size is not None and array.size != size):
        raise InputShapeError(function, argument, array.shape, (size or max(array.size, 1),))
    if not np.all(np.isfinite(array)):
        raise NonFiniteInputError(function, argument, array.tolist())
    return array


def _labels(function: str, argument: str, value: ArrayLike, size: int) -> NDArray[np.generic]:
    """A 1-D array of ``size`` labels (subject ids or group names)."""
    array = np.asarray(value)
    if array.ndim != 1 or array.size != size:
        raise InputShapeError(function, argument, array.shape, (size,))
    return array


def subject_means(values: ArrayLike, subjects: ArrayLike) -> tuple[NDArray[np.generic], FloatArray]:
    """Per-subject means of trial values (paper T: the ANOVA runs on these, hence F(3, 44)).

    Args:
        values: One measure per trial, shape (n_trials,) [unit of the measure].
        subjects: The subject id of each trial, shape (n_trials,).

    Returns:
        (ids, means): the sorted unique subject ids, shape (n_subjects,), and the mean of each
        subject's trials, shape (n_subjects,) [unit of the measure].

    Raises:
        InputShapeError, NonFiniteInputError: Bad shapes, or NaN/inf among ``values``
            (drop excluded trials before, as paper T does with its 51 excluded measurements).
    """
    function = "subject_means"
    x = _values(function, "values", values)
    labels = _labels(function, "subjects", subjects, x.size)
    if x.size == 0:
        raise InputShapeError(function, "values", x.shape, (1,))
    ids, inverse = np.unique(labels, return_inverse=True)
    sums = np.bincount(inverse, weights=x, minlength=ids.size)
    counts = np.bincount(inverse, minlength=ids.size)
    return ids, sums / counts


def group_subject_means(
    values: ArrayLike,
    subjects: ArrayLike,
    groups: ArrayLike,
    group_order: Sequence[str] = FEEDBACK_GROUPS,
) -> dict[str, FloatArray]:
    """Per-subject means of trial values, split by between-subjects group.

    Args:
        values: One measure per trial, shape (n_trials,) [unit of the measure].
        subjects: The subject id of each trial, shape (n_trials,).
        groups: The group (feedback type) of each trial, shape (n_trials,).
        group_order: The groups, in the order of the result (default NF, DF, CF, BF).

    Returns:
        Group name -> its subjects' means (sorted by subject id), shape (n_subjects_in_group,).

    Raises:
        InputShapeError, NonFiniteInputError: Bad shapes or values.
        StudyDesignError: A subject in two groups, a group outside ``group_order``, or a group
            of ``group_order`` without subjects.
    """
    function = "group_subject_means"
    x = _values(function, "values", values)
    who = _labels(function, "subjects", subjects, x.size)
    which = _labels(function, "groups", groups, x.size)
    order = [str(name) for name in group_order]
    result: dict[str, FloatArray] = {}
    seen: dict[object, str] = {}
    for name in order:
        mask = which.astype(str) == name
        for subject in np.unique(who[mask]):
            if subject.item() in seen:
                raise StudyDesignError(function, "subjects", subject.item(),
                                       f"one group per subject (also in {seen[subject.item()]})")
            seen[subject.item()] = name
        if not mask.any():
            raise StudyDesignError(function, "groups", name, "at least one trial per group")
        result[name] = subject_means(x[mask], who[mask])[1]
    unknown = sorted(set(which.astype(str).tolist()) - set(order))
    if unknown:
        raise StudyDesignError(function, "groups", unknown, f"groups among {tuple(order)}")
    return result


def cohens_d(first: ArrayLike, second: ArrayLike) -> float:
    """Cohen's d = (mean_1 - mean_2) / s_p, s_p the pooled standard deviation.

    s_p^2 = ((n_1 - 1) s_1^2 + (n_2 - 1) s_2^2) / (n_1 + n_2 - 2), s_i^2 the unbiased
    sample variances (Cohen 1988, the effect size of paper T's reference [34]).

    Args:
        first: Sample 1, shape (n_1,), n_1 >= 2.
        second: Sample 2, shape (n_2,), n_2 >= 2, same unit.

    Returns:
        d (dimensionless; positive when sample 1 has the larger mean).

    Raises:
        InputShapeError, NonFiniteInputError: Bad shapes or values.
        DomainError: Both samples are constant (s_p = 0).
    """
    function = "cohens_d"
    a, b = _values(function, "first", first), _values(function, "second", second)
    for name, sample in (("first", a), ("second", b)):
        if sample.size < 2:
            raise InputShapeError(function, name, sample.shape, (2,))
    pooled = ((a.size - 1) * np.var(a, ddof=1) + (b.size - 1) * np.var(b, ddof=1)) / (
        a.size + b.size - 2
    )
    if pooled == 0.0:
        raise DomainError(function, {"first": a.tolist(), "second": b.tolist()},
                          "both samples are constant, so the pooled SD is 0")
    return float((np.mean(a) - np.mean(b)) / math.sqrt(pooled))


@dataclass(frozen=True)
class PairwiseComparison:
    """One Tukey-Kramer comparison of two groups, with its effect size."""

    first: str  # group name
    second: str  # group name
    mean_difference: float  # mean(first) - mean(second) [unit of the measure]
    ci_low: float  # lower bound of the family-wise confidence interval [unit of the measure]
    ci_high: float  # upper bound [unit of the measure]
    p_value: float  # Tukey-Kramer adjusted p
    cohens_d: float  # [-] pooled-SD effect size of first vs second


@dataclass(frozen=True)
class MeasureAnalysis:
    """One-way ANOVA, Tukey-Kramer post hoc and Cohen's d of one measure across groups."""

    measure: str  # name of the measure (e.g. one of measures.MEASURE_NAMES)
    f_statistic: float  # [-] F of the one-way ANOVA
    df_between: int  # k - 1
    df_within: int  # N - k
    p_value: float  # P(F(df_between, df_within) >= f_statistic)
    group_names: tuple[str, ...]  # in the order given
    group_means: tuple[float, ...]  # [unit of the measure]
    group_sizes: tuple[int, ...]  # subjects per group
    confidence_level: float  # of the post hoc intervals
    pairwise: tuple[PairwiseComparison, ...]  # every pair (i < j) in group order


def analyse_measure(
    measure: str, group_values: Mapping[str, ArrayLike], confidence_level: float = 0.95
) -> MeasureAnalysis:
    """ANOVA (F(k - 1, N - k)), Tukey-Kramer and Cohen's d (paper T, section V-C).

    ``scipy.stats.f_oneway`` on the groups, ``scipy.stats.tukey_hsd`` (the Tukey-Kramer form
    for unequal group sizes) for the pairs, :func:`cohens_d` per pair. With paper T's design
    (4 groups of 12 subject means) the degrees of freedom are (3, 44).

    Args:
        measure: Name of the measure, stored in the result.
        group_values: Group name -> per-subject means, shape (n_g,), n_g >= 2; >= 2 groups.
        confidence_level: Family-wise level of the post hoc intervals, in (0, 1).

    Returns:
        The MeasureAnalysis.

    Raises:
        InputShapeError, NonFiniteInputError: A group is not a finite (n_g,) array, n_g >= 2.
        StudyDesignError: Fewer than two groups.
        ArgumentRangeError: ``confidence_level`` outside (0, 1).
        DomainError: Every group is constant (the within-group variance is 0).
    """
    function = "analyse_measure"
    if len(group_values) < 2:
        raise StudyDesignError(function, "group_values", list(group_values), "at least 2 groups")
    if not (math.isfinite(confidence_level) and 0.0 < confidence_level < 1.0):
        raise ArgumentRangeError(function, "confidence_level", confidence_level, "in (0, 1)")
    names = tuple(str(name) for name in group_values)
    samples = [_values(function, f"group_values[{name!r}]", group_values[name])
               for name in group_values]
    for name, sample in zip(names, samples, strict=True):
        if sample.size < 2:
            raise InputShapeError(function, f"group_values[{name!r}]", sample.shape, (2,))
    if all(np.ptp(sample) == 0.0 for sample in samples):
        raise DomainError(function, {"group_values": {n: s.tolist() for n, s in
                                                      zip(names, samples, strict=True)}},
                          "every group is constant, so F is undefined")
    anova = stats.f_oneway(*samples)
    tukey = stats.tukey_hsd(*samples)
    interval = tukey.confidence_interval(confidence_level)
    pairwise = tuple(
        PairwiseComparison(
            first=names[i], second=names[j],
            mean_difference=float(tukey.statistic[i, j]),
            ci_low=float(interval.low[i, j]), ci_high=float(interval.high[i, j]),
            p_value=float(tukey.pvalue[i, j]),
            cohens_d=cohens_d(samples[i], samples[j]),
        )
        for i, j in combinations(range(len(samples)), 2)
    )
    total = sum(sample.size for sample in samples)
    return MeasureAnalysis(
        measure=measure, f_statistic=float(anova.statistic),
        df_between=len(samples) - 1, df_within=total - len(samples),
        p_value=float(anova.pvalue), group_names=names,
        group_means=tuple(float(np.mean(sample)) for sample in samples),
        group_sizes=tuple(sample.size for sample in samples),
        confidence_level=confidence_level, pairwise=pairwise,
    )


@dataclass(frozen=True)
class PrintedFTest:
    """An ANOVA result as printed in paper T (strings exactly as printed)."""

    measure: str  # paper T's measure
    location: str  # where it is printed in paper T
    printed_f: str  # F, e.g. "4.2416"
    df_between: int  # first degree of freedom of F
    df_within: int  # second degree of freedom of F
    printed_p: str  # e.g. "p = 0.0102"
    printed_d: str  # Cohen's d printed beside it
    post_hoc: str  # the post hoc result stated in the text


#: Every F/p pair printed in paper T (section V-D, "Results of the user study"; all F3,44).
PAPER_T_F_TESTS: tuple[PrintedFTest, ...] = (
    PrintedFTest(
        "mean relative force (paper T eq. 25)", "sec. V-D, paragraph 1, Fig. 12(a)",
        "4.2416", 3, 44, "p = 0.0102", "1.22",
        "DF vs BF significant; DF vs CF and NF vs DF, CF not significant",
    ),
    PrintedFTest(
        "maximum relative force, lifting stage", "sec. V-D, paragraph 2, Fig. 12(b)",
        "4.9603", 3, 44, "p = 0.0047", "1.252",
        "DF and CF differ significantly from NF and BF",
    ),
    PrintedFTest(
        "power-based effort (paper T eq. 26)", "sec. V-D, paragraph 3, Fig. 12(c)",
        "8.1643", 3, 44, "p = 0.0002", "1.494",
        "pairs marked in Fig. 12(c) only; sec. VI: DF and CF below NF and BF",
    ),
    PrintedFTest(
        "work / energy (paper T eq. 27)", "sec. V-D, paragraph 3, Fig. 12(d)",
        "3.7666", 3, 44, "p = 0.0172", "1.108",
        "pairs marked in Fig. 12(d) only; sec. VI: DF significantly lowest",
    ),
    PrintedFTest(
        "absement of x_c,z (paper T eq. 28)", "sec. V-D, paragraph 4, Fig. 12(e)",
        "3.9804", 3, 44, "p = 0.0136", "1.271",
        "DF vs BF significant",
    ),
)


@dataclass(frozen=True)
class FTestConsistency:
    """Whether a printed p follows from the printed F and degrees of freedom."""

    recomputed_p: float  # scipy.stats.f.sf(F, df1, df2) at the printed F
    p_low: float  # smallest p over the rounding interval of the printed F
    p_high: float  # largest p over that interval
    relation: str  # "=", "<", "<=", ">" or ">=" as printed
    printed_value: float  # the printed number
    consistent: bool  # some F within rounding gives a p that the printed p admits


_P_PATTERN = re.compile(r"^\s*(?:p\s*)?(<=|>=|≤|≥|=|<|>)?\s*([0-9.]+(?:[eE][+-]?[0-9]+)?)\s*$")


def _decimal(function: str, argument: str, text: str) -> tuple[float, float]:
    """A printed number and half a unit of its last printed digit (its rounding radius)."""
    try:
        number = Decimal(text.strip())
    except InvalidOperation:
        raise ArgumentRangeError(function, argument, text, "a printed number") from None
    exponent = number.as_tuple().exponent
    if not number.is_finite() or not isinstance(exponent, int):
        raise ArgumentRangeError(function, argument, text, "a finite printed number")
    return float(number), 0.5 * 10.0**exponent


def check_f_test(
    printed_f: str, df_between: int, df_within: int, printed_p: str
) -> FTestConsistency:
    """Check a printed p against p = ``scipy.stats.f.sf(F, df1, df2)``.

    Rounding is respected on both sides: a printed F "4.2416" stands for any F in
    [4.24155, 4.24165], over which p runs through [p_low, p_high] (p decreases with F); a
    printed "p = 0.0102" stands for any p in [0.01015, 0.01025]. "p < x" (or <=) is consistent
    when p_low < x (<=), "p > x" (or >=) when p_high > x (>=).

    Args:
        printed_f: F as printed, e.g. "4.2416".
        df_between: First degree of freedom (k - 1), >= 1.
        df_within: Second degree of freedom (N - k), >= 1.
        printed_p: p as printed: "p = 0.0102", "p < 0.001", "=0.05", "0.0047", "p < 1e-4".

    Returns:
        The FTestConsistency.

    Raises:
        ArgumentRangeError: Unreadable ``printed_f`` / ``printed_p``, F < 0 or df < 1.
    """
    function = "check_f_test"
    f_value, f_radius = _decimal(function, "printed_f", printed_f)
    if f_value < 0.0:
        raise ArgumentRangeError(function, "printed_f", printed_f, "F >= 0")
    for name, df in (("df_between", df_between), ("df_within", df_within)):
        if isinstance(df, bool) or not isinstance(df, int) or df < 1:
            raise ArgumentRangeError(function, name, df, "an integer >= 1")
    match = _P_PATTERN.match(printed_p)
    if match is None:
        raise ArgumentRangeError(function, "printed_p", printed_p,
                                 "'p = 0.0102', 'p < 0.001' or a bare number")
    relation = {"≤": "<=", "≥": ">=", None: "="}.get(match.group(1), match.group(1))
    p_value, p_radius = _decimal(function, "printed_p", match.group(2))
    recomputed = float(stats.f.sf(f_value, df_between, df_within))
    p_low = float(stats.f.sf(f_value + f_radius, df_between, df_within))
    p_high = float(stats.f.sf(max(f_value - f_radius, 0.0), df_between, df_within))
    consistent = {
        "=": p_low <= p_value + p_radius and p_high >= p_value - p_radius,
        "<": p_low < p_value,
        "<=": p_low <= p_value,
        ">": p_high > p_value,
        ">=": p_high >= p_value,
    }[relation]
    return FTestConsistency(recomputed, p_low, p_high, relation, p_value, consistent)


def check_paper_t() -> tuple[tuple[PrintedFTest, FTestConsistency], ...]:
    """Each entry of :data:`PAPER_T_F_TESTS` with its :func:`check_f_test` verdict."""
    return tuple(
        (entry, check_f_test(entry.printed_f, entry.df_between, entry.df_within, entry.printed_p))
        for entry in PAPER_T_F_TESTS
    )
