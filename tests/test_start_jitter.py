"""The seeded start jitter of round 4 (docs/protocol.md, "Round 4"): it makes scratch runs differ
by seed, and it is absent from every run that does not ask for it (E1-E5's keys stay)."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.analysis.experiment import Experiment
from interrobot.control import run_trial
from interrobot.engine.spec import START_JITTER, RunSpec
from interrobot.exceptions import InvalidParameterError
from interrobot.learners.rff import ISSGPR
from interrobot.learning import JITTER_STREAM, learn_online, start_offsets
from interrobot.trajectories import joint_trajectory, star_path


def test_offsets_are_seeded_bounded_and_absent_without_jitter():
    a = start_offsets(3, 4, 0.002, seed=7)
    expected = np.random.default_rng((JITTER_STREAM, 7)).uniform(-0.002, 0.002, (4, 3))
    np.testing.assert_array_equal(np.array(a), expected)
    assert np.all(np.abs(np.array(a)) <= 0.002) and len({x.tobytes() for x in a}) == 4
    assert not np.array_equal(np.array(start_offsets(3, 4, 0.002, seed=8)), expected)
    assert start_offsets(3, 4, 0.0, seed=7) == [None] * 4
    with pytest.raises(InvalidParameterError, match="start_jitter"):
        start_offsets(3, 4, -0.001, seed=0)


def test_a_trial_starts_at_the_offset_posture(two_link, two_link_star):
    traj = joint_trajectory(two_link, star_path(two_link_star))
    offset = np.array([0.003, -0.002])
    log, _ = run_trial(two_link, traj, None, learn=False, start_offset=offset)
    np.testing.assert_allclose(log.q[0], traj.q[0] + offset, atol=1e-12)
    plain, _ = run_trial(two_link, traj, None, learn=False)
    np.testing.assert_array_equal(plain.q[0], traj.q[0])


def _learner():
    return ISSGPR(n_features=50, length_scale=2.0, noise_var=1e-4, min_length_scale=2.0,
                  norm_in=[1, 1, 2, 2, 20, 20])  # fmt: skip


def test_jittered_runs_differ_by_seed_and_repeat_for_the_same_seed(two_link, two_link_star):
    traj = joint_trajectory(two_link, star_path(two_link_star))
    runs = [learn_online(two_link, traj, _learner(), 2, start_jitter=0.003, seed=s).errors
            for s in (0, 0, 1)]  # fmt: skip
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_scratch_keeps_the_jitter_and_the_seed_and_nothing_else_changes():
    plain = RunSpec(target="youbot", star="1", init="random", seed=3)
    assert plain.scratch().seed == 0 and plain.scratch().options == ()
    assert plain.scratch().key == "youbot_star1_scratch_n30_lwpr_seed0"  # E1-E5's key, as before
    j = RunSpec(target="youbot", star="1", init="random", seed=3, options=((START_JITTER, 0.002),))
    assert j.scratch().seed == 3 and j.scratch().options == ((START_JITTER, 0.002),)
    assert j.scratch().key == "youbot_star1_scratch_start_jitter0.002_n30_lwpr_seed3"
    for bad in (0, -0.001, 0.5, "0.002"):
        with pytest.raises(InvalidParameterError, match=START_JITTER):
            RunSpec(target="youbot", star="1", init="scratch", options=((START_JITTER, bad),))


def test_an_experiment_with_the_jitter_has_a_scratch_run_per_seed():
    kw = dict(name="X", title="x", pairs=(("pincher", "youbot"),), stars=("1",),
              inits=("scratch", "random"), latent_dims=(16,))  # fmt: skip
    plain = Experiment(**kw).runs((0, 1, 2))
    assert [s.seed for s in plain if s.init == "scratch"] == [0]
    jittered = Experiment(**kw, run_options=((START_JITTER, 0.002),)).runs((0, 1, 2))
    assert sorted(s.seed for s in jittered if s.init == "scratch") == [0, 1, 2]
    assert all(s.option(START_JITTER) == 0.002 for s in jittered)


def test_a_deterministic_initialisation_gets_a_run_per_seed_under_the_jitter_as_scratch():
    from interrobot.studies.transfer_methods import inits  # noqa: F401 - registers rbd-prior

    kw = dict(name="X", title="x", pairs=(("pincher", "youbot"),), stars=("1",),
              inits=("scratch", "rbd-prior"), latent_dims=(16,))  # fmt: skip
    plain = Experiment(**kw).runs((0, 1, 2))
    assert [s.seed for s in plain if s.init == "rbd-prior"] == [0]  # one run serves every seed
    jittered = Experiment(**kw, run_options=((START_JITTER, 0.002),)).runs((0, 1, 2))
    assert sorted(s.seed for s in jittered if s.init == "rbd-prior") == [0, 1, 2]
    real = Experiment(**kw).runs((0, 1), realism="realistic")
    assert sorted(s.seed for s in real if s.init == "rbd-prior") == [0, 1]
