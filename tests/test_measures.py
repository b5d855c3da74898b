"""Threshold-free and robust measures (docs/protocol.md), on synthetic curves with known answers."""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from interrobot.analysis.metrics import (
    REPORTED_LEVELS,
    excess_error,
    excess_error_saving,
    first_reach,
    level_grid,
    pid_level,
    running_median,
    scratch_plateau,
    time_to_accuracy,
    time_to_accuracy_ratio,
    training_time_saving,
    trials_to_converge_robust,
)
from interrobot.exceptions import InvalidParameterError

# Scratch: PID-only 10, plateau 1 (median of the last five); star 2 is star 1 doubled.
S1 = np.array([10.0, 5, 3, 2.5, 1.9, 1.5, 1.3, 1.2, 1.1, 1.0, 0.9, 1.0, 1.1, 1.0])
S2 = 2 * S1
T, B = 8.4, 14.4


def test_plateau_and_pid_level():
    assert scratch_plateau(S1) == 1.0
    assert pid_level(S1) == 10.0
    assert pid_level(S2) == 10.0


def test_first_reach():
    assert first_reach([3, 2, 1, 2], 2.0) == 2
    assert first_reach([3, np.nan, 1], 2.0) == 3  # a diverged trial never reaches
    assert first_reach([3, 4], 2.0) is None


def test_level_grid_is_geometric_from_pid_level_to_one():
    g = level_grid([S1, S2])
    assert g[0] == pytest.approx(10.0) and g[-1] == 1.0
    ratios = g[1:-1] / g[:-2]
    assert np.allclose(ratios, 2 ** (-1 / 24))
    assert np.all(g[:-1] > 1.0) and g[-2] / g[-1] <= 2 ** (1 / 24)
    # c_max is the smaller of the stars' PID-only levels.
    assert level_grid([S1, np.r_[5.0, S1[1:]]])[0] == pytest.approx(5.0)


def test_time_to_accuracy_counts_both_stars_and_babbling_once():
    run1 = np.array([4.0, 2.0, 1.3, 1.0] + [1.0] * 10)  # star 1
    run2 = np.array([8.0, 3.0, 2.5, 2.0] + [2.0] * 10)  # star 2 (plateau 2)
    tta = time_to_accuracy([run1, run2], [S1, S2], T, B, levels=[2.0, 1.25, 1.0])
    # Level 2: star 1 at trial 2 (2.0 ≤ 2), star 2 at trial 2 (3/2 ≤ 2); level 1.25: star 1 at
    # trial 4 (1.3 > 1.25), star 2 at trial 3 (2.5/2 = 1.25); level 1: trials 4 and 4.
    assert tta.trials.tolist() == [[2, 4, 4], [2, 3, 4]]
    assert np.allclose(tta.time, B + T * np.array([4, 7, 8]))
    ref = time_to_accuracy([S1, S2], [S1, S2], T, 0.0, levels=[2.0, 1.25, 1.0])
    assert ref.trials.tolist() == [[5, 8, 10], [5, 8, 10]]  # 1.2 ≤ 1.25 at 8
    ratio = time_to_accuracy_ratio([run1, run2], [S1, S2], T, B, levels=[2.0, 1.25, 1.0])
    assert np.allclose(ratio, (B + T * np.array([4, 7, 8])) / (T * np.array([10, 16, 20])))


def test_time_to_accuracy_never_reached_is_inf_and_flagged():
    flat = np.full(14, 1.6)  # stalls above 1.58 × the plateau
    tta = time_to_accuracy([flat, 2 * flat], [S1, S2], [8.4, 7.0], B, REPORTED_LEVELS)
    assert tta.reached.tolist() == [True, True, False, False, False]
    assert np.isinf(tta.time[2:]).all() and (tta.trials[:, 2:] == 0).all()
    assert tta.time[0] == pytest.approx(B + 8.4 + 7.0)
    r = time_to_accuracy_ratio([flat, 2 * flat], [S1, S2], 8.4, B)
    assert np.isinf(r[2:]).all() and np.isfinite(r[:2]).all()


