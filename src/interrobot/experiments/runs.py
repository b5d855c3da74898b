"""One learning run of the paper's protocol: a :class:`RunSpec` and :func:`run`.

A run learns a target robot's star over trials from one registered initialisation
(:mod:`interrobot.experiments.inits`) with one registered learner (:mod:`interrobot.learners`).
Runs share pieces through the :class:`~interrobot.experiments.store.Store`: a robot's babbling
for a seed, a robot's scratch run of a star (deterministic: it needs no seed).
"""

from __future__ import annotations

import functools
import json
import os
import re
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Any

from interrobot.exceptions import HealthWarning, InvalidParameterError
from interrobot.experiments.inits import INITS
from interrobot.experiments.store import Store
from interrobot.health import assess
from interrobot.learners import LEARNERS, make_learner, save_learner
from interrobot.learners.base import canonical_learner, n_receptive_fields
from interrobot.learning import LearningResult, learn_online
from interrobot.robots import get_spec, load_robot, robot_key
from interrobot.robots.card import is_card
from interrobot.scenarios import star_key, star_trajectory
from interrobot.storage import json_text, write_record

#: The initialisation every other is compared with: its runs set the convergence threshold.
BASELINE = "scratch"
#: The paper's learner: the report's cells default to it where a grid holds several learners.
PAPER_LEARNER = "lwpr"

__all__ = ["BASELINE", "PAPER_LEARNER", "RunSpec", "Store", "run", "scratch_spec"]


@dataclass(frozen=True)
class RunSpec:
    """What one learning run does.

    target: Robot that learns: a registry name or a robot card's path (made absolute; its name
        and content hash go into the key).
    star: Star number, "1" or "2".
    init: A registered initialisation (``interrobot.experiments.inits.INITS``).
    seed: Seed of everything random in the run (babbling lines, LPA's mixture).
    source: Source robot (initialisations that transfer).
    latent_dim: Latent dimension d of the transfer map (initialisations that transfer).
    n_trials: Online trials.
    n_source_trials: Scratch trials of the source whose samples are transferred.
    planar: Use the 2-D (planar) stars and babbling in the star plane (experiment E3).
    learner: A registered learner (``interrobot.learners.LEARNERS``), or a variant of one with
        some settings changed, ``NAME:param=value,...``.
    options: Settings of the initialisation, as sorted ``(name, value)`` pairs (part of the key).
    """

    target: str
    star: str
    init: str
    seed: int = 0
    source: str | None = None
    latent_dim: int | None = None
    n_trials: int = 30
    n_source_trials: int = 15
    planar: bool = False
    learner: str = "lwpr"
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        # JSON gives lists back: options stay hashable pairs, in one order.
        object.__setattr__(self, "options", tuple(sorted(tuple(o) for o in self.options)))
        object.__setattr__(self, "learner", canonical_learner(self.learner))
        for name in ("target", "source"):
            ref = getattr(self, name)
            if is_card(ref):  # a card is one file wherever the run is started from
                object.__setattr__(self, name, os.path.abspath(os.fspath(ref)))
        entry = INITS.get(self.init)  # an unknown name lists the valid ones
        LEARNERS.get(self.learner)
        if self.star not in ("1", "2"):
            raise InvalidParameterError(f"star must be '1' or '2', got {self.star!r}")
        get_spec(self.target)
        if entry.needs_source:
            if self.source is None or self.latent_dim is None:
                raise InvalidParameterError(
                    f"init {self.init!r} needs a source robot and a latent_dim"
                )
            if self.source == self.target:
                raise InvalidParameterError(
                    f"source and target are both {self.target!r}: transfer needs two robots"
                )
            get_spec(self.source)
        if self.n_trials < 1 or self.n_source_trials < 1:
            raise InvalidParameterError("n_trials and n_source_trials must be >= 1")

    @property
    def key(self) -> str:
        """A readable, unique file name for the run."""
        parts = [robot_key(self.target), f"star{self.star}", self.init]
        if INITS.get(self.init).needs_source:
            parts += [
                f"from-{robot_key(self.source)}",
                f"d{self.latent_dim}",
                f"src{self.n_source_trials}",
            ]
        parts += [f"{k}{v}" for k, v in self.options]
        # A learner variant's "name:param=value,..." as file-name characters.
        learner = re.sub(r"[^A-Za-z0-9_.=+-]", "-", self.learner)
        parts += [f"n{self.n_trials}", learner, f"seed{self.seed}"]
        if self.planar:
            parts.insert(0, "planar")
        return "_".join(parts)

    def option(self, name: str, default: Any = None) -> Any:
        return dict(self.options).get(name, default)

    def scratch(self) -> RunSpec:
        """The scratch run of the same target and star (the convergence baseline)."""
        return scratch_spec(self.target, self)

    def source_scratch(self) -> RunSpec:
        """The source's scratch run whose experience a transfer run maps (enough trials)."""
        return scratch_spec(self.source, self, max(self.n_trials, self.n_source_trials))


