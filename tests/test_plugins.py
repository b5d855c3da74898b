"""Extending the package without editing it: a toy learner, initialisation, map and experiment
are registered at test time and run through the runner and the report."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from sklearn.base import BaseEstimator, RegressorMixin

from interrobot.analysis.claims import claim
from interrobot.analysis.experiment import EXPERIMENTS, Experiment, get_experiments
from interrobot.analysis.report import write_report
from interrobot.engine.inits import INITS, TARGET_BABBLING, Initialisation, Prepared
from interrobot.engine.runner import run_grid
from interrobot.engine.store import Store
from interrobot.learners import LEARNERS, LearnerEntry
from interrobot.learning import pretrain
from interrobot.transfer import MAPS, MapEntry, PCAProcrustes


class RidgeOnline(RegressorMixin, BaseEstimator):
    """Linear ridge regression on (1, x), by accumulated normal equations."""

    def __init__(self, ridge: float = 1e-3):
        self.ridge = ridge

    def partial_fit(self, X, y):
        X1 = np.hstack([np.ones((len(X), 1)), np.asarray(X, float)])
        y = np.asarray(y, float).reshape(len(X), -1)
        if not hasattr(self, "A_"):
            self.A_ = self.ridge * np.eye(X1.shape[1])
            self.b_ = np.zeros((X1.shape[1], y.shape[1]))
        self.A_ += X1.T @ X1
        self.b_ += X1.T @ y
        self.coef_ = np.linalg.solve(self.A_, self.b_)
        return self

    def predict(self, X):
        X1 = np.hstack([np.ones((len(X), 1)), np.asarray(X, float)])
        return X1 @ self.coef_


def _half_babbling(store, spec, learner):
    data = store.babbling(spec.target, spec.seed, spec.planar)
    n = len(data.X) // 2
    pretrain(learner, data.X[:n], data.tau[:n])
    return Prepared(learner, data.duration / 2, {"toy_samples": n})


def _toy_claims(groups, exp):
    g = next(g for g in groups.values() if g.init == "toy-half")
    return [claim("the toy learns", "-", f"{g.errors[0, -1]:.4f}", "reproduced")]


@pytest.fixture
def toys():
    LEARNERS.add("toy-ridge", LearnerEntry(lambda spec, traj: RidgeOnline(), "ridge"))
    INITS.add(
        "toy-half",
        Initialisation(_half_babbling, "half babbling", needs=(TARGET_BABBLING,)),
    )
    MAPS.add("toy-pa", MapEntry(lambda d, seed: PCAProcrustes(latent_dim=d), "toyPA"))
    EXPERIMENTS.add(
        "T1",
        Experiment(
            name="T1",
            title="toy: planar2 from the youbot",
            pairs=(("youbot", "planar2"),),
            stars=("1", "2"),
            inits=("scratch", "toy-half", "transfer-toy-pa"),
            latent_dims=(5,),
            planar=True,
            claims=_toy_claims,
        ),
    )
    yield
    for registry, name in ((LEARNERS, "toy-ridge"), (INITS, "toy-half"), (MAPS, "toy-pa")):
        registry.remove(name)
    EXPERIMENTS.remove("T1")


def test_toy_learner_init_map_and_experiment_run_and_report(toys, tmp_path):
    (exp,) = get_experiments(["T1"])
    specs = exp.runs((0,), n_trials=5, n_source_trials=5, learner="toy-ridge")
    assert {s.init for s in specs} == {"scratch", "toy-half", "transfer-toy-pa"}
    records = run_grid(tmp_path / "store", specs, progress=False)
    half = next(r for r in records if r["spec"]["init"] == "toy-half")
    assert half["learner"]["class"] == "RidgeOnline" and half["toy_samples"] > 0
    assert half["babbling_time"] == pytest.approx(7.2)  # half of 2 x 12 lines x 0.6 s
    out = tmp_path / "report"
    path = write_report(
        Store(tmp_path / "store"), [exp], records, str(out), command="test", wall_time=0.0,
        seeds=(0,),
    )  # fmt: skip
    text = open(path).read()
    assert "## T1: toy: planar2 from the youbot" in text
    assert "half babbling" in text and "transfer-toyPA" in text  # labels from the registries
    summary = json.loads((out / "summary.json").read_text())
    assert summary["claims"][0]["claim"] == "the toy learns"
    assert {r["init"] for r in summary["T1"]} == {"scratch", "toy-half", "transfer-toy-pa"}
    assert os.path.exists(out / "T1_star1_learning.png")


def test_registries_refuse_duplicates_and_list_names_on_unknown(toys):
    from interrobot.exceptions import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="already registered"):
        LEARNERS.add("toy-ridge", LEARNERS.get("lwpr"))
    with pytest.raises(InvalidParameterError, match="valid initialisations are: .*transfer-toy-pa"):
        INITS.get("nope")
    assert "transfer-toy-pa" in INITS.names()


def test_cli_choices_come_from_the_registries(toys, capsys):
    from interrobot.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["transfer", "--help"])
    help_text = capsys.readouterr().out
    assert "toy-pa" in help_text
    with pytest.raises(SystemExit):
        build_parser().parse_args(["learn", "--help"])
    assert "toy-ridge" in capsys.readouterr().out
