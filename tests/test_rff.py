"""I-SSGPR (random Fourier features, rank-one Cholesky updates) against plain batch solves."""

from __future__ import annotations

import json

import numpy as np
import pytest

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners import _gp
from interrobot.learners.rff import (
    DATA_ROW_FLOPS,
    ISSGPR,
    RFFRegressor,
    data_n_features,
    stream_flops,
)


def _data(n=300, seed=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    y = np.column_stack([np.sin(2 * X[:, 0]) + X[:, 1] ** 2, np.cos(X[:, 2])])
    return X, y + 0.02 * rng.normal(size=y.shape)


def _reference(model, X, y, lam=1.0):
    """Plain batch solution on the model's own features, with weights λ^(n-1-i)."""
    Phi = model._phi(X / model.norm_in_)
    Yn = (y - model.y_mean_) / model.y_scale_
    n, m = Phi.shape
    wts = lam ** np.arange(n - 1, -1, -1.0)
    A = (Phi * wts[:, None]).T @ Phi + model.noise_var_ * lam**n * np.eye(m)
    return A, np.linalg.solve(A, (Phi * wts[:, None]).T @ Yn)


@pytest.mark.parametrize("lam", [1.0, 0.995])
def test_rank_one_updates_equal_the_batch_solve(lam):
    X, y = _data()
    model = ISSGPR(n_features=40, forgetting=lam).fit(X[:150], y[:150])  # optimised on 150
    assert model.optimized_
    for i in range(150, 300):
        model.update_one(X[i], y[i])
    A, w = _reference(model, X, y, lam)
    np.testing.assert_allclose(model.R_.T @ model.R_, A, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(model.w_, w, rtol=1e-7, atol=1e-9)
    # partial_fit with a batch is the same sequence of updates
    other = ISSGPR(n_features=40, forgetting=lam).fit(X[:150], y[:150])
    other.partial_fit(X[150:], y[150:])
    np.testing.assert_allclose(other.w_, model.w_, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(model.predict_one(X[0]), model.predict(X[:1])[0], rtol=1e-12)


@pytest.mark.parametrize("lam", [1.0, 0.98])
def test_qr_least_squares_block_against_a_plain_solve(lam):
    """Rows rotated into [R Z] in one sweep: after each row t (the old data discounted by λ),
    R'ᵀR' = A_t, Z' = R'w' with w' the normal equations' solution, and row t's last entries
    γ_t (y_t − x_tᵀw_{t−1}) with 1/γ_t² = 1 + x_tᵀ(λA_{t−1})⁻¹x_t; R beyond the block
    untouched."""
    rng = np.random.default_rng(4)
    m, size, n_out, rows = 25, 29, 3, 5
    M = rng.normal(size=(m, m))
    A = M @ M.T + m * np.eye(m)
    b = rng.normal(size=(m, n_out))
    w = np.linalg.solve(A, b)
    R = rng.normal(size=(size, size))
    R[:m, :m] = np.linalg.cholesky(A).T
    outside = R.copy()
    Z = np.triu(R[:m, :m]) @ w
    X, Y = rng.normal(size=(rows, m)), rng.normal(size=(rows, n_out))
    Yb, gamma = Y.copy(), np.empty(rows)
    _gp.qr_rls_block(R, X.copy(), rows, m, Z, Yb, gamma, np.sqrt(lam))
    for t in range(rows):  # the plain recursion, one row at a time
        A, b = lam * A, lam * b
        np.testing.assert_allclose(Yb[t], gamma[t] * (Y[t] - X[t] @ w), rtol=1e-9)
        assert gamma[t] == pytest.approx(1 / np.sqrt(1 + X[t] @ np.linalg.solve(A, X[t])))
        A, b = A + np.outer(X[t], X[t]), b + np.outer(X[t], Y[t])
        w = np.linalg.solve(A, b)
    Rm = np.triu(R[:m, :m])
    np.testing.assert_allclose(Rm.T @ Rm, A, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(Z, Rm @ w, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(R[m:], outside[m:])
    np.testing.assert_array_equal(R[:, m:], outside[:, m:])


@pytest.mark.parametrize("lam", [1.0, 0.99])
def test_learn_stream_is_the_same_in_blocks_of_any_size(monkeypatch, lam):
    """The rows of a sweep over R are an ordering of the same operations: any block size gives
    the same model and predictions, bit for bit (the benchmark's speed is the block's only
    effect)."""
    from interrobot.learners import rff

    X, y = _data()
    out = []
    for block in (1, 7, rff.STREAM_BLOCK, 400):
        monkeypatch.setattr(rff, "STREAM_BLOCK", block)
        model = ISSGPR(n_features=30, forgetting=lam).fit(X[:120], y[:120])
        out.append((model.learn_stream(X[120:], y[120:]), model.R_.copy(), model.w_.copy()))
    for got in out[1:]:
        for a, b in zip(got, out[0], strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("lam", [1.0, 0.99])
def test_learn_stream_equals_predict_then_update_per_row(lam):
    X, y = _data()
    one = ISSGPR(n_features=30, forgetting=lam).fit(X[:120], y[:120])
    other = ISSGPR(n_features=30, forgetting=lam).fit(X[:120], y[:120])
    want = []
    for i in range(120, 300):
        want.append(one.predict_one(X[i]))
        one.update_one(X[i], y[i])
    got = other.learn_stream(X[120:], y[120:])
    np.testing.assert_allclose(got, np.array(want), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(other.w_, one.w_, rtol=1e-9, atol=1e-11)
    np.testing.assert_array_equal(np.triu(other.R_), np.triu(one.R_))
    np.testing.assert_allclose(other.y_sq_, one.y_sq_, rtol=1e-12)
    assert other.n_samples_seen_ == one.n_samples_seen_ == 300


def test_learn_stream_refuses_a_bad_row_and_keeps_the_rows_before():
    X, y = _data(60)
    model = ISSGPR(n_features=10, optimize=False).fit(X[:10], y[:10])
    with pytest.raises(NotFittedError):
        ISSGPR().learn_stream(X, y)
    with pytest.raises(InvalidInputError, match="1 outputs but the model was fitted with 2"):
        model.learn_stream(X[10:], y[10:, :1])
    bad = X[10:].copy()
    bad[20] = 1e120  # beyond MAX_SCALE x the inputs' scale: refused by the kernel
    ref = ISSGPR(n_features=10, optimize=False).fit(X[:10], y[:10])
    ref.learn_stream(X[10:30], y[10:30])
    with pytest.raises(InvalidInputError, match="beyond"):
        model.learn_stream(bad, y[10:])
    assert model.n_samples_seen_ == 30
    np.testing.assert_array_equal(model.predict(X[:5]), ref.predict(X[:5]))


def test_data_set_frequencies_are_the_most_within_the_compute_budget():
    """D in steps of 100 whose streamed row fits the budget, the next step beyond it; the work
    counted as the kernel does it (6 flops per rotated entry of R and of the outputs' columns)."""
    m = 2 * 300
    assert stream_flops(300, 21, 7) == 6 * (m * (m - 1) // 2) + 6 * m * 7 + 2 * 300 * 21
    for n_in, n_out in ((21, 7), (7, 1), (50, 40)):
        d = data_n_features(n_in, n_out)
        assert d % 100 == 0
        assert stream_flops(d, n_in, n_out) <= DATA_ROW_FLOPS < stream_flops(d + 100, n_in, n_out)
    assert data_n_features(21, 7, budget=1e3) == 100  # never fewer than 100


def test_cholesky_update_and_its_solves_on_the_leading_block():
    # The kernels work on R[:m, :m] of a larger array (LGP's sparse sets) and leave the rest.
    rng = np.random.default_rng(0)
    m, size = 30, 37
    M = rng.normal(size=(m, m))
    A = M @ M.T + m * np.eye(m)
    R = rng.normal(size=(size, size))
    R[:m, :m] = np.linalg.cholesky(A).T
    outside = R.copy()
    x = np.concatenate([rng.normal(size=m), np.full(size - m, 7.0)])
    g = np.zeros(size)
    _gp.chol_update(R, x.copy(), m, g)
    Rm = R[:m, :m]
    np.testing.assert_allclose(Rm.T @ Rm, A + np.outer(x[:m], x[:m]), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(np.triu(Rm), Rm)
    np.testing.assert_array_equal(R[m:], outside[m:])
    np.testing.assert_array_equal(R[:, m:], outside[:, m:])
    np.testing.assert_allclose(g[:m], np.linalg.solve(Rm.T, x[:m]), rtol=1e-10)
    b = np.concatenate([rng.normal(size=m), np.full(size - m, 3.0)])
    v = b.copy()
    _gp.solve_r(R, v, m)
    np.testing.assert_allclose(Rm @ v[:m], b[:m], rtol=1e-10)
    v2 = b.copy()
    _gp.solve_rt(R, v2, m)
    np.testing.assert_allclose(Rm.T @ v2[:m], b[:m], rtol=1e-10)
    np.testing.assert_array_equal(v[m:], b[m:])
    np.testing.assert_array_equal(v2[m:], b[m:])


def _reference_variance_scale(model, X, y, lam=1.0):
    """κ_o by plain routes: for λ = 1 the exact GP's y_oᵀ(ΦΦᵀ + σn²I)⁻¹y_o / n (an n × n
    solve); with forgetting Σλ y_o² − w_oᵀA w_o (the weighted residuals plus the prior's
    penalty at the weighted ridge solution) over σn² Σλ^(n-1-i)."""
    Phi = model._phi(X / model.norm_in_)
    Yn = (y - model.y_mean_) / model.y_scale_
    n = len(X)
    if lam == 1.0:
        C = Phi @ Phi.T + model.noise_var_ * np.eye(n)
        return np.einsum("io,io->o", Yn, np.linalg.solve(C, Yn)) / n
    wts = lam ** np.arange(n - 1, -1, -1.0)
    A, w = _reference(model, X, y, lam)
    quad = wts @ (Yn * Yn) - np.sum(w * (A @ w), axis=0)
    return quad / (model.noise_var_ * wts.sum())


def test_predictive_variance_is_the_bayesian_one_scaled_per_output():
    X, y = _data()
    y = y.copy()
    y[:, 1] += 0.3 * np.random.default_rng(9).normal(size=len(y))  # a noisier second output
    Xt = np.random.default_rng(5).uniform(-1, 1, size=(7, 3))
    plain = ISSGPR(n_features=40, per_output_variance=False).fit(X, y)
    A, _ = _reference(plain, X, y)
    Phi = plain._phi(Xt / plain.norm_in_)
    var = plain.noise_var_ * (1 + np.sum(Phi * np.linalg.solve(A, Phi.T).T, axis=1))
    _, std = plain.predict(Xt, return_std=True)
    np.testing.assert_allclose(std, np.sqrt(var)[:, None] * plain.y_scale_, rtol=1e-9)
    np.testing.assert_array_equal(plain.variance_scale_, [1.0, 1.0])
    model = ISSGPR(n_features=40).fit(X, y)
    kappa = _reference_variance_scale(model, X, y)
    np.testing.assert_allclose(model.variance_scale_, kappa, rtol=1e-8)
    assert kappa[1] > 3 * kappa[0]  # the noisier output gets the wider intervals
    mean, std2 = model.predict(Xt, return_std=True)
    np.testing.assert_array_equal(mean, plain.predict(Xt))  # the mean is unchanged
    np.testing.assert_allclose(std2, std * np.sqrt(kappa), rtol=1e-9)


@pytest.mark.parametrize("lam", [1.0, 0.995])
def test_variance_scale_online_equals_the_batch_reference(lam):
    X, y = _data()
    model = ISSGPR(n_features=40, forgetting=lam).fit(X[:150], y[:150])
    model.partial_fit(X[150:], y[150:])
    np.testing.assert_allclose(
        model.variance_scale_, _reference_variance_scale(model, X, y, lam), rtol=1e-7
    )


def test_variance_scale_calibrates_outputs_with_different_noise():
    # Two outputs of one function, noise 0.05 and 0.5: with one shared σn² the intervals of
    # the first are too wide and those of the second too narrow; scaled, both cover ~95 %.
    rng = np.random.default_rng(3)
    X, Xt = rng.uniform(-1, 1, size=(600, 2)), rng.uniform(-1, 1, size=(3000, 2))

    def outputs(X):
        f = np.sin(3 * X[:, 0]) + X[:, 1]
        e1, e2 = 0.05 * rng.normal(size=len(X)), 0.5 * rng.normal(size=len(X))
        return np.column_stack([f + e1, f + e2])

    y, yt = outputs(X), outputs(Xt)
    cover = {}
    for scaled in (False, True):
        mean, std = ISSGPR(n_features=50, per_output_variance=scaled).fit(X, y).predict(
            Xt, return_std=True
        )
        cover[scaled] = np.mean(np.abs(yt - mean) <= 1.96 * std, axis=0)
    assert cover[False][0] > 0.99 and cover[False][1] < 0.9
    assert np.all((cover[True] > 0.92) & (cover[True] < 0.98))


def test_version_1_file_loads_with_unscaled_variances(tmp_path):
    X, y = _data()
    model = ISSGPR(n_features=20).fit(X, y)
    path = tmp_path / "m.npz"
    model.save(path)
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files if k not in ("y_sq_", "n_eff_")}
    meta = json.loads(str(arrays["meta_json"]))
    meta["version"] = 1
    arrays["meta_json"] = np.array(json.dumps(meta))
    old = tmp_path / "v1.npz"
    np.savez(old, **arrays)
    loaded = ISSGPR.load(old)
    np.testing.assert_array_equal(loaded.variance_scale_, [1.0, 1.0])
    _, std = loaded.predict(X[:5], return_std=True)
    _, std_plain = model.set_params(per_output_variance=False).predict(X[:5], return_std=True)
    np.testing.assert_allclose(std, std_plain, rtol=1e-12)
    loaded.partial_fit(X[:3], y[:3])  # learns on; the sums stay unknown
    np.testing.assert_array_equal(loaded.variance_scale_, [1.0, 1.0])
    meta["version"] = 2  # a version-2 file without the sums is refused in one line
    arrays["meta_json"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(InvalidInputError, match="no y_sq_"):
        ISSGPR.load(tmp_path / "bad.npz")


def test_from_scratch_keeps_the_given_hyperparameters():
    X, y = _data()
    model = ISSGPR(n_features=20, length_scale=[1, 2, 3], noise_var=0.1, norm_out=[2.0, 4.0])
    model.partial_fit(X[:1], y[:1])
    assert not model.optimized_
    np.testing.assert_array_equal(model.length_scale_, [1, 2, 3])
    np.testing.assert_array_equal(model.y_scale_, [2, 4])
    assert model.noise_var_ == 0.1 and RFFRegressor is ISSGPR


def test_save_load_round_trip(tmp_path):
    X, y = _data()
    model = ISSGPR(n_features=30, norm_in=[1, 2, 3]).fit(X[:200], y[:200, 0])
    path = tmp_path / "m.npz"
    model.save(path)
    back = ISSGPR.load(path)
    np.testing.assert_array_equal(back.predict(X), model.predict(X))
    np.testing.assert_array_equal(back.predict(X, return_std=True)[1], model.predict(X, True)[1])
    back.partial_fit(X[200:], y[200:, 0])
    model.partial_fit(X[200:], y[200:, 0])
    np.testing.assert_array_equal(back.w_, model.w_)
    np.savez(tmp_path / "bad.npz", x=np.zeros(2))
    with pytest.raises(InvalidInputError, match="not an interrobot-issgpr file"):
        ISSGPR.load(tmp_path / "bad.npz")


def test_bad_input_and_parameters():
    with pytest.raises(InvalidParameterError, match="n_features"):
        ISSGPR(n_features=0).fit(np.zeros((2, 2)), np.zeros(2))
    with pytest.raises(InvalidParameterError, match="length_scale must be finite and > 0"):
        ISSGPR(length_scale=[1.0, -1.0]).fit(np.zeros((2, 2)), np.zeros(2))
    with pytest.raises(NotFittedError):
        ISSGPR().predict_one(np.zeros(2))
    model = ISSGPR(n_features=10).fit(np.zeros((3, 2)), np.zeros((3, 1)))
    with pytest.raises(InvalidInputError, match="X has 3 features"):
        model.predict(np.zeros((1, 3)))
    with pytest.raises(InvalidInputError, match="finite"):
        model.update_one(np.array([np.nan, 0.0]), np.zeros(1))
    with pytest.raises(InvalidInputError, match="NaN"):
        model.partial_fit(np.full((1, 2), np.nan), np.zeros((1, 1)))


def test_default_issgpr_of_a_card_scales_by_its_torque_limits():
    """A card's arm is no registry name: its I-SSGPR was built by looking its name up (issue 27,
    found by the tutorial notebook)."""
    import os

    from interrobot.learners import make_learner
    from interrobot.robots import load_robot
    from interrobot.scenarios import star_trajectory

    card = os.path.join(os.path.dirname(__file__), "assets", "arm6.toml")
    traj = star_trajectory(load_robot(card), card, "1")
    learner = make_learner(card, traj, "rff")
    np.testing.assert_array_equal(learner.norm_out, load_robot(card).torque_limits)


def test_data_kernel_is_fitted_once_per_data_set_and_seed(monkeypatch):
    from interrobot.learners import rff

    X, y = _data(120)
    calls = []
    fit = _gp.ml_hyperparameters
    monkeypatch.setattr(rff, "_DATA_KERNELS", {})
    monkeypatch.setattr(_gp, "ml_hyperparameters", lambda *a: calls.append(a[6]) or fit(*a))
    first = rff.data_kernel(X, y, seed=0)
    first["length_scale"][:] = -1.0  # a caller's edit does not reach the kept kernel
    again = rff.data_kernel(X, y, seed=0)
    assert calls == [0] and np.all(again["length_scale"] > 0)
    rff.data_kernel(X, y, seed=1)
    rff.data_kernel(X[:-1], y[:-1], seed=1)  # other rows: fitted anew
    assert calls == [0, 1, 1]
