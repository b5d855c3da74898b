"""Realism presets: what a real arm adds to the ideal simulation (issue 24).

A preset (:data:`REALISMS`) switches on any of four parts; ``ideal`` (the default) has none and
leaves the simulation exactly as it is. Every value and its source is in docs/protocol.md,
"Realism".

- **sensing** (:class:`Sensing`): joint positions quantised by an encoder, velocity estimated from
  the quantised positions by a causal filter at the physics rate (a backward difference, then a
  first-order low-pass), the period's acceleration the change of that estimate over the period,
  torque measured (from the motor current) with noise and a position-periodic ripple. The PID acts
  on the measured states and the learner is trained on the measured (q, q̇, q̈, τ).
- **actuation** (:class:`Actuation`): the applied torque follows the commanded one (PID plus
  feed-forward) through a first-order lag.
- **model** (:class:`ModelError`): the simulated arm's link masses (and inertias with them),
  centres of mass, joint damping and Coulomb friction differ from the model the user has.
- **payload** (:class:`Payload`): an unknown mass at the tool.

The simulated ("true") arm carries the model error and the payload; the robot's spec (the card,
the MJCF) stays the user's nominal model, which the learners and ``--feedforward nominal`` see.
Everything random is drawn from the run's seed and the robot's key (:func:`realism_rng`): same
seed, same numbers on one process or many.

A variant changes a preset's values: ``NAME:setting=value,...`` (e.g.
``realistic:counts_per_rev=4096,time_constant=0.005``); a robot card's ``[realism]`` table sets
them for its arm.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, fields, replace

import mujoco
import numpy as np
from numba import njit

from interrobot.exceptions import InvalidParameterError
from interrobot.registry import Registry
from interrobot.robots import Robot, StepResult, get_spec, load_robot, robot_key

__all__ = [
    "IDEAL",
    "REALISMS",
    "Actuation",
    "Hardware",
    "ModelError",
    "Payload",
    "Realism",
    "Sensing",
    "canonical_realism",
    "check_realism",
    "lag_factor",
    "perturb_model",
    "quantise",
    "realism_of",
    "realism_settings",
    "realism_rng",
    "true_robot",
]

#: The default preset: today's simulation, bit for bit.
IDEAL = "ideal"


def _check(cls_name: str, name: str, value, low: float, high: float, integer=False) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)
    if ok and integer:
        ok = float(value).is_integer()
    if not ok or not low <= value <= high:
        kind = "an integer" if integer else "a number"
        raise InvalidParameterError(
            f"realism setting {name} ({cls_name}) must be {kind} in [{low:g}, {high:g}], "
            f"got {value!r}"
        )


@dataclass(frozen=True)
class Sensing:
    """Encoders, velocity estimation and torque measurement.

    counts_per_rev: Encoder counts per joint revolution (quantisation step 2π / counts).
    cutoff_hz: Cut-off of the first-order low-pass on the backward-difference velocity [Hz].
    torque_noise: S.d. of the measured mean torque of a control period, as a fraction of the
        joint's torque limit (Gaussian, independent per period and joint).
    torque_ripple: Amplitude of the measured torque's ripple, a fraction of the torque limit.
    ripple_cycles: Ripple periods per joint revolution (phase drawn per joint from the seed).
    """

    counts_per_rev: int = 262144
    cutoff_hz: float = 50.0
    torque_noise: float = 0.01
    torque_ripple: float = 0.01
    ripple_cycles: int = 24

    def __post_init__(self) -> None:
        _check("sensing", "counts_per_rev", self.counts_per_rev, 16, 2**32, integer=True)
        _check("sensing", "cutoff_hz", self.cutoff_hz, 0.1, 1e5)
        _check("sensing", "torque_noise", self.torque_noise, 0.0, 1.0)
        _check("sensing", "torque_ripple", self.torque_ripple, 0.0, 1.0)
        _check("sensing", "ripple_cycles", self.ripple_cycles, 0, 10_000, integer=True)
        object.__setattr__(self, "counts_per_rev", int(self.counts_per_rev))
        object.__setattr__(self, "ripple_cycles", int(self.ripple_cycles))

    @property
    def step(self) -> float:
        """Quantisation step [rad]."""
        return 2 * np.pi / self.counts_per_rev

    def alpha(self, dt: float) -> float:
        """The low-pass's pole at a step dt: v ← α v + (1 − α) Δq / dt, α = exp(−2π f_c dt)."""
        return float(np.exp(-2 * np.pi * self.cutoff_hz * dt))

    def delay(self, dt: float) -> float:
        """Delay of the velocity estimate behind the true velocity at low frequencies [s] (exact
        for a constant acceleration, after the filter settled): dt/2 of the backward
        difference plus α dt / (1 − α) of the low-pass (≈ 1/(2π f_c) − dt/2)."""
        a = self.alpha(dt)
        return 0.5 * dt + a * dt / (1 - a)


