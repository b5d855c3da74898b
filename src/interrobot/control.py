"""The tracking loop: PID feedback plus a pluggable feed-forward, and the metrics of a trial.

Per control period k the feed-forward is evaluated at the desired sample: (q_d, q̇_d)(t_k) and
the mean desired acceleration over the period, the same quantities a measured sample carries;
the robot runs one period with the PID at the physics rate, and the feed-forward is shown the
measured sample (q, q̇, mean q̈, mean τ) so that a learner can update itself (paper, section III).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from interrobot.exceptions import CorruptFileError, InvalidInputError, SimulationDivergedError
from interrobot.storage import load_npz_checked, save_npz_atomic
from interrobot.trajectories import JointTrajectory

if TYPE_CHECKING:
    from interrobot.robots.robot import StepResult


class FeedForward:
    """Interface of a feed-forward torque model. The default is no feed-forward (PID only)."""

    name = "none"

    def predict(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Feed-forward torque [N·m] at a desired state, shape (n,)."""
        return np.zeros_like(q)

    def update(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray) -> None:
        """Observe one measured sample (a learner trains on it)."""

    def update_predict(self, q, qd, qdd, tau, q_next, qd_next, qdd_next) -> np.ndarray:
        """``update(q, qd, qdd, tau)`` then ``predict(q_next, qd_next, qdd_next)``: the end of
        one control period and the feed-forward of the next (a learner may fuse the two)."""
        self.update(q, qd, qdd, tau)
        return self.predict(q_next, qd_next, qdd_next)


class OracleFeedForward(FeedForward):
    """The inverse dynamics (``mj_inverse``) of ``robot``'s model: of the simulated arm itself
    (``oracle``, the best a learner could do), or of the model the user has (``nominal``, where
    the simulated arm differs from it: ``interrobot.realism``)."""

    name = "oracle"

    def __init__(self, robot, name: str = "oracle") -> None:
        self.robot = robot
        self.name = name

    def predict(self, q, qd, qdd):
        return self.robot.inverse_dynamics(q, qd, qdd)


@dataclass
class TrialMetrics:
    """Tracking quality and safety of one trial.

    ee_rms: RMS end-effector position error ‖x_ee − x_d‖ over the trial [m].
    joint_rms: RMS joint position error over the trial and the joints [rad].
    peak_torque_ratio: Largest |τ| / torque limit over the trial (1 = at the limit).
    time_at_limit: Time during which some joint's mean torque was at its limit [s].
    diverged: Whether the simulation diverged (the errors then cover the part before).
    ff_nonfinite: Control periods in which the feed-forward was not finite (replaced by 0).
    """

    ee_rms: float
    joint_rms: float
    peak_torque_ratio: float
    time_at_limit: float
    diverged: bool = False
    ff_nonfinite: int = 0


# Fields a trial log has had since it names its robot; older logs load without them.
_NAMED_SINCE = ("robot", "card_hash")


