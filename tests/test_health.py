"""Runs that never claim a convergence they did not reach (issue 22): the threshold cap, the
"not learned" verdict, the health warnings, and setup's re-check of a card."""

from __future__ import annotations

import csv
import json
import os
import shutil

import numpy as np
import pytest

from interrobot.analysis.metrics import (
    MAX_THRESHOLD_FRACTION,
    convergence_threshold,
    trials_to_converge,
)
from interrobot.cli import main
from interrobot.health import run_health

ASSETS = os.path.join(os.path.dirname(__file__), "assets")
REPRODUCTION = os.path.join(os.path.dirname(__file__), "..", "docs", "reproduction")

#: arm6 with the wrists' gains a hundred times too soft (the issue's failure, by hand): under
#: PID alone the wrists sag far outside the learner's reach of the desired states.
SOFT_WRISTS = """mjcf = "arm6.xml"
ee_site = "tool"

[pid]
p = [300.0, 600.0, 200.0, 0.3, 0.3, 0.3]
i = 0.0
d = [10.0, 20.0, 6.0, 0.01, 0.01, 0.01]
"""


def test_threshold_never_above_the_fraction_of_the_pid_only_error():
    flat = [0.03787] * 10  # ten trials at the PID-only error, the 37.87 mm
    assert convergence_threshold(flat) == pytest.approx(MAX_THRESHOLD_FRACTION * 0.03787)
    assert trials_to_converge(flat, convergence_threshold(flat)) is None
    assert convergence_threshold(flat, pid_only=0.05) == pytest.approx(0.5 * 0.05)
    assert convergence_threshold(flat, pid_only=0.1) == pytest.approx(1.1 * 0.03787)
    # A run that learned keeps 1.1 x its plateau.
    learned = [0.02, 0.005, 0.002, 0.0012, 0.001, 0.001, 0.0011, 0.001, 0.0009, 0.001]
    assert convergence_threshold(learned, pid_only=0.025) == pytest.approx(1.1 * 0.001)


def test_paper_arms_thresholds_are_unchanged():
    """The published reproduction's scratch cells: 1.1 x the plateau is far below half of trial
    1 (the PID-only error is larger still), so the cap changes no E1 threshold or cell."""
    with open(os.path.join(REPRODUCTION, "E1_runs.csv"), encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["init"] == "scratch"]
    assert {r["target"] for r in rows} == {"youbot", "pincher"}
    for r in rows:
        first, final = float(r["first_error_mm"]), float(r["final_error_mm"])
        # (the final trial stands for the plateau, with a factor 2 to spare)
        assert 2 * 1.1 * final < MAX_THRESHOLD_FRACTION * first, r


def test_health_warnings_once_each():
    h = run_health(
        "k",
        np.full(6, 0.01),
        0.01,
        [{"trial": i + 1, "time_at_limit": 0.2 if i == 0 else 0.0} for i in range(6)],
        [0.0] * 6,
        np.full(840, 3.0),
        0.43,
        map_nmse=1.7,
    )
    assert not h["learned"] and h["far_query_fraction"] == 1.0
    text = "\n".join(h["warnings"])
    for what in ("not learned", "≈ 0 for the whole of trials [1, 2, 3, 4, 5, 6]",
                 "more than the learner's reach", "0.20 s at the torque limit, in trials [1]",
                 "normalised MSE is 1.70 > 1"):
        assert text.count(what) == 1, what
    ok = run_health("k", np.r_[0.01, np.full(5, 0.0005)], 0.01,
                    [{"trial": i + 1, "time_at_limit": 0.0} for i in range(6)],
                    [0.3] * 6, np.full(840, 0.1), 0.43, map_nmse=0.4)
    assert ok["learned"] and ok["warnings"] == [] and ok["far_query_fraction"] == 0.0


@pytest.fixture
def soft(tmp_path):
    shutil.copy(os.path.join(ASSETS, "arm6.xml"), tmp_path)
    (tmp_path / "soft.toml").write_text(SOFT_WRISTS)
    shutil.copy(os.path.join(ASSETS, "arm6.toml"), tmp_path)
    return tmp_path


def test_a_run_that_does_not_learn_is_reported_not_learned(soft, capsys):
    out = str(soft / "out")
    assert main(["learn", str(soft / "soft.toml"), "--trials", "5", "--out", out]) == 0
    printed = capsys.readouterr().out
    assert "not learned" in printed and "converged at" not in printed
    assert "the feed-forward was ≈ 0" in printed and "learner's reach" in printed
    with open(os.path.join(out, "config.json"), encoding="utf-8") as f:
        cfg = json.load(f)
    assert cfg["learned"] is False and cfg["trials_to_converge"] is None
    assert cfg["threshold_m"] <= MAX_THRESHOLD_FRACTION * cfg["pid_only_error_m"]
    assert cfg["health"]["pid_only_error_m"] == cfg["pid_only_error_m"]
    # setup's re-check of the hand-written card says why, and fails.
    assert main(["setup", str(soft / "soft.toml")]) == 1
    printed = capsys.readouterr().out
    assert "PROBLEM: under PID alone the measured states stay more than" in printed
    assert main(["setup", str(soft / "arm6.toml")]) == 0
    assert "passes setup's checks" in capsys.readouterr().out
