"""Task-space paths (stars, babbling lines) and the joint trajectories that track them.

A path is sampled at the control rate (100 Hz). Every straight segment follows a minimum-jerk
profile, so the path is at rest at both ends of each segment. Joint trajectories come from IK at
every sample (seeded by the previous one, for continuity), then a clamped cubic spline through the
joint positions gives velocities and accelerations that are mutually consistent, and the PID
set-points between control samples.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from interrobot.exceptions import (
    InvalidInputError,
    InvalidParameterError,
    UnreachableTargetError,
    VelocityLimitError,
    VelocityLimitWarning,
)


@dataclass(frozen=True)
class StarSpec:
    """A 'star' task: 7 straight rays from a centre, in a plane, tracked out and back.

    center: Star centre in the robot's base frame [m], shape (3,).
    rotation: Rotation matrix whose first two columns span the star's plane (its third column is
        the plane normal), shape (3, 3).
    ray_length: Length of every ray [m].
    half_ray_time: Duration of one half ray (out, or back) [s].
    n_rays: Number of rays, 2*pi*k/n_rays apart.
    first_angle: Angle of the first ray in the plane [rad].
    """

    center: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]
    ray_length: float
    half_ray_time: float = 0.6
    n_rays: int = 7
    first_angle: float = 0.0

    @property
    def center_array(self) -> np.ndarray:
        return np.asarray(self.center, dtype=float)

    @property
    def rotation_matrix(self) -> np.ndarray:
        return np.asarray(self.rotation, dtype=float)



def minimum_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk profile p(s) = 10s³ - 15s⁴ + 6s⁵ and its first two derivatives in s."""
    s = np.asarray(s, dtype=float)
    p = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    dp = 30.0 * s**2 * (1.0 - s) ** 2
    ddp = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return p, dp, ddp


@dataclass
class TaskPath:
    """A sampled end-effector path.

    t: Sample times [s], shape (N+1,).
    x, xd, xdd: Position [m], velocity [m/s] and acceleration [m/s²], shape (N+1, 3).
    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def straight_segments(waypoints: np.ndarray, segment_time: float, dt: float = 0.01) -> TaskPath:
    """Minimum-jerk straight lines between consecutive waypoints, each lasting segment_time [s]."""
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[0] < 2 or waypoints.shape[1] != 3:
        raise InvalidParameterError(f"waypoints must have shape (k >= 2, 3), got {waypoints.shape}")
    steps = segment_time / dt
    n_seg = int(round(steps))
    if n_seg < 2 or abs(steps - n_seg) > 1e-6:
        raise InvalidParameterError(
            f"segment_time={segment_time} s must be a whole multiple (>= 2) of dt={dt} s"
        )
    s = np.arange(n_seg) / n_seg  # one segment, without its end point
    p, dp, ddp = minimum_jerk(s)
    xs, xds, xdds = [], [], []
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        delta = b - a
        xs.append(a + p[:, None] * delta)
        xds.append(dp[:, None] * delta / segment_time)
        xdds.append(ddp[:, None] * delta / segment_time**2)
    xs.append(waypoints[-1:])
    xds.append(np.zeros((1, 3)))
    xdds.append(np.zeros((1, 3)))
    x = np.concatenate(xs)
    t = np.arange(len(x)) * dt
    return TaskPath(t=t, x=x, xd=np.concatenate(xds), xdd=np.concatenate(xdds))


def star_waypoints(star: StarSpec) -> np.ndarray:
    """Centre, tip of ray 1, centre, tip of ray 2, ... centre: shape (2·n_rays + 1, 3)."""
    c = star.center_array
    R = star.rotation_matrix
    angles = star.first_angle + 2.0 * np.pi * np.arange(star.n_rays) / star.n_rays
    tips = c + star.ray_length * (
        np.cos(angles)[:, None] * R[:, 0] + np.sin(angles)[:, None] * R[:, 1]
    )
    points = [c]
    for tip in tips:
        points += [tip, c]
    return np.array(points)


def star_path(star: StarSpec, dt: float = 0.01) -> TaskPath:
    """The star task: every ray out and back with a minimum-jerk profile (8.4 s by default)."""
    return straight_segments(star_waypoints(star), star.half_ray_time, dt)


def babbling_waypoints(
    star: StarSpec,
    n_lines: int,
    rng: np.random.Generator,
    *,
    radius: float | None = None,
    max_length: float | None = None,
    planar: bool = False,
) -> np.ndarray:
    """Random chained straight lines near a star, in the star's own frame scaled to unit ray.

    Each line starts where the previous one ended, has a random direction and a random length
    up to ``max_length`` (default: one ray length), and ends within ``radius`` (default: one ray
    length) of the centre. With ``planar`` the lines stay in the star's plane.

    Returns:
        Waypoints in star coordinates, in units of ray length, shape (n_lines + 1, 3): map them
        into a robot's frame with :func:`star_frame_to_world`. Drawing them in a robot-neutral
        frame is what lets two robots track "the same" lines (kinematic retargeting).
    """
    if n_lines < 1:
        raise InvalidParameterError(f"n_lines must be >= 1, got {n_lines}")
    radius = 1.0 if radius is None else radius / star.ray_length
    max_length = 1.0 if max_length is None else max_length / star.ray_length
    dims = 2 if planar else 3
    points = [np.zeros(3)]
    for _ in range(n_lines):
        for _attempt in range(1000):
            direction = np.zeros(3)
            direction[:dims] = rng.normal(size=dims)
            direction /= np.linalg.norm(direction)
            end = points[-1] + rng.uniform(0.2, 1.0) * max_length * direction
            if np.linalg.norm(end) <= radius:
                break
        points.append(end)
    return np.array(points)


def star_frame_to_world(star: StarSpec, points: np.ndarray) -> np.ndarray:
    """Map points from a star's frame (units of ray length) into the robot's base frame."""
    return star.center_array + star.ray_length * points @ star.rotation_matrix.T


def period_rate(x: np.ndarray, dt: float) -> np.ndarray:
    """Mean rate of change of ``x`` over each control period, Δx / dt, shape (N-1, ...): how a
    measured sample's q̈ is defined (the change of q̇ over the period, ``Robot.step``)."""
    return np.diff(x, axis=0) / dt


