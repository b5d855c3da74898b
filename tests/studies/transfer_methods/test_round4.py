"""Round 4's report and rule (docs/protocol.md, "Round 4") on synthetic records with seeded
scratch runs: each seed against its own scratch, fractions and intervals as written out here."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import group_records
from interrobot.analysis.metrics import mean_interval
from interrobot.engine.spec import START_JITTER
from interrobot.studies.transfer_methods import r4

from ...records import record

JITTER = [[START_JITTER, 0.002]]


def _scratch(seed: int) -> list:
    # Falls from 8 to 1 over 20 trials, a little faster for higher seeds; plateau 1 mm.
    return list(np.r_[np.linspace(8, 1.0, 20 - seed), np.ones(10 + seed)] * 1e-3)


def _rec(target, star, init, errors, seed, babbling):
    r = record(target, star, init, errors, seed, None if init == "scratch" else
               {"youbot": "pincher", "pincher": "youbot"}[target],
               None if init == "scratch" else 16)  # fmt: skip
    r["spec"]["options"] = JITTER
    r["babbling_time"] = babbling
    return r


def _records(method_errors, seeds=(0, 1, 2), babbling=14.4, final=1.0):
    recs = []
    for target in ("youbot", "pincher"):
        for star in ("1", "2"):
            for seed in seeds:
                recs.append(_rec(target, star, "scratch", _scratch(seed), seed, 0.0))
                e = list(method_errors(seed))
                e[-1] *= final
                recs.append(_rec(target, star, "task-ridge", e, seed, babbling))
    return recs


def _levels_trials(errors) -> np.ndarray:
    e = np.asarray(errors) * 1e3
    return np.array([int(np.argmax(e <= c)) + 1 for c in (2.0, 1.78, 1.58, 1.41, 1.25)])


def test_each_seed_is_measured_against_its_own_scratch_run():
    # The method reaches every level in trial 2 of each star: t = 16.8 + 2 · 2 · 8.4 = 50.4 s.
    method = lambda seed: np.r_[3.0, np.full(29, 1.2)] * 1e-3  # noqa: E731
    exp = EXPERIMENTS["E6-select-r4"]
    m = r4.measures(group_records(_records(method, babbling=16.8)), exp, "youbot", "task-ridge")
    assert m["seeds"] == 3
    expected = []
    for seed in (0, 1, 2):
        t_s = 2 * 8.4 * _levels_trials(_scratch(seed))
        expected.append((t_s - (16.8 + 2 * 2 * 8.4)) / (t_s - 16.8))
    expected = np.array(expected)
    np.testing.assert_allclose(m["fraction"], expected)
    for j in range(5):
        assert m["fraction_ci"][j] == pytest.approx(mean_interval(expected[:, j]))
    assert m["score"] == pytest.approx(expected.mean(axis=0).min())
    assert m["final_ci"][0][0] == pytest.approx(1.2) and not m["non_inferior"]  # 1.2 mm vs 1


def test_the_rule_puts_a_non_inferior_trial_30_first():
    fast = lambda seed: np.full(30, 1.1e-3)  # noqa: E731 - every level at trial 1
    slower = lambda seed: np.r_[4.0, 3.0, np.full(28, 1.0)] * 1e-3  # noqa: E731
    recs = [r for r in _records(fast) if r["spec"]["init"] == "task-ridge"]
    for r in recs:  # fast ends 10 % above scratch: not non-inferior
        r["spec"]["init"] = "transfer-ridge-own"
    recs += _records(slower)
    exp = EXPERIMENTS["E6-select-r4"]
    chosen, score = r4.choose(group_records(recs), exp)
    assert score["transfer-ridge-own"][1] > score["task-ridge"][1]  # fast has the larger score
    assert not score["transfer-ridge-own"][0] and score["task-ridge"][0]
    assert chosen == "task-ridge"


def test_the_report_table_names_intervals_and_the_goal():
    method = lambda seed: np.r_[3.0, np.full(29, 1.0 + 0.01 * seed)] * 1e-3  # noqa: E731
    groups = group_records(_records(method, babbling=0.0))
    rows, md = r4.table(groups, EXPERIMENTS["E6-select-r4"])
    line = next(x for x in md if x.startswith("| youbot | task-ridge | 3 |"))
    assert "[" in line and line.endswith("| met |") or line.endswith("| not met |")
    scratch = next(x for x in md if x.startswith("| youbot | scratch | 3 |"))
    assert "time to accuracy [s]" in scratch
    row = next(r for r in rows if r["target"] == "youbot" and r["init"] == "task-ridge")
    assert row["seeds"] == 3 and row["fraction_2"] > 0.8


def test_round_5_never_chooses_the_physics_prior_and_names_what_the_source_adds():
    at_floor = lambda seed: np.full(30, 0.5e-3)  # noqa: E731 - every level at trial 1
    slower = lambda seed: np.r_[4.0, 3.0, np.full(28, 1.0)] * 1e-3  # noqa: E731
    recs = _records(slower, babbling=1.2)
    for r in recs:
        if r["spec"]["init"] == "task-ridge":
            r["spec"]["init"] = "transfer-rbd-b1"
    recs += [{**r, "babbling_time": 0.0, "spec": {**r["spec"], "init": "rbd-prior",
                                                  "source": None, "latent_dim": None}}
             for r in _records(at_floor) if r["spec"]["init"] == "task-ridge"]  # fmt: skip
    groups = group_records(recs)
    exp = EXPERIMENTS["E6-select-r5"]
    chosen, score = r4.choose(groups, exp)
    assert chosen == "transfer-rbd-b1" and "rbd-prior" not in score
    prior = r4.measures(groups, exp, "youbot", "rbd-prior")
    method = r4.measures(groups, exp, "youbot", "transfer-rbd-b1")
    assert prior["score"] == pytest.approx(1.0) and method["score"] < 1.0
    (youbot, _) = r4.claims(groups, exp)
    assert "transfer-rbd-b1" in youbot["measured"]
    assert f"the source adds {method['score'] - 1.0:+.2f}" in youbot["measured"]
