"""Statistics of the user study of paper T: ANOVA, Tukey-Kramer, Cohen's d, printed F/p pairs."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np
import pytest
from scipy import stats

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.study.statistics import (
    FEEDBACK_GROUPS,
    PAPER_T_F_TESTS,
    StudyDesignError,
    analyse_measure,
    check_f_test,
    check_paper_t,
    cohens_d,
    group_subject_means,
    subject_means,
)


def seeded_study(
    seed: int, trials: int = 10, subjects_per_group: int = 12
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paper T's design (4 groups x 12 subjects x 10 trials), ~10 % of trials dropped."""
    rng = np.random.default_rng(seed)
    effects = {"NF": 30.0, "DF": 24.0, "CF": 27.0, "BF": 31.0}  # [N], group means
    rows = []
    for g, name in enumerate(FEEDBACK_GROUPS):
        for s in range(subjects_per_group):
            subject = 100 * g + s
            offset = rng.normal(scale=2.0)
            for _ in range(trials):
                rows.append((effects[name] + offset + rng.normal(scale=3.0), subject, name))
    keep = rng.random(len(rows)) > 0.1
    values, subjects, groups = zip(*(row for row, k in zip(rows, keep, strict=True) if k),
                                   strict=True)
    return np.array(values), np.array(subjects), np.array(groups)  # per trial


# --- per-subject means ---------------------------------------------------------------------------

def test_subject_means_by_hand() -> None:
    ids, means = subject_means([1.0, 2.0, 6.0, 4.0, 5.0], ["b", "a", "b", "c", "a"])
    assert ids.tolist() == ["a", "b", "c"]
    np.testing.assert_allclose(means, [3.5, 3.5, 4.0], rtol=1e-15)


def test_group_subject_means_of_the_paper_design_give_f_3_44() -> None:
    values, subjects, labels = seeded_study(44)
    groups = group_subject_means(values, subjects, labels)
    assert list(groups) == list(FEEDBACK_GROUPS)
    assert [v.size for v in groups.values()] == [12, 12, 12, 12]
    nf_trials, nf_subjects = values[labels == "NF"], subjects[labels == "NF"]
    np.testing.assert_allclose(groups["NF"], [nf_trials[nf_subjects == s].mean()
                                              for s in np.unique(nf_subjects)], rtol=1e-14)
    result = analyse_measure("mean_relative_force", groups)
    assert (result.df_between, result.df_within) == (3, 44)


# --- one-way ANOVA -------------------------------------------------------------------------------

def test_anova_hand_computed() -> None:
    # means 2, 5, 8 (grand 5): SS_b = 3 (9 + 0 + 9) = 54 on 2 df, SS_w = 3 x 2 = 6 on 6 df,
    # F = 27 / 1 = 27; for df1 = 2, p = (1 + 2 F / df2)^(-df2 / 2) = 10^-3
    result = analyse_measure("toy", {"a": [1, 2, 3], "b": [4, 5, 6], "c": [7, 8, 9]})
    assert (result.df_between, result.df_within) == (2, 6)
    np.testing.assert_allclose(result.f_statistic, 27.0, rtol=1e-13)
    np.testing.assert_allclose(result.p_value, 1e-3, rtol=1e-10)
    assert result.group_means == (2.0, 5.0, 8.0) and result.group_sizes == (3, 3, 3)


def test_anova_against_scipy_and_the_sums_of_squares_on_random_data() -> None:
    rng = np.random.default_rng(3)
    samples = {name: rng.normal(loc=i, scale=1.5, size=12)
               for i, name in enumerate(FEEDBACK_GROUPS)}
    result = analyse_measure("work", samples)
    reference = stats.f_oneway(*samples.values())
    np.testing.assert_allclose(result.f_statistic, reference.statistic, rtol=1e-14)
    np.testing.assert_allclose(result.p_value, reference.pvalue, rtol=1e-14)
    pooled = np.concatenate(list(samples.values()))
    between = sum(12 * (s.mean() - pooled.mean()) ** 2 for s in samples.values()) / 3
    within = sum(((s - s.mean()) ** 2).sum() for s in samples.values()) / 44
    np.testing.assert_allclose(result.f_statistic, between / within, rtol=1e-12)


# --- Tukey-Kramer --------------------------------------------------------------------------------

