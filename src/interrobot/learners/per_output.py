"""One learner per output: :class:`PerOutput`.

A data-set rule may choose different settings for different outputs (a joint whose torque
varies faster than another's wants narrower LWPR receptive fields). LWPR's outputs are already
independent models inside one estimator, so ``PerOutput([LWPR(**s_1), ..., LWPR(**s_m)])``
predicts output j exactly as an m-output LWPR with settings s_j would (tested); the composite
only lets the settings differ.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners.base import Ability, require


class PerOutput(RegressorMixin, BaseEstimator):
    """Output j learned and predicted by ``estimators[j]`` alone, on a one-column y.

    Args:
        estimators: One unfitted learner per output, each with ``predict_one`` and
            ``update_one`` (:class:`~interrobot.learners.base.Ability`); ``fit`` and the first
            ``partial_fit`` train copies of them (``estimators_``).
    """

    abilities = frozenset({Ability.PREDICT_ONE, Ability.UPDATE_ONE})

    def __init__(self, estimators: Any = ()) -> None:
        self.estimators = estimators

    def fit(self, X: Any, y: Any) -> PerOutput:
        """Forget everything, then ``partial_fit(X, y)``."""
        self.__dict__.pop("estimators_", None)
        return self.partial_fit(X, y)

    def partial_fit(self, X: Any, y: Any) -> PerOutput:
        Y = np.asarray(y, dtype=float)
        Y = Y.reshape(len(Y), -1) if Y.ndim == 1 and len(self.estimators) == 1 else Y
        if Y.ndim != 2 or Y.shape[1] != len(self.estimators):
            raise InvalidInputError(
                f"y must have one column per estimator ({len(self.estimators)}); got shape "
                f"{Y.shape}"
            )
        if "estimators_" not in self.__dict__:
            if not self.estimators:
                raise InvalidParameterError("PerOutput needs at least one estimator")
            for e in self.estimators:
                require(e, Ability.PREDICT_ONE, "PerOutput")
                require(e, Ability.UPDATE_ONE, "PerOutput")
            self.estimators_ = [clone(e) for e in self.estimators]
        for j, e in enumerate(self.estimators_):
            e.partial_fit(X, Y[:, j : j + 1])
        return self

    def update_one(self, x: np.ndarray, y: np.ndarray) -> None:
        y = np.asarray(y, dtype=float).reshape(-1)
        if "estimators_" not in self.__dict__:  # the first sample: set up as partial_fit does
            self.partial_fit(np.asarray(x, dtype=float)[None, :], y[None, :])
            return
        for j, e in enumerate(self.estimators_):
            e.update_one(x, y[j : j + 1])

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        return np.array([np.asarray(e.predict_one(x)).reshape(-1)[0] for e in self._fitted()])

    def predict(self, X: Any) -> np.ndarray:
        """Predictions (n_samples, n_outputs) for 2-D X, or (n_outputs,) for one sample."""
        X2 = np.asarray(X, dtype=float)
        if X2.ndim == 1:
            return self.predict_one(X2)
        return np.column_stack(
            [np.asarray(e.predict(X2)).reshape(len(X2), -1)[:, 0] for e in self._fitted()]
        )

    @property
    def n_outputs_(self) -> int:
        return len(self._fitted())

    def _fitted(self) -> list:
        if "estimators_" not in self.__dict__:
            raise NotFittedError("PerOutput is not fitted yet: call fit or partial_fit first")
        return self.estimators_
