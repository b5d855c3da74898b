"""``interrobot select-transfer``: the declared selection rule on synthetic cells with a known
answer, and its one-line refusals."""

from __future__ import annotations

import dataclasses

import numpy as np

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.analysis.groups import group_records
from interrobot.cli import main
from interrobot.studies.transfer_methods.select import choose

from ...records import record

SCRATCH = list(np.r_[np.linspace(8, 1.0, 20), np.ones(10)] * 1e-3)


def _cells(errors_by_init: dict) -> list[dict]:
    recs = []
    for target, source in (("youbot", "pincher"), ("pincher", "youbot")):
        for star in ("1", "2"):
            recs.append(record(target, star, "scratch", SCRATCH))
            for init, errors in errors_by_init.items():
                recs.append(record(target, star, init, errors, 0, source, 16))
    return recs


def test_the_rule_picks_the_candidate_that_reaches_accuracy_soonest():
    fast = list(np.full(30, 1.1e-3))  # at every level from trial 1
    slow = list(np.r_[np.linspace(4, 1.0, 10), np.ones(20)] * 1e-3)
    exp = dataclasses.replace(EXPERIMENTS.get("E6-select"),
                              inits=("scratch", "transfer-pa", "transfer-ridge-last5",
                                     "transfer-ridge-s0.3"))  # fmt: skip
    groups = group_records(_cells({"transfer-ridge-last5": slow, "transfer-ridge-s0.3": fast}))
    chosen, score = choose(groups, exp)
    assert chosen == "transfer-ridge-s0.3"
    assert set(score) == {"transfer-ridge-last5", "transfer-ridge-s0.3"}  # transfer-pa: baseline
    assert score["transfer-ridge-s0.3"][0] < score["transfer-ridge-last5"][0]
    # Swapped, the other one wins: the rule reads the cells, not the names.
    groups = group_records(_cells({"transfer-ridge-last5": fast, "transfer-ridge-s0.3": slow}))
    assert choose(groups, exp)[0] == "transfer-ridge-last5"


def test_select_transfer_refuses_a_missing_store_and_an_empty_one(tmp_path, capsys):
    assert main(["select-transfer", str(tmp_path / "nowhere")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert main(["select-transfer", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no candidate of E6-select has finished runs" in err
    assert main(["select-transfer", str(tmp_path), "--experiment", "E99"]) == 2
    assert "unknown experiment 'E99'" in capsys.readouterr().err


def test_select_transfer_reads_the_runs_of_the_realism_it_is_given(tmp_path, monkeypatch, capsys):
    from interrobot.studies.transfer_methods import select

    fast = list(np.r_[3.0, np.full(29, 1.0)] * 1e-3)
    asked = []

    class Runs:  # the store of a realistic selection: only realistic runs are in it
        def __init__(self, root):
            pass

        def has(self, spec):
            asked.append(spec.realism)
            return spec.realism == "realistic"

        def load(self, spec):
            errors = SCRATCH if spec.init == "scratch" else fast
            rec = record(spec.target, spec.star, spec.init, errors, spec.seed, spec.source,
                         spec.latent_dim)  # fmt: skip
            rec["spec"].update(realism=spec.realism, options=[list(o) for o in spec.options])
            return rec

    monkeypatch.setattr(select, "Store", Runs)
    argv = ["select-transfer", str(tmp_path), "--experiment", "E6-select-r5", "--seeds", "0-1"]
    assert main([*argv, "--realism", "realistic"]) == 0
    out = capsys.readouterr().out
    assert "chosen on seeds 0, 1:" in out and set(asked) == {"realistic"}
    asked.clear()
    assert main(argv) == 2  # the ideal arm's runs are not there
    assert "no candidate of E6-select-r5" in capsys.readouterr().err and set(asked) == {"ideal"}
    assert main([*argv, "--realism", "realistc"]) == 2
    assert "realistc" in capsys.readouterr().err
