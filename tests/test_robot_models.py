"""The four MJCF robot models and their registry entries (docs/robots.md)."""

from __future__ import annotations

from importlib.resources import files

import mujoco
import numpy as np
import pytest

from interrobot.learners.lwpr import lwpr_settings
from interrobot.robots import load_robot
from interrobot.robots.registry import ROBOTS
from interrobot.robots.spec import PIDGains, RobotSpec, StarSpec

NAMES = ["youbot", "pincher", "arm3", "planar2"]
DOF = {"youbot": 5, "pincher": 4, "arm3": 3, "planar2": 2}
TORQUE_LIMIT = {"youbot": 100.0, "pincher": 2.5, "arm3": 40.0, "planar2": 40.0}
# Moving mass [kg]: youbot links 1-5 (URDF "Alu data sheet") + store gripper 0.219;
# pincher turtlebot_arm lumped bodies; arm3 / planar2 chosen (docs/robots.md).
MOVING_MASS = {
    "youbot": 1.390 + 1.318 + 0.821 + 0.769 + 0.687 + 0.219,
    "pincher": 0.0630 + 0.0880 + 0.0880 + 0.0700,
    "arm3": 0.5 + 0.25 + 0.15,
    "planar2": 0.2 + 0.15,
}
# Paper, Table I: (P, I, D, init_D, init_alpha).
TABLE_I = {
    "pincher": (5.0, 0.01, 0.1, 30.0, 1.1),
    "youbot": (100.0, 0.01, 2.0, 30.0, 0.01),
    "arm3": (5.0, 0.01, 0.1, 30.0, 0.001),
    "planar2": (5.0, 0.01, 0.1, 30.0, 0.001),
}


def _model(name: str) -> mujoco.MjModel:
    path = files("interrobot.robots") / "assets" / ROBOTS[name].xml
    return mujoco.MjModel.from_xml_path(str(path))


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    name = request.param
    return name, _model(name), ROBOTS[name]


def test_registry_has_the_four_robots():
    assert sorted(ROBOTS) == sorted(NAMES)
    for name, spec in ROBOTS.items():
        assert isinstance(spec, RobotSpec)
        assert spec.name == name
        assert spec.ee_site == "ee"


@pytest.mark.parametrize("name", NAMES)
def test_registry_matches_table_i(name):
    spec = ROBOTS[name]
    p, i, d, init_d, init_alpha = TABLE_I[name]
    assert spec.pid == PIDGains(p=p, i=i, d=d)
    # The learner's side holds LWPR's part of Table I (learners/lwpr.py), not the robot.
    assert lwpr_settings(spec) == {"init_D": init_d, "init_alpha": init_alpha}


def test_model_structure(robot):
    name, m, spec = robot
    assert m.nq == m.nv == m.njnt == m.nu == DOF[name]
    assert all(m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(m.njnt))
    assert np.all(m.jnt_limited)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, spec.ee_site) >= 0
    assert m.opt.timestep == pytest.approx(0.001)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -9.81])
    # no contacts at all
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    # every joint carries damping, Coulomb friction and rotor inertia
    assert np.all(m.dof_damping > 0)
    assert np.all(m.dof_frictionloss > 0)
    assert np.all(m.dof_armature > 0)


def test_actuators_are_torque_motors_at_the_papers_limit(robot):
    name, m, _ = robot
    lim = TORQUE_LIMIT[name]
    for a in range(m.nu):
        assert m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        assert m.actuator_trnid[a, 0] == a  # joint order
        assert m.actuator_gear[a, 0] == 1.0
        assert m.actuator_ctrllimited[a]
        np.testing.assert_allclose(m.actuator_ctrlrange[a], [-lim, lim])
        assert m.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
        assert m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
        assert m.actuator_gainprm[a, 0] == 1.0


def test_moving_mass_matches_sources(robot):
    name, m, _ = robot
    assert np.sum(m.body_mass[1:]) == pytest.approx(MOVING_MASS[name], abs=1e-6)
    # every body has its own explicit, positive inertia
    assert np.all(m.body_mass[1:] > 0)
    assert np.all(m.body_inertia[1:] > 0)


def _home(m) -> np.ndarray:
    return m.key_qpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")].copy()


def test_robot_home_is_the_keyframe_and_inside_limits(robot):
    name, m, _ = robot
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    assert k >= 0
    home = _home(m)
    np.testing.assert_array_equal(load_robot(name).home, home)  # the one source of truth
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    assert np.all(home > lo + 0.1) and np.all(home < hi - 0.1)


