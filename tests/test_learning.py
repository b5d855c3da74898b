"""The online learning loop and motor babbling, on the inline two-link arm."""

from __future__ import annotations

import numpy as np

from interrobot.learners.rff import ISSGPR
from interrobot.learning import LearnerFeedForward, babble, babbling_lines, learn_online, pretrain
from interrobot.trajectories import joint_trajectory, star_path


def _learner():
    # inputs (q, q̇, q̈) of the two-link arm, scaled to about unit range
    # min_length_scale: these scales are not the task ranges; ℓ >= 2 of them generalises
    return ISSGPR(
        n_features=100, length_scale=2.0, noise_var=1e-4, min_length_scale=2.0,
        norm_in=[1, 1, 2, 2, 20, 20],
    )


def test_error_falls_over_trials_and_experience_is_kept(two_link, two_link_star):
    traj = joint_trajectory(two_link, star_path(two_link_star))
    result = learn_online(two_link, traj, _learner(), 4)
    e = result.errors
    assert len(result.records) == 4 and not any(r.diverged for r in result.records)
    assert e[-1] < 0.3 * e[0], e
    assert result.experience_X.shape == (4 * traj.n_steps, 6)
    assert result.experience_y.shape == (4 * traj.n_steps, 2)


def test_same_inputs_give_identical_metrics(two_link, two_link_star):
    traj = joint_trajectory(two_link, star_path(two_link_star))
    a = learn_online(two_link, traj, _learner(), 2)
    b = learn_online(two_link, traj, _learner(), 2)
    np.testing.assert_array_equal(a.errors, b.errors)
    np.testing.assert_array_equal(a.experience_y, b.experience_y)


def test_unfitted_learner_gives_pid_only(two_link):
    ff = LearnerFeedForward(_learner())
    np.testing.assert_array_equal(ff.predict(np.ones(2), np.ones(2), np.ones(2)), np.zeros(2))


def test_babbling_is_seeded_and_pretraining_helps(two_link, two_link_star):
    lines = babbling_lines([two_link_star], np.random.default_rng(3), n_lines=6, planar=True)
    again = babbling_lines([two_link_star], np.random.default_rng(3), n_lines=6, planar=True)
    np.testing.assert_array_equal(lines[0], again[0])
    data = babble(two_link, [two_link_star], lines)
    assert data.X.shape == (6 * 60, 6) and data.full().shape == (360, 8)
    assert data.duration == 3.6
    traj = joint_trajectory(two_link, star_path(two_link_star))
    scratch = learn_online(two_link, traj, _learner(), 1)
    warm = learn_online(two_link, traj, pretrain(_learner(), data.X, data.tau), 1)
    assert warm.errors[0] < scratch.errors[0]


class _BrokenLearner:
    """Predicts NaN once it has seen data: the loop must record it and go on."""

    def partial_fit(self, X, y):
        self.seen_ = True
        return self

    def predict(self, X):
        return np.full((len(X), 2), np.nan)


def test_nonfinite_predictions_are_recorded_and_learning_goes_on(two_link, two_link_star):
    traj = joint_trajectory(two_link, star_path(two_link_star))
    result = learn_online(two_link, traj, _BrokenLearner(), 2)
    assert [r.ff_nonfinite for r in result.records] == [traj.n_steps - 1, traj.n_steps]
    assert not any(r.diverged for r in result.records)
    assert np.all(np.isfinite(result.errors))
