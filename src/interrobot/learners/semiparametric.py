"""``rbd-lwpr`` and ``rbd-issgpr``: semi-parametric inverse dynamics, the rigid-body model as the
mean and a registered learner on its residual.

    τ(x) = τ_rbd(x) + r(x),   r learned on τ − τ_rbd,

after Nguyen-Tuong & Peters (ICRA 2010, the rigid-body model as the prior mean of a
non-parametric regressor, both fitted offline) and Camoriano et al. (ICRA 2016, both parts
updated incrementally). ``update_rbd`` chooses between them: True (the default, as Camoriano et
al.) identifies the rigid-body parameters online too (:class:`~interrobot.learners.rbd.
RigidBodyLearner`, recursive least squares) and the residual learner learns what the updated
rigid-body model leaves of each sample; False keeps the card's rigid-body model fixed as the mean.

One sample (x, τ): the rigid-body part learns it (if ``update_rbd``), then the residual learner
learns r = τ − τ_rbd(x) with the rigid-body model as it is after that update. A batch
(``partial_fit`` of many samples: pre-training, transferred data) is learned by the rigid-body
part first, then the residual learner learns the batch's residuals of the result (without
``update_rbd`` this is exactly the sequential order).

The residual learner is the registered one with its robot settings (``LearnerEntry.settings``):
LWPR with Table I's, I-SSGPR with E7-select's. The file format of :meth:`SemiParametric.save` is
in docs/learners.md.
"""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from interrobot.exceptions import InvalidInputError
from interrobot.learners.base import Ability, abilities_of, norm_in_for
from interrobot.learners.lwpr import LWPR, lwpr_settings
from interrobot.learners.rbd import RigidBodyLearner, default_rbd, rbd_settings
from interrobot.learners.rff import ISSGPR, issgpr_settings
from interrobot.storage import json_types, load_npz_checked, save_npz_atomic
from interrobot.validation import validate_params

__all__ = ["RBDISSGPR", "RBDLWPR", "SemiParametric", "default_rbd_issgpr", "default_rbd_lwpr"]

FILE_FORMAT = "interrobot-semiparametric"
FILE_VERSION = 1

#: The rigid-body part's settings the semi-parametric model names itself (task and robot).
_RBD_OWN = ("arm", "norm_out")


