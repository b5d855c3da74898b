"""The initialisations of the transfer-methods study (issue 15), registered in
:data:`interrobot.engine.inits.INITS`: the candidates of E6-select*, the transferred model kept
apart (round 3), the new channels of round 4 (issue 26) and the ablations of the paper's
transfer (E6-ablate, ``diagnostic=True``)."""

from __future__ import annotations

import numpy as np
from sklearn.base import clone

from interrobot.engine.inits import (
    INITS,
    SOURCE_SCRATCH,
    TRANSFER_NEEDS,
    Initialisation,
    Prepared,
    TransferSettings,
    correspondence_babbling,
    heldout_map_error,
    make_map,
    mapped_experience,
    source_scratch_of,
    transfer_prepare,
    transferred_samples,
)
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners import LEARNERS, make_learner
from interrobot.learners.base import Ability, abilities_of, require
from interrobot.learners.lwpr import LWPR
from interrobot.learners.semiparametric import SemiParametric
from interrobot.learning import pretrain
from interrobot.robots import load_robot
from interrobot.scenarios import star_key, star_trajectory
from interrobot.storage import json_types
from interrobot.studies.transfer_methods.residual import residual_on
from interrobot.trajectories import states_from_positions
from interrobot.transfer import normalised_mse
from interrobot.transfer.methods import pretrain_with_strength


def _method(name: str, label: str, description: str, **settings) -> None:
    """Register a transfer method beyond the paper as an initialisation (a kept-apart one,
    ``combine``, wraps the pre-trained learner)."""
    INITS.add(
        name,
        Initialisation(
            _transfer_apart if settings.get("combine") else transfer_prepare,
            label,
            needs_source=True,
            needs=TRANSFER_NEEDS,
            description=description,
            transfer=TransferSettings(**settings),
        ),
    )


def _transfer_apart(store: Store, spec: RunSpec, learner) -> Prepared:
    """Issue 15's method (c): the learner pre-trained as :func:`_transfer` does becomes a frozen
    prior; a fresh copy of it (same settings) learns online (``TransferSettings.combine``)."""
    fresh = clone(learner)
    prepared = transfer_prepare(store, spec, learner)
    combine = INITS.get(spec.init).settings().combine
    return Prepared(residual_on(prepared.learner, fresh, combine), prepared.babbling_time,
                    prepared.stats)  # fmt: skip




# Candidates of experiment E6; their settings are compared on seeds 0-4 only
# (interrobot select-transfer) and the chosen ones reported on seeds 5-9.
_method("transfer-ridge-last5", "ridge, last 5", "ridge map, the source's last 5 trials only",
        map="ridge", last=5)  # fmt: skip
# E7 compares it across learners: the GP learners, which cannot discount, take the declared
# fallback (a 0.3 fraction of the samples; recorded as strength_method "subsample").
_method("transfer-ridge-s0.3", "ridge, strength 0.3", "ridge map, prior discounted to 0.3",
        map="ridge", strength=0.3, strength_fallback="subsample")  # fmt: skip
_method("transfer-pa-s0.3", "PA, strength 0.3", "the paper's map, prior discounted to 0.3",
        map="pa", strength=0.3)  # fmt: skip
_method("transfer-ridge-multi", "ridge, 2 sources", "ridge maps from the source and arm3",
        map="ridge", extra_sources=("arm3",))  # fmt: skip


# Fewer babbling lines (issue 15: the pincher's 14.4 s of babbling exceeds half of scratch's
# time): the chosen method's map fitted on the correspondences of the first k lines of each star,
# only their babbling time counted. Candidates of E6-select-babble (seeds 0-4).
for _k in (6, 3, 1):
    _method(f"transfer-ridge-s0.3-b{_k}", f"ridge, strength 0.3, {_k} lines",
            f"ridge map, prior discounted to 0.3, {_k} babbling line(s) per star",
            map="ridge", strength=0.3, babble_lines=_k)  # fmt: skip
