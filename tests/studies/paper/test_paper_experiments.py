"""The paper's experiments in the registry, and a killed ``reproduce`` of one of them that
resumes to the same results."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from interrobot.analysis.experiment import EXPERIMENTS, get_experiments
from interrobot.exceptions import InvalidParameterError


def test_registry_and_bad_names():
    assert [e.name for e in get_experiments(["e4"])] == ["E1"]
    with pytest.raises(InvalidParameterError, match="unknown experiment 'E9'.*E1, E2"):
        get_experiments(["E9"])
    quick = EXPERIMENTS["E1"].runs((0,), quick=True)
    assert {s.target for s in quick} == {"youbot"} and len(quick) == 2 + 2 * 3
    full = EXPERIMENTS["E1"].runs((0, 1))
    assert len(full) == 2 * 2 * (1 + 2 * 3)


def test_killed_reproduce_resumes_to_the_same_results(tmp_path):
    """SIGKILL a running `interrobot reproduce`, start it again: same results as one go."""
    cmd = [
        sys.executable,
        "-m",
        "interrobot.cli",
        "reproduce",
        "E3",
        "--trials",
        "5",
        "--source-trials",
        "5",
        "--seeds",
        "1",
        "--workers",
        "1",
    ]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [*cmd, "--out", str(killed)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    runs = killed / "store" / "runs"
    deadline = time.time() + 300
    while time.time() < deadline and not (runs.exists() and len(os.listdir(runs)) >= 2):
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert len(os.listdir(runs)) >= 2, "no run finished before the kill"
    assert not (killed / "report.md").exists()
    leftovers = [
        f
        for d in ("runs", "cache", "logs")
        for f in os.listdir(killed / "store" / d)
        if ".tmp-" in f
    ]
    for f in leftovers:  # a killed writer may leave its temporary file, never a final one
        assert not f.endswith(".json")
    subprocess.run([*cmd, "--out", str(killed)], env=env, check=True, capture_output=True)
    whole = tmp_path / "whole"
    subprocess.run([*cmd, "--out", str(whole)], env=env, check=True, capture_output=True)
    a = json.loads((killed / "summary.json").read_text())
    b = json.loads((whole / "summary.json").read_text())
    assert a["E3"] == b["E3"] and a["claims"] == b["claims"]
    assert (killed / "report.md").exists() and (killed / "E3_star1_learning.png").exists()
