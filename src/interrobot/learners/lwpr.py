"""Locally weighted projection regression (LWPR), incremental and fast.

LWPR (Vijayakumar, D'Souza & Schaal, Neural Computation 2005) predicts with a normalised,
activation-weighted mix of local linear models ("receptive fields", RFs). Each RF fits its model
by incremental weighted partial least squares and adapts the size and shape of its Gaussian (or
BiSquare) neighbourhood by gradient descent on a leave-one-out cost (with ``regression="rls"``
each RF fits all inputs by recursive least squares instead, RFWR's local model). RFs are created
where no RF is active enough and pruned where two overlap too much. Every output dimension has
its own, independent set of RFs.

The sequential updates run in numba kernels (:mod:`interrobot.learners._lwpr_kernels`), one call per
batch. The algorithm, the parameters and the file format are documented in ``docs/lwpr.md``.

Example:
    >>> import numpy as np
    >>> from interrobot.learners.lwpr import LWPR
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(2000, 1))
    >>> model = LWPR(init_D=50.0, init_alpha=100.0).fit(X, np.sin(3 * X[:, 0]))
    >>> bool(abs(model.predict(np.array([[0.5]]))[0] - np.sin(1.5)) < 0.05)
    True
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners import _lwpr_file as F
from interrobot.learners import _lwpr_kernels as K
from interrobot.learners.base import Ability, data_scales, norm_in_for, validation_scores
from interrobot.learners.rff import data_kernel
from interrobot.robots import load_robot
from interrobot.robots.autosetup import friction_share, star_trajectories
from interrobot.storage import json_types, save_npz_atomic
from interrobot.validation import Interval, Real, StrOptions, validate_params

__all__ = ["LWPR", "load"]

FILE_FORMAT = F.FILE_FORMAT
FILE_VERSION = F.FILE_VERSION
_INITIAL_CAPACITY = 16
# Radius of the single-sample paths' candidate cache as a fraction of a new RF's reach (where its
# activation falls below the update's floor); measured on the youbot and arm6 loops, see
# docs/lwpr.md "Speed". Affects speed only, never a result.
CACHE_RADIUS = 0.5
# Largest |x / norm_in| and |y / norm_out| accepted: the kernels square and multiply these (sums
# of squares, metric gradients), and at 1e154 a square overflows; realistic values are < 1e6.
MAX_SCALE = 1e100
_F8 = np.dtype(np.float64)
_KERNELS = {"gaussian": K.GAUSSIAN, "bisquare": K.BISQUARE}
_DIST_GRADIENTS = {"leading": K.GRAD_LEADING, "full": K.GRAD_FULL}
_REGRESSIONS = {"pls": K.PLS, "rls": K.RLS}
_ADD_RULES = {"count": K.ADD_COUNT, "library": K.ADD_LIBRARY}
_FALLBACKS = {"zero": K.FALLBACK_ZERO, "nearest": K.FALLBACK_NEAREST}
# Smallest init_S2 of rls RFs: their inverse covariance starts at I / init_S2 and each update
# forms products of two of its columns, which overflow (NaN) from about 1e-150 on and lose all
# precision long before; PLS's default 1e-10 is still fine.
RLS_MIN_S2 = 1e-12
# Learned arrays, in the order of the kernels' arguments; all are saved by save().
_STATE = (
    "gstat",
    "n_rf",
    "n_pruned",
    "rf_c",
    "rf_M",
    "rf_md",
    "rf_mat",
    "rf_vec",
    "rf_sc",
    "rf_int",
)
# Derived per-process caches, never saved or pickled.
_CACHED = (
    "_k_fit", "_k_pred", "_no_conf", "_ws", "_lim2", "_cidx", "_cint", "_cfl", "_act", "_one_shapes"
)
_RF_ARRAYS = ("rf_c", "rf_M", "rf_md", "rf_mat", "rf_vec", "rf_sc", "rf_int")


class LWPR(RegressorMixin, BaseEstimator):
    """Incremental LWPR regressor with the reference library's parameters and defaults.

    All hyper-parameters are keyword-only and are only stored here; they are validated and frozen
    at the first ``partial_fit`` (or ``fit``) and ignored by later ``partial_fit`` calls until the
    next ``fit``/``reset``.

    Args:
        init_D: Initial distance metric of new RFs, in normalised input units: a scalar r (r·I),
            a vector (its diagonal) or a symmetric positive-definite (n, n) matrix.
        init_alpha: Initial learning rate of every element of M (D = MᵀM): a scalar or (n, n).
        w_gen: A new RF is created where no activation exceeds this; in (0, 1).
        w_prune: If two RFs both exceed this activation, one is removed; in (0, 1], 1 = never.
        diag_only: Adapt only the diagonal of D.
        update_D: Adapt D at all.
        meta: Adapt the learning rates (incremental delta-bar-delta).
        meta_rate: Learning rate of the meta adaptation; > 0.
        penalty: Smoothness penalty on D (the cost has penalty / n · ΣD²); >= 0.
        init_lambda: Initial forgetting factor; in (0, 1].
        final_lambda: Forgetting factor approached over time; in (0, 1].
        tau_lambda: Rate of the schedule λ ← τλ + λ_final(1 − τ); in [0, 1].
        init_S2: Initial value of the projections' sums of squares (regularises 1/SS); > 0.
        add_threshold: A projection is added when the last one cut the leave-one-out error by
            more than this factor; > 0.
        norm_in: Input scale(s): the model sees x / norm_in; > 0, scalar or (n,). Use the
            expected range of each input.
        norm_out: Output scale(s): the model sees y / norm_out; > 0, scalar or (n_outputs,).
        kernel: "gaussian" or "bisquare".
        dist_gradient: Gradient of the leave-one-out cost used to adapt D: "leading" (the
            sample's own term only; the default: stable in the closed loop) or "full" (the
            paper's, with the H and R memory traces and the reference library's error
            statistics: better on cross 2D, but late single-trial error spikes in the closed
            loop, docs/lwpr.md). See docs/lwpr.md.
        regression: Each RF's local linear model: "pls" (the paper's incremental partial least
            squares, projections added as they pay) or "rls" (all inputs at once by weighted
            recursive least squares, the local model of RFWR, Schaal & Atkeson 1998: exact after
            each sample, where PLS needs passes to converge, at O(n²) per update instead of
            O(R n); ``init_S2`` is then its ridge prior, so set it, e.g. 0.01, rather than PLS's
            1e-10). Needs dist_gradient "leading" (the full gradient's traces are PLS's).
        add_rule: When a PLS projection may be added (if the last one cut the leave-one-out
            error by more than ``add_threshold``): "count" (once it has seen 2n samples) or
            "library" (the reference library's test: its forgetting-weighted count n(1 − λ) >
            0.5, about 500 samples at λ = 0.999, and 99 % of the first projection's count).
        fallback: The prediction where no trustworthy RF is active above the cutoff: "zero"
            (the paper's and the reference library's: 0) or "nearest" (the local linear
            prediction of the trustworthy RF nearest in its own metric, (x − c)ᵀD(x − c); an
            extrapolation, so the confidence there stays 1e20). See docs/lwpr.md.

    Attributes:
        n_features_in_: Number of inputs n.
        n_outputs_: Number of outputs.
        n_receptive_fields_: (n_outputs,) number of RFs per output.
        n_pruned_: (n_outputs,) number of RFs pruned so far per output.
        n_data_: Number of training samples seen.
        mean_x_, var_x_: (n,) mean and variance of the raw training inputs.
    """

    # Declarative constraints (interrobot.validation); the other parameters are checked by
    # _validated, which also brings the array-valued ones to their final shape.
    abilities = frozenset(
        {
            Ability.PREDICT_ONE,
            Ability.UPDATE_ONE,
            Ability.UPDATE_PREDICT_ONE,
            Ability.SAVE,
            Ability.DISCOUNT,
            Ability.CONFIDENCE,
            Ability.RECEPTIVE_FIELDS,
        }
    )
    # Every hyper-parameter, checked by validate_params; the arrays' shapes depend on the data
    # (n inputs, n_out outputs) and are checked when it is known (_validated).
    _parameter_constraints: dict[str, list[Any]] = {
        "init_D": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "init_alpha": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "w_gen": [Interval(Real, 0, 1, closed="neither")],
        "w_prune": [Interval(Real, 0, 1, closed="right")],
        "diag_only": ["boolean"],
        "update_D": ["boolean"],
        "meta": ["boolean"],
        "meta_rate": [Interval(Real, 0, None, closed="neither")],
        "penalty": [Interval(Real, 0, None, closed="left")],
        "init_lambda": [Interval(Real, 0, 1, closed="right")],
        "final_lambda": [Interval(Real, 0, 1, closed="right")],
        "tau_lambda": [Interval(Real, 0, 1, closed="both")],
        "init_S2": [Interval(Real, 0, None, closed="neither")],
        "add_threshold": [Interval(Real, 0, None, closed="neither")],
        "norm_in": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "norm_out": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "kernel": [StrOptions(set(_KERNELS), ignore_case=True)],
        "dist_gradient": [StrOptions(set(_DIST_GRADIENTS))],
        "regression": [StrOptions(set(_REGRESSIONS))],
        "add_rule": [StrOptions(set(_ADD_RULES))],
        "fallback": [StrOptions(set(_FALLBACKS))],
    }

    def __init__(
        self,
        *,
        init_D: Any = 25.0,
        init_alpha: Any = 50.0,
        w_gen: float = 0.1,
        w_prune: float = 1.0,
        diag_only: bool = True,
        update_D: bool = True,
        meta: bool = False,
        meta_rate: float = 250.0,
        penalty: float = 1e-6,
        init_lambda: float = 0.999,
        final_lambda: float = 0.99999,
        tau_lambda: float = 0.9999,
        init_S2: float = 1e-10,
        add_threshold: float = 0.5,
        norm_in: Any = 1.0,
        norm_out: Any = 1.0,
        kernel: str = "gaussian",
        dist_gradient: str = "leading",
        regression: str = "pls",
        add_rule: str = "count",
        fallback: str = "zero",
    ) -> None:
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.diag_only = diag_only
        self.update_D = update_D
        self.meta = meta
        self.meta_rate = meta_rate
        self.penalty = penalty
        self.init_lambda = init_lambda
        self.final_lambda = final_lambda
        self.tau_lambda = tau_lambda
        self.init_S2 = init_S2
        self.add_threshold = add_threshold
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.kernel = kernel
        self.dist_gradient = dist_gradient
        self.regression = regression
        self.add_rule = add_rule
        self.fallback = fallback

    # ------------------------------------------------------------------ training

    def fit(self, X: Any, y: Any) -> LWPR:
        """Forget everything, then ``partial_fit(X, y)``: one pass over the samples in order.

        X must be 2-D (n_samples, n_features) with at least one sample.
        """
        X2 = _as_float_array(X, "X")
        if X2.ndim != 2:
            raise InvalidInputError(
                f"fit expects a 2-D X (n_samples, n_features); got shape {X2.shape}. "
                "Use partial_fit or update_one for a single sample."
            )
        if X2.shape[0] == 0:
            raise InvalidInputError(
                f"X has 0 sample(s) (shape={X2.shape}) while a minimum of 1 is required."
            )
        self.reset()
        return self.partial_fit(X2, y)

    def reset(self) -> LWPR:
        """Drop all learned state (the next ``partial_fit`` re-reads the hyper-parameters)."""
        for name in list(vars(self)):
            learned = name.endswith("_") and not name.startswith("__")
            if learned or name.startswith("_s_") or name in _CACHED + ("_y_1d",):
                delattr(self, name)
        return self

    def partial_fit(self, X: Any, y: Any) -> LWPR:
        """Sequential updates with one sample (1-D ``X``) or many (2-D ``X``, rows in order).

        ``y``: a scalar or (n_outputs,) for one sample; (n_samples,) or (n_samples, n_outputs)
        for many. Non-finite values raise :class:`InvalidInputError` and leave the model unchanged.
        """
        if np.ndim(X) == 1 and self._update_fast(X, y):
            return self
        X2, Y2, y_1d = self._check_xy(X, y)
        if not hasattr(self, "n_features_in_"):
            # Later calls leave the finiteness check to the kernel; this one must not initialise.
            _check_finite(X2, Y2)
            self._initialize(X2.shape[1], Y2.shape[1], y_1d)
            try:
                self._check_scale(X2, Y2)
            except InvalidInputError:
                self.reset()  # as unfitted as before the call
                raise
        elif Y2.shape[1] != self.n_outputs_:
            raise InvalidInputError(
                f"y has {Y2.shape[1]} outputs but the model was fitted with {self.n_outputs_}"
            )
        else:
            self._check_scale(X2, Y2)
        self._run(X2, Y2)
        return self

    def update_one(self, x: np.ndarray, y: Any) -> None:
        """Fast path of ``partial_fit`` for one sample: x (n,), y scalar or (n_outputs,).

        Same checks and result as ``partial_fit(x, y)``, with less Python around the kernel.
        """
        if not self._update_fast(x, y):
            self.partial_fit(x, y)  # first call, or the slow path raises the detailed error

    def update_predict_one(self, x: np.ndarray, y: Any, x_next: np.ndarray) -> np.ndarray:
        """``update_one(x, y)`` then ``predict_one(x_next)``, in one kernel call: a control
        period of the online loop (update with the measured sample, predict the next feed-forward).
        Same checks and results as the two calls."""
        k_fit = getattr(self, "_k_fit", None)
        rows = None if k_fit is None else self._one_rows(x, y, x_next)
        if rows is not None:
            # The range checks are made in the kernel, which leaves everything unchanged if one
            # is not certain; an x_next out of range goes the general way, so the update
            # happens before the error.
            X2, Y2, Xp = rows
            Yp = np.empty((1, self.n_outputs_))
            done = K.update_predict_checked(X2, Y2, Xp, Yp, *self._lim2, *k_fit)
            if done == K.CHECK_SCALE:
                self._check_scale(X2, Y2)  # raises if a value is really beyond the range
                done = K.update_predict(X2, Y2, Xp, Yp, *k_fit)
            if done == 1:
                return Yp[0]
            if done != K.XP_FAR:
                if done != K.BAD_XP:
                    self._continue(X2, Y2, done, True)
                return self.predict_one(x_next)  # names a bad x_next, after the update
        self.update_one(x, y)  # first call or unusual input: the general paths
        return self.predict_one(x_next)

    def _one_rows(self, x: Any, y: Any, x_next: Any) -> tuple | None:
        """x, y, x_next as (1, n) float64 rows for the fused kernel, or None where the general
        paths must handle (and name) them. The control loop's float64 vectors of the right
        sizes are only reshaped; other real inputs are converted first."""
        n, n_out = self._one_shapes
        if (
            type(x) is np.ndarray
            and type(y) is np.ndarray
            and type(x_next) is np.ndarray
            and x.dtype == _F8
            and y.dtype == _F8
            and x_next.dtype == _F8
            and x.shape == x_next.shape == n
            and y.shape == n_out
        ):
            return x.reshape(1, -1), y.reshape(1, -1), x_next.reshape(1, -1)
        if np.iscomplexobj(x) or np.iscomplexobj(y) or np.iscomplexobj(x_next) or np.ndim(y) > 1:
            return None
        rows = tuple(
            np.ascontiguousarray(a, dtype=np.float64).reshape(1, -1) for a in (x, y, x_next)
        )
        if rows[0].shape[1:] == rows[2].shape[1:] == n and rows[1].shape[1:] == n_out:
            return rows
        return None

    def _update_fast(self, x: Any, y: Any) -> bool:
        """One sample into a fitted model with few conversions; False if it does not apply
        (not fitted yet, or shapes that the full checks must report)."""
        k_fit = getattr(self, "_k_fit", None)
        if k_fit is None or np.iscomplexobj(x) or np.iscomplexobj(y) or np.ndim(y) > 1:
            return False
        X2 = np.ascontiguousarray(x, dtype=np.float64).reshape(1, -1)
        Y2 = np.ascontiguousarray(y, dtype=np.float64).reshape(1, -1)
        if X2.shape[1] != self.n_features_in_ or Y2.shape[1] != self.n_outputs_:
            return False
        # One dot product each (vdot: no overflow warning): |x|₂ within the smallest limit
        # bounds every column (NaN and overflow fail it too, then the full check or the kernel
        # names the problem).
        x0, y0 = X2[0], Y2[0]
        if not (np.vdot(x0, x0) <= self._lim2[0] and np.vdot(y0, y0) <= self._lim2[1]):
            self._check_scale(X2, Y2)
        done = K.partial_fit_batch(X2, Y2, 0, True, *k_fit)
        if done != 1:
            self._continue(X2, Y2, done, True)
        return True

    def _run(self, X2: np.ndarray, Y2: np.ndarray) -> None:
        done = K.partial_fit_batch(X2, Y2, 0, False, *self._k_fit)
        if done != X2.shape[0]:
            self._continue(X2, Y2, done, False)

    def _continue(self, X2: np.ndarray, Y2: np.ndarray, done: int, cached: bool) -> None:
        """After a kernel call stopped early: raise for bad data, or grow and carry on."""
        while done != X2.shape[0]:
            if done == K.BAD_X:
                raise InvalidInputError("X must be finite (no NaN or inf)")
            if done == K.BAD_Y:
                raise InvalidInputError("y must be finite (no NaN or inf)")
            self._grow()
            done = K.partial_fit_batch(X2, Y2, done, cached, *self._k_fit)

    def discount(self, factor: float) -> LWPR:
        """Let the data seen so far count as ``factor`` of its weight against new data.

        Multiplies every RF's forgetting sums (Σw, the sample counts, the PLS sums, the error
        sums and the metric-gradient traces) by ``factor``, exactly what one forgetting step with
        λ = factor does to them, without a sample; the model's predictions, centres and metrics
        are unchanged. Used to set the prior strength of transferred data.

        Args:
            factor: Weight kept by the past data; in (0, 1].

        Returns:
            self.
        """
        self._check_fitted()
        try:
            f = float(factor)
        except (TypeError, ValueError):
            msg = f"factor must be a number in (0, 1]; got {factor!r}"
            raise InvalidParameterError(msg) from None
        if not 0.0 < f <= 1.0:
            raise InvalidParameterError(f"factor must be in (0, 1]; got {factor!r}")
        K.discount(f, self._rls, self._s_n_rf, self._s_rf_mat, self._s_rf_vec, self._s_rf_sc)
        return self

    # ---------------------------------------------------------------- prediction

    def predict(self, X: Any, return_conf: bool = False, cutoff: float = K.W_ACTIVE) -> Any:
        """Predictions for one sample (1-D ``X`` → (n_outputs,)) or many (2-D ``X``).

        For many samples the result is (n_samples,) if the model was fitted with a 1-D ``y``,
        else (n_samples, n_outputs). Only trustworthy RFs with activation above ``cutoff``
        contribute; where none does, the prediction is 0 (``fallback="nearest"``: the nearest
        trustworthy RF's local prediction) and the confidence 1e20.

        Returns:
            y, or (y, conf) with ``return_conf``: conf is the predictive standard deviation in
            the units of y.
        """
        self._check_fitted()
        X2, one = self._check_x(X)
        if not (0.0 <= cutoff < 1.0):
            raise InvalidParameterError(f"cutoff must be in [0, 1); got {cutoff!r}")
        self._check_scale(X2, None)
        Yp = np.empty((X2.shape[0], self.n_outputs_))
        Cf = np.empty_like(Yp) if return_conf else self._no_conf
        if K.predict_batch(X2, float(cutoff), bool(return_conf), Yp, Cf, False, *self._k_pred):
            raise InvalidInputError("X must be finite (no NaN or inf)")
        if one:
            return (Yp[0], Cf[0]) if return_conf else Yp[0]
        if self._y_1d:
            Yp = Yp[:, 0]
            Cf = Cf[:, 0] if return_conf else Cf
        return (Yp, Cf) if return_conf else Yp

    def predict_one(self, x: np.ndarray, return_conf: bool = False) -> Any:
        """Fast path of ``predict`` for one sample x (n,) → (n_outputs,), or (y, conf)."""
        k_pred = getattr(self, "_k_pred", None)
        if k_pred is None or np.iscomplexobj(x):
            return self.predict(x, return_conf=return_conf)  # raises the detailed error
        X2 = np.ascontiguousarray(x, dtype=np.float64).reshape(1, -1)
        if X2.shape[1] != self.n_features_in_:
            return self.predict(x, return_conf=return_conf)
        x0 = X2[0]
        if not np.vdot(x0, x0) <= self._lim2[0]:
            self._check_scale(X2, None)
        return_conf = bool(return_conf)
        Yp = np.empty((1, self.n_outputs_))
        Cf = np.empty_like(Yp) if return_conf else self._no_conf
        if K.predict_batch(X2, K.W_ACTIVE, return_conf, Yp, Cf, True, *k_pred):
            raise InvalidInputError("X must be finite (no NaN or inf)")
        return (Yp[0], Cf[0]) if return_conf else Yp[0]

    def jacobian(self, x: Any, cutoff: float = K.W_ACTIVE) -> np.ndarray:
        """∂prediction/∂input at one input x (n,): an (n_outputs, n) array, in the units of y
        per unit of x; the exact derivative of :meth:`predict` (same RFs, same cutoff).

        With ŷ = Σ w_k ŷ_k / Σ w_k: ∂ŷ/∂x = Σ_k [∂w_k (ŷ_k − ŷ) + w_k ∂ŷ_k] / Σ_k w_k, where
        ∂w_k = (dw/dq) 2 D_k (x − c_k) and ∂ŷ_k follows the PLS projections. Where no RF
        contributes: zero, or (``fallback="nearest"``) the nearest trustworthy RF's ∂ŷ_k. Plain
        NumPy (for controllers and analysis, not the 100 Hz loop).
        """
        self._check_fitted()
        X2, one = self._check_x(x)
        if not one:
            raise InvalidInputError(f"jacobian expects one sample x of shape (n,); got {X2.shape}")
        if not np.isfinite(X2).all():
            raise InvalidInputError("X must be finite (no NaN or inf)")
        n = self.n_features_in_
        xn = X2[0] / self._s_norm_in
        gaussian = int(self._s_fprm[K.F_KERNEL]) == K.GAUSSIAN
        J = np.zeros((self.n_outputs_, n))
        nearest = self._s_fprm[K.F_FALLBACK] == K.FALLBACK_NEAREST
        for o in range(self.n_outputs_):
            sw, sy = 0.0, 0.0
            terms, near = [], (np.inf, None)
            for k in range(int(self._s_n_rf[o])):
                if not self._s_rf_int[o, k, K.TRUST]:
                    continue
                D = self._s_rf_mat[o, k, K.D_]
                dx = xn - self._s_rf_c[o, k]
                q = float(dx @ D @ dx)
                if nearest and q < near[0]:
                    near = (q, k)
                if gaussian:
                    w = np.exp(-0.5 * q)
                    dwdq = -0.5 * w
                else:
                    d = max(1.0 - 0.25 * q, 0.0)
                    w, dwdq = d * d, -0.5 * d
                if w <= cutoff:
                    continue
                vec, mat = self._s_rf_vec[o, k], self._s_rf_mat[o, k]
                z = xn - vec[K.MEANX]
                yk = self._s_rf_sc[o, k, K.BETA0]
                if self._rls:  # one linear model on all inputs
                    yk += vec[K.BETA] @ z
                else:
                    for r in range(int(self._s_rf_int[o, k, K.NREG])):
                        s_r = mat[K.U_, r] @ z
                        yk += vec[K.BETA, r] * s_r
                        z = z - s_r * mat[K.P_, r]
                dw = dwdq * 2.0 * (D @ dx)
                sw += w
                sy += w * yk
                terms.append((w, yk, dw, self._local_slope(o, k)))
            if sw > 0.0:
                y = sy / sw
                g = sum(dw * (yk - y) + w * dyk for w, yk, dw, dyk in terms) / sw
                J[o] = g * self._s_norm_out[o] / self._s_norm_in
            elif near[1] is not None:
                J[o] = self._local_slope(o, near[1]) * self._s_norm_out[o] / self._s_norm_in
        return J

    def _local_slope(self, o: int, k: int) -> np.ndarray:
        """∂ŷ_k/∂x of RF k of output o, in learner units (its local model is linear): rls β, or
        along the PLS projections, z_r+1 = z_r − (u_r·z_r) p_r."""
        vec, mat = self._s_rf_vec[o, k], self._s_rf_mat[o, k]
        if self._rls:
            return vec[K.BETA].copy()
        dz, dyk = np.eye(self.n_features_in_), np.zeros(self.n_features_in_)
        for r in range(int(self._s_rf_int[o, k, K.NREG])):
            ds = mat[K.U_, r] @ dz
            dyk += vec[K.BETA, r] * ds
            dz = dz - np.outer(mat[K.P_, r], ds)
        return dyk

    # ------------------------------------------------------------ learned values

    @property
    def n_receptive_fields_(self) -> np.ndarray:
        self._check_fitted()
        return self._s_n_rf.copy()

    @property
    def n_pruned_(self) -> np.ndarray:
        self._check_fitted()
        return self._s_n_pruned.copy()

    @property
    def n_data_(self) -> int:
        self._check_fitted()
        return int(self._s_gstat[0])

    @property
    def mean_x_(self) -> np.ndarray:
        self._check_fitted()
        return self._s_gstat[1 : 1 + self.n_features_in_].copy()

    @property
    def var_x_(self) -> np.ndarray:
        self._check_fitted()
        return self._s_gstat[1 + self.n_features_in_ :].copy()

    def receptive_fields(self, output: int = 0) -> list[dict[str, Any]]:
        """Copies of the RFs of one output, in normalised units, for inspection and tests.

        Keys: c, D, M, alpha, nreg, trustworthy, beta0, beta (nreg,), mean_x, var_x, U, P
        (nreg, n), SS, SY, sum_w, n_data, sum_e_cv2, lam, H, R (nreg,), sum_e2. With regression
        "rls", nreg is 1, beta (n,) holds the coefficients of all inputs and inv_cov (n, n) the
        inverse of the weighted input covariance (with its ridge) in place of U and P.
        """
        self._check_fitted()
        if not 0 <= output < self.n_outputs_:
            raise InvalidParameterError(
                f"output must be in [0, {self.n_outputs_ - 1}]; got {output!r}"
            )
        out = []
        for k in range(int(self._s_n_rf[output])):
            mat = self._s_rf_mat[output, k]
            vec = self._s_rf_vec[output, k]
            R = int(self._s_rf_int[output, k, K.NREG])
            rf = dict(
                c=self._s_rf_c[output, k].copy(),
                M=self._s_rf_M[output, k].copy(),
                D=mat[K.D_].copy(),
                alpha=mat[K.ALPHA].copy(),
                nreg=R,
                trustworthy=bool(self._s_rf_int[output, k, K.TRUST]),
                beta0=float(self._s_rf_sc[output, k, K.BETA0]),
                sum_e2=float(self._s_rf_sc[output, k, K.SUME2]),
                beta=vec[K.BETA, :R].copy(),
                mean_x=vec[K.MEANX].copy(),
                var_x=vec[K.VARX].copy(),
                U=mat[K.U_, :R].copy(),
                P=mat[K.P_, :R].copy(),
                SS=vec[K.SSS2, :R].copy(),
                SY=vec[K.SSY, :R].copy(),
                sum_w=vec[K.SUMW, :R].copy(),
                n_data=vec[K.NDATA, :R].copy(),
                sum_e_cv2=vec[K.SECV2, :R].copy(),
                lam=vec[K.LAM, :R].copy(),
                H=vec[K.HTR, :R].copy(),
                R=vec[K.RTR, :R].copy(),
            )
            if self._rls:
                del rf["U"], rf["P"]
                rf["beta"], rf["inv_cov"] = vec[K.BETA].copy(), mat[K.U_].copy()
            out.append(rf)
        return out

    # ------------------------------------------------------------ save and load

    def save(self, path: str | os.PathLike) -> None:
        """Write the fitted model to an ``.npz`` file (format in docs/lwpr.md), atomically.

        The hyper-parameters must be valid (as :meth:`load` will check them); a file written
        here always loads.
        """
        self._check_fitted()
        _validated(self.get_params(), self.n_features_in_, self.n_outputs_)
        used = max(int(self._s_n_rf.max()), 1)
        arrays: dict[str, np.ndarray] = {}
        for name in _STATE:
            a = getattr(self, "_s_" + name)
            arrays[name] = a[:, :used] if name in _RF_ARRAYS else a
        arrays["rf_vec"] = arrays["rf_vec"][:, :, : K.NVEC_FILE]  # the rest is derived
        meta = dict(
            format=FILE_FORMAT,
            version=FILE_VERSION,
            params=json_types(self.get_params()),
            n_features_in=self.n_features_in_,
            n_outputs=self.n_outputs_,
            y_1d=self._y_1d,
        )
        arrays["meta_json"] = np.array(json.dumps(meta))
        arrays["fprm"] = self._s_fprm
        arrays["norm_in"], arrays["norm_out"] = self._s_norm_in, self._s_norm_out
        arrays["init_M"], arrays["init_D"] = self._s_init_M, self._s_init_D
        arrays["init_alpha"] = self._s_init_alpha
        arrays[F.CHECKSUM_KEY] = np.array(F.checksum(arrays))
        # Compressed: the state is mostly zeros and constants (unused projection rows, a
        # diagonal metric, the learning rates): a pincher's model after 10 trials is 36 MB raw.
        save_npz_atomic(path, compress=True, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> LWPR:
        """Read a model written by :meth:`save`; it predicts exactly as the saved one.

        Every field is checked first (docs/reliability.md lists what): a file that is not a
        valid model raises :class:`InvalidInputError` naming the file and the bad field.
        File-system errors (missing file, a folder, no permission) raise ``OSError``.
        """
        meta, arrays = F.read(path, _validated, set(cls().get_params()))
        model = cls(**meta["params"])
        model.n_features_in_ = meta["n_features_in"]
        model.n_outputs_ = meta["n_outputs"]
        model._y_1d = meta["y_1d"]
        for name in F.SETUP + _STATE:
            setattr(model, "_s_" + name, np.ascontiguousarray(arrays[name]))
        model._s_rf_vec = _with_derived_slots(model._s_rf_vec, model._s_rf_mat)
        model._finish_setup()
        return model

    # ------------------------------------------------------------------ internals

    @property
    def _rls(self) -> bool:
        """Whether the fitted model's RFs are recursive least squares ones (its frozen setting)."""
        return bool(self._s_fprm[K.F_REGRESSION] == K.RLS)

    def _check_fitted(self) -> None:
        if not hasattr(self, "n_features_in_"):
            raise NotFittedError("this LWPR model is not fitted yet: call fit or partial_fit first")

    def _check_x(self, X: Any) -> tuple[np.ndarray, bool]:
        """X as a C-contiguous (n_samples, n_features) float array, and whether it was 1-D."""
        X2 = _as_float_array(X, "X")
        one = X2.ndim == 1
        if one:
            X2 = X2.reshape(1, -1)
        if X2.ndim != 2:
            raise InvalidInputError(f"X must be 1-D (one sample) or 2-D; got shape {X2.shape}")
        if X2.shape[1] == 0:
            raise InvalidInputError(
                f"X has 0 feature(s) (shape={X2.shape}) while a minimum of 1 is required."
            )
        if hasattr(self, "n_features_in_") and X2.shape[1] != self.n_features_in_:
            raise InvalidInputError(
                f"X has {X2.shape[1]} features, but LWPR is expecting {self.n_features_in_} "
                "features as input"
            )
        return np.ascontiguousarray(X2), one

    def _check_xy(self, X: Any, y: Any) -> tuple[np.ndarray, np.ndarray, bool]:
        if y is None:
            raise InvalidInputError("LWPR requires y to be passed, but the target y is None")
        X2, one = self._check_x(X)
        if X2.shape[0] == 0:
            raise InvalidInputError(
                f"X has 0 sample(s) (shape={X2.shape}) while a minimum of 1 is required."
            )
        Y = _as_float_array(y, "y")
        if one:
            if Y.ndim > 1:
                raise InvalidInputError(
                    f"for one sample, y must be a scalar or 1-D; got shape {Y.shape}"
                )
            y_1d = Y.ndim == 0
            Y2 = Y.reshape(1, -1)
        else:
            if Y.ndim not in (1, 2) or Y.shape[0] != X2.shape[0]:
                raise InvalidInputError(
                    f"y must have shape ({X2.shape[0]},) or ({X2.shape[0]}, n_outputs); "
                    f"got {Y.shape}"
                )
            y_1d = Y.ndim == 1
            Y2 = Y.reshape(X2.shape[0], -1)
        if Y2.shape[1] == 0:
            raise InvalidInputError("y must have at least one output")
        return X2, np.ascontiguousarray(Y2), y_1d

    def _initialize(self, n: int, n_out: int, y_1d: bool) -> None:
        """Validate the hyper-parameters for n inputs and n_out outputs, allocate the state."""
        p = _validated(self.get_params(), n, n_out)
        fprm = np.zeros(K.NFPRM)
        fprm[K.F_W_GEN] = p["w_gen"]
        fprm[K.F_W_PRUNE] = p["w_prune"]
        fprm[K.F_PENALTY] = p["penalty"] / n
        fprm[K.F_META_RATE] = p["meta_rate"]
        fprm[K.F_INIT_LAMBDA] = p["init_lambda"]
        fprm[K.F_FINAL_LAMBDA] = p["final_lambda"]
        fprm[K.F_TAU_LAMBDA] = p["tau_lambda"]
        fprm[K.F_INIT_S2] = p["init_S2"]
        fprm[K.F_ADD_THRESHOLD] = p["add_threshold"]
        fprm[K.F_DIAG_ONLY] = float(p["diag_only"])
        fprm[K.F_UPDATE_D] = float(p["update_D"])
        fprm[K.F_META] = float(p["meta"])
        fprm[K.F_KERNEL] = float(_KERNELS[p["kernel"]])
        fprm[K.F_DIST_GRAD] = float(_DIST_GRADIENTS[self.dist_gradient])
        fprm[K.F_REGRESSION] = float(_REGRESSIONS[p["regression"]])
        fprm[K.F_ADD_RULE] = float(_ADD_RULES[p["add_rule"]])
        fprm[K.F_FALLBACK] = float(_FALLBACKS[p["fallback"]])
        self._s_fprm = fprm
        self._s_init_D = p["init_D"]
        self._s_init_M = np.ascontiguousarray(np.linalg.cholesky(p["init_D"]).T)
        self._s_init_alpha = p["init_alpha"]
        self._s_norm_in = p["norm_in"]
        self._s_norm_out = p["norm_out"]
        cap = _INITIAL_CAPACITY
        self._s_gstat = np.zeros(1 + 2 * n)
        self._s_n_rf = np.zeros(n_out, dtype=np.int64)
        self._s_n_pruned = np.zeros(n_out, dtype=np.int64)
        self._s_rf_c = np.zeros((n_out, cap, n))
        self._s_rf_M = np.zeros((n_out, cap, n, n))
        self._s_rf_md = np.zeros((n_out, cap, n))
        self._s_rf_mat = np.zeros((n_out, cap, K.NMAT, n, n))
        self._s_rf_vec = np.zeros((n_out, cap, K.NVEC, n))
        self._s_rf_sc = np.zeros((n_out, cap, K.NSC))
        self._s_rf_int = np.zeros((n_out, cap, K.NINT), dtype=np.int64)
        self.n_features_in_ = n
        self.n_outputs_ = n_out
        self._y_1d = y_1d and n_out == 1
        self._finish_setup()

    def _check_scale(self, X2: np.ndarray, Y2: np.ndarray | None) -> None:
        """Refuse values beyond MAX_SCALE in normalised units, naming the column (NaN and inf
        pass: the kernels report them and leave the model unchanged)."""
        for data, norm, what in ((X2, self._s_norm_in, "X"), (Y2, self._s_norm_out, "y")):
            if data is None or data.size == 0:
                continue
            with np.errstate(invalid="ignore"):
                peak = np.abs(data).max(axis=0)
                bad = np.flatnonzero(np.isfinite(peak) & (peak > MAX_SCALE * norm))
            if bad.size:
                j = int(bad[0])
                scale = "norm_in" if what == "X" else "norm_out"
                raise InvalidInputError(
                    f"{what} column {j} has a value of magnitude {peak[j]:.3g}, beyond what LWPR "
                    f"can learn ({MAX_SCALE:g} x {scale}[{j}] = {MAX_SCALE * norm[j]:.3g}): "
                    f"rescale it or set {scale}"
                )

    def _finish_setup(self) -> None:
        # Scratch memory of the kernels (they allocate nothing themselves).
        n = self.n_features_in_
        self._ws = np.zeros((K.workspace_rows(n), n))
        self._no_conf = np.empty((1, 1))
        # Squared norms below which a single sample is certainly within MAX_SCALE per column.
        self._lim2 = (
            float((MAX_SCALE * self._s_norm_in.min()) ** 2),
            float((MAX_SCALE * self._s_norm_out.min()) ** 2),
        )
        # The single-sample paths' candidate cache (_lwpr_kernels), empty. Its ball's radius is
        # a fraction of a new RF's reach (normalised units), so it scales with the problem:
        # larger means fewer rebuilds but more RFs listed.
        w_floor = min(K.W_ACTIVE, 0.1 * float(self._s_fprm[K.F_W_GEN]))
        reach = np.sqrt(K._q_limit(w_floor, int(self._s_fprm[K.F_KERNEL])))
        reach /= (
            np.abs(self._s_init_M).max()
            if self._s_fprm[K.F_DIAG_ONLY]
            else np.sqrt(np.trace(self._s_init_D))
        )
        self._cidx = np.zeros(self._s_rf_c.shape[:2], dtype=np.int64)
        self._cint = np.zeros(K.cache_ints(self.n_outputs_), dtype=np.int64)
        self._cfl = np.zeros(1 + n)
        self._cfl[0] = CACHE_RADIUS * reach
        # The kernels' lists of active RFs, rows (index, q, activation): the second pass over
        # them reuses the scan's q and activation instead of computing them again.
        self._act = np.zeros((self._s_rf_c.shape[1], 3))
        self._one_shapes = ((n,), (self.n_outputs_,))
        self._bind()

    def _bind(self) -> None:
        """Cache the kernels' trailing arguments: building them per call cost more than the
        kernel itself for one sample. Rebuilt whenever an array is replaced (_grow, load)."""
        self._k_fit = (
            self._s_fprm,
            self._s_norm_in,
            self._s_norm_out,
            self._s_init_M,
            self._s_init_D,
            self._s_init_alpha,
            *(getattr(self, "_s_" + name) for name in _STATE),
            self._ws,
            self._cidx,
            self._cint,
            self._cfl,
            self._act,
        )
        self._k_pred = (
            self._s_fprm,
            self._s_norm_in,
            self._s_norm_out,
            self._s_n_rf,
            self._s_rf_c,
            self._s_rf_M,
            self._s_rf_md,
            self._s_rf_mat,
            self._s_rf_vec,
            self._s_rf_sc,
            self._s_rf_int,
            self._ws,
            self._cidx,
            self._cint,
            self._cfl,
            self._act,
        )

    def _grow(self) -> None:
        """Double the RF capacity of every output (amortised O(1) per created RF)."""
        for name in _RF_ARRAYS:
            a = getattr(self, "_s_" + name)
            shape = list(a.shape)
            shape[1] *= 2
            b = np.zeros(shape, dtype=a.dtype)
            b[:, : a.shape[1]] = a
            setattr(self, "_s_" + name, b)
        self._cidx = np.zeros(self._s_rf_c.shape[:2], dtype=np.int64)
        self._cint[0] = 0
        self._act = np.zeros((self._s_rf_c.shape[1], 3))
        self._bind()

    def __getstate__(self) -> dict[str, Any]:
        # The cached argument tuples are rebuilt on unpickling rather than stored twice.
        state = dict(super().__getstate__())
        for name in _CACHED:
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        super().__setstate__(state)
        if hasattr(self, "n_features_in_"):
            if self._s_rf_vec.shape[2] == K.NVEC_FILE:  # pickled before the derived slots
                self._s_rf_vec = _with_derived_slots(self._s_rf_vec, self._s_rf_mat)
            self._finish_setup()

    def __sklearn_tags__(self):  # scikit-learn >= 1.6 tag protocol
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags


def _with_derived_slots(vec: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """rf_vec as a file holds it (the learned slots) with the kernels' derived slots appended:
    contiguous copies of the diagonals of D and of the learning rates."""
    full = np.zeros(vec.shape[:2] + (K.NVEC, vec.shape[3]))
    full[:, :, : K.NVEC_FILE] = vec
    full[:, :, K.DDIAG] = np.diagonal(mat[:, :, K.D_], axis1=-2, axis2=-1)
    full[:, :, K.ADIAG] = np.diagonal(mat[:, :, K.ALPHA], axis1=-2, axis2=-1)
    return full


def _as_float_array(a: Any, name: str) -> np.ndarray:
    """A float64 array from array-likes; sparse and complex inputs are refused."""
    if hasattr(a, "toarray") or hasattr(a, "tocsr"):
        raise InvalidInputError(
            f"{name} is a sparse matrix: sparse input is not supported by LWPR; pass a dense array"
        )
    arr = np.asarray(a)
    if np.iscomplexobj(arr):
        raise InvalidInputError(f"Complex data not supported: {name} must be real")
    return np.asarray(arr, dtype=np.float64)  # non-numeric content raises numpy's own error


def _check_finite(X2: np.ndarray, Y2: np.ndarray) -> None:
    if not np.isfinite(X2).all():
        raise InvalidInputError("X must be finite (no NaN or inf)")
    if not np.isfinite(Y2).all():
        raise InvalidInputError("y must be finite (no NaN or inf)")


def load(path: str | os.PathLike) -> LWPR:
    """Read an LWPR model written by :meth:`LWPR.save`."""
    return LWPR.load(path)


# ------------------------------------------------------------------- validation


def _positive_vector(params: dict[str, Any], name: str, size: int, what: str) -> np.ndarray:
    value = params[name]
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{name} must be a positive scalar or ({size},) array ({what}); got {value!r}"
        ) from None
    if a.ndim == 0:
        a = np.full(size, float(a))
    if a.shape != (size,) or not (np.isfinite(a).all() and (a > 0).all()):
        raise InvalidParameterError(
            f"{name} must be a positive finite scalar or ({size},) array ({what}); got {value!r}"
        )
    return np.ascontiguousarray(a)


#: The scalar hyper-parameters and the flags (their ranges are in ``_parameter_constraints``).
_SCALARS = ("w_gen", "w_prune", "meta_rate", "penalty", "init_lambda", "final_lambda",
            "tau_lambda", "init_S2", "add_threshold")  # fmt: skip
_FLAGS = ("diag_only", "update_D", "meta")


def _validated(params: dict[str, Any], n: int, n_out: int) -> dict[str, Any]:
    """Every hyper-parameter checked against ``LWPR._parameter_constraints`` (a missing one
    is at its default), then the arrays against the data's ``n`` inputs and ``n_out`` outputs;
    returns them converted, arrays in their final shape."""
    model = LWPR(**params)
    validate_params(model)
    p: dict[str, Any] = {k: float(params[k]) for k in _SCALARS}
    p.update({k: bool(params[k]) for k in _FLAGS})
    p["kernel"] = params["kernel"].lower()
    p["regression"] = model.regression
    p["add_rule"] = model.add_rule
    p["fallback"] = model.fallback
    if model.regression == "rls" and model.dist_gradient != "leading":
        raise InvalidParameterError(
            "regression='rls' needs dist_gradient='leading' (the full gradient's traces are "
            f"the PLS projections'); got dist_gradient={model.dist_gradient!r}"
        )
    if model.regression == "rls" and not p["init_S2"] >= RLS_MIN_S2:
        raise InvalidParameterError(
            f"regression='rls' needs init_S2 >= {RLS_MIN_S2:g} (its ridge prior: the inverse "
            f"covariance starts at I / init_S2); got init_S2={p['init_S2']!r}"
        )
    p["norm_in"] = _positive_vector(params, "norm_in", n, "one scale per input")
    p["norm_out"] = _positive_vector(params, "norm_out", n_out, "one scale per output")

    # init_D: r > 0 → r·I; (n,) > 0 → diagonal; (n, n) symmetric positive definite.
    value = params["init_D"]
    msg = (
        f"init_D must be a positive scalar, a positive ({n},) diagonal or a symmetric "
        f"positive-definite ({n}, {n}) matrix"
    )
    try:
        D = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{msg}; got {value!r}") from None
    if D.ndim == 0:
        D = D * np.eye(n)
    elif D.shape == (n,):
        D = np.diag(D)
    if D.shape != (n, n) or not np.isfinite(D).all():
        raise InvalidParameterError(f"{msg}; got {value!r}")
    if not np.allclose(D, D.T, rtol=1e-12, atol=0.0):
        raise InvalidParameterError(f"{msg}; got a non-symmetric matrix")
    try:
        np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        raise InvalidParameterError(f"{msg}; got {value!r}") from None
    if not (np.diag(D) > 0).all():
        raise InvalidParameterError(f"{msg}; got {value!r}")
    if p["diag_only"] and np.count_nonzero(D - np.diag(np.diag(D))):
        raise InvalidParameterError(
            "init_D must be diagonal when diag_only=True (pass diag_only=False for a full "
            "metric); got a matrix with off-diagonal elements"
        )
    p["init_D"] = np.ascontiguousarray(0.5 * (D + D.T))

    value = params["init_alpha"]
    msg = f"init_alpha must be a positive scalar or a positive ({n}, {n}) matrix"
    try:
        A = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{msg}; got {value!r}") from None
    if A.ndim == 0:
        A = np.full((n, n), float(A))
    if A.shape != (n, n) or not (np.isfinite(A).all() and (A > 0).all()):
        raise InvalidParameterError(f"{msg}; got {value!r}")
    p["init_alpha"] = np.ascontiguousarray(A)
    return p


#: The paper's Table I (LWPR part), for its four arms: (init_D, init_alpha).
TABLE_I = {"youbot": (30.0, 0.01), "pincher": (30.0, 1.1), "arm3": (30.0, 0.001),
           "planar2": (30.0, 0.001)}  # fmt: skip


#: With Coulomb friction, new receptive fields are 1 + this × the friction's share of the joint
#: torques narrower along the velocity inputs than along the others (see
#: :func:`automatic_settings`; chosen on the PiPER, share 0.38: 2.5 × narrower).
FRICTION_NARROWING = 4.0


def automatic_settings(n_dof: int, friction_share: float = 0.0) -> tuple[dict, str]:
    """LWPR's settings for an arm the paper did not tune, and why: init_D scaled to the input
    dimension (the paper's 30 suits the youbot's 15 inputs; inputs are scaled to the task's
    ranges, so receptive fields tile a curve whose length grows with the input dimension: more
    inputs get proportionally wider fields, capped at 30); init_alpha the youbot's 0.01.

    With Coulomb friction (``friction_share``: MJCF ``frictionloss`` as a share of the joint
    torques on the stars, :func:`interrobot.robots.autosetup.friction_share`) the torque jumps
    by twice the friction where a joint's velocity changes sign, which the stars' rays do at
    every waypoint; a field as wide along the velocity as along the rest smooths the jump over
    (on the Menagerie PiPER three quarters of LWPR's squared feed-forward error sat within 5 %
    of the velocity range of zero). Fields are then k = 1 + ``FRICTION_NARROWING`` × the share
    times narrower along the velocity inputs (rounded to 0.1; init_D a diagonal, k² × init_D
    there): the larger the part of the torque that jumps, the finer the velocity resolution,
    at the price of more fields, which a 7-joint arm with little friction learns more slowly
    with (docs/robots.md, "Menagerie arms")."""
    d = float(round(min(30.0, 30.0 * 15.0 / (3 * n_dof)), 2))
    capped = " (capped at the paper's 30)" if d == 30.0 and 3 * n_dof < 15 else ""
    why = (
        f"init_D {d:g} = min(30, 30 × 15 / {3 * n_dof} inputs){capped}: the youbot's 30 at 15 "
        "inputs, wider fields for more inputs so the receptive-field count stays moderate; "
    )
    init_D: Any = d
    k = round(1.0 + FRICTION_NARROWING * friction_share, 1)
    if k > 1.0:
        dv = float(round(d * k**2, 4))
        init_D = [d] * n_dof + [dv] * n_dof + [d] * n_dof
        why += (
            f"Coulomb friction (frictionloss) is {friction_share:.0%} of the joint torques on "
            f"the stars and jumps where a velocity changes sign: fields {k:g} × narrower along "
            f"the velocity inputs (init_D {dv:g} there, k = 1 + {FRICTION_NARROWING:g} × the "
            "share); "
        )
    why += "init_alpha 0.01 (the youbot's); inputs scaled by the task's ranges"
    return {"init_D": init_D, "init_alpha": 0.01}, why


#: init_D steps of the data-set rule (:func:`data_settings`), in units of the training set's
#: standard deviations, ever narrower: a new RF's reach √(2 ln 10 / init_D) from 6.1 to 1.1.
DATA_INIT_D = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0)