del _k
_method("transfer-pa-s0.3-b3", "PA, strength 0.3, 3 lines",
        "the paper's map, prior discounted to 0.3, 3 babbling lines per star",
        map="pa", strength=0.3, babble_lines=3)  # fmt: skip


# The transferred model kept apart (issue 15's method (c)): candidates of E6-select-apart.
_method("transfer-ridge-res", "ridge, residual", "ridge map; the transferred model frozen, the "
        "online one learns its residual", map="ridge", combine="residual")  # fmt: skip
_method("transfer-ridge-res-b1", "ridge, residual, 1 line", "as transfer-ridge-res, 1 babbling "
        "line per star", map="ridge", combine="residual", babble_lines=1)  # fmt: skip
_method("transfer-ridge-conf", "ridge, confidence blend", "ridge map; the transferred and the "
        "online model blended by confidence", map="ridge", combine="confidence")  # fmt: skip
_method("transfer-pa-res", "PA, residual", "the paper's map; the transferred model frozen, the "
        "online one learns its residual", map="pa", combine="residual")  # fmt: skip


# Beside E6's candidates: the paper's map with the source's last 5 trials (issue 15's table).
_method("transfer-pa-last5", "PA, last 5", "the paper's map, the source's last 5 trials only",
        map="pa", last=5)  # fmt: skip


# ------------------------------------------------------------- round 4: new channels (issue 26)
def _pretrain_prior(learner, X: np.ndarray, tau: np.ndarray, strength: float) -> dict:
    """Pre-train on transferred samples at ``strength`` (discounted where the learner can)."""
    discount = Ability.DISCOUNT in abilities_of(learner)
    return pretrain_with_strength(learner, X, tau, strength, discount=discount)


def _transfer_own(store: Store, spec: RunSpec, learner) -> Prepared:
    """Channel 1: the run's transfer (mapped source data, discounted), then the target's own
    babbling samples at full strength: the babbling it paid for also trains the learner."""
    prepared = transfer_prepare(store, spec, learner)
    own = correspondence_babbling(store, spec, spec.target)
    pretrain(prepared.learner, own.X, own.tau)
    prepared.stats["n_own_pretrained"] = int(len(own.X))
    return prepared


#: The stars whose first trial the task-correspondence channel runs (E6's two): its robot time.
TASK_STARS = 2


def first_trial_pairs(store: Store, spec: RunSpec) -> tuple[np.ndarray, np.ndarray, dict]:
    """Channel 2's correspondences: the source's and the target's first trial of the star,
    sample i with sample i (both x = (q, q̇, q̈, τ)). The target's first trial is its first trial
    from scratch (the scratch run of the same seed: an empty learner), done here if missing."""
    own = spec.scratch()
    run(store, own)  # loads it if finished
    src = source_scratch_of(spec, spec.source)
    rows = []
    for s in (src, own):
        X, tau = store.experience(s)
        per = len(X) // s.n_trials
        rows.append((np.hstack([X[:per], tau[:per]]), per))
    (Xs, n_s), (Xt, n_t) = rows
    if n_s != n_t:
        raise InvalidInputError(
            f"first trials of {spec.source} ({n_s} samples) and {spec.target} ({n_t}) are not "
            "time-aligned: the stars must be equally long"
        )
    return Xs, Xt, {"n_correspondences": int(n_t), "first_trial_time": 0.01 * n_t}


