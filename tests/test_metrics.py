"""Trials to converge and training time (PROTOCOL.md section 4)."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.analysis.metrics import (
    convergence_threshold,
    format_trials,
    saving,
    training_time,
    trials_to_converge,
)
from interrobot.exceptions import InvalidParameterError


def test_threshold_is_factor_times_median_of_last_trials():
    errors = [9, 8, 7, 6, 5, 1.0, 2.0, 3.0, 4.0, 100.0]
    assert convergence_threshold(errors, 1.1, 5) == pytest.approx(1.1 * 3.0)
    with pytest.raises(InvalidParameterError, match="last=11"):
        convergence_threshold(errors, 1.1, 11)
    with pytest.raises(InvalidParameterError, match="diverged"):
        convergence_threshold([1.0, np.nan], 1.1, 2)


def test_trials_to_converge_requires_every_later_trial_below():
    assert trials_to_converge([5, 1, 3, 1, 1], 2.0) == 4  # trial 2 dips, trial 3 is above again
    assert trials_to_converge([1, 1], 2.0) == 1
    assert trials_to_converge([5, 1, 3], 2.0) is None
    assert trials_to_converge([5, np.nan, 1], 2.0) == 3  # a diverged trial is above
    assert trials_to_converge([], 2.0) is None


def test_training_time_saving_and_format():
    # Table II's youbot transfer cell: (4, 5) trials of 8.4 s plus 14 s babbling.
    assert training_time([4, 5], 8.4, 14.0) == pytest.approx(89.6)
    times = training_time([np.array([4, 30]), np.array([5, 30])], 8.4, 14.0)
    np.testing.assert_allclose(times, [89.6, 518.0])
    np.testing.assert_allclose(saving(times[:1], 243.6), [100 * (1 - 89.6 / 243.6)])
    assert saving(np.array([243.6]), 243.6)[0] == 0.0
    assert format_trials(None, 30) == ">30" and format_trials(3, 30) == "3"