#: Most receptive-field updates a recorded row may cost under the data-set rule, in fields of 2
#: projections (:func:`active_cost`). Every field a row activates (w > 0.001, all outputs
#: together) is updated, at 0.55-1.1 µs for a field of 2 projections on the 2-core machine the
#: speed goal is judged on (real SARCOS, SL Barrett, SL SARCOS: docs/offline.md), so 900 keep a
#: row within the 1 ms of a 1 kHz loop. A count, not a timing: the same on every machine.
DATA_MAX_ACTIVE = 900

#: What each projection beyond a field's first 2 adds to its update, in fields of 2: measured
#: 0.03-0.07 µs a projection (two PLS settings on the four IAS sets, docs/offline.md) against
#: 0.55-1.1 µs a field, so at most 0.13; counted as 0.25.
EXTRA_PROJECTION_COST = 0.25

#: What a recursive least squares field's update (``regression="rls"``, O(n²)) costs at 21
#: inputs, in fields of 2 projections: measured 1.24 µs a field against 0.75-0.84 µs for PLS's
#: (SL SARCOS, fields of init_D 0.25 shaped, about 1 880 active a row; docs/offline.md), 1.5-1.7;
#: counted as 2, and as growing with n² elsewhere (never below 1).
RLS_FIELD_COST = 2.0


