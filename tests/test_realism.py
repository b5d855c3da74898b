"""Realism presets (issue 24): each part against a plain reference written here, the ideal preset
unchanged, determinism by seed, and bad names and values refused in one line."""

from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path

import mujoco
import numpy as np
import pytest

from interrobot.cli import main
from interrobot.control import OracleFeedForward, run_trial
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store, _check_realism_settings
from interrobot.exceptions import InvalidParameterError, StaleRunError
from interrobot.realism import (
    IDEAL,
    REALISMS,
    Hardware,
    Sensing,
    add_point_mass,
    canonical_realism,
    lag_factor,
    quantise,
    realism_of,
    true_robot,
)
from interrobot.robots import PIDGains, Robot, load_robot
from interrobot.robots.card import load_card
from interrobot.scenarios import star_trajectory


def test_quantiser_is_the_nearest_count():
    step = Sensing(counts_per_rev=4096).step
    q = np.random.default_rng(0).uniform(-3, 3, 1000)
    ref = np.array([round(x / step) * step for x in q])  # Python's round: half to even too
    assert np.array_equal(quantise(q, step), ref)
    assert np.abs(quantise(q, step) - q).max() <= step / 2 + 1e-15


def _fake_data(q, v):
    return types.SimpleNamespace(qpos=np.array(q, float), qvel=np.array(v, float))


def test_velocity_filter_against_a_plain_loop_and_its_stated_delay():
    arm = load_robot("planar2")
    s = Sensing(counts_per_rev=2**30, cutoff_hz=50.0)  # fine counts: the filter alone
    hw = Hardware(arm, REALISMS.get("realistic-sensing").with_settings(
        {"counts_per_rev": 2**30}, "test"), np.random.default_rng(0))
    dt = arm.physics_dt
    a_acc = 2.0  # constant acceleration [rad/s²]
    t = np.arange(400) * dt
    q = 0.5 * a_acc * t**2
    hw.reset(types.SimpleNamespace(data=_fake_data([q[0]] * 2, [0, 0])))
    est = []
    for qk in q[1:]:
        hw._sense(_fake_data([qk] * 2, [0, 0]))
        est.append(hw.v_meas[0])
    # The plain reference: backward difference of the quantised positions, first-order low-pass.
    alpha, v, ref = np.exp(-2 * np.pi * 50.0 * dt), 0.0, []
    for k in range(1, len(q)):
        d = (quantise(q[k], s.step) - quantise(q[k - 1], s.step)) / dt
        v = alpha * v + (1 - alpha) * d
        ref.append(v)
    np.testing.assert_allclose(est, ref, rtol=0, atol=1e-12)
    # Settled, the estimate is the true velocity of `delay` earlier (exact for a parabola, up to
    # the 2^30-count quantisation: step / (dt · a) = 3e-6 s at most, 2e-7 s here).
    lag = t[-1] - est[-1] / a_acc
    assert lag == pytest.approx(s.delay(dt), abs=5e-7)
    assert 3.0e-3 < s.delay(dt) < 3.5e-3  # docs/protocol.md states 3.2 ms


def test_torque_lag_is_the_exact_first_order_step_response():
    assert lag_factor(0.001, 0.003) == pytest.approx(1 - np.exp(-1 / 3), rel=1e-15)
    arm = true_robot("pincher", "realistic-actuation")
    arm.set_gains(PIDGains(0.0, 0.0, 0.0))  # the commanded torque is the feed-forward alone
    arm.model.actuator_biasprm[:, 1:3] = 0.0
    arm.reset(arm.home)
    u = np.full(arm.n_dof, 0.1)
    arm.step(u, arm.home, np.zeros(arm.n_dof))
    k = np.arange(1, arm.n_substeps + 1)
    expected = 0.1 * (1 - np.exp(-k * arm.physics_dt / 0.003))  # the ODE's solution
    np.testing.assert_allclose(arm._forces[:, 0], expected, rtol=1e-12)


