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
from enum import StrEnum
from typing import Any, Protocol, runtime_checkable

import numpy as np

from interrobot.exceptions import (
    CorruptFileError,
    InterrobotError,
    InvalidInputError,
    InvalidParameterError,
    MissingAbilityError,
)
from interrobot.registry import Registry
from interrobot.robots import get_spec
from interrobot.robots.spec import RobotSpec
from interrobot.storage import atomic_path, load_npz_checked
from interrobot.trajectories import JointTrajectory, input_scales
from interrobot.validation import validate_params


class Ability(StrEnum):
    """What a learner can do beyond the contract every learner follows (:class:`Learner`).

    A learner class declares its abilities in ``abilities`` (a class attribute); the control
    loop, the initialisations and the analysis use only what is declared
    (:func:`abilities_of`), and one that needs an ability the learner lacks fails in one line
    (:func:`require`).
    """

    #: ``predict_one(x) -> (n_out,)``: one sample, the control loop's hot path.
    PREDICT_ONE = "predict_one"
    #: ``update_one(x, y)``: learn one sample.
    UPDATE_ONE = "update_one"
    #: ``update_predict_one(x, y, x_next) -> (n_out,)``: learn one sample, predict the next.
    UPDATE_PREDICT_ONE = "update_predict_one"
    #: ``learn_stream(X, Y) -> (n, n_out)``: predict each row, then learn it (fitted models);
    #: what ``predict_one`` then ``update_one`` per row would give, faster.
    LEARN_STREAM = "learn_stream"
    #: ``save(path)`` and a classmethod ``load(path)`` in the learner's own file format.
    SAVE = "save"
    #: ``discount(factor)``: scale the accumulated statistics (a prior's strength).
    DISCOUNT = "discount"
    #: ``predict(X, return_conf=True) -> (y, sd)``: predictive standard deviation (LWPR).
    CONFIDENCE = "confidence"
    #: ``predict(X, return_std=True) -> (y, sd)``: GP predictive standard deviation.
    PREDICTIVE_STD = "predictive_std"
    #: ``receptive_fields(output)`` and ``n_receptive_fields_``: local models to inspect.
    RECEPTIVE_FIELDS = "receptive_fields"


@runtime_checkable
class Learner(Protocol):
    """The learner contract: scikit-learn's estimator (``partial_fit``, ``predict``,
    ``get_params``), plus the :class:`Ability` set it declares.

    Inputs are rows x = (q, q̇, q̈) of 3·DoF columns, outputs τ of DoF columns.
    """

    abilities: frozenset[Ability]

    def partial_fit(self, X: Any, y: Any) -> Any: ...

    def predict(self, X: Any) -> Any: ...

    def get_params(self, deep: bool = True) -> dict: ...


def abilities_of(learner: Any) -> frozenset[Ability]:
    """The abilities a learner declares (none for an estimator that declares none: nothing is
    guessed from its methods)."""
    return abilities_of_class(type(learner))


def require(learner: Any, ability: Ability, who: str) -> None:
    """Raise :class:`MissingAbilityError` naming ``who``, the ability and the learner if the
    learner does not declare ``ability``."""
    have = abilities_of(learner)
    if ability not in have:
        listed = ", ".join(sorted(have)) or "none"
        raise MissingAbilityError(
            f"{who} needs a learner with {ability.value!r}; {type(learner).__name__} has "
            f"{listed}"
        )


@dataclass(frozen=True)
class LearnerEntry:
    """A registered learner.

    factory: ``(robot spec, desired trajectory) -> learner`` with the learner's default settings
        for that robot and task.
    label: Short name for figures and tables.
    file_name: File a trained learner is saved to by ``learn``/``transfer`` (``.npz`` when the
        learner has its own ``save``/``load``, else a pickle).
    description: One line for ``--help``.
    estimator: The class the factory builds, if known: a variant's settings are then checked
        when its name is looked up (the CLI's parsing), not only when the learner is built.
    settings: ``robot spec -> dict``: the settings the factory gives ``estimator`` for a robot
        beyond its class defaults, except those derived from the task's data. With
        ``estimator`` it declares the learner's settings without building a robot or a
        trajectory (:func:`declared_settings`: the store's staleness check).
    task_params: Settings the factory derives from the task (input and output scales): a
        function of the run's robot and star, which its key names already.
    data_settings: ``(X, Y, seed, hyper) -> dict``: the learner's settings for a recorded data
        set (``interrobot offline``), from its training rows X, Y (and its hyper-parameter
        split ``hyper = (X_h, Y_h)`` when it has one, else None) alone, never its test rows:
        the rule documented in docs/offline.md, the same for every data set.
    """

    factory: Callable[[RobotSpec, JointTrajectory], Learner]
    label: str
    file_name: str = "learner.pkl"
    description: str = ""
    estimator: type | None = None
    settings: Callable[[RobotSpec], dict] | None = None
    task_params: tuple[str, ...] = ()
    data_settings: Callable[..., dict] | None = None


