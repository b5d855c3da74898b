"""Pieces shared by the Gaussian-process learners (I-SSGPR and local GP regression).

* Numba kernels for an upper-triangular Cholesky factor R of a symmetric positive-definite A =
  RᵀR, stored row-major so every inner loop runs over a contiguous row: the rank-one update
  A ← A + xxᵀ (also in QR least-squares form, carrying the right-hand sides) and the two
  triangular solves. They work on the leading ``m × m`` block in place and
  allocate nothing. The inner loops run over 1-D row slices, which LLVM vectorises; indexed
  as R[k, j] the same loops stayed scalar (3x slower at m = 400).
* Input/output checks in scikit-learn's words, raised as this package's errors.
* Hyper-parameters (ARD length scales, signal and noise variance) by maximising the marginal
  likelihood of an exact GP on a random subset of a batch, shared by all outputs.
"""

from __future__ import annotations

import json
import math
import os
import warnings
import zipfile
from typing import Any

import numpy as np
from numba import njit
from scipy.linalg import solve_triangular
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.utils.validation import validate_data

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.storage import json_types, save_npz_atomic

#: Bounds of the marginal-likelihood search, in normalised units (inputs / norm_in, outputs
#: standardised): wide enough for every robot, narrow enough that L-BFGS-B never leaves the
#: region where the Cholesky factorisation is well conditioned.
LENGTH_SCALE_BOUNDS = (1e-2, 1e3)
SIGNAL_VAR_BOUNDS = (1e-2, 1e2)
NOISE_VAR_BOUNDS = (1e-6, 1.0)


@njit(cache=True, nogil=True, fastmath=True)
def _zero_with(R, x, k):  # pragma: no cover - compiled
    """The Givens rotation (c, s) that zeroes x[k] against R[k, k], which it sets to the norm."""
    rkk = R[k, k]
    xk = x[k]
    r = math.sqrt(rkk * rkk + xk * xk)
    R[k, k] = r
    return rkk / r, xk / r


@njit(cache=True, nogil=True, fastmath=True)
def _rotate(a, b, c, s):  # pragma: no cover - compiled
    """(a, b) ← (c a + s b, c b − s a), element-wise over two equal-length 1-D slices."""
    for j in range(a.shape[0]):
        aj = a[j]
        bj = b[j]
        a[j] = c * aj + s * bj
        b[j] = c * bj - s * aj


@njit(cache=True, nogil=True, fastmath=True)
def chol_update(R, x, m, g):  # pragma: no cover - compiled
    """R[:m, :m] ← the upper Cholesky factor R' of RᵀR + xxᵀ, by m Givens rotations of
    [R; xᵀ] (x[:m] is overwritten). g[:m] ← R'⁻ᵀx, read off the rotations in O(m): with
    G [R; xᵀ] = [R'; 0], x = R'ᵀ G[:m, m], and G's last column is g_k = s_k ∏_{j<k} c_j."""
    prod = 1.0
    for k in range(m):
        c, s = _zero_with(R, x, k)
        g[k] = s * prod
        prod *= c
        _rotate(R[k, k + 1 : m], x[k + 1 : m], c, s)


@njit(cache=True, nogil=True, fastmath=True)
def qr_rls_block(R, X, b, m, Z, Yb, gamma, sqrt_lam):  # pragma: no cover - compiled
    """Rows of least squares in QR form, in order: for each t < b, [R Z] ← sqrt_lam [R Z]
    (forgetting), then [R Z; X[t] Yb[t]] ← G [R Z; X[t] Yb[t]] by the m Givens rotations that
    zero X[t] (R[:m, :m] as :func:`chol_update` leaves it; X[:b, :m] overwritten). With Z = R w
    (w the least-squares weights, (m, n_out)) on entry, Z = R'w' for the weights after the rows
    and Yb[t] = γ_t (y_t − x_tᵀw_t): row t's a-priori error (w_t: the weights after the rows
    before it) times γ_t = ∏ cos (into gamma[t]), 1/γ_t² = 1 + x_tᵀA_t⁻¹x_t. No solve (the
    weights need one, only where they are kept). One sweep over R for all b rows: row k of
    [R Z] is rotated against rows t = 0 … b−1 in turn while it is in cache; every element meets
    the same operations in the same order as in b sweeps (row k of R meets the rows in order,
    row t meets R's rows in order), so R is read once per block instead of once per row."""
    for t in range(b):
        gamma[t] = 1.0
    for k in range(m):
        for t in range(b):
            if sqrt_lam != 1.0:
                for j in range(k, m):
                    R[k, j] *= sqrt_lam
                for o in range(Z.shape[1]):
                    Z[k, o] *= sqrt_lam
            x = X[t]
            c, s = _zero_with(R, x, k)
            gamma[t] *= c
            _rotate(R[k, k + 1 : m], x[k + 1 : m], c, s)
            _rotate(Z[k], Yb[t], c, s)


