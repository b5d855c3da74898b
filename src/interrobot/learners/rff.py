"""I-SSGPR: incremental sparse spectrum Gaussian process regression (random Fourier features).

After Gijsberts & Metta (2013), "Real-time model learning using incremental sparse spectrum
Gaussian process regression", Neural Networks 41 (the ICRA 2018 paper's reference [5]). The GP
with the ARD squared-exponential kernel

    k(x, x') = σf² exp(−½ Σᵢ (zᵢ − z'ᵢ)² / ℓᵢ²),   z = x / norm_in,

is approximated by D random frequencies ωⱼ ~ N(0, diag(ℓ)⁻²) (fixed by ``random_state``) and the
2D features φ(x) = √(σf²/D) [cos(Ωz), sin(Ωz)], so that k(x, x') ≈ φ(x)ᵀφ(x'). Bayesian linear
regression on φ with noise σn² gives

    A = ΦᵀΦ + σn² I = RᵀR,  w = A⁻¹Φᵀy,  mean φᵀw,  variance σn² (1 + φᵀA⁻¹φ).

Online, each sample is an exact rank-one update of the Cholesky factor R and of w, O(D²) per
sample (:func:`interrobot.learners._gp.chol_update`). The hyper-parameters ℓ (per input), σf² and
σn² are chosen on the first batch given to ``partial_fit`` (the data available before online
learning: babbling or transferred samples) by maximising the marginal likelihood of this sparse
spectrum model, with its fixed frequencies, on a random subset of the batch
(:func:`interrobot.learners._gp.ml_ssgp_hyperparameters`; an exact GP's optimum has a tiny noise
that overfits with finitely many features), then frozen, as in the paper. The length scales are
bounded below by ``min_length_scale``: fitted on babbling, the likelihood prefers length scales
far shorter than generalise to the task (docs/learners.md). The outputs share ℓ, σf², σn², the
features and R; each output has its own weights, mean and scale (the first batch's mean and
standard deviation). A first call with fewer than ``n_opt_min`` samples (learning from scratch)
keeps the given hyper-parameters, and outputs are then scaled by ``norm_out``. ``forgetting`` < 1
discounts old samples exponentially (A ← λA + φφᵀ), the prior included, as exponentially
weighted recursive least squares does. With ``per_output_variance`` each output's predictive
variance is scaled by its maximum-likelihood factor κₒ given the shared ℓ, σf², σn²
(:attr:`ISSGPR.variance_scale_`, from the running sums y_sq_ and n_eff_): the outputs share the
kernel but not their noise levels. The file format of
:meth:`ISSGPR.save` is in ``docs/learners.md``.

Example:
    >>> import numpy as np
    >>> from interrobot.learners.rff import ISSGPR
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(300, 1))
    >>> model = ISSGPR(n_features=50).fit(X, np.sin(3 * X[:, 0]))
    >>> bool(abs(model.predict(np.array([[0.5]]))[0] - np.sin(1.5)) < 0.05)
    True
"""

from __future__ import annotations

import hashlib
import math
import os
from typing import Any

import numpy as np
from numba import njit
from scipy.linalg import solve_triangular
from sklearn.base import BaseEstimator, RegressorMixin

from interrobot.exceptions import InvalidInputError
from interrobot.learners import _gp
from interrobot.learners.base import Ability, data_scales, norm_in_for
from interrobot.robots import load_robot
from interrobot.validation import Integral, Interval, Real, validate_params

__all__ = ["ISSGPR", "RFFRegressor", "default_issgpr", "default_rff"]

FILE_FORMAT = "interrobot-issgpr"
FILE_VERSION = 2  # 2 added y_sq_ and n_eff_ (version-1 files load, with unscaled variances)
_ARRAYS = (
    "omega_",
    "R_",
    "w_",
    "y_mean_",
    "y_scale_",
    "norm_in_",
    "length_scale_",
)
_ARRAYS_V2 = ("y_sq_", "n_eff_")


@njit(cache=True, nogil=True)
def _features(x, inv_norm, omega, scale, phi):  # pragma: no cover - compiled
    D = omega.shape[0]
    n = x.shape[0]
    for j in range(D):
        u = 0.0
        for i in range(n):
            u += omega[j, i] * (x[i] * inv_norm[i])
        phi[j] = scale * math.cos(u)
        phi[D + j] = scale * math.sin(u)