@dataclass(frozen=True)
class Actuation:
    """time_constant: Of the first-order lag from commanded to applied torque [s]."""

    time_constant: float = 0.003

    def __post_init__(self) -> None:
        _check("actuation", "time_constant", self.time_constant, 1e-6, 1.0)


@dataclass(frozen=True)
class ModelError:
    """How the simulated arm differs from the user's model (each factor drawn per body or joint,
    uniform, from the seed).

    mass: Each moving body's mass (and its inertia with it) × U(1 − mass, 1 + mass).
    com: Each moving body's centre of mass shifted by U(−com, com) per axis [m].
    damping: Each joint's viscous damping × U(1 − damping, 1 + damping).
    coulomb: Coulomb friction added at each joint, U(0, 2·coulomb) × its torque limit (the
        nominal models have little or none).
    """

    mass: float = 0.1
    com: float = 0.005
    damping: float = 0.3
    coulomb: float = 0.01

    def __post_init__(self) -> None:
        _check("model", "mass", self.mass, 0.0, 0.9)
        _check("model", "com", self.com, 0.0, 0.5)
        _check("model", "damping", self.damping, 0.0, 0.9)
        _check("model", "coulomb", self.coulomb, 0.0, 0.5)


@dataclass(frozen=True)
class Payload:
    """An unknown mass at the tool (the end-effector site), a solid sphere.

    payload_mass: Its mass, U(0.5, 1.5) × payload_mass × the arm's moving mass.
    payload_radius: Its radius [m] (its inertia).
    """

    payload_mass: float = 0.1
    payload_radius: float = 0.02

    def __post_init__(self) -> None:
        _check("payload", "payload_mass", self.payload_mass, 0.0, 2.0)
        _check("payload", "payload_radius", self.payload_radius, 0.0, 0.5)


_PARTS = {"sensing": Sensing, "actuation": Actuation, "model": ModelError, "payload": Payload}


@dataclass(frozen=True)
class Realism:
    """A registered preset: which parts are on (None: off) and one line for ``--help``."""

    sensing: Sensing | None = None
    actuation: Actuation | None = None
    model: ModelError | None = None
    payload: Payload | None = None
    description: str = ""

    @property
    def ideal(self) -> bool:
        return all(getattr(self, p) is None for p in _PARTS)

    @property
    def seeded(self) -> bool:
        """Whether it draws anything from the seed (then scratch runs differ by seed)."""
        return any(getattr(self, p) is not None for p in ("sensing", "model", "payload"))

    def with_settings(self, settings: dict, where: str) -> Realism:
        """The preset with some values changed; a setting of a part it does not switch on, or
        one no part has, is refused naming the valid ones."""
        parts = {p: getattr(self, p) for p in _PARTS}
        for key, value in settings.items():
            owner = next((p for p, cls in _PARTS.items()
                          if key in {f.name for f in fields(cls)}), None)  # fmt: skip
            if owner is None or parts[owner] is None:
                valid = [f.name for p, c in _PARTS.items() if parts[p] is not None
                         for f in fields(c)]  # fmt: skip
                raise InvalidParameterError(
                    f"{where}: realism setting {key!r} is not one of this preset's: "
                    f"{', '.join(valid) or 'none (ideal has no settings)'}"
                )
            parts[owner] = replace(parts[owner], **{key: value})
        return replace(self, **parts)


