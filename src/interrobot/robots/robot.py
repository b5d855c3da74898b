"""A torque-controlled robot arm simulated in MuJoCo.

The :class:`Robot` steps one control period (10 ms by default) at a time. Inside the period the
physics runs at its own rate (1 ms) and the PID feedback runs at that rate too: its proportional and
derivative parts are folded into MuJoCo's actuator bias (``force = ctrl - Kp q - Kd q̇``, clipped at
the torque limit by ``forcerange``), so MuJoCo evaluates them on the measured state at every physics
step without a Python call per term. The integral part is updated once per control period; with
the paper's I gain of 0.01 its contribution is tiny either way.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from importlib.resources import files

import mujoco
import numpy as np

from interrobot.exceptions import (
    InvalidInputError,
    InvalidModelError,
    InvalidParameterError,
    SimulationDivergedError,
    UnreachableTargetError,
)
from interrobot.robots.adapt import apply_overrides, arm_model
from interrobot.robots.mjcf import servo_actuators, torque_limits_from_model
from interrobot.robots.spec import PIDGains, RobotSpec


@dataclass
class StepResult:
    """Measured quantities of one control period, as a real robot's sensors would give them.

    q: Joint positions at the start of the period [rad], shape (n,).
    qd: Joint velocities at the start of the period [rad/s], shape (n,).
    qdd: Mean acceleration over the period, (q̇_end - q̇_start) / period [rad/s²], shape (n,).
    tau: Mean applied (clipped) torque over the period [N·m], shape (n,).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