def _task_correspondences(store: Store, spec: RunSpec, learner) -> Prepared:
    """Channel 2: the map fitted on both robots' first trial of the star (no babbling); the
    learner pre-trained on the source's mapped experience (the run's strength), then on the
    target's own first-trial samples. The target's first trial of each star is robot time."""
    settings = INITS.get(spec.init).settings()
    Xs, Xt, stats = first_trial_pairs(store, spec)
    src = source_scratch_of(spec, spec.source)
    Xs_exp, tau_s = store.experience(src)
    per = len(Xs_exp) // src.n_trials
    experience = np.hstack([Xs_exp, tau_s])[: per * spec.n_source_trials]
    stats["map_heldout_nmse"] = heldout_map_error(spec, Xs, Xt, np.zeros(len(Xt), dtype=int))
    mapped = make_map(spec).fit(Xs, Xt).transform(experience)
    n = Xt.shape[1] // 4
    stats.update(_pretrain_prior(learner, mapped[:, : 3 * n], mapped[:, 3 * n :],
                                 settings.strength))  # fmt: skip
    pretrain(learner, Xt[:, : 3 * n], Xt[:, 3 * n :])  # its own first trial, full strength
    stats["n_transferred"] = int(len(experience))
    babbling = TASK_STARS * stats.pop("first_trial_time")
    return Prepared(learner, babbling, stats)


#: Variable groups of a learner's input x = (q, q̇, q̈).
INPUT_GROUPS = ("q", "qd", "qdd")


def metric_by_group(learner) -> np.ndarray:
    """(3,): per input group (q, q̇, q̈), the median over outputs and receptive fields of the
    diagonal entries of the LWPR distance metric D for that group's inputs (normalised units)."""
    require(learner, Ability.RECEPTIVE_FIELDS, "the structure channel")
    n = learner.n_features_in_ // len(INPUT_GROUPS)
    diag = np.array([np.diag(rf["D"]) for o in range(learner.n_outputs_)
                     for rf in learner.receptive_fields(o)])  # fmt: skip
    if len(diag) == 0:
        raise InvalidInputError("the source's learner has no receptive field: no metric to pass")
    return np.array([np.median(diag[:, g * n : (g + 1) * n]) for g in range(len(INPUT_GROUPS))])


def source_learner(store: Store, spec: RunSpec):
    """The source's learner as its scratch run learned the star from its first
    ``n_source_trials`` trials: the same settings and the same updates in the same order (its
    stored experience replayed; predictions do not change a learner)."""
    src = source_scratch_of(spec, spec.source)
    X, tau = store.experience(src)
    per = len(X) // src.n_trials
    robot = load_robot(spec.source)
    traj = star_trajectory(robot, spec.source, star_key(spec.source, spec.star, spec.planar))
    learner = make_learner(spec.source, traj, spec.learner)
    return pretrain(learner, X[: per * spec.n_source_trials], tau[: per * spec.n_source_trials])


def _structure(store: Store, spec: RunSpec, learner) -> Prepared:
    """Channel 3: no samples, the source's learned distance metric by group as the target's
    ``init_D`` (each group's value for every joint); a copy of the key's learner with it."""
    if "init_D" not in learner.get_params():
        raise InvalidParameterError(
            f"initialisation {spec.init!r} needs a learner with an LWPR distance metric "
            f"(init_D); {type(learner).__name__} has none"
        )
    metric = metric_by_group(source_learner(store, spec))
    structured = clone(learner).set_params(init_D=np.repeat(metric, load_robot(spec.target).n_dof))
    return Prepared(structured, 0.0, {"structure_init_D": dict(zip(INPUT_GROUPS, metric.tolist(),
                                                                   strict=True))})  # fmt: skip


# Candidates of E6-select-r4 (seeds 0-4); the structure channel maps no sample (its map unused).
_RIDGE_03 = TransferSettings(map="ridge", strength=0.3)
for _name, _prepare, _needs, _settings, _label, _description in (
    ("transfer-ridge-own", _transfer_own, TRANSFER_NEEDS, _RIDGE_03,
     "ridge, strength 0.3, + own babbling",
     "ridge map, prior discounted to 0.3, then the target's own babbling samples"),
    ("task-ridge", _task_correspondences, (SOURCE_SCRATCH,), _RIDGE_03,
     "ridge, first-trial correspondences",
     "ridge map fitted on both robots' first trial of the star (no babbling), strength 0.3"),
    ("structure-lwpr", _structure, (SOURCE_SCRATCH,), TransferSettings(map="ridge"),
     "source's LWPR metric",
     "no samples: the source's learned LWPR distance metric as the target's init_D"),
):  # fmt: skip
    INITS.add(_name, Initialisation(_prepare, _label, needs_source=True, needs=_needs,
                                    description=_description, transfer=_settings))  # fmt: skip