def test_tukey_kramer_against_scipy_and_the_studentized_range() -> None:
    rng = np.random.default_rng(17)
    sizes = {"NF": 12, "DF": 9, "CF": 11, "BF": 12}  # unequal: the Kramer form
    samples = {n: rng.normal(loc=0.4 * i, size=k) for i, (n, k) in enumerate(sizes.items())}
    result = analyse_measure("absement", samples, confidence_level=0.9)
    reference = stats.tukey_hsd(*samples.values())
    interval = reference.confidence_interval(0.9)
    data = list(samples.values())
    df = sum(sizes.values()) - 4
    mse = sum(((s - s.mean()) ** 2).sum() for s in data) / df
    assert [(c.first, c.second) for c in result.pairwise] == list(combinations(sizes, 2))
    for comparison, (i, j) in zip(result.pairwise, combinations(range(4), 2), strict=True):
        np.testing.assert_allclose(comparison.mean_difference, reference.statistic[i, j],
                                   rtol=1e-14)
        np.testing.assert_allclose([comparison.ci_low, comparison.ci_high],
                                   [interval.low[i, j], interval.high[i, j]], rtol=1e-14)
        np.testing.assert_allclose(comparison.p_value, reference.pvalue[i, j], rtol=1e-14)
        # Tukey-Kramer by hand: q = |diff| / sqrt(MSE / 2 (1/n_i + 1/n_j))
        se = math.sqrt(mse / 2.0 * (1.0 / data[i].size + 1.0 / data[j].size))
        q = abs(data[i].mean() - data[j].mean()) / se
        np.testing.assert_allclose(comparison.p_value, stats.studentized_range.sf(q, 4, df),
                                   rtol=1e-6, atol=1e-9)  # the distribution's quadrature
        np.testing.assert_allclose(comparison.mean_difference, data[i].mean() - data[j].mean(),
                                   rtol=1e-12)
        np.testing.assert_allclose(comparison.cohens_d, cohens_d(data[i], data[j]), rtol=1e-14)


# --- Cohen's d -----------------------------------------------------------------------------------

def test_cohens_d_textbook_examples() -> None:
    # equal n: means 3 and 5, both variances 2.5: d = -2 / sqrt(2.5) = -1.2649
    np.testing.assert_allclose(cohens_d([1, 2, 3, 4, 5], [3, 4, 5, 6, 7]), -2 / math.sqrt(2.5),
                               rtol=1e-14)
    # unequal n: (2, 4, 6) mean 4 var 4; (1..5) mean 3 var 2.5; s_p^2 = (2 4 + 4 2.5) / 6 = 3
    np.testing.assert_allclose(cohens_d([2, 4, 6], [1, 2, 3, 4, 5]), 1 / math.sqrt(3), rtol=1e-14)
    rng = np.random.default_rng(8)
    a, b = rng.normal(size=12), rng.normal(size=12)
    assert cohens_d(a, b) == pytest.approx(-cohens_d(b, a), rel=1e-14)


# --- the F/p pairs printed in paper T ------------------------------------------------------------

def test_paper_t_table_is_complete_and_matches_the_design() -> None:
    assert [e.printed_f for e in PAPER_T_F_TESTS] == ["4.2416", "4.9603", "8.1643", "3.7666",
                                                      "3.9804"]
    assert [e.printed_d for e in PAPER_T_F_TESTS] == ["1.22", "1.252", "1.494", "1.108", "1.271"]
    # F(3, 44) = 4 groups, 48 subject means: the ANOVA ran on per-subject means, not on trials
    for entry in PAPER_T_F_TESTS:
        assert (entry.df_between, entry.df_within) == (len(FEEDBACK_GROUPS) - 1, 48 - 4)


def test_paper_t_printed_f_and_p_pairs_consistency() -> None:
    verdicts = {entry.printed_f: check for entry, check in check_paper_t()}
    # recomputed p = scipy.stats.f.sf(F, 3, 44) at the printed F:
    expected = {
        "4.2416": True,  # mean relative force: 0.010209 -> "0.0102"
        "4.9603": True,  # maximum relative force: 0.0047258 -> "0.0047"
        "8.1643": True,  # power-based effort: 0.00019747 -> "0.0002"
        "3.7666": True,  # work: 0.017186 -> "0.0172"
        "3.9804": True,  # absement: 0.013579 -> "0.0136"
    }
    assert {f: v.consistent for f, v in verdicts.items()} == expected
    np.testing.assert_allclose(
        [verdicts[f].recomputed_p for f in expected],
        [0.010209, 0.0047258, 0.00019747, 0.017186, 0.013579], rtol=1e-4)  # 5 digits shown


