"""LWPR: the numba version against the plain reference, the estimator contract, I/O, bad input."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners import _lwpr_kernels as K
from interrobot.learners.lwpr import LWPR, load

from .lwpr_reference import RefLWPR, dJ1_dw_full, dq_dM


def _stream(n_in: int, n_out: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n, n_in))
    Y = np.stack([np.sin(3 * X[:, 0] + o) * np.cos(2 * X[:, -1]) for o in range(n_out)], axis=1)
    return X, Y + 0.05 * rng.normal(size=Y.shape)


def cross2d(X: np.ndarray) -> np.ndarray:
    """The "cross 2D" test function of the LWPR documentation."""
    return np.maximum.reduce(
        [
            np.exp(-10 * X[:, 0] ** 2),
            np.exp(-50 * X[:, 1] ** 2),
            1.25 * np.exp(-5 * (X[:, 0] ** 2 + X[:, 1] ** 2)),
        ]
    )


# ------------------------------------------------------------------ reference agreement

REF_CASES = [
    dict(n_in=2, n_out=1),
    dict(n_in=2, n_out=1, diag_only=False),
    dict(n_in=2, n_out=1, meta=True),
    dict(n_in=3, n_out=1, diag_only=False, meta=True),
    dict(n_in=2, n_out=1, kernel="bisquare"),
    dict(n_in=3, n_out=3),
    dict(n_in=2, n_out=1, update_D=False),
    dict(n_in=3, n_out=2, diag_only=False, meta=True, w_gen=0.2, w_prune=0.4),
    dict(n_in=3, n_out=2, w_gen=0.3, w_prune=0.5, kernel="bisquare"),
    dict(n_in=1, n_out=1, norm_in=0.5, norm_out=2.0),
]
# Every configuration again with the leading-term metric gradient (the package default).
REF_CASES += [dict(c, dist_gradient="leading") for c in REF_CASES if c.get("update_D", True)]
# The recursive least squares local models (with the leading gradient, which they need), each
# checked against the batch weighted ridge regression on the samples an RF has seen.
RLS = dict(regression="rls", dist_gradient="leading")
# The reference library's add rule, with settings that add projections (regularised ones at a
# low bar, and a fast forgetting schedule so that the counts settle within the stream).
LIBRARY = dict(add_rule="library", init_S2=0.1, add_threshold=0.99, init_lambda=0.95,
               tau_lambda=0.9, final_lambda=0.98)  # fmt: skip
REF_CASES += [
    dict(n_in=3, n_out=2, **LIBRARY),
    dict(n_in=3, n_out=1, diag_only=False, meta=True, dist_gradient="leading", **LIBRARY),
]
REF_CASES += [
    dict(n_in=2, n_out=1, init_S2=0.01, **RLS),
    dict(n_in=3, n_out=2, init_S2=0.1, diag_only=False, meta=True, w_gen=0.2, w_prune=0.4, **RLS),
    dict(n_in=3, n_out=2, init_S2=1.0, w_gen=0.3, w_prune=0.5, kernel="bisquare", **RLS),
    dict(n_in=2, n_out=1, init_S2=0.01, update_D=False, **RLS),
    dict(n_in=1, n_out=1, init_S2=0.01, norm_in=0.5, norm_out=2.0, **RLS),
]
# Predictions where no trustworthy RF is active: the nearest one's (the query points include
# points beyond every RF).
REF_CASES += [
    dict(n_in=3, n_out=2, diag_only=False, fallback="nearest"),
    dict(n_in=2, n_out=2, init_S2=0.01, norm_in=0.5, norm_out=2.0, fallback="nearest", **RLS),
    dict(n_in=3, n_out=1, init_S2=0.1, kernel="bisquare", fallback="nearest", **RLS),
]


@pytest.mark.parametrize(
    "case", REF_CASES, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items())
)
def test_matches_reference(case):
    case = dict(case)
    case.setdefault("dist_gradient", "full")  # the base cases are the paper's full gradient
    n_in, n_out = case.pop("n_in"), case.pop("n_out")
    norm_in, norm_out = case.pop("norm_in", 1.0), case.pop("norm_out", 1.0)
    X, Y = _stream(n_in, n_out, 400, seed=n_in + 10 * n_out)
    model = LWPR(init_D=20.0, init_alpha=100.0, norm_in=norm_in, norm_out=norm_out, **case)
    model.fit(X, Y)
    ref = RefLWPR(
        n_in,
        n_out,
        20.0 * np.eye(n_in),
        np.full((n_in, n_in), 100.0),
        norm_in=np.full(n_in, norm_in),
        norm_out=np.full(n_out, norm_out),
        **case,
    )
    for x, y in zip(X, Y, strict=True):
        ref.update(x, y)

    rng = np.random.default_rng(5)
    Q = np.vstack([rng.uniform(-1.0, 1.0, size=(60, n_in)), rng.uniform(-4.0, 4.0, (20, n_in))])
    expected = [ref.predict(q) for q in Q]
    y, conf = model.predict(Q, return_conf=True)
    assert (conf == 1e20).any() and (conf < 1e20).any()  # points outside every RF, and inside
    np.testing.assert_allclose(y, np.array([e[0] for e in expected]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(conf, np.array([e[1] for e in expected]), rtol=1e-9, atol=1e-9)
    for o in range(n_out):
        fast = model.receptive_fields(o)
        slow = ref.rfs[o]
        assert len(fast) == len(slow)
        assert model.n_pruned_[o] == ref.n_pruned[o]
        for a, b in zip(fast, slow, strict=True):
            R = b.nreg
            assert a["nreg"] == R and a["trustworthy"] == b.trust
            if b.rls:
                pairs = [("beta", b.beta), ("inv_cov", b.inv_cov), ("sum_e2", b.sum_e2)]
            else:
                pairs = [("beta", b.beta[:R]), ("U", b.U[:R]), ("P", b.P[:R]), ("SS", b.SS[:R]),
                         ("H", b.H[:R]), ("R", b.Rt[:R])]  # fmt: skip
            for key, value in pairs + [
                ("c", b.c),
                ("M", b.M),
                ("D", b.D),
                ("alpha", b.alpha),
                ("beta0", b.beta0),
                ("mean_x", b.mean_x),
                ("var_x", b.var_x),
                ("sum_w", b.sum_w[:R]),
                ("sum_e_cv2", b.sum_e_cv2[:R]),
                ("lam", b.lam[:R]),
            ]:
                np.testing.assert_allclose(a[key], value, rtol=1e-9, atol=1e-9, err_msg=key)


def test_reference_case_exercises_the_features():
    """The reference cases must really meet metric updates, new projections and pruning."""
    X, Y = _stream(3, 2, 400, seed=23)
    full = dict(dist_gradient="full")  # as the base reference cases
    m = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, meta=True, w_gen=0.2, w_prune=0.4,
             **full)  # fmt: skip
    m.fit(X, Y)
    assert m.n_pruned_.sum() > 0
    b = LWPR(init_D=20.0, init_alpha=100.0, w_gen=0.3, w_prune=0.5, kernel="bisquare", **full)
    b.fit(X, Y)
    assert b.n_pruned_.sum() > 0
    rfs = m.receptive_fields(0)
    assert any(rf["nreg"] > 2 for rf in rfs)
    assert any(not np.allclose(rf["D"], 20.0 * np.eye(3)) for rf in rfs)
    assert any(abs(rf["D"][0, 1]) > 1e-6 for rf in rfs)  # full metric really off-diagonal
    # The full gradient's traces are really in use, and the two forms really differ.
    f = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, **full).fit(X, Y)
    frfs = f.receptive_fields(0)
    assert sum(np.any(rf["H"] != 0) and np.any(rf["R"] != 0) for rf in frfs) >= 2
    lead = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, dist_gradient="leading")
    lead.fit(X, Y)
    assert not np.allclose(f.predict(X[:50]), lead.predict(X[:50]), atol=1e-6)
    # The rls cases really prune, adapt the metric (full, off-diagonal) and trust their RFs.
    r = LWPR(init_D=20.0, init_alpha=100.0, diag_only=False, meta=True, w_gen=0.2, w_prune=0.4,
             init_S2=0.1, **RLS).fit(X, Y)  # fmt: skip
    rrfs = r.receptive_fields(0)
    assert r.n_pruned_.sum() > 0 and all(rf["nreg"] == 1 for rf in rrfs)
    assert any(abs(rf["D"][0, 1]) > 1e-6 for rf in rrfs) and any(rf["trustworthy"] for rf in rrfs)
    assert any(np.abs(rf["beta"]).min() > 1e-3 for rf in rrfs)  # every input's coefficient


def test_library_add_rule_adds_later_and_fewer_projections():
    """The reference library's add test waits for settled counts; the default adds at 2n. (The
    same stream and settings as the (3 inputs, 2 outputs) reference case: it adds there.)"""
    X, Y = _stream(3, 2, 400, seed=23)
    kw = {k: v for k, v in LIBRARY.items() if k != "add_rule"}
    kw.update(init_D=20.0, init_alpha=100.0)
    counts = {}
    for rule in ("count", "library"):
        m = LWPR(add_rule=rule, **kw).fit(X, Y)
        counts[rule] = sum(rf["nreg"] > 2 for o in range(2) for rf in m.receptive_fields(o))
    assert 0 < counts["library"] < counts["count"]


def test_rls_fits_a_local_plane_exactly_where_pls_has_not_converged():
    """One wide RF on a noise-free plane in 5 inputs: after one pass rls has its coefficients to
    round-off (a ridge that has decayed), PLS's two projections are still far off."""
    rng = np.random.default_rng(4)
    X = rng.uniform(-0.3, 0.3, size=(300, 5))
    a = np.array([1.0, -2.0, 0.5, 3.0, -1.0])
    y = X @ a + 0.7
    kw = dict(init_D=0.01, update_D=False, init_S2=1e-8)
    rls = LWPR(regression="rls", **kw).fit(X, y)
    pls = LWPR(**kw).fit(X, y)
    assert rls.n_receptive_fields_[0] == pls.n_receptive_fields_[0] == 1
    Q = rng.uniform(-0.3, 0.3, size=(50, 5))
    np.testing.assert_allclose(rls.receptive_fields(0)[0]["beta"], a, rtol=1e-6)
    np.testing.assert_allclose(rls.predict(Q), Q @ a + 0.7, atol=1e-6)
    assert np.abs(pls.predict(Q) - (Q @ a + 0.7)).max() > 1e-2