del _name, _prepare, _needs, _settings, _label, _description


# ------------------------------------------------- round 5: into the physics prior (issue 26, 4)
#: The registered learner a physics-prior run learns with, around the key's LWPR.
PHYSICS_KIND = "rbd-lwpr"


def physics_learner(spec: RunSpec, learner) -> SemiParametric:
    """The target's semi-parametric learner around the run's LWPR: the card's rigid-body model
    (identified online, as ``rbd-lwpr``) as the mean, an LWPR with the run's learner's settings
    on its residual."""
    if not isinstance(learner, LWPR):
        raise InvalidParameterError(
            f"initialisation {spec.init!r} puts the run's LWPR on a rigid-body model's residual; "
            f"the run's learner is {type(learner).__name__}, not LWPR"
        )
    params = learner.get_params()
    traj = star_trajectory(load_robot(spec.target), spec.target,
                           star_key(spec.target, spec.star, spec.planar))  # fmt: skip
    physics = make_learner(spec.target, traj, PHYSICS_KIND)
    residual = {k: v for k, v in params.items() if k != "norm_in"}
    return physics.set_params(norm_in=params["norm_in"], residual=residual)


#: What a run's record says it learned with (its ``learner`` entry is the key's LWPR).
USED = "rbd-lwpr: the card's rigid-body model, the key's LWPR on its residual"


def used_learner(physics: SemiParametric) -> dict:
    """The record's entries on the learner a physics-prior run used: its name, and the settings
    beyond the key's LWPR (its residual, which the record's ``learner`` entry covers) and the
    task's, so that the store refuses the run once the rigid-body part's defaults change."""
    left = ("residual",)
    skip = {*left, *LEARNERS.get(PHYSICS_KIND).task_params}
    params = {k: v for k, v in physics.get_params().items() if k not in skip}
    return {"learner_used": USED, "learner_used_settings": {
        "kind": PHYSICS_KIND, "params": json_types(params), "not_compared": list(left)}}


def _physics_prior(store: Store, spec: RunSpec, learner) -> Prepared:
    """No transfer: :func:`physics_learner` as it starts, what the target's own card gives."""
    physics = physics_learner(spec, learner)
    return Prepared(physics, 0.0, used_learner(physics))


def _transfer_physics(store: Store, spec: RunSpec, learner) -> Prepared:
    """Channel 4: :func:`physics_learner` with its residual learner pre-trained on the sources'
    mapped experience (the run's map, lines and strength), each sample's residual from the
    card's rigid-body model; the rigid-body parameters start at the card's, untouched."""
    settings = INITS.get(spec.init).settings()
    physics = physics_learner(spec, learner)
    X, tau, stats = transferred_samples(store, spec)
    physics.learn_residual_prior(X, tau, settings.strength)
    stats.update(prior_strength=settings.strength, n_pretrained=int(len(X)),
                 **used_learner(physics))  # fmt: skip
    return Prepared(physics, correspondence_babbling(store, spec, spec.target).duration, stats)


INITS.add("rbd-prior", Initialisation(
    _physics_prior, "card's rigid-body model + LWPR residual", seeded=False,
    description="no transfer: the card's rigid-body model (identified online) with the run's "
    "LWPR on its residual"))  # fmt: skip
for _name, _lines, _label in (("transfer-rbd", None, "ridge into the physics prior"),
                              ("transfer-rbd-b1", 1, "ridge into the physics prior, 1 line")):
    INITS.add(_name, Initialisation(
        _transfer_physics, _label, needs_source=True, needs=TRANSFER_NEEDS,
        description="the card's rigid-body model with an LWPR residual pre-trained on the "
        "ridge-mapped source experience (strength 0.3"
        + (")" if _lines is None else f", {_lines} babbling line per star)"),
        transfer=TransferSettings(map="ridge", strength=0.3, babble_lines=_lines)))  # fmt: skip