class SemiParametric(RegressorMixin, BaseEstimator):
    """Rigid-body mean plus a learned residual (module docstring); subclasses fix the residual
    learner (``_residual_class``).

    Args:
        arm: The arm's kinematics and nominal parameters
            (:func:`~interrobot.learners.rbd.arm_description`).
        norm_in: Input scale(s) of the residual learner (the task's ranges).
        norm_out: Torque scale(s) [N·m] (the torque limits): the rigid-body residuals', and the
            residual learner's where it takes one from the task (I-SSGPR).
        rbd: Settings of the rigid-body part (:class:`RigidBodyLearner`'s, except ``arm`` and
            ``norm_out``); None: its defaults.
        residual: Settings of the residual learner (except the task's ``norm_in``/``norm_out``);
            None: its defaults.
        update_rbd: Identify the rigid-body parameters online too (True), or keep the card's
            model as a fixed mean (False).

    Attributes:
        rbd_: The rigid-body part; residual_: the residual learner.
        n_samples_seen_: Samples learned.
    """

    _residual_class: type = LWPR
    #: The residual learner's settings taken from the task rather than from ``residual``.
    _residual_task: tuple[str, ...] = ("norm_in",)
    _parameter_constraints: dict = {
        "arm": [dict, None],
        "norm_in": ["array-like", float, int],
        "norm_out": ["array-like", float, int],
        "rbd": [dict, None],
        "residual": [dict, None],
        "update_rbd": ["boolean"],
    }

    def __init__(
        self,
        arm: dict | None = None,
        norm_in: Any = 1.0,
        norm_out: Any = 1.0,
        rbd: dict | None = None,
        residual: dict | None = None,
        update_rbd: bool = True,
    ) -> None:
        self.arm = arm
        self.norm_in = norm_in
        self.norm_out = norm_out
        self.rbd = rbd
        self.residual = residual
        self.update_rbd = update_rbd

    def __sklearn_is_fitted__(self) -> bool:
        return self.arm is not None or hasattr(self, "rbd_")

    def _ready(self) -> None:
        if hasattr(self, "rbd_"):
            return
        validate_params(self)
        self.rbd_ = RigidBodyLearner(arm=self.arm, norm_out=self.norm_out, **(self.rbd or {}))
        validate_params(self.rbd_)
        task = {"norm_in": self.norm_in, "norm_out": self.norm_out}
        self.residual_ = self._residual_class(
            **(self.residual or {}), **{k: task[k] for k in self._residual_task}
        )
        validate_params(self.residual_)
        self.n_samples_seen_ = 0

    # ------------------------------------------------------------------ predicting
    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """τ [N·m] of one sample x = (q, q̇, q̈): the rigid-body torque plus the residual."""
        self._ready()
        tau = self.rbd_.predict_one(x)
        if self.n_samples_seen_:
            tau = tau + self.residual_.predict_one(x)
        return tau

    def predict(self, X: Any) -> np.ndarray:
        """τ of rows X (m, 3n): (m, n)."""
        self._ready()
        tau = self.rbd_.predict(X)
        if self.n_samples_seen_:
            tau = tau + np.asarray(self.residual_.predict(X)).reshape(tau.shape)
        return tau

    # ------------------------------------------------------------------ learning
    def fit(self, X: Any, y: Any) -> SemiParametric:
        """Start again from the card's model and an empty residual learner, then
        ``partial_fit(X, y)``."""
        for name in ("rbd_", "residual_", "n_samples_seen_"):
            self.__dict__.pop(name, None)
        return self.partial_fit(X, y)

    def partial_fit(self, X: Any, y: Any) -> SemiParametric:
        """Learn a batch: the rigid-body part first (if ``update_rbd``), then the residual
        learner on what it leaves."""
        self._ready()
        X = np.asarray(X, dtype=float)
        Y = np.asarray(y, dtype=float)
        if len(X) == 1:
            self.update_one(X[0], Y.reshape(-1))
            return self
        if self.update_rbd:
            self.rbd_.partial_fit(X, Y)
        self.residual_.partial_fit(X, Y - self.rbd_.predict(X))
        self.n_samples_seen_ += len(X)
        return self

    def learn_residual_prior(self, X: Any, y: Any, strength: float = 1.0) -> SemiParametric:
        """Pre-train the residual learner alone on a batch: its residuals from the rigid-body
        model as it is, which they do not move (another arm's samples must not identify this
        arm's parameters). With ``strength`` < 1 the residual learner's statistics are then
        discounted by it, so the batch counts as that fraction of as many own samples."""
        self._ready()
        X = np.asarray(X, dtype=float)
        Y = np.asarray(y, dtype=float)
        if X.ndim != 2 or len(X) == 0 or len(X) != len(Y):
            raise InvalidInputError(
                f"a residual prior needs paired non-empty rows, got X {X.shape} and y {Y.shape}"
            )
        if not (np.isfinite(strength) and 0.0 < strength <= 1.0):
            raise InvalidInputError(f"strength must be in (0, 1], got {strength!r}")
        if strength != 1.0 and Ability.DISCOUNT not in abilities_of(self.residual_):
            raise InvalidInputError(
                f"strength {strength} needs a residual learner that can discount its data; "
                f"{type(self.residual_).__name__} cannot"
            )
        self.residual_.partial_fit(X, Y.reshape(len(X), -1) - self.rbd_.predict(X))
        if strength != 1.0:
            self.residual_.discount(float(strength))
        self.n_samples_seen_ += len(X)
        return self

    def _residual_of(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        if self.update_rbd:
            self.rbd_.update_one(x, y)
        return y - self.rbd_.predict_one(x)

    def update_one(self, x: np.ndarray, y: np.ndarray) -> None:
        """One sample: the rigid-body update, then the residual learner's on τ − τ_rbd(x)."""
        self._ready()
        r = self._residual_of(x, y)
        self.residual_.update_one(np.asarray(x, dtype=float), r)
        self.n_samples_seen_ += 1

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike) -> None:
        """Write an ``interrobot-semiparametric`` ``.npz``: the settings, the rigid-body
        estimate and the residual learner's own file as bytes (no pickle), atomically."""
        self._ready()
        with tempfile.TemporaryDirectory() as tmp:
            inner = os.path.join(tmp, "residual.npz")
            self.residual_.save(inner)
            with open(inner, "rb") as f:
                residual_file = np.frombuffer(f.read(), dtype=np.uint8)
        meta = dict(format=FILE_FORMAT, version=FILE_VERSION, learner=type(self).__name__,
                    params=json_types(self.get_params()), n_samples_seen=self.n_samples_seen_,
                    rbd_samples_seen=self.rbd_.n_samples_seen_)  # fmt: skip
        save_npz_atomic(path, meta_json=np.array(json.dumps(meta)), rbd_theta=self.rbd_.theta_,
                        rbd_P=self.rbd_.P_, residual_file=residual_file)  # fmt: skip

    @classmethod
    def load(cls, path: str | os.PathLike) -> SemiParametric:
        """Read a model written by :meth:`save`; it predicts exactly as the saved one.

        Raises:
            InvalidInputError: not such a file, another version or learner, or inconsistent
                contents.
        """
        where = os.fspath(path)
        a = load_npz_checked(where, ("meta_json", "rbd_theta", "rbd_P", "residual_file"))
        meta = json.loads(str(a["meta_json"]))
        if (meta.get("format"), meta.get("version"), meta.get("learner")) != (
            FILE_FORMAT, FILE_VERSION, cls.__name__
        ):
            raise InvalidInputError(f"{where!r} is not an {FILE_FORMAT} file of a {cls.__name__}")
        model = cls(**meta["params"])
        model._ready()
        model.rbd_.set_state(a["rbd_theta"], a["rbd_P"], meta["rbd_samples_seen"], where)
        with tempfile.TemporaryDirectory() as tmp:
            inner = os.path.join(tmp, "residual.npz")
            with open(inner, "wb") as f:
                f.write(a["residual_file"].tobytes())
            model.residual_ = cls._residual_class.load(inner)
        model.n_samples_seen_ = int(meta["n_samples_seen"])
        return model

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = False
        return tags


