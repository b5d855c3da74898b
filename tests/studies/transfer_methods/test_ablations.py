"""Issue 15's ablations of the paper's transfer (diagnostics, experiment E6-ablate): what each
one trains the learner on, and that it is registered as a diagnostic, never as a method."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from interrobot.analysis.experiment import EXPERIMENTS, get_experiments
from interrobot.engine.inits import INITS, TransferSettings, transferred_samples
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.robots import load_robot
from interrobot.trajectories import states_from_positions

from ...small_transfer import SMALL

ABLATIONS = ("ablate-true-torques", "ablate-derived-velocities")


class _Capture:
    """A learner that keeps what it is pre-trained on."""

    def partial_fit(self, X, y):
        self.X, self.y = np.array(X), np.array(y)
        return self


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A store holding the tiny case's source scratch run (the experience transfer maps)."""
    store = Store(tmp_path_factory.mktemp("ablations"))
    run(store, RunSpec(init="transfer-pa", **SMALL).source_scratch())
    return store


@pytest.fixture(scope="module")
def paper(store):
    """The paper's transferred samples of the tiny case (PA map, all source trials)."""
    return transferred_samples(store, RunSpec(init="transfer-pa", **SMALL))


def _prepare(store, init):
    learner = _Capture()
    prepared = INITS.get(init).prepare(store, RunSpec(init=init, **SMALL), learner)
    return learner, prepared


def test_true_torques_label_the_mapped_states_by_the_targets_mj_inverse(store, paper):
    X_pa, tau_pa, _ = paper
    learner, prepared = _prepare(store, "ablate-true-torques")
    np.testing.assert_array_equal(learner.X, X_pa)  # the same mapped states
    robot = load_robot("planar2")
    data, n = mujoco.MjData(robot.model), robot.n_dof
    for i in np.linspace(0, len(X_pa) - 1, 25).astype(int):  # mj_inverse called here directly
        data.qpos[:], data.qvel[:], data.qacc[:] = X_pa[i, :n], X_pa[i, n : 2 * n], X_pa[i, 2 * n :]
        mujoco.mj_inverse(robot.model, data)
        np.testing.assert_allclose(learner.y[i], data.qfrc_inverse, rtol=1e-10, atol=1e-12)
    assert not np.allclose(learner.y, tau_pa)  # the labels did change
    assert prepared.babbling_time == pytest.approx(store.babbling("planar2", 0, True).duration)
    assert prepared.stats["ablation_replaced_nmse"] > 0


def test_derived_velocities_are_the_finite_differences_of_the_mapped_q(store, paper):
    X_pa, tau_pa, stats = paper
    learner, prepared = _prepare(store, "ablate-derived-velocities")
    n, dt, per = 2, load_robot("planar2").control_dt, stats["n_transferred"] // 5
    for k in range(5):  # trial by trial: no difference across two trials
        q = X_pa[k * per : (k + 1) * per, :n]
        qd = np.empty_like(q)
        qd[1:-1] = (q[2:] - q[:-2]) / (2 * dt)
        qd[0], qd[-1] = (q[1] - q[0]) / dt, (q[-1] - q[-2]) / dt
        rows = slice(k * (per - 1), (k + 1) * (per - 1))
        np.testing.assert_allclose(learner.X[rows, :n], q[:-1])
        np.testing.assert_allclose(learner.X[rows, n : 2 * n], qd[:-1], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(learner.X[rows, 2 * n :], np.diff(qd, axis=0) / dt, atol=1e-6)
        np.testing.assert_array_equal(learner.y[rows], tau_pa[k * per : (k + 1) * per - 1])
    assert prepared.stats["n_transferred"] == 5 * (per - 1)


def test_states_from_positions_recover_a_measured_trial(store):
    # On the source's own measured trial, q̇ from q alone is close to the measured q̇.
    youbot = dict(target="youbot", star="1", n_trials=5, n_source_trials=5, planar=True)
    scratch = RunSpec(init="scratch", **youbot).scratch()
    run(store, scratch)
    X, _ = store.experience(scratch)
    per, n = len(X) // 5, X.shape[1] // 3
    q, qd, qdd = states_from_positions(X[:per, :n], 0.01)
    from interrobot.transfer import normalised_mse

    assert normalised_mse(X[: per - 1, n : 2 * n], qd).mean() < 0.01
    assert normalised_mse(X[: per - 1, 2 * n :], qdd).mean() < 0.2
    with pytest.raises(InvalidInputError, match="N >= 3"):
        states_from_positions(np.zeros((2, 3)), 0.01)


def test_ablations_are_diagnostics_in_e6_ablate_only():
    exp = EXPERIMENTS.get("E6-ablate")
    assert not exp.in_default and exp not in get_experiments([])
    assert set(exp.inits) == {"scratch", "random", "transfer-pa", "transfer-pa-last5", *ABLATIONS}
    assert exp.pairs == (("pincher", "youbot"), ("youbot", "pincher")) and exp.latent_dims == (16,)
    assert INITS.get("transfer-pa-last5").settings() == TransferSettings(map="pa", last=5)
    for name in ABLATIONS:
        entry = INITS.get(name)
        assert entry.diagnostic and entry.needs_source and entry.settings().map == "pa"
    for name in ("E6-select", "E6-select-babble", "E6", "E6b"):  # no diagnostic in methods'
        assert not any(INITS.get(i).diagnostic for i in EXPERIMENTS.get(name).inits)
    from interrobot.studies.transfer_methods import e6

    with pytest.raises(InvalidParameterError, match="diagnostics, not methods"):
        e6._add("T-bad", "t", e6.E1_PAIRS, ("ablate-true-torques",), 16, "")


def test_cli_help_lists_the_experiment_and_offers_no_diagnostic_as_a_method(capsys):
    from interrobot.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["reproduce", "--help"])
    assert "E6-ablate" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        build_parser().parse_args(["transfer", "--help"])
    text = capsys.readouterr().out
    assert "transfer-pa-last5" in text and "ablate-" not in text
    with pytest.raises(SystemExit):
        build_parser().parse_args(["transfer", "--source", "pincher", "--target", "youbot",
                                   "--method", "ablate-true-torques"])  # fmt: skip
