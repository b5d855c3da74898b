"""Transfer methods beyond the paper: selection, prior strength, multi-source, residual learner."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners.lwpr import LWPR
from interrobot.learning import LearnerFeedForward
from interrobot.studies.transfer_methods.residual import ResidualLearner, residual_on
from interrobot.transfer import PCAProcrustes
from interrobot.transfer.methods import (
    combine_sources,
    map_experience,
    pretrain_with_strength,
    select_trials,
    trial_rows,
)


class Recorder:
    """A tiny learner that records what it is trained on (optionally with ``discount``)."""

    def __init__(self, with_discount: bool):
        self.seen = []
        self.discounted = None
        if with_discount:
            self.discount = lambda f: setattr(self, "discounted", f)

    def partial_fit(self, X, y):
        self.seen.append(np.asarray(X).copy())
        return self


class Linear(BaseEstimator):
    """y = x @ W + b, refitted by least squares on everything seen; conf is a constant."""

    def __init__(self, W=None, b=0.0, conf=1.0):
        self.W, self.b, self.conf, self.X, self.Y = W, b, conf, [], []
        if W is not None:
            self.W_ = W

    def fit(self, X, y):
        self.X, self.Y = [], []
        return self.partial_fit(X, y)

    def partial_fit(self, X, y):
        self.X.append(np.atleast_2d(X))
        self.Y.append(np.atleast_2d(y))
        X, Y = np.vstack(self.X), np.vstack(self.Y)
        A = np.hstack([X, np.ones((len(X), 1))])
        sol = np.linalg.lstsq(A, Y, rcond=None)[0]
        self.W_, self.b = sol[:-1], sol[-1]
        return self

    def predict(self, X, return_conf=False):
        y = np.atleast_2d(X) @ self.W_ + self.b
        return (y, np.full_like(y, self.conf)) if return_conf else y


def test_select_trials_by_last_and_by_quality():
    e = [10.0, 5, 3, 2, 1.6, 1.4, 1.2, 1.0, 1.1, 1.0, 0.9]
    assert select_trials(e).tolist() == list(range(11))
    assert select_trials(e, last=3).tolist() == [8, 9, 10]
    # plateau = median of the last five = 1.0; within 1.5 keeps e ≤ 1.5
    assert select_trials(e, within=1.5).tolist() == [5, 6, 7, 8, 9, 10]
    assert select_trials(e, last=4, within=1.05).tolist() == [7, 9, 10]  # 1.1 > 1.05
    assert select_trials([1.0, np.nan, 1.0]).tolist() == [0, 2]
    with pytest.raises(InvalidParameterError, match="last"):
        select_trials(e, last=0)
    with pytest.raises(InvalidParameterError, match="within"):
        select_trials(e, within=0.5)
    with pytest.raises(InvalidInputError, match="no source trial"):
        select_trials([1.0, 1.0, 9.0], last=1, within=1.0)


def test_trial_rows():
    assert trial_rows([1, 3], 4).tolist() == [4, 5, 6, 7, 12, 13, 14, 15]
    assert trial_rows([0, 2], 4, every=2).tolist() == [0, 2, 8, 10]


def test_prior_strength_discounts_when_the_learner_can():
    X, y = np.arange(20.0).reshape(10, 2), np.ones((10, 1))
    a = Recorder(with_discount=True)
    s = pretrain_with_strength(a, X, y, 0.25)
    assert s["strength_method"] == "discount" and a.discounted == 0.25 and len(a.seen[0]) == 10
    b = Recorder(with_discount=False)
    s = pretrain_with_strength(b, X, y, 0.3)  # fallback: 3 evenly spaced samples
    assert s["strength_method"] == "subsample" and b.seen[0][:, 0].tolist() == [0.0, 8.0, 18.0]
    c = Recorder(with_discount=True)
    assert pretrain_with_strength(c, X, y, 1.0)["strength_method"] == "none"
    assert c.discounted is None
    with pytest.raises(InvalidParameterError, match="strength"):
        pretrain_with_strength(c, X, y, 0.0)


def test_map_experience_and_combine_sources():
    rng = np.random.default_rng(0)
    Xs, Xt = rng.normal(size=(100, 8)), rng.normal(size=(100, 12))
    X, tau = map_experience(PCAProcrustes(latent_dim=4).fit(Xs, Xt), Xs[:10], 3)
    assert X.shape == (10, 9) and tau.shape == (10, 3)
    with pytest.raises(InvalidInputError, match="4 × 2"):
        map_experience(PCAProcrustes(latent_dim=4).fit(Xs, Xt), Xs, 2)
    with pytest.raises(NotFittedError):
        map_experience(PCAProcrustes(), Xs, 3)
    a = (np.zeros((5, 2)), np.zeros((5, 1)))
    b = (np.ones((3, 2)), np.ones((3, 1)))
    Xc, yc = combine_sources([a, b], block=2)
    assert Xc[:, 0].tolist() == [0, 0, 1, 1, 0, 0, 1, 0] and yc.shape == (8, 1)
    Xc, _ = combine_sources([a, b], block=None)
    assert Xc[:, 0].tolist() == [0] * 5 + [1] * 3
    with pytest.raises(InvalidInputError, match="disagree"):
        combine_sources([a, (np.ones((3, 3)), np.ones((3, 1)))])


def test_residual_learner_matches_plain_computation_with_fakes():
    rng = np.random.default_rng(1)
    prior = Linear(W=np.array([[1.0], [2.0]]), b=0.5)
    X = rng.normal(size=(50, 2))
    y = X @ np.array([[1.5], [1.0]]) - 0.2  # the truth differs from the prior
    r = ResidualLearner(prior=prior, online=Linear())
    for i in range(len(X)):
        r.update_one(X[i], y[i])
    plain = Linear().partial_fit(X, y - prior.predict(X))  # residual fitted directly
    Xq = rng.normal(size=(7, 2))
    assert np.allclose(r.predict(Xq), prior.predict(Xq) + plain.predict(Xq))
    assert np.allclose(r.predict(Xq), Xq @ np.array([[1.5], [1.0]]) - 0.2)  # exact: linear
    assert np.allclose(r.predict_one(Xq[0]), r.predict(Xq)[0])
    assert prior.W_.tolist() == [[1.0], [2.0]]  # frozen


def test_confidence_blend_is_inverse_variance_weighted():
    prior = Linear(W=np.array([[1.0]]), b=0.0, conf=1.0)
    online = Linear(W=np.array([[3.0]]), b=0.0, conf=2.0)
    r = ResidualLearner(prior=prior, online=online, combine="confidence")
    x = np.array([[2.0]])
    # weights 1/1 and 1/4: (1·2 + 0.25·6) / 1.25 = 2.8
    assert r.predict(x)[0, 0] == pytest.approx(2.8)
    r.partial_fit(x, np.array([[5.0]]))  # the online part learns y itself, not the residual
    assert np.vstack(online.Y).tolist() == [[5.0]]


def test_residual_lwpr_matches_plain_lwpr_on_residuals_and_plugs_into_the_loop():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(400, 2))
    Y = np.stack([np.sin(2 * X[:, 0]), X[:, 1] ** 2], axis=1)
    template = LWPR(init_D=4.0)
    prior = clone(template).fit(X[:200], 0.8 * Y[:200])  # a biased transferred model
    r = residual_on(prior, template)
    ff = LearnerFeedForward(r)
    assert ff.fitted  # the prior predicts from the first period on
    assert np.allclose(ff.predict(X[0, :1], X[0, 1:], np.zeros(0)), prior.predict(X[0]))
    for i in range(200, 400):
        r.update_one(X[i], Y[i])
    plain = clone(template)
    for i in range(200, 400):
        plain.update_one(X[i], Y[i] - prior.predict(X[i]))
    Xq = rng.uniform(-1, 1, size=(20, 2))
    assert np.allclose(r.predict(Xq), prior.predict(Xq) + plain.predict(Xq), atol=1e-12)
    r2 = pickle.loads(pickle.dumps(r))
    assert np.allclose(r2.predict(Xq), r.predict(Xq))
    with pytest.raises(NotFittedError, match="prior"):
        ResidualLearner(prior=LWPR(), online=LWPR()).predict(Xq)
    with pytest.raises(InvalidParameterError, match="combine"):
        ResidualLearner(prior=prior, online=LWPR(), combine="sum").predict(Xq)