@dataclass
class TrialLog:
    """Everything recorded in one trial, at the control rate.

    t: Times [s], shape (N+1,). States are at t_k; torques are means over [t_k, t_k+1).
    q_d, qd_d, qdd_d: Desired joint trajectory, shape (N+1, n).
    q, qd: Measured joint state, shape (N+1, n).
    qdd: Mean measured acceleration over each period, shape (N, n).
    tau: Mean applied torque over each period [N·m], shape (N, n).
    tau_ff: Feed-forward torque of each period [N·m], shape (N, n).
    x_d, x_ee: Desired and actual end-effector positions [m], shape (N+1, 3).
    torque_limits: [N·m], shape (n,).
    n_done: Periods completed (N unless the simulation diverged).
    message: Why the trial stopped early, or "".
    robot: Name of the robot that made the trial ("": a log written before logs named it).
    card_hash: Content hash of its robot card ("": a registry robot, or an older log).
    """

    t: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_ff: np.ndarray
    x_d: np.ndarray
    x_ee: np.ndarray
    torque_limits: np.ndarray
    n_done: int
    message: str = ""
    robot: str = ""
    card_hash: str = ""

    @property
    def diverged(self) -> bool:
        return self.n_done < len(self.tau)

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """Training samples of the completed periods: X = (q, q̇, q̈) of shape (m, 3n), τ (m, n)."""
        k = self.n_done
        return np.hstack([self.q[:k], self.qd[:k], self.qdd[:k]]), self.tau[:k].copy()

    def metrics(self, ff_nonfinite: int = 0) -> TrialMetrics:
        k = self.n_done
        if k == 0:
            nan = float("nan")
            return TrialMetrics(nan, nan, nan, 0.0, True, ff_nonfinite)
        dt = float(self.t[1] - self.t[0])
        ee_err = np.linalg.norm(self.x_ee[1 : k + 1] - self.x_d[1 : k + 1], axis=1)
        q_err = self.q[1 : k + 1] - self.q_d[1 : k + 1]
        ratio = np.abs(self.tau[:k]) / self.torque_limits
        return TrialMetrics(
            ee_rms=float(np.sqrt(np.mean(ee_err**2))),
            joint_rms=float(np.sqrt(np.mean(q_err**2))),
            peak_torque_ratio=float(ratio.max()),
            time_at_limit=float(np.count_nonzero((ratio >= 0.999).any(axis=1)) * dt),
            diverged=self.diverged,
            ff_nonfinite=ff_nonfinite,
        )

    def save(self, path: str | os.PathLike, owner: str | None = None) -> None:
        """Write the log as a NumPy ``.npz`` archive, atomically (no half-written file);
        ``owner``: what it belongs to in a store (``storage.save_npz_atomic``)."""
        arrays = {k: np.asarray(v) for k, v in asdict(self).items()}
        save_npz_atomic(path, owner=owner, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike, owner: str | None = None) -> TrialLog:
        """Read a log written by :meth:`save`, verified (CorruptFileError if it does not fit;
        with ``owner``, also if it belongs to another: ``storage.load_npz_checked``)."""

        names = [f.name for f in fields(cls)]
        kw = load_npz_checked(path, [k for k in names if k not in _NAMED_SINCE], owner)
        try:
            kw = {k: kw[k] for k in names if k in kw}
            kw["n_done"] = int(kw["n_done"])
            for k in ("message", *_NAMED_SINCE):
                kw[k] = str(kw.get(k, ""))
            n = len(kw["tau"])
            shapes_ok = all(len(kw[k]) == n + 1 for k in ("t", "q_d", "q", "x_d", "x_ee")) and (
                0 <= kw["n_done"] <= n
            )
        except (TypeError, ValueError):
            shapes_ok = False
        if not shapes_ok:
            raise CorruptFileError(f"{path}: trial-log arrays of inconsistent shape")
        return cls(**kw)