class RBDLWPR(SemiParametric):
    """Rigid-body mean + LWPR on the residual (``rbd-lwpr``)."""

    _residual_class = LWPR
    _residual_task = ("norm_in",)
    abilities = frozenset(
        {Ability.PREDICT_ONE, Ability.UPDATE_ONE, Ability.UPDATE_PREDICT_ONE, Ability.SAVE,
         Ability.DISCOUNT, Ability.RECEPTIVE_FIELDS}
    )  # fmt: skip

    def update_predict_one(self, x: np.ndarray, y: np.ndarray, x_next: np.ndarray) -> np.ndarray:
        """Learn (x, τ), predict at x_next: LWPR's fused call on the residual."""
        self._ready()
        r = self._residual_of(x, y)
        x = np.asarray(x, dtype=float)
        res = self.residual_.update_predict_one(x, r, np.asarray(x_next, dtype=float))
        self.n_samples_seen_ += 1
        return self.rbd_.predict_one(x_next) + res

    def discount(self, factor: float) -> RBDLWPR:
        """Both parts' past data count as ``factor`` of their weight (a prior's strength)."""
        self._ready()
        self.rbd_.discount(factor)
        if self.n_samples_seen_:
            self.residual_.discount(factor)
        return self

    @property
    def n_receptive_fields_(self) -> np.ndarray:
        """The residual LWPR's receptive fields per output."""
        self._ready()
        return self.residual_.n_receptive_fields_

    def receptive_fields(self, output: int = 0) -> list[dict[str, Any]]:
        """The residual LWPR's receptive fields of one output."""
        self._ready()
        return self.residual_.receptive_fields(output)


class RBDISSGPR(SemiParametric):
    """Rigid-body mean + I-SSGPR on the residual (``rbd-issgpr``)."""

    _residual_class = ISSGPR
    _residual_task = ("norm_in", "norm_out")
    abilities = frozenset({Ability.PREDICT_ONE, Ability.UPDATE_ONE, Ability.SAVE})


def _part_defaults(cls: type, own: tuple[str, ...]) -> dict:
    return {k: v for k, v in cls().get_params().items() if k not in own}


def semiparametric_settings(cls: type[SemiParametric], robot_settings) -> Any:
    """``spec -> settings`` of a semi-parametric learner: both parts' full settings (so a changed
    default of either makes a stored run stale), the residual's with its robot settings."""

    def settings(spec) -> dict:
        return {
            "rbd": {**_part_defaults(RigidBodyLearner, _RBD_OWN), **rbd_settings(spec)},
            "residual": {**_part_defaults(cls._residual_class, cls._residual_task),
                         **robot_settings(spec)},  # fmt: skip
        }

    return settings


rbd_lwpr_settings = semiparametric_settings(RBDLWPR, lwpr_settings)
rbd_issgpr_settings = semiparametric_settings(RBDISSGPR, issgpr_settings)


def _factory(cls: type[SemiParametric], settings):
    def factory(spec, traj) -> SemiParametric:
        rbd = default_rbd(spec)
        return cls(arm=rbd.arm, norm_in=norm_in_for(traj), norm_out=rbd.norm_out,
                   **settings(spec))  # fmt: skip

    factory.__doc__ = f"The default {cls.__name__} of a robot spec for a task."
    return factory


default_rbd_lwpr = _factory(RBDLWPR, rbd_lwpr_settings)
default_rbd_issgpr = _factory(RBDISSGPR, rbd_issgpr_settings)