def _settings(name: str) -> dict:
    """The ``setting=value`` pairs of ``NAME:setting=value,...`` (none without a colon)."""
    base, sep, rest = name.partition(":")
    settings = {}
    for item in rest.split(",") if sep else ():
        key, eq, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = None
        if not eq or not key.strip() or value is None:
            raise InvalidParameterError(
                f"realism {name!r}: expected NAME:setting=number,..., got {item!r}"
            )
        settings[key.strip()] = int(value) if value.is_integer() else value
    return settings


def _variant(name: str) -> Realism | None:
    """``NAME:setting=value,...``: a registered preset with some values changed."""
    base, sep, _ = name.partition(":")
    if not sep or base not in REALISMS.names():
        return None
    return REALISMS.get(base).with_settings(_settings(name), f"realism {name!r}")


#: Presets by name (``--realism``); ``NAME:setting=value,...`` gives a variant.
REALISMS: Registry[Realism] = Registry("realism preset", fallback=_variant)
REALISMS.add(IDEAL, Realism(description="today's simulation: exact states and torques, the "
                            "user's model is the arm (default)"))  # fmt: skip
REALISMS.add(
    "realistic",
    Realism(Sensing(), Actuation(), ModelError(), Payload(),
            description="sensing + actuation + model + payload"),  # fmt: skip
)
REALISMS.add("realistic-sensing", Realism(sensing=Sensing(), description="encoders, estimated "
             "velocity and acceleration, measured torque only"))  # fmt: skip
REALISMS.add("realistic-actuation", Realism(actuation=Actuation(), description="the torque "
             "lag only"))  # fmt: skip
REALISMS.add("realistic-model", Realism(model=ModelError(), description="the arm's masses, "
             "centres of mass and friction differ from the model only"))  # fmt: skip
REALISMS.add("realistic-payload", Realism(payload=Payload(), description="an unknown payload "
             "at the tool only"))  # fmt: skip


def canonical_realism(name: str) -> str:
    """One spelling of a preset or variant (settings sorted, numbers as Python prints them),
    so that equal variants give one run key."""
    REALISMS.get(name)  # an unknown name or a bad value is refused here
    base, sep, _ = name.partition(":")
    if not sep:
        return name
    return f"{base}:" + ",".join(f"{k}={v!r}" for k, v in sorted(_settings(name).items()))


def realism_of(robot: str, name: str) -> Realism:
    """The preset ``name`` for ``robot``: a card's ``[realism]`` values replace the preset's
    defaults for the parts it switches on (ideal stays ideal)."""
    preset = REALISMS.get(name)
    card = dict(get_spec(robot).realism_settings)
    unknown = [k for k in card if _part_of(k) is None]
    if unknown:
        valid = [f.name for c in _PARTS.values() for f in fields(c)]
        raise InvalidParameterError(
            f"robot card {get_spec(robot).card_path!r}: unknown [realism] setting "
            f"{unknown[0]!r}; valid settings are: {', '.join(valid)}"
        )
    if preset.ideal or not card:
        return preset
    base = REALISMS.get(name.partition(":")[0])
    own = {k: v for k, v in card.items() if getattr(base, _part_of(k)) is not None}
    variant = _settings(name)
    return base.with_settings({**own, **variant}, f"robot card {get_spec(robot).card_path!r}")