class Trial:
    """One trial in progress, one control period at a time: the tracking loop of
    :func:`run_trial` and the Gymnasium environment (:mod:`interrobot.envs`) step through it.

    Construction puts the robot at rest at the trajectory's start (plus ``start_offset`` [rad],
    clipped to the joint ranges, as :func:`run_trial`'s). :meth:`query` gives the
    desired sample a feed-forward is evaluated at, :meth:`step` runs one period with a
    feed-forward torque, :meth:`log` returns the trial's log so far.
    """

    def __init__(
        self, robot, traj: JointTrajectory, start_offset: np.ndarray | None = None
    ) -> None:
        n = robot.n_dof
        if traj.q.shape[1] != n:
            raise InvalidInputError(
                f"trajectory has {traj.q.shape[1]} joints but {robot.name!r} has {n}"
            )
        self.robot, self.traj = robot, traj
        N = self.n_steps = traj.n_steps
        self._q_set, self._qd_set = traj.setpoints(robot.n_substeps)
        self._qdd_query = traj.qdd_mean
        self.q = np.zeros((N + 1, n))
        self.qd = np.zeros((N + 1, n))
        self.qdd = np.zeros((N, n))
        self.tau = np.zeros((N, n))
        self.tau_ff = np.zeros((N, n))
        self.x_ee = np.zeros((N + 1, 3))
        q0 = traj.q[0] if start_offset is None else np.clip(
            traj.q[0] + start_offset, robot.q_lower, robot.q_upper
        )
        robot.reset(q0, traj.qd[0])
        (self.q[0], self.qd[0]), self.x_ee[0] = robot.measured(), robot.ee_position()
        self.k = 0  # periods done
        self.n_done, self.message, self.nonfinite = N, "", 0
        self.diverged = False

    def query(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The desired sample of period ``k``: (q_d, q̇_d)(t_k) and the mean desired
        acceleration over the period (docs/protocol.md)."""
        return self.traj.q[k], self.traj.qd[k], self._qdd_query[k]

    def step(self, u: np.ndarray) -> StepResult | None:
        """Run the next period with feed-forward ``u`` [N·m] (a non-finite one is replaced by
        zero and counted); the measured sample, or None if the simulation diverged (the trial
        then ends there)."""
        k, n = self.k, self.robot.n_dof
        if not np.isfinite(u).all():  # (the method: np.all's wrapper costs as much again)
            self.nonfinite += 1
            u = np.zeros(n)
        self.tau_ff[k] = u
        robot = self.robot
        try:
            s = robot.step(u, self._q_set[k], self._qd_set[k])
        except SimulationDivergedError as exc:
            self.n_done, self.message, self.diverged = k, str(exc), True
            return None
        self.qdd[k], self.tau[k] = s.qdd, s.tau
        self.q[k + 1], self.qd[k + 1] = robot.measured()
        self.x_ee[k + 1] = robot.ee_position()
        self.k = k + 1
        return s

    def log(self) -> TrialLog:
        """The trial's log: the whole trial once it has ended (``n_done`` periods)."""
        traj, robot = self.traj, self.robot
        return TrialLog(
            t=traj.t.copy(),
            q_d=traj.q.copy(),
            qd_d=traj.qd.copy(),
            qdd_d=traj.qdd.copy(),
            q=self.q.copy(),
            qd=self.qd.copy(),
            qdd=self.qdd.copy(),
            tau=self.tau.copy(),
            tau_ff=self.tau_ff.copy(),
            x_d=traj.x.copy(),
            x_ee=self.x_ee.copy(),
            torque_limits=robot.torque_limits.copy(),
            n_done=self.n_done if self.diverged else self.k,
            message=self.message,
            robot=robot.name,
            card_hash=getattr(robot, "card_hash", None) or "",
        )


def run_trial(
    robot,
    traj: JointTrajectory,
    feedforward: FeedForward | None = None,
    *,
    learn: bool = True,
    start_offset: np.ndarray | None = None,
) -> tuple[TrialLog, TrialMetrics]:
    """Track ``traj`` once from rest at its start, with PID feedback plus ``feedforward``.

    Args:
        robot: A :class:`~interrobot.robots.Robot`.
        traj: The joint trajectory (from :func:`~interrobot.trajectories.joint_trajectory`).
        feedforward: Torque model evaluated at the desired state; ``None`` means PID only.
        learn: Pass each measured sample to ``feedforward.update``.
        start_offset: Start at rest at ``traj.q[0] + start_offset`` [rad] instead (a seeded
            jitter of the start posture, :func:`interrobot.learning.learn_online`), clipped to
            the joint ranges.

    A diverging simulation ends the trial early; the log keeps everything before it and the
    metrics say ``diverged``. A non-finite feed-forward is replaced by zero and counted.
    """
    ff = feedforward if feedforward is not None else FeedForward()
    trial = Trial(robot, traj, start_offset)
    N = trial.n_steps
    # The learner sees predict(0), update(0), predict(1), ...: the feed-forward of period k + 1
    # is asked right after the update with period k's sample, in one call where it can fuse them.
    u = ff.predict(*trial.query(0)) if N else None
    for k in range(N):
        s = trial.step(u)
        if s is None:
            break
        if k + 1 == N:
            if learn:
                ff.update(s.q, s.qd, s.qdd, s.tau)
        elif learn:
            u = ff.update_predict(s.q, s.qd, s.qdd, s.tau, *trial.query(k + 1))
        else:
            u = ff.predict(*trial.query(k + 1))
    log = trial.log()
    return log, log.metrics(trial.nonfinite)


def feedforward_peak(log) -> float:
    """Largest |τ_ff| / torque limit of a trial log (0 for a trial that never stepped)."""
    k = log.n_done
    if k == 0:
        return 0.0
    return float(np.max(np.abs(log.tau_ff[:k]) / log.torque_limits))