@pytest.mark.parametrize("frictionless", [False, True])
def test_gravity_compensated_hold_keeps_arm_still(robot, frictionless):
    name, _, spec = robot
    m = _model(name)  # a private copy: the flags below must not leak into other tests
    d = mujoco.MjData(m)
    if frictionless:  # the held torque alone must balance the arm
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    home = _home(m)
    d.qpos[:] = home
    mujoco.mj_inverse(m, d)
    tau = d.qfrc_inverse.copy()
    assert np.all(np.abs(tau) < m.actuator_ctrlrange[:, 1])
    mujoco.mj_resetData(m, d)
    d.qpos[:] = home
    d.ctrl[:] = tau
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qpos - home)) < 1e-4
    assert np.max(np.abs(d.qvel)) < 1e-3


def test_unforced_release_stays_finite(robot):
    _, m, spec = robot
    d = mujoco.MjData(m)
    d.qpos[:] = _home(m)
    moved = 0.0
    for _ in range(2000):
        mujoco.mj_step(m, d)
        moved = max(moved, float(np.max(np.abs(d.qpos - _home(m)))))
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert moved > 1e-3  # gravity does act: the unforced arm falls
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    assert np.all(d.qpos > lo - 0.05) and np.all(d.qpos < hi + 0.05)


def test_low_gain_pid_is_stable(robot):
    """The paper's PID at 1 ms steps settles on a 0.1 rad step without oscillating away."""
    _, m, spec = robot
    d = mujoco.MjData(m)
    home = _home(m)
    d.qpos[:] = home
    target = home + 0.1
    integ = np.zeros(m.nu)
    for _ in range(3000):
        e = target - d.qpos
        integ += e * m.opt.timestep
        d.ctrl[:] = spec.pid.p * e + spec.pid.i * integ - spec.pid.d * d.qvel
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos))
    assert np.max(np.abs(d.qvel)) < 1e-2
    # the residual error is the gravity sag tau_g / P, well below the step
    assert np.max(np.abs(target - d.qpos)) < 0.25


@pytest.mark.parametrize("name", NAMES)
def test_stars_are_well_formed(name):
    spec = ROBOTS[name]
    keys = {"1", "2", "p1", "p2"} if name == "youbot" else {"1", "2"}
    assert set(spec.stars) == keys
    for key, star in spec.stars.items():
        assert isinstance(star, StarSpec)
        r = star.rotation_matrix
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)
        assert star.n_rays == 7
        planar = name == "planar2" or key.startswith("p")
        assert star.half_ray_time == (0.5 if planar else 0.6)
        if planar:  # the star lies in the vertical x-z plane through the base
            assert star.center[1] == 0.0
            np.testing.assert_allclose(np.abs(r[:, 2]), [0.0, 1.0, 0.0], atol=1e-12)


# --------------------------------------------------------------------------- kinematics vs sources
def _rpy(r, p, y):
    def rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    return rz(y) @ ry(p) @ rx(r)


def _axis_angle(axis, a):
    k = np.array(
        [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]], dtype=float
    )
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


# mas-group/youbot_description arm.urdf.xacro: joint origin xyz, rpy, axis (robot-facts 1.1)
_YOUBOT_URDF = [
    ((0.024, 0, 0.096), (0, 0, 2.9671), (0, 0, -1)),
    ((0.033, 0, 0.019), (0, -1.1345, 0), (0, 1, 0)),
    ((0, 0, 0.155), (0, 2.5482, 0), (0, 1, 0)),
    ((0, 0, 0.135), (0, -1.7890, 0), (0, 1, 0)),
    ((-0.002, 0, 0.130), (0, 0, 2.9234), (0, 0, -1)),
]
_YOUBOT_URDF_RANGES = [(0, 5.8992), (0, 2.7053), (-5.1836, 0), (0, 3.5779), (0, 5.8469)]
_YOUBOT_OFFSET = np.array([2.9671, 1.1345, -2.5482, 1.7890, 2.9234])  # q_urdf = q + offset


def _youbot_urdf_tool(q_urdf):
    rot, pos = np.eye(3), np.zeros(3)
    for (xyz, rpy, axis), qi in zip(_YOUBOT_URDF, q_urdf, strict=True):
        pos = pos + rot @ np.array(xyz)
        rot = rot @ _rpy(*rpy) @ _axis_angle(np.array(axis, dtype=float), qi)
    return pos + rot @ np.array([0.0, 0.0, 0.088])  # KUKA tool: 0.218 m past the J4 axis


def _fk(m, q):
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    return d


def test_youbot_kinematics_and_ranges_match_the_urdf():
    m = _model("youbot")
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1])
        x = _fk(m, q).site_xpos[0]
        np.testing.assert_allclose(x, _youbot_urdf_tool(q + _YOUBOT_OFFSET), atol=1e-12)
    urdf = np.array(_YOUBOT_URDF_RANGES)
    np.testing.assert_allclose(m.jnt_range, urdf - _YOUBOT_OFFSET[:, None], atol=2e-4)
    # joint damping / friction of the URDF, reflected rotor inertias of robot-facts 1.4
    np.testing.assert_allclose(m.dof_damping, [1, 1, 1, 1, 0.5])
    np.testing.assert_allclose(m.dof_frictionloss, [0.5] * 5)
    np.testing.assert_allclose(m.dof_armature, [0.33848, 0.33848, 0.13571, 0.04698, 0.01799])


