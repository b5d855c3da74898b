"""Transfer initialisations beyond the paper: what they transfer, and E6's analysis on
synthetic records with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import group_records
from interrobot.engine.inits import INITS, source_scratch_of, sources_of, transferred_samples
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.studies.transfer_methods.e6 import meets_goal, summary

from ...records import record as _rec
from ...small_transfer import SMALL


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A store holding the tiny case's source scratch runs (youbot's, and arm3's for the
    multi-source method): the experience transfer maps."""
    store = Store(tmp_path_factory.mktemp("inits"))
    spec = RunSpec(init="transfer-ridge-multi", **SMALL)
    for source in sources_of(spec):
        run(store, source_scratch_of(spec, source))
    return store


def test_last_k_transfers_the_last_trials_of_the_source(store):
    full, _, s_full = transferred_samples(store, RunSpec(init="transfer-ridge", **SMALL))
    spec = RunSpec(init="transfer-ridge-last5", **{**SMALL, "n_source_trials": 5})
    assert INITS.get(spec.init).settings().last == 5
    # With 5 source trials "last 5" is all of them: the very same samples.
    same, _, _ = transferred_samples(store, spec)
    np.testing.assert_array_equal(same, full)
    assert s_full["n_transferred"] == 5 * 700


def test_multi_source_interleaves_both_sources_trial_by_trial(store):
    spec = RunSpec(init="transfer-ridge-multi", **SMALL)
    assert sources_of(spec) == ["youbot", "arm3"]
    X, tau, stats = transferred_samples(store, spec)
    one, _, _ = transferred_samples(store, RunSpec(init="transfer-ridge", **SMALL))
    assert stats["sources"] == ["youbot", "arm3"] and len(X) == stats["n_transferred"]
    per_trial = len(one) // 5
    np.testing.assert_array_equal(X[:per_trial], one[:per_trial])  # youbot's first trial first
    assert set(stats["map_heldout_nmse_by_source"]) == {"youbot", "arm3"}


def test_e6_summary_measures_a_known_halving():
    # Scratch falls from 8 to its plateau 1 over 20 trials; the method starts at 1.2 (≤ 1.25 ×
    # plateau) and stays: it reaches every level in trial 1 of each star.
    scratch = list(np.r_[np.linspace(8, 1.0, 20), np.ones(10)] * 1e-3)
    method = list(np.full(30, 1.2e-3))
    recs = []
    for star in ("1", "2"):
        recs.append(_rec("youbot", star, "scratch", scratch))
        recs.append(_rec("youbot", star, "transfer-ridge", method, 0, "pincher", 16))
    groups = group_records(recs)
    s = summary(groups, EXPERIMENTS["E6"], "youbot", "transfer-ridge")
    # Levels 2.0 … 1.25 × plateau: scratch needs more trials the lower the level; the method 1 each.
    first = [
        int(np.argmax(np.array(scratch) <= c * 1e-3)) + 1 for c in (2.0, 1.78, 1.58, 1.41, 1.25)
    ]
    expected = (14.4 + 2 * 8.4) / (2 * 8.4 * np.array(first))
    np.testing.assert_allclose(s["ratio_mean"], expected)
    assert s["final_worst"] == pytest.approx(1.2)  # 20 % above scratch's last trial
    assert s["excess"][0] > 0.9
    assert meets_goal(s) == bool(np.all(expected <= 0.5) and s["robust"].mean() >= 0.5)


def test_e6_summary_pairs_the_stars_by_seed_in_a_partial_grid():
    scratch = list(np.r_[np.linspace(8, 1.0, 20), np.ones(10)] * 1e-3)
    good, bad = list(np.full(30, 1.2e-3)), list(np.full(30, 9e-3))
    recs = [_rec("youbot", star, "scratch", scratch) for star in ("1", "2")]
    recs += [_rec("youbot", "1", "transfer-ridge", e, seed, "pincher", 16)
             for seed, e in ((1, bad), (0, good), (2, good))]  # fmt: skip
    recs += [_rec("youbot", "2", "transfer-ridge", e, seed, "pincher", 16)
             for seed, e in ((0, good), (1, bad))]  # seed 2 not run yet  # fmt: skip
    s = summary(group_records(recs), EXPERIMENTS["E6"], "youbot", "transfer-ridge")
    assert s["seeds"] == 2
    assert s["final_worst"] == pytest.approx(9.0)  # seed 1 on both stars, never mixed with 0
    assert sorted(s["excess"])[1] > 0.9 and sorted(s["excess"])[0] < 0


def test_transfer_command_offers_the_methods_beyond_the_paper():
    from interrobot.cli import build_parser

    args = build_parser().parse_args(
        ["transfer", "--source", "pincher", "--target", "youbot", "--method", "transfer-ridge-s0.3"]
    )
    assert args.method == "transfer-ridge-s0.3"
    assert INITS.get(args.method).settings().strength == 0.3
    with pytest.raises(SystemExit):
        build_parser().parse_args(["transfer", "--source", "a", "--target", "b", "--method", "x"])


def test_e6_diagnosis_map_error_by_group_agrees_with_the_runs_figure(store):
    from interrobot.analysis.experiment import Experiment
    from interrobot.analysis.report import ReportContext
    from interrobot.engine.inits import heldout_map_error
    from interrobot.studies.transfer_methods.e6 import diagnosis

    exp = Experiment(name="T", title="t", pairs=(("youbot", "planar2"),), stars=("1",),
                     inits=("scratch", "transfer-pa"), latent_dims=(5,), planar=True)  # fmt: skip
    rec = _rec("planar2", "1", "transfer-pa", [1e-3] * 5, 0, "youbot", 5)
    rec["spec"]["planar"] = True
    rec["n_receptive_fields"] = [10, 20]
    groups = group_records([rec])
    rows, md = diagnosis(ReportContext(store, groups, "."), exp)
    (row,) = rows
    assert set(row) >= {"q", "qd", "qdd", "tau", "all"}
    bs, bt = store.babbling("youbot", 0, True), store.babbling("planar2", 0, True)
    spec = RunSpec(init="transfer-pa", **SMALL)
    assert row["all"] == pytest.approx(heldout_map_error(spec, bs.full(), bt.full(), bt.session))
    assert any("| planar2 | transfer-pa (star 1) | 15 |" in line for line in md)