def _variant(name: str) -> LearnerEntry | None:
    """``NAME:param=value,...``: the registered learner NAME with some default settings changed
    (e.g. ``lgp:w_gen=0.7,length_scale=0.5``); hyper-parameter selection runs these."""
    if ":" not in name:
        return None
    base, settings = parse_variant(name)
    entry = LEARNERS.get(base)  # an unknown base name lists the valid ones

    def changed(learner: Learner) -> Learner:
        valid = learner.get_params(deep=False)
        for key in settings:
            if key not in valid:
                raise InvalidParameterError(
                    f"learner {name!r}: {base} has no setting {key!r}; its settings are: "
                    f"{', '.join(sorted(valid))}"
                )
        learner.set_params(**settings)
        if hasattr(type(learner), "_parameter_constraints"):
            validate_params(learner)  # a bad value fails here, before any babbling or trial
        return learner

    if entry.estimator is not None:
        changed(entry.estimator())  # checked now: the CLI refuses it before doing anything

    def factory(spec: RobotSpec, traj: JointTrajectory) -> Learner:
        return changed(entry.factory(spec, traj))

    declared = None
    if entry.settings is not None:

        def declared(spec: RobotSpec) -> dict:
            return {**entry.settings(spec), **settings}

    from_data = None
    if entry.data_settings is not None:

        def from_data(X, Y, seed, hyper=None) -> dict:
            rule = entry.data_settings(X, Y, seed, hyper)
            if "outputs" in rule:  # one learner per output: the variant's settings in each
                return {"outputs": [{**s, **settings} for s in rule["outputs"]]}
            return {**rule, **settings}

    text = ", ".join(f"{k}={v}" for k, v in settings.items())
    return LearnerEntry(factory, f"{entry.label} ({text})", entry.file_name,
                        f"{entry.description}; with {text}", entry.estimator, declared,
                        entry.task_params, from_data)  # fmt: skip


def parse_variant(name: str) -> tuple[str, dict[str, Any]]:
    """Split ``NAME:param=value,...`` into NAME and its settings (numbers, true/false, or text),
    sorted by name."""
    base, _, text = name.partition(":")
    settings: dict[str, Any] = {}
    for item in text.split(","):
        key, eq, value = (part.strip() for part in item.partition("="))
        if not eq or not key or not value:
            raise InvalidParameterError(
                f"learner {name!r}: expected NAME:param=value[,param=value...], got {item!r}"
            )
        if key in settings:
            raise InvalidParameterError(
                f"learner {name!r}: setting {key!r} is given twice; give each setting once"
            )
        settings[key] = _setting_value(value)
    return base, dict(sorted(settings.items()))


def _setting_value(text: str) -> Any:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def canonical_learner(name: str) -> str:
    """One spelling per learner: a variant's settings sorted by name (its run key)."""
    if ":" not in name:
        return name
    base, settings = parse_variant(name)
    return f"{base}:" + ",".join(f"{k}={v}" for k, v in settings.items())


LEARNERS: Registry[LearnerEntry] = Registry("learner", fallback=_variant)


def make_learner(robot: str | RobotSpec, traj: JointTrajectory, kind: str = "lwpr") -> Learner:
    """The registered learner ``kind`` with its default settings for ``robot`` and ``traj``."""
    spec = get_spec(robot) if isinstance(robot, str) else robot
    return LEARNERS.get(kind).factory(spec, traj)


def declared_settings(robot: str | RobotSpec, kind: str) -> tuple[dict, tuple[str, ...]] | None:
    """The settings (``get_params()``) the registered learner ``kind`` has for ``robot``, except
    the task-derived ones, and the names of those; None when the entry does not declare them
    (no ``estimator`` or ``settings``: only building it tells)."""
    entry = LEARNERS.get(kind)
    if entry.estimator is None or entry.settings is None:
        return None
    spec = get_spec(robot) if isinstance(robot, str) else robot
    params = {**entry.estimator().get_params(), **entry.settings(spec)}
    return {k: v for k, v in params.items() if k not in entry.task_params}, entry.task_params


def norm_in_for(traj: JointTrajectory) -> np.ndarray:
    """Input scaling: the range of each input (q, q̇, q̈) over the desired trajectory
    (:func:`interrobot.trajectories.input_scales`, where the automatic set-up reads it too).

    The task is known before learning, so its range is the "expected range of each input" that
    the LWPR documentation advises. Inputs that barely move (a joint a planar task leaves still)
    get a tenth of their group's mean range instead, so they are not blown up.
    """
    return input_scales(traj)


