"""Random Fourier features with recursive least squares (incremental sparse-spectrum regression).

A global learner to set beside LWPR's local models, after Gijsberts & Metta (2013), "Real-time
model learning using incremental sparse spectrum Gaussian process regression" (the paper's
reference [5]): features φ(x) = √(2/D) cos(W x/ℓ + b) with W ~ N(0, I), b ~ U(0, 2π), and an exact
recursive ridge regression on them. A batch of samples is folded in at once with the Woodbury
identity, which equals the sample-by-sample update.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from interrobot.exceptions import InvalidInputError, InvalidParameterError


class RFFRegressor(RegressorMixin, BaseEstimator):
    """Random-feature ridge regression, trained online.

    Args:
        n_features: Number of random features D.
        length_scale: Kernel length scale ℓ, in units of the (normalised) inputs.
        ridge: Ridge regularisation λ (the prior precision of the weights).
        norm_in: Input scaling: x is divided by it before the features (scalar or per input).
        random_state: Seed of the random features.
    """

    def __init__(
        self,
        n_features: int = 300,
        length_scale: float = 1.0,
        ridge: float = 1e-3,
        norm_in=1.0,
        random_state: int | None = 0,
    ) -> None:
        self.n_features = n_features
        self.length_scale = length_scale
        self.ridge = ridge
        self.norm_in = norm_in
        self.random_state = random_state

    def _validate_params(self) -> None:
        if int(self.n_features) < 1:
            raise InvalidParameterError(f"n_features must be >= 1, got {self.n_features}")
        if not self.length_scale > 0:
            raise InvalidParameterError(f"length_scale must be > 0, got {self.length_scale}")
        if not self.ridge > 0:
            raise InvalidParameterError(f"ridge must be > 0, got {self.ridge}")

    def _init(self, n_in: int, n_out: int) -> None:
        self._validate_params()
        norm = np.broadcast_to(np.asarray(self.norm_in, dtype=float), (n_in,))
        if np.any(norm <= 0):
            raise InvalidParameterError(f"norm_in must be > 0, got {self.norm_in}")
        rng = np.random.default_rng(self.random_state)
        D = int(self.n_features)
        self.W_ = rng.normal(size=(n_in, D)) / (self.length_scale * norm[:, None])
        self.b_ = rng.uniform(0, 2 * np.pi, size=D)
        self.P_ = np.eye(D) / self.ridge  # inverse of the regularised Gram matrix
        self.coef_ = np.zeros((D, n_out))
        self.n_features_in_ = n_in
        self.n_outputs_ = n_out
        self.n_samples_seen_ = 0

    def _features(self, X: np.ndarray) -> np.ndarray:
        return np.sqrt(2.0 / self.W_.shape[1]) * np.cos(X @ self.W_ + self.b_)

    def _check_X(self, X) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if hasattr(self, "n_features_in_") and X.shape[1] != self.n_features_in_:
            raise InvalidInputError(
                f"X has {X.shape[1]} features but the model was fitted with {self.n_features_in_}"
            )
        if not np.all(np.isfinite(X)):
            raise InvalidInputError("X contains NaN or inf")
        return X

    def partial_fit(self, X, y):
        X = self._check_X(X)
        y = np.asarray(y, dtype=float)
        if y.ndim not in (1, 2) or len(y) != len(X):
            raise InvalidInputError(
                f"y must have shape ({len(X)},) or ({len(X)}, n_outputs), got {y.shape}"
            )
        y2 = y.reshape(len(X), -1)
        if not np.all(np.isfinite(y2)):
            raise InvalidInputError("y contains NaN or inf")
        if not hasattr(self, "coef_"):
            self._init(X.shape[1], y2.shape[1])
            self.single_output_ = y.ndim == 1  # 1-D targets give 1-D predictions
        # Blocks of at most D samples keep the Woodbury system (block × block) small.
        block = self.W_.shape[1]
        for start in range(0, len(X), block):
            Phi = self._features(X[start : start + block])  # (m, D)
            PPhi = self.P_ @ Phi.T  # (D, m)
            S = np.eye(len(Phi)) + Phi @ PPhi
            K = np.linalg.solve(S, PPhi.T).T  # (D, m) gain
            self.coef_ += K @ (y2[start : start + block] - Phi @ self.coef_)
            self.P_ -= K @ PPhi.T
        self.n_samples_seen_ += len(X)
        return self

    def fit(self, X, y):
        for attr in ("coef_", "P_", "W_", "b_", "n_features_in_", "single_output_"):
            self.__dict__.pop(attr, None)
        return self.partial_fit(X, y)

    def predict(self, X):
        check_is_fitted(self, "coef_")
        X = self._check_X(X)
        out = self._features(X) @ self.coef_
        return out[:, 0] if self.single_output_ else out


def default_rff(spec, traj) -> RFFRegressor:
    """400 random features, length scale 1 on inputs scaled by the task's ranges (untuned)."""
    from interrobot.learners.base import norm_in_for

    return RFFRegressor(n_features=400, length_scale=1.0, ridge=1e-4, norm_in=norm_in_for(traj))
