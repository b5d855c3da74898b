"""The rigid-body learner ``rbd``: its regressor against MuJoCo's inverse dynamics, its recursive
least squares against a batch solve, the physically consistent projection, the estimator
contract (docs/learners.md, "rbd")."""

from __future__ import annotations

import copy
import os
import pickle

import mujoco
import numpy as np
import pytest
from sklearn.base import clone

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.learners import LEARNERS, load_learner, save_learner
from interrobot.learners.rbd import (
    N_JOINT,
    N_LINK,
    RigidBodyLearner,
    default_rbd,
    describe_model,
    nominal_parameters,
    parameter_scales,
    project_consistent,
)
from interrobot.learning import LearnerFeedForward
from interrobot.robots import get_spec, load_robot
from interrobot.robots.adapt import arm_model

ASSETS = os.path.join(os.path.dirname(__file__), "assets")
MENAGERIE = os.path.join(ASSETS, "menagerie")


def _menagerie(name: str, ee: str) -> mujoco.MjModel:
    with open(os.path.join(MENAGERIE, f"{name}.xml"), encoding="utf-8") as f:
        return arm_model(f.read(), (), ee, robot=name).model  # as a Robot simulates it


def _models() -> dict[str, mujoco.MjModel]:
    return {
        **{name: load_robot(name).model for name in ("youbot", "pincher", "arm3")},
        "arm7 card": load_robot(os.path.join(ASSETS, "arm7.toml")).model,
        # Panda: its locked fingers ride on the last link; PiPER: gravcomp on every body.
        "panda": _menagerie("panda", "hand"),
        "piper": _menagerie("piper", "link6"),
    }


MODELS = _models()


def _random_states(m: mujoco.MjModel, rng, k: int = 15):
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    for _ in range(k):
        yield rng.uniform(lo, hi), 2 * rng.standard_normal(m.nv), 3 * rng.standard_normal(m.nv)


def _inverse(m: mujoco.MjModel, q, v, a) -> np.ndarray:
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qacc[:] = q, v, a
    mujoco.mj_inverse(m, d)
    return d.qfrc_inverse.copy()


def _no_contacts(m: mujoco.MjModel) -> mujoco.MjModel:
    """The model without contacts and joint limits (constraints the regressor does not model
    and random states may hit)."""
    m = copy.copy(m)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    return m


@pytest.mark.parametrize("name", MODELS)
def test_regressor_times_the_true_parameters_is_mj_inverse(name):
    """Y(q, q̇, q̈) θ = qfrc_inverse: gravity, Coriolis, armature, damping, MuJoCo's frictionloss
    constraint (and gravcomp), at random states and at slow ones (where the friction is not
    saturated)."""
    m = _no_contacts(MODELS[name])
    arm = describe_model(m)
    model = RigidBodyLearner(arm=arm)
    theta = nominal_parameters(arm)
    rng = np.random.default_rng(0)
    for q, v, a in _random_states(m, rng):
        for slow in (1.0, 1e-3):
            tau = _inverse(m, q, slow * v, a)
            np.testing.assert_allclose(model.regressor(np.r_[q, slow * v, a]) @ theta, tau,
                                       rtol=0, atol=1e-9 * max(1.0, np.abs(tau).max()))  # fmt: skip


@pytest.mark.parametrize("name", ["youbot", "pincher"])
def test_frictionloss_is_a_soft_constraint_not_a_sign(name):
    """MuJoCo's frictionloss in mj_inverse: at most frictionloss, ±frictionloss·sign(q̇) once
    the velocity dominates, and in between a torque that also depends on q̈ (not sign(q̇))."""
    m = _no_contacts(MODELS[name])
    plain = copy.copy(m)
    plain.dof_frictionloss[:] = 0
    fl = m.dof_frictionloss
    rng = np.random.default_rng(1)
    for q, v, a in _random_states(m, rng):
        friction = _inverse(m, q, v, a) - _inverse(plain, q, v, a)
        assert np.all(np.abs(friction) <= fl + 1e-12)
        fast = np.sign(v) * np.maximum(np.abs(v), 1.0)
        friction = _inverse(m, q, fast, a / 10) - _inverse(plain, q, fast, a / 10)
        np.testing.assert_allclose(friction, fl * np.sign(fast), rtol=1e-9)
    zero = np.zeros(m.nv)  # at rest, accelerating: the friction opposes the acceleration
    q = 0.5 * (m.jnt_range[:, 0] + m.jnt_range[:, 1])
    friction = _inverse(m, q, zero, 100 + zero) - _inverse(plain, q, zero, 100 + zero)
    np.testing.assert_allclose(friction, fl)


def _data(model: RigidBodyLearner, theta: np.ndarray, rng, k: int, noise: float = 0.0):
    n = len(model.arm["joints"])
    X = np.hstack([rng.uniform(-1.5, 1.5, (k, n)), rng.standard_normal((k, 2 * n))])
    Y = np.array([model.regressor(x) @ theta for x in X])
    return X, Y + noise * rng.standard_normal(Y.shape)


