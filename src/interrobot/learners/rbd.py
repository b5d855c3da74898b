"""``rbd``: rigid-body inverse dynamics, its parameters identified online (recursive least squares).

The torque of an arm of n hinge joints is linear in its dynamic parameters θ (13 per joint):

    τ = Y(q, q̇, q̈) θ,   θ = (π₁ … πₙ, d₁ … dₙ, f₁ … fₙ, a₁ … aₙ),

with πᵢ the 10 inertial parameters of link i (mass m, first moment m·c, rotational inertia about
the joint frame's origin: Pinocchio's ``Inertia.toDynamicParameters`` order), dᵢ the viscous
friction (MuJoCo's ``damping``), fᵢ the Coulomb friction (``frictionloss``) and aᵢ the rotor
inertia (``armature``). Y's inertial columns are Pinocchio's joint-torque regressor
(``pinocchio.computeJointTorqueRegressor``); the friction and armature columns are q̇ᵢ,
clip((q̇ᵢ + q̈ᵢ/bᵢ) / wᵢ, ±1) and q̈ᵢ. The Coulomb column is MuJoCo's own frictionloss: a soft
constraint, whose torque in ``mj_inverse`` is clip(D·(q̈ + b·q̇), ±frictionloss), i.e. the
frictionloss times the column with w = frictionloss / (D·b); b and D follow from the joint's
``solref``/``solimp`` and are the card's (:func:`describe_model`), w is at least
``coulomb_velocity``. With the card's parameters the regressor gives ``mj_inverse``'s
``qfrc_inverse`` exactly (tests/test_rbd.py); an identified frictionloss keeps the card's w.

The Pinocchio model is built from the compiled MuJoCo model of the robot spec the run is given
(the card the user has, :func:`arm_description`), body by body: same joints in the same order,
same gravity, the inertias MuJoCo computed (from geoms or meshes when the MJCF gives none), the
bodies of locked gripper joints carried by their link (``robots/adapt.py``), a card's damping
overrides. ``pinocchio.buildModelFromMJCF`` reads the raw file instead, which for Menagerie
arms has the gripper's joints (docs/learners.md, "rbd").

Identification is exponentially weighted recursive least squares with the nominal parameters θ₀
(the card's MJCF) as prior: after N samples θ minimises

    Σᵢ λ^(N−i) ‖(τᵢ − Yᵢθ) / τ_lim‖² + λᴺ w ‖(θ − θ₀) / s‖²,

λ = ``forgetting``, w = ``prior_weight``, s the parameter scales (:func:`parameter_scales`),
τ_lim = ``norm_out`` (the torque limits). Directions the task does not excite stay at the prior.
With ``consistency="project"`` the torque is predicted with θ projected onto physically
consistent parameters (:func:`project_consistent`: every link's pseudo-inertia positive
semi-definite, friction and armature ≥ 0); the recursion keeps its unconstrained estimate, which
stays the least-squares solution above.

Example (the nominal model predicts before any sample; a sample updates it):
    >>> from interrobot.robots import get_spec
    >>> model = default_rbd(get_spec("planar2"))
    >>> x = np.zeros(6)  # at rest at q = 0
    >>> tau = model.predict_one(x)  # the card's gravity torques [N·m]
    >>> model.update_one(x, 1.1 * tau)
    >>> model.n_samples_seen_
    1
"""

from __future__ import annotations

import json
import os
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
from numba import njit
from sklearn.base import BaseEstimator, RegressorMixin

from interrobot.exceptions import (
    InvalidInputError,
    InvalidModelError,
    InvalidParameterError,
    NotFittedError,
)
from interrobot.learners.base import Ability
from interrobot.robots import load_robot
from interrobot.robots.spec import RobotSpec
from interrobot.storage import json_types, load_npz_checked, save_npz_atomic
from interrobot.validation import Interval, Real, StrOptions, validate_params

__all__ = [
    "N_LINK",
    "RigidBodyLearner",
    "arm_description",
    "default_rbd",
    "describe_model",
    "nominal_parameters",
    "parameter_scales",
    "project_consistent",
    "rbd_settings",
]

#: Inertial parameters per link, and parameters per joint (inertial + viscous, Coulomb, armature).
N_LINK = 10
N_JOINT = N_LINK + 3