def test_rls_refuses_the_full_gradient():
    with pytest.raises(InvalidParameterError, match="regression='rls' needs dist_gradient"):
        LWPR(regression="rls", dist_gradient="full").fit(np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(InvalidParameterError, match="regression"):
        LWPR(regression="ols").fit(np.zeros((3, 2)), np.zeros(3))
    # An absurd ridge would overflow the inverse covariance (NaN predictions): refused in one line.
    with pytest.raises(InvalidParameterError, match=r"init_S2 >= 1e-12 .* got init_S2=1e-300"):
        LWPR(regression="rls", init_S2=1e-300).fit(np.zeros((3, 2)), np.zeros(3))
    LWPR(init_S2=1e-300).fit(np.zeros((3, 2)), np.zeros(3))  # PLS's sums take it


def _loo_cost(w, s, y):
    """Leave-one-out cost J1 = Σ w e_cv² / Σ w of a weighted regression y ≈ β s through 0."""
    SS = np.sum(w * s * s)
    beta = np.sum(w * s * y) / SS
    e_cv = (y - beta * s) / (1.0 - w * s * s / SS)
    return np.sum(w * e_cv**2) / np.sum(w)


def _loo_dJ_dw(w, s, y, i):
    """∂J1/∂w_i by the full formula, with H and R summed exactly over the other samples."""
    SS = np.sum(w * s * s)
    beta = np.sum(w * s * y) / SS
    h = w * s * s / SS
    e = y - beta * s
    e_cv = e / (1.0 - h)
    others = np.arange(w.size) != i
    H = np.sum((w * s * e_cv / (1.0 - h))[others])
    R = np.sum((w**2 * s**2 * e_cv**2 / (1.0 - h))[others])
    E, W = np.sum(w * e_cv**2), np.sum(w)
    ok = np.ones(1, dtype=bool)
    return dJ1_dw_full(e_cv[i], e[i], s[i : i + 1], np.array([SS]), [H], [R], E, W, ok)


def test_full_metric_gradient_matches_finite_differences():
    """On a small RF (2 inputs, full M, one projection along a fixed direction) the full
    gradient Σ_i ∂J1/∂w_i ∂w_i/∂M equals the finite-difference gradient of the leave-one-out
    cost J1(M); the leading term alone does not."""
    rng = np.random.default_rng(4)
    N = 12
    X = rng.uniform(-0.5, 0.5, size=(N, 2))
    s = X @ np.array([0.8, 0.6])
    y = 1.5 * s + 0.3 * np.sin(7 * X[:, 0]) + 0.05 * rng.normal(size=N)
    M = np.array([[2.0, 0.4], [0.0, 1.5]])

    def weights(M):
        return np.exp(-0.5 * np.sum((X @ M.T) ** 2, axis=1))

    w = weights(M)
    # ∂J1/∂w_i against central differences in w_i.
    for i in range(N):
        dw = np.zeros(N)
        dw[i] = 1e-6
        fd = (_loo_cost(w + dw, s, y) - _loo_cost(w - dw, s, y)) / 2e-6
        np.testing.assert_allclose(_loo_dJ_dw(w, s, y, i), fd, rtol=1e-6, atol=1e-9)
    # The chain rule through the Gaussian activation, over the free (upper) elements of M.
    grad = sum(_loo_dJ_dw(w, s, y, i) * (-0.5 * w[i]) * dq_dM(M, X[i]) for i in range(N))
    SS = np.sum(w * s * s)
    e_cv = (y - np.sum(w * s * y) / SS * s) / (1.0 - w * s * s / SS)
    E, W = np.sum(w * e_cv**2), np.sum(w)
    lead = sum((e_cv[i] ** 2 - E / W) / W * (-0.5 * w[i]) * dq_dM(M, X[i]) for i in range(N))
    for a, m in [(0, 0), (0, 1), (1, 1)]:
        dM = np.zeros((2, 2))
        dM[a, m] = 1e-6
        fd = (_loo_cost(weights(M + dM), s, y) - _loo_cost(weights(M - dM), s, y)) / 2e-6
        np.testing.assert_allclose(grad[a, m], fd, rtol=1e-6, atol=1e-9)
        assert abs(lead[a, m] - fd) > 1e-3 * abs(fd)


@pytest.mark.parametrize(
    "grad,regression", [("full", "pls"), ("leading", "pls"), ("leading", "rls")]
)
def test_discount_matches_reference_and_scales_the_forgetting_sums(grad, regression):
    X, Y = _stream(2, 2, 400, seed=8)
    kw = dict(dist_gradient=grad, diag_only=False, regression=regression, init_S2=0.01)
    model = LWPR(init_D=20.0, init_alpha=100.0, **kw).fit(X[:300], Y[:300])
    ref = RefLWPR(2, 2, 20.0 * np.eye(2), np.full((2, 2), 100.0), **kw)
    for x, y in zip(X[:300], Y[:300], strict=True):
        ref.update(x, y)
    before = [model.receptive_fields(o) for o in range(2)]
    Q = X[300:360]
    y0 = model.predict(Q)
    assert model.discount(0.25) is model
    np.testing.assert_array_equal(model.predict(Q), y0)  # predictions unchanged
    scaled = ("SS", "SY", "sum_w", "n_data", "sum_e_cv2", "sum_e2", "H", "R")
    for o in range(2):
        for a, b in zip(model.receptive_fields(o), before[o], strict=True):
            for key, value in b.items():
                expected = 0.25 * value if key in scaled else value
                expected = value / 0.25 if key == "inv_cov" else expected  # rls: C decays
                np.testing.assert_array_equal(a[key], expected, err_msg=key)
    # The next sample's weighted mean: old data weigh 0.25 of λ₀Σw against the new sample.
    rf = model.receptive_fields(0)[0]
    x_new = rf["c"] + 0.01
    w = np.exp(-0.5 * (x_new - rf["c"]) @ rf["D"] @ (x_new - rf["c"]))
    w_old = rf["lam"][0] * rf["sum_w"][0]
    model.partial_fit(x_new, np.zeros(2))
    np.testing.assert_allclose(
        model.receptive_fields(0)[0]["mean_x"], (w_old * rf["mean_x"] + w * x_new) / (w_old + w)
    )
    # Against the reference, after the discount and 100 more samples.
    ref.discount(0.25)
    ref.update(x_new, np.zeros(2))
    model.partial_fit(X[300:], Y[300:])
    for x, y in zip(X[300:], Y[300:], strict=True):
        ref.update(x, y)
    np.testing.assert_allclose(model.predict(Q), [ref.predict(q)[0] for q in Q], atol=1e-9)
    for o in range(2):
        for a, b in zip(model.receptive_fields(o), ref.rfs[o], strict=True):
            np.testing.assert_allclose(a["M"], b.M, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(a["sum_w"], b.sum_w[: b.nreg], rtol=1e-9, atol=1e-9)
    for bad in (0.0, 1.5, float("nan"), "x"):
        with pytest.raises(InvalidParameterError, match="factor must be"):
            model.discount(bad)


def _finite_differences(model, x, h):
    """Central differences of model.predict at x, (n_outputs, n)."""
    cols = []
    for j in range(len(x)):
        dx = np.zeros(len(x))
        dx[j] = h
        cols.append((model.predict(x + dx) - model.predict(x - dx)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("kernel,regression", [("gaussian", "pls"), ("bisquare", "pls"),
                                               ("gaussian", "rls")])  # fmt: skip
def test_jacobian_matches_finite_differences(kernel, regression):
    X, Y = _stream(3, 2, 600, seed=12)
    m = LWPR(init_D=10.0, init_alpha=50.0, norm_in=[1.0, 2.0, 0.5], norm_out=[1.0, 3.0])
    m.set_params(kernel=kernel, diag_only=False, regression=regression, init_S2=0.01).fit(X, Y)
    assert (m.receptive_fields(0)[0]["nreg"] >= 2 or regression == "rls")
    assert m.n_receptive_fields_.min() > 5
    rng = np.random.default_rng(3)
    for x in rng.uniform(-0.8, 0.8, size=(10, 3)):
        J = m.jacobian(x)
        assert J.shape == (2, 3) and np.abs(J).max() > 0.1
        np.testing.assert_allclose(J, _finite_differences(m, x, 1e-6), rtol=1e-5, atol=1e-6)
    far = np.full(3, 50.0)
    np.testing.assert_array_equal(m.jacobian(far), np.zeros((2, 3)))
    with pytest.raises(InvalidInputError):
        m.jacobian(X[:2])


@pytest.mark.parametrize("regression", ["pls", "rls"])
def test_nearest_fallback_predicts_with_the_nearest_trustworthy_field(regression, tmp_path):
    """Beyond every RF, fallback "nearest" predicts with a local linear model (its values are
    checked against the plain reference in test_matches_reference) whose slope the jacobian is;
    inside, it changes nothing; "zero" predicts 0 there."""
    X, Y = _stream(3, 2, 600, seed=12)
    kw = dict(init_D=10.0, init_alpha=50.0, norm_in=[1.0, 2.0, 0.5], norm_out=[1.0, 3.0],
              diag_only=False, regression=regression, init_S2=0.01)  # fmt: skip
    zero = LWPR(**kw).fit(X, Y)
    near = LWPR(fallback="nearest", **kw).fit(X, Y)
    inside = np.random.default_rng(3).uniform(-0.8, 0.8, size=(30, 3))
    np.testing.assert_array_equal(near.predict(inside), zero.predict(inside))
    for far in (np.full(3, 50.0), np.array([-40.0, 3.0, 9.0])):
        y0, c0 = zero.predict(far, return_conf=True)
        y, c = near.predict(far, return_conf=True)
        assert np.all(y0 == 0.0) and np.all(c0 == 1e20) and np.all(c == 1e20)
        assert np.abs(y).min() > 1e-3
        J = near.jacobian(far)
        np.testing.assert_allclose(J, _finite_differences(near, far, 1e-4), rtol=1e-6, atol=1e-8)
        assert np.abs(J).max() > 0.1
        np.testing.assert_array_equal(zero.jacobian(far), np.zeros((2, 3)))
    # The fused update-predict path predicts as predict_one, also beyond every RF.
    a, b = LWPR(fallback="nearest", **kw).fit(X, Y), LWPR(fallback="nearest", **kw).fit(X, Y)
    b.update_one(X[0], Y[0])
    np.testing.assert_array_equal(a.update_predict_one(X[0], Y[0], far), b.predict_one(far))
    # A saved model keeps its fallback.
    near.save(tmp_path / "near.npz")
    loaded = load(tmp_path / "near.npz")
    assert loaded.fallback == "nearest"
    np.testing.assert_array_equal(loaded.predict(far), near.predict(far))


# ------------------------------------------------------------------ estimator contract


def test_fit_equals_reset_plus_partial_fit_and_sample_by_sample():
    X, Y = _stream(2, 2, 300, seed=3)
    a = LWPR(init_D=20.0).fit(X, Y)
    b = LWPR(init_D=20.0)
    b.partial_fit(X[:100], Y[:100])
    b.fit(X, Y)  # fit forgets the first call
    c = LWPR(init_D=20.0)
    for x, y in zip(X, Y, strict=True):
        c.partial_fit(x, y)
    d = LWPR(init_D=20.0)
    for x, y in zip(X, Y, strict=True):
        d.update_one(x, y)
    Q = X[:50]
    for other in (b, c, d):
        np.testing.assert_array_equal(other.predict(Q), a.predict(Q))
        np.testing.assert_array_equal(other.n_receptive_fields_, a.n_receptive_fields_)


def _smooth_stream(n_in: int, n_out: int, n: int, seed: int):
    """Desired and measured inputs along a smooth path, as in the online loop (the measured one
    a little off the desired one), and targets."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0 * np.pi, n)[:, None]
    f, ph = rng.uniform(0.5, 2.0, size=n_in), rng.uniform(0, 2 * np.pi, size=n_in)
    Xd = 0.9 * np.sin(f * t + ph)
    Xm = Xd + 0.01 * rng.normal(size=Xd.shape)
    Y = np.stack([np.sin(3 * Xm[:, 0] + o) * np.cos(2 * Xm[:, -1]) for o in range(n_out)], axis=1)
    return Xd, Xm, Y


@pytest.mark.parametrize(
    "case",
    [
        dict(n_in=3, n_out=2),
        dict(n_in=3, n_out=2, diag_only=False, meta=True),
        dict(n_in=2, n_out=1, w_gen=0.3, w_prune=0.5, kernel="bisquare"),
        dict(n_in=3, n_out=2, diag_only=False, w_gen=0.2, w_prune=0.4, dist_gradient="full"),
        dict(n_in=3, n_out=2, w_gen=0.2, w_prune=0.4, regression="rls", init_S2=0.01),
    ],
    ids=str,
)
def test_single_sample_paths_with_candidate_cache_equal_the_full_scan(case):
    """predict_one / update_one scan through the candidate cache; the batch calls scan every RF.
    Along a smooth path (where the cache is reused) both give the same model, bit for bit."""
    case = dict(case)
    n_in, n_out = case.pop("n_in"), case.pop("n_out")
    Xd, Xm, Y = _smooth_stream(n_in, n_out, 3000, seed=n_in)
    a = LWPR(init_D=50.0, init_alpha=100.0, **case)
    b = LWPR(init_D=50.0, init_alpha=100.0, **case)
    a.partial_fit(Xm[:1], Y[:1])
    b.partial_fit(Xm[:1], Y[:1])
    listed_fewer = 0
    for xd, xm, y in zip(Xd[1:], Xm[1:], Y[1:], strict=True):
        np.testing.assert_array_equal(a.predict_one(xd), b.predict(xd[None])[0])
        a.update_one(xm, y)
        b.partial_fit(xm[None], y[None])
        listed = a._cint[1 + n_out :]
        listed_fewer += bool(a._cint[0]) and bool((listed < a.n_receptive_fields_).any())
    assert a.n_receptive_fields_.max() > 20 and listed_fewer > 1000  # the cache was in use
    if case.get("w_prune"):
        assert a.n_pruned_.sum() > 0
    for name in ("rf_c", "rf_M", "rf_mat", "rf_vec", "rf_sc", "rf_int", "n_rf", "n_pruned"):
        np.testing.assert_array_equal(getattr(a, "_s_" + name), getattr(b, "_s_" + name))


@pytest.mark.parametrize("regression", ["pls", "rls"])
def test_update_predict_one_equals_update_one_then_predict_one(regression):
    Xd, Xm, Y = _smooth_stream(3, 2, 1500, seed=7)
    kw = dict(init_D=50.0, regression=regression, init_S2=0.01 if regression == "rls" else 1e-10)
    a, b = LWPR(**kw), LWPR(**kw)
    for k in range(len(Xm) - 1):  # from the first sample on, through capacity growth
        b.update_one(Xm[k], Y[k])
        np.testing.assert_array_equal(
            a.update_predict_one(Xm[k], Y[k], Xd[k + 1]), b.predict_one(Xd[k + 1])
        )
    assert a.n_receptive_fields_.min() > 16  # grew past the initial capacity
    for name in ("rf_c", "rf_M", "rf_mat", "rf_vec", "rf_sc", "rf_int", "n_rf", "gstat"):
        np.testing.assert_array_equal(getattr(a, "_s_" + name), getattr(b, "_s_" + name))
    n_data = a.n_data_
    with pytest.raises(InvalidInputError, match="finite"):  # the update is made, then the error
        a.update_predict_one(Xm[-1], Y[-1], np.full(3, np.nan))
    assert a.n_data_ == n_data + 1
    with pytest.raises(InvalidInputError, match="finite"):  # a bad sample changes nothing
        a.update_predict_one(np.full(3, np.nan), Y[-1], Xd[-1])
    assert a.n_data_ == n_data + 1
    huge = np.array([0.0, 1e200, 0.0])  # beyond MAX_SCALE: refused, naming the column
    with pytest.raises(InvalidInputError, match="X column 1 has a value of magnitude 1e"):
        a.update_predict_one(huge, Y[-1], Xd[-1])
    with pytest.raises(InvalidInputError, match="y column 0"):
        a.update_predict_one(Xm[-1], np.array([1e200, 0.0]), Xd[-1])
    assert a.n_data_ == n_data + 1
    with pytest.raises(InvalidInputError, match="X column 1"):  # the update first, then this
        a.update_predict_one(Xm[-1], Y[-1], huge)
    assert a.n_data_ == n_data + 2
    # Other types take the general path, with the same result as the float64 vectors.
    c = pickle.loads(pickle.dumps(a))
    got = a.update_predict_one(list(Xm[0]), Y[0].astype(np.float32), Xd[1].astype(np.float32))
    want = c.update_predict_one(Xm[0], Y[0].astype(np.float32).astype(np.float64),
                                Xd[1].astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(got, want)


def test_deterministic():
    X, Y = _stream(3, 1, 300, seed=4)
    p1 = LWPR(diag_only=False).fit(X, Y).predict(X)
    p2 = LWPR(diag_only=False).fit(X, Y).predict(X)
    np.testing.assert_array_equal(p1, p2)


def test_models_train_in_threads_as_alone():
    """The kernels release the GIL and keep all state in the model: threads do not interfere."""
    from concurrent.futures import ThreadPoolExecutor

    streams = [_stream(3, 2, 3000, seed=s) for s in (30, 31, 32, 33)]
    alone = [LWPR(diag_only=False).fit(X, Y).predict(X) for X, Y in streams]
    with ThreadPoolExecutor(max_workers=4) as pool:
        models = list(pool.map(lambda d: LWPR(diag_only=False).fit(*d), streams))
    for m, (X, _), expected in zip(models, streams, alone, strict=True):
        np.testing.assert_array_equal(m.predict(X), expected)


def test_shapes_and_attributes():
    X, Y = _stream(3, 2, 200, seed=5)
    m = LWPR().fit(X, Y)
    assert m.n_features_in_ == 3 and m.n_outputs_ == 2 and m.n_data_ == 200
    assert m.n_receptive_fields_.shape == (2,) and (m.n_receptive_fields_ > 0).all()
    np.testing.assert_allclose(m.mean_x_, X.mean(axis=0))
    np.testing.assert_allclose(m.var_x_, X.var(axis=0))
    assert m.predict(X).shape == (200, 2)
    assert m.predict(X[0]).shape == (2,)
    y, conf = m.predict(X, return_conf=True)
    assert y.shape == conf.shape == (200, 2) and (conf >= 0).all()
    y1, c1 = m.predict_one(X[0], return_conf=True)
    np.testing.assert_array_equal(y1, y[0])
    np.testing.assert_array_equal(c1, conf[0])
    np.testing.assert_array_equal(m.predict_one(X[0]), y[0])

    s = LWPR().fit(X, Y[:, 0])  # 1-D y: single output, 1-D predictions
    assert s.n_outputs_ == 1 and s.predict(X).shape == (200,)
    assert s.predict(X, return_conf=True)[1].shape == (200,)


def test_no_rf_nearby_predicts_zero_with_huge_conf():
    X, Y = _stream(2, 1, 200, seed=6)
    m = LWPR(init_D=50.0).fit(X, Y[:, 0])
    y, conf = m.predict(np.array([[50.0, 50.0]]), return_conf=True)
    assert y[0] == 0.0 and conf[0] >= 1e19


def test_confidence_tracks_the_noise_level():
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, size=(3000, 1))
    noise = np.where(X[:, 0] > 0, 0.3, 0.01)
    y = np.sin(2 * X[:, 0]) + noise * rng.normal(size=3000)
    m = LWPR(init_D=50.0).fit(X, y)
    _, conf = m.predict(np.array([[-0.5], [0.5]]), return_conf=True)
    assert conf[1] > 3 * conf[0]
    assert 0.2 < conf[1] < 0.45  # the noise standard deviation there is 0.3


def test_get_set_params_and_sklearn_clone():
    from sklearn.base import clone

    m = LWPR(init_D=30.0, w_gen=0.2, kernel="bisquare")
    assert m.get_params()["init_D"] == 30.0 and m.get_params()["kernel"] == "bisquare"
    m.set_params(w_gen=0.3)
    assert m.w_gen == 0.3
    c = clone(m)
    assert c.get_params() == m.get_params()


def test_scalar_and_matrix_init_are_equivalent():
    X, Y = _stream(2, 1, 300, seed=8)
    a = LWPR(init_D=30.0, init_alpha=10.0).fit(X, Y)
    b = LWPR(init_D=30.0 * np.eye(2), init_alpha=np.full((2, 2), 10.0)).fit(X, Y)
    c = LWPR(init_D=np.array([30.0, 30.0]), init_alpha=10.0).fit(X, Y)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    np.testing.assert_array_equal(a.predict(X), c.predict(X))


def test_capacity_growth_keeps_all_rfs():
    # Narrow RFs over a wide range: far more RFs than the initial capacity of 16.
    X, Y = _stream(2, 1, 2000, seed=9)
    m = LWPR(init_D=2000.0).fit(X, Y)
    assert m.n_receptive_fields_[0] > 200
    assert m._s_rf_c.shape[1] >= m.n_receptive_fields_[0]
    centres = np.array([rf["c"] for rf in m.receptive_fields(0)])
    assert len(np.unique(centres, axis=0)) == len(centres)


# ------------------------------------------------------------------ pruning choice


def test_pruning_removes_the_narrower_rf():
    assert K.W_ACTIVE == 0.001
    X = np.array([[0.0], [0.01], [0.02]])
    m = LWPR(init_D=1.0, w_gen=0.5, w_prune=0.99, update_D=False)
    m.partial_fit(X[:1], [0.0])
    # Make a second, narrower RF next to the first by hand, then a sample that hits both.
    m._s_rf_c[0, 1] = [0.01]
    m._s_rf_M[0, 1] = [[2.0]]
    m._s_rf_md[0, 1] = [2.0]
    m._s_rf_mat[0, 1] = m._s_rf_mat[0, 0]
    m._s_rf_mat[0, 1, K.D_] = [[4.0]]
    m._s_rf_vec[0, 1] = m._s_rf_vec[0, 0]
    m._s_rf_vec[0, 1, K.DDIAG] = [4.0]  # its derived copy
    m._s_rf_int[0, 1] = m._s_rf_int[0, 0]
    m._s_n_rf[0] = 2
    m.partial_fit(X[2:], [0.0])
    assert m.n_receptive_fields_[0] == 1 and m.n_pruned_[0] == 1
    (rf,) = m.receptive_fields(0)
    np.testing.assert_allclose(rf["D"], [[1.0]])  # the wide one (D = 1) survived


def test_prune_victim_tie_breaks_to_later_rf():
    mat = np.zeros((1, 3, K.NMAT, 2, 2))
    mat[0, :, K.D_] = np.eye(2)
    assert K.prune_victim(0, 0, 2, mat) == 2
    mat[0, 0, K.D_] = 3 * np.eye(2)
    assert K.prune_victim(0, 0, 2, mat) == 0


def test_default_w_prune_never_prunes():
    X, Y = _stream(2, 1, 1000, seed=10)
    assert LWPR().fit(X, Y).n_pruned_[0] == 0


@settings(max_examples=15, deadline=None)
@given(
    s_in=st.floats(0.05, 20.0),
    s_out=st.floats(0.05, 20.0),
    kernel=st.sampled_from(["gaussian", "bisquare"]),
)
def test_norm_in_and_norm_out_are_pure_rescalings(s_in, s_out, kernel):
    """Fitting x with norm_in = s is fitting x / s with norm_in = 1 (and likewise for y)."""
    X, Y = _stream(2, 1, 150, seed=16)
    X, Y = X * s_in, Y * s_out
    a = LWPR(norm_in=s_in, norm_out=s_out, kernel=kernel).fit(X, Y)
    b = LWPR(kernel=kernel).fit(X / s_in, Y / s_out)
    Q = X[:40]
    np.testing.assert_allclose(a.predict(Q), b.predict(Q / s_in) * s_out, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(a.n_receptive_fields_, b.n_receptive_fields_)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    log_scale=st.floats(-3, 3),
    log_yscale=st.floats(-3, 3),
    log_init_D=st.floats(-2, 3),
    log_init_alpha=st.floats(-3, 3),
    diag_only=st.booleans(),
    meta=st.booleans(),
    kernel=st.sampled_from(["gaussian", "bisquare"]),
    w_prune=st.sampled_from([1.0, 0.6]),
    repeated=st.booleans(),
)
def test_state_stays_finite(
    seed,
    log_scale,
    log_yscale,
    log_init_D,
    log_init_alpha,
    diag_only,
    meta,
    kernel,
    w_prune,
    repeated,
):
    """Valid parameters and finite data (badly scaled, constant, repeated inputs) never give
    NaN or inf anywhere in the model."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    X = rng.normal(size=(300, n)) * 10**log_scale
    if repeated:
        X[:150] = X[0]
    y = np.sin(X.sum(axis=1) / 10**log_scale) * 10**log_yscale
    m = LWPR(
        init_D=10**log_init_D,
        init_alpha=10**log_init_alpha,
        diag_only=diag_only,
        meta=meta,
        kernel=kernel,
        w_prune=w_prune,
    ).fit(X, y)
    pred, conf = m.predict(X, return_conf=True)
    assert np.isfinite(pred).all() and np.isfinite(conf).all()
    for rf in m.receptive_fields():
        for key, value in rf.items():
            assert np.isfinite(np.asarray(value, dtype=float)).all(), key


# ------------------------------------------------------------------ numba cache


def test_second_process_loads_compiled_kernels_from_cache():
    X, Y = _stream(2, 1, 50, seed=17)
    LWPR().fit(X, Y).predict(X, return_conf=True)  # compiles (and caches) if needed
    code = textwrap.dedent(
        """
        import numpy as np
        from interrobot.learners import _lwpr_kernels as K
        from interrobot.learners.lwpr import LWPR
        X = np.random.default_rng(0).uniform(-1, 1, size=(50, 2))
        m = LWPR().fit(X, X[:, 0])
        m.predict(X)
        m.predict(X, return_conf=True)
        kernels = (K.partial_fit_batch, K.predict_batch)
        misses = sum(sum(f.stats.cache_misses.values()) for f in kernels)
        hits = sum(sum(f.stats.cache_hits.values()) for f in kernels)
        print(misses, hits)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    misses, hits = map(int, out.stdout.split())
    assert misses == 0 and hits >= 2


# ------------------------------------------------------------------ save / load / pickle


def test_save_load_and_pickle_predict_identically(tmp_path):
    X, Y = _stream(3, 2, 400, seed=11)
    m = LWPR(diag_only=False, meta=True, norm_in=[1.0, 2.0, 0.5]).fit(X, Y)
    path = tmp_path / "model.npz"
    m.save(path)
    assert path.exists() and not list(tmp_path.glob(".lwpr-*"))
    loaded = load(path)
    assert loaded.get_params()["norm_in"] == [1.0, 2.0, 0.5]
    Q = np.random.default_rng(0).uniform(-1, 1, size=(100, 3))
    for other in (loaded, LWPR.load(path), pickle.loads(pickle.dumps(m))):
        y1, c1 = m.predict(Q, return_conf=True)
        y2, c2 = other.predict(Q, return_conf=True)
        np.testing.assert_array_equal(y1, y2)
        np.testing.assert_array_equal(c1, c2)
    # Training continues identically after loading.
    X2, Y2 = _stream(3, 2, 100, seed=12)
    m.partial_fit(X2, Y2)
    loaded.partial_fit(X2, Y2)
    np.testing.assert_array_equal(m.predict(Q), loaded.predict(Q))


def test_load_rejects_other_files(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, meta_json=np.array('{"format": "something"}'))
    with pytest.raises(InvalidInputError, match="not an interrobot-lwpr file"):
        load(path)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", ["X", "y"])
def test_non_finite_input_raises_and_leaves_model_unchanged(bad, where):
    X, Y = _stream(2, 1, 200, seed=13)
    m = LWPR().fit(X, Y)
    before = pickle.dumps(m)
    Xb, Yb = X[:20].copy(), Y[:20].copy()
    (Xb if where == "X" else Yb)[10, 0] = bad
    with pytest.raises(InvalidInputError, match=f"{where} must be finite"):
        m.partial_fit(Xb, Yb)
    with pytest.raises(InvalidInputError, match="must be finite"):
        m.update_one(Xb[10], Yb[10])
    assert pickle.dumps(m) == before
    with pytest.raises(InvalidInputError, match="X must be finite"):
        m.predict(np.array([np.nan, 0.0]))


def test_feature_count_mismatch():
    X, Y = _stream(2, 1, 100, seed=14)
    m = LWPR().fit(X, Y)
    with pytest.raises(
        InvalidInputError, match="X has 3 features, but LWPR is expecting 2 features as input"
    ):
        m.partial_fit(np.zeros((5, 3)), np.zeros(5))
    with pytest.raises(InvalidInputError, match="X has 3 features"):
        m.update_one(np.zeros(3), 0.0)
    with pytest.raises(InvalidInputError, match="X has 3 features"):
        m.predict(np.zeros((5, 3)))
    with pytest.raises(InvalidInputError, match="y has 2 outputs but the model was fitted with 1"):
        m.partial_fit(np.zeros((5, 2)), np.zeros((5, 2)))
    with pytest.raises(InvalidInputError, match=r"y must have shape \(5,\)"):
        m.partial_fit(np.zeros((5, 2)), np.zeros(4))


def test_other_bad_inputs():
    with pytest.raises(InvalidInputError, match="target y is None"):
        LWPR().fit(np.zeros((3, 2)), None)
    with pytest.raises(InvalidInputError, match="fit expects a 2-D X"):
        LWPR().fit(np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"X has 0 sample\(s\)"):
        LWPR().fit(np.zeros((0, 2)), np.zeros(0))
    with pytest.raises(InvalidInputError, match=r"X has 0 feature\(s\)"):
        LWPR().fit(np.zeros((3, 0)), np.zeros(3))
    with pytest.raises(InvalidInputError, match="Complex data not supported"):
        LWPR().fit(np.zeros((3, 2)) + 1j, np.zeros(3))
    with pytest.raises(InvalidInputError, match="sparse input is not supported"):
        from scipy import sparse

        LWPR().fit(sparse.csr_matrix(np.eye(3)), np.zeros(3))
    fitted = LWPR().fit(np.zeros((3, 2)), np.zeros(3))
    for call in (fitted.partial_fit, fitted.update_one):  # the one-sample fast paths too
        with pytest.raises(InvalidInputError, match="for one sample, y must be a scalar or 1-D"):
            call(np.zeros(2), np.zeros((1, 1)))
        with pytest.raises(InvalidInputError, match="Complex data not supported"):
            call(np.zeros(2), np.array([1j]))


def test_not_fitted():
    with pytest.raises(NotFittedError, match="not fitted"):
        LWPR().predict(np.zeros((1, 2)))
    with pytest.raises(NotFittedError):
        _ = LWPR().n_receptive_fields_


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (dict(init_D=-1.0), r"'init_D' parameter of LWPR must be a float in the range \(0.0, "
         r"inf\) or an array-like. Got -1.0"),
        (dict(init_D=[[1.0, 2.0], [2.0, 1.0]], diag_only=False), r"init_D must be .*positive-def"),
        (dict(init_D=[[1.0, 0.5], [0.5, 1.0]]), "init_D must be diagonal when diag_only=True"),
        (dict(init_D=[1.0, 2.0, 3.0]), r"init_D must be .*\(2, 2\) matrix"),
        (dict(init_alpha=0.0), r"'init_alpha' .* range \(0.0, inf\) or an array-like. Got 0.0"),
        (dict(init_alpha=[[1.0, 0.0], [0.0, -1.0]]), r"init_alpha must be a positive scalar or a "
         r"positive \(2, 2\)"),
        (dict(w_gen=1.5), r"'w_gen' parameter of LWPR must be a float in the range \(0.0, 1.0\)\. "
         r"Got 1.5"),
        (dict(w_gen=0.0), r"'w_gen' .* range \(0.0, 1.0\). Got 0.0"),
        (dict(w_prune=0.0), r"'w_prune' .* range \(0.0, 1.0\]. Got 0.0"),
        (dict(norm_in=0.0), r"'norm_in' .* range \(0.0, inf\) or an array-like. Got 0.0"),
        (dict(norm_in=[1.0, -1.0]), r"norm_in must be a positive"),
        (dict(norm_out=[1.0, 1.0]), r"norm_out must be a positive finite scalar or \(1,\)"),
        (dict(kernel="triangle"), r"'kernel' .* a str among \{'bisquare', 'gaussian'\}\. Got "
         r"'triangle'"),
        (dict(dist_gradient="half"), r"dist_gradient.*must be a str among.*'full'.*Got 'half'"),
        (dict(penalty=-1e-3), r"'penalty' .* range \[0.0, inf\). Got -0.001"),
        (dict(init_lambda=1.5), r"'init_lambda' .* range \(0.0, 1.0\]. Got 1.5"),
        (dict(final_lambda=0.0), r"'final_lambda' .* range \(0.0, 1.0\]"),
        (dict(tau_lambda=-0.1), r"'tau_lambda' .* range \[0.0, 1.0\]"),
        (dict(init_S2=0.0), r"'init_S2' .* range \(0.0, inf\)"),
        (dict(add_threshold=0.0), r"'add_threshold' .* range \(0.0, inf\)"),
        (dict(meta_rate=-1.0), r"'meta_rate' .* range \(0.0, inf\)"),
        (dict(meta_rate=float("inf")), r"'meta_rate' .* range \(0.0, inf\). Got inf"),
        (dict(meta="yes"), r"'meta' parameter of LWPR must be an instance of 'bool'. Got 'yes'"),
        (dict(w_gen="a"), r"'w_gen' .* range \(0.0, 1.0\). Got 'a'"),
    ],
)
def test_invalid_parameters(params, message):
    m = LWPR(**params)
    with pytest.raises(InvalidParameterError, match=message):
        m.fit(np.zeros((3, 2)), np.zeros(3))
    assert not hasattr(m, "n_features_in_")


def test_kernel_name_case_insensitive():
    X, Y = _stream(2, 1, 100, seed=15)
    a = LWPR(kernel="BiSquare").fit(X, Y).predict(X)
    b = LWPR(kernel="bisquare").fit(X, Y).predict(X)
    np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ accuracy


def test_learns_a_1d_function_and_metric_adaptation_helps():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(3000, 1))
    Q = np.linspace(-0.9, 0.9, 50)[:, None]
    err = {}
    for update_D in (True, False):
        m = LWPR(init_D=20.0, init_alpha=100.0, update_D=update_D).fit(X, np.sin(3 * X[:, 0]))
        err[update_D] = np.max(np.abs(m.predict(Q) - np.sin(3 * Q[:, 0])))
    assert err[True] < 0.1
    assert err[True] < 0.7 * err[False]


def test_two_link_inverse_dynamics_from_mujoco():
    """LWPR with the paper's 2-link settings (Table I) learns MuJoCo's inverse dynamics: trained on
    the first 18 000 samples of smooth joint trajectories, tested on the last 2 000."""
    import mujoco

    from .conftest import TWO_LINK_XML

    model = mujoco.MjModel.from_xml_string(TWO_LINK_XML)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    t = np.arange(20_000) * 0.01
    q, qd, qdd = (np.zeros((t.size, 2)) for _ in range(3))
    for j in range(2):
        for _ in range(3):
            amp, f, ph = rng.uniform(0.1, 0.5), rng.uniform(0.05, 0.5), rng.uniform(0, 2 * np.pi)
            w = 2 * np.pi * f
            q[:, j] += amp * np.sin(w * t + ph)
            qd[:, j] += amp * w * np.cos(w * t + ph)
            qdd[:, j] -= amp * w**2 * np.sin(w * t + ph)
    tau = np.zeros_like(q)
    for i in range(t.size):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[i], qd[i], qdd[i]
        mujoco.mj_inverse(model, data)
        tau[i] = data.qfrc_inverse
    X = np.hstack([q, qd, qdd])
    m = LWPR(init_D=30.0, init_alpha=0.001, norm_in=np.ptp(X, axis=0))
    m.fit(X[:18_000], tau[:18_000])
    err = m.predict(X[18_000:]) - tau[18_000:]
    nmse = np.mean(err**2, axis=0) / np.var(tau[18_000:], axis=0)
    assert (nmse < 0.02).all(), nmse  # measured 0.0043 and 0.0094, with 97 RFs per joint


@pytest.mark.parametrize("grad", ["full", "leading"])
def test_meta_learning_rates_adapt_and_stay_finite(grad):
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(500, 2))
    y = cross2d(X) + rng.normal(0, 0.1, size=500)
    m = LWPR(
        init_D=50.0, init_alpha=250.0, w_gen=0.2, meta=True, diag_only=False, dist_gradient=grad
    )
    for _ in range(20):
        order = rng.permutation(500)
        m.partial_fit(X[order], y[order])
    rfs = m.receptive_fields()
    alpha = np.array([np.triu(rf["alpha"]) for rf in rfs])
    free = np.array([np.triu(np.ones((2, 2), dtype=bool)) for _ in rfs])
    assert np.isfinite(alpha).all() and (alpha[free] > 0).all()
    # Really adapted, both ways (full: 243-2030 measured; leading: below 125 and above 500).
    low = 250.0 if grad == "full" else 250.0 / 2
    assert alpha[free].max() > 2 * 250.0 and alpha[free].min() < low
    assert all(np.isfinite(rf["M"]).all() for rf in rfs)


def test_docs_example_runs():
    """The worked example of docs/lwpr.md runs and its assertions hold."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).parents[1] / "docs" / "lwpr.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    exec(compile(block, "docs/lwpr.md", "exec"), {})


def test_module_docstring_example():
    import doctest

    import interrobot.learners.lwpr as mod

    assert doctest.testmod(mod).failed == 0


def test_cross_2d_benchmark():
    """The LWPR docs' benchmark with the paper's full metric gradient: 500 noisy points x 20
    epochs; mean nMSE over 5 seeds <= 0.04 (the reference library: 0.038), no seed above 0.06,
    35-60 RFs."""
    g = np.linspace(-1, 1, 41)
    grid = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    truth = cross2d(grid)
    nmse, n_rf = [], []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        X = rng.uniform(-1, 1, size=(500, 2))
        y = cross2d(X) + rng.normal(0, 0.1, size=500)
        m = LWPR(init_D=50.0, init_alpha=250.0, w_gen=0.2, dist_gradient="full")
        for _ in range(20):
            order = rng.permutation(500)
            m.partial_fit(X[order], y[order])
        nmse.append(np.mean((m.predict(grid) - truth) ** 2) / np.var(truth))
        n_rf.append(int(m.n_receptive_fields_[0]))
    assert np.mean(nmse) <= 0.040, (nmse, n_rf)  # measured 0.0386
    assert max(nmse) <= 0.060, (nmse, n_rf)
    assert all(35 <= k <= 60 for k in n_rf), n_rf


def test_a_model_pickled_without_the_derived_slots_unpickles_and_learns_the_same():
    """rf_vec's last slots (copies of D's and the rates' diagonals) are derived: a pickle made
    before they existed gets them rebuilt, and then learns exactly as the model it came from."""
    X, Y = _stream(3, 1, 400, seed=5)
    a = LWPR(init_D=20.0).fit(X[:300], Y[:300])
    state = pickle.loads(pickle.dumps(a)).__getstate__()  # arrays of its own
    state["_s_rf_vec"] = state["_s_rf_vec"][:, :, : K.NVEC_FILE].copy()
    b = LWPR.__new__(LWPR)
    b.__setstate__(state)
    np.testing.assert_array_equal(b._s_rf_vec, a._s_rf_vec)
    a.partial_fit(X[300:], Y[300:])
    b.partial_fit(X[300:], Y[300:])
    np.testing.assert_array_equal(b.predict(X), a.predict(X))


def test_saved_file_is_compressed_and_older_uncompressed_files_load_the_same(tmp_path):
    """Issue 27: a model file is mostly zeros and constants (projection rows not in use, a
    diagonal metric, the learning rates); DEFLATE makes a pincher's 10-trial model 10x smaller
    with the same predictions, to the bit."""
    import zipfile

    X, Y = _stream(12, 4, 1500, seed=3)
    m = LWPR(init_D=5.0).fit(X, Y)
    path = tmp_path / "model.npz"
    m.save(path)
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
    assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in infos)
    raw = sum(i.file_size for i in infos)
    assert path.stat().st_size < raw / 4, (path.stat().st_size, raw)
    with np.load(path) as f:
        arrays = dict(f)
    old = tmp_path / "old.npz"  # the uncompressed layout written before
    np.savez(old, **arrays)
    Q = np.random.default_rng(4).uniform(-1, 1, size=(200, 12))
    for other in (LWPR.load(path), LWPR.load(old)):
        np.testing.assert_array_equal(other.predict(Q), m.predict(Q))
