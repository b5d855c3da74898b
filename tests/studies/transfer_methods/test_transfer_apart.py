"""Issue 15's method (c) as initialisations: the transferred model kept apart, frozen, with a
fresh online learner beside it (its residual, or a confidence blend)."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.engine.inits import INITS, TransferSettings
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidParameterError
from interrobot.learners import make_learner
from interrobot.robots import load_robot
from interrobot.scenarios import star_key, star_trajectory
from interrobot.storage import json_text
from interrobot.studies.transfer_methods.residual import ResidualLearner

from ...small_transfer import SMALL, with_small_experience


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return with_small_experience(Store(tmp_path_factory.mktemp("apart")))


def _learner():
    robot = load_robot("planar2")
    traj = star_trajectory(robot, "planar2", star_key("planar2", "1", True))
    return make_learner("planar2", traj, "lwpr"), traj


@pytest.mark.parametrize(("init", "paper_init", "combine"), [
    ("transfer-ridge-res", "transfer-ridge", "residual"),
    ("transfer-ridge-conf", "transfer-ridge", "confidence"),
    ("transfer-pa-res", "transfer-pa", "residual"),
])  # fmt: skip
def test_prior_is_the_papers_pretrained_learner_and_the_online_part_starts_empty(
    store, init, paper_init, combine
):
    learner, traj = _learner()
    prepared = INITS.get(init).prepare(store, RunSpec(init=init, **SMALL), learner)
    paper, _ = _learner()
    reference = INITS.get(paper_init).prepare(store, RunSpec(init=paper_init, **SMALL), paper)
    wrapper = prepared.learner
    assert isinstance(wrapper, ResidualLearner) and wrapper.combine == combine
    assert prepared.babbling_time == reference.babbling_time
    assert prepared.stats["map_heldout_nmse"] == reference.stats["map_heldout_nmse"]
    X = np.hstack([traj.q[:40], traj.qd[:40], traj.qdd_mean[:40]])
    np.testing.assert_array_equal(wrapper.prior.predict(X), reference.learner.predict(X))
    assert not hasattr(wrapper.online, "n_features_in_")  # fresh: nothing learned
    assert json_text(wrapper.online.get_params()) == json_text(learner.get_params())
    np.testing.assert_array_equal(wrapper.predict(X), reference.learner.predict(X))
    before = wrapper.prior.predict(X)
    wrapper.update_one(X[0], np.ones(wrapper.n_outputs_))
    np.testing.assert_array_equal(wrapper.prior.predict(X), before)  # the prior stays frozen


def test_a_residual_run_records_the_keys_learner_and_is_reused(store):
    spec = RunSpec(init="transfer-ridge-res", **SMALL)
    rec = run(store, spec)
    assert rec["learner"]["class"] == "LWPR"
    assert len(rec["trials"]) == SMALL["n_trials"]
    assert np.isfinite([t["ee_rms"] for t in rec["trials"]]).all()
    again = run(store, spec)  # reused (the same wall times), not refused as stale
    assert again["trials"] == rec["trials"] and again["learner"]["class"] == "LWPR"


@pytest.mark.parametrize(("settings", "match"), [
    (dict(combine="sum"), "combine must be None, 'residual' or 'confidence', got 'sum'"),
    (dict(combine="residual", strength=0.3), "strength must be 1 with combine, got 0.3"),
])  # fmt: skip
def test_bad_settings_are_one_clear_error(settings, match):
    with pytest.raises(InvalidParameterError, match=match):
        TransferSettings(map="ridge", **settings)


def test_candidates_are_registered_methods_of_the_selection_experiment():
    from interrobot.analysis.experiment import EXPERIMENTS
    from interrobot.studies.transfer_methods.e6 import APART_CANDIDATES, BABBLE_CHOSEN

    exp = EXPERIMENTS["E6-select-apart"]
    assert set(exp.inits) == {"scratch", "random", "transfer-pa", *BABBLE_CHOSEN,
                              *APART_CANDIDATES}  # fmt: skip
    for name in APART_CANDIDATES:
        entry = INITS.get(name)
        assert not entry.diagnostic and entry.needs_source
        assert entry.settings().combine in ("residual", "confidence")
    assert INITS.get("transfer-ridge-res-b1").settings().babble_lines == 1
