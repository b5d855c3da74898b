"""Diagnostics: per-group map error on held-out correspondences, LWPR receptive-field summaries."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.diagnostics import (
    compare_learners,
    group_nmse,
    heldout_group_nmse,
    heldout_mask,
    learner_summary,
)
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners.lwpr import LWPR
from interrobot.transfer import PCAProcrustes


def test_heldout_mask_is_the_last_sixth_of_each_session():
    session = np.repeat([0, 1], 720)
    m = heldout_mask(session)
    assert m.sum() == 240
    assert m[600:720].all() and not m[:600].any() and m[1320:].all() and not m[720:1320].any()


def test_group_nmse_matches_plain_computation():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 12)) * np.arange(1, 13)  # n = 3 per group, unequal units
    P = X + rng.normal(size=X.shape) * 0.5 * np.arange(1, 13)
    got = group_nmse(X, P)
    for i, g in enumerate(("q", "qd", "qdd", "tau")):
        cols = range(3 * i, 3 * i + 3)
        plain = np.mean([np.mean((X[:, j] - P[:, j]) ** 2) / np.var(X[:, j]) for j in cols])
        assert got[g] == pytest.approx(plain)
        assert got[g] == pytest.approx(0.25, rel=0.3)  # noise of half a standard deviation
    with pytest.raises(InvalidInputError, match="4·n"):
        group_nmse(X[:, :10], P[:, :10])


def test_heldout_group_nmse_sees_the_group_that_does_not_transfer():
    rng = np.random.default_rng(1)
    n = 720
    z = rng.normal(size=(n, 6))
    Xs = z @ rng.normal(size=(6, 8))
    Xt = z[:, :4] @ rng.normal(size=(4, 8))
    Xt[:, 4:6] = rng.normal(size=(n, 2))  # the target's q̈ is unrelated to the source
    out = heldout_group_nmse(PCAProcrustes(latent_dim=6), Xs, Xt, np.repeat([0, 1], n // 2))
    assert out["q"] < 0.02 and out["qd"] < 0.02 and out["tau"] < 0.02
    assert out["qdd"] > 0.9
    assert out["all"] == pytest.approx(np.mean([out[g] for g in ("q", "qd", "qdd", "tau")]))


def test_learner_summary_counts_rfs_and_samples():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(500, 2))
    Y = np.stack([np.sin(3 * X[:, 0]), np.cos(2 * X[:, 1])], axis=1)
    small = LWPR(init_D=4.0).fit(X[:100], Y[:100])
    big = LWPR(init_D=4.0).fit(X, Y)
    s = learner_summary(big)
    assert s["n_data"] == 500 and s["n_rf"] == [int(v) for v in big.n_receptive_fields_]
    rfs = big.receptive_fields(1)
    assert s["rf_n_data"]["total"][1] == pytest.approx(sum(rf["n_data"][0] for rf in rfs))
    cmp = compare_learners({"small": small, "big": big})
    assert cmp["small"]["rf_ratio"] == 1.0
    assert cmp["big"]["rf_n_data_ratio"] > 1.5  # five times the data, similar RF count
    with pytest.raises(InvalidParameterError, match="learner_summary needs a learner with "
                       "'receptive_fields'; object has none"):  # fmt: skip
        learner_summary(object())