@njit(cache=True, nogil=True)
def _predict(x, xlim, inv_norm, omega, scale, w, y_mean, y_scale, phi, out):  # pragma: no cover
    if not _gp.all_within(x, xlim):
        return 1
    _features(x, inv_norm, omega, scale, phi)
    m, n_out = w.shape
    for o in range(n_out):
        s = 0.0
        for i in range(m):
            s += phi[i] * w[i, o]
        out[o] = y_mean[o] + y_scale[o] * s
    return 0


@njit(cache=True, nogil=True)
def _update(
    x, y, xlim, ylim, inv_norm, omega, scale, y_mean, y_scale, sqrt_lam, R, w, y_sq, n_eff, phi,
    v, g, e,
):  # pragma: no cover - compiled
    """One sample: R ← chol(λRᵀR + φφᵀ), w ← w + A⁻¹φ (y − φᵀw), with A the updated matrix
    (exact for any λ: λb + φy = (A − φφᵀ)w + φy); y_sq ← λ y_sq + yₙ², n_eff ← λ n_eff + 1
    (unless n_eff < 0: not kept). Returns 1 on non-finite data or beyond xlim, ylim."""
    if not (_gp.all_within(x, xlim) and _gp.all_near(y, y_mean, ylim)):
        return 1
    _features(x, inv_norm, omega, scale, phi)
    m, n_out = w.shape
    lam = sqrt_lam * sqrt_lam
    keep = n_eff[0] >= 0.0
    for o in range(n_out):
        s = 0.0
        for i in range(m):
            s += phi[i] * w[i, o]
        yn = (y[o] - y_mean[o]) / y_scale[o]
        e[o] = yn - s
        if keep:
            y_sq[o] = lam * y_sq[o] + yn * yn
    if keep:
        n_eff[0] = lam * n_eff[0] + 1.0
    if sqrt_lam != 1.0:
        for i in range(m):
            for j in range(i, m):
                R[i, j] *= sqrt_lam
    v[:] = phi
    _gp.chol_update(R, v, m, g)  # g = R⁻ᵀφ of the updated R
    _gp.solve_r(R, g, m)  # g = A⁻¹φ
    for i in range(m):
        for o in range(n_out):
            w[i, o] += g[i] * e[o]
    return 0


@njit(cache=True, nogil=True)
def _stream(
    X, Y, xlim, ylim, inv_norm, omega, scale, y_mean, y_scale, sqrt_lam, R, w, y_sq, n_eff, phi,
    Z, v, P, block,
):  # pragma: no cover - compiled
    """Rows in order, each predicted a priori into P, then learned: the same as :func:`_predict`
    then :func:`_update` per row, in one pass over R per row instead of two. The rows are
    learned in QR least-squares form on Z = R w (:func:`_gp.qr_rls_block`: the prediction comes
    out of the update's rotations as y − the a-priori error); w = R⁻¹Z at the end. One kernel
    call, so an interrupt finds the model as it was before or after. Returns the number of rows
    learned: fewer than len(X) when that row is non-finite or beyond xlim, ylim (it and the rest
    untouched). Z (m, n_out), v (m,) are scratch; ``block`` rows are learned per sweep over R
    (:data:`STREAM_BLOCK`)."""
    m, n_out = w.shape
    for i in range(m):  # Z = R w, R upper triangular
        for o in range(n_out):
            Z[i, o] = 0.0
        for j in range(i, m):
            for o in range(n_out):
                Z[i, o] += R[i, j] * w[j, o]
    done = _stream_rows(  # phi (the one-row scratch of _update's arguments) is not needed
        X, Y, xlim, ylim, inv_norm, omega, scale, y_mean, y_scale, sqrt_lam, R, Z, y_sq, n_eff,
        P, block,
    )
    for o in range(n_out):  # w = R⁻¹Z
        for i in range(m):
            v[i] = Z[i, o]
        _gp.solve_r(R, v, m)
        for i in range(m):
            w[i, o] = v[i]
    return done


