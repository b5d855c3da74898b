"""One learning run of the paper's protocol, and the shared pieces it is built from.

A run learns a target robot's star over trials from one initialisation:

- ``scratch``: an empty learner;
- ``random``: the learner trained offline on the target's own motor babbling;
- ``transfer-pa`` / ``transfer-lpa``: trained offline on a source robot's scratch experience of the
  same star, mapped into the target's domain by a PCA+PA or LPA map fitted on correspondences.

Runs share pieces: a robot's babbling for a seed, a robot's scratch run of a star (deterministic:
it needs no seed). A :class:`Store` keeps every piece and every finished run on disk, written
atomically, so a rerun reuses them and an interrupted one loses nothing finished.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass

import numpy as np

from interrobot.control import TrialLog
from interrobot.exceptions import InvalidParameterError
from interrobot.learning import (
    BabblingData,
    LearningResult,
    babble,
    babbling_lines,
    learn_online,
    pretrain,
)
from interrobot.robots import get_spec, load_robot
from interrobot.scenarios import star_spec, star_trajectory
from interrobot.storage import read_json, save_npz_atomic, write_json
from interrobot.trajectories import JointTrajectory

INITS = ("scratch", "random", "transfer-pa", "transfer-lpa")
LEARNERS = ("lwpr", "rff")
#: Babbling lines per star (0.6 s each): 2 × 12 × 0.6 s = 14.4 s, 1440 samples per robot.
BABBLE_LINES = 12
LINE_TIME = 0.6


@dataclass(frozen=True)
class RunSpec:
    """What one learning run does.

    target: Robot that learns.
    star: Star number, "1" or "2".
    init: One of ``INITS``.
    seed: Seed of everything random in the run (babbling lines, LPA's mixture).
    source: Source robot (transfer only).
    latent_dim: Latent dimension d of the transfer map (transfer only).
    n_trials: Online trials.
    n_source_trials: Scratch trials of the source whose samples are transferred.
    planar: Use the 2-D (planar) stars and babbling in the star plane (experiment E3).
    learner: "lwpr" (the paper's) or "rff" (random-feature RLS).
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

    def __post_init__(self) -> None:
        if self.init not in INITS:
            raise InvalidParameterError(f"init must be one of {INITS}, got {self.init!r}")
        if self.learner not in LEARNERS:
            raise InvalidParameterError(f"learner must be one of {LEARNERS}, got {self.learner!r}")
        if self.star not in ("1", "2"):
            raise InvalidParameterError(f"star must be '1' or '2', got {self.star!r}")
        get_spec(self.target)  # an unknown robot name lists the valid ones
        if self.init.startswith("transfer"):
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
        parts = [self.target, f"star{self.star}", self.init]
        if self.init.startswith("transfer"):
            parts += [f"from-{self.source}", f"d{self.latent_dim}", f"src{self.n_source_trials}"]
        parts += [f"n{self.n_trials}", self.learner, f"seed{self.seed}"]
        if self.planar:
            parts.insert(0, "planar")
        return "_".join(parts)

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
        init="scratch",
        n_trials=like.n_trials if n_trials is None else n_trials,
        planar=like.planar,
        learner=like.learner,
    )


def star_key(robot: str, star: str, planar: bool) -> str:
    """Registry key of a robot's star: planar tasks use ``p1``/``p2`` where the robot has them
    (the youbot), else its own stars (the 2-link arm's stars are planar already)."""
    key = f"p{star}" if planar and f"p{star}" in get_spec(robot).stars else star
    star_spec(robot, key)  # validates
    return key


def norm_in_for(traj: JointTrajectory) -> np.ndarray:
    """LWPR input scaling: the range of each input (q, q̇, q̈) over the desired trajectory.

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


def make_learner(robot: str, traj: JointTrajectory, kind: str = "lwpr"):
    """The default learner of a robot: LWPR with the paper's Table I settings."""
    norm_in = norm_in_for(traj)
    if kind == "lwpr":
        from interrobot.learners.lwpr import LWPR

        spec = get_spec(robot)
        return LWPR(init_D=spec.lwpr_init_D, init_alpha=spec.lwpr_init_alpha, norm_in=norm_in)
    if kind == "rff":
        from interrobot.learners.rff import RFFRegressor

        return RFFRegressor(n_features=400, length_scale=1.0, ridge=1e-4, norm_in=norm_in)
    raise InvalidParameterError(f"learner must be one of {LEARNERS}, got {kind!r}")


class Store:
    """Results on disk under ``root``: pieces in ``cache/``, finished runs in ``runs/``."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = os.fspath(root)
        for sub in ("cache", "runs", "logs"):
            os.makedirs(os.path.join(self.root, sub), exist_ok=True)

    def path(self, *parts: str) -> str:
        return os.path.join(self.root, *parts)

    # -- babbling -------------------------------------------------------------------------
    def babbling_path(self, robot: str, seed: int, planar: bool = False) -> str:
        return self.path("cache", f"babble_{'planar_' if planar else ''}{robot}_seed{seed}.npz")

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

    def experience(self, spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
        """All samples of a finished scratch run (the source's shareable experience)."""
        path = self.path("cache", "experience_" + spec.key + ".npz")
        if not os.path.exists(path):
            run(self, spec)
        with np.load(path) as f:
            return f["X"], f["tau"]

    def first_log(self, spec: RunSpec) -> TrialLog:
        return TrialLog.load(self.path("logs", spec.key + "_first.npz"))

    def last_log(self, spec: RunSpec) -> TrialLog:
        """Log of the run's last trial (runs finished before it was kept have none)."""
        path = self.path("logs", spec.key + "_last.npz")
        if not os.path.exists(path):
            raise InvalidParameterError(
                f"run {spec.key!r} in {self.root!r} has no last-trial log (it was made by an "
                "older version): rerun it in a new store"
            )
        return TrialLog.load(path)


def transfer_map(kind: str, latent_dim: int, seed: int):
    from interrobot.transfer import LocalProcrustes, PCAProcrustes

    if kind == "transfer-pa":
        return PCAProcrustes(latent_dim=latent_dim)
    return LocalProcrustes(n_clusters="auto", latent_dim=latent_dim, random_state=seed)


def transferred_samples(store: Store, spec: RunSpec) -> tuple[np.ndarray, np.ndarray, dict]:
    """The source's scratch experience mapped into the target's domain, and the map's stats."""
    from interrobot.transfer.base import resolve_latent_dim

    # Check d against both domains (4·DoF columns each) before any robot is simulated.
    resolve_latent_dim(
        spec.latent_dim, 4 * load_robot(spec.source).n_dof, 4 * load_robot(spec.target).n_dof
    )
    source_scratch = spec.source_scratch()
    Xs_exp, tau_s = store.experience(source_scratch)
    per_trial = len(Xs_exp) // source_scratch.n_trials
    m = per_trial * spec.n_source_trials
    experience = np.hstack([Xs_exp[:m], tau_s[:m]])
    bs = store.babbling(spec.source, spec.seed, spec.planar)
    bt = store.babbling(spec.target, spec.seed, spec.planar)
    Xs, Xt = bs.full(), bt.full()
    heldout = _heldout_error(spec, Xs, Xt, bt.session)
    fmap = transfer_map(spec.init, spec.latent_dim, spec.seed).fit(Xs, Xt)
    mapped = fmap.transform(experience)
    n_tgt = Xt.shape[1] // 4  # x = (q, q̇, q̈, τ)
    stats = {
        "map_heldout_nmse": heldout,
        "n_transferred": int(m),
        "n_correspondences": len(Xs),
        "source_dof": Xs.shape[1] // 4,
    }
    if hasattr(fmap, "n_clusters_"):
        stats["lpa_n_clusters"] = int(fmap.n_clusters_)
    return mapped[:, : 3 * n_tgt], mapped[:, 3 * n_tgt :], stats


def _heldout_error(spec: RunSpec, Xs: np.ndarray, Xt: np.ndarray, session: np.ndarray) -> float:
    """Normalised MSE of the map on held-out correspondences: the last sixth of each babbling
    session (two of its twelve lines) is held out, the rest fits the map."""
    from interrobot.transfer import normalised_mse

    test = np.zeros(len(Xs), dtype=bool)
    for s in np.unique(session):
        idx = np.flatnonzero(session == s)
        test[idx[-len(idx) // 6 :]] = True
    fmap = transfer_map(spec.init, spec.latent_dim, spec.seed).fit(Xs[~test], Xt[~test])
    return float(np.mean(normalised_mse(Xt[test], fmap.transform(Xs[test]))))


def run(store: Store, spec: RunSpec, progress=None, learner_path: str | None = None) -> dict:
    """Do one run (or load it if it is finished) and return its result record.

    ``learner_path``: also save the trained learner there (LWPR's ``.npz`` format, else a
    pickle); a finished run is redone if that file is missing.
    """
    if store.has(spec) and (learner_path is None or os.path.exists(learner_path)):
        return store.load(spec)
    robot = load_robot(spec.target)
    traj = star_trajectory(robot, spec.target, star_key(spec.target, spec.star, spec.planar))
    learner = make_learner(spec.target, traj, spec.learner)
    start = time.perf_counter()
    extra: dict = {}
    babbling_time = 0.0
    if spec.init == "random":
        data = store.babbling(spec.target, spec.seed, spec.planar)
        pretrain(learner, data.X, data.tau)
        babbling_time = data.duration
    elif spec.init.startswith("transfer"):
        X, tau, extra = transferred_samples(store, spec)
        pretrain(learner, X, tau)
        babbling_time = store.babbling(spec.target, spec.seed, spec.planar).duration
    init_time = time.perf_counter() - start
    result: LearningResult = learn_online(
        robot, traj, learner, spec.n_trials, progress=progress, keep_experience=True
    )
    record = {
        "spec": asdict(spec),
        "key": spec.key,
        "trial_length": traj.duration,
        "babbling_time": babbling_time,
        "init_wall_time": init_time,
        "trials": result.rows(),
        "n_receptive_fields": _n_rfs(learner),
        "learner": {"class": type(learner).__name__, "params": learner.get_params()},
        **extra,
    }
    result.first_log.save(store.path("logs", spec.key + "_first.npz"))
    result.last_log.save(store.path("logs", spec.key + "_last.npz"))
    if spec.init == "scratch":
        save_npz_atomic(
            store.path("cache", "experience_" + spec.key + ".npz"),
            X=result.experience_X,
            tau=result.experience_y,
        )
    if learner_path is not None:
        save_learner(learner, learner_path)
    write_json(store.result_path(spec), record)  # last: its presence means "finished"
    return record


def save_learner(learner, path: str) -> None:
    """LWPR models use their documented ``.npz`` format; other learners are pickled."""
    if hasattr(learner, "save"):
        learner.save(path)
        return
    import pickle

    from interrobot.storage import atomic_path

    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump(learner, f)


def _n_rfs(learner) -> list[int] | None:
    n = getattr(learner, "n_receptive_fields_", None)
    return None if n is None else [int(v) for v in np.atleast_1d(n)]