def rls_field_cost(n_in: int) -> float:
    """An rls field's update cost at ``n_in`` inputs, in fields of 2 projections."""
    return max(1.0, RLS_FIELD_COST * (n_in / 21.0) ** 2)


def active_cost(model: LWPR, X: np.ndarray, rows: int = 200) -> float:
    """Mean cost of the receptive-field updates at most ``rows`` evenly spaced rows of X make,
    in fields of 2 projections: each field (all outputs together) a row activates above the
    update's floor (w > 0.001) counts 1, plus :data:`EXTRA_PROJECTION_COST` for each projection
    it has beyond 2; with ``regression="rls"``, :func:`rls_field_cost`."""
    return float(output_costs(model, X, rows).sum())


def output_costs(model: LWPR, X: np.ndarray, rows: int = 200) -> np.ndarray:
    """:func:`active_cost` of each output's fields: (n_outputs,)."""
    Xn = X[np.unique(np.linspace(0, len(X) - 1, min(rows, len(X))).astype(int))] / model._s_norm_in
    costs = np.zeros(model.n_outputs_)
    for o in range(model.n_outputs_):
        rfs = model.receptive_fields(o)
        if not rfs:
            continue
        dx = Xn[:, None, :] - np.array([rf["c"] for rf in rfs])[None]
        D = np.array([np.asarray(rf["D"]) for rf in rfs])
        q = np.einsum("rki,kij,rkj->rk", dx, D, dx) if D.ndim == 3 else (dx**2 * D).sum(-1)
        if model._rls:
            cost = np.full(len(rfs), rls_field_cost(model.n_features_in_))
        else:
            cost = 1.0 + EXTRA_PROJECTION_COST * (np.array([rf["nreg"] for rf in rfs]) - 2)
        costs[o] = float(((_activation(q, model.kernel) > K.W_ACTIVE) * cost).sum(axis=1).mean())
    return costs