FILE_FORMAT = "interrobot-rbd"
FILE_VERSION = 1


# ---------------------------------------------------------------------------- the arm's model
def arm_description(spec: RobotSpec) -> dict:
    """The kinematics and nominal dynamic parameters of a robot spec's arm, as the Robot
    simulates it from that spec (:func:`describe_model` of its compiled MuJoCo model)."""
    return describe_model(load_robot(spec).model)


def _pose(quat: np.ndarray, pos: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    T[:3, :3] = R.reshape(3, 3)
    T[:3, 3] = pos
    return T


def describe_model(m: mujoco.MjModel) -> dict:
    """A fixed-base arm of hinge joints (a Robot's model) as plain lists (JSON, ``.npz``):

    joints: names; parent: each joint's parent joint (−1: the world); rotation (n, 3, 3) and
    translation (n, 3): each joint's frame in its parent joint's frame at q = qpos0; axis (n, 3);
    qpos0 (n,); gravity (3,); inertia (n, 10): each link's parameters in its joint's frame (the
    bodies it carries summed); damping, frictionloss, armature (n,); gravcomp (n,): the
    fraction of each link's weight MuJoCo cancels.

    A hinge rotates about its axis through ``jnt_pos`` by q − qpos0 (MuJoCo's convention); the
    joint frame sits at ``jnt_pos`` with the body's orientation.

    Raises:
        InvalidModelError: joint springs (stiffness), or bodies of one link with different
            gravcomp (not a rigid-body parameter model).
    """
    n = int(m.nv)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}" for j in range(n)]
    if np.any(m.jnt_stiffness != 0):
        springs = [names[j] for j in np.flatnonzero(m.jnt_stiffness)]
        raise InvalidModelError(f"rbd: joints {springs} have springs (stiffness), not modelled")
    parent, frames, inertia = [], [], np.zeros((n, N_LINK))
    gravcomp = np.full(n, np.nan)
    hang = {0: (-1, np.eye(4))}  # body -> (joint it hangs on, body frame in that joint's frame)
    for b in range(1, m.nbody):
        joint, T = hang[int(m.body_parentid[b])]
        T = T @ _pose(m.body_quat[b], m.body_pos[b])
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            frames.append(T @ _pose([1, 0, 0, 0], m.jnt_pos[j]))
            parent.append(joint)
            joint, T = j, _pose([1, 0, 0, 0], -m.jnt_pos[j])
        hang[b] = (joint, T)
        if joint < 0 or m.body_mass[b] == 0:
            continue  # welded to the world, or massless
        C = T @ _pose(m.body_iquat[b], m.body_ipos[b])
        I_c = C[:3, :3] @ np.diag(m.body_inertia[b]) @ C[:3, :3].T
        inertia[joint] += pin.Inertia(float(m.body_mass[b]), C[:3, 3], I_c).toDynamicParameters()
        gc = float(m.body_gravcomp[b])
        if not np.isnan(gravcomp[joint]) and gc != gravcomp[joint]:
            raise InvalidModelError(
                f"rbd: the bodies of joint {names[joint]!r}'s link have different gravcomp"
            )
        gravcomp[joint] = gc
    gravity = np.zeros(3) if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY else (
        np.array(m.opt.gravity))  # fmt: skip
    frames = np.array(frames)
    b, D = _friction_constraint(m)
    return json_types(
        dict(
            joints=names,
            parent=parent,
            rotation=frames[:, :3, :3],
            translation=frames[:, :3, 3],
            axis=np.array(m.jnt_axis),
            qpos0=np.array(m.qpos0),
            gravity=gravity,
            inertia=inertia,
            damping=np.array(m.dof_damping),
            frictionloss=np.array(m.dof_frictionloss),
            armature=np.array(m.dof_armature),
            gravcomp=np.nan_to_num(gravcomp),
            friction_b=b,
            friction_width=np.array(m.dof_frictionloss) / (D * b),
        )
    )