def realism_settings(robot: str, name: str) -> dict:
    """Every value of the preset for ``robot``, by part (None: off), as a run records it."""
    preset = realism_of(robot, name)
    return {p: None if getattr(preset, p) is None else asdict(getattr(preset, p)) for p in _PARTS}


def check_realism(robot: str, name: str) -> None:
    """Refuse, in one line, a preset or a card's ``[realism]`` value that is not valid."""
    realism_of(robot, name)


def _part_of(key: str) -> str | None:
    return next((p for p, c in _PARTS.items() if key in {f.name for f in fields(c)}), None)


# -- the numerical parts -------------------------------------------------------------------------


def quantise(q: np.ndarray, step: float) -> np.ndarray:
    """An encoder's reading: the nearest multiple of ``step`` [rad]."""
    return np.rint(q / step) * step


# The per-physics-step arithmetic of :class:`Hardware`, compiled (Python's per-call cost was
# twice MuJoCo's step); each is the NumPy expression in its docstring, element by element in the
# same order, so the results are the same to the bit (tests/test_realism.py).
@njit(cache=True, nogil=True)
def _pd_on_measured(ctrl, kp, kd, q_meas, v_meas, qpos, qvel, out):  # pragma: no cover
    """out = ctrl − kp (q_meas − qpos) − kd (v_meas − qvel): the set-point corrected so that
    MuJoCo's PD acts on the measured state."""
    for i in range(out.shape[0]):
        out[i] = ctrl[i] - kp[i] * (q_meas[i] - qpos[i]) - kd[i] * (v_meas[i] - qvel[i])


@njit(cache=True, nogil=True)
def _lagged_pd(ctrl, kp, kd, q_meas, v_meas, limits, alpha, u):  # pragma: no cover
    """u += α (clip(ctrl − kp q_meas − kd v_meas, ±limits) − u): the PD on the measured state
    through the torque lag."""
    for i in range(u.shape[0]):
        cmd = min(max(ctrl[i] - kp[i] * q_meas[i] - kd[i] * v_meas[i], -limits[i]), limits[i])
        u[i] += alpha * (cmd - u[i])


@njit(cache=True, nogil=True)
def _encode_and_filter(qpos, step, alpha, dt, q_meas, v_meas):  # pragma: no cover
    """q = rint(qpos / step) · step; v_meas = α v_meas + (1 − α)(q − q_meas) / dt; q_meas = q."""
    for i in range(qpos.shape[0]):
        q = np.rint(qpos[i] / step) * step
        v_meas[i] = alpha * v_meas[i] + (1 - alpha) * (q - q_meas[i]) / dt
        q_meas[i] = q


def lag_factor(dt: float, time_constant: float) -> float:
    """α of the exact discretisation of a first-order lag over a step dt with the input held:
    y ← y + α (u − y), α = 1 − exp(−dt / T)."""
    return float(-np.expm1(-dt / time_constant))


def realism_rng(seed: int, robot: str, stream: str) -> np.random.Generator:
    """The generator of one kind of draw (``"model"``, ``"sensors"``, ...) of ``robot`` in a
    run of ``seed``: independent of the process and of anything else the run draws."""
    tag = hashlib.sha256(f"{robot_key(robot)}\0{stream}".encode()).digest()
    return np.random.default_rng([int(seed), int.from_bytes(tag[:8], "little"), 0x2EA1])


def _moving_bodies(model: mujoco.MjModel) -> np.ndarray:
    """Bodies that move with some joint (not welded to the world)."""
    return np.flatnonzero(model.body_weldid != 0)