def _activation(q: np.ndarray, kernel: str) -> np.ndarray:
    """A field's weight at squared distance q, as the kernels' ``_kernel_w``: Gaussian, or
    bisquare (1 − q/4)², zero beyond q = 4."""
    if kernel == "gaussian":
        return np.exp(-0.5 * q)
    return np.where(q < 4.0, (1.0 - 0.25 * q) ** 2, 0.0)


#: Ridge prior (``init_S2``) of the recursive least squares fields along the data-set rule's
#: init_D ladders; then, at the best rls init_D found, the ridges of
#: :data:`DATA_RLS_RIDGE_LADDERS`, down and up from it by decades.
DATA_RLS_RIDGE = 1e-2
DATA_RLS_RIDGE_LADDERS = ((1e-3, 1e-4, 1e-5, 1e-6), (1e-1, 1.0, 10.0, 100.0))


def data_settings(X: np.ndarray, Y: np.ndarray, seed: int, hyper=None) -> dict:
    """LWPR's settings for a recorded data set (``interrobot offline``; docs/offline.md).

    Inputs and outputs are scaled by their training-set standard deviations. Candidates are
    scored by :func:`~interrobot.learners.base.validation_scores` (one pass over the fit rows):

    1. init_D along two ladders of :data:`DATA_INIT_D` (each stops at its first step that
       validates worse than the one before): round fields, ``d``·I, and fields shaped by the GP
       learners' kernel (:func:`~interrobot.learners.rff.data_kernel`, its ML-II length scales
       ℓᵢ on rows drawn with ``seed``), ``d``·(ḡ/ℓᵢ)² with ḡ the geometric mean of the ℓᵢ: as
       wide as round ones on average, wider along the inputs the torques vary slowly with; both
       ladders with the paper's PLS fields, and again with recursive least squares fields
       (``regression="rls"``) of ridge ``init_S2`` = :data:`DATA_RLS_RIDGE`;
    2. at the best rls init_D of step 1 whose cost is within the bound, the ridges along
       :data:`DATA_RLS_RIDGE_LADDERS`, down and up from :data:`DATA_RLS_RIDGE`, each ladder
       stopping at its first step that validates worse than the one before.

    Of the candidates, those whose updates of a validation row cost at most
    :data:`DATA_MAX_ACTIVE` fields of 2 projections (:func:`active_cost`) compete and the best
    score wins (a tie: the earlier, PLS before rls, round before shaped); when none is within
    the bound, the one costing least.

    3. Each output then takes its own best-validating candidate among those within the bound
       (LWPR's outputs are independent models), when these differ, their fields together cost
       at most the bound (:func:`output_costs`) and their mean score is below the shared
       choice's: the settings are then ``{"outputs": [settings of output 1, ...]}``, for a
       :class:`~interrobot.learners.per_output.PerOutput` of one-output LWPRs.

    init_alpha is the automatic setting's 0.01; the other settings are the class defaults (why
    not regularised PLS projections: docs/offline.md).
    """
    norm_in, norm_out = data_scales(X, Y)
    base = {"init_alpha": 0.01, "fallback": "nearest", "norm_in": norm_in, "norm_out": norm_out}
    ell = np.asarray(data_kernel(X, Y, seed, hyper)["length_scale"], dtype=float)
    shape = np.exp(np.log(ell).mean()) ** 2 / ell**2
    ladders = (DATA_INIT_D, [(d * shape).tolist() for d in DATA_INIT_D])

    def scored(models: list[dict], steps, ladder: bool) -> list[tuple]:
        """(settings, score, cost, each output's cost, each output's score) per candidate."""
        return [
            ({"init_D": d, **model}, score, float(costs.sum()), costs, each)
            for model in models
            for d, score, costs, each in validation_scores(
                steps, lambda d, m=model: LWPR(init_D=d, **m, **base), X, Y, hyper, ladder=ladder,
                measure=output_costs, per_output=True,
            )
        ]  # fmt: skip

    first_rls = {"regression": "rls", "init_S2": DATA_RLS_RIDGE}
    entries = [e for steps in ladders for e in scored([{}], steps, True)]
    rls = [e for steps in ladders for e in scored([first_rls], steps, True)]
    entries += rls
    rls_within = [e for e in rls if e[2] <= DATA_MAX_ACTIVE]
    if rls_within:
        at, at_score = min(rls_within, key=lambda e: e[1])[:2]
        for ridges in DATA_RLS_RIDGE_LADDERS:
            before = at_score
            for r in ridges:
                entries += scored([{"regression": "rls", "init_S2": r}], [at["init_D"]], False)
                if entries[-1][1] > before:
                    break
                before = entries[-1][1]
    within = [e for e in entries if e[2] <= DATA_MAX_ACTIVE]
    best = min(within, key=lambda e: e[1]) if within else min(entries, key=lambda e: e[2])
    # 3. Each output's own best candidate, if together they validate better within the bound.
    picks = [min(within, key=lambda e, o=o: e[4][o]) for o in range(Y.shape[1])] if within else []
    if all(p is best for p in picks):
        return {**best[0], **base}
    cost = sum(p[3][o] for o, p in enumerate(picks))
    score = float(np.mean([p[4][o] for o, p in enumerate(picks)]))
    if cost > DATA_MAX_ACTIVE or not score < best[1]:
        return {**best[0], **base}
    return {"outputs": [{**p[0], **base, "norm_out": float(norm_out[o])}
                        for o, p in enumerate(picks)]}  # fmt: skip