def _friction_constraint(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(b, D) of each joint's frictionloss constraint, from its solref and solimp: in
    ``mj_inverse`` its torque is clip(D·(q̈ + b·q̇), ±frictionloss) (a soft constraint without
    position error: reference acceleration −b·q̇, impedance d₀, regularisation
    R = (1 − d₀)/d₀ · dof_invweight0, D = 1/R; MuJoCo's documentation, "Solver parameters")."""
    ref, imp = np.array(m.dof_solref, dtype=float), np.array(m.dof_solimp, dtype=float)
    d0, dmax = np.clip(imp[:, 0], 1e-4, 0.9999), np.clip(imp[:, 1], 1e-4, 0.9999)
    d0 = np.where((imp[:, 2] <= 1e-15) | (d0 == dmax), 0.5 * (d0 + dmax), d0)
    tc = ref[:, 0]
    if not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE:
        tc = np.where(tc > 0, np.maximum(tc, 2 * m.opt.timestep), tc)
    b = np.where(tc > 0, 2 / (dmax * np.where(tc > 0, tc, 1)), -ref[:, 1] / dmax)
    return b, d0 / ((1 - d0) * np.array(m.dof_invweight0))


def pinocchio_model(arm: dict) -> pin.Model:
    """The Pinocchio model of an :func:`describe_model` arm (joint i+1 is MuJoCo joint i), its
    links' inertias the nominal ones."""
    model = pin.Model()
    model.gravity = pin.Motion(np.r_[arm["gravity"], 0.0, 0.0, 0.0])
    for j, name in enumerate(arm["joints"]):
        placement = pin.SE3(np.array(arm["rotation"][j]), np.array(arm["translation"][j]))
        joint = pin.JointModelRevoluteUnaligned(np.array(arm["axis"][j], dtype=float))
        jid = model.addJoint(arm["parent"][j] + 1, joint, placement, name)
        inertia = pin.Inertia.FromDynamicParameters(np.array(arm["inertia"][j], dtype=float))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    return model


def nominal_parameters(arm: dict) -> np.ndarray:
    """θ₀ of an arm: the links' inertial parameters, then damping, frictionloss, armature."""
    return np.concatenate(
        [np.ravel(arm["inertia"]), arm["damping"], arm["frictionloss"], arm["armature"]]
    ).astype(float)


def parameter_scales(arm: dict, norm_out) -> np.ndarray:
    """The unit each parameter's prior deviation is measured in (s above): per link its mass m
    (at least 10⁻³ of the arm's), m·ℓ for the first moments and m·ℓ² for the inertias, with
    ℓ = √(tr I / 2m) (≥ the centre of mass's distance from the joint; ≥ 1 cm); per joint the
    nominal damping, friction and armature, at least 1 % of the torque limit per rad/s, 1 % of
    it and 0.1 % of it per rad/s² [SI]."""
    pi = np.asarray(arm["inertia"], dtype=float)
    m = np.maximum(pi[:, 0], 1e-3 * max(pi[:, 0].sum(), 1e-3))
    trace = pi[:, 4] + pi[:, 6] + pi[:, 9]
    ell = np.maximum(np.sqrt(np.maximum(trace, 0.0) / (2 * m)), 1e-2)
    link = np.column_stack([m, *(3 * [m * ell]), *(6 * [m * ell**2])])
    lim = np.broadcast_to(np.asarray(norm_out, dtype=float), (len(m),))
    floors = (1e-2 * lim, 1e-2 * lim, 1e-3 * lim)
    names = ("damping", "frictionloss", "armature")
    joint = [np.maximum(np.abs(np.asarray(arm[k], dtype=float)), f)
             for k, f in zip(names, floors, strict=True)]  # fmt: skip
    return np.concatenate([link.ravel(), *joint])


# ------------------------------------------------------------------ physical consistency
#: Pinocchio's order of the inertia entries in a link's 10 parameters (indices 4-9).
_SYM = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))


@njit(cache=True, nogil=True)
def _pseudo_inertia(pi, J):  # pragma: no cover - compiled
    """J = [[Σ, h], [hᵀ, m]] of one link's 10 parameters, Σ = ½ tr(I)·1 − I, h = m·c."""
    I = np.empty((3, 3))
    I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2] = pi[4], pi[5], pi[6], pi[7], pi[8], pi[9]
    I[1, 0], I[2, 0], I[2, 1] = I[0, 1], I[0, 2], I[1, 2]
    half = 0.5 * (I[0, 0] + I[1, 1] + I[2, 2])
    for r in range(3):
        for c in range(3):
            J[r, c] = -I[r, c]
        J[r, r] += half
        J[r, 3] = J[3, r] = pi[1 + r]
    J[3, 3] = pi[0]


