"""The grid issues interrobot's own warnings once each, however many tasks raise them (a fast
trajectory warns in every run that tracks it); other warnings pass through unchanged."""

from __future__ import annotations

import warnings

import pytest

from interrobot.engine import runner
from interrobot.engine.spec import RunSpec
from interrobot.exceptions import VelocityLimitWarning

SPEC = RunSpec(target="planar2", star="1", init="scratch", seed=0, n_trials=5, planar=True)


def test_a_task_returns_our_warnings_and_reissues_the_others(tmp_path, monkeypatch):
    def fake_run(store, spec):
        for _ in range(3):
            warnings.warn("youbot trajectory: too fast", VelocityLimitWarning, stacklevel=1)
        warnings.warn("something else", DeprecationWarning, stacklevel=1)

    monkeypatch.setattr(runner, "run", fake_run)
    with pytest.warns(DeprecationWarning, match="something else"):
        found = runner._execute(str(tmp_path), ("run", (SPEC,)))
    assert [(c, m) for c, m, _, _ in found] == [
        (VelocityLimitWarning, "youbot trajectory: too fast")
    ] * 3
    assert all(f.endswith("test_runner_warnings.py") and line > 0 for _, _, f, line in found)


def test_each_distinct_warning_is_issued_once():
    show = runner._WarnOnce()
    a = (VelocityLimitWarning, "joint j2 too fast", "learning.py", 140)
    b = (VelocityLimitWarning, "joint j3 too fast", "learning.py", 140)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        show([a, a])
        show([a, b])
        show([])
    assert [str(w.message) for w in caught] == ["joint j2 too fast", "joint j3 too fast"]
    assert all(w.category is VelocityLimitWarning and w.lineno == 140 for w in caught)
