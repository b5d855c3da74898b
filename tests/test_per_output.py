"""``PerOutput``: one learner per output, and ``interrobot offline`` with per-output settings."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from sklearn.linear_model import Ridge

from interrobot import offline
from interrobot.exceptions import InvalidInputError, MissingAbilityError, NotFittedError
from interrobot.learners import LWPR
from interrobot.learners.base import load_learner, save_learner
from interrobot.learners.per_output import PerOutput
from interrobot.offline import build_learner, read_dataset


def _rows(n, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    Y = np.column_stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 1], X[:, 2] ** 2 - X[:, 0]])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


KW = dict(init_D=8.0, init_alpha=0.01, regression="rls", init_S2=0.01, fallback="nearest")


def test_per_output_lwprs_predict_as_one_lwpr_with_those_settings():
    """LWPR's outputs are independent models: one-output LWPRs with the same settings (and
    each output's scale) predict exactly as the two-output LWPR, by batch and row by row."""
    X, Y = _rows(400)
    Q = np.random.default_rng(1).uniform(-2, 2, (50, 3))  # some beyond every field
    both = LWPR(norm_out=[1.0, 2.0], **KW).fit(X, Y)
    each = PerOutput([LWPR(norm_out=1.0, **KW), LWPR(norm_out=2.0, **KW)]).fit(X, Y)
    np.testing.assert_array_equal(each.predict(Q), both.predict(Q))
    np.testing.assert_array_equal(each.predict(Q[0]), both.predict(Q[0]))
    a = LWPR(norm_out=[1.0, 2.0], **KW).fit(X[:10], Y[:10])
    b = PerOutput([LWPR(norm_out=1.0, **KW), LWPR(norm_out=2.0, **KW)]).fit(X[:10], Y[:10])
    for x, y in zip(X[10:], Y[10:], strict=True):
        np.testing.assert_array_equal(b.predict_one(x), a.predict_one(x))
        a.update_one(x, y)
        b.update_one(x, y)
    np.testing.assert_array_equal(b.predict(Q), a.predict(Q))
    assert b.n_outputs_ == 2 and b.estimators_[0].n_outputs_ == 1
    # Different settings per output: output j is the one-output model's alone.
    mixed = PerOutput([LWPR(**KW), LWPR(**{**KW, "init_D": 30.0})]).fit(X, Y)
    np.testing.assert_array_equal(mixed.predict(Q)[:, 1],
                                  LWPR(**{**KW, "init_D": 30.0}).fit(X, Y[:, 1:]).predict(Q)[:, 0])


def test_per_output_refuses_what_it_cannot_do(tmp_path):
    X, Y = _rows(50)
    with pytest.raises(InvalidInputError, match=r"one column per estimator \(3\); got shape"):
        PerOutput([LWPR(**KW)] * 3).fit(X, Y)
    with pytest.raises(NotFittedError, match="not fitted"):
        PerOutput([LWPR(**KW)] * 2).predict_one(X[0])
    with pytest.raises(MissingAbilityError, match="predict_one"):
        PerOutput([Ridge(), Ridge()]).fit(X, Y)
    model = PerOutput([LWPR(**KW), LWPR(**KW)]).fit(X, Y)
    save_learner(model, tmp_path / "m.pkl")  # pickled (no file format of its own)
    np.testing.assert_array_equal(load_learner(tmp_path / "m.pkl", "lwpr").predict(X),
                                  model.predict(X))  # fmt: skip


def test_offline_runs_per_output_settings(tmp_path, monkeypatch):
    """A rule's ``{"outputs": [...]}`` settings build a PerOutput; results.json shows each
    output's settings and receptive fields."""
    X, Y = _rows(200)
    np.savez(tmp_path / "d.npz", X_train=X[:160], Y_train=Y[:160], X_test=X[160:],
             Y_test=Y[160:])  # fmt: skip
    per = {"outputs": [{**KW, "norm_in": np.ones(3)}, {**KW, "init_D": 30.0}]}
    real_get = offline.LEARNERS.get
    patched = dataclasses.replace(real_get("lwpr"), data_settings=lambda *a: per)
    monkeypatch.setattr(offline.LEARNERS, "get", lambda n: patched if n == "lwpr" else real_get(n))
    assert isinstance(build_learner("lwpr", per), PerOutput)
    res = offline.evaluate(read_dataset(tmp_path / "d.npz"), ["lwpr"], tmp_path / "out",
                           baselines=(), progress=False)["learners"]["lwpr"]  # fmt: skip
    shown = json.loads((tmp_path / "out" / "results.json").read_text())["learners"]["lwpr"]
    assert shown["settings"]["outputs"][0]["norm_in"] == [1.0, 1.0, 1.0]
    assert shown["settings"]["outputs"][1]["init_D"] == 30.0
    assert len(res["receptive_fields"]) == 2 and res["receptive_fields"][0] > 0
    want = PerOutput([LWPR(**s) for s in per["outputs"]])
    for x, y in zip(X[:160], Y[:160], strict=True):
        want.partial_fit(x[None], y[None])
    np.testing.assert_allclose(res["nmse"], offline.nmse(Y[160:], want.predict(X[160:])))


def test_a_variant_sets_its_settings_in_each_output(monkeypatch):
    """``lwpr:init_S2=0.5`` on a rule that chose settings per output: each output gets 0.5."""
    from interrobot.learners import base

    per = {"outputs": [dict(KW), {**KW, "init_D": 30.0}]}
    real_get = base.LEARNERS.get
    patched = dataclasses.replace(real_get("lwpr"), data_settings=lambda *a: per)
    monkeypatch.setattr(base.LEARNERS, "get", lambda n: patched if n == "lwpr" else real_get(n))
    got = base._variant("lwpr:init_S2=0.5").data_settings(None, None, 0)
    assert [s["init_S2"] for s in got["outputs"]] == [0.5, 0.5]
    assert [s["init_D"] for s in got["outputs"]] == [8.0, 30.0]
    shared = dataclasses.replace(patched, data_settings=lambda *a: dict(KW))
    monkeypatch.setattr(base.LEARNERS, "get", lambda n: shared if n == "lwpr" else real_get(n))
    assert base._variant("lwpr:init_S2=0.5").data_settings(None, None, 0)["init_S2"] == 0.5