def data_scales(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Input and output scales of a recorded data set: each column's standard deviation over
    the training rows (1 for a constant column, which then does not matter)."""
    sx, sy = X.std(axis=0), Y.std(axis=0)
    return np.where(sx > 0, sx, 1.0), np.where(sy > 0, sy, 1.0)


#: Share of the training rows (their end) a data-set rule validates on without a hyper split.
VALIDATION_SHARE = 0.2


def validation_scores(
    candidates, make, X, Y, hyper=None, ladder=False, measure=None, per_output=False
):
    """Each candidate's model ``make(candidate)``, fitted to the training rows before the last
    :data:`VALIDATION_SHARE`, scored by its mean nMSE on those last rows (recorded order: what is
    scored comes after what was learned, as a test set's rows do); on the hyper-parameter split
    ``hyper`` = (X, Y) instead, after fitting all training rows, when the data set has one.
    Scores are rounded to 12 digits (so ties are ties). ``ladder``: the candidates are steps
    along one setting (e.g. ever narrower fields), scored in order until one scores worse than
    the step before; the steps after it, which cost more, are not fitted. ``measure(model,
    X_scored)``: a third entry per candidate, e.g. its cost; ``per_output``: a last entry, each
    output's nMSE. Returns [(candidate, score[, measured][, per-output nMSE]), ...] in order."""
    if hyper is None:
        cut = int(round(len(X) * (1.0 - VALIDATION_SHARE)))
        (Xf, Yf), (Xv, Yv) = (X[:cut], Y[:cut]), (X[cut:], Y[cut:])
    else:
        (Xf, Yf), (Xv, Yv) = (X, Y), hyper
    out: list[tuple] = []
    for c in candidates:
        model = make(c).fit(Xf, Yf)
        each = nmse(Yv, model.predict(Xv))
        entry = (c, round(float(each.mean()), 12))
        entry += () if measure is None else (measure(model, Xv),)
        out.append(entry + ((np.round(each, 12),) if per_output else ()))
        if ladder and len(out) > 1 and out[-1][1] > out[-2][1]:
            break
    return out


def pick_by_validation(candidates, make, X, Y, hyper=None):
    """A data-set rule's choice: the candidate of lowest :func:`validation_scores` score; a tie
    goes to the earliest candidate: list the cheaper ones first."""
    scored = validation_scores(candidates, make, X, Y, hyper)
    return scored[int(np.argmin([s for _, s in scored]))][0]


def nmse(Y_true: np.ndarray, Y_pred: np.ndarray) -> np.ndarray:
    """Normalised mean squared error of each output: MSE / variance of the true values (the
    score ``interrobot offline`` reports and the data-set rules choose settings by).

    Raises:
        InvalidInputError: an output whose true values are constant (no variance to divide by).
    """
    Y_true = np.asarray(Y_true, dtype=float).reshape(len(Y_true), -1)
    Y_pred = np.asarray(Y_pred, dtype=float).reshape(Y_true.shape)
    var = Y_true.var(axis=0)
    if np.any(var <= 0):
        bad = [int(j) + 1 for j in np.flatnonzero(var <= 0)]
        raise InvalidInputError(
            f"output(s) {bad} are constant over the rows scored: their nMSE is undefined"
        )
    return ((Y_pred - Y_true) ** 2).mean(axis=0) / var


def save_learner(learner: Learner, path: str | os.PathLike) -> None:
    """Save with the learner's own ``save`` (a documented format), else pickle it; atomically."""
    if Ability.SAVE in abilities_of(learner):
        learner.save(path)
        return
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump(learner, f)


#: How an ``.npz`` (a zip archive) begins; :func:`save_learner`'s pickles do not.
_ZIP_MAGIC = b"PK"


def load_learner(path: str | os.PathLike, name: str) -> Any:
    """The learner :func:`save_learner` wrote to ``path`` for the registered learner (or
    variant) ``name``: its class's ``load`` (the file's own checks) for an archive of a learner
    that can save, else the pickle (an archive of a class the entry does not name: its arrays,
    checksum verified).

    Raises:
        CorruptFileError: empty, truncated, or not a learner file (one line naming the file).
        FileNotFoundError: no such file.
    """
    path = os.fspath(path)
    estimator = LEARNERS.get(name).estimator
    with open(path, "rb") as f:
        head = f.read(len(_ZIP_MAGIC))
    try:
        if head == _ZIP_MAGIC and Ability.SAVE in abilities_of_class(estimator):
            return estimator.load(path)
        if head == _ZIP_MAGIC:  # saved by a class the entry does not name: check the archive
            return load_npz_checked(path)
        with open(path, "rb") as f:
            return pickle.load(f)  # noqa: S301 - the store's own file, written by save_learner
    except FileNotFoundError:
        raise
    except Exception as exc:  # any failure to read it back means the file is not usable
        why = (str(exc).strip().splitlines() or [""])[0].removeprefix(f"{path}: ")
        if not isinstance(exc, InterrobotError):  # a parser's: say which
            why = f"{type(exc).__name__}: {why}" if why else type(exc).__name__
        raise CorruptFileError(f"{path}: not a readable {name} learner file ({why})") from None


def abilities_of_class(cls: type | None) -> frozenset[Ability]:
    """The abilities a learner class declares (none for None or a class declaring none)."""
    return frozenset(Ability(a) for a in getattr(cls, "abilities", frozenset()))


def n_receptive_fields(learner: Learner) -> list[int] | None:
    """Receptive fields per output of a local learner (LWPR), else None."""
    if Ability.RECEPTIVE_FIELDS not in abilities_of(learner):
        return None
    return [int(v) for v in np.atleast_1d(learner.n_receptive_fields_)]