def perturb_model(
    model: mujoco.MjModel,
    error: ModelError | None,
    payload: Payload | None,
    rng: np.random.Generator,
    site_id: int,
    torque_limits: np.ndarray,
) -> dict:
    """Change ``model`` in place into the "true" arm; returns what was drawn (for the record).

    Bodies are visited in index order and every factor is drawn whether or not it changes
    anything, so the draws of one body never depend on another's values."""
    drawn: dict = {}
    bodies = _moving_bodies(model)
    if error is not None:
        n_b, n_j = len(bodies), model.nv
        mass_f = rng.uniform(1 - error.mass, 1 + error.mass, n_b)
        com_d = rng.uniform(-error.com, error.com, (n_b, 3))
        damp_f = rng.uniform(1 - error.damping, 1 + error.damping, n_j)
        coul = rng.uniform(0.0, 2 * error.coulomb, n_j) * torque_limits
        model.body_mass[bodies] *= mass_f
        model.body_inertia[bodies] *= mass_f[:, None]
        model.body_ipos[bodies] += com_d
        model.dof_damping[:] *= damp_f
        model.dof_frictionloss[:] += coul
        drawn.update(mass_factor=mass_f.tolist(), com_shift_m=com_d.tolist(),
                     damping_factor=damp_f.tolist(), coulomb_nm=coul.tolist())  # fmt: skip
    if payload is not None:
        moving = float(model.body_mass[bodies].sum())
        mass = float(rng.uniform(0.5, 1.5)) * payload.payload_mass * moving
        body = int(model.site_bodyid[site_id])
        add_point_mass(model, body, model.site_pos[site_id], mass, payload.payload_radius)
        drawn["payload_kg"] = mass
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)  # derived constants (subtree masses, inverse weights)
    return drawn


def add_point_mass(model: mujoco.MjModel, body: int, pos: np.ndarray, mass: float,
                   radius: float) -> None:  # fmt: skip
    """Add a solid sphere of ``mass`` at ``pos`` (the body's frame) to ``body``'s inertia: the
    combined centre of mass, and the inertia about it by the parallel-axis theorem, as the
    principal moments and the frame MuJoCo keeps."""
    m0, c0 = float(model.body_mass[body]), model.body_ipos[body].copy()
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[body])
    R = R.reshape(3, 3)
    I0 = R @ np.diag(model.body_inertia[body]) @ R.T  # about c0, in the body frame
    m = m0 + mass
    c = (m0 * c0 + mass * np.asarray(pos, float)) / m

    def shift(mass_, d):
        return mass_ * (d @ d * np.eye(3) - np.outer(d, d))

    sphere = 0.4 * mass * radius**2 * np.eye(3)
    I = I0 + shift(m0, c0 - c) + sphere + shift(mass, pos - c)
    moments, axes = np.linalg.eigh(0.5 * (I + I.T))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, axes.reshape(-1))
    model.body_mass[body] = m
    model.body_ipos[body] = c
    model.body_inertia[body] = moments
    model.body_iquat[body] = quat