def test_pincher_kinematics_match_turtlebot_arm():
    m = _model("pincher")
    d = _fk(m, np.zeros(4))
    # q = 0: straight up, joints at z 0.019 / 0.0605 / 0.1665 / 0.2725, tool at 0.3845
    np.testing.assert_allclose(d.xanchor[:, 2], [0.019, 0.0605, 0.1665, 0.2725], atol=1e-12)
    np.testing.assert_allclose(d.site_xpos[0], [0, 0, 0.3845], atol=1e-12)
    np.testing.assert_allclose(d.xaxis, [[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(
        m.jnt_range, [[-2.617, 2.617], [-2.2, 2.16], [-2.42, 2.38], [-1.72, 1.68]]
    )


@pytest.mark.parametrize("name", ["arm3", "planar2"])
def test_custom_arms_reach(name):
    m = _model(name)
    d = _fk(m, np.zeros(m.nq))
    top = {"arm3": 0.10 + 0.30 + 0.25, "planar2": 0.30 + 0.25}[name]
    np.testing.assert_allclose(d.site_xpos[0], [0, 0, top], atol=1e-12)
    if name == "planar2":  # both axes along y: the arm moves in the vertical x-z plane
        np.testing.assert_allclose(d.xaxis, [[0, 1, 0], [0, 1, 0]], atol=1e-12)


# --------------------------------------------------------------------------- stars
STARS = [(name, key) for name in NAMES for key in ROBOTS[name].stars]
MARGIN = 0.1  # [rad] from every joint limit
MIN_SIGMA = 0.05  # [m/rad] smallest singular value of the (in-plane) position Jacobian


@pytest.mark.parametrize(("name", "key"), STARS)
def test_star_is_reachable_with_margin_and_away_from_singularity(name, key):
    from interrobot.robots import load_robot
    from interrobot.scenarios import star_trajectory

    robot = load_robot(name)
    traj = star_trajectory(robot, name, key)
    fine, _ = traj.setpoints(robot.n_substeps)
    fine = fine.reshape(-1, robot.n_dof)
    assert np.all(fine >= robot.q_lower + MARGIN) and np.all(fine <= robot.q_upper - MARGIN)
    planar = name == "planar2" or key.startswith("p")
    for q, x in zip(traj.q[::5], traj.x[::5], strict=True):
        np.testing.assert_allclose(robot.fk(q), x, atol=1e-6)
        jac = robot.jacobian(q)
        jac = jac[[0, 2]] if planar else jac
        assert np.linalg.svd(jac, compute_uv=False)[-1] > MIN_SIGMA
    # smooth joint motion: no IK jumps or null-space transients
    assert np.max(np.abs(traj.qdd)) < 30.0
    assert np.max(np.abs(np.diff(traj.q, axis=0))) < 0.05


@pytest.mark.parametrize(
    ("name", "easy", "hard"), [(n, "1", "2") for n in NAMES] + [("youbot", "p1", "p2")]
)
def test_star_2_is_harder_than_star_1_for_pid_only(name, easy, hard):
    from interrobot.control import run_trial
    from interrobot.robots import load_robot
    from interrobot.scenarios import star_trajectory

    robot = load_robot(name)
    errors = [run_trial(robot, star_trajectory(robot, name, k))[1].ee_rms for k in (easy, hard)]
    assert errors[1] > 1.2 * errors[0], errors


@pytest.mark.parametrize(("name", "key"), STARS)
def test_babbling_lines_near_every_star_are_reachable(name, key):
    from interrobot.learning import babbling_lines
    from interrobot.robots import load_robot
    from interrobot.trajectories import joint_trajectory, star_frame_to_world, straight_segments

    star = ROBOTS[name].stars[key]
    planar = name == "planar2" or key.startswith("p")
    for seed in range(3):
        robot = load_robot(name)
        lines = babbling_lines([star], np.random.default_rng(seed), planar=planar)[0]
        traj = joint_trajectory(robot, straight_segments(star_frame_to_world(star, lines), 0.6))
        fine = traj.setpoints(robot.n_substeps)[0].reshape(-1, robot.n_dof)
        assert np.all(fine >= robot.q_lower + MARGIN) and np.all(fine <= robot.q_upper - MARGIN)
        rows = [0, 2] if planar else [0, 1, 2]
        for q in traj.q[::10]:
            assert np.linalg.svd(robot.jacobian(q)[rows], compute_uv=False)[-1] > MIN_SIGMA
