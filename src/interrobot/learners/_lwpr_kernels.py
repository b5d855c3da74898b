"""Numba kernels of LWPR: one update or prediction pass over a whole batch of samples.

The receptive fields (RFs) live in preallocated arrays with a leading (output, rf) index, so the
kernels never allocate per sample and never touch a Python object. Everything here is private; the
public interface and the meaning of every quantity are in :mod:`interrobot.learners.lwpr` and
``docs/lwpr.md``.

Notation (n = number of inputs, R = number of PLS projections of an RF, R <= n):

* ``rf_c[o, k]`` (n,): centre; ``rf_M[o, k]`` (n, n): upper-triangular Cholesky factor of the
  distance metric D = MᵀM; ``rf_md[o, k]`` (n,): the diagonal of M, kept contiguous because it is
  all the activation needs when ``diag_only``.
* ``rf_mat[o, k, slot]`` (n, n) matrices, ``rf_vec[o, k, slot]`` (n,) vectors, ``rf_sc[o, k, slot]``
  scalars and ``rf_int[o, k, slot]`` integers, with the slots named below. Row r of a per-projection
  matrix (U, P, ...) belongs to projection r.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Slots of rf_mat: (n, n) matrices of an RF.
D_ = 0  # distance metric D = MᵀM
ALPHA = 1  # learning rates of the elements of M
LOGA = 2  # log(ALPHA), the variable the meta (delta-bar-delta) rule adapts
HMETA = 3  # meta: decaying trace of recent steps of M
U_ = 4  # row r: unit projection direction of projection r (rls: the inverse covariance, below)
SXY = 5  # row r: forgetting sum of w * target_r * xres_r (U_ is its direction)
P_ = 6  # row r: regression of xres_r on s_r (deflation vector), SSX / SSS2
SSX = 7  # row r: forgetting sum of w * s_r * xres_r
NMAT = 8

# Slots of rf_vec: (n,) vectors; per-projection entries are indexed by r.
BETA = 0  # regression coefficient of projection r (rls: of input r)
MEANX = 1  # weighted input mean (the local origin of the linear model)
VARX = 2  # weighted input variance
SSS2 = 3  # forgetting sum of w * s_r^2
SSY = 4  # forgetting sum of w * s_r * target_r
SUMW = 5  # forgetting sum of w, per projection
SECV2 = 6  # forgetting sum of w * e_cv_r^2 (leave-one-out residual after projection r)
NDATA = 7  # forgetting count of samples seen, per projection
LAM = 8  # forgetting factor lambda of projection r
HTR = 9  # full metric gradient: forgetting sum of w s_r e_cv / (1 - h) (the paper's H)
RTR = 10  # full metric gradient: forgetting sum of w^2 s_r^2 e_cv^2 / (1 - h) (the paper's R)
NVEC_FILE = 11  # the slots above are the learned state (saved); the two below are derived
DDIAG = 11  # copy of the diagonal of D_, contiguous (the diagonal metric step reads it)
ADIAG = 12  # copy of the diagonal of ALPHA, contiguous
NVEC = 13

# Slots of rf_sc: scalars.
BETA0 = 0  # weighted output mean (intercept)
SUME2 = 1  # forgetting sum of w * e^2, the training residual after the update
NSC = 2

# Slots of rf_int.
NREG = 0  # number of PLS projections in use (rls: 1)
TRUST = 1  # 1 once the RF has seen more than 2 * n samples
NINT = 2

# Slots of the float parameter vector fprm.
F_W_GEN = 0
F_W_PRUNE = 1
F_PENALTY = 2  # already divided by n (the penalty term is penalty / n * sum D_ij^2)
F_META_RATE = 3
F_INIT_LAMBDA = 4
F_FINAL_LAMBDA = 5
F_TAU_LAMBDA = 6
F_INIT_S2 = 7
F_ADD_THRESHOLD = 8
F_DIAG_ONLY = 9  # 0/1
F_UPDATE_D = 10  # 0/1
F_META = 11  # 0/1
F_KERNEL = 12  # 0 Gaussian, 1 BiSquare
F_DIST_GRAD = 13  # metric gradient: 0 leading term, 1 full (H and R terms)
F_REGRESSION = 14  # local regression: 0 incremental PLS, 1 recursive least squares (rls)
F_ADD_RULE = 15  # when a projection may be added: 0 after 2n samples, 1 the reference library's
F_FALLBACK = 16  # where no trustworthy RF is active: 0 predict 0, 1 the nearest trustworthy RF's
NFPRM = 17

GAUSSIAN = 0
BISQUARE = 1

GRAD_LEADING = 0
GRAD_FULL = 1

PLS = 0
RLS = 1

ADD_COUNT = 0
ADD_LIBRARY = 1

FALLBACK_ZERO = 0
FALLBACK_NEAREST = 1

# With regression "rls" an RF fits all n inputs at once by exponentially weighted recursive least
# squares (the local model of RFWR, Schaal & Atkeson 1998) instead of PLS projections. It keeps
# the same weighted means (MEANX, BETA0) and error sums of its one "projection" r = 0 (SUMW,
# NDATA, SECV2, LAM, SUME2); rf_mat[U_] holds the inverse P = C⁻¹ of the weighted input
# covariance about the mean, C = init_S2·I (a ridge prior forgetting decays, as it decays PLS's
# init_S2) + Σ λ-discounted w (x − m)(x − m)ᵀ, and rf_vec[BETA] the coefficients β = P Σ w (x − m)
# (y − ȳ). Each sample is an exact rank-one update (_rls_step), O(n²): the model after N samples
# is the weighted ridge regression on them, where PLS needs several passes to converge.

# Every kernel is compiled without NRT reference counting (numba's _nrt=False): they allocate
# nothing and only index caller-owned arrays, and with counting on, each pass of an array to a
# helper cost an atomic increment and decrement - most of the time of an update, measured.
# They touch no Python object either, so they release the GIL (models in threads run in parallel).
_jit = njit(cache=True, nogil=True, _nrt=False)
_jit_inline = njit(cache=True, nogil=True, _nrt=False, inline="always")

# Status codes of the batch kernels (sample indices are >= 0).
BAD_X = -1
BAD_Y = -2

# RFs whose activation does not exceed this are neither updated nor asked to predict by default.
W_ACTIVE = 0.001
# log of the learning rates is kept in this range so that exp() neither overflows nor underflows.
LOGA_MIN = -30.0
LOGA_MAX = 30.0


@_jit_inline
def _kernel_w(q, kernel):
    """Activation for a squared Mahalanobis distance q = (x-c)ᵀD(x-c)."""
    if kernel == GAUSSIAN:
        return math.exp(-0.5 * q)
    # BiSquare (1 - q/4)^2: the same slope as the Gaussian at the centre, zero beyond q = 4.
    d = 1.0 - 0.25 * q
    return d * d if d > 0.0 else 0.0


@_jit_inline
def _q_limit(w_min, kernel):
    """The q beyond which the activation is below w_min: lets the distance sum stop early."""
    if kernel == GAUSSIAN:
        return -2.0 * math.log(w_min)
    return 4.0 * (1.0 - math.sqrt(w_min))


@_jit_inline
def _distance(xn, o, k, rf_c, rf_M, rf_md, diag_only, q_stop, dx):
    """q = |M (x - c)|^2 for RF k of output o, with dx = x - c written out; for a full M it stops
    once q exceeds q_stop.

    The partial sums only grow, so an RF far away is rejected after a few rows of M; dx is then
    incomplete. A diagonal M sums to the end: there the early exit's data-dependent branch, taken
    or not at random, cost more than the few products it saved (benchmarks/lwpr_bench.py).
    """
    n = xn.shape[0]
    q = 0.0
    if diag_only:
        for i in range(n):
            d = xn[i] - rf_c[o, k, i]
            dx[i] = d
            t = rf_md[o, k, i] * d
            q += t * t
        return q
    for i in range(n):
        dx[i] = xn[i] - rf_c[o, k, i]
    for a in range(n):
        t = 0.0
        for j in range(a, n):
            t += rf_M[o, k, a, j] * dx[j]
        q += t * t
        if q > q_stop:
            return q
    return q


@_jit_inline
def _project(rf_mat, o, k, z, nreg, xres, s):
    """PLS projections of z: s_r = U_r · xres_r with xres_0 = z, xres_{r+1} = xres_r - s_r P_r."""
    n = z.shape[0]
    for i in range(n):
        xres[0, i] = z[i]
    for r in range(nreg):
        acc = 0.0
        for i in range(n):
            acc += rf_mat[o, k, U_, r, i] * xres[r, i]
        s[r] = acc
        if r + 1 < nreg:
            for i in range(n):
                xres[r + 1, i] = xres[r, i] - acc * rf_mat[o, k, P_, r, i]


@_jit
def _init_rf(o, k, xn, yn, M0, D0, A0, fprm, rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int):
    """Reset slot k of output o to a fresh RF centred at xn with metric factor M0 and rates A0."""
    n = xn.shape[0]
    mat = rf_mat[o, k]
    vec = rf_vec[o, k]
    mat[:, :, :] = 0.0
    vec[:, :] = 0.0
    for i in range(n):
        rf_c[o, k, i] = xn[i]
        rf_md[o, k, i] = M0[i, i]
        vec[MEANX, i] = xn[i]
        vec[SSS2, i] = fprm[F_INIT_S2]
        vec[LAM, i] = fprm[F_INIT_LAMBDA]
        # The creating sample counts as seen with activation 1 (it sits at the centre, so it
        # adds nothing to the PLS sums); later means then start from it.
        vec[SUMW, i] = 1.0
        vec[NDATA, i] = 1.0
        # Projection r starts along input axis r; the first update re-estimates its direction.
        mat[U_, i, i] = 1.0
        mat[P_, i, i] = 1.0
        for j in range(n):
            rf_M[o, k, i, j] = M0[i, j]
            mat[D_, i, j] = D0[i, j]
            mat[ALPHA, i, j] = A0[i, j]
            mat[LOGA, i, j] = min(max(math.log(A0[i, j]), LOGA_MIN), LOGA_MAX)
        vec[DDIAG, i] = D0[i, i]
        vec[ADIAG, i] = A0[i, i]
    rf_sc[o, k, BETA0] = yn
    rf_sc[o, k, SUME2] = 0.0
    # Two projections to start with (the add test compares the last two), one if n == 1.
    rf_int[o, k, NREG] = 2 if n >= 2 else 1
    rf_int[o, k, TRUST] = 0
    if fprm[F_REGRESSION] > 0.5:
        inv_s2 = 1.0 / fprm[F_INIT_S2]
        for i in range(n):
            mat[U_, i, i] = inv_s2
        rf_int[o, k, NREG] = 1


# Rows of the workspace ws, (workspace_rows(n), n), owned by the caller.
W_Z = 0  # input relative to the RF's mean
W_S = 1  # projections s_r
W_ECV = 2  # leave-one-out residual after projection r
W_TGT = 3  # regression target of projection r
W_MDX = 4  # M dx
W_DX = 5  # input relative to the RF's centre
W_XN = 6  # normalised input
W_SN = 7  # projections s_r under the updated model (full metric gradient)
W_XRES = 8  # rows W_XRES + r: residual input entering projection r
# then rows W_XRES + n + a: (M D)[a, :]


def workspace_rows(n: int) -> int:
    return W_XRES + 2 * n


# Candidate cache of the single-sample paths (the online loop): at a point x0 it lists, per
# output, every RF that can be active anywhere within `radius` of x0; while the queries stay in
# that ball only those RFs (and any created since) are scanned, instead of all of them. It never
# changes a result: by the triangle inequality |M(x - c)| >= |M(x0 - c)| - L |x - x0|, with L
# >= |M| (the largest |M_ii| for a diagonal M, the Frobenius norm sqrt(trace D) else), so an RF
# left out has q > q_stop everywhere in the ball, as the full scan would have found; the listed
# RFs are visited in index order, as in the full scan. Only listed RFs change their metric there
# (an RF updated is active, so listed), so the bounds of the others stay valid; a pruning (slots
# move) or any batch call clears the cache. Derived, per process: never saved.
# cint = [valid, then per output the RF count at the build (RFs from there on are scanned
# anyway), then per output the number of listed RFs]; cidx[o, :count] the listed RFs, ascending;
# cfl = [radius, x0 (n)]. CACHE_SLACK covers round-off in the bounds (relative, generous).
CACHE_SLACK = 1e-9


def cache_ints(n_out: int) -> int:
    return 1 + 2 * n_out


@_jit_inline
def _q_stop_update(fprm):
    """q beyond which an RF matters neither for the update nor for creation (inheriting a
    neighbour's metric needs w > 0.1 * w_gen)."""
    return _q_limit(min(W_ACTIVE, 0.1 * fprm[F_W_GEN]), int(fprm[F_KERNEL]))


@_jit_inline
def _metric_bound(o, k, rf_md, rf_mat, diag_only):
    """An upper bound of the operator norm of RF k's M (times 1 + CACHE_SLACK)."""
    n = rf_md.shape[2]
    b = 0.0
    if diag_only:
        for i in range(n):
            v = abs(rf_md[o, k, i])
            if v > b:
                b = v
    else:
        for i in range(n):
            b += rf_mat[o, k, D_, i, i]
        b = math.sqrt(b)
    return b * (1.0 + CACHE_SLACK)


@_jit
def _cache_prepare(xn, fprm, n_rf, rf_c, rf_M, rf_md, rf_mat, cidx, cint, cfl, dx):
    """Make the candidate cache valid at xn: keep it if xn is inside its ball, else rebuild it
    around xn (one scan over all RFs, stopping early as the plain scan does)."""
    n = xn.shape[0]
    n_out = n_rf.shape[0]
    radius = cfl[0]
    if cint[0] == 1:
        d2 = 0.0
        for j in range(n):
            d = xn[j] - cfl[1 + j]
            d2 += d * d
        if math.sqrt(d2) * (1.0 + CACHE_SLACK) <= radius:
            return
    diag_only = fprm[F_DIAG_ONLY] > 0.5
    r_stop = math.sqrt(_q_stop_update(fprm)) * (1.0 + CACHE_SLACK)
    for j in range(n):
        cfl[1 + j] = xn[j]
    for o in range(n_out):
        m = 0
        for k in range(n_rf[o]):
            lim = r_stop + radius * _metric_bound(o, k, rf_md, rf_mat, diag_only)
            lim2 = lim * lim * (1.0 + CACHE_SLACK)
            if _distance(xn, o, k, rf_c, rf_M, rf_md, diag_only, lim2, dx) <= lim2:
                cidx[o, m] = k
                m += 1
        cint[1 + o] = n_rf[o]
        cint[1 + n_out + o] = m
    cint[0] = 1


@_jit_inline
def _scan_count(o, cached, n_rf, cint):
    """RFs of output o to visit: (number listed in the cache, first RF after them, total)."""
    if not cached:
        return 0, 0, n_rf[o]
    n_out = n_rf.shape[0]
    n_c = cint[1 + n_out + o]
    tail = cint[1 + o]
    return n_c, tail, n_c + n_rf[o] - tail


@_jit_inline
def _scan_rf(j, o, n_c, tail, cidx):
    """The j-th RF to visit: the cache's list, then every RF created since the build."""
    if j < n_c:
        return cidx[o, j]
    return tail + (j - n_c)


@_jit_inline
def _diag_distances(xn, o, n_visit, n_c, tail, cidx, rf_c, rf_md, act):
    """q of every RF to visit, for a diagonal M, into act[j, 1] (visit j): a loop without
    data-dependent branches, so the RFs overlap in the pipeline; one pass over them, testing each
    q as _distance does, took longer. The caller's second loop reads act[j, 1] and compacts its
    rows in place (the row it writes, n_act <= j, has already been read)."""
    for j in range(n_visit):
        k = _scan_rf(j, o, n_c, tail, cidx)
        q = 0.0
        for i in range(xn.shape[0]):
            t = rf_md[o, k, i] * (xn[i] - rf_c[o, k, i])
            q += t * t
        act[j, 1] = q


@_jit_inline
def _update_metric(
    o, k, dx, w, dwdq, ddwdqdq, dJ1dw, d2J1dw2, W, tm, fprm, rf_M, rf_md, rf_mat, rf_vec, ws
):
    """One gradient step on the Cholesky factor M of RF k, then D = MᵀM (both in place, and the
    diagonal copy rf_md).

    J = J1 + (w / W) * penalty * sum(D_ij^2). With q = |M dx|^2: dq/dM_am = 2 (M dx)_a dx_m and
    d2q/dM_am^2 = 2 dx_m^2, so dw/dM = dwdq * dq/dM; the penalty gradient is 4 penalty (M D)_am.
    Only the upper triangle (the diagonal with diag_only) is a free parameter. An element whose
    step would exceed 0.1 * max|M| is not changed and its learning rate is halved.
    """
    if fprm[F_DIAG_ONLY] > 0.5:
        _update_metric_diag(o, k, dx, w, dwdq, ddwdqdq, dJ1dw, d2J1dw2, W, tm, fprm, rf_M, rf_md,
                            rf_mat, rf_vec)  # fmt: skip
        return
    n = dx.shape[0]
    meta = fprm[F_META] > 0.5
    penalty = fprm[F_PENALTY]
    meta_rate = fprm[F_META_RATE]
    pw = w / W
    md0 = W_XRES + n  # first row of (M D) in ws
    max_m = 0.0
    for a in range(n):
        acc = 0.0
        for j in range(a, n):
            v = rf_M[o, k, a, j]
            acc += v * dx[j]
            if abs(v) > max_m:
                max_m = abs(v)
        ws[W_MDX, a] = acc
    # (M D)_am for the free elements, computed before M changes.
    for a in range(n):
        for m in range(a, n):
            acc = 0.0
            for j in range(a, n):
                acc += rf_M[o, k, a, j] * rf_mat[o, k, D_, j, m]
            ws[md0 + a, m] = acc
    max_step = 0.1 * max_m
    for a in range(n):
        row2 = 0.0
        if meta:
            for j in range(a, n):
                row2 += rf_M[o, k, a, j] * rf_M[o, k, a, j]
        for m in range(a, n):
            dq = 2.0 * ws[W_MDX, a] * dx[m]
            dwdM = dwdq * dq
            grad = dJ1dw * dwdM + pw * 4.0 * penalty * ws[md0 + a, m]
            if meta:
                # Delta-bar-delta (IDBD): raise the rate while successive steps agree in sign.
                la = rf_mat[o, k, LOGA, a, m] - meta_rate * grad * rf_mat[o, k, HMETA, a, m]
                la = min(max(la, LOGA_MIN), LOGA_MAX)
                rf_mat[o, k, LOGA, a, m] = la
                rf_mat[o, k, ALPHA, a, m] = math.exp(la)
            alpha = rf_mat[o, k, ALPHA, a, m]
            step = -alpha * tm * grad
            if abs(step) > max_step:
                alpha *= 0.5
                rf_mat[o, k, ALPHA, a, m] = alpha
                if meta:
                    la = min(max(math.log(alpha), LOGA_MIN), LOGA_MAX)
                    rf_mat[o, k, LOGA, a, m] = la
                step = 0.0
            else:
                rf_M[o, k, a, m] += step
            if meta:
                mam = rf_M[o, k, a, m]
                ddw = ddwdqdq * dq * dq + dwdq * 2.0 * dx[m] * dx[m]
                dd_pen = 4.0 * penalty * (rf_mat[o, k, D_, m, m] + row2 + mam * mam)
                curv = dJ1dw * ddw + d2J1dw2 * dwdM * dwdM + pw * dd_pen
                # The trace decays by (1 - alpha * curvature), clipped to [0, 1]: the curvature
                # estimate can be negative here (unlike IDBD's x^2), and a factor above 1 would
                # let the trace grow by itself until it overflows.
                f = 1.0 - alpha * tm * curv
                f = min(max(f, 0.0), 1.0)
                rf_mat[o, k, HMETA, a, m] = rf_mat[o, k, HMETA, a, m] * f + step
    for i in range(n):
        for j in range(i, n):
            acc = 0.0
            for a in range(i + 1):
                acc += rf_M[o, k, a, i] * rf_M[o, k, a, j]
            rf_mat[o, k, D_, i, j] = acc
            rf_mat[o, k, D_, j, i] = acc
    for i in range(n):
        rf_md[o, k, i] = rf_M[o, k, i, i]
        rf_vec[o, k, DDIAG, i] = rf_mat[o, k, D_, i, i]
        rf_vec[o, k, ADIAG, i] = rf_mat[o, k, ALPHA, i, i]


@_jit_inline
def _update_metric_diag(
    o, k, dx, w, dwdq, ddwdqdq, dJ1dw, d2J1dw2, W, tm, fprm, rf_M, rf_md, rf_mat, rf_vec
):
    """_update_metric for a diagonal M, the same arithmetic in the same order. M is read from its
    contiguous copy rf_md (equal to M's diagonal), and M's and D's diagonals, one cache line
    apart per element in the state arrays, are written only where a value changes: late in
    learning the step scale tm makes most steps smaller than M's rounding, and these scattered
    writes (and their cache misses) were the bulk of the step's cost. For the same reason D's and
    ALPHA's diagonals are read from their contiguous copies in rf_vec (DDIAG, ADIAG), and both
    places are written."""
    n = dx.shape[0]
    meta = fprm[F_META] > 0.5
    penalty = fprm[F_PENALTY]
    meta_rate = fprm[F_META_RATE]
    pw = w / W
    max_m = 0.0
    for a in range(n):
        v = abs(rf_md[o, k, a])
        if v > max_m:
            max_m = v
    max_step = 0.1 * max_m
    for a in range(n):
        mold = rf_md[o, k, a]
        d_aa = rf_vec[o, k, DDIAG, a]
        md_aa = mold * d_aa  # (M D)_aa, before M changes
        dq = 2.0 * (0.0 + mold * dx[a]) * dx[a]
        dwdM = dwdq * dq
        grad = dJ1dw * dwdM + pw * 4.0 * penalty * md_aa
        if meta:
            la = rf_mat[o, k, LOGA, a, a] - meta_rate * grad * rf_mat[o, k, HMETA, a, a]
            la = min(max(la, LOGA_MIN), LOGA_MAX)
            rf_mat[o, k, LOGA, a, a] = la
            alpha = math.exp(la)
            rf_mat[o, k, ALPHA, a, a] = alpha
            rf_vec[o, k, ADIAG, a] = alpha
        alpha = rf_vec[o, k, ADIAG, a]
        step = -alpha * tm * grad
        mnew = mold
        if abs(step) > max_step:
            alpha *= 0.5
            rf_mat[o, k, ALPHA, a, a] = alpha
            rf_vec[o, k, ADIAG, a] = alpha
            if meta:
                la = min(max(math.log(alpha), LOGA_MIN), LOGA_MAX)
                rf_mat[o, k, LOGA, a, a] = la
            step = 0.0
        else:
            mnew = mold + step
            if mnew != mold:
                rf_M[o, k, a, a] = mnew
                rf_md[o, k, a] = mnew
        if meta:
            ddw = ddwdqdq * dq * dq + dwdq * 2.0 * dx[a] * dx[a]
            dd_pen = 4.0 * penalty * (d_aa + (0.0 + mold * mold) + mnew * mnew)
            curv = dJ1dw * ddw + d2J1dw2 * dwdM * dwdM + pw * dd_pen
            f = 1.0 - alpha * tm * curv
            f = min(max(f, 0.0), 1.0)
            rf_mat[o, k, HMETA, a, a] = rf_mat[o, k, HMETA, a, a] * f + step
        d_new = mnew * mnew
        if d_new != d_aa:
            rf_mat[o, k, D_, a, a] = d_new
            rf_vec[o, k, DDIAG, a] = d_new


@_jit_inline
def _residual_updated(o, k, yres, nreg, rf_mat, rf_vec, ws):
    """The sample's projections under the updated U and P into ws[W_SN] (z = ws[W_Z], unchanged
    since the means update), and its residual yres - sum_r beta_r s_r under the updated model."""
    n = ws.shape[1]
    for i in range(n):
        ws[W_XRES, i] = ws[W_Z, i]
    e = yres
    for r in range(nreg):
        sr = 0.0
        for i in range(n):
            sr += rf_mat[o, k, U_, r, i] * ws[W_XRES + r, i]
        ws[W_SN, r] = sr
        if r + 1 < nreg:
            for i in range(n):
                ws[W_XRES + r + 1, i] = ws[W_XRES + r, i] - sr * rf_mat[o, k, P_, r, i]
        e -= rf_vec[o, k, BETA, r] * sr
    return e


@_jit_inline
def _metric_full(o, k, w, q, dx, e, sum_e2, fprm, rf_M, rf_md, rf_mat, rf_vec, rf_int, ws):
    """The metric step with the full gradient of the leave-one-out cost (VDS 2005, appendix):
    dJ1/dw = (e_cv^2 - E/W - sum_r [2 e Ps_r H_r + 2 Ps_r^2 R_r]) / W, Ps_r = s_r / SS_r, with the
    sample's projections s and residual e under the updated model; then the traces H and R take
    the sample. Only projections with n_r (1 - lambda_0) > 0.1 enter; none while the first one has
    not (the RF's first ~100 updates at lambda = 0.999), as in the reference library."""
    nreg = rf_int[o, k, NREG]
    last = nreg - 1
    lam0 = rf_vec[o, k, LAM, 0]
    if not rf_vec[o, k, NDATA, 0] * (1.0 - lam0) > 0.1:
        return
    # ws[W_SN] and e: the sample's projections and residual under the updated model.
    h = 0.0
    for r in range(nreg):
        sr = ws[W_SN, r]
        if rf_vec[o, k, NDATA, r] * (1.0 - lam0) > 0.1:
            h += sr * sr / rf_vec[o, k, SSS2, r]
    h *= w
    if not h < 1.0:  # the leave-one-out residual is undefined
        return
    e_cv = ws[W_ECV, last]
    E = rf_vec[o, k, SECV2, last]
    W = rf_vec[o, k, SUMW, last]
    ratio = sum_e2 / (E + 1e-10)
    tm = ratio * ratio * ratio * ratio
    if tm > 1.0:
        tm = 1.0
    acc = e_cv * e_cv - E / W
    for r in range(nreg):
        if rf_vec[o, k, NDATA, r] * (1.0 - lam0) > 0.1:
            ps = ws[W_SN, r] / rf_vec[o, k, SSS2, r]
            acc -= 2.0 * ps * e * rf_vec[o, k, HTR, r] + 2.0 * ps * ps * rf_vec[o, k, RTR, r]
    dJ1dw = acc / W
    d2J1dw2 = -2.0 * dJ1dw / W
    if int(fprm[F_KERNEL]) == GAUSSIAN:
        dwdq = -0.5 * w
        ddwdqdq = 0.25 * w
    else:
        dwdq = -0.5 * (1.0 - 0.25 * q)
        ddwdqdq = 0.125
    _update_metric(
        o, k, dx, w, dwdq, ddwdqdq, dJ1dw, d2J1dw2, W, tm, fprm, rf_M, rf_md, rf_mat, rf_vec, ws
    )
    # The traces take this sample after its own gradient (they hold the earlier samples).
    gh = w / (1.0 - h) * e_cv * tm
    gr = w * w * e_cv * e_cv / (1.0 - h) * tm
    for r in range(nreg):
        if rf_vec[o, k, NDATA, r] * (1.0 - lam0) > 0.1:
            lr = rf_vec[o, k, LAM, r]
            sr = ws[W_SN, r]
            rf_vec[o, k, HTR, r] = lr * rf_vec[o, k, HTR, r] + gh * sr
            rf_vec[o, k, RTR, r] = lr * rf_vec[o, k, RTR, r] + gr * sr * sr


@_jit_inline
def _rls_step(o, k, w, w_old, yres, rf_mat, rf_vec, rf_sc, ws):
    """RF k's recursive least squares step (regression "rls") with (x, y) at activation w, after
    the means took the sample: z = x − m_new (ws[W_Z]) and yres = y − ȳ_new. With w_old the
    discounted weight before, d = x − m_old = g z and y − ȳ_old = g yres, g = (w_old + w) /
    w_old, and the covariance gains a d dᵀ, a = w w_old / (w_old + w) (the weighted Welford
    step). Sherman-Morrison with u = P d, δ = λ + a dᵀu: P ← (P − a u uᵀ / δ) / λ and β ← β +
    a u e_cv g / δ, where e_cv = yres − zᵀβ is the residual before the update (leave-one-out);
    the residual after it is e_cv λ / δ. Updates the error sums and counts of slot r = 0 and
    returns the sample's leverage w zᵀP_new z = w dᵀu / (δ g²)."""
    n = ws.shape[1]
    lam = rf_vec[o, k, LAM, 0]
    g = (w_old + w) / w_old
    a = w * w_old / (w_old + w)
    pred = 0.0
    dpd = 0.0
    for i in range(n):
        pred += rf_vec[o, k, BETA, i] * ws[W_Z, i]
        acc = 0.0
        for j in range(n):
            acc += rf_mat[o, k, U_, i, j] * ws[W_Z, j]
        ws[W_S, i] = g * acc  # u = P d
        dpd += ws[W_Z, i] * acc
    dpd *= g * g
    e_cv = yres - pred
    delta = lam + a * dpd
    step = a * e_cv * g / delta
    c = a / delta
    inv_lam = 1.0 / lam
    for i in range(n):
        ui = ws[W_S, i]
        rf_vec[o, k, BETA, i] += step * ui
        for j in range(n):
            # c (u_i u_j): P stays exactly symmetric
            rf_mat[o, k, U_, i, j] = (rf_mat[o, k, U_, i, j] - c * (ui * ws[W_S, j])) * inv_lam
    e = e_cv * lam / delta
    ws[W_ECV, 0] = e_cv
    rf_vec[o, k, SUMW, 0] = lam * rf_vec[o, k, SUMW, 0] + w
    rf_vec[o, k, NDATA, 0] = lam * rf_vec[o, k, NDATA, 0] + 1.0
    rf_vec[o, k, SECV2, 0] = lam * rf_vec[o, k, SECV2, 0] + w * e_cv * e_cv
    rf_sc[o, k, SUME2] = lam * rf_sc[o, k, SUME2] + w * e * e
    return w * dpd / (delta * g * g)


@_jit_inline
def _update_rf(o, k, xn, yn, w, q, dx, fprm, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int, ws):
    """Incorporate (xn, yn) with activation w into RF k of output o: one incremental PLS step
    (or one recursive least squares step, regression "rls"), the distance-metric step, the
    forgetting schedule and possibly a new projection (PLS only)."""
    n = xn.shape[0]
    nreg = rf_int[o, k, NREG]

    # 1. Weighted means with the forgetting factor of the first projection.
    w_old = rf_vec[o, k, LAM, 0] * rf_vec[o, k, SUMW, 0]
    inv_w_new = 1.0 / (w_old + w)
    for i in range(n):
        m_new = (w_old * rf_vec[o, k, MEANX, i] + w * xn[i]) * inv_w_new
        rf_vec[o, k, MEANX, i] = m_new
        d = xn[i] - m_new
        rf_vec[o, k, VARX, i] = (w_old * rf_vec[o, k, VARX, i] + w * d * d) * inv_w_new
        ws[W_Z, i] = d
    beta0 = (w_old * rf_sc[o, k, BETA0] + w * yn) * inv_w_new
    rf_sc[o, k, BETA0] = beta0
    yres = yn - beta0

    rls = fprm[F_REGRESSION] > 0.5
    h_rls = 0.0
    if rls:
        h_rls = _rls_step(o, k, w, w_old, yres, rf_mat, rf_vec, rf_sc, ws)
        sum_e2 = rf_sc[o, k, SUME2]
        last = 0
    else:
        # 2. Project with the model as it was: its prediction errors are leave-one-out residuals,
        #    and the residual after projection r-1 is the regression target of projection r.
        for i in range(n):
            ws[W_XRES, i] = ws[W_Z, i]
        acc = 0.0
        for r in range(nreg):
            sr = 0.0
            for i in range(n):
                sr += rf_mat[o, k, U_, r, i] * ws[W_XRES + r, i]
            ws[W_S, r] = sr
            if r + 1 < nreg:
                for i in range(n):
                    ws[W_XRES + r + 1, i] = ws[W_XRES + r, i] - sr * rf_mat[o, k, P_, r, i]
            ws[W_TGT, r] = yres - acc
            acc += rf_vec[o, k, BETA, r] * sr
            ws[W_ECV, r] = yres - acc

        # 3. One step of incremental weighted PLS, every statistic forgetting with its own lambda.
        full = int(fprm[F_DIST_GRAD]) == GRAD_FULL
        e = 0.0
        for r in range(nreg):
            lr = rf_vec[o, k, LAM, r]
            sr = ws[W_S, r]
            tr = ws[W_TGT, r]
            nrm = 0.0
            for i in range(n):
                v = lr * rf_mat[o, k, SXY, r, i] + w * tr * ws[W_XRES + r, i]
                rf_mat[o, k, SXY, r, i] = v
                nrm += v * v
            if nrm > 0.0:
                inv = 1.0 / math.sqrt(nrm)
                for i in range(n):
                    rf_mat[o, k, U_, r, i] = rf_mat[o, k, SXY, r, i] * inv
            ss = lr * rf_vec[o, k, SSS2, r] + w * sr * sr
            rf_vec[o, k, SSS2, r] = ss
            sy = lr * rf_vec[o, k, SSY, r] + w * sr * tr
            rf_vec[o, k, SSY, r] = sy
            inv_ss = 1.0 / ss
            for i in range(n):
                v = lr * rf_mat[o, k, SSX, r, i] + w * sr * ws[W_XRES + r, i]
                rf_mat[o, k, SSX, r, i] = v
                rf_mat[o, k, P_, r, i] = v * inv_ss
            b = sy * inv_ss
            rf_vec[o, k, BETA, r] = b
            e = tr - b * sr  # training residual after projection r, updated model
            rf_vec[o, k, SUMW, r] = lr * rf_vec[o, k, SUMW, r] + w
            rf_vec[o, k, NDATA, r] = lr * rf_vec[o, k, NDATA, r] + 1.0
            if not full:
                ecv = ws[W_ECV, r]
                rf_vec[o, k, SECV2, r] = lr * rf_vec[o, k, SECV2, r] + w * ecv * ecv
        last = nreg - 1
        if not full:
            sum_e2 = rf_vec[o, k, LAM, last] * rf_sc[o, k, SUME2] + w * e * e
            rf_sc[o, k, SUME2] = sum_e2
        else:
            # The reference library's error statistics: the residual under the updated model, and
            # both sums only once the RF has seen enough data (its first residuals are junk, and
            # counted from the start they held the step scale tm and E / W wrong for long).
            e = _residual_updated(o, k, yres, nreg, rf_mat, rf_vec, ws)
            if rf_vec[o, k, NDATA, 0] * (1.0 - rf_vec[o, k, LAM, 0]) > 0.1:
                for r in range(nreg):
                    ecv = ws[W_ECV, r]
                    v = rf_vec[o, k, LAM, r] * rf_vec[o, k, SECV2, r] + w * ecv * ecv
                    rf_vec[o, k, SECV2, r] = v
                rf_sc[o, k, SUME2] = rf_vec[o, k, LAM, last] * rf_sc[o, k, SUME2] + w * e * e
            sum_e2 = rf_sc[o, k, SUME2]
    if rf_vec[o, k, NDATA, 0] > 2.0 * n:
        rf_int[o, k, TRUST] = 1

    # 4. Distance metric: a stochastic gradient step on the leave-one-out cost J = E / W (plus the
    #    penalty), through this sample's activation. Leading term: dJ/dw = (e_cv^2 - E / W) / W,
    #    i.e. a sample predicted worse than the RF's average pulls the RF away from itself. The
    #    full form adds the change this weight causes in the other samples' leave-one-out
    #    residuals (traces H and R): see the "Distance metric" section of docs/lwpr.md.
    if fprm[F_UPDATE_D] > 0.5 and int(fprm[F_DIST_GRAD]) == GRAD_FULL:
        _metric_full(o, k, w, q, dx, e, sum_e2, fprm, rf_M, rf_md, rf_mat, rf_vec, rf_int, ws)
    elif fprm[F_UPDATE_D] > 0.5:
        if rls:
            h = h_rls
        else:
            h = 0.0  # leverage of this sample in the updated univariate regressions
            for r in range(nreg):
                sr = ws[W_S, r]
                h += sr * sr / rf_vec[o, k, SSS2, r]
            h *= w
        if h < 1.0:  # else the leave-one-out residual is undefined
            e_cv = ws[W_ECV, last]
            E = rf_vec[o, k, SECV2, last]
            W = rf_vec[o, k, SUMW, last]
            # Training error much below the cross-validation error (an RF that has seen little
            # data) scales the step down.
            ratio = sum_e2 / (E + 1e-10)
            tm = ratio * ratio * ratio * ratio
            if tm > 1.0:
                tm = 1.0
            dJ1dw = (e_cv * e_cv - E / W) / W
            # J1 as a function of w alone is (E0 + w a) / (W0 + w): its curvature is -2 dJ1dw / W.
            d2J1dw2 = -2.0 * dJ1dw / W
            if int(fprm[F_KERNEL]) == GAUSSIAN:
                dwdq = -0.5 * w
                ddwdqdq = 0.25 * w
            else:
                dwdq = -0.5 * (1.0 - 0.25 * q)
                ddwdqdq = 0.125
            _update_metric(
                o, k, dx, w, dwdq, ddwdqdq, dJ1dw, d2J1dw2, W, tm, fprm, rf_M, rf_md, rf_mat,
                rf_vec, ws,
            )  # fmt: skip

    # 5. Forgetting schedule: lambda moves from init_lambda towards final_lambda.
    tau = fprm[F_TAU_LAMBDA]
    lf = fprm[F_FINAL_LAMBDA] * (1.0 - tau)
    for r in range(nreg):
        rf_vec[o, k, LAM, r] = tau * rf_vec[o, k, LAM, r] + lf

    # 6. Another projection when the last one still cut the cross-validation error by more than
    #    add_threshold and has seen enough data. Its rows are still in their initial state.
    #    Enough data: 2n samples, or (add_rule "library", the reference library's test, which
    #    also adds 1e-10 to both errors) a forgetting-weighted count n (1 - lambda) > 0.5 and
    #    99 % of the first projection's count.
    if not rls and nreg < n:
        n_last = rf_vec[o, k, NDATA, last]
        if fprm[F_ADD_RULE] < 0.5:
            ready = n_last > 2.0 * n
            floor = 0.0
        else:
            settled = n_last * (1.0 - rf_vec[o, k, LAM, last]) > 0.5
            ready = settled and n_last > 0.99 * rf_vec[o, k, NDATA, 0]
            floor = 1e-10
        if ready:
            mse_last = rf_vec[o, k, SECV2, last] / rf_vec[o, k, SUMW, last] + floor
            mse_prev = rf_vec[o, k, SECV2, last - 1] / rf_vec[o, k, SUMW, last - 1] + floor
            if mse_last < fprm[F_ADD_THRESHOLD] * mse_prev:
                rf_int[o, k, NREG] = nreg + 1


@_jit
def _copy_rf(o, src, dst, rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int):
    """Copy RF src of output o over RF dst (element loops: slice assignment needs NRT)."""
    n = rf_c.shape[2]
    for i in range(n):
        rf_c[o, dst, i] = rf_c[o, src, i]
        rf_md[o, dst, i] = rf_md[o, src, i]
        for j in range(n):
            rf_M[o, dst, i, j] = rf_M[o, src, i, j]
        for slot in range(NVEC):
            rf_vec[o, dst, slot, i] = rf_vec[o, src, slot, i]
        for slot in range(NMAT):
            for j in range(n):
                rf_mat[o, dst, slot, i, j] = rf_mat[o, src, slot, i, j]
    for slot in range(NSC):
        rf_sc[o, dst, slot] = rf_sc[o, src, slot]
    for slot in range(NINT):
        rf_int[o, dst, slot] = rf_int[o, src, slot]


@_jit
def discount(factor, rls, n_rf, rf_mat, rf_vec, rf_sc):
    """Multiply every sum that forgetting decays by factor, in every RF of every output: what one
    forgetting step with lambda = factor does, without a new sample. Ratios of these sums (beta,
    P, U, means, variances) and the RFs' shapes are unchanged; an rls RF's covariance decays, so
    its inverse grows by 1 / factor."""
    n = rf_vec.shape[3]
    for o in range(n_rf.shape[0]):
        for k in range(n_rf[o]):
            for r in range(n):
                for slot in (SSS2, SSY, SUMW, SECV2, NDATA, HTR, RTR):
                    rf_vec[o, k, slot, r] *= factor
                for i in range(n):
                    rf_mat[o, k, SXY, r, i] *= factor
                    rf_mat[o, k, SSX, r, i] *= factor
                    if rls:
                        rf_mat[o, k, U_, r, i] /= factor
            rf_sc[o, k, SUME2] *= factor


@_jit
def prune_victim(o, k1, k2, rf_mat):
    """Of two overlapping RFs, the one to remove: the narrower one (larger trace of D), since the
    wider one already covers the region; on a tie the later one (larger index)."""
    n = rf_mat.shape[3]
    t1 = 0.0
    t2 = 0.0
    for i in range(n):
        t1 += rf_mat[o, k1, D_, i, i]
        t2 += rf_mat[o, k2, D_, i, i]
    if t1 > t2:
        return k1
    if t2 > t1:
        return k2
    return max(k1, k2)


@_jit_inline
def _update_output(
    o,
    xn,
    yn,
    fprm,
    init_M,
    init_D,
    init_alpha,
    n_rf,
    n_pruned,
    rf_c,
    rf_M,
    rf_md,
    rf_mat,
    rf_vec,
    rf_sc,
    rf_int,
    ws,
    dx,
    cached,
    cidx,
    cint,
    act,
):
    """Update every active RF of output o with (xn, yn), then create or prune one RF; with
    `cached`, only the RFs the candidate cache lists are visited (the same ones that matter).

    Two passes: the scan lists the active RFs in act (rows: index, q, w), then they are updated
    in the same order (an update changes only its own RF, so this is the interleaved order's
    result). The scan stays a tight loop and the update is inlined: a call per RF, passing the
    state arrays, cost more than a small RF's update."""
    diag_only = fprm[F_DIAG_ONLY] > 0.5
    kernel = int(fprm[F_KERNEL])
    w_gen = fprm[F_W_GEN]
    w_prune = fprm[F_W_PRUNE]
    q_stop = _q_stop_update(fprm)
    w_max = 0.0
    k_max = -1
    w_sec = 0.0
    k_sec = -1
    n_act = 0
    n_c, tail, n_visit = _scan_count(o, cached, n_rf, cint)
    if diag_only:
        _diag_distances(xn, o, n_visit, n_c, tail, cidx, rf_c, rf_md, act)
    for j in range(n_visit):
        k = _scan_rf(j, o, n_c, tail, cidx)
        if diag_only:
            q = act[j, 1]
        else:
            q = _distance(xn, o, k, rf_c, rf_M, rf_md, diag_only, q_stop, dx)
        if q > q_stop:
            continue
        w = _kernel_w(q, kernel)
        if w > w_max:
            w_sec = w_max
            k_sec = k_max
            w_max = w
            k_max = k
        elif w > w_sec:
            w_sec = w
            k_sec = k
        if w > W_ACTIVE:
            act[n_act, 0] = k
            act[n_act, 1] = q
            act[n_act, 2] = w
            n_act += 1
    for a in range(n_act):
        k = int(act[a, 0])
        for i in range(xn.shape[0]):  # dx as the scan computed it (complete, since q <= q_stop)
            dx[i] = xn[i] - rf_c[o, k, i]
        _update_rf(
            o, k, xn, yn, act[a, 2], act[a, 1], dx, fprm, rf_M, rf_md, rf_mat, rf_vec, rf_sc,
            rf_int, ws,
        )  # fmt: skip

    if w_max <= w_gen:
        k = n_rf[o]
        if k_max >= 0 and w_max > 0.1 * w_gen and rf_int[o, k_max, TRUST] == 1:
            # Inherit the shape and learning rates of the closest trustworthy neighbour.
            _init_rf(
                o,
                k,
                xn,
                yn,
                rf_M[o, k_max],
                rf_mat[o, k_max, D_],
                rf_mat[o, k_max, ALPHA],
                fprm,
                rf_c,
                rf_M,
                rf_md,
                rf_mat,
                rf_vec,
                rf_sc,
                rf_int,
            )
        else:
            _init_rf(
                o,
                k,
                xn,
                yn,
                init_M,
                init_D,
                init_alpha,
                fprm,
                rf_c,
                rf_M,
                rf_md,
                rf_mat,
                rf_vec,
                rf_sc,
                rf_int,
            )
        n_rf[o] = k + 1
    elif k_sec >= 0 and w_sec > w_prune:
        victim = prune_victim(o, k_max, k_sec, rf_mat)
        last = n_rf[o] - 1
        if victim != last:
            _copy_rf(o, last, victim, rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int)
        n_rf[o] = last
        n_pruned[o] += 1
        cint[0] = 0  # RF slots moved: the cache's lists are stale


@_jit
def partial_fit_batch(
    X,
    Y,
    start,
    cached,
    fprm,
    norm_in,
    norm_out,
    init_M,
    init_D,
    init_alpha,
    gstat,
    n_rf,
    n_pruned,
    rf_c,
    rf_M,
    rf_md,
    rf_mat,
    rf_vec,
    rf_sc,
    rf_int,
    ws,
    cidx,
    cint,
    cfl,
    act,
):
    """Sequential updates with samples X[start:], Y[start:]; returns the index of the first sample
    not processed: len(X), or earlier when some output has no free RF slot left (the caller grows
    the arrays and calls again); BAD_X / BAD_Y (and no change) if X / Y has a non-finite value.
    gstat = [n_data, mean_x (n), var_x (n)] of the raw inputs. `cached`: scan through the
    candidate cache (cidx, cint, cfl; for samples that follow each other closely, as in the
    online loop); otherwise every RF is scanned and the cache is cleared."""
    N, n = X.shape
    n_out = Y.shape[1]
    cap = rf_c.shape[1]
    # Reject non-finite data before touching the model, so a bad batch leaves it unchanged.
    for i in range(start, N):
        for j in range(n):
            if not math.isfinite(X[i, j]):
                return BAD_X
        for o in range(n_out):
            if not math.isfinite(Y[i, o]):
                return BAD_Y
    if not cached:
        cint[0] = 0
    dx = ws[W_DX]
    xn = ws[W_XN]
    for i in range(start, N):
        for o in range(n_out):
            if n_rf[o] >= cap:
                return i
        # Statistics of the raw inputs (informational): running mean and population variance.
        gstat[0] += 1.0
        cnt = gstat[0]
        for j in range(n):
            xj = X[i, j]
            m_old = gstat[1 + j]
            m_new = m_old + (xj - m_old) / cnt
            gstat[1 + j] = m_new
            gstat[1 + n + j] += ((xj - m_old) * (xj - m_new) - gstat[1 + n + j]) / cnt
            xn[j] = xj / norm_in[j]
        if cached:
            _cache_prepare(xn, fprm, n_rf, rf_c, rf_M, rf_md, rf_mat, cidx, cint, cfl, dx)
        for o in range(n_out):
            _update_output(
                o,
                xn,
                Y[i, o] / norm_out[o],
                fprm,
                init_M,
                init_D,
                init_alpha,
                n_rf,
                n_pruned,
                rf_c,
                rf_M,
                rf_md,
                rf_mat,
                rf_vec,
                rf_sc,
                rf_int,
                ws,
                dx,
                cached,
                cidx,
                cint,
                act,
            )
    return N


@_jit_inline
def _local_prediction(o, k, xn, w, rls, want_var, rf_mat, rf_vec, rf_sc, rf_int, ws):
    """RF k's linear prediction at xn and its predictive variance there (a separate, not inlined
    function: inlined, it slowed the scan over far RFs in the caller's loop). An rls RF's
    variance, O(n²), is only computed ``want_var`` (else 0)."""
    n = xn.shape[0]
    nreg = rf_int[o, k, NREG]
    for j in range(n):
        ws[W_Z, j] = xn[j] - rf_vec[o, k, MEANX, j]
    if rls:
        yk = rf_sc[o, k, BETA0]
        lev = 0.0
        for i in range(n):
            zi = ws[W_Z, i]
            yk += rf_vec[o, k, BETA, i] * zi
            if want_var:
                acc = 0.0
                for j in range(n):
                    acc += rf_mat[o, k, U_, i, j] * ws[W_Z, j]
                lev += zi * acc
        if not want_var:
            return yk, 0.0
        mse = rf_vec[o, k, SECV2, 0] / rf_vec[o, k, SUMW, 0]
        return yk, mse * (1.0 + w * lev)
    _project(rf_mat, o, k, ws[W_Z], nreg, ws[W_XRES : W_XRES + n], ws[W_S])
    yk = rf_sc[o, k, BETA0]
    lev = 0.0
    for r in range(nreg):
        sr = ws[W_S, r]
        yk += rf_vec[o, k, BETA, r] * sr
        lev += sr * sr / rf_vec[o, k, SSS2, r]
    mse = rf_vec[o, k, SECV2, nreg - 1] / rf_vec[o, k, SUMW, nreg - 1]
    return yk, mse * (1.0 + w * lev)


@_jit
def predict_batch(
    X,
    cutoff,
    want_conf,
    Yp,
    Conf,
    cached,
    fprm,
    norm_in,
    norm_out,
    n_rf,
    rf_c,
    rf_M,
    rf_md,
    rf_mat,
    rf_vec,
    rf_sc,
    rf_int,
    ws,
    cidx,
    cint,
    cfl,
    act,
):
    """Yp[i, o] = sum_k w_k yhat_k / sum_k w_k over trustworthy RFs with w_k > cutoff, in the units
    of y; Conf[i, o] (if want_conf) the predictive standard deviation: the spread of the mixture
    of the local predictions with local variances mse_cv_k * (1 + w_k * sum_r s_r^2 / SS_r) (rls:
    1 + w_k zᵀPz). Where no such RF is active, Yp is 0, or (fallback "nearest") the nearest
    trustworthy RF's local prediction, and Conf 1e20.
    Returns 0, or BAD_X (and writes nothing) if X has a non-finite value. `cached`: scan through
    the candidate cache where the cutoff allows (not below the update's activation floor)."""
    N, n = X.shape
    n_out = n_rf.shape[0]
    diag_only = fprm[F_DIAG_ONLY] > 0.5
    kernel = int(fprm[F_KERNEL])
    rls = fprm[F_REGRESSION] > 0.5
    nearest = fprm[F_FALLBACK] > 0.5
    q_stop = _q_limit(cutoff, kernel) if cutoff > 0.0 else np.inf
    dx = ws[W_DX]
    xn = ws[W_XN]
    for i in range(N):
        for j in range(n):
            if not math.isfinite(X[i, j]):
                return BAD_X
    # The cache lists the RFs that can exceed the update's floor min(W_ACTIVE, 0.1 w_gen).
    cached = cached and cutoff >= min(W_ACTIVE, 0.1 * fprm[F_W_GEN])
    for i in range(N):
        for j in range(n):
            xn[j] = X[i, j] / norm_in[j]
        if cached:
            _cache_prepare(xn, fprm, n_rf, rf_c, rf_M, rf_md, rf_mat, cidx, cint, cfl, dx)
        for o in range(n_out):
            sw = 0.0
            sy = 0.0
            sv = 0.0
            # Second moments about the first local prediction (shift), not about 0: where the
            # local predictions agree and their variances are ~0 (young RFs), sv / sw - yp^2
            # about 0 would be pure cancellation, and its square root 1e-9 of noise.
            shift = 0.0
            # Two passes, as in _update_output: list the contributing RFs, then predict with them.
            n_act = 0
            n_c, tail, n_visit = _scan_count(o, cached, n_rf, cint)
            if diag_only:
                _diag_distances(xn, o, n_visit, n_c, tail, cidx, rf_c, rf_md, act)
            for j in range(n_visit):
                k = _scan_rf(j, o, n_c, tail, cidx)
                if diag_only:
                    q = act[j, 1]
                else:
                    q = _distance(xn, o, k, rf_c, rf_M, rf_md, diag_only, q_stop, dx)
                if q > q_stop or rf_int[o, k, TRUST] == 0:
                    continue
                w = _kernel_w(q, kernel)
                if w > cutoff:
                    act[n_act, 0] = k
                    act[n_act, 2] = w
                    n_act += 1
            for a in range(n_act):
                k = int(act[a, 0])
                w = act[a, 2]
                yk, var_k = _local_prediction(
                    o, k, xn, w, rls, want_conf, rf_mat, rf_vec, rf_sc, rf_int, ws
                )
                if sw == 0.0:
                    shift = yk
                sw += w
                sy += w * yk
                sv += w * (var_k + (yk - shift) * (yk - shift))
            if sw > 0.0:
                yp = sy / sw
                Yp[i, o] = yp * norm_out[o]
                if want_conf:
                    var = sv / sw - (yp - shift) * (yp - shift)
                    Conf[i, o] = math.sqrt(var if var > 0.0 else 0.0) * norm_out[o]
            else:
                k = _nearest_trusted(xn, o, nearest, diag_only, n_rf, rf_c, rf_M, rf_md, rf_int, dx)
                if k >= 0:
                    yk = _local_prediction(
                        o, k, xn, 0.0, rls, False, rf_mat, rf_vec, rf_sc, rf_int, ws
                    )[0]
                    Yp[i, o] = yk * norm_out[o]
                else:
                    Yp[i, o] = 0.0
                if want_conf:
                    Conf[i, o] = 1e20
    return 0


@_jit_inline
def _nearest_trusted(xn, o, nearest, diag_only, n_rf, rf_c, rf_M, rf_md, rf_int, dx):
    """With fallback "nearest" (``nearest``), the trustworthy RF of output o of least q =
    (x − c)ᵀD(x − c), the first of equals; -1 if there is none, or with fallback "zero"."""
    best = -1
    if not nearest:
        return best
    q_best = np.inf
    for k in range(n_rf[o]):
        if rf_int[o, k, TRUST] == 0:
            continue
        q = _distance(xn, o, k, rf_c, rf_M, rf_md, diag_only, q_best, dx)
        if q < q_best:
            q_best = q
            best = k
    return best


BAD_XP = -3  # update_predict: the prediction point is not finite


@_jit
def update_predict(
    X,
    Y,
    Xp,
    Yp,
    fprm,
    norm_in,
    norm_out,
    init_M,
    init_D,
    init_alpha,
    gstat,
    n_rf,
    n_pruned,
    rf_c,
    rf_M,
    rf_md,
    rf_mat,
    rf_vec,
    rf_sc,
    rf_int,
    ws,
    cidx,
    cint,
    cfl,
    act,
):
    """One control period of the online loop in one call: the update with the measured sample
    (X, Y: one row each), then the prediction at the next desired input Xp into Yp, both through
    the candidate cache. Returns partial_fit_batch's status; the prediction is made only if it is
    1 (else the caller finishes the update and predicts), and BAD_XP if Xp is not finite."""
    done = partial_fit_batch(
        X, Y, 0, True, fprm, norm_in, norm_out, init_M, init_D, init_alpha, gstat, n_rf,
        n_pruned, rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int, ws, cidx, cint, cfl, act,
    )  # fmt: skip
    if done != 1:
        return done
    if predict_batch(
        Xp, W_ACTIVE, False, Yp, Yp, True, fprm, norm_in, norm_out, n_rf, rf_c, rf_M, rf_md,
        rf_mat, rf_vec, rf_sc, rf_int, ws, cidx, cint, cfl, act,
    ):  # fmt: skip
        return BAD_XP
    return done


@_jit_inline
def _row_sq(A):
    """Squared norm of the one row of A (NaN if it has one)."""
    s = 0.0
    for j in range(A.shape[1]):
        s += A[0, j] * A[0, j]
    return s


XP_FAR = -4  # update_predict_checked: x_next is not certainly in range (nothing done)
CHECK_SCALE = -5  # update_predict_checked: x or y is not certainly in range (nothing done)


@_jit
def update_predict_checked(
    X, Y, Xp, Yp, lim2_x, lim2_y, fprm, norm_in, norm_out, init_M, init_D, init_alpha, gstat,
    n_rf, n_pruned, rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int, ws, cidx, cint, cfl, act,
):  # fmt: skip  # pragma: no cover - compiled
    """update_predict after the range checks LWPR.update_predict_one needs, made here rather than
    in NumPy (three calls' overhead per control period): XP_FAR if |x_next|^2 is not <= lim2_x
    (NaN included), CHECK_SCALE if |x|^2 or |y|^2 is not within its limit; in both cases nothing
    has been done and the caller takes the general path."""
    if not _row_sq(Xp) <= lim2_x:
        return XP_FAR
    if not (_row_sq(X) <= lim2_x and _row_sq(Y) <= lim2_y):
        return CHECK_SCALE
    return update_predict(
        X, Y, Xp, Yp, fprm, norm_in, norm_out, init_M, init_D, init_alpha, gstat, n_rf, n_pruned,
        rf_c, rf_M, rf_md, rf_mat, rf_vec, rf_sc, rf_int, ws, cidx, cint, cfl, act,
    )  # fmt: skip