del _name, _lines, _label


# --------------------------------------------------------------------------- ablations (E6-ablate)
def _ablation_base(store: Store, spec: RunSpec):
    """The paper's transferred samples of the run (its one source) as ablations start from: X, τ,
    the stats, the rows per source trial and the target robot."""
    X, tau, stats = mapped_experience(store, spec, spec.source)
    per_trial = stats["n_transferred"] // stats.pop("n_source_trials_used")
    return X, tau, stats, per_trial, load_robot(spec.target)


def true_torques(robot, X: np.ndarray) -> np.ndarray:
    """The robot's own inverse dynamics (``mj_inverse``) at every row of X = (q, q̇, q̈)."""
    return np.array([robot.inverse_dynamics(*np.split(x, 3)) for x in X])


def derived_velocity_samples(X: np.ndarray, tau: np.ndarray, per_trial: int, dt: float):
    """Each trial's mapped q with q̇ and q̈ recomputed from it (:func:`states_from_positions`),
    beside the mapped torques of the same rows (each trial loses its last row)."""
    n = X.shape[1] // 3
    xs, taus = [], []
    for start in range(0, len(X), per_trial):
        xs.append(np.hstack(states_from_positions(X[start : start + per_trial, :n], dt)))
        taus.append(tau[start : start + per_trial - 1])
    return np.vstack(xs), np.vstack(taus)


def _change(new: np.ndarray, old: np.ndarray) -> float:
    """How far the replaced part was from its replacement: normalised MSE, mean over columns."""
    return float(np.mean(normalised_mse(new, old)))


def _ablate_true_torques(store: Store, spec: RunSpec, learner) -> Prepared:
    X, tau, stats, _, robot = _ablation_base(store, spec)
    true = true_torques(robot, X)
    stats["ablation_replaced_nmse"] = _change(true, tau)  # the mapped labels' error
    pretrain(learner, X, true)
    return Prepared(learner, correspondence_babbling(store, spec, spec.target).duration, stats)


def _ablate_derived_velocities(store: Store, spec: RunSpec, learner) -> Prepared:
    X, tau, stats, per_trial, robot = _ablation_base(store, spec)
    X_new, tau_new = derived_velocity_samples(X, tau, per_trial, robot.control_dt)
    n = X.shape[1] // 3
    keep = np.ones(len(X), dtype=bool)
    keep[per_trial - 1 :: per_trial] = False  # the rows derived_velocity_samples keeps
    stats["ablation_replaced_nmse"] = _change(X_new[:, n:], X[keep, n:])  # mapped q̇, q̈'s error
    stats["n_transferred"] = int(len(X_new))
    pretrain(learner, X_new, tau_new)
    return Prepared(learner, correspondence_babbling(store, spec, spec.target).duration, stats)


def _ablation(name: str, prepare, label: str, description: str) -> None:
    INITS.add(
        name,
        Initialisation(
            prepare,
            label,
            needs_source=True,
            needs=TRANSFER_NEEDS,
            description=description,
            transfer=TransferSettings(map="pa"),
            diagnostic=True,
        ),
    )


# Oracle: labels from the target's own dynamics model, which transfer exists to avoid needing.
_ablation("ablate-true-torques", _ablate_true_torques, "PA states, true torques",
          "diagnostic: the paper's mapped states, labelled by the target's mj_inverse")  # fmt: skip
# The mapped torques are kept as labels, as in issue 15's table: only the states change.
_ablation("ablate-derived-velocities", _ablate_derived_velocities, "PA q, derived q̇ q̈",
          "diagnostic: the paper's mapped q with q̇, q̈ as its time derivatives")  # fmt: skip
