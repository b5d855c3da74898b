"""What a learner is, and the registry of the package's learners.

A learner is a regressor of inverse dynamics τ = D(q, q̇, q̈) that follows scikit-learn's
estimator contract (:class:`Learner`). Each learner module defines its estimator and a factory
that builds it for a robot and a task; one :data:`LEARNERS` entry (in ``learners/__init__.py``)
makes it available to ``RunSpec``, the runner and every command's ``--learner``.
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from interrobot.registry import Registry
from interrobot.robots.spec import RobotSpec
from interrobot.storage import atomic_path
from interrobot.trajectories import JointTrajectory


@runtime_checkable
class Learner(Protocol):
    """The learner contract (scikit-learn's, plus optional fast single-sample paths).

    Inputs are rows x = (q, q̇, q̈) of 3·DoF columns, outputs τ of DoF columns. Optional methods,
    used when present: ``predict_one(x) -> (n_out,)`` and ``update_one(x, y)`` (the control loop's
    hot path, one call per 10 ms period), ``save(path)`` and a classmethod ``load(path)``.
    """

    def partial_fit(self, X: Any, y: Any) -> Any: ...

    def predict(self, X: Any) -> Any: ...

    def get_params(self, deep: bool = True) -> dict: ...


@dataclass(frozen=True)
class LearnerEntry:
    """A registered learner.

    factory: ``(robot spec, desired trajectory) -> learner`` with the learner's default settings
        for that robot and task.
    label: Short name for figures and tables.
    file_name: File a trained learner is saved to by ``learn``/``transfer`` (``.npz`` when the
        learner has its own ``save``/``load``, else a pickle).
    description: One line for ``--help``.
    """

    factory: Callable[[RobotSpec, JointTrajectory], Learner]
    label: str
    file_name: str = "learner.pkl"
    description: str = ""


LEARNERS: Registry[LearnerEntry] = Registry("learner")


def make_learner(robot: str | RobotSpec, traj: JointTrajectory, kind: str = "lwpr") -> Learner:
    """The registered learner ``kind`` with its default settings for ``robot`` and ``traj``."""
    from interrobot.robots import get_spec

    spec = get_spec(robot) if isinstance(robot, str) else robot
    return LEARNERS.get(kind).factory(spec, traj)


def norm_in_for(traj: JointTrajectory) -> np.ndarray:
    """Input scaling: the range of each input (q, q̇, q̈) over the desired trajectory.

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


def save_learner(learner: Learner, path: str | os.PathLike) -> None:
    """Save with the learner's own ``save`` (a documented format), else pickle it; atomically."""
    if hasattr(learner, "save"):
        learner.save(path)
        return
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump(learner, f)


def n_receptive_fields(learner: Learner) -> list[int] | None:
    """Receptive fields per output of a local learner (LWPR), else None."""
    n = getattr(learner, "n_receptive_fields_", None)
    return None if n is None else [int(v) for v in np.atleast_1d(n)]
