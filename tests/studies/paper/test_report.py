"""Report tables and claim verdicts on synthetic run records with known answers."""

from __future__ import annotations

import pytest

from interrobot.analysis.claims import saving_per_seed as saving
from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import group_records
from interrobot.analysis.report import judge_claims
from interrobot.analysis.tables import table_ii

from ...records import curve as _curve
from ...records import record as _record


def _records(transfer_at, random_at=(20, 20)):
    recs = []
    for target, source in (("youbot", "pincher"), ("pincher", "youbot")):
        for i, star in enumerate(("1", "2")):
            recs.append(_record(target, star, "scratch", _curve(20)))
            for seed in (0, 1):
                recs.append(_record(target, star, "random", _curve(random_at[i]), seed))
                for init in ("transfer-pa", "transfer-lpa"):
                    recs.append(
                        _record(target, star, init, _curve(transfer_at[i]), seed, source, 16)
                    )
    return recs


def test_table_ii_counts_trials_and_savings_like_the_paper():
    groups = group_records(_records(transfer_at=(4, 5)))
    rows, md = table_ii(groups, EXPERIMENTS["E1"])
    youbot = {r["init"]: r for r in rows if r["target"] == "youbot"}
    assert youbot["scratch"]["total_time_s_mean"] == pytest.approx(40 * 8.4)
    # (4 + 5) trials x 8.4 s + 14.4 s babbling, against 40 x 8.4 s from scratch
    assert youbot["transfer-pa"]["total_time_s_mean"] == pytest.approx(9 * 8.4 + 14.4)
    assert youbot["transfer-pa"]["saving_pct_mean"] == pytest.approx(
        100 * (1 - (9 * 8.4 + 14.4) / (40 * 8.4))
    )
    assert "| youbot | transfer-PA | 4.0 ± 0.0 | 5.0 ± 0.0 |" in md


def test_claims_follow_the_measured_savings():
    good = {
        c["claim"]: c["verdict"]
        for c in judge_claims(group_records(_records(transfer_at=(4, 5))), [EXPERIMENTS["E1"]])
    }
    assert good["Transfer saves training time of the youbot"] == "reproduced"
    assert good["Random initialisation helps the youbot less than transfer (which helps)"] == (
        "reproduced"
    )
    bad = {
        c["claim"]: c["verdict"]
        for c in judge_claims(group_records(_records(transfer_at=(25, 25))), [EXPERIMENTS["E1"]])
    }
    assert bad["Transfer saves training time of the youbot"] == "not reproduced"
    groups = group_records(_records(transfer_at=(25, 25)))
    assert saving(groups, "youbot", "transfer-pa").mean() < 0


def test_each_experiment_reads_its_own_transfer_cells():
    """E1 and E2 both transfer to the youbot: each table must take its own source's runs."""
    recs = _records(transfer_at=(4, 5))
    for i, star in enumerate(("1", "2")):
        recs.append(_record("youbot", star, "transfer-pa", _curve((12, 13)[i]), 0, "arm3", 7))
    recs.insert(0, recs.pop())  # the arm3 cells first, so a lookup that ignores the source errs
    recs.insert(0, recs.pop())
    groups = group_records(recs)
    _, e1 = table_ii(groups, EXPERIMENTS["E1"])
    _, e2 = table_ii(groups, EXPERIMENTS["E2"])
    assert "| youbot | transfer-PA | 4.0 ± 0.0 | 5.0 ± 0.0 |" in e1
    assert "| youbot | transfer-PA | 12 | 13 |" in e2