def test_check_f_test_rounding_and_inequalities() -> None:
    assert not check_f_test("4.2416", 3, 44, "p = 0.0103").consistent
    assert not check_f_test("4.2416", 3, 44, "p = 0.0101").consistent
    assert check_f_test("4.2416", 3, 44, "0.0102").consistent  # a bare number means "="
    assert check_f_test("8.1643", 3, 44, "p < 0.001").consistent  # 0.000197 < 0.001
    assert not check_f_test("3.7666", 3, 44, "p < 0.001").consistent  # 0.0172
    assert check_f_test("3.7666", 3, 44, "p ≤ 0.05").consistent
    assert check_f_test("3.7666", 3, 44, "p > 0.01").consistent
    assert not check_f_test("8.1643", 3, 44, "p >= 0.001").consistent
    assert check_f_test("8.1643", 3, 44, "p = 2e-4").consistent  # scientific notation
    # the same F against the trial-level degrees of freedom (~429 trials) is not consistent
    assert not check_f_test("4.2416", 3, 425, "p = 0.0102").consistent
    # a coarsely printed F widens the admissible p range: F "4" covers p in [0.0077, 0.0231]
    coarse = check_f_test("4", 3, 44, "p = 0.02")
    assert coarse.consistent and coarse.p_low < 0.0102 < coarse.p_high


# --- bad inputs ----------------------------------------------------------------------------------

def test_bad_study_design() -> None:
    with pytest.raises(StudyDesignError, match=r"'subjects' = 1.*one group per subject"):
        group_subject_means([1.0, 2.0, 3.0, 4.0], [1, 1, 2, 3], ["NF", "DF", "CF", "BF"])
    with pytest.raises(StudyDesignError, match=r"'groups' = \['XF'\]"):
        group_subject_means([1.0, 2.0, 3.0, 4.0, 5.0], [1, 2, 3, 4, 5],
                            ["NF", "DF", "CF", "BF", "XF"])
    with pytest.raises(StudyDesignError, match=r"'groups' = 'BF'.*at least one trial"):
        group_subject_means([1.0, 2.0, 3.0], [1, 2, 3], ["NF", "DF", "CF"])
    with pytest.raises(StudyDesignError, match=r"'group_values'.*at least 2 groups"):
        analyse_measure("m", {"NF": [1.0, 2.0]})


def test_bad_values() -> None:
    with pytest.raises(InputShapeError, match=r"argument 'subjects' has shape \(2,\)"):
        subject_means([1.0, 2.0, 3.0], [1, 2])
    with pytest.raises(InputShapeError, match="argument 'values'"):
        subject_means([], [])
    with pytest.raises(NonFiniteInputError, match="argument 'values'"):
        subject_means([1.0, np.nan], [1, 2])
    with pytest.raises(InputShapeError, match="argument 'values'"):
        group_subject_means([[1.0, 2.0]], [1], ["NF"])
    with pytest.raises(InputShapeError, match=r"argument 'group_values\['DF'\]'"):
        analyse_measure("m", {"NF": [1.0, 2.0], "DF": [3.0]})
    with pytest.raises(NonFiniteInputError, match=r"argument 'group_values\['DF'\]'"):
        analyse_measure("m", {"NF": [1.0, 2.0], "DF": [3.0, np.inf]})
    with pytest.raises(ArgumentRangeError, match=r"'confidence_level' = 1\.0"):
        analyse_measure("m", {"NF": [1.0, 2.0], "DF": [3.0, 4.0]}, confidence_level=1.0)
    with pytest.raises(DomainError, match="every group is constant"):
        analyse_measure("m", {"NF": [1.0, 1.0], "DF": [3.0, 3.0]})
    with pytest.raises(DomainError, match="pooled SD is 0"):
        cohens_d([2.0, 2.0], [5.0, 5.0])
    with pytest.raises(InputShapeError, match="argument 'second'"):
        cohens_d([1.0, 2.0], [5.0])
    with pytest.raises(InputShapeError, match="argument 'first'"):
        cohens_d("ab", [5.0, 6.0])


def test_bad_printed_values() -> None:
    with pytest.raises(ArgumentRangeError, match=r"'printed_p' = 'p ~ 0\.01'"):
        check_f_test("4.2", 3, 44, "p ~ 0.01")
    with pytest.raises(ArgumentRangeError, match="'printed_f' = 'four'"):
        check_f_test("four", 3, 44, "p = 0.01")
    with pytest.raises(ArgumentRangeError, match=r"'printed_f' = '-1\.0'"):
        check_f_test("-1.0", 3, 44, "p = 0.01")
    with pytest.raises(ArgumentRangeError, match="'df_within' = 0"):
        check_f_test("4.2", 3, 0, "p = 0.01")
    with pytest.raises(ArgumentRangeError, match="'printed_f' = 'inf'"):
        check_f_test("inf", 3, 44, "p = 0.01")
