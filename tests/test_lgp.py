"""Local GP regression against exact GPs on the same sample sets."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners.lgp import LocalGPR


def _gp(U, Y, Ut, sf2, sn2):
    """Plain exact GP on normalised inputs: mean and variance of a new measurement."""

    def k(A, B):
        return sf2 * np.exp(-0.5 * ((A[:, None] - B[None]) ** 2).sum(-1))

    K = k(U, U) + sn2 * np.eye(len(U))
    ks = k(Ut, U)
    return ks @ np.linalg.solve(K, Y), sf2 - np.sum(ks * np.linalg.solve(K, ks.T).T, 1) + sn2


def _quad(U, Y, sf2, sn2):
    """y_oᵀ(K + σn²I)⁻¹y_o per output, plainly."""
    K = sf2 * np.exp(-0.5 * ((U[:, None] - U[None]) ** 2).sum(-1)) + sn2 * np.eye(len(U))
    return np.einsum("so,so->o", Y, np.linalg.solve(K, Y))


def _data(n, seed=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2))
    return X, np.column_stack([np.sin(2 * X[:, 0]) + X[:, 1], np.cos(X[:, 1])])


def test_one_full_model_is_the_exact_gp_on_its_newest_samples():
    X, y = _data(60)
    model = LocalGPR(
        optimize=False, length_scale=[0.7, 1.3], signal_var=2.0, noise_var=0.05, w_gen=1e-12,
        max_local=25,
    ).fit(X, y)
    assert model.n_models_ == 1
    Xt = np.random.default_rng(2).uniform(-1, 1, size=(5, 2))
    ell = model.length_scale_
    mean, var = _gp(X[-25:] / ell, y[-25:], Xt / ell, 2.0, 0.05)
    kappa = _quad(X[-25:] / ell, y[-25:], 2.0, 0.05) / 25  # ML scale of each output
    np.testing.assert_allclose(model.variance_scale_, kappa, rtol=1e-9)
    pm, ps = model.predict(Xt, return_std=True)
    np.testing.assert_allclose(pm, mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ps**2, var[:, None] * kappa, rtol=1e-9)
    _, ps_plain = model.set_params(per_output_variance=False).predict(Xt, return_std=True)
    np.testing.assert_allclose(ps_plain**2, np.repeat(var[:, None], 2, 1), rtol=1e-9)
    np.testing.assert_allclose(model.predict_one(Xt[0]), pm[0], rtol=1e-12)


def test_blend_of_several_models_is_the_weighted_mean_of_their_gps():
    X, y = _data(200)
    model = LocalGPR(optimize=False, length_scale=0.4, w_gen=0.3, max_local=30, n_predict=3)
    model.partial_fit(X, y)
    assert model.n_models_ > 3
    Xt = np.random.default_rng(3).uniform(-1, 1, size=(6, 2))
    Ut = Xt / model.length_scale_
    pm, ps = model.predict(Xt, return_std=True)
    quad = sum(_quad(m["U"], m["Y"], 1.0, 1e-2) for m in model.local_models())
    kappa = quad / sum(len(m["U"]) for m in model.local_models())
    np.testing.assert_allclose(model.variance_scale_, kappa, rtol=1e-8)
    for t in range(len(Xt)):
        models = model.local_models()
        d2 = np.array([np.sum((Ut[t] - m["center"]) ** 2) for m in models])
        near = np.argsort(d2)[:3]
        w = np.exp(-0.5 * (d2[near] - d2[near[0]]))
        means, vars_ = zip(*(_gp(models[k]["U"], models[k]["Y"], Ut[t : t + 1], 1.0, 1e-2)
                             for k in near), strict=True)
        mean = sum(wk * m[0] for wk, m in zip(w, means, strict=True)) / w.sum()
        var = sum(wk * (v[0] - 1e-2) for wk, v in zip(w, vars_, strict=True)) / w.sum() + 1e-2
        np.testing.assert_allclose(pm[t], mean, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(ps[t] ** 2, var * kappa, rtol=1e-8)
    for m in model.local_models():  # factor and centre are those of the kept samples
        U = m["U"]
        K = np.exp(-0.5 * ((U[:, None] - U[None]) ** 2).sum(-1)) + 1e-2 * np.eye(len(U))
        np.testing.assert_allclose(m["R"].T @ m["R"], K, atol=1e-10)
        np.testing.assert_allclose(m["center"], m["U"].mean(0), atol=1e-12)


def test_save_load_round_trip(tmp_path):
    X, y = _data(300)
    model = LocalGPR(w_gen=0.4, max_local=20).fit(X[:200], y[:200])
    model.save(tmp_path / "m.npz")
    back = LocalGPR.load(tmp_path / "m.npz")
    np.testing.assert_array_equal(back.predict(X), model.predict(X))
    back.partial_fit(X[200:], y[200:])
    model.partial_fit(X[200:], y[200:])
    np.testing.assert_array_equal(back.predict(X, True)[1], model.predict(X, True)[1])
    np.savez(tmp_path / "bad.npz", x=np.zeros(2))
    with pytest.raises(InvalidInputError, match="not an interrobot-lgp file"):
        LocalGPR.load(tmp_path / "bad.npz")


def test_bad_input_and_parameters():
    with pytest.raises(InvalidParameterError, match="w_gen"):
        LocalGPR(w_gen=1.5).fit(np.zeros((2, 2)), np.zeros(2))
    model = LocalGPR().fit(np.zeros((3, 2)), np.zeros((3, 1)))
    with pytest.raises(InvalidInputError, match="finite"):
        model.update_one(np.array([np.inf, 0.0]), np.zeros(1))
    with pytest.raises(InvalidInputError, match="X has 3 features"):
        model.predict(np.zeros((1, 3)))


def _pretraining_and_online(seed=4):
    """A pre-training batch (≥ n_opt_min = 100) in one corner and online samples elsewhere."""
    X0, y0 = _data(150, seed)
    X0 = 0.3 * X0 + 0.6
    y0 = np.column_stack([np.sin(2 * X0[:, 0]) + X0[:, 1], np.cos(X0[:, 1])])
    y0 = y0 + 0.05 * np.random.default_rng(seed).standard_normal(y0.shape)  # a fitted noise
    X1, y1 = _data(40, seed + 1)
    return X0, y0, X1, y1


def test_keep_first_batch_false_takes_only_the_kernel_from_a_pretraining_batch():
    X0, y0, X1, y1 = _pretraining_and_online()
    kept = LocalGPR(w_gen=1e-12, max_local=200).fit(X0, y0)
    model = LocalGPR(w_gen=1e-12, max_local=200, keep_first_batch=False).fit(X0, y0)
    # The same likelihood fit and output scaling as when the batch is kept ...
    assert model.optimized_ and kept.optimized_
    for name in ("length_scale_", "y_mean_", "y_scale_"):
        np.testing.assert_array_equal(getattr(model, name), getattr(kept, name))
    assert (model.signal_var_, model.noise_var_) == (kept.signal_var_, kept.noise_var_)
    # ... but no local model: it predicts the batch's mean, and has learned no sample.
    assert kept.n_models_ == 1 and model.n_models_ == 0 and model.n_samples_seen_ == 0
    Xt = np.random.default_rng(7).uniform(-1, 1, size=(5, 2))
    np.testing.assert_allclose(model.predict(Xt), np.tile(model.y_mean_, (5, 1)), atol=1e-12)
    # Online: one model of exactly the online samples, the exact GP with the fitted kernel.
    for x, t in zip(X1, y1, strict=True):
        model.update_one(x, t)
    assert model.n_models_ == 1 and model.n_samples_seen_ == len(X1)
    ell, sf2, sn2 = model.length_scale_, model.signal_var_, model.noise_var_
    np.testing.assert_allclose(model.local_models()[0]["U"], X1 / ell, rtol=1e-15)
    Yn = (y1 - model.y_mean_) / model.y_scale_
    mean, var = _gp(X1 / ell, Yn, Xt / ell, sf2, sn2)
    pm, ps = model.predict(Xt, return_std=True)
    np.testing.assert_allclose(pm, model.y_mean_ + model.y_scale_ * mean, rtol=1e-9, atol=1e-12)
    kappa = _quad(X1 / ell, Yn, sf2, sn2) / len(X1)
    np.testing.assert_allclose(ps**2, var[:, None] * kappa * model.y_scale_**2, rtol=1e-9)


def test_keep_first_batch_false_changes_nothing_from_scratch():
    X, y = _data(120)
    a = LocalGPR(w_gen=0.5, max_local=30)
    b = LocalGPR(w_gen=0.5, max_local=30, keep_first_batch=False)
    for x, t in zip(X, y, strict=True):  # learning from scratch: one sample at a time
        a.update_one(x, t)
        b.update_one(x, t)
    np.testing.assert_array_equal(b.predict(X, True)[1], a.predict(X, True)[1])
    np.testing.assert_array_equal(b.predict(X), a.predict(X))
    small = LocalGPR(keep_first_batch=False).fit(X[:99], y[:99])  # below n_opt_min: learned
    assert not small.optimized_ and small.n_samples_seen_ == 99 and small.n_models_ >= 1


def test_keep_first_batch_save_load_round_trip(tmp_path):
    X0, y0, X1, y1 = _pretraining_and_online()
    model = LocalGPR(w_gen=0.5, max_local=20, keep_first_batch=False).fit(X0, y0)
    model.save(tmp_path / "empty.npz")  # no local model yet
    back = LocalGPR.load(tmp_path / "empty.npz")
    assert back.keep_first_batch is False and back.n_models_ == 0
    np.testing.assert_array_equal(back.predict(X1), model.predict(X1))
    back.partial_fit(X1, y1)
    model.partial_fit(X1, y1)
    np.testing.assert_array_equal(back.predict(X1, True)[1], model.predict(X1, True)[1])
    model.save(tmp_path / "m.npz")
    np.testing.assert_array_equal(LocalGPR.load(tmp_path / "m.npz").predict(X0), model.predict(X0))


def test_keep_first_batch_must_be_a_boolean():
    with pytest.raises(InvalidParameterError, match="keep_first_batch") as info:
        LocalGPR(keep_first_batch="no").fit(np.zeros((2, 2)), np.zeros(2))
    assert "\n" not in str(info.value)