def lwpr_settings(spec) -> dict:
    """The robot's LWPR settings beyond the class defaults: Table I's for the paper's arms
    (registry robots), :func:`automatic_settings` for others, overridden by a card's ``[lwpr]``
    section (any LWPR setting; an unknown one is refused in one line naming the card)."""
    section = spec.learner_section("lwpr")
    table = TABLE_I.get(spec.name) if spec.card_path is None else None
    if table is not None:
        settings = {"init_D": table[0], "init_alpha": table[1]}
    elif "init_D" in section and spec.n_dof is not None:
        settings = automatic_settings(spec.n_dof)[0]  # the card's init_D replaces the rule's
    else:
        settings = automatic_settings(*_dof_and_friction(spec))[0]
    unknown = sorted(set(section) - set(LWPR().get_params()))
    if unknown:
        raise InvalidParameterError(
            f"{spec.card_path or spec.name}: [lwpr] has no setting {', '.join(unknown)}; LWPR's "
            f"settings are: {', '.join(sorted(LWPR().get_params()))}"
        )
    return {**settings, **section}


#: (DoF, friction share) of the cards seen, by content hash: the share takes IK along both stars,
#: and the store asks for a run's settings each time it checks a stored run.
_CARD_FRICTION: dict = {}


def _dof_and_friction(spec) -> tuple[int, float]:
    key = spec.card_hash or spec.name
    if key not in _CARD_FRICTION:
        robot = load_robot(spec)
        trajs = star_trajectories(robot, {k: spec.stars[k] for k in ("1", "2")})
        _CARD_FRICTION[key] = (robot.n_dof, friction_share(robot, trajs))
    return _CARD_FRICTION[key]


def reach(init_D, w_gen: float = 0.1) -> float:
    """Distance [learner input units] at which a receptive field of ``init_D`` (r·I, or a
    diagonal: its widest direction, the smallest entry) activates at ``w_gen``, beyond which
    LWPR makes a new, empty one: √(2 ln(1/w_gen) / r)."""
    return float(np.sqrt(2.0 * np.log(1.0 / w_gen) / float(np.min(init_D))))


def metric_weights(init_D, n_in: int) -> np.ndarray:
    """Per-input weights (n_in,) under which a field of ``init_D`` (scalar or diagonal) is round
    with :func:`reach`'s radius: √(D_i / min D); distances in learner units times these are
    what a field's activation sees."""
    D = np.broadcast_to(np.asarray(init_D, dtype=float).reshape(-1), (n_in,))
    return np.sqrt(D / D.min())


def default_lwpr(spec, traj) -> LWPR:
    """LWPR with the paper's Table I settings of the robot, inputs scaled by the task's ranges."""
    return LWPR(**lwpr_settings(spec), norm_in=norm_in_for(traj))
