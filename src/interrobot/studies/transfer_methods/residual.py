"""A transferred model kept apart from the online one (issue 15, method (c)).

:class:`ResidualLearner` wraps a *prior*, the learner initialised offline on transferred data and
frozen from then on, and an *online* learner that learns from the target's own samples:

- ``combine="residual"``: the online learner learns the residual y − prior(x) and the prediction
  is prior(x) + online(x). Where the online learner has no data (an LWPR predicts 0 where no
  receptive field is active) the prediction is the prior's, and the target's data correct the
  prior's bias without having to outweigh its samples.
- ``combine="confidence"``: the online learner learns y itself and the two predictions are
  blended by their confidences (inverse-variance weights from ``predict(X, return_conf=True)``,
  which LWPR offers: its confidence is 1e20 where no receptive field is active, so the prior
  rules there). A learner that does not declare its confidence is refused.

The wrapper follows the learner protocol of ``interrobot.learning`` (``partial_fit``, ``predict``,
``predict_one``, ``update_one``, ``fit``) and pickles (``learners.save_learner`` pickles
it: it has no ``save``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone

from interrobot.exceptions import InvalidInputError, NotFittedError
from interrobot.learners.base import Ability, abilities_of, require
from interrobot.learning import is_fitted as _is_fitted
from interrobot.validation import StrOptions, validate_params


def _one(learner, x: np.ndarray) -> np.ndarray:
    if Ability.PREDICT_ONE in abilities_of(learner):
        return np.asarray(learner.predict_one(x), dtype=float).reshape(-1)
    return np.asarray(learner.predict(np.asarray(x, dtype=float)[None, :]), dtype=float).reshape(-1)


def _predict_conf(learner, X2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, n_out) predictions and confidences (standard deviations)."""
    y, c = learner.predict(X2, return_conf=True)
    y = np.asarray(y, dtype=float).reshape(len(X2), -1)
    return y, np.asarray(c, dtype=float).reshape(y.shape)


class ResidualLearner(RegressorMixin, BaseEstimator):
    """prior(x) + online(x), the online part learning the residual (or a confidence blend).

    Args:
        prior: A fitted learner, frozen: it is only ever asked to predict.
        online: The online learner (usually a fresh copy of the prior's configuration); used as
            given, and ``fit`` replaces it by a clone before training.
        combine: "residual" or "confidence" (see the module docstring).

    Attributes:
        n_outputs_: Number of outputs (from the prior).
    """

    abilities = frozenset({Ability.PREDICT_ONE, Ability.UPDATE_ONE})
    _parameter_constraints: dict = {
        "prior": "no_validation",
        "online": "no_validation",
        "combine": [StrOptions({"residual", "confidence"})],
    }

    def __init__(self, prior: Any = None, online: Any = None, combine: str = "residual") -> None:
        self.prior = prior
        self.online = online
        self.combine = combine

    def __sklearn_is_fitted__(self) -> bool:
        # The prior is fitted offline before the wrapper exists: the wrapper predicts from the
        # first period on (LearnerFeedForward asks whether a learner is fitted).
        return self.prior is not None and _is_fitted(self.prior)

    def _check(self) -> None:
        validate_params(self)
        if not self.__sklearn_is_fitted__():
            raise NotFittedError("ResidualLearner needs a fitted prior (pre-train it first)")
        if self.online is None:
            raise InvalidInputError("ResidualLearner needs an online learner, got None")

    @property
    def n_outputs_(self) -> int:
        self._check()
        n = getattr(self.prior, "n_outputs_", None)
        if n is None:
            n = np.asarray(self.prior.predict(np.zeros((1, self.prior.n_features_in_)))).size
        return int(n)

    # ------------------------------------------------------------------ prediction
    def predict(self, X: Any) -> np.ndarray:
        """Predictions (n, n_outputs) for 2-D X, (n_outputs,) for one sample (1-D X)."""
        self._check()
        X = np.asarray(X, dtype=float)
        one = X.ndim == 1
        X2 = X.reshape(1, -1) if one else X
        if self.combine == "residual":
            y = np.asarray(self.prior.predict(X2), dtype=float).reshape(len(X2), -1)
            if _is_fitted(self.online):
                y = y + np.asarray(self.online.predict(X2), dtype=float).reshape(y.shape)
        else:
            y, c = _predict_conf(self.prior, X2)
            if _is_fitted(self.online):
                yo, co = _predict_conf(self.online, X2)
                wp, wo = 1.0 / np.maximum(c, 1e-300) ** 2, 1.0 / np.maximum(co, 1e-300) ** 2
                y = (wp * y + wo * yo) / (wp + wo)
        return y[0] if one else y

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """One sample x (n,) → (n_outputs,); the learners' own fast paths where they have them."""
        if self.combine != "residual":
            return self.predict(np.asarray(x, dtype=float).reshape(-1))
        y = _one(self.prior, x)
        if getattr(self, "_online_fitted", False) or _is_fitted(self.online):
            self._online_fitted = True
            y = y + _one(self.online, x)
        return y

    # -------------------------------------------------------------------- training
    def partial_fit(self, X: Any, y: Any) -> ResidualLearner:
        """Online updates (rows in order); the prior is never changed."""
        self._check()
        X = np.asarray(X, dtype=float)
        one = X.ndim == 1
        X2 = X.reshape(1, -1) if one else X
        Y2 = np.asarray(y, dtype=float).reshape(len(X2), -1)
        if self.combine == "residual":
            Y2 = Y2 - np.asarray(self.prior.predict(X2), dtype=float).reshape(Y2.shape)
        self.online.partial_fit(X2, Y2)
        return self

    def update_one(self, x: np.ndarray, y: Any) -> None:
        """One sample x (n,), y (n_outputs,)."""
        if self.combine != "residual" or Ability.UPDATE_ONE not in abilities_of(self.online):
            self.partial_fit(np.asarray(x, dtype=float).reshape(1, -1), np.reshape(y, (1, -1)))
            return
        r = np.asarray(y, dtype=float).reshape(-1) - _one(self.prior, x)
        self.online.update_one(np.asarray(x, dtype=float), r)
        self._online_fitted = True

    def fit(self, X: Any, y: Any) -> ResidualLearner:
        """Forget the online part (a fresh clone) and learn (X, y) online; the prior stays."""
        self._check()
        self.online = clone(self.online)
        self._online_fitted = False
        return self.partial_fit(X, y)


def residual_on(prior, fresh, combine: str = "residual") -> ResidualLearner:
    """The wrapper an initialisation returns: ``prior`` pre-trained, ``fresh`` an untrained
    learner of the same configuration (e.g. the hook's learner before pre-training, cloned).
    A confidence blend needs learners that give their confidence (:class:`Ability`)."""
    if combine == "confidence":
        require(prior, Ability.CONFIDENCE, "a confidence blend of the transferred model")
    return ResidualLearner(prior=prior, online=clone(fresh), combine=combine)
