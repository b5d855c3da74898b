"""Transfer methods beyond the paper: selection, prior strength, multi-source, residual learner."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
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
    s = pretrain_with_strength(a, X, y, 0.25, discount=True)
    assert s["strength_method"] == "discount" and a.discounted == 0.25 and len(a.seen[0]) == 10
    b = Recorder(with_discount=False)
    s = pretrain_with_strength(b, X, y, 0.3, discount=False)  # fallback: 3 evenly spaced samples
    assert s["strength_method"] == "subsample" and b.seen[0][:, 0].tolist() == [0.0, 8.0, 18.0]
    c = Recorder(with_discount=True)
    assert pretrain_with_strength(c, X, y, 1.0, discount=True)["strength_method"] == "none"
    assert c.discounted is None
    with pytest.raises(InvalidParameterError, match="strength"):
        pretrain_with_strength(c, X, y, 0.0, discount=True)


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