def test_measured_torque_noise_and_ripple_have_the_stated_statistics():
    arm = true_robot("pincher", "realistic-sensing", seed=1)
    s, hw, n = realism_of("pincher", "realistic-sensing").sensing, arm.hardware, arm.n_dof
    resid = []
    for _ in range(1500):
        out = arm.step(np.zeros(n), arm.home, np.zeros(n))
        ripple = s.torque_ripple * np.sin(s.ripple_cycles * out.q + hw.phase)
        resid.append((out.tau - arm._forces.mean(axis=0)) / arm.torque_limits - ripple)
    resid = np.array(resid)
    sd = resid.std(axis=0)
    assert np.all(np.abs(sd / s.torque_noise - 1) < 0.06)  # s.e. of an s.d. of 1500: 1.8 %
    assert np.all(np.abs(resid.mean(axis=0)) < 4 * s.torque_noise / np.sqrt(len(resid)))


def test_model_error_within_its_stated_amounts_and_seeded():
    nominal = load_robot("youbot")
    a, b, c = (true_robot("youbot", "realistic-model", seed) for seed in (3, 3, 4))
    err = realism_of("youbot", "realistic-model").model
    moving = np.flatnonzero(nominal.model.body_weldid != 0)
    f = a.model.body_mass[moving] / nominal.model.body_mass[moving]
    assert np.all(np.abs(f - 1) <= err.mass) and np.ptp(f) > 0
    np.testing.assert_allclose(a.model.body_inertia[moving] / nominal.model.body_inertia[moving],
                               np.repeat(f[:, None], 3, axis=1), rtol=1e-12)  # fmt: skip
    shift = a.model.body_ipos[moving] - nominal.model.body_ipos[moving]
    assert np.all(np.abs(shift) <= err.com) and np.abs(shift).max() > 0.5 * err.com
    coul = a.model.dof_frictionloss - nominal.model.dof_frictionloss
    assert np.all((coul >= 0) & (coul <= 2 * err.coulomb * nominal.torque_limits))
    for name in ("body_mass", "body_ipos", "dof_damping", "dof_frictionloss"):
        assert np.array_equal(getattr(a.model, name), getattr(b.model, name))
    assert not np.array_equal(a.model.body_mass, c.model.body_mass)
    assert a.model_error == b.model_error


def test_payload_equals_a_body_added_to_the_model():
    """The payload folded into the tool body's inertia gives the dynamics of the same sphere
    added as a child body (MuJoCo's own composition): the reference."""
    arm = load_robot("pincher")
    body = int(arm.model.site_bodyid[arm.site_id])
    pos, mass, radius = arm.model.site_pos[arm.site_id].copy(), 0.05, 0.02
    add_point_mass(arm.model, body, pos, mass, radius)
    mujoco.mj_setConst(arm.model, arm.data)
    spec = mujoco.MjSpec.from_file(str(_asset("pincher.xml")))
    name = mujoco.mj_id2name(arm.model, mujoco.mjtObj.mjOBJ_BODY, body)
    child = spec.body(name).add_body(pos=pos)
    child.explicitinertial, child.mass, child.ipos = True, mass, [0.0, 0.0, 0.0]
    child.inertia = [0.4 * mass * radius**2] * 3
    ref = Robot(spec.compile(), ee_site="ee", pid=arm.pid)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(arm.q_lower, arm.q_upper)
        qd, qdd = rng.standard_normal((2, arm.n_dof))
        got, want = arm.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def _asset(name):
    from importlib.resources import files

    return files("interrobot.robots") / "assets" / name


def test_ideal_is_the_old_simulation_and_key():
    arm = true_robot("pincher", IDEAL, seed=7)
    assert arm.hardware is None and not hasattr(arm, "model_error")
    traj = star_trajectory(arm, "pincher", "1")
    log, _ = run_trial(arm, traj, OracleFeedForward(arm), learn=False)
    old = load_robot("pincher")
    ref, _ = run_trial(old, traj, OracleFeedForward(old), learn=False)
    for k in ("q", "qd", "qdd", "tau", "x_ee"):
        assert np.array_equal(getattr(log, k), getattr(ref, k))
    spec = RunSpec("youbot", "1", "scratch", seed=3)
    assert spec.key == "youbot_star1_scratch_n30_lwpr_seed0".replace("seed0", "seed3")
    assert "realism" not in spec.as_dict() and spec.scratch().seed == 0