@njit(cache=True, nogil=True, fastmath=True)
def solve_rt(R, b, m):  # pragma: no cover - compiled
    """b[:m] ← R⁻ᵀ b (forward substitution with Rᵀ, row-wise axpy form)."""
    for j in range(m):
        v = b[j] / R[j, j]
        b[j] = v
        row = R[j, j + 1 : m]
        bs = b[j + 1 : m]
        for i in range(m - j - 1):
            bs[i] -= row[i] * v


@njit(cache=True, nogil=True, fastmath=True)
def solve_r(R, b, m):  # pragma: no cover - compiled
    """b[:m] ← R⁻¹ b (back substitution, row-wise dot form)."""
    for i in range(m - 1, -1, -1):
        row = R[i, i + 1 : m]
        bs = b[i + 1 : m]
        s = 0.0
        for j in range(m - i - 1):
            s += row[j] * bs[j]
        b[i] = (b[i] - s) / R[i, i]


@njit(cache=True, nogil=True)
def all_finite(a):  # pragma: no cover - compiled
    for v in a.ravel():
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True, nogil=True)
def all_within(a, lim):  # pragma: no cover - compiled
    """Every a[i] finite and |a[i]| <= lim[i] (1-D a and lim)."""
    for i in range(a.shape[0]):
        v = a[i]
        if not (math.isfinite(v) and abs(v) <= lim[i]):
            return False
    return True


@njit(cache=True, nogil=True)
def all_near(a, centre, lim):  # pragma: no cover - compiled
    """Every a[i] finite and |a[i] - centre[i]| <= lim[i] (1-D arrays)."""
    for i in range(a.shape[0]):
        v = a[i]
        if not (math.isfinite(v) and abs(v - centre[i]) <= lim[i]):
            return False
    return True


# ----------------------------------------------------------------------------- checks

#: Largest |x| / norm_in and |y| / output scale the GP learners accept, as LWPR's MAX_SCALE: the
#: kernels square such values (and the first batch's standard deviation squares y), and a square
#: overflows at 1.3e154 (before: a first batch with y near 1e154 gave NaN predictions).
MAX_SCALE = 1e100


def check_scale(est, data: np.ndarray, scale: np.ndarray, what: str, scale_name: str) -> None:
    """Refuse a finite value of ``data`` (n, k) beyond MAX_SCALE x ``scale`` (k,) in one line
    naming the column, as LWPR does; non-finite values are left to the finiteness checks."""
    if data.size == 0:
        return
    with np.errstate(invalid="ignore"):
        peak = np.abs(data).max(axis=0)
        bad = np.flatnonzero(np.isfinite(peak) & (peak > MAX_SCALE * scale))
    if bad.size:
        j = int(bad[0])
        setting = "norm_in" if what.startswith("X") else "norm_out"
        raise InvalidInputError(
            f"{what} column {j} has a value of magnitude {peak[j]:.3g}, beyond what "
            f"{type(est).__name__} can learn ({MAX_SCALE:g} x {scale_name}[{j}] = "
            f"{MAX_SCALE * scale[j]:.3g}): rescale it or set {setting}"
        )


def refuse_sample(est, x: np.ndarray, y: np.ndarray | None) -> None:
    """The error for one sample a kernel refused: x or y - y_mean_ out of range
    (:func:`check_scale`), else not finite."""
    check_scale(est, np.reshape(x, (1, -1)), est.norm_in_, "X", "norm_in")
    if y is not None:
        dev = np.reshape(y, (1, -1)) - est.y_mean_
        check_scale(est, dev, est.y_scale_, "y - y_mean_", "y_scale_")
        raise InvalidInputError("X and y must be finite (no NaN or inf)")
    raise InvalidInputError("X must be finite (no NaN or inf)")


