"""Channel 4 (issue 26, docs/protocol.md "Round 5"): the source's knowledge into the physics
prior. ``rbd-prior`` starts the target from its card's rigid-body model with the run's LWPR on
the residual; ``transfer-rbd*`` pre-trains that residual on the mapped source experience and
leaves the rigid-body parameters at the card's — checked against the steps written out here."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.engine.inits import INITS, correspondence_babbling, transferred_samples
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store, _check_wrapper_settings
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners import make_learner
from interrobot.learners.semiparametric import SemiParametric
from interrobot.robots import load_robot
from interrobot.scenarios import star_key, star_trajectory

from ...small_transfer import SMALL, with_small_experience


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return with_small_experience(Store(tmp_path_factory.mktemp("physics")))


@pytest.fixture(scope="module")
def traj():
    return star_trajectory(load_robot("planar2"), "planar2", star_key("planar2", "1", True))


def _queries(traj, n=40):
    return np.hstack([traj.q[:n], traj.qd[:n], traj.qdd_mean[:n]])


def _prepare(store, traj, init, learner=None):
    learner = learner if learner is not None else make_learner("planar2", traj, "lwpr")
    return INITS.get(init).prepare(store, RunSpec(init=init, **SMALL), learner)


def test_the_physics_prior_starts_at_the_cards_rigid_body_model(store, traj):
    run_lwpr = make_learner("planar2", traj, "lwpr").set_params(init_D=12.5)
    prepared = _prepare(store, traj, "rbd-prior", run_lwpr)
    physics = prepared.learner
    assert isinstance(physics, SemiParametric) and prepared.babbling_time == 0.0
    assert prepared.stats["learner_used"].startswith("rbd-lwpr")  # the record says so
    # ... with the rigid-body settings, which the store accepts as this version's
    assert prepared.stats["learner_used_settings"]["params"]["rbd"]["prior_weight"] > 0
    _check_wrapper_settings(prepared.stats, RunSpec(init="rbd-prior", **SMALL), "record")
    X = _queries(traj)
    card = make_learner("planar2", traj, "rbd")  # the card's model, nothing learned
    np.testing.assert_allclose(physics.predict(X), card.predict(X), rtol=1e-12, atol=1e-12)
    physics.update_one(X[0], card.predict(X[:1])[0] + 0.01)  # the residual learner is the run's
    assert physics.residual_.get_params()["init_D"] == 12.5
    np.testing.assert_array_equal(physics.residual_.norm_in, run_lwpr.norm_in)
    assert run_lwpr.get_params()["init_D"] == 12.5 and not hasattr(run_lwpr, "n_features_in_")


def test_transfer_into_the_physics_prior_pretrains_only_the_residual(store, traj):
    spec = RunSpec(init="transfer-rbd-b1", **SMALL)
    prepared = INITS.get(spec.init).prepare(store, spec, make_learner("planar2", traj, "lwpr"))
    physics = prepared.learner
    # Written out: the mapped samples' residuals from the card's model, learned by an LWPR with
    # the run's settings, discounted to 0.3; the mean is the card's model, unmoved.
    Xm, tau, _ = transferred_samples(store, spec)
    card = make_learner("planar2", traj, "rbd")
    residual = make_learner("planar2", traj, "lwpr").partial_fit(Xm, tau - card.predict(Xm))
    residual.discount(0.3)
    X = _queries(traj)
    np.testing.assert_allclose(physics.predict(X), card.predict(X) + residual.predict(X),
                               rtol=1e-12, atol=1e-12)  # fmt: skip
    card.predict(X[:1])  # (its parameters exist once it has predicted)
    np.testing.assert_array_equal(physics.rbd_.theta_, card.theta_)
    np.testing.assert_array_equal(physics.rbd_.P_, card.P_)
    assert prepared.stats["n_pretrained"] == len(Xm) and prepared.stats["prior_strength"] == 0.3
    _check_wrapper_settings(prepared.stats, spec, "record")  # its record would be reused
    assert prepared.babbling_time == pytest.approx(
        correspondence_babbling(store, spec, "planar2").duration)
    assert prepared.babbling_time < store.babbling("planar2", 0, True).duration  # one line
    # It changed what the learner starts with: not the card's model alone.
    assert not np.allclose(physics.predict(X), card.predict(X))


def test_the_physics_channels_refuse_a_learner_other_than_lwpr(store, traj):
    gp = make_learner("planar2", traj, "issgpr")
    for init in ("rbd-prior", "transfer-rbd"):
        with pytest.raises(InvalidParameterError, match="not LWPR"):
            _prepare(store, traj, init, gp)


def test_a_residual_prior_refuses_bad_batches_and_strengths(traj):
    physics = make_learner("planar2", traj, "rbd-lwpr")
    X = _queries(traj, 5)
    with pytest.raises(InvalidInputError, match="paired"):
        physics.learn_residual_prior(X, np.zeros((4, 2)))
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(InvalidInputError, match="strength"):
            physics.learn_residual_prior(X, np.zeros((5, 2)), bad)
    gp_physics = make_learner("planar2", traj, "rbd-issgpr")
    with pytest.raises(InvalidInputError, match="cannot"):
        gp_physics.learn_residual_prior(X, np.zeros((5, 2)), 0.5)
    assert physics.n_samples_seen_ == 0  # nothing learned from a refused batch
