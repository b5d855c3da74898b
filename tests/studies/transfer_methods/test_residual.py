"""The transferred model kept apart (issue 15's method (c)): :class:`ResidualLearner`."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone

from interrobot.exceptions import InvalidParameterError, MissingAbilityError, NotFittedError
from interrobot.learners.base import Ability
from interrobot.learners.lwpr import LWPR
from interrobot.learning import LearnerFeedForward
from interrobot.studies.transfer_methods.residual import ResidualLearner, residual_on


class Linear(BaseEstimator):
    """y = x @ W + b, refitted by least squares on everything seen; conf is a constant."""

    abilities = frozenset({Ability.CONFIDENCE})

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


def test_a_confidence_blend_needs_a_learner_that_gives_its_confidence():
    """The blend used to weigh a learner without ``return_conf`` as confidence 1, silently."""

    class NoConf(Linear):
        abilities = frozenset()

    prior = NoConf(W=np.array([[1.0]]))
    with pytest.raises(MissingAbilityError, match="'confidence'.*NoConf has none"):
        residual_on(prior, NoConf(), combine="confidence")
    residual_on(Linear(W=np.array([[1.0]])), Linear(), combine="confidence")  # declared: fine


def test_the_residual_learner_declares_every_parameter():
    from interrobot.validation import validate_params

    validate_params(ResidualLearner())