def validate_xy(est, X, y, reset: bool) -> tuple[np.ndarray, np.ndarray]:
    """scikit-learn's ``validate_data`` (its messages are what the estimator checks expect), with
    its ValueErrors raised as :class:`InvalidInputError`."""

    try:
        X2, y2 = validate_data(
            est, X, y, reset=reset, multi_output=True, y_numeric=True, dtype=np.float64
        )
    except ValueError as exc:
        raise InvalidInputError(str(exc)) from None
    return np.ascontiguousarray(X2), np.asarray(y2, dtype=np.float64)


def validate_x(est, X) -> np.ndarray:

    try:
        X2 = validate_data(est, X, reset=False, dtype=np.float64)
    except ValueError as exc:
        raise InvalidInputError(str(exc)) from None
    return np.ascontiguousarray(X2)


def positive_vector(value: Any, n: int, name: str) -> np.ndarray:
    """A scalar or (n,) hyper-parameter as a positive finite (n,) float array."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a positive number or ({n},) array") from None
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] != n):
        raise InvalidParameterError(
            f"{name} must be a scalar or have shape ({n},) for {n} inputs/outputs; got {a.shape}"
        )
    a = np.broadcast_to(a, (n,)).copy()
    if not np.all(np.isfinite(a) & (a > 0)):
        raise InvalidParameterError(f"{name} must be finite and > 0; got {value!r}")
    return a


# ---------------------------------------------------------------------- hyper-parameters


def ml_hyperparameters(
    Z: np.ndarray,
    Yn: np.ndarray,
    length_scale0: np.ndarray,
    signal_var0: float,
    noise_var0: float,
    max_samples: int,
    seed: int | None,
    min_length_scale: float = LENGTH_SCALE_BOUNDS[0],
) -> tuple[np.ndarray, float, float]:
    """ARD length scales, signal and noise variance maximising an exact GP's marginal likelihood.

    The kernel is k(z, z') = σf² exp(−½ Σᵢ (zᵢ − z'ᵢ)² / ℓᵢ²) + σn² δ, shared by every output
    (the log-likelihoods of the outputs add up). L-BFGS-B from the given start, on at most
    ``max_samples`` samples drawn without replacement with ``seed``.

    Args:
        Z: Normalised inputs, (n, n_in).
        Yn: Standardised outputs, (n, n_out).
        length_scale0: Start of the length scales, (n_in,).
        signal_var0: Start of σf².
        noise_var0: Start of σn².
        max_samples: Size of the subset the likelihood is computed on.
        seed: Seed of the subset.
        min_length_scale: Lower bound of the length scales: an exact GP fitted on a small
            region (babbling) picks length scales far shorter than the region the learner must
            then generalise to.

    Returns:
        (length_scale (n_in,), signal_var, noise_var).
    """

    if len(Z) > max_samples:
        idx = np.random.default_rng(seed).choice(len(Z), size=max_samples, replace=False)
        Z, Yn = Z[np.sort(idx)], Yn[np.sort(idx)]
    lo, hi = max(min_length_scale, LENGTH_SCALE_BOUNDS[0]), LENGTH_SCALE_BOUNDS[1]
    kernel = ConstantKernel(
        float(np.clip(signal_var0, *SIGNAL_VAR_BOUNDS)), SIGNAL_VAR_BOUNDS
    ) * RBF(np.clip(length_scale0, lo, hi), (lo, hi)) + WhiteKernel(
        float(np.clip(noise_var0, *NOISE_VAR_BOUNDS)), NOISE_VAR_BOUNDS
    )
    gp = GaussianProcessRegressor(kernel, alpha=1e-10, normalize_y=False, random_state=seed)
    with warnings.catch_warnings():
        # A bound reached (an input that does not matter: ℓ → upper bound) is a valid answer.
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(Z, Yn)
    k = gp.kernel_
    ell = np.broadcast_to(np.asarray(k.k1.k2.length_scale, dtype=float), (Z.shape[1],)).copy()
    return ell, float(k.k1.k1.constant_value), float(k.k2.noise_level)


def ssgp_neg_log_likelihood(theta: np.ndarray, Z: np.ndarray, Yn: np.ndarray, W: np.ndarray):
    """Negative log marginal likelihood of the sparse spectrum GP, summed over outputs.

    θ = (log ℓ (n_in), log σf², log σn²); W (D, n_in) the fixed standard-normal frequencies.
    With Φ = √(σf²/D) [cos(Z Ωᵀ), sin(Z Ωᵀ)], Ω = W / ℓ, and A = ΦᵀΦ + σn² I (m = 2D):
    −log p(y) = ½ [(yᵀy − yᵀΦA⁻¹Φᵀy)/σn² + log|A| + (n − m) log σn² + n log 2π] per output.
    """
    n_in = Z.shape[1]
    ell = np.exp(theta[:n_in])
    sf2, sn2 = np.exp(theta[n_in]), np.exp(theta[n_in + 1])
    D = W.shape[0]
    U = Z @ (W / ell).T
    Phi = math.sqrt(sf2 / D) * np.hstack([np.cos(U), np.sin(U)])
    n, m = Phi.shape
    A = Phi.T @ Phi + sn2 * np.eye(m)
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return 1e20

    B = solve_triangular(L, Phi.T @ Yn, lower=True, check_finite=False)
    quad = (np.sum(Yn * Yn) - np.sum(B * B)) / sn2
    n_out = Yn.shape[1]
    logdet = 2.0 * np.sum(np.log(np.diag(L)))
    return 0.5 * (quad + n_out * (logdet + (n - m) * np.log(sn2) + n * np.log(2 * np.pi)))


def ml_ssgp_hyperparameters(
    Z: np.ndarray,
    Yn: np.ndarray,
    W: np.ndarray,
    length_scale0: np.ndarray,
    signal_var0: float,
    noise_var0: float,
    max_samples: int,
    seed: int | None,
    min_length_scale: float = LENGTH_SCALE_BOUNDS[0],
) -> tuple[np.ndarray, float, float]:
    """ARD length scales, σf² and σn² maximising the sparse spectrum GP's own marginal likelihood
    (:func:`ssgp_neg_log_likelihood`, the fixed frequencies W), L-BFGS-B from the given start on
    at most ``max_samples`` samples drawn with ``seed``. Unlike the exact GP's optimum, this one
    accounts for the finite number of features (an exact GP's tiny noise overfits with them)."""

    if len(Z) > max_samples:
        idx = np.sort(np.random.default_rng(seed).choice(len(Z), size=max_samples, replace=False))
        Z, Yn = Z[idx], Yn[idx]
    lo = max(min_length_scale, LENGTH_SCALE_BOUNDS[0])
    bounds = [(np.log(lo), np.log(LENGTH_SCALE_BOUNDS[1]))] * Z.shape[1]
    bounds += [tuple(np.log(SIGNAL_VAR_BOUNDS)), tuple(np.log(NOISE_VAR_BOUNDS))]
    x0 = np.concatenate(
        [np.log(np.clip(length_scale0, lo, LENGTH_SCALE_BOUNDS[1])), [np.log(signal_var0)],
         [np.log(noise_var0)]]
    )
    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
    res = minimize(
        ssgp_neg_log_likelihood, x0, args=(Z, Yn, W), method="L-BFGS-B", bounds=bounds,
        options=dict(maxiter=60),
    )
    n_in = Z.shape[1]
    return np.exp(res.x[:n_in]), float(np.exp(res.x[n_in])), float(np.exp(res.x[n_in + 1]))


class KernelEstimatorMixin:
    """What the GP learners share as estimators: their numba-bound kernels (attributes named
    ``_k_*``) are rebuilt by ``_bind()`` rather than pickled, "not fitted" is one message, and
    they take one or several outputs. ``_fitted_attribute`` names the attribute a fitted model
    has. Listed before scikit-learn's bases, so ``super()`` reaches them."""

    _fitted_attribute = "n_features_in_"

    def _check_fitted(self) -> None:
        if not hasattr(self, self._fitted_attribute):
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet: call fit or partial_fit first"
            )

    def __getstate__(self) -> dict[str, Any]:
        state = dict(super().__getstate__())
        for name in [k for k in state if k.startswith("_k_")]:
            state.pop(name)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        super().__setstate__(state)
        if hasattr(self, self._fitted_attribute):
            self._bind()

    # ------------------------------------------------------------ save and load
    # Both learners' files: ``meta_json`` (format, version, params, the fitted scalars below and
    # the learner's own extra fields) and their arrays (docs/learners.md).

    _file_format = ""
    _file_version = 1
    _file_versions_read: tuple[int, ...] = ()  # versions load accepts; () = only the current one
    _META = ("n_features_in", "n_outputs", "single_output", "optimized", "signal_var",
             "noise_var", "n_samples_seen")  # fmt: skip

    def _save_npz(self, path, arrays: dict[str, np.ndarray], **extra: Any) -> None:
        meta = dict(
            format=self._file_format,
            version=self._file_version,
            params=json_types(self.get_params()),
            **{name: getattr(self, name + "_") for name in self._META},
            **extra,
        )
        save_npz_atomic(path, meta_json=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def _read_npz(
        cls, path, names, dtype=None, optional=()
    ) -> tuple[Any, dict, dict[str, np.ndarray], str]:
        """The model with the file's hyper-parameters and fitted scalars, the meta dict, the
        named arrays (of ``optional``, those the file has) and the path as text; the format and
        version checked (any of ``_file_versions_read``)."""

        where = os.fspath(path)
        fmt, versions = cls._file_format, cls._file_versions_read or (cls._file_version,)
        try:
            with np.load(where, allow_pickle=False) as f:
                meta = json.loads(str(f["meta_json"]))
                present = [name for name in optional if name in f.files]
                arrays = {
                    name: np.ascontiguousarray(f[name], dtype=dtype)
                    for name in (*names, *present)
                }
        except (KeyError, ValueError, OSError) as exc:
            raise InvalidInputError(f"{where!r} is not an {fmt} file: {exc}") from None
        except EOFError:  # np.load of an empty file
            raise InvalidInputError(f"{where!r} is not an {fmt} file: it is empty") from None
        except zipfile.BadZipFile as exc:  # truncated, or a member's CRC does not match
            raise InvalidInputError(
                f"{where!r} is not an {fmt} file: not a complete .npz archive ({exc})"
            ) from None
        if meta.get("format") != fmt or meta.get("version") not in versions:
            wanted = " or ".join(map(str, versions))
            raise InvalidInputError(f"{where!r} is not an {fmt} file of version {wanted}")
        model = cls(**meta["params"])
        model.n_features_in_, model.n_outputs_ = int(meta["n_features_in"]), int(meta["n_outputs"])
        model.single_output_ = bool(meta["single_output"])
        model.optimized_ = bool(meta["optimized"])
        model.signal_var_ = float(meta["signal_var"])
        model.noise_var_ = float(meta["noise_var"])
        model.n_samples_seen_ = int(meta["n_samples_seen"])
        return model, meta, arrays, where

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags


#: Floor of a per-output variance scale (a fit exact to round-off would otherwise give 0).
VAR_SCALE_MIN = 1e-6


def ml_variance_scale(quad: np.ndarray, n: float) -> np.ndarray:
    """Per-output maximum-likelihood factor κ of a GP's covariance, given its kernel: for
    y ~ N(0, κ C) with C = K + σn²I, κ = yᵀC⁻¹y / n. ``quad`` holds yᵀC⁻¹y per output (n_out,)
    and n the number of samples; κ multiplies the signal and the noise variance alike, so the
    predictive mean is unchanged and the predictive variance scales by κ. Floored at
    VAR_SCALE_MIN; ones without data."""
    quad = np.asarray(quad, dtype=float)
    if not n > 0:
        return np.ones_like(quad)
    return np.maximum(quad / n, VAR_SCALE_MIN)


def check_arrays(where: str, arrays: dict[str, np.ndarray], shapes: dict[str, tuple]) -> None:
    """Each named array has its shape and only finite values, or one line says which does not."""
    for name, shape in shapes.items():
        a = arrays[name]
        if a.shape != shape or not np.all(np.isfinite(a)):
            raise InvalidInputError(
                f"{where!r}: {name} has shape {a.shape}, expected {shape} and finite values"
            )