class Hardware:
    """Sensors and motors between the controller and a simulated arm (``Robot.hardware``).

    At every physics step the encoders read the arm, the velocity filter updates, and the PD law
    acts on the measured state; with an actuation lag the applied torque follows the commanded
    one through the lag. Without a lag the PD stays in MuJoCo's actuator (its damping implicit)
    with the set-point corrected by the measurement error, which is the same law on the
    measured state.
    """

    def __init__(self, robot: Robot, realism: Realism, rng: np.random.Generator) -> None:
        self.sensing, self.actuation = realism.sensing, realism.actuation
        n, dt = robot.n_dof, robot.physics_dt
        self.n, self.dt = n, dt
        s = self.sensing
        self.alpha_v = 0.0 if s is None else s.alpha(dt)
        lag = self.actuation
        self.alpha_u = 0.0 if lag is None else lag_factor(dt, lag.time_constant)
        self.rng = rng
        self.phase = rng.uniform(0, 2 * np.pi, n) if s is not None else np.zeros(n)
        self.q_meas, self.v_meas = np.zeros(n), np.zeros(n)
        self.u = np.zeros(n)  # applied torque (the lag's state)
        if self.actuation is not None:  # the PD is computed here and lagged with the rest
            robot.model.actuator_biasprm[:, 1:3] = 0.0

    def reset(self, robot: Robot) -> None:
        """At rest at the state the robot was reset to: the filter settled, no torque."""
        d = robot.data
        self.q_meas = self._read(d.qpos)
        self.v_meas = d.qvel.copy()
        self.u[:] = 0.0

    def _read(self, qpos: np.ndarray) -> np.ndarray:
        return qpos.copy() if self.sensing is None else quantise(qpos, self.sensing.step)

    def _sense(self, d) -> None:
        """The sensors after a physics step."""
        if self.sensing is None:
            self.q_meas, self.v_meas = d.qpos.copy(), d.qvel.copy()
            return
        _encode_and_filter(d.qpos, self.sensing.step, self.alpha_v, self.dt, self.q_meas,
                           self.v_meas)  # fmt: skip

    def step(self, robot: Robot, tau_ff, q_ref, qd_ref) -> StepResult:
        """``Robot.step`` through the sensors and motors: the measured sample of the period."""
        m, d = robot.model, robot.data
        kp, ki, kd = robot._kp, robot._ki, robot._kd
        q0, v0 = self.q_meas.copy(), self.v_meas.copy()
        q_first = q_ref[0] if q_ref.ndim == 2 else q_ref
        robot._integral += (q_first - q0) * robot.control_dt
        tau_ff = np.minimum(np.maximum(tau_ff, -robot._ff_bound), robot._ff_bound)
        ctrl = kp * q_ref + kd * qd_ref + (tau_ff + ki * robot._integral)
        if ctrl.ndim == 1:
            ctrl = np.broadcast_to(ctrl, (robot.n_substeps, self.n))
        limits = robot.torque_limits
        forces = robot._forces
        kp_n, kd_n = (np.broadcast_to(np.asarray(g, dtype=float), (self.n,)) for g in (kp, kd))
        for k in range(robot.n_substeps):
            if self.actuation is None:
                _pd_on_measured(ctrl[k], kp_n, kd_n, self.q_meas, self.v_meas, d.qpos, d.qvel,
                                d.ctrl)  # fmt: skip
            else:
                _lagged_pd(ctrl[k], kp_n, kd_n, self.q_meas, self.v_meas, limits, self.alpha_u,
                           self.u)  # fmt: skip
                d.ctrl[:] = self.u
            mujoco.mj_step(m, d)
            forces[k] = d.actuator_force
            self._sense(d)
        robot._check_diverged()
        tau = forces.mean(axis=0)
        s = self.sensing
        if s is not None:
            tau = tau + limits * (s.torque_noise * self.rng.standard_normal(self.n)
                                  + s.torque_ripple * np.sin(s.ripple_cycles * q0 + self.phase))
        return StepResult(q0, v0, (self.v_meas - v0) / robot.control_dt, tau)

    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q_meas, self.v_meas


def true_robot(robot: str, realism: str = IDEAL, seed: int = 0, stream: str = "run") -> Robot:
    """The simulated arm of ``robot`` under a preset: the nominal one for ``ideal``, else the
    perturbed arm (model error, payload) with its sensors and motors. ``stream`` keeps the
    noise of different uses (a run, babbling) apart."""
    preset = realism_of(robot, realism)
    arm = load_robot(robot)
    if preset.ideal:
        return arm
    if preset.model is not None or preset.payload is not None:
        arm.model_error = perturb_model(arm.model, preset.model, preset.payload,
                                        realism_rng(seed, robot, "model"), arm.site_id,
                                        arm.torque_limits)  # fmt: skip
        arm.data = mujoco.MjData(arm.model)
        arm._kin = mujoco.MjData(arm.model)
    if preset.sensing is not None or preset.actuation is not None:
        arm.hardware = Hardware(arm, preset, realism_rng(seed, robot, f"sensors-{stream}"))
    arm.reset(arm.home)
    return arm
