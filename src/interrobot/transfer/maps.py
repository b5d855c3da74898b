"""Transfer maps with better velocity and torque fidelity (issue 15, method (e)).

The paper's PCA + PA map (``pca_pa.PCAProcrustes``) maps velocities worse than their mean
(held-out q̇ nMSE 1.46 youbot ← pincher, seed 0). Three alternatives, all following the
:class:`~interrobot.transfer.base.TransferMap` contract; which one to use is chosen by held-out
correspondence error (``interrobot.diagnostics.heldout_group_nmse``):

- :class:`OrthogonalProcrustes`: PCA of both domains, then a rotation and one scale in the latent
  space (orthogonal Procrustes) instead of an unconstrained least-squares matrix: d² − d(d−1)/2
  fewer parameters, so less noise fitted into the weak latent directions.
- :class:`GroupwiseProcrustes`: one PCA + PA per variable group of x = (q, q̇, q̈, τ): target
  group g is mapped from source group g (or from the whole source row), so a group's map cannot
  trade its accuracy for another group's variance.
- :class:`RidgeMap`: ridge regression of each standardised target column on the standardised
  source row, optionally with the quadratic terms of the source state (q, q̇): non-linear in the
  state, linear in its parameters.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.transfer.base import (
    Standardizer,
    TransferMap,
    check_matrix,
    check_pair,
    resolve_latent_dim,
)
from interrobot.transfer.pca_pa import PCAProcrustes, _weighted_pca
from interrobot.validation import Interval, StrOptions, validate_params

GROUPS = ("q", "qd", "qdd", "tau")


def _check_four_groups(n: int, name: str) -> int:
    if n % 4:
        raise InvalidInputError(f"{name} has {n} columns; x = (q, q̇, q̈, τ) needs 4 · DoF")
    return n // 4


class OrthogonalProcrustes(TransferMap):
    """PCA of each standardised domain to d, then t ≈ c · Rᵀ s with R orthogonal and c > 0.

    With S, T the (n, d) centred latent rows, R = U Vᵀ from the SVD Sᵀ T = U Σ Vᵀ (the rotation
    that best aligns S to T), c = trace(Σ) / ‖S‖²_F with ``scale=True`` (else 1).

    Args:
        latent_dim: d in [1, min(Ds, Dt)]; None: min(Ds, Dt).
        scale: Fit the scale c (else c = 1).
        whiten: Standardise each column (as PCAProcrustes).
    """

    _parameter_constraints: dict = {
        "latent_dim": [Interval(Integral, 1, None, closed="left"), None],
        "scale": ["boolean"],
        "whiten": ["boolean"],
    }

    def __init__(self, latent_dim: int | None = None, scale: bool = True, whiten: bool = True):
        self.latent_dim = latent_dim
        self.scale = scale
        self.whiten = whiten

    def fit(self, X_source, X_target) -> OrthogonalProcrustes:
        validate_params(self)
        Xs, Xt = check_pair(X_source, X_target)
        d = resolve_latent_dim(self.latent_dim, Xs.shape[1], Xt.shape[1])
        if Xs.shape[0] < d + 1:
            raise InvalidInputError(
                f"too few correspondences: {Xs.shape[0]} rows, latent_dim={d} needs {d + 1}"
            )
        self.source_standardizer_ = Standardizer(Xs, scale=bool(self.whiten))
        self.target_standardizer_ = Standardizer(Xt, scale=bool(self.whiten))
        Zs = self.source_standardizer_.transform(Xs)
        Zt = self.target_standardizer_.transform(Xt)
        w = np.full(len(Zs), 1.0 / len(Zs))
        self.mean_s_, self.components_source_, _ = _weighted_pca(Zs, w, d)
        self.mean_t_, self.components_target_, _ = _weighted_pca(Zt, w, d)
        S = (Zs - self.mean_s_) @ self.components_source_.T
        T = (Zt - self.mean_t_) @ self.components_target_.T
        U, sig, Vt = np.linalg.svd(S.T @ T)
        self.rotation_ = U @ Vt  # (d, d): T ≈ c S R
        ss = float(np.sum(S**2))
        self.scale_ = float(sig.sum() / ss) if (self.scale and ss > 0) else 1.0
        self.n_features_source_, self.n_features_target_ = Xs.shape[1], Xt.shape[1]
        self.latent_dim_ = d
        return self

    def transform(self, X_source) -> np.ndarray:
        self._check_fitted()
        Xs = check_matrix(X_source, "X_source", self.n_features_source_)
        S = (self.source_standardizer_.transform(Xs) - self.mean_s_) @ self.components_source_.T
        Zt = self.scale_ * S @ self.rotation_ @ self.components_target_ + self.mean_t_
        return self.target_standardizer_.inverse_transform(Zt)


class GroupwiseProcrustes(TransferMap):
    """One PCA + PA map per variable group of x = (q, q̇, q̈, τ).

    Args:
        latent_dim: d of every group's map, capped at the group's dimensions; None: the largest
            (min of the two groups' columns, or of the source row and the target group with
            ``source="all"``).
        source: "same" (target group g from source group g) or "all" (from the whole source row).
        ridge: Relative ridge of each PA map (see PCAProcrustes).
    """

    _parameter_constraints: dict = {
        "latent_dim": [Interval(Integral, 1, None, closed="left"), None],
        "source": [StrOptions({"same", "all"})],
        "ridge": [Interval(Real, 0, None, closed="left")],
    }

    def __init__(self, latent_dim: int | None = None, source: str = "same", ridge: float = 1e-10):
        self.latent_dim = latent_dim
        self.source = source
        self.ridge = ridge

    def fit(self, X_source, X_target) -> GroupwiseProcrustes:
        validate_params(self)
        Xs, Xt = check_pair(X_source, X_target)
        ns = _check_four_groups(Xs.shape[1], "X_source")
        nt = _check_four_groups(Xt.shape[1], "X_target")
        self.maps_ = []
        for g in range(4):
            xs = Xs if self.source == "all" else Xs[:, g * ns : (g + 1) * ns]
            high = min(xs.shape[1], nt)
            d = high if self.latent_dim is None else min(int(self.latent_dim), high)
            self.maps_.append(
                PCAProcrustes(latent_dim=d, ridge=self.ridge).fit(
                    xs, Xt[:, g * nt : (g + 1) * nt]
                )
            )
        self.n_features_source_, self.n_features_target_ = Xs.shape[1], Xt.shape[1]
        self.n_dof_source_, self.n_dof_target_ = ns, nt
        return self

    def transform(self, X_source) -> np.ndarray:
        self._check_fitted()
        Xs = check_matrix(X_source, "X_source", self.n_features_source_)
        ns = self.n_dof_source_
        parts = [
            m.transform(Xs if self.source == "all" else Xs[:, g * ns : (g + 1) * ns])
            for g, m in enumerate(self.maps_)
        ]
        return np.hstack(parts)


class RidgeMap(TransferMap):
    """Ridge regression from the standardised source row to each standardised target column.

    Args:
        alpha: Ridge penalty on the standardised features (relative to the number of rows:
            the normal equations are (FᵀF/n + αI) W = FᵀZt/n).
        quadratic_state: Add the products of every pair of standardised source state columns
            (q, q̇: the first half of the source row), squares included: non-linear in the state.
    """

    _parameter_constraints: dict = {
        "alpha": [Interval(Real, 0, None, closed="left")],
        "quadratic_state": ["boolean"],
    }

    def __init__(self, alpha: float = 1e-3, quadratic_state: bool = False):
        self.alpha = alpha
        self.quadratic_state = quadratic_state

    def _features(self, Zs: np.ndarray) -> np.ndarray:
        if not self.quadratic_state:
            return Zs
        state = Zs[:, : Zs.shape[1] // 2]
        i, j = np.triu_indices(state.shape[1])
        return np.hstack([Zs, state[:, i] * state[:, j]])

    def fit(self, X_source, X_target) -> RidgeMap:
        validate_params(self)
        Xs, Xt = check_pair(X_source, X_target)
        self.source_standardizer_ = Standardizer(Xs)
        self.target_standardizer_ = Standardizer(Xt)
        F = self._features(self.source_standardizer_.transform(Xs))
        self.feature_mean_ = F.mean(axis=0)
        F = F - self.feature_mean_
        Zt = self.target_standardizer_.transform(Xt)
        n = len(F)
        G = F.T @ F / n + (float(self.alpha) + 1e-12) * np.eye(F.shape[1])
        self.coef_ = np.linalg.solve(G, F.T @ Zt / n)  # (n_features, Dt)
        self.intercept_ = Zt.mean(axis=0)
        if not np.all(np.isfinite(self.coef_)):
            raise InvalidParameterError(f"ridge solve is not finite; raise alpha={self.alpha}")
        self.n_features_source_, self.n_features_target_ = Xs.shape[1], Xt.shape[1]
        return self

    def transform(self, X_source) -> np.ndarray:
        self._check_fitted()
        Xs = check_matrix(X_source, "X_source", self.n_features_source_)
        F = self._features(self.source_standardizer_.transform(Xs)) - self.feature_mean_
        return self.target_standardizer_.inverse_transform(F @ self.coef_ + self.intercept_)