#: Rows :func:`_stream_rows` learns per sweep over R (:func:`_gp.qr_rls_block`): R, 10 MB at
#: 800 frequencies, is read once per block instead of once per row; the rotations and their
#: order are the same, so is every bit. 32 streamed real SARCOS 15 % faster than 1 (docs/
#: learners.md).
STREAM_BLOCK = 32


@njit(cache=True, nogil=True)
def _stream_rows(
    X, Y, xlim, ylim, inv_norm, omega, scale, y_mean, y_scale, sqrt_lam, R, Z, y_sq, n_eff, P,
    block,
):  # pragma: no cover - compiled
    """:func:`_stream`'s rows, on Z, ``block`` rows per sweep over R (the rows before the first
    refused one)."""
    m, n_out = Z.shape
    lam = sqrt_lam * sqrt_lam
    keep = n_eff[0] >= 0.0
    end = X.shape[0]
    for t in range(X.shape[0]):
        if not (_gp.all_within(X[t], xlim) and _gp.all_near(Y[t], y_mean, ylim)):
            end = t
            break
    Phi = np.empty((block, m))  # the block's features
    Yb = np.empty((block, n_out))
    gamma = np.empty(block)
    for a in range(0, end, block):
        b = min(block, end - a)
        for t in range(b):
            _features(X[a + t], inv_norm, omega, scale, Phi[t])
            for o in range(n_out):
                yn = (Y[a + t, o] - y_mean[o]) / y_scale[o]
                Yb[t, o] = yn
                P[a + t, o] = yn
                if keep:
                    y_sq[o] = lam * y_sq[o] + yn * yn
            if keep:
                n_eff[0] = lam * n_eff[0] + 1.0
        _gp.qr_rls_block(R, Phi, b, m, Z, Yb, gamma, sqrt_lam)
        for t in range(b):
            for o in range(n_out):
                P[a + t, o] = y_mean[o] + y_scale[o] * (P[a + t, o] - Yb[t, o] / gamma[t])
    return end