class Robot:
    """A fixed-base arm whose every degree of freedom is a hinge joint driven by a torque motor.

    Args:
        model: A compiled MuJoCo model (copied; the original is left untouched).
        ee_site: Name of the end-effector site.
        pid: Joint-space PID gains (scalar: every joint; or one per joint).
        torque_limits: Per-joint torque limit [N·m], shape (n,) or scalar; ``None`` reads the
            model: an actuator's ``forcerange``, else its joint's ``actuatorfrcrange``, else a
            ``<motor>``'s ``ctrlrange`` times its gear.
        control_dt: Control period [s]: the rate of feed-forward prediction and learning updates.
        name: A name for messages.
        home: Nominal posture [rad], the IK seed and posture target; ``None`` reads the model's
            ``home`` keyframe, else uses the middle of the joint ranges.
        posture_weight: Weight of the IK null-space posture term (redundant arms).
        velocity_limits: Per-joint speed limit [rad/s], scalar or (n,), > 0 (inf: none);
            ``None`` reads the model's ``velocity_limit:<joint>`` custom numerics (see
            :func:`velocity_limits_of`), inf where a joint has none. Not simulated: desired
            trajectories are checked against them (:func:`interrobot.trajectories.check_speed`).
        convert_actuators: Drive the joints of position/velocity servo actuators with torque
            motors (otherwise such a model is refused: their ``ctrlrange`` is no torque).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        ee_site: str,
        pid: PIDGains,
        torque_limits: float | np.ndarray | None = None,
        control_dt: float = 0.01,
        name: str = "robot",
        home: np.ndarray | None = None,
        posture_weight: float = 0.0,
        velocity_limits: float | np.ndarray | None = None,
        convert_actuators: bool = False,
    ) -> None:
        self.name = name
        self.convert_actuators = bool(convert_actuators)
        self.model = _copy_model(model)
        m = self.model
        self._validate_joints()
        self.n_dof = int(m.nv)
        self.site_id = _site_id(m, ee_site, name)
        self.ee_site = ee_site
        self.joint_names = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)
        ]
        self.q_lower = m.jnt_range[:, 0].copy()
        self.q_upper = m.jnt_range[:, 1].copy()
        self.torque_limits = self._resolve_torque_limits(torque_limits)
        self.velocity_limits = self._resolve_velocity_limits(velocity_limits)
        if not isinstance(pid, PIDGains):
            raise InvalidParameterError(
                f"pid of {name!r} must be a PIDGains(p=..., i=..., d=...); got {pid!r}"
            )
        self.pid = pid
        # A scalar gain stays a float (the paper robots' arithmetic), a per-joint one an array.
        self._kp, self._ki, self._kd = (pid.gain(g, self.n_dof) for g in ("p", "i", "d"))
        self.physics_dt = float(m.opt.timestep)
        if control_dt <= 0 or not np.isfinite(control_dt):
            raise InvalidParameterError(
                f"control_dt must be a positive time in s, got {control_dt}"
            )
        ratio = control_dt / self.physics_dt
        self.n_substeps = int(round(ratio))
        if self.n_substeps < 1 or abs(ratio - self.n_substeps) > 1e-9:
            raise InvalidParameterError(
                f"control_dt={control_dt} s must be a whole multiple of the physics step "
                f"{self.physics_dt} s"
            )
        self.control_dt = self.n_substeps * self.physics_dt
        self.home = self._resolve_home(home)
        self.posture_weight = float(posture_weight)
        self._setup_actuators()
        self.data = mujoco.MjData(m)  # the simulation
        self._kin = mujoco.MjData(m)  # scratch data for kinematics, so queries never disturb it
        self._integral = np.zeros(self.n_dof)
        self._forces = np.zeros((self.n_substeps, self.n_dof))
        self._ff_bound = 1e3 * self.torque_limits
        self._jac = np.zeros((3, self.n_dof))
        #: Sensors and motors between the controller and the arm (``interrobot.realism``);
        #: None: the ideal ones (exact states and torques).
        self.hardware = None
        self.reset(self.home)

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_mjcf(
        cls,
        path: str | os.PathLike | mujoco.MjSpec,
        *,
        ee_site: str,
        pid: PIDGains,
        torque_limits: float | np.ndarray | None = None,
        **kwargs,
    ) -> Robot:
        """Load a user's arm from an MJCF file (meshes are found relative to it) or a
        ``mujoco.MjSpec``, validated with clear errors."""
        if isinstance(path, mujoco.MjSpec):
            return cls.from_model(
                path, ee_site=ee_site, pid=pid, torque_limits=torque_limits, **kwargs
            )
        try:
            path = os.fspath(path)
        except TypeError:
            raise InvalidParameterError(f"MJCF path must be a file path; got {path!r}") from None
        if os.path.isdir(path):
            raise InvalidModelError(f"MJCF path {path!r} is a folder, not an MJCF file")
        if not os.path.isfile(path):
            raise InvalidModelError(f"MJCF file {path!r} does not exist")
        try:
            model = mujoco.MjModel.from_xml_path(path)
        except ValueError as exc:  # MuJoCo reports parse and compile errors as ValueError
            raise InvalidModelError(f"MJCF file {path!r} could not be compiled: {exc}") from None
        kwargs.setdefault("name", os.path.splitext(os.path.basename(path))[0])
        return cls(model, ee_site=ee_site, pid=pid, torque_limits=torque_limits, **kwargs)

    @classmethod
    def from_model(
        cls, model: mujoco.MjModel | mujoco.MjSpec, *, ee_site: str, pid: PIDGains, **kwargs
    ) -> Robot:
        """A Robot from a compiled ``mujoco.MjModel`` or a ``mujoco.MjSpec`` (compiled here)."""
        if isinstance(model, mujoco.MjSpec):
            try:
                model = model.compile()
            except ValueError as exc:
                msg = " ".join(str(exc).split())
                raise InvalidModelError(f"MjSpec could not be compiled: {msg}") from None
        if not isinstance(model, mujoco.MjModel):
            raise InvalidModelError(
                f"expected a mujoco.MjModel or mujoco.MjSpec, got {type(model).__name__}"
            )
        return cls(model, ee_site=ee_site, pid=pid, **kwargs)

    @classmethod
    def from_spec(cls, spec: RobotSpec, **kwargs) -> Robot:
        """Build a registry robot (see :mod:`interrobot.robots.registry`) or a card's robot
        (:mod:`interrobot.robots.card`; its model is rebuilt from the MJCF text it carries)."""
        if spec.mjcf_xml is not None:
            model = arm_model(spec.mjcf_xml, spec.mjcf_assets, spec.ee_site, robot=spec.name).model
            apply_overrides(
                model,
                joint_damping=spec.joint_damping,
                joint_ranges=spec.joint_ranges,
                robot=spec.name,
            )
            kwargs.setdefault("home", spec.home)
            kwargs.setdefault("torque_limits", spec.torque_limits)
            kwargs.setdefault("convert_actuators", spec.convert_actuators)
        else:

            path = files("interrobot.robots") / "assets" / spec.xml
            model = mujoco.MjModel.from_xml_path(str(path))
        kwargs.setdefault("posture_weight", spec.posture_weight)
        robot = cls(
            model,
            ee_site=spec.ee_site,
            pid=spec.pid,
            name=spec.name,
            **kwargs,
        )
        robot.card_hash = spec.card_hash  # named in its trial logs (None: a registry robot)
        return robot

    def _validate_joints(self) -> None:
        m = self.model
        hinge = mujoco.mjtJoint.mjJNT_HINGE
        if m.njnt == 0 or m.nu == 0:
            raise InvalidModelError(
                f"model {self.name!r} has no actuated hinge joints: a Robot needs one torque "
                "motor per hinge joint"
            )
        bad = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            for j in range(m.njnt)
            if m.jnt_type[j] != hinge
        ]
        if bad:
            raise InvalidModelError(
                f"model {self.name!r} has non-hinge joints {bad}: only fixed-base arms of hinge "
                "joints are supported"
            )
        self._actuator_joint = self._actuator_joints()
        self._validate_couplings()
        if not np.all(m.jnt_limited):
            free = [
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
                for j in range(m.njnt)
                if not m.jnt_limited[j]
            ]
            raise InvalidModelError(
                f"model {self.name!r}: joints {free} have no range and IK needs one: "
                "'interrobot setup' gives them one (--continuous-range), a card: [joint_ranges] "
                "NAME = [lower, upper]"
            )

    def _actuator_joints(self) -> np.ndarray:
        """The joint each actuator drives: one actuator per hinge joint, in any order (the motors
        are rebuilt in joint order by ``_setup_actuators``); anything else is refused naming the
        actuator or the joint."""
        m = self.model
        obj = mujoco.mjtObj

        def name(kind, i):
            return mujoco.mj_id2name(m, kind, i) or f"#{i}"

        joints = np.empty(m.nu, dtype=int)
        for a in range(m.nu):
            trn = mujoco.mjtTrn(int(m.actuator_trntype[a]))
            if trn == mujoco.mjtTrn.mjTRN_TENDON:
                t = int(m.actuator_trnid[a, 0])
                over = [
                    name(obj.mjOBJ_JOINT, int(m.wrap_objid[w]))
                    for w in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t])
                    if m.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT
                ]
                raise InvalidModelError(
                    f"model {self.name!r}: actuator {name(obj.mjOBJ_ACTUATOR, a)!r} drives tendon "
                    f"{name(obj.mjOBJ_TENDON, t)!r} (joints {over}), not a joint: a Robot needs "
                    "one torque motor on each hinge joint (joint=\"...\" in the actuator)"
                )
            if trn != mujoco.mjtTrn.mjTRN_JOINT:
                raise InvalidModelError(
                    f"model {self.name!r}: actuator {name(obj.mjOBJ_ACTUATOR, a)!r} has a "
                    f"{trn.name[6:].lower()} transmission, not a joint: a Robot needs one torque "
                    "motor on each hinge joint (joint=\"...\" in the actuator)"
                )
            joints[a] = int(m.actuator_trnid[a, 0])
        for j in range(m.njnt):
            on = [name(obj.mjOBJ_ACTUATOR, a) for a in np.flatnonzero(joints == j)]
            if len(on) != 1:
                raise InvalidModelError(
                    f"model {self.name!r}: joint {name(obj.mjOBJ_JOINT, j)!r} is driven by "
                    f"{len(on)} actuators {on}: a Robot needs exactly one torque motor per hinge "
                    "joint" + (" (remove all but one)" if on else "")
                )
        return joints

    def _validate_couplings(self) -> None:
        """Refuse what couples joints or filters torques: the controller is one PID per joint
        with the torque applied directly, and learning assumes one torque per joint."""
        m = self.model
        obj = mujoco.mjtObj
        if m.neq:
            eqs = [
                f"{mujoco.mjtEq(int(m.eq_type[e])).name[5:].lower()} "
                f"{mujoco.mj_id2name(m, obj.mjOBJ_EQUALITY, e) or f'#{e}'}"
                for e in range(m.neq)
            ]
            raise InvalidModelError(
                f"model {self.name!r} has equality constraints ({', '.join(eqs)}): they couple "
                "joints or bodies, which the per-joint controller cannot handle; remove them"
            )
        effects = ("stiffness", "damping", "frictionloss", "armature", "stiffnesspoly",
                   "dampingpoly")
        coupled = [
            mujoco.mj_id2name(m, obj.mjOBJ_TENDON, t) or f"#{t}"
            for t in range(m.ntendon)
            if m.tendon_limited[t]
            or any(np.any(getattr(m, "tendon_" + f, np.zeros((m.ntendon, 1)))[t]) for f in effects)
        ]
        if coupled:
            raise InvalidModelError(
                f"model {self.name!r} has tendons {coupled} with limits, springs, damping, "
                "friction or armature: they couple joints, which the per-joint controller cannot "
                "handle; remove them"
            )
        filtered = [
            mujoco.mj_id2name(m, obj.mjOBJ_ACTUATOR, a) or f"#{a}"
            for a in range(m.nu)
            if m.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE
        ]
        if filtered:
            raise InvalidModelError(
                f"model {self.name!r}: actuators {filtered} have activation dynamics (dyntype): "
                "a Robot needs plain torque motors"
            )
        if m.nv != m.njnt or m.nflex:
            raise InvalidModelError(
                f"model {self.name!r} has {m.nv} degrees of freedom for {m.njnt} joints "
                "(flexes or other deformables): only arms of hinge joints are supported"
            )

    def _resolve_torque_limits(self, torque_limits) -> np.ndarray:
        m = self.model
        if torque_limits is None:
            limits = np.empty(m.nu)
            limits[self._actuator_joint] = torque_limits_from_model(
                m, self.name, self.convert_actuators
            )
        else:
            if servo_actuators(m) and not self.convert_actuators:
                torque_limits_from_model(m, self.name)  # raises, naming the fix
            return self._check_torque_limits(torque_limits)
        if not np.all(np.isfinite(limits)) or np.any(limits <= 0):
            raise InvalidModelError(
                f"torque limits of {self.name!r} must be positive and finite, got {limits}"
            )
        return limits

    def _resolve_velocity_limits(self, limits) -> np.ndarray:
        n = self.n_dof
        if limits is None:
            return velocity_limits_of(self.model, self.name)
        what = f"velocity_limits of {self.name!r}"
        try:
            v = np.asarray(limits, dtype=float)
        except (TypeError, ValueError):
            v = np.array(np.nan)
        if isinstance(limits, str | bytes) or v.ndim > 1 or (v.ndim == 1 and v.shape != (n,)):
            raise InvalidParameterError(
                f"{what} must be a number or one per joint ({n}) [rad/s]; got {limits!r}"
            )
        v = np.broadcast_to(v, (n,)).copy()
        if not (v > 0).all():  # NaN fails too; inf means no limit
            raise InvalidParameterError(f"{what} must be > 0 [rad/s] (inf: none); got {v.tolist()}")
        return v

    def _check_torque_limits(self, torque_limits) -> np.ndarray:
        n = self.n_dof
        what = f"torque_limits of {self.name!r}"
        if isinstance(torque_limits, str | bytes) or np.iscomplexobj(torque_limits):
            raise InvalidParameterError(
                f"{what} must be a number or one number per joint [N·m]; got {torque_limits!r}"
            )
        try:
            limits = np.asarray(torque_limits, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"{what} must be a number or one number per joint [N·m]; got {torque_limits!r}"
            ) from None
        if limits.ndim == 0:
            limits = np.full(n, float(limits))
        if limits.shape != (n,):
            raise InvalidParameterError(
                f"{what} must be a scalar or have shape ({n},), one per actuated joint; got "
                f"shape {limits.shape}"
            )
        if not (np.isfinite(limits).all() and (limits > 0).all()):
            raise InvalidParameterError(
                f"{what} must be finite and > 0 [N·m]; got {limits.tolist()}"
            )
        return limits.copy()

    def _resolve_home(self, home) -> np.ndarray:
        what = "home"
        if home is None:
            # The MJCF's keyframe is the one source of a model's home (as in Menagerie).
            key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "home")
            if key < 0:
                return 0.5 * (self.q_lower + self.q_upper)
            home, what = self.model.key_qpos[key].copy(), "the MJCF's 'home' keyframe"
        home = np.asarray(home, dtype=float)
        if home.shape != (self.n_dof,):
            raise InvalidParameterError(
                f"home must have shape ({self.n_dof},) for {self.name!r}, got {home.shape}"
            )
        # A home outside the ranges would be clipped by IK and mirror the stars (issue 23).
        slack = 1e-9 * np.maximum(1.0, self.q_upper - self.q_lower)
        out = np.flatnonzero((home < self.q_lower - slack) | (home > self.q_upper + slack))
        if out.size:
            j = int(out[0])
            raise InvalidModelError(
                f"{self.name!r}: {what} puts joint {self.joint_names[j]!r} at {home[j]:.4g} rad, "
                f"outside its range [{self.q_lower[j]:.4g}, {self.q_upper[j]:.4g}]: fix the "
                "keyframe, or give home (a card's home = [...])"
            )
        return home.copy()

    def _setup_actuators(self) -> None:
        """Turn the motors into PD servos whose set-point is carried by ``ctrl``."""
        m = self.model
        m.actuator_trnid[:, 0] = np.arange(m.nu)  # actuator j drives joint j from here on
        m.actuator_dyntype[:] = mujoco.mjtDyn.mjDYN_NONE  # a converted servo's filter goes too
        m.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
        m.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
        m.actuator_gainprm[:, :] = 0.0
        m.actuator_gainprm[:, 0] = 1.0
        m.actuator_gear[:, :] = 0.0
        m.actuator_gear[:, 0] = 1.0
        m.actuator_biasprm[:, :] = 0.0
        m.actuator_biasprm[:, 1] = -self._kp
        m.actuator_biasprm[:, 2] = -self._kd
        m.actuator_ctrllimited[:] = 0
        m.actuator_forcelimited[:] = 1
        m.actuator_forcerange[:, 0] = -self.torque_limits
        m.actuator_forcerange[:, 1] = self.torque_limits

    def set_gains(self, pid: PIDGains) -> None:
        """Use new PID gains from the next step on (automatic set-up tries several)."""
        self.pid = pid
        self._kp, self._ki, self._kd = (pid.gain(g, self.n_dof) for g in ("p", "i", "d"))
        self.model.actuator_biasprm[:, 1] = -self._kp
        self.model.actuator_biasprm[:, 2] = -self._kd

    # ------------------------------------------------------------------ simulation
    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Put the simulation at joint state (q, q̇) with time 0 and a cleared PID integral."""
        q = self._check_vector(q, "q")
        qd = np.zeros(self.n_dof) if qd is None else self._check_vector(qd, "qd")
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:] = q
        d.qvel[:] = qd
        mujoco.mj_forward(self.model, d)
        self._integral[:] = 0.0
        if self.hardware is not None:
            self.hardware.reset(self)

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel.copy()

    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint state (q, q̇) the sensors give now (the simulated one, ideally)."""
        if self.hardware is not None:
            return self.hardware.measured()
        return self.data.qpos, self.data.qvel

    @property
    def time(self) -> float:
        return float(self.data.time)

    def step(
        self,
        tau_ff: np.ndarray,
        q_ref: np.ndarray,
        qd_ref: np.ndarray,
    ) -> StepResult:
        """Advance one control period.

        Args:
            tau_ff: Feed-forward torque held over the period [N·m], shape (n,).
            q_ref: PID set-point per physics step [rad], shape (n_substeps, n), or (n,) held.
            qd_ref: Velocity set-point per physics step [rad/s], same shape as ``q_ref``.

        Returns:
            The measured sample of the period.

        Raises:
            SimulationDivergedError: The state became non-finite or MuJoCo warned.
        """
        if self.hardware is not None:
            return self.hardware.step(self, tau_ff, q_ref, qd_ref)
        m, d = self.model, self.data
        q0 = d.qpos.copy()
        qd0 = d.qvel.copy()
        q_first = q_ref[0] if q_ref.ndim == 2 else q_ref
        self._integral += (q_first - q0) * self.control_dt
        # The total torque is clipped at the limit anyway; bounding the feed-forward far beyond it
        # changes nothing for any real command, but keeps an absurd prediction (a poor transfer
        # map can give 1e12 N·m) from reaching MuJoCo, which rejects ctrl above 1e10 as invalid.
        tau_ff = np.minimum(np.maximum(tau_ff, -self._ff_bound), self._ff_bound)  # cheap clip
        # Set-point part of the PD law per physics step, plus the terms held over the period;
        # MuJoCo subtracts Kp q + Kd q̇ of the measured state at every step.
        ctrl = self._kp * q_ref + self._kd * qd_ref + (tau_ff + self._ki * self._integral)
        if ctrl.ndim == 1:
            ctrl = np.broadcast_to(ctrl, (self.n_substeps, self.n_dof))
        forces = self._forces
        ctrl_view, force = d.ctrl, d.actuator_force
        step = mujoco.mj_step
        for ctrl_k, force_k in zip(ctrl, forces, strict=True):  # the hot loop: 2 copies, a step
            ctrl_view[:] = ctrl_k
            step(m, d)
            force_k[:] = force  # the force MuJoCo applied during this step
        self._check_diverged()
        # ndarray.mean's own arithmetic (the sum over axis 0, then a division by the count)
        # without its Python wrapper, which costs more than the sum here.
        tau = np.add.reduce(forces, axis=0) / self.n_substeps
        return StepResult(q0, qd0, (d.qvel - qd0) / self.control_dt, tau)

    def feedback_torque(self, q_ref: np.ndarray, qd_ref: np.ndarray) -> np.ndarray:
        """The PID's command at the current state [N·m], shape (n,): Kp (q_ref − q) +
        Kd (q̇_ref − q̇) + Ki ∫e, the integral over the periods so far, before the motor's clip
        (what :meth:`step` applies at its first physics step besides the feed-forward, with the
        integral of that period added)."""
        q, qd = self.measured()
        return self._kp * (q_ref - q) + self._kd * (qd_ref - qd) + (
            self._ki * self._integral
        )

    def _check_diverged(self) -> None:
        d = self.data
        warnings = d.warning.number
        if warnings.any() or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(warnings)]
            raise SimulationDivergedError(
                f"simulation of {self.name!r} diverged at t={d.time:.3f} s"
                + (f" (MuJoCo warnings: {', '.join(names)})" if names else " (non-finite state)")
            )

    # ------------------------------------------------------------------ dynamics and kinematics
    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """True joint torques that give acceleration qdd at state (q, q̇), from ``mj_inverse``.

        Includes gravity, Coriolis, armature, joint damping; not the Coulomb friction, which
        MuJoCo treats as a constraint (it is part of what learning must capture).
        """
        k = self._kin
        k.qpos[:] = q
        k.qvel[:] = qd
        k.qacc[:] = qdd
        mujoco.mj_inverse(self.model, k)
        return k.qfrc_inverse.copy()

    def fk(self, q: np.ndarray) -> np.ndarray:
        """End-effector position [m] at joint position q, shape (3,)."""
        k = self._kin
        k.qpos[:] = q
        mujoco.mj_kinematics(self.model, k)
        return k.site_xpos[self.site_id].copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Position Jacobian of the end effector, d x_ee / d q, shape (3, n)."""
        k = self._kin
        k.qpos[:] = q
        mujoco.mj_kinematics(self.model, k)
        mujoco.mj_comPos(self.model, k)
        mujoco.mj_jacSite(self.model, k, self._jac, None, self.site_id)
        return self._jac.copy()

    def motion_dims(self, n_postures: int = 10) -> int:
        """How many directions the end effector can move in at all: the rank of its position
        Jacobians at home and ``n_postures`` postures drawn with seed 0, side by side (2 for an
        arm whose end effector stays in one plane, as a 2-link planar arm's does)."""
        rng = np.random.default_rng(0)
        qs = [self.home] + [rng.uniform(self.q_lower, self.q_upper) for _ in range(n_postures)]
        J = np.hstack([self.jacobian(q) for q in qs])
        return int(np.linalg.matrix_rank(J, tol=1e-9 * max(1.0, float(np.abs(J).max()))))

    def ee_position(self) -> np.ndarray:
        """End-effector position of the simulated state [m] (``site_xpos`` lags one step)."""
        return self.fk(self.data.qpos)

    def ik(
        self,
        x: np.ndarray,
        q0: np.ndarray | None = None,
        *,
        tol: float = 1e-9,
        accept: float = 1e-7,
        max_iter: int = 100,
        damping: float = 1e-6,
        restarts: int = 20,
    ) -> np.ndarray:
        """Joint position that puts the end effector at x, respecting the joint limits.

        Damped least squares on position only (orientation free), started from q0 (the previous
        sample of a path, for continuity) or the home posture. Redundant arms take a null-space
        step towards the home posture, weighted by ``posture_weight``. If the solver stalls (a
        joint limit or a local minimum), it restarts from the home posture and then from
        ``restarts`` postures drawn with a fixed seed, so the answer is deterministic. Near a
        singularity the iterations converge slowly: if no start reaches ``tol`` [m], the best
        posture is returned when it is within ``accept`` [m].

        Raises:
            UnreachableTargetError: If the error stays above ``accept`` [m] from every start.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise InvalidInputError(f"IK target must be a finite point of shape (3,), got {x}")
        starts = [self.home if q0 is None else np.asarray(q0, dtype=float), self.home]
        rng = np.random.default_rng(0)
        best, best_q = np.inf, None
        for attempt in range(restarts + 2):
            if attempt < 2:
                start = starts[attempt]
            else:
                start = rng.uniform(self.q_lower, self.q_upper)
            q, err = self._dls(x, start, tol, max_iter, damping)
            if err <= tol:
                return q
            if err < best:
                best, best_q = err, q
        if best <= accept:
            return best_q
        raise UnreachableTargetError(
            f"{self.name}: IK could not reach point {np.round(x, 6).tolist()} m within the joint "
            f"limits (closest miss {best:.3g} m)"
        )

    def _dls(self, x, q, tol, max_iter, damping) -> tuple[np.ndarray, float]:
        """Damped least-squares iterations from q; returns the last posture and its error."""
        q = np.clip(q, self.q_lower, self.q_upper)
        eye3 = np.eye(3)
        null_step = self.posture_weight > 0.0 and self.n_dof > 1
        err = np.inf
        for it in range(max_iter):
            e = x - self.fk(q)
            err = float(np.linalg.norm(e))
            if err <= tol:
                break
            J = self.jacobian(q)
            J_pinv = J.T @ np.linalg.inv(J @ J.T + damping * eye3)
            dq = J_pinv @ e
            if null_step and err > 1e-6 and it < max_iter // 2:
                # The damped pseudo-inverse leaks a little of the posture step into task space,
                # and near a joint limit the clipped step fights it: the last micrometre, and
                # the second half of the iterations, are polished without it.
                z = self.posture_weight * (self.home - q)
                dq += z - J_pinv @ (J @ z)
            q = np.clip(q + dq, self.q_lower, self.q_upper)
        return q, err

    # ------------------------------------------------------------------ helpers
    def _check_vector(self, v, what: str) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        if v.shape != (self.n_dof,):
            raise InvalidInputError(
                f"{what} must have shape ({self.n_dof},) for {self.name!r}, got {v.shape}"
            )
        if not np.all(np.isfinite(v)):
            raise InvalidInputError(f"{what} must be finite, got {v}")
        return v

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n_dof={self.n_dof}, torque_limits={self.torque_limits})"


VELOCITY_LIMIT_PREFIX = "velocity_limit:"


def velocity_limits_of(model: mujoco.MjModel, robot: str = "robot") -> np.ndarray:
    """Joint speed limits [rad/s] stated in an MJCF, inf where none is stated.

    The convention (MuJoCo has no velocity-limit attribute): one custom numeric per limited
    joint, ``<custom><numeric name="velocity_limit:JOINT" data="1.5708"/></custom>``.

    Raises:
        InvalidModelError: a ``velocity_limit:`` numeric names no joint, has more than one
            value, or a value that is not > 0.
    """
    limits = np.full(model.njnt, np.inf)
    for k in range(model.nnumeric):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_NUMERIC, k) or ""
        if not name.startswith(VELOCITY_LIMIT_PREFIX):
            continue
        joint = name[len(VELOCITY_LIMIT_PREFIX) :]
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        adr, size = int(model.numeric_adr[k]), int(model.numeric_size[k])
        data = model.numeric_data[adr : adr + size]
        if j < 0:
            raise InvalidModelError(
                f"model {robot!r}: custom numeric {name!r} names no joint of the model"
            )
        if size != 1 or not (np.isfinite(data[0]) and data[0] > 0):
            raise InvalidModelError(
                f"model {robot!r}: custom numeric {name!r} must hold one speed > 0 [rad/s]; got "
                f"{data.tolist()}"
            )
        limits[j] = float(data[0])
    return limits


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:

    return copy.deepcopy(model)


def _site_id(model: mujoco.MjModel, site: str, robot: str) -> int:
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
    # MuJoCo's binding passes None on as a NULL name, and mj_name2id dereferences it (segfault).
    if not isinstance(site, str) or not site:
        raise InvalidParameterError(
            f"ee_site of {robot!r} must be the name of a site (a non-empty string); got {site!r}; "
            f"its sites are {names or 'none'}"
        )
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        raise InvalidModelError(
            f"model {robot!r} has no site named {site!r}; its sites are {names or 'none'}"
        )
    return sid