def test_time_to_accuracy_default_grid_and_errors():
    tta = time_to_accuracy([S1], [S1], T)
    assert tta.levels[0] == pytest.approx(10.0) and tta.levels[-1] == 1.0
    assert tta.reached.all() and np.all(np.diff(tta.time) >= 0)  # lower levels take longer
    with pytest.raises(InvalidParameterError, match="stars"):
        time_to_accuracy([S1, S2], [S1], T)
    with pytest.raises(InvalidParameterError, match="trial_lengths"):
        time_to_accuracy([S1, S2], [S1, S2], [8.4, 7.0, 1.0])
    with pytest.raises(InvalidParameterError, match="levels"):
        time_to_accuracy([S1], [S1], T, levels=[0.0])


def test_excess_error_is_the_clipped_area_above_the_plateau():
    assert excess_error([3.0, 1.5, 0.5, 1.0], S1) == pytest.approx(2.0 + 0.5)
    # A diverged trial counts as the PID-only level (10 plateaus: 9 above).
    assert excess_error([np.nan, 1.0], S1) == pytest.approx(9.0)
    x_ref = excess_error(S1, S1)
    assert x_ref == pytest.approx(np.sum(np.maximum(S1 - 1.0, 0)))
    # Star 2 in plateau units is the same curve: the saving of scratch itself is 0.
    assert excess_error_saving([S1, S2], [S1, S2]) == pytest.approx(0.0)
    half = 1.0 + (S1 - 1.0).clip(0) / 2  # half the excess in every trial
    assert excess_error_saving([half, 2 * half], [S1, S2]) == pytest.approx(0.5)


def _median_reference(e, window):
    h = (window - 1) // 2
    e = [x if np.isfinite(x) else np.inf for x in e]
    return [statistics.median(e[max(0, i - h) : i + h + 1]) for i in range(len(e))]


@pytest.mark.parametrize("window", [1, 3, 5])
def test_running_median_matches_plain_reference(window):
    rng = np.random.default_rng(window)
    e = rng.uniform(0.5, 2.0, 23)
    e[7] = np.nan
    assert np.allclose(running_median(e, window), _median_reference(e, window))
    with pytest.raises(InvalidParameterError, match="odd"):
        running_median(e, 2)


def test_robust_rule_ignores_one_noisy_trial_not_two():
    theta = 2.0
    assert trials_to_converge_robust([5, 5, 1, 1, 3, 1, 1], theta) == 3  # strict: 6
    assert trials_to_converge_robust([5, 5, 1, 1, 3, 3, 1, 1], theta) == 7  # two in a row
    assert trials_to_converge_robust([5, 5, 5, 1, 1, 1], theta) == 4  # no lag on a clean drop
    assert trials_to_converge_robust([5, 1, 1, 3, 3], theta) is None
    assert trials_to_converge_robust([5, 1, 3, 1], theta, window=1) == 4  # the strict rule


def test_training_time_saving_rules_and_babbling():
    run = np.array([2.0, 1.0, 1.0, 1.6, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    strict = training_time_saving([run, 2 * run], [S1, S2], T, B, "strict")
    robust = training_time_saving([run, 2 * run], [S1, S2], T, B, "median3")
    # θ = 1.1: scratch converges at trial 9 (strict; 1.1 ≤ 1.1) and 9 under the median too.
    assert strict["scratch_time"] == pytest.approx(2 * 9 * T)
    assert strict["trials"] == [5, 5] and robust["trials"] == [2, 2]
    assert strict["time"] == pytest.approx(B + 10 * T) and strict["exact"]
    assert robust["saving"] == pytest.approx(1 - (B + 4 * T) / robust["scratch_time"])
    never = training_time_saving([np.full(14, 3.0)] * 2, [S1, S2], T, B, "median3")
    assert never["trials"] == [None, None] and not never["exact"]
    assert never["time"] == pytest.approx(B + 28 * T)
    with pytest.raises(InvalidParameterError, match="rule"):
        training_time_saving([run], [S1], T, B, "median4")


def test_time_to_accuracy_figure_is_written(tmp_path):
    from interrobot.plotting import plot_time_to_accuracy

    levels = level_grid([S1])
    runs = np.array([time_to_accuracy([S1 * f], [S1], T, B, levels).time for f in (0.9, 1.0)])
    path = tmp_path / "tta.png"
    runs[1, -3:] = np.inf  # a seed that never reaches the last levels
    curves = {"scratch": time_to_accuracy([S1], [S1], T).time, "transfer": runs}
    plot_time_to_accuracy(levels, curves, path, title="youbot, star 1")
    assert path.stat().st_size > 1000