class ISSGPR(_gp.KernelEstimatorMixin, RegressorMixin, BaseEstimator):
    """Incremental sparse spectrum GP regression (Gijsberts & Metta 2013), trained online.

    Hyper-parameters are only stored here; they are validated and frozen at the first
    ``partial_fit`` (or ``fit``).

    Args:
        n_features: Number of random frequencies D (2D features, O(D²) per update).
        length_scale: ARD length scale(s) ℓ in units of x / norm_in: scalar or (n_features_in,).
            The start of the likelihood search, and the value used from scratch.
        signal_var: Signal variance σf² in units of the scaled outputs (start / from scratch).
        noise_var: Noise variance σn² in units of the scaled outputs (start / from scratch).
        optimize: Maximise the marginal likelihood on the first batch if it has at least
            ``n_opt_min`` samples.
        min_length_scale: Lower bound of the optimised length scales, in units of x / norm_in
            (with the default norm_in of the factories: a fraction of the task's range).
        n_opt_min: Smallest first batch the hyper-parameters are optimised on.
        n_opt_max: Size of the random subset of the first batch the likelihood is computed on
            (an exact GP: O(n_opt_max³) per iteration).
        forgetting: Forgetting factor λ in (0, 1]; 1 = none (the published algorithm).
        norm_in: Input scale(s): the kernel sees x / norm_in; scalar or (n_features_in,).
        norm_out: Output scale(s) when the hyper-parameters are not optimised (from scratch);
            scalar or (n_outputs,). An optimised model scales by the first batch's std instead.
        random_state: Seed of the frequencies and of the likelihood's subset.
        per_output_variance: Scale each output's predictive variance by its maximum-likelihood
            factor :attr:`variance_scale_` (the mean is unchanged); False: the shared σn²'s.

    Attributes:
        n_features_in_: Number of inputs.
        n_outputs_: Number of outputs.
        length_scale_: (n_features_in_,) ℓ in use; signal_var_, noise_var_: σf², σn² in use.
        optimized_: Whether they came from the marginal likelihood.
        omega_: (D, n_features_in_) frequencies (of z = x / norm_in).
        R_: (2D, 2D) upper Cholesky factor of A; w_: (2D, n_outputs_) weights.
        y_mean_, y_scale_: (n_outputs_,) output offset and scale.
        y_sq_: (n_outputs_,) forgetting sum of the scaled outputs' squares; n_eff_: (1,) the
            forgetting count of samples (−1: not known, a version-1 file).
        variance_scale_: (n_outputs_,) factor of each output's predictive variance.
        n_samples_seen_: Number of samples learned.
    """

    _fitted_attribute = "w_"  # present once fitted (see _gp.KernelEstimatorMixin)
    _file_format, _file_version = FILE_FORMAT, FILE_VERSION
    _file_versions_read = (1, 2)
    abilities = frozenset(
        {Ability.PREDICT_ONE, Ability.UPDATE_ONE, Ability.LEARN_STREAM, Ability.SAVE,
         Ability.PREDICTIVE_STD}
    )
    _parameter_constraints: dict = {
        "n_features": [Interval(Integral, 1, None, closed="left")],
        "length_scale": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "signal_var": [Interval(Real, 0, None, closed="neither")],
        "noise_var": [Interval(Real, 0, None, closed="neither")],
        "optimize": ["boolean"],
        "min_length_scale": [Interval(Real, 0, None, closed="left")],
        "n_opt_min": [Interval(Integral, 2, None, closed="left")],
        "n_opt_max": [Interval(Integral, 2, None, closed="left")],
        "forgetting": [Interval(Real, 0, 1, closed="right")],
        "norm_in": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "norm_out": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "random_state": [Interval(Integral, 0, None, closed="left"), None],
        "per_output_variance": ["boolean"],
    }

    def __init__(
        self,
        n_features: int = 100,
        length_scale: Any = 1.0,
        signal_var: float = 1.0,
        noise_var: float = 1e-2,
        optimize: bool = True,
        min_length_scale: float = 1.0,
        n_opt_min: int = 100,
        n_opt_max: int = 500,
        forgetting: float = 1.0,
        norm_in: Any = 1.0,
        norm_out: Any = 1.0,
        random_state: int | None = 0,
        per_output_variance: bool = True,
    ) -> None:
        self.n_features = n_features
        self.length_scale = length_scale
        self.signal_var = signal_var
        self.noise_var = noise_var
        self.optimize = optimize
        self.min_length_scale = min_length_scale
        self.n_opt_min = n_opt_min
        self.n_opt_max = n_opt_max
        self.forgetting = forgetting
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.random_state = random_state
        self.per_output_variance = per_output_variance

    # ------------------------------------------------------------------ training

    def fit(self, X: Any, y: Any) -> ISSGPR:
        """Forget everything, then ``partial_fit(X, y)``."""
        self.reset()
        return self.partial_fit(X, y)

    def reset(self) -> ISSGPR:
        """Drop all learned state (the next ``partial_fit`` re-reads the hyper-parameters)."""
        for name in list(vars(self)):
            if (name.endswith("_") and not name.startswith("__")) or name.startswith("_k_"):
                delattr(self, name)
        return self

    def partial_fit(self, X: Any, y: Any) -> ISSGPR:
        """Learn a batch of samples, in order: X (n, n_features_in), y (n,) or (n, n_outputs).

        The first call initialises the model (and optimises the hyper-parameters on a batch of at
        least ``n_opt_min`` samples); later calls are exact sequential rank-one updates.
        """
        first = not hasattr(self, "w_")
        if first:
            validate_params(self)
        X2, y = _gp.validate_xy(self, X, y, reset=first)
        Y2 = y.reshape(len(X2), -1)
        if first:
            try:
                self._initialize(X2, Y2, y.ndim == 1)
            except InvalidInputError:
                self.reset()  # as unfitted as before the call (validate_data set n_features_in_)
                raise
            return self
        if Y2.shape[1] != self.n_outputs_:
            raise InvalidInputError(
                f"y has {Y2.shape[1]} outputs but the model was fitted with {self.n_outputs_}"
            )
        for i in range(len(X2)):
            self._update_checked(X2[i], Y2[i])
        return self

    def update_one(self, x: np.ndarray, y: np.ndarray) -> None:
        """Fast path of ``partial_fit`` for one sample: x (n_features_in,), y (n_outputs,)."""
        k = getattr(self, "_k_args", None)
        if k is None:
            self.partial_fit(np.reshape(x, (1, -1)), np.reshape(y, (1, -1)))
            return
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if x.shape != (self.n_features_in_,) or y.shape != (self.n_outputs_,):
            raise InvalidInputError(
                f"update_one expects x of shape ({self.n_features_in_},) and y of shape "
                f"({self.n_outputs_},); got {x.shape} and {y.shape}"
            )
        self._update_checked(x, y)

    def learn_stream(self, X: Any, y: Any) -> np.ndarray:
        """Predict each row of X, then learn it, in order: the predictions (n, n_outputs) before
        each row was learned, as ``predict_one`` then ``update_one`` per row would give (to
        rounding), at about half the cost per row (:func:`_stream`). The model must be fitted.
        A row beyond the model's range or with a non-finite y is refused as ``update_one``
        refuses it, the rows before it learned; an X with NaN or inf is refused before any row."""
        self._check_fitted()
        X2 = np.ascontiguousarray(_gp.validate_x(self, X), dtype=np.float64)
        Y2 = np.ascontiguousarray(np.asarray(y, dtype=np.float64).reshape(len(X2), -1))
        if Y2.shape[1] != self.n_outputs_:
            raise InvalidInputError(
                f"y has {Y2.shape[1]} outputs but the model was fitted with {self.n_outputs_}"
            )
        m, n_out = self.w_.shape
        P = np.empty_like(Y2)
        done = _stream(X2, Y2, *self._k_args, np.empty((m, n_out)), np.empty(m), P,
                       STREAM_BLOCK)  # fmt: skip
        self.n_samples_seen_ += done
        if done < len(X2):
            _gp.refuse_sample(self, X2[done], Y2[done])
        return P

    def _update_checked(self, x: np.ndarray, y: np.ndarray) -> None:
        if _update(x, y, *self._k_args, self._k_v, self._k_g, self._k_e):
            _gp.refuse_sample(self, x, y)
        self.n_samples_seen_ += 1

    def _initialize(self, X: np.ndarray, Y: np.ndarray, y_1d: bool) -> None:
        n, n_in = X.shape
        n_out = Y.shape[1]
        norm_in = _gp.positive_vector(self.norm_in, n_in, "norm_in")
        _gp.check_scale(self, X, norm_in, "X", "norm_in")
        norm_out = _gp.positive_vector(self.norm_out, n_out, "norm_out")
        _gp.check_scale(self, Y, norm_out, "y", "norm_out")
        ell = _gp.positive_vector(self.length_scale, n_in, "length_scale")
        sf2, sn2 = float(self.signal_var), float(self.noise_var)
        Z = X / norm_in
        self.optimized_ = bool(self.optimize) and n >= self.n_opt_min
        D = int(self.n_features)
        W = np.random.default_rng(self.random_state).standard_normal((D, n_in))
        if self.optimized_:
            self.y_mean_ = Y.mean(axis=0)
            std = Y.std(axis=0)
            self.y_scale_ = np.where(std > 0, std, 1.0)
            Yn = (Y - self.y_mean_) / self.y_scale_
            ell, sf2, sn2 = _gp.ml_ssgp_hyperparameters(
                Z, Yn, W, ell, sf2, sn2, int(self.n_opt_max), self.random_state,
                float(self.min_length_scale),
            )
        else:
            self.y_mean_ = np.zeros(n_out)
            self.y_scale_ = norm_out
            Yn = Y / self.y_scale_
        self.norm_in_ = norm_in
        self.length_scale_ = ell
        self.signal_var_, self.noise_var_ = sf2, sn2
        self.omega_ = W / ell
        # The batch solution with exponential weights λ^(n-1-i); equals n sequential updates.
        lam = float(self.forgetting)
        wts = lam ** np.arange(n - 1, -1, -1.0)
        A = (sn2 * lam**n) * np.eye(2 * D)
        b = np.zeros((2 * D, n_out))
        for s in range(0, n, 4096):
            Phi = self._phi(Z[s : s + 4096])
            Pw = Phi * wts[s : s + 4096, None]
            A += Pw.T @ Phi
            b += Pw.T @ Yn[s : s + 4096]
        self.y_sq_ = wts @ (Yn * Yn)
        self.n_eff_ = np.array([wts.sum()])
        self.R_ = np.ascontiguousarray(_cholesky_upper(A))
        self.w_ = np.ascontiguousarray(_cho_solve(self.R_, b))
        self.n_features_in_, self.n_outputs_ = n_in, n_out
        self.single_output_ = bool(y_1d)
        self.n_samples_seen_ = n
        self._bind()

    def _phi(self, Z: np.ndarray) -> np.ndarray:
        U = Z @ self.omega_.T
        return math.sqrt(self.signal_var_ / self.omega_.shape[0]) * np.hstack(
            [np.cos(U), np.sin(U)]
        )

    def _bind(self) -> None:
        """Cache the kernels' arguments and scratch vectors (building them per call costs more
        than the kernel for one sample); rebuilt on load and unpickling."""
        m = self.R_.shape[0]
        scale = math.sqrt(self.signal_var_ / self.omega_.shape[0])
        self._k_inv_norm = 1.0 / self.norm_in_
        self._k_phi = np.zeros(m)
        self._k_v = np.zeros(m)
        self._k_g = np.zeros(m)
        self._k_e = np.zeros(self.n_outputs_)
        self._k_xlim = _gp.MAX_SCALE * self.norm_in_
        self._k_args = (
            self._k_xlim,
            _gp.MAX_SCALE * self.y_scale_,
            self._k_inv_norm,
            self.omega_,
            scale,
            self.y_mean_,
            self.y_scale_,
            math.sqrt(float(self.forgetting)),
            self.R_,
            self.w_,
            self.y_sq_,
            self.n_eff_,
            self._k_phi,
        )
        self._k_pred = (
            self._k_xlim,
            self._k_inv_norm,
            self.omega_,
            scale,
            self.w_,
            self.y_mean_,
            self.y_scale_,
            self._k_phi,
        )

    # ---------------------------------------------------------------- prediction

    def predict(self, X: Any, return_std: bool = False) -> Any:
        """Predictive mean for X (n, n_features_in), and with ``return_std`` the predictive
        standard deviation of a new measurement (noise included), in the units of y.

        Returns (n,) arrays for a model fitted with a 1-D y, else (n, n_outputs).
        """
        self._check_fitted()
        X2 = _gp.validate_x(self, X)
        _gp.check_scale(self, X2, self.norm_in_, "X", "norm_in")
        Phi = self._phi(X2 / self.norm_in_)
        mean = self.y_mean_ + self.y_scale_ * (Phi @ self.w_)
        if return_std:

            V = solve_triangular(self.R_, Phi.T, trans="T", lower=False, check_finite=False)
            var = self.noise_var_ * (1.0 + np.sum(V * V, axis=0))
            std = np.sqrt(var[:, None] * self.variance_scale_) * self.y_scale_
        if self.single_output_:
            mean = mean[:, 0]
            std = std[:, 0] if return_std else None
        return (mean, std) if return_std else mean

    @property
    def variance_scale_(self) -> np.ndarray:
        """(n_outputs_,) factor κₒ of each output's predictive variance: the maximum-likelihood
        scale of output o's covariance given the shared kernel and noise,
        yₒᵀ(ΦΦᵀ + σn²I)⁻¹yₒ / n = (y_sqₒ − bₒᵀwₒ) / (σn² n) by Woodbury, with bₒᵀwₒ = |R wₒ|²
        (forgetting: the same with the discounted sums, the prior's discount neglected). Ones
        with ``per_output_variance=False`` or a version-1 file (n_eff_ < 0)."""
        self._check_fitted()
        n = float(self.n_eff_[0])
        if not self.per_output_variance or n < 0:
            return np.ones(self.n_outputs_)
        fitted = np.sum((self.R_ @ self.w_) ** 2, axis=0)
        return _gp.ml_variance_scale((self.y_sq_ - fitted) / self.noise_var_, n)

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """Fast path of ``predict`` for one sample x (n_features_in,) → (n_outputs,)."""
        k = getattr(self, "_k_pred", None)
        if k is None:
            self._check_fitted()
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.n_features_in_,):
            raise InvalidInputError(
                f"predict_one expects x of shape ({self.n_features_in_},); got {x.shape}"
            )
        out = np.empty(self.n_outputs_)
        if _predict(x, *k, out):
            _gp.refuse_sample(self, x, None)
        return out

    # ------------------------------------------------------------ save and load

    def save(self, path: str | os.PathLike) -> None:
        """Write the fitted model to an ``.npz`` file (format in docs/learners.md), atomically."""
        self._check_fitted()
        self._save_npz(path, {name: getattr(self, name) for name in _ARRAYS + _ARRAYS_V2})

    @classmethod
    def load(cls, path: str | os.PathLike) -> ISSGPR:
        """Read a model written by :meth:`save`; it predicts exactly as the saved one.

        Raises:
            InvalidInputError: not such a file, another version, or inconsistent contents.
        """
        model, meta, arrays, where = cls._read_npz(
            path, _ARRAYS, dtype=np.float64, optional=_ARRAYS_V2
        )
        n_in, n_out, D = model.n_features_in_, model.n_outputs_, int(model.n_features)
        if meta["version"] == 1:  # no sums for the variance scales: unscaled, as it predicted
            arrays["y_sq_"], arrays["n_eff_"] = np.zeros(n_out), np.array([-1.0])
        missing = [name for name in _ARRAYS_V2 if name not in arrays]
        if missing:
            raise InvalidInputError(f"{where!r} is not an {FILE_FORMAT} file: no {missing[0]}")
        _gp.check_arrays(
            where,
            arrays,
            dict(
                omega_=(D, n_in),
                R_=(2 * D, 2 * D),
                w_=(2 * D, n_out),
                y_mean_=(n_out,),
                y_scale_=(n_out,),
                norm_in_=(n_in,),
                length_scale_=(n_in,),
                y_sq_=(n_out,),
                n_eff_=(1,),
            ),
        )
        for name, a in arrays.items():
            setattr(model, name, a)
        if np.any(np.diag(model.R_) <= 0) or np.any(model.y_scale_ <= 0):
            raise InvalidInputError(f"{where!r}: R_ or y_scale_ is not positive")
        model._bind()
        return model