def test_seeded_realism_keys_and_scratch_runs_by_seed():
    spec = RunSpec("youbot", "2", "random", seed=3, realism="realistic")
    assert spec.key == "youbot_star2_random_n30_lwpr_realistic_seed3"
    assert spec.scratch().seed == 3 and spec.scratch().realism == "realistic"
    assert RunSpec("youbot", "2", "random", seed=3,
                   realism="realistic-actuation").scratch().seed == 0  # fmt: skip
    a = canonical_realism("realistic:time_constant=0.005,counts_per_rev=4096.0")
    assert a == "realistic:counts_per_rev=4096,time_constant=0.005"
    assert realism_of("youbot", a).sensing.counts_per_rev == 4096


def test_same_numbers_in_another_process():
    code = ("import json; from interrobot.realism import true_robot; "
            "print(json.dumps(true_robot('pincher', 'realistic', 5).model_error))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    assert json.loads(out) == json.loads(json.dumps(true_robot("pincher", "realistic", 5)
                                                    .model_error))  # fmt: skip


@pytest.mark.parametrize(
    "name, words",
    [
        ("nope", ["unknown realism preset 'nope'", "realistic-sensing"]),
        ("realistic:counts_per_rev=0", ["counts_per_rev", "[16, 4.29497e+09]", "0"]),
        ("realistic:time_constant=-1", ["time_constant", "-1"]),
        ("realistic-model:counts_per_rev=4096", ["'counts_per_rev'", "mass, com"]),
        ("realistic:counts_per_rev", ["NAME:setting=number"]),
        ("ideal:mass=0.1", ["ideal has no settings"]),
    ],
)
def test_bad_presets_are_refused_in_one_line(name, words, capsys):
    with pytest.raises(InvalidParameterError) as exc:
        RunSpec("pincher", "1", "scratch", realism=name)
    assert all(w in str(exc.value) for w in words) and "\n" not in str(exc.value)
    with pytest.raises(SystemExit) as stop:
        main(["learn", "pincher", "--realism", name])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "--realism" in err and "Traceback" not in err


ASSETS = Path(__file__).parent / "assets"


def _card(folder, realism: str) -> str:
    folder.mkdir()
    (folder / "arm6.xml").write_text((ASSETS / "arm6.xml").read_text())
    (folder / "arm.toml").write_text((ASSETS / "arm6.toml").read_text() + realism)
    return str(folder / "arm.toml")


def test_a_cards_realism_values_and_bad_ones(tmp_path):
    good = _card(tmp_path / "a", "[realism]\ncounts_per_rev = 1024\ntime_constant = 0.01\n")
    r = realism_of(good, "realistic")
    assert r.sensing.counts_per_rev == 1024 and r.actuation.time_constant == 0.01
    assert realism_of(good, "realistic-model").sensing is None  # only the parts it switches on
    assert realism_of(good, "realistic:counts_per_rev=2048").sensing.counts_per_rev == 2048
    bad = _card(tmp_path / "b", "[realism]\ncounts = 1024\n")
    with pytest.raises(InvalidParameterError, match="unknown \\[realism\\] setting 'counts'"):
        RunSpec(bad, "1", "scratch")
    with pytest.raises(InvalidParameterError, match="realism.counts_per_rev must be a finite"):
        load_card(_card(tmp_path / "c", '[realism]\ncounts_per_rev = "many"\n'))


def test_a_realistic_run_is_recorded_and_reused(tmp_path):
    store = Store(str(tmp_path))
    spec = RunSpec("pincher", "1", "scratch", seed=2, n_trials=2, realism="realistic")
    rec = run(store, spec)
    assert rec["spec"]["realism"] == "realistic" and RunSpec(**rec["spec"]) == spec
    assert 0.0 < rec["true_arm"]["payload_kg"] and len(rec["trials"]) == 2
    assert store.finished(spec, None)["trials"] == rec["trials"]  # reused, not redone
    assert rec["realism_settings"]["sensing"]["counts_per_rev"] == 262144
    changed = dict(rec, realism_settings={**rec["realism_settings"], "sensing": None})
    with pytest.raises(StaleRunError, match="other values of realism 'realistic'"):
        _check_realism_settings(changed, spec, "x.json")
    other = run(store, RunSpec("pincher", "1", "scratch", seed=3, n_trials=2, realism="realistic"))
    assert other["trials"][0]["ee_rms"] != rec["trials"][0]["ee_rms"]  # seeds differ