def _batch_solution(model: RigidBodyLearner, X, Y, lam: float, w: float) -> np.ndarray:
    """The plain reference: the weighted regularised least-squares normal equations."""
    arm = model.arm
    s = parameter_scales(arm, model.norm_out)
    out = np.broadcast_to(np.asarray(model.norm_out, dtype=float), (len(arm["joints"]),))
    N = len(X)
    A = lam**N * w * np.diag(1 / s**2)
    b = A @ nominal_parameters(arm)
    for i, (x, y) in enumerate(zip(X, Y, strict=True)):
        phi = model.regressor(x) / out[:, None]
        A += lam ** (N - 1 - i) * phi.T @ phi
        b += lam ** (N - 1 - i) * phi.T @ (y / out)
    return np.linalg.solve(A, b)


@pytest.mark.parametrize("lam, w", [(1.0, 1.0), (0.995, 0.3)])
def test_recursive_least_squares_is_the_batch_solution(lam, w):
    spec = get_spec("arm3")
    model = default_rbd(spec).set_params(forgetting=lam, prior_weight=w, consistency="none")
    rng = np.random.default_rng(2)
    true = nominal_parameters(model.arm) * rng.uniform(0.7, 1.3, N_JOINT * 3)
    X, Y = _data(model, true, rng, 300, noise=0.05)
    for x, y in zip(X, Y, strict=True):
        model.update_one(x, y)
    ref = _batch_solution(model, X, Y, lam, w)
    np.testing.assert_allclose(model.theta_, ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())
    batch = clone(model).fit(X, Y)  # partial_fit of a batch: the information form
    np.testing.assert_allclose(batch.theta_, ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_allclose(batch.P_, model.P_, rtol=1e-6, atol=1e-12)


def test_identification_recovers_perturbed_masses():
    """A prior with every link 1.3x heavier (same centres of mass) and friction 1.3x is
    identified from exciting data: its torques become the true arm's."""
    spec = get_spec("pincher")
    true_model = default_rbd(spec)
    true = nominal_parameters(true_model.arm)
    arm = copy.deepcopy(true_model.arm)
    arm["inertia"] = (1.3 * np.asarray(arm["inertia"])).tolist()
    arm["damping"] = (1.3 * np.asarray(arm["damping"])).tolist()
    model = clone(true_model).set_params(arm=arm)
    rng = np.random.default_rng(3)
    X, Y = _data(true_model, true, rng, 400)
    before = np.sqrt(np.mean((model.predict(X) - Y) ** 2))
    for x, y in zip(X, Y, strict=True):
        model.update_one(x, y)
    Xt, Yt = _data(true_model, true, rng, 100)  # new states
    after = np.sqrt(np.mean((model.predict(Xt) - Yt) ** 2))
    assert before > 0.05 * np.sqrt(np.mean(Y**2))
    # 1 %: the prior (weight 1e-3) still pulls weakly excited directions towards the card's.
    assert after < 0.01 * before, (before, after)


def _pseudo(pi):
    """Plain pseudo-inertia of one link (Wensing et al.): [[½tr(I)1 − I, h], [hᵀ, m]]."""
    I = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = pi[1:4]
    J[3, 3] = pi[0]
    return J


def _consistent(rng, n):
    theta = np.zeros(N_JOINT * n)
    for i in range(n):
        L = rng.standard_normal((4, 4))
        J = L @ L.T + 0.1 * np.eye(4)  # any positive definite J is a body's
        S = J[:3, :3]
        I = np.trace(S) * np.eye(3) - S
        theta[N_LINK * i : N_LINK * (i + 1)] = [J[3, 3], *J[:3, 3], I[0, 0], I[0, 1], I[1, 1],
                                                I[0, 2], I[1, 2], I[2, 2]]  # fmt: skip
    theta[N_LINK * n :] = rng.uniform(0, 1, 3 * n)
    return theta


def test_projection_gives_consistent_parameters_and_keeps_consistent_ones():
    rng = np.random.default_rng(4)
    n = 4
    good = _consistent(rng, n)
    np.testing.assert_array_equal(project_consistent(good, n), good)
    for _ in range(20):
        bad = good + rng.standard_normal(len(good))
        p = project_consistent(bad, n)
        for i in range(n):
            J = _pseudo(p[N_LINK * i : N_LINK * (i + 1)])
            w, V = np.linalg.eigh(_pseudo(bad[N_LINK * i : N_LINK * (i + 1)]))
            np.testing.assert_allclose(J, (V * np.maximum(w, 0)) @ V.T, atol=1e-12)  # reference
            assert np.linalg.eigvalsh(J).min() > -1e-12
            pi = p[N_LINK * i : N_LINK * (i + 1)]
            I = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
            if pi[0] > 1e-9:  # the rotational inertia about the centre of mass and triangles
                c = pi[1:4] / pi[0]
                Ic = np.linalg.eigvalsh(I - pi[0] * (c @ c * np.eye(3) - np.outer(c, c)))
                assert Ic.min() > -1e-9 and 2 * Ic.max() <= Ic.sum() + 1e-9
        assert np.all(p[N_LINK * n :] >= 0)
        np.testing.assert_allclose(project_consistent(p, n), p, atol=1e-12)  # idempotent


def test_predictions_use_the_projection_and_the_recursion_keeps_its_estimate():
    model = default_rbd(get_spec("arm3"))
    rng = np.random.default_rng(5)
    X, Y = _data(model, nominal_parameters(model.arm), rng, 50)
    model.partial_fit(X, -Y)  # an arm that falls up: no consistent parameters explain it
    n = 3
    np.testing.assert_allclose(model.parameters_, project_consistent(model.theta_, n))
    assert not np.allclose(model.parameters_, model.theta_)
    np.testing.assert_allclose(model.predict_one(X[0]), model.regressor(X[0]) @ model.parameters_)
    raw = clone(model).set_params(consistency="none").fit(X, -Y)
    np.testing.assert_allclose(raw.parameters_, model.theta_)


def test_an_update_and_a_prediction_at_one_sample_share_its_regressor_exactly():
    model = default_rbd(get_spec("arm3"))
    rng = np.random.default_rng(7)
    X, Y = _data(model, 1.2 * nominal_parameters(model.arm), rng, 12)
    for i in range(len(X) - 1):
        model.update_one(X[i], Y[i])
        at_x, at_next = model.predict_one(X[i]), model.predict_one(X[i + 1])
        at_x_again = model.predict_one(X[i])
        for x, p in ((X[i], at_x), (X[i + 1], at_next), (X[i], at_x_again)):
            np.testing.assert_array_equal(p, model.regressor(x) @ model.parameters_)
    # A caller that changes the array regressor() gave changes no later prediction.
    expected = model.predict_one(X[0])
    model.regressor(X[0])[:] = 1e6
    np.testing.assert_array_equal(model.predict_one(X[0]), expected)


# ------------------------------------------------------------------------ estimator contract
def test_contract_fit_partial_fit_params_and_files(tmp_path):
    spec = get_spec("pincher")
    model = default_rbd(spec)
    assert LearnerFeedForward(model).fitted  # the prior predicts in trial 1
    rng = np.random.default_rng(6)
    X, Y = _data(model, 1.1 * nominal_parameters(model.arm), rng, 40, noise=0.01)
    looped = clone(model)
    for i in range(0, 40, 10):
        looped.partial_fit(X[i : i + 10], Y[i : i + 10])
    fitted = clone(model).fit(X, Y)
    np.testing.assert_allclose(fitted.theta_, looped.theta_, rtol=1e-8, atol=1e-12)
    assert fitted.n_samples_seen_ == 40 and fitted.n_features_in_ == 12
    params = fitted.get_params()
    assert set(params) == {"arm", "forgetting", "prior_weight", "consistency",
                           "coulomb_velocity", "norm_out"}  # fmt: skip
    again = RigidBodyLearner(**params)
    assert again.get_params()["forgetting"] == 1.0
    # Files: the learner's own .npz (no pickle), and pickling keeps predictions too.
    path = tmp_path / "rbd.npz"
    save_learner(fitted, path)
    loaded = load_learner(path, "rbd")
    np.testing.assert_array_equal(loaded.predict(X), fitted.predict(X))
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(fitted)).predict(X), fitted.predict(X))
    # Discount: the information counts less, the estimate is unchanged.
    P = fitted.P_.copy()
    fitted.discount(0.5)
    np.testing.assert_allclose(fitted.P_, 2 * P)
    # Fitted again from scratch: the prior, not the old data.
    np.testing.assert_allclose(fitted.fit(X[:2], Y[:2]).n_samples_seen_, 2)


def test_bad_settings_and_inputs_are_refused_in_one_line():
    for name, what in [("rbd:forgetting=2", "forgetting"), ("rbd:prior_weight=0", "prior_weight"),
                       ("rbd:consistency=maybe", "consistency"),
                       ("rbd:coulomb_velocity=0", "coulomb_velocity")]:  # fmt: skip
        with pytest.raises(InvalidParameterError, match=what) as err:
            LEARNERS.get(name)
        assert "\n" not in str(err.value)
    with pytest.raises(NotFittedError, match="no arm"):
        RigidBodyLearner().predict_one(np.zeros(6))
    model = default_rbd(get_spec("arm3"))
    with pytest.raises(InvalidInputError, match="9 finite values"):
        model.predict_one(np.zeros(8))
    with pytest.raises(InvalidInputError, match="finite"):
        model.update_one(np.zeros(9), np.array([np.nan, 0, 0]))
    with pytest.raises(InvalidInputError, match="9 columns"):
        model.fit(np.zeros((5, 4)), np.zeros((5, 3)))