#: The former name of this learner (registry key ``rff``); the same class.
RFFRegressor = ISSGPR


def _cholesky_upper(A: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.cholesky(A).T
    except np.linalg.LinAlgError:
        raise InvalidInputError(
            "the feature Gram matrix is not positive definite (noise_var too small for the "
            "forgetting over this batch?)"
        ) from None


def _cho_solve(R: np.ndarray, B: np.ndarray) -> np.ndarray:

    return solve_triangular(R, solve_triangular(R, B, trans="T"), check_finite=False)


def default_issgpr(spec, traj) -> ISSGPR:
    """The default I-SSGPR of a robot for a task.

    Inputs are scaled by the task's range (:func:`interrobot.learners.base.norm_in_for`'s
    rule) and outputs by the robot's torque limits; from scratch the length scale is 1 range and
    σn²/σf² = 1e-2; a first batch of ≥ 100 samples replaces them by the marginal-likelihood
    optimum. The number of frequencies was chosen by E7-select (docs/protocol.md).

    Args:
        spec: The robot's :class:`~interrobot.robots.spec.RobotSpec`.
        traj: The task's :class:`~interrobot.trajectories.JointTrajectory`.
    """
    norm_in, norm_out = task_scales(spec, traj)
    return ISSGPR(**issgpr_settings(spec), norm_in=norm_in, norm_out=norm_out)


def issgpr_settings(spec) -> dict:
    """I-SSGPR's settings beyond the class defaults (the same for every robot)."""
    # D = 200 frequencies (400 features): chosen by E7-select (arm3, seeds 0-4; docs/learners.md).
    return {"n_features": 200}


#: Rows the data-set rule fits the kernel on (the learners' own n_opt_max; the exact GP's
#: likelihood is O(n³) per step: about 40 s for 500 rows of real SARCOS here).
DATA_KERNEL_ROWS = 500


def data_kernel(X: np.ndarray, Y: np.ndarray, seed: int, hyper=None) -> dict:
    """The GP learners' kernel and scales for a recorded data set (docs/offline.md): inputs and
    outputs scaled by their training-set standard deviations (outputs not centred: with the
    kernel given, the learners' prior mean is 0), then ℓ (per input), σf², σn² maximising an
    exact GP's marginal likelihood (shared by the outputs) on at most
    :data:`DATA_KERNEL_ROWS` rows drawn with ``seed`` from the hyper-parameter split when the
    data set has one, else from the training rows; frozen (``optimize=False``)."""
    norm_in, norm_out = data_scales(X, Y)
    Xh, Yh = (X, Y) if hyper is None else hyper
    h = hashlib.sha256()
    for a in (X, Y) if hyper is None else (X, Y, Xh, Yh):  # the rows fitted on, hashed once
        h.update(repr(a.shape).encode() + np.ascontiguousarray(a, dtype=np.float64).tobytes())
    key = (h.hexdigest(), int(seed))
    if key not in _DATA_KERNELS:  # the three GP-kernel rules of one data set fit it once
        _DATA_KERNELS.clear()
        _DATA_KERNELS[key] = _gp.ml_hyperparameters(
            Xh / norm_in, Yh / norm_out, np.ones(X.shape[1]), 1.0, 1e-2, DATA_KERNEL_ROWS, seed,
            _gp.LENGTH_SCALE_BOUNDS[0],
        )
    ell, sf2, sn2 = _DATA_KERNELS[key]
    return {"length_scale": ell.copy(), "signal_var": sf2, "noise_var": sn2, "optimize": False,
            "norm_in": norm_in, "norm_out": norm_out, "random_state": seed}  # fmt: skip


#: The last data set's kernel (:func:`data_kernel`), by the data's SHA-256 and the seed.
_DATA_KERNELS: dict = {}


#: Floating-point work a streamed row (predict, then learn) may cost on a recorded data set: the
#: 1 ms of a 1 kHz control loop at 8 Gflop/s, 80 % of the 10 Gflop/s the streaming kernel
#: sustained on the 2-core machine issue 25's goal is judged on (benchmarks/offline_bench.py).
#: Declared, not measured at run time: the same data set gets the same D on every machine.
DATA_ROW_FLOPS = 8e6


def stream_flops(n_features: int, n_in: int, n_out: int) -> int:
    """Floating-point work of one row through :meth:`ISSGPR.learn_stream` with D =
    ``n_features`` frequencies (m = 2D features): 6 per rotated entry of R (m(m − 1)/2) and of
    the outputs' columns (m · n_out), and the frequencies' projections (2 D n_in; the cosines and
    sines, O(D), are left out)."""
    m = 2 * n_features
    return 3 * m * (m - 1) + 6 * m * n_out + 2 * n_features * n_in


def data_n_features(n_in: int, n_out: int, budget: float = DATA_ROW_FLOPS) -> int:
    """I-SSGPR's number of frequencies on a recorded data set: the most, in steps of 100 (at
    least 100), whose streamed row fits ``budget`` (:func:`stream_flops`). More frequencies
    approximate the kernel better at a cost growing as D², so the compute budget, not the data,
    bounds them: 800 at 21 inputs and 7 outputs."""
    d = 100
    while stream_flops(d + 100, n_in, n_out) <= budget:
        d += 100
    return d


def issgpr_data_settings(X: np.ndarray, Y: np.ndarray, seed: int, hyper=None) -> dict:
    """I-SSGPR's settings for a recorded data set (``interrobot offline``): :func:`data_kernel`,
    the frequencies drawn with ``seed``, and D by the compute budget (:func:`data_n_features`);
    the stream is learned from its first sample. (The sparse spectrum model's own likelihood,
    which a first batch is fitted by, collapsed on real SARCOS from ℓ = 1 at 21 inputs: σn² at
    its bound 1 and test nMSE 2.4, against 0.011 with the exact GP's kernel; docs/offline.md.)"""
    return {"n_features": data_n_features(X.shape[1], Y.shape[1]), **data_kernel(X, Y, seed, hyper)}


#: Registry key ``rff`` keeps working: it is I-SSGPR with the defaults above.
default_rff = default_issgpr


def task_scales(spec, traj) -> tuple[np.ndarray, np.ndarray]:
    """Input scales (each input's range over the task, a tenth of its group's mean range for
    inputs that barely move) and output scales (the torque limits [N·m]) of a robot's task."""
    norm_in = norm_in_for(traj)
    norm_out = np.asarray(load_robot(spec).torque_limits, dtype=float).copy()
    return norm_in, norm_out