def states_from_positions(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈) of a sampled joint path from its positions alone, with the meaning of a
    measured sample: q̇ at the sample time (central differences, one-sided at the ends) and q̈
    the mean acceleration over the period (:func:`period_rate` of q̇). The last sample has no
    q̈, so each array has N-1 rows. One path only: differences across two trials are meaningless.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or len(q) < 3:
        raise InvalidInputError(f"q must be (N, n) with N >= 3 samples, got shape {q.shape}")
    qd = np.gradient(q, dt, axis=0)
    return q[:-1], qd[:-1], period_rate(qd, dt)


@dataclass
class JointTrajectory:
    """A joint-space trajectory sampled at the control rate, with its spline for set-points.

    t: Sample times [s], shape (N+1,).
    q, qd, qdd: Desired joint positions [rad], velocities [rad/s], accelerations [rad/s²],
        shape (N+1, n).
    x: The task-space path it tracks [m], shape (N+1, 3).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    x: np.ndarray
    spline: CubicSpline = field(repr=False)

    @property
    def n_steps(self) -> int:
        """Number of control periods (N)."""
        return len(self.t) - 1

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def qdd_mean(self) -> np.ndarray:
        """Mean desired acceleration over each control period, Δq̇_d / dt, shape (N, n).

        This is the acceleration a measured training sample carries (the change of velocity
        over the period), so the feed-forward is queried with the same quantity.
        """
        return period_rate(self.qd, self.t[1] - self.t[0])

    def setpoints(self, n_substeps: int) -> tuple[np.ndarray, np.ndarray]:
        """PID set-points at every physics step: q and q̇, each of shape (N, n_substeps, n)."""
        dt = self.t[1] - self.t[0]
        fine = self.t[0] + np.arange(self.n_steps * n_substeps) * (dt / n_substeps)
        shape = (self.n_steps, n_substeps, self.q.shape[1])
        return self.spline(fine).reshape(shape), self.spline(fine, 1).reshape(shape)


def joint_trajectory(robot, path: TaskPath, *, q0: np.ndarray | None = None) -> JointTrajectory:
    """Track a task-space path in joint space: IK at every sample, then a clamped cubic spline.

    Raises:
        UnreachableTargetError: A point of the path is out of reach, or the joint trajectory
            leaves the joint limits.
    """
    q = np.empty((len(path.t), robot.n_dof))
    seed = robot.home if q0 is None else q0
    if getattr(robot, "posture_weight", 0.0) > 0 and len(path.x):
        seed = _posture_start(robot, path.x[0], robot.ik(path.x[0], seed))
    for k, x in enumerate(path.x):
        q[k] = seed = robot.ik(x, seed)
    spline = CubicSpline(path.t, q, axis=0, bc_type="clamped")
    qd = spline(path.t, 1)
    qdd = spline(path.t, 2)
    fine = spline(np.linspace(path.t[0], path.t[-1], 4 * len(path.t)))
    outside = (fine < robot.q_lower - 1e-9) | (fine > robot.q_upper + 1e-9)
    if outside.any():
        j = int(np.flatnonzero(outside.any(axis=0))[0])
        raise UnreachableTargetError(
            f"{robot.name}: the joint trajectory leaves the limits of joint "
            f"{robot.joint_names[j]!r} [{robot.q_lower[j]:.3f}, {robot.q_upper[j]:.3f}] rad"
        )
    return JointTrajectory(t=path.t, q=q, qd=qd, qdd=qdd, x=path.x.copy(), spline=spline)


def _posture_start(robot, x: np.ndarray, q: np.ndarray, max_iter: int = 300) -> np.ndarray:
    """The IK solution for x where the posture term is at rest: null-space steps towards home
    until they vanish. A redundant arm's IK applies the posture term a little at each sample,
    so a path started anywhere else drifts towards it over its first samples (a jerk at the
    start); started here, it does not."""
    w, eye = robot.posture_weight, np.eye(robot.n_dof)
    for _ in range(max_iter):
        J = robot.jacobian(q)
        step = (eye - np.linalg.pinv(J) @ J) @ (w * (robot.home - q))
        if np.linalg.norm(step) < 1e-10:
            break
        q = robot.ik(x, np.clip(q + step, robot.q_lower, robot.q_upper))
    return q


def input_scales(traj: JointTrajectory) -> np.ndarray:
    """The learners' input scales of a task (``learners.norm_in_for``): the range of each input
    (q, q̇, q̈) over the desired trajectory, shape (3n,).

    The task is known before learning, so its range is the "expected range of each input" that
    the LWPR documentation advises. Inputs that barely move (a joint a planar task leaves still)
    get a tenth of their group's mean range instead, so they are not blown up.
    """
    X = np.hstack([traj.q[:-1], traj.qd[:-1], traj.qdd_mean])
    span = X.max(axis=0) - X.min(axis=0)
    n = traj.q.shape[1]
    out = np.empty_like(span)
    for g in range(3):
        s = span[g * n : (g + 1) * n]
        out[g * n : (g + 1) * n] = np.maximum(s, 0.1 * s.mean() + 1e-9)
    return out


def peak_speeds(traj: JointTrajectory) -> tuple[np.ndarray, np.ndarray]:
    """Peak desired |q̇| per joint [rad/s] and when it occurs [s], each (n,), from the spline
    sampled at 4x the control rate (a peak between control samples counts too)."""
    fine = np.linspace(traj.t[0], traj.t[-1], 4 * len(traj.t))
    speed = np.abs(traj.spline(fine, 1))
    k = speed.argmax(axis=0)
    return speed[k, np.arange(speed.shape[1])], fine[k]


def check_speed(robot, traj: JointTrajectory, *, what: str = "trajectory", strict: bool = False):
    """Report a desired trajectory that exceeds the robot's joint velocity limits, before a run.

    Args:
        robot: A :class:`~interrobot.robots.robot.Robot` (its ``velocity_limits``, inf = none).
        traj: The desired joint trajectory.
        what: Names the trajectory in the message, e.g. "youbot star p1".
        strict: Raise instead of warning.

    Returns:
        (peak, limit) per joint [rad/s].

    Warns:
        VelocityLimitWarning: one line naming the joint, the peak speed, the limit and the time.

    Raises:
        VelocityLimitError: with ``strict``, instead of the warning.
    """


    peak, when = peak_speeds(traj)
    limits = np.asarray(robot.velocity_limits, dtype=float)
    over = np.flatnonzero(peak > limits)
    if over.size:
        j = int(over[np.argmax(peak[over] / limits[over])])
        names = getattr(robot, "joint_names", None) or [f"#{i}" for i in range(len(peak))]
        others = f" (and {over.size - 1} more joint(s))" if over.size > 1 else ""
        msg = (
            f"{what}: the desired speed of joint {names[j]} reaches {peak[j]:.3g} rad/s at "
            f"t={when[j]:.2f} s, above its velocity limit {limits[j]:.3g} rad/s{others}"
        )
        if strict:
            raise VelocityLimitError(msg)
        warnings.warn(msg, VelocityLimitWarning, stacklevel=2)
    return peak, limits
