"""E7 (learners × initialisations): its grid, its cells beside the paper's experiments', and its
claims and report on synthetic records with known answers."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import find_group, group_records
from interrobot.analysis.report import ReportContext, judge_claims
from interrobot.analysis.tables import table_ii
from interrobot.studies.learner_selection.e7 import SELECT_LEARNERS
from interrobot.studies.transfer_methods.e6 import CHOSEN as TRANSFER_CHOSEN

from ...records import curve as _curve
from ...records import record

E7 = EXPERIMENTS["E7"]


def _records(learner, scratch_at=20, transfer_at=4, floor=0.001, first=0.02, inits=None):
    recs = []
    for target, source in (("youbot", "pincher"), ("pincher", "youbot")):
        for star in ("1", "2"):
            scratch = _curve(scratch_at, floor=floor)
            recs.append(record(target, star, "scratch", scratch, learner=learner))
            for seed in (5, 6):
                recs.append(
                    record(target, star, "random", _curve(15, floor=floor), seed, learner=learner)
                )
                for init in inits or ("transfer-pa", "transfer-lpa"):
                    e = _curve(transfer_at, floor=floor, start=first)
                    recs.append(record(target, star, init, e, seed, source, 16, learner))
    return recs


def test_e7_select_compares_variants_on_cases_e7_does_not_report():
    select = EXPERIMENTS.get("E7-select")
    assert not select.in_default
    specs = select.runs((0, 1, 2, 3, 4))
    assert {s.learner for s in specs} == set(SELECT_LEARNERS)
    assert {s.target for s in specs} == {"arm3"}  # E7 reports the youbot and the pincher
    assert {s.seed for s in specs if s.init != "scratch"} == {0, 1, 2, 3, 4}
    assert not {s.target for s in specs} & {t for _, t in E7.pairs}


def test_selection_takes_the_smallest_mean_summed_error_and_keeps_the_default_on_a_tie():
    from interrobot.studies.learner_selection.e7 import selection

    select = EXPERIMENTS.get("E7-select")
    names = ("lgp", "lgp:w_gen=0.7", "lgp:w_gen=0.3", "issgpr", "issgpr:n_features=50")
    exp = dataclasses.replace(select, learners=names)
    levels = {"lgp": 2.0, "lgp:w_gen=0.7": 1.0, "lgp:w_gen=0.3": 1.0, "issgpr": 1.0,
              "issgpr:n_features=50": 1.0}  # fmt: skip
    records = [r for n, v in levels.items() for r in _select_records(exp, n, v)]
    rows = {r["learner"]: r for r in selection(group_records(records), exp)}
    # a tie: the default (issgpr), else the candidate listed first (w_gen=0.7)
    assert [n for n, r in rows.items() if r["chosen"]] == ["lgp:w_gen=0.7", "issgpr"]
    assert rows["lgp"]["score_mm"] == pytest.approx(2 * rows["lgp:w_gen=0.7"]["score_mm"])
    # a candidate missing a cell is not eligible
    rows = selection(group_records(records[1:]), exp)
    assert rows[0]["score_mm"] == float("inf") and not rows[0]["chosen"]


def _select_records(exp, learner, level):
    """One record per run of ``exp`` for ``learner``: errors ``level`` mm in every trial."""
    out = []
    for spec in exp.runs((0, 1)):
        if spec.learner == learner:
            errors = list(np.full(spec.n_trials, level * 1e-3))
            out.append(record(spec.target, spec.star, spec.init, errors, spec.seed,
                              spec.source, spec.latent_dim, learner))  # fmt: skip
    return out


def test_e7_grid_is_each_learner_s_e1_grid():
    specs = E7.runs((5, 6), learner="ignored-by-e7")
    assert {s.learner for s in specs} == set(E7.learners)
    for learner in E7.learners:
        mine = [s for s in specs if s.learner == learner]
        # 4 scratch + 2 seeds x 4 (target, star) x (random, transfer-pa, issue 15's method)
        assert len(mine) == 4 + 2 * 4 * 3
        assert {s.init for s in mine} == {"scratch", "random", "transfer-pa", *TRANSFER_CHOSEN}
        assert {s.seed for s in mine if s.init != "scratch"} == {5, 6}
    assert len({s.key for s in specs}) == len(specs)


@pytest.mark.skipif("E1" not in EXPERIMENTS, reason="needs the paper study's E1 beside E7")
def test_paper_experiments_read_their_own_learner_beside_e7_cells():
    E1 = EXPERIMENTS["E1"]
    lwpr = _records("lwpr")
    other = _records("issgpr", scratch_at=3, transfer_at=2, floor=0.0005)
    alone = judge_claims(group_records(lwpr), [E1])
    mixed = group_records(other + lwpr)  # the other learner's cells come first
    assert judge_claims(mixed, [E1], "lwpr") == alone
    assert judge_claims(mixed, [E1]) == alone  # no learner named: the paper's
    assert table_ii(E1.own_groups(mixed, "lwpr"), E1)[1] == table_ii(group_records(lwpr), E1)[1]
    # a grid of one other learner (reproduce --learner issgpr) reads that learner
    assert judge_claims(mixed, [E1], "issgpr") == judge_claims(group_records(other), [E1])
    g = find_group(mixed, "youbot", "1", "scratch", learner="issgpr")
    assert g.learner == "issgpr" and g.errors[0, -1] == 0.0005


def test_e7_claims_name_where_a_learner_is_worse_than_lwpr():
    recs = _records("lwpr", inits=("transfer-pa",))
    recs += _records("issgpr", floor=0.0005, inits=("transfer-pa",))
    # LGP ends higher than LWPR everywhere and transfer does not lower its first trial
    recs += _records("lgp", floor=0.003, first=0.05, inits=("transfer-pa",))
    claims = {c["claim"]: c for c in judge_claims(group_records(recs), [E7])}
    worse = claims[
        "No new learner is worse than LWPR on the trial-30 error of every robot and star"
    ]
    assert worse["verdict"] == "not reproduced"
    assert "I-SSGPR worse on 0 of 12 cells;" in worse["measured"]
    assert "LGP worse on 12 of 12 cells: youbot S1 scratch (3.00 vs 1.00 mm)" in worse["measured"]
    first = claims["Transfer helps each learner's first trial (lower than its scratch first trial)"]
    assert first["verdict"] == "not reproduced"
    assert "youbot S2 20.0 → 50.0 (not lower)" in first["measured"]

    better = _records("lwpr", first=0.01, inits=("transfer-pa",))
    better += _records("issgpr", floor=0.0005, first=0.01, inits=("transfer-pa",))
    better += _records("lgp", floor=0.001, first=0.01, inits=("transfer-pa",))
    verdicts = {c["claim"]: c["verdict"] for c in judge_claims(group_records(better), [E7])}
    assert set(verdicts.values()) == {"reproduced"}


def test_e7_report_tables_and_figure(tmp_path):
    recs = _records("lwpr", inits=("transfer-pa",))
    recs += _records("issgpr", scratch_at=3, floor=0.0005, inits=("transfer-pa",))
    recs += _records("lgp", inits=("transfer-pa",))
    ctx = ReportContext(None, E7.own_groups(group_records(recs)), str(tmp_path))
    lines, rows = E7.report(ctx, E7)
    assert len(rows) == 3 * 4 * 3
    row = next(
        r
        for r in rows
        if (r["learner"], r["target"], r["star"], r["init"]) == ("issgpr", "youbot", "1", "scratch")
    )
    assert row["trials_mean"] == 3  # against its own plateau
    assert row["trials_to_lwpr_theta_mean"] == 3  # 0.5 mm is below LWPR's 1.1 mm
    assert row["summed_error_mm_mean"] == 2 * 20 + 28 * 0.5
    assert row["final_error_mm"] == 0.5 and row["wall_per_trial_s"] == 0.5
    assert os.path.exists(tmp_path / "E7_learning.png")
    assert os.path.exists(tmp_path / "E7_learners.csv")
    assert any("E7_learning.png" in line for line in lines)


def test_pretraining_candidates_are_valid_explicit_variants_of_the_current_defaults():
    from interrobot.learners import LEARNERS
    from interrobot.learners.base import canonical_learner
    from interrobot.studies.learner_selection.e7 import PRETRAIN_DEFAULTS, PRETRAIN_LEARNERS

    for name in PRETRAIN_DEFAULTS + PRETRAIN_LEARNERS:
        assert canonical_learner(name) == name  # the spelling of their run keys
        LEARNERS.get(name)  # a bad setting is refused when the name is parsed
    with pytest.raises(Exception, match="keep_first_batch"):
        LEARNERS.get("lgp:keep_first_batch=maybe").factory  # noqa: B018


def test_pretrain_choice_reads_the_pretrained_cells_and_keeps_the_default_on_a_tie():
    from interrobot.studies.learner_selection.e7 import (
        PRETRAIN_DEFAULTS,
        PRETRAIN_LEARNERS,
        pretrain_choice,
    )

    seeds = (0, 1, 2, 3, 4)
    level = {PRETRAIN_DEFAULTS[0]: 2.0, PRETRAIN_LEARNERS[0]: 1.0,  # I-SSGPR: the variant
             PRETRAIN_DEFAULTS[1]: 1.0, PRETRAIN_LEARNERS[1]: 1.0,  # LGP: a tie ...
             PRETRAIN_LEARNERS[2]: 3.0}  # fmt: skip
    table = {}
    for name, v in level.items():
        for star in ("1", "2"):
            table[(name, "arm3", star, "transfer-pa")] = {k: np.full(30, v) for k in seeds}
            # scratch cells do not count, however large
            table[(name, "arm3", star, "scratch")] = {0: np.full(30, 100.0 if v == 1 else 0)}
    out = pretrain_choice(table)
    assert out["issgpr"][0] == PRETRAIN_LEARNERS[0]
    assert out["issgpr"][1][PRETRAIN_DEFAULTS[0]] == pytest.approx(60.0)
    assert out["lgp"][0] == PRETRAIN_DEFAULTS[1]  # ... keeps the default
    del table[(PRETRAIN_LEARNERS[0], "arm3", "2", "transfer-pa")][3]  # a seed missing
    out = pretrain_choice(table)
    assert out["issgpr"][0] == PRETRAIN_DEFAULTS[0]
    assert out["issgpr"][1][PRETRAIN_LEARNERS[0]] == float("inf")
