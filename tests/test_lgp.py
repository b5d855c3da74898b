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
    pm, ps = model.predict(Xt, return_std=True)
    np.testing.assert_allclose(pm, mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ps**2, np.repeat(var[:, None], 2, 1), rtol=1e-9)
    np.testing.assert_allclose(model.predict_one(Xt[0]), pm[0], rtol=1e-12)


def test_blend_of_several_models_is_the_weighted_mean_of_their_gps():
    X, y = _data(200)
    model = LocalGPR(optimize=False, length_scale=0.4, w_gen=0.3, max_local=30, n_predict=3)
    model.partial_fit(X, y)
    assert model.n_models_ > 3
    Xt = np.random.default_rng(3).uniform(-1, 1, size=(6, 2))
    Ut = Xt / model.length_scale_
    pm, ps = model.predict(Xt, return_std=True)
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
        np.testing.assert_allclose(ps[t] ** 2, var, rtol=1e-8)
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
