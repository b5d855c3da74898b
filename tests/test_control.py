"""The tracking loop, its logs and metrics."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.control import FeedForward, OracleFeedForward, TrialLog, run_trial
from interrobot.trajectories import joint_trajectory, star_path


@pytest.fixture
def traj(two_link, two_link_star):
    return joint_trajectory(two_link, star_path(two_link_star))


class Recorder(FeedForward):
    """Records what the loop asks for and shows it; predicts the oracle."""

    def __init__(self, robot):
        self.robot, self.queries, self.samples = robot, [], []

    def predict(self, q, qd, qdd):
        self.queries.append((q.copy(), qd.copy(), qdd.copy()))
        return self.robot.inverse_dynamics(q, qd, qdd)

    def update(self, q, qd, qdd, tau):
        self.samples.append((q, qd, qdd, tau))


def test_oracle_feedforward_is_mj_inverse_of_the_desired_state(two_link, traj):
    rec = Recorder(two_link)
    log, _ = run_trial(two_link, traj, rec)
    for k in (0, 100, 500):
        q, qd, qdd = rec.queries[k]
        np.testing.assert_array_equal(q, traj.q[k])
        np.testing.assert_array_equal(qd, traj.qd[k])
        np.testing.assert_allclose(qdd, traj.qdd_mean[k])
        np.testing.assert_allclose(log.tau_ff[k], two_link.inverse_dynamics(q, qd, qdd))
    assert len(rec.samples) == traj.n_steps
    X, y = log.samples()
    np.testing.assert_allclose(X[7], np.concatenate(rec.samples[7][:3]))
    np.testing.assert_allclose(y[7], rec.samples[7][3])


def test_oracle_tracks_much_better_than_pid_only(two_link, traj):
    _, pid = run_trial(two_link, traj)
    _, oracle = run_trial(two_link, traj, OracleFeedForward(two_link))
    assert oracle.ee_rms * 5 < pid.ee_rms
    assert not pid.diverged and not oracle.diverged


def test_same_inputs_give_identical_logs(two_link, traj, tmp_path):
    a, _ = run_trial(two_link, traj, OracleFeedForward(two_link))
    b, _ = run_trial(two_link, traj, OracleFeedForward(two_link))
    a.save(tmp_path / "a.npz")
    loaded = TrialLog.load(tmp_path / "a.npz")
    for name in ("q", "qd", "qdd", "tau", "x_ee"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(getattr(a, name), getattr(loaded, name))
    assert list(tmp_path.iterdir()) == [tmp_path / "a.npz"]  # no temporary file left


def test_metrics_follow_their_definitions(two_link, traj):
    log, m = run_trial(two_link, traj)
    err = np.linalg.norm(log.x_ee[1:] - log.x_d[1:], axis=1)
    assert m.ee_rms == pytest.approx(np.sqrt(np.mean(err**2)))
    assert m.peak_torque_ratio == pytest.approx(np.max(np.abs(log.tau) / 40.0))
    x = np.array([two_link.fk(q) for q in log.q])
    np.testing.assert_allclose(log.x_ee, x)


class NaNFeedForward(FeedForward):
    def predict(self, q, qd, qdd):
        return np.full_like(q, np.nan)


def test_nonfinite_feedforward_is_counted_not_applied(two_link, traj):
    log, m = run_trial(two_link, traj, NaNFeedForward())
    assert m.ff_nonfinite == traj.n_steps and not m.diverged
    assert np.all(np.isfinite(log.q))


class HugeFeedForward(FeedForward):
    def predict(self, q, qd, qdd):
        return np.full_like(q, 1e308)  # finite, though their sum is not


def test_a_huge_finite_feedforward_is_clipped_not_counted_as_nonfinite(two_link, traj):
    log, m = run_trial(two_link, traj, HugeFeedForward())
    assert m.ff_nonfinite == 0 and np.all(log.tau_ff == 1e308)
    assert np.all(np.abs(log.tau) <= 40.0 + 1e-9)  # the motor's limit


def test_divergence_ends_the_trial_and_keeps_what_was_done(two_link, traj, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder

    class Blowup(FeedForward):
        k = 0

        def predict(self, q, qd, qdd):
            self.k += 1
            if self.k == 50:
                two_link.model.opt.timestep = 50.0
            return np.zeros(2)

    log, m = run_trial(two_link, traj, Blowup())
    assert m.diverged and log.n_done == 49 and "diverged" in log.message
    assert np.isfinite(m.ee_rms)
    X, y = log.samples()
    assert len(X) == 49 and np.all(np.isfinite(X))