def test_track_nominal_is_the_users_model(tmp_path, capsys):
    out = {}
    for realism in (IDEAL, "realistic-model"):
        for ff in ("oracle", "nominal"):
            folder = tmp_path / f"{realism}-{ff}"
            assert main(["track", "planar2", "--feedforward", ff, "--realism", realism,
                         "--seed", "1", "--out", str(folder)]) == 0  # fmt: skip
            out[realism, ff] = json.loads((folder / "metrics.json").read_text())["ee_rms"]
    assert out[IDEAL, "oracle"] == out[IDEAL, "nominal"]
    assert out["realistic-model", "nominal"] > 2 * out["realistic-model", "oracle"]
    assert "realism=realistic-model" in capsys.readouterr().out


def test_babbling_under_a_preset_is_its_own_measured_file(tmp_path):
    store = Store(str(tmp_path))
    ideal = store.babbling("planar2", 0, True)
    real = store.babbling("planar2", 0, True, "realistic-sensing")
    assert store.babbling_path("planar2", 0, True) != store.babbling_path(
        "planar2", 0, True, "realistic-sensing")
    assert ideal.X.shape == real.X.shape and not np.array_equal(ideal.X, real.X)
    step = realism_of("planar2", "realistic-sensing").sensing.step
    n = ideal.X.shape[1] // 3
    np.testing.assert_allclose(real.X[:, :n] / step, np.rint(real.X[:, :n] / step), atol=1e-6)


def test_babble_and_correspond_take_a_preset(tmp_path, capsys):
    out = {}
    for realism in (IDEAL, "realistic-sensing"):
        folder = tmp_path / realism
        assert main(["babble", "planar2", "--planar", "--realism", realism, "--seed", "1",
                     "--out", str(folder / "b")]) == 0  # fmt: skip
        assert main(["correspond", "youbot", "planar2", "--planar", "--realism", realism,
                     "--seed", "1", "--out", str(folder / "c"), "--cache", str(folder)]) == 0
        with np.load(folder / "b" / "babbling.npz") as f:
            X = f["X"].copy()
        with np.load(folder / "c" / "correspondences.npz") as g:
            out[realism] = X, g["X_target"].copy()
    step = realism_of("planar2", "realistic-sensing").sensing.step
    X, Xt = out["realistic-sensing"]
    np.testing.assert_allclose(X[:, :2] / step, np.rint(X[:, :2] / step), atol=1e-6)  # encoders
    np.testing.assert_array_equal(Xt[:, :6], X)  # the same measured babbling
    assert not np.array_equal(X, out[IDEAL][0])
    with pytest.raises(SystemExit) as stop:
        main(["babble", "planar2", "--planar", "--realism", "realistc", "--out", str(tmp_path)])
    assert stop.value.code == 2 and "--realism" in capsys.readouterr().err


def test_the_compiled_physics_step_arithmetic_is_the_numpy_expressions_to_the_bit():
    from interrobot.realism import _encode_and_filter, _lagged_pd, _pd_on_measured

    rng = np.random.default_rng(3)
    n = 5
    ctrl, qm, vm, qpos, qvel = (rng.normal(size=n) for _ in range(5))
    kp, kd = rng.uniform(10, 900, n), rng.uniform(1, 50, n)
    out = np.empty(n)
    _pd_on_measured(ctrl, kp, kd, qm, vm, qpos, qvel, out)
    np.testing.assert_array_equal(out, ctrl - kp * (qm - qpos) - kd * (vm - qvel))
    limits, u, alpha = np.full(n, 50.0), rng.normal(size=n), 0.28
    expected = u + alpha * (np.clip(ctrl - kp * qm - kd * vm, -limits, limits) - u)
    _lagged_pd(ctrl, kp, kd, qm, vm, limits, alpha, u)
    np.testing.assert_array_equal(u, expected)  # some entries clipped at ±50, some not
    assert (np.abs(ctrl - kp * qm - kd * vm) > 50).any() and (np.abs(expected) < 50).any()
    step, dt, a = 2 * np.pi / 2**18, 5e-4, 0.85
    q = np.rint(qpos / step) * step
    v_expected = a * vm + (1 - a) * (q - qm) / dt
    _encode_and_filter(qpos, step, a, dt, qm, vm)
    np.testing.assert_array_equal(qm, q)
    np.testing.assert_array_equal(vm, v_expected)
