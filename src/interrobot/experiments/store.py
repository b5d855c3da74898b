"""Results on disk: the pieces runs share and every finished run, written atomically.

A :class:`Store` keeps each robot's babbling for a seed, each scratch run's experience (the
samples a transfer run maps), each run's first-trial log and each finished run's record. A rerun
reuses them, and an interrupted one loses nothing finished: every file is written to a temporary
name and renamed into place, the run record last (its presence means "finished").
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from interrobot.control import TrialLog
from interrobot.learning import BabblingData, babble, babbling_lines
from interrobot.robots import load_robot, robot_key
from interrobot.scenarios import star_key, star_spec
from interrobot.storage import read_json, save_npz_atomic

if TYPE_CHECKING:
    from interrobot.experiments.runs import RunSpec

#: Babbling lines per star (0.6 s each): 2 × 12 × 0.6 s = 14.4 s, 1440 samples per robot.
BABBLE_LINES = 12
LINE_TIME = 0.6


class Store:
    """Results on disk under ``root``: pieces in ``cache/``, finished runs in ``runs/``, first-trial
    logs in ``logs/``."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = os.fspath(root)
        for sub in ("cache", "runs", "logs"):
            os.makedirs(os.path.join(self.root, sub), exist_ok=True)

    def path(self, *parts: str) -> str:
        return os.path.join(self.root, *parts)

    # -- babbling -------------------------------------------------------------------------
    def babbling_path(self, robot: str, seed: int, planar: bool = False) -> str:
        name = robot_key(robot)  # a card: its name and content hash
        return self.path("cache", f"babble_{'planar_' if planar else ''}{name}_seed{seed}.npz")

    def babbling(self, robot: str, seed: int, planar: bool = False) -> BabblingData:
        """Motor babbling of ``robot`` near both stars. The lines depend on the seed only, drawn
        in star coordinates, so two robots with the same seed babble corresponding lines: their
        samples with equal index are the correspondences (kinematic retargeting)."""
        path = self.babbling_path(robot, seed, planar)
        if os.path.exists(path):
            return BabblingData.load(path)
        rng = np.random.default_rng([seed, 0xBABB1E])
        stars = [star_spec(robot, star_key(robot, s, planar)) for s in ("1", "2")]
        lines = babbling_lines(stars, rng, n_lines=BABBLE_LINES, planar=planar)
        data = babble(load_robot(robot), stars, lines, line_time=LINE_TIME)
        data.save(path)
        return data

    # -- runs -----------------------------------------------------------------------------
    def result_path(self, spec: RunSpec) -> str:
        return self.path("runs", spec.key + ".json")

    def has(self, spec: RunSpec) -> bool:
        return os.path.exists(self.result_path(spec))

    def load(self, spec: RunSpec) -> dict:
        return read_json(self.result_path(spec))

    def experience_path(self, spec: RunSpec) -> str:
        return self.path("cache", "experience_" + spec.key + ".npz")

    def save_experience(self, spec: RunSpec, X: np.ndarray, tau: np.ndarray) -> None:
        save_npz_atomic(self.experience_path(spec), X=X, tau=tau)

    def experience(self, spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
        """All samples of a finished scratch run (the source's shareable experience); the run is
        done first if it is not in the store."""
        path = self.experience_path(spec)
        if not os.path.exists(path):
            from interrobot.experiments.runs import run

            run(self, spec)
        with np.load(path) as f:
            return f["X"], f["tau"]

    def first_log_path(self, spec: RunSpec) -> str:
        return self.path("logs", spec.key + "_first.npz")

    def first_log(self, spec: RunSpec) -> TrialLog:
        return TrialLog.load(self.first_log_path(spec))