def scratch_spec(robot: str, like: RunSpec, n_trials: int | None = None) -> RunSpec:
    """The one canonical scratch run of ``robot`` on ``like``'s star: it has no randomness, so
    every seed and every transfer run shares it."""
    return RunSpec(
        target=robot,
        star=like.star,
        init=BASELINE,
        n_trials=like.n_trials if n_trials is None else n_trials,
        planar=like.planar,
        learner=like.learner,
    )


@functools.lru_cache(maxsize=256)
def _learner_params_json(target: str, star: str, planar: bool, learner: str) -> str:
    robot = load_robot(target)
    traj = star_trajectory(robot, target, star_key(target, star, planar))
    model = make_learner(target, traj, learner)
    return json_text([model.get_params(), type(model)().get_params()])


def expected_learner_params(spec: RunSpec) -> tuple[dict, dict]:
    """The settings (``get_params()``, as a record stores them) of the learner this version
    builds for the run — what a stored run's ``learner.params`` must equal to be reused — and
    its class's defaults (a setting added after a run was made is at its default there)."""
    params, defaults = json.loads(
        _learner_params_json(spec.target, spec.star, spec.planar, spec.learner)
    )
    return params, defaults


def run(store: Store, spec: RunSpec, progress=None, learner_path: str | None = None) -> dict:
    """Do one run (or load it if it is finished) and return its result record.

    Args:
        store: Where shared pieces and the finished run live.
        spec: The run.
        progress: Called as ``progress(trial, metrics)`` after each trial.
        learner_path: Also save the trained learner there (its own format, else a pickle),
            before the record; a finished run is redone if that file is missing. ``learn`` and
            ``transfer`` pass ``store.learner_path(spec)``, so the file belongs to the run.
    """
    if store.has(spec) and (learner_path is None or os.path.exists(learner_path)):
        return store.load(spec)
    robot = load_robot(spec.target)
    traj = star_trajectory(robot, spec.target, star_key(spec.target, spec.star, spec.planar))
    configured = make_learner(spec.target, traj, spec.learner)
    start = time.perf_counter()
    prepared = INITS.get(spec.init).prepare(store, spec, configured)
    init_time = time.perf_counter() - start
    learner = prepared.learner  # the configured one, or a wrapper around it
    result: LearningResult = learn_online(
        robot, traj, learner, spec.n_trials, progress=progress, keep_experience=True
    )
    record = {
        "spec": asdict(spec),
        "key": spec.key,
        "trial_length": traj.duration,
        "babbling_time": prepared.babbling_time,
        "init_wall_time": init_time,
        "trials": result.rows(),
        "n_receptive_fields": n_receptive_fields(learner),
        # The key's learner and its settings (a wrapper's prior and online part share them).
        "learner": {"class": type(configured).__name__, "params": configured.get_params()},
        **prepared.stats,
    }
    record["health"] = assess(robot, traj, learner, result, spec.key, prepared.stats)
    for message in record["health"]["warnings"]:
        warnings.warn(HealthWarning(message), stacklevel=2)
    result.first_log.save(store.first_log_path(spec))
    result.last_log.save(store.last_log_path(spec))
    if spec.init == BASELINE:
        store.save_experience(spec, result.experience_X, result.experience_y)
    if learner_path is not None:
        save_learner(learner, learner_path)
    write_record(store.result_path(spec), record)  # last: its presence means "finished"
    return record