@njit(cache=True, nogil=True)
def _project(theta, n, out):  # pragma: no cover - compiled
    """out = θ with every link's pseudo-inertia's negative eigenvalues set to 0 and the
    friction and armature clipped at 0."""
    out[:] = theta
    J = np.empty((4, 4))
    for i in range(n):
        pi = theta[10 * i : 10 * i + 10]
        _pseudo_inertia(pi, J)
        w, V = np.linalg.eigh(J)
        if w[0] >= 0.0:
            continue
        Jp = (V * np.maximum(w, 0.0)) @ V.T
        tr = Jp[0, 0] + Jp[1, 1] + Jp[2, 2]  # I = tr(Σ)·1 − Σ
        o = out[10 * i : 10 * i + 10]
        o[0] = Jp[3, 3]
        o[1], o[2], o[3] = Jp[0, 3], Jp[1, 3], Jp[2, 3]
        o[4], o[5], o[6] = tr - Jp[0, 0], -Jp[0, 1], tr - Jp[1, 1]
        o[7], o[8], o[9] = -Jp[0, 2], -Jp[1, 2], tr - Jp[2, 2]
    for k in range(10 * n, theta.shape[0]):
        out[k] = max(theta[k], 0.0)


def project_consistent(theta: np.ndarray, n: int) -> np.ndarray:
    """θ with each link's pseudo-inertia J = [[Σ, h], [hᵀ, m]] (h = m·c, Σ = ½ tr(I)·1 − I the
    second moment of the mass distribution) projected onto the positive semi-definite cone — its
    negative eigenvalues set to 0, the nearest such J in the Frobenius norm — and damping,
    friction and armature clipped at 0. J ⪰ 0 ⟺ the link's parameters are a physical body's:
    m ≥ 0, the rotational inertia about the centre of mass ⪰ 0 with the triangle inequalities
    (Wensing, Kim & Slotine, RA-L 2018). Consistent parameters come back unchanged."""
    theta = np.ascontiguousarray(theta, dtype=float)
    out = np.empty_like(theta)
    _project(theta, int(n), out)
    return out


@njit(cache=True, nogil=True)
def _rls_step(P, th, phi, e, lam, PH, S):  # pragma: no cover - compiled
    """One exponentially weighted RLS step with n outputs at once, in place: the gain
    K = Pφᵀ(λ + φPφᵀ)⁻¹, θ ← θ + K e, P ← (P − K φP) / λ (kept symmetric)."""
    PH[:] = P @ phi.T
    S[:] = phi @ PH
    for i in range(S.shape[0]):
        S[i, i] += lam
    K = np.linalg.solve(S, PH.T).T
    th += K @ e
    P -= K @ PH.T
    p = P.shape[0]
    for i in range(p):
        for j in range(i, p):
            v = 0.5 * (P[i, j] + P[j, i]) / lam
            P[i, j] = P[j, i] = v


