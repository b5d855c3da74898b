"""scikit-learn's estimator checks for the GP learners (small budgets keep them fast)."""

from __future__ import annotations

from sklearn.utils.estimator_checks import parametrize_with_checks

from interrobot.learners.lgp import LocalGPR
from interrobot.learners.rff import ISSGPR


@parametrize_with_checks([ISSGPR(n_features=30, n_opt_max=60), LocalGPR(n_opt_max=60)])
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)
