"""Reports say no more than the runs show (issue 23, "Honest reports"): censored Table II cells
and bounds marked, no spread for one seed, a column per star run, and the PA ≈ LPA claim not
testable where LPA chose one cluster (it is PA then). Synthetic records with known answers."""

from __future__ import annotations

import dataclasses

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import group_records
from interrobot.analysis.own import card_experiment
from interrobot.analysis.report import judge_claims
from interrobot.analysis.tables import detail_table, table_ii

from ...records import curve as _curve
from ...records import record as _record

NEVER = 31  # a curve that stays at its start over 30 trials: never converges


def _records(transfer_at, random_at=(20, 20), seeds=(0, 1), ks=(2,)):
    recs = []
    for target, source in (("youbot", "pincher"), ("pincher", "youbot")):
        for i, star in enumerate(("1", "2")):
            recs.append(_record(target, star, "scratch", _curve(20)))
            for seed in seeds:
                at = random_at[i][seed] if isinstance(random_at[i], tuple) else random_at[i]
                recs.append(_record(target, star, "random", _curve(at), seed))
                for init in ("transfer-pa", "transfer-lpa"):
                    r = _record(target, star, init, _curve(transfer_at[i]), seed, source, 16)
                    if init == "transfer-lpa":
                        r["lpa_n_clusters"] = ks[seed % len(ks)]
                    recs.append(r)
    return recs


def _line(md: str, target: str, init: str) -> str:
    return next(x for x in md.splitlines() if x.startswith(f"| {target} | {init} |"))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip("|").split("|")]


def test_censored_cells_times_and_savings_are_marked_as_bounds():
    recs = _records(transfer_at=(NEVER, 5), random_at=((20, NEVER), (20, 20)))
    rows, md = table_ii(group_records(recs), EXPERIMENTS["E1"])
    pa = _cells(_line(md, "youbot", "transfer-PA"))
    assert pa[2:4] == [">30", "5.0 ± 0.0"]  # no seed converged on Star 1 within 30 trials
    assert pa[4].startswith("≥") and pa[5].startswith("≤"), pa
    rnd = _cells(_line(md, "youbot", "random"))
    assert rnd[2] == "≥25.0 ± 5.0"  # one seed of two did not converge
    assert rnd[4].startswith("≥") and rnd[5].startswith("≤"), rnd
    scratch = _cells(_line(md, "youbot", "scratch"))
    assert not scratch[4].startswith("≥")  # scratch converged: its time is exact
    row = next(r for r in rows if r["target"] == "youbot" and r["init"] == "transfer-pa")
    assert row["not_converged_runs"] == 2


def test_censored_scratch_makes_savings_lower_bounds():
    """Where scratch did not converge its time is a lower bound, so a saving against it is too
    (and unknown in direction when both are censored)."""
    import numpy as np

    from interrobot.analysis.tables import _table_ii_line

    row = {"trials_star1": "4", "trials_star2": "5", "seeds": 1, "target": "youbot",
           "init": "transfer-pa", "paper_trials": None, "paper_time_s": None,
           "paper_saving_pct": None, "not_converged_runs": 0}  # fmt: skip
    exp = EXPERIMENTS["E1"]
    times, sav = np.array([90.0]), np.array([40.0])
    assert _cells(_table_ii_line(row, exp, times, sav, scratch_censored=True))[4:6] == [
        "90.0", "≥40.0 %"
    ]  # fmt: skip
    row["not_converged_runs"] = 1
    assert _cells(_table_ii_line(row, exp, times, sav, scratch_censored=True))[4:6] == [
        "≥90.0", "40.0 % (censored both ways)"
    ]  # fmt: skip


def test_one_seed_shows_no_spread():
    recs = _records(transfer_at=(4, 5), seeds=(0,))
    groups = group_records(recs)
    _, md = table_ii(groups, EXPERIMENTS["E1"])
    assert "±" not in md, md
    assert _cells(_line(md, "youbot", "transfer-PA"))[2:6] == [
        "4", "5", f"{9 * 8.4 + 14.4:.1f}", f"{100 * (1 - (9 * 8.4 + 14.4) / (40 * 8.4)):.1f} %"
    ]  # fmt: skip
    _, detail = detail_table(groups, EXPERIMENTS["E1"])
    assert "±" not in detail
    judged = judge_claims(groups, [EXPERIMENTS["E1"]])
    assert not any("±" in c["measured"] for c in judged)


def test_table_has_a_column_per_star_run_and_names_the_last_trial():
    exp = card_experiment("arm3", "youbot", stars=("1",))
    recs = [_record("arm3", "1", "scratch", _curve(3, n=5))]
    recs.append(_record("arm3", "1", "random", _curve(2, n=5), 0))
    recs.append(_record("arm3", "1", "transfer-pa", _curve(1, n=5), 0, "youbot", 12))
    groups = group_records(recs)
    _, md = table_ii(groups, exp)
    header, *lines = md.splitlines()
    assert "trials Star 2" not in header
    assert {len(_cells(x)) for x in md.splitlines()} == {len(_cells(header))} == {8}
    _, detail = detail_table(groups, exp)
    assert "trial 5 [mm]" in detail and "trial 30" not in detail


def _pa_lpa(groups) -> str:
    (c,) = [
        c for c in judge_claims(groups, [EXPERIMENTS["E1"]]) if c["claim"].startswith("Linear maps")
    ]
    return c["verdict"]


def test_pa_equals_lpa_is_not_testable_when_lpa_chose_one_cluster():
    assert _pa_lpa(group_records(_records(transfer_at=(4, 5), ks=(1,)))) == (
        "not testable (LPA chose K = 1 in every run: it is PA there)"
    )
    assert _pa_lpa(group_records(_records(transfer_at=(4, 5), ks=(1, 3)))) == "reproduced"


def test_scratch_claim_names_only_the_robots_and_stars_run():
    """--quick runs the youbot only: "Both robots learn" was backed by one robot's numbers."""
    claims = lambda recs: [  # noqa: E731
        c["claim"] for c in judge_claims(group_records(recs), [EXPERIMENTS["E1"]])
        if "from scratch" in c["claim"]
    ]  # fmt: skip
    both = _records(transfer_at=(4, 5))
    assert claims(both) == ["Both robots learn each star from scratch (error falls over trials)"]
    youbot = [r for r in both if r["spec"]["target"] == "youbot"]
    assert claims(youbot) == ["The youbot learns each star from scratch (error falls over trials)"]
    star1 = [r for r in youbot if r["spec"]["star"] == "1"]
    exp = EXPERIMENTS["E1"]
    one_star = dataclasses.replace(exp, stars=("1",))
    (c,) = [c for c in judge_claims(group_records(star1), [one_star]) if "(error" in c["claim"]]
    assert c["claim"] == "The youbot learns Star 1 from scratch (error falls over trials)"


def test_poor_map_error_is_said_to_be_poor():
    recs = _records(transfer_at=(4, 5))
    for r in recs:
        if r["spec"]["init"] == "transfer-pa":
            r["map_heldout_nmse"] = 0.62 if r["spec"]["target"] == "youbot" else 0.12
    _, detail = detail_table(group_records(recs), EXPERIMENTS["E1"])
    rows = [_cells(x) for x in detail.splitlines() if "transfer-PA" in x]
    assert {(c[0], c[8]) for c in rows} == {
        ("youbot", "0.620 (poor: > 0.5)"), ("pincher", "0.120")
    }  # fmt: skip