# ------------------------------------------------------------------------------ the learner
class RigidBodyLearner(RegressorMixin, BaseEstimator):
    """Rigid-body inverse dynamics of an arm, its parameters identified online by recursive
    least squares from the nominal ones (module docstring).

    With an ``arm`` the model predicts from the start (the prior is a model): it counts as
    fitted before any sample, so the control loop uses its feed-forward in trial 1.

    Args:
        arm: The arm's kinematics and nominal parameters (:func:`arm_description`); None: none
            (the model cannot be used).
        forgetting: Forgetting factor λ in (0, 1]; 1 = none (a time-invariant arm).
        prior_weight: Weight w of the nominal parameters (in units of one sample's squared
            torque error relative to the torque limits, per parameter scale).
        consistency: ``"project"``: predict with physically consistent parameters
            (:func:`project_consistent`); ``"none"``: with the least-squares estimate as it is.
        coulomb_velocity: Smallest width [rad/s] of the Coulomb term's linear part (the card's
            own is frictionloss / (D·b), module docstring); > 0.
        norm_out: Torque scale(s) of the residuals [N·m] (the torque limits), scalar or (n,).

    Attributes:
        theta_: (13n,) the least-squares estimate of θ (physical units).
        P_: (13n, 13n) its covariance in scaled units (θ / s).
        n_samples_seen_: Samples learned.
    """

    abilities = frozenset(
        {Ability.PREDICT_ONE, Ability.UPDATE_ONE, Ability.SAVE, Ability.DISCOUNT}
    )
    _parameter_constraints: dict = {
        "arm": [dict, None],
        "forgetting": [Interval(Real, 0, 1, closed="right")],
        "prior_weight": [Interval(Real, 0, None, closed="neither")],
        "consistency": [StrOptions({"project", "none"})],
        "coulomb_velocity": [Interval(Real, 0, None, closed="neither")],
        "norm_out": [Interval(Real, 0, None, closed="neither"), "array-like"],
    }

    def __init__(
        self,
        arm: dict | None = None,
        forgetting: float = 1.0,
        prior_weight: float = 1e-3,
        consistency: str = "project",
        coulomb_velocity: float = 1e-4,
        norm_out: Any = 1.0,
    ) -> None:
        self.arm = arm
        self.forgetting = forgetting
        self.prior_weight = prior_weight
        self.consistency = consistency
        self.coulomb_velocity = coulomb_velocity
        self.norm_out = norm_out

    # ------------------------------------------------------------------ state
    def __sklearn_is_fitted__(self) -> bool:
        return self.arm is not None or hasattr(self, "theta_")

    def _start(self) -> None:
        """The prior state: θ = θ₀, P = I / w (built at the first use, after any set_params)."""
        validate_params(self)
        if self.arm is None:
            raise NotFittedError(
                "RigidBodyLearner has no arm: give arm=arm_description(spec) (the 'rbd' "
                "learner's factory does)"
            )
        self._bind()
        n = self.n_outputs_
        self.theta_ = nominal_parameters(self.arm)
        if self.theta_.shape != (N_JOINT * n,):
            raise InvalidInputError(f"arm: {len(self.theta_)} parameters for {n} joints")
        self.P_ = np.eye(N_JOINT * n) / float(self.prior_weight)
        self.n_samples_seen_ = 0

    def _bind(self) -> None:
        """Derived, unsaved state: the Pinocchio model, the scales, the work arrays."""
        n = len(self.arm["joints"])
        self.n_outputs_, self.n_features_in_ = n, 3 * n
        self._model = pinocchio_model(self.arm)
        self._data = self._model.createData()
        self._qpos0 = np.asarray(self.arm["qpos0"], dtype=float)
        self._gravcomp = np.repeat(np.asarray(self.arm["gravcomp"], dtype=float), N_LINK)
        self._has_gravcomp = bool(self._gravcomp.any())
        self._out = np.broadcast_to(np.asarray(self.norm_out, dtype=float), (n,)).copy()
        if self._out.shape != (n,) or np.any(self._out <= 0) or not np.all(np.isfinite(self._out)):
            raise InvalidInputError(f"norm_out must be {n} positive torques, got {self.norm_out}")
        self._scale = parameter_scales(self.arm, self._out)
        self._fb = np.asarray(self.arm["friction_b"], dtype=float)
        self._fw = np.maximum(np.asarray(self.arm["friction_width"], dtype=float),
                              float(self.coulomb_velocity))  # fmt: skip
        self._phi = np.zeros((n, N_JOINT * n))
        self._phi_at = None  # the x (bytes) self._phi holds the regressor of, if any
        p = N_JOINT * n
        self._work = (np.empty((p, n)), np.empty((n, n)))
        self._diag = (np.arange(n), N_LINK * n + np.arange(n))
        self._used = None  # the parameters predictions use (projected), after each change

    def _ready(self) -> None:
        if not hasattr(self, "theta_"):
            self._start()
        elif not hasattr(self, "_model"):
            self._bind()

    def __getstate__(self) -> dict:
        state = dict(super().__getstate__())
        for name in ("_model", "_data", "_phi", "_phi_at", "_used", "_work", "_diag"):
            state.pop(name, None)
        return state

    # ------------------------------------------------------------------ the regressor
    def regressor(self, x: np.ndarray) -> np.ndarray:
        """Y(q, q̇, q̈) of one sample x = (q, q̇, q̈): (n, 13n), τ = Y θ [N·m], a new array."""
        self._ready()
        return self._regressor_at(np.asarray(x, dtype=float)).copy()

    def _regressor_at(self, x: np.ndarray) -> np.ndarray:
        """``regressor(x)`` in the learner's own array (never handed out: ``_regress`` writes
        only its non-zero entries), computed again only for a new x: an update and the
        prediction after it at the same sample (the semi-parametric residual's label) share
        one."""
        key = x.tobytes()
        if key != self._phi_at:
            self._regress(x)
            self._phi_at = key
        return self._phi

    def _regress(self, x: np.ndarray) -> np.ndarray:
        n = self.n_outputs_
        q, v, a = x[:n] - self._qpos0, x[n : 2 * n], x[2 * n :]
        phi = self._phi
        m, d = self._model, self._data
        phi[:, : N_LINK * n] = pin.computeJointTorqueRegressor(m, d, q, v, a)
        if self._has_gravcomp:  # MuJoCo cancels that fraction of each link's weight
            g = pin.computeJointTorqueRegressor(m, d, q, 0 * v, 0 * a)
            phi[:, : N_LINK * n] -= g * self._gravcomp
        rows, k = self._diag
        phi[rows, k] = v
        # np.clip's own arithmetic for finite values, without its slower wrapper
        phi[rows, k + n] = np.minimum(np.maximum((v + a / self._fb) / self._fw, -1.0), 1.0)
        phi[rows, k + 2 * n] = a
        return phi

    def _check_x(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_features_in_,) or not np.isfinite(x).all():
            raise InvalidInputError(
                f"x must be {self.n_features_in_} finite values (q, q̇, q̈ of "
                f"{self.n_outputs_} joints); got shape {x.shape}"
            )
        return x

    # ------------------------------------------------------------------ predicting
    @property
    def parameters_(self) -> np.ndarray:
        """The parameters predictions use: ``theta_``, projected with ``consistency="project"``."""
        self._ready()
        if self._used is None:
            n = self.n_outputs_
            self._used = project_consistent(self.theta_, n) if self.consistency == "project" else (
                self.theta_.copy())  # fmt: skip
        return self._used

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """τ [N·m] of one sample x = (q, q̇, q̈), shape (n,)."""
        self._ready()
        return self._regressor_at(self._check_x(x)) @ self.parameters_

    def predict(self, X: Any) -> np.ndarray:
        """τ of rows X (m, 3n): (m, n)."""
        X = self._check_X(X)
        return np.array([self.predict_one(x) for x in X]).reshape(len(X), self.n_outputs_)

    def _check_X(self, X: Any) -> np.ndarray:
        self._ready()
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise InvalidInputError(
                f"X must have {self.n_features_in_} columns (q, q̇, q̈ of {self.n_outputs_} "
                f"joints); got shape {X.shape}"
            )
        return X

    # ------------------------------------------------------------------ learning
    def fit(self, X: Any, y: Any) -> RigidBodyLearner:
        """Start again from the prior, then ``partial_fit(X, y)``."""
        for name in [k for k in vars(self) if k.endswith("_") and not k.startswith("__")]:
            delattr(self, name)
        return self.partial_fit(X, y)

    def partial_fit(self, X: Any, y: Any) -> RigidBodyLearner:
        """Learn samples X (m, 3n), y (m, n), in order: the batch solution of the m
        recursive updates (the information form, one solve)."""
        X = self._check_X(X)
        Y = np.asarray(y, dtype=float)
        n = self.n_outputs_
        if Y.shape != (len(X), n) or not np.all(np.isfinite(Y)) or not np.all(np.isfinite(X)):
            raise InvalidInputError(
                f"X and y must be finite with y of shape ({len(X)}, {n}); got {Y.shape}"
            )
        if len(X) == 1:
            self.update_one(X[0], Y[0])
            return self
        lam = float(self.forgetting)
        s, out = self._scale, self._out
        A = np.linalg.inv(self.P_) * lam ** len(X)
        b = A @ (self.theta_ / s)
        for i, (x, t) in enumerate(zip(X, Y, strict=True)):
            phi = self._regressor_at(x) * s / out[:, None]
            w = lam ** (len(X) - 1 - i)
            A += w * (phi.T @ phi)
            b += w * (phi.T @ (t / out))
        self.P_ = _sym(np.linalg.inv(A))
        self.theta_ = np.linalg.solve(A, b) * s
        self.n_samples_seen_ += len(X)
        self._used = None
        return self

    def update_one(self, x: np.ndarray, y: np.ndarray) -> None:
        """One recursive least-squares step with the sample (x, τ): O((13n)²·n)."""
        self._ready()
        y = np.asarray(y, dtype=float)
        if y.shape != (self.n_outputs_,) or not np.isfinite(y).all():
            raise InvalidInputError(f"y must be {self.n_outputs_} finite torques; got {y}")
        s, out = self._scale, self._out
        phi = self._regressor_at(self._check_x(x)) * s / out[:, None]
        th = self.theta_ / s
        _rls_step(self.P_, th, phi, y / out - phi @ th, float(self.forgetting), *self._work)
        self.theta_ = th * s
        self.n_samples_seen_ += 1
        self._used = None

    def discount(self, factor: float) -> RigidBodyLearner:
        """Let the data (and prior) seen so far count as ``factor`` of their weight against new
        data: P ← P / factor, θ unchanged (one forgetting step of λ = factor without a sample).
        """
        self._ready()
        f = float(factor)
        if not 0 < f <= 1:
            raise InvalidInputError(f"discount factor must be in (0, 1], got {factor!r}")
        self.P_ = self.P_ / f
        return self

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike) -> None:
        """Write an ``interrobot-rbd`` ``.npz`` (format in docs/learners.md), atomically."""
        self._ready()
        meta = dict(format=FILE_FORMAT, version=FILE_VERSION, params=json_types(self.get_params()),
                    n_samples_seen=int(self.n_samples_seen_))  # fmt: skip
        save_npz_atomic(path, meta_json=np.array(json.dumps(meta)), theta=self.theta_, P=self.P_)

    @classmethod
    def load(cls, path: str | os.PathLike) -> RigidBodyLearner:
        """Read a model written by :meth:`save`; it predicts exactly as the saved one.

        Raises:
            InvalidInputError: not such a file, another version, or inconsistent contents.
        """
        where = os.fspath(path)
        a = load_npz_checked(where, ("meta_json", "theta", "P"))
        meta = json.loads(str(a["meta_json"]))
        if meta.get("format") != FILE_FORMAT or meta.get("version") != FILE_VERSION:
            raise InvalidInputError(f"{where!r} is not an {FILE_FORMAT} file of version 1")
        model = cls(**meta["params"])
        model.set_state(a["theta"], a["P"], meta["n_samples_seen"], where)
        return model

    def set_state(self, theta: np.ndarray, P: np.ndarray, n_samples: int, where: str) -> None:
        """Take a saved estimate (``theta_``, ``P_``, samples seen) read from ``where``.

        Raises:
            InvalidInputError: shapes that do not fit the arm, or non-finite values.
        """
        self._start()
        p = len(self.theta_)
        if theta.shape != (p,) or P.shape != (p, p) or not (
            np.all(np.isfinite(theta)) and np.all(np.isfinite(P))
        ):
            raise InvalidInputError(f"{where!r}: theta or P does not fit the arm's {p} parameters")
        self.theta_, self.P_ = theta.astype(float), np.ascontiguousarray(P, dtype=float)
        self.n_samples_seen_ = int(n_samples)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = False
        return tags


def _sym(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


def rbd_settings(spec: RobotSpec) -> dict:
    """rbd's settings beyond the class defaults: a card's ``[learners.rbd]`` section (the same
    defaults for every robot; an unknown setting is refused in one line naming the card)."""
    section = spec.learner_section("rbd")
    valid = sorted(set(RigidBodyLearner().get_params()) - {"arm", "norm_out"})
    unknown = sorted(set(section) - set(valid))
    if unknown:
        raise InvalidParameterError(
            f"{spec.card_path or spec.name}: [learners.rbd] has no setting "
            f"{', '.join(unknown)}; rbd's settings are: {', '.join(valid)}"
        )
    return section


def default_rbd(spec: RobotSpec, traj=None) -> RigidBodyLearner:
    """The ``rbd`` learner of a robot spec: its card's arm as the prior, residuals scaled by
    its torque limits. The trajectory is not used (nothing is derived from the task)."""
    robot = load_robot(spec)
    return RigidBodyLearner(
        arm=describe_model(robot.model), norm_out=robot.torque_limits.copy(), **rbd_settings(spec)
    )
