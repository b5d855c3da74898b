"""The command line: help, tables, files written, and one-line errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from interrobot.cli import build_parser, main


@pytest.mark.parametrize(
    "command", ["robots", "track", "babble", "learn", "correspond", "transfer", "reproduce"]
)
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert len(capsys.readouterr().out) > 200


def test_robots_table(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name, limit in [("youbot", "100"), ("pincher", "2.5"), ("arm3", "40"), ("planar2", "40")]:
        line = next(line for line in out.splitlines() if line.startswith(name))
        assert f" {limit} " in line
    assert "100/0.01/2" in out and "30/1.1" in out


def test_track_writes_log_metrics_and_figure(tmp_path, capsys):
    assert main(["track", "planar2", "--feedforward", "oracle", "--out", str(tmp_path)]) == 0
    assert "end-effector RMS error" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["feedforward"] == "oracle" and metrics["ee_rms"] < 1e-3
    with np.load(tmp_path / "trial.npz") as f:
        assert f["q"].shape == (701, 2)
    assert (tmp_path / "tracking.png").stat().st_size > 10_000


def test_unknown_robot_is_a_one_line_error(tmp_path, capsys):
    assert main(["track", "kuka", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("interrobot: error: unknown robot 'kuka'")
    assert "youbot, pincher, arm3, planar2" in err and "Traceback" not in err


def test_bad_choice_is_rejected_by_the_parser():
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["track", "youbot", "--star", "3"])
    assert exc.value.code == 2


def test_learn_and_correspond(tmp_path, capsys):
    out = tmp_path / "learn"
    assert main(["learn", "planar2", "--trials", "5", "--out", str(out)]) == 0
    assert "converged at trial" in capsys.readouterr().out
    rows = (out / "metrics.csv").read_text().splitlines()
    assert rows[0].startswith("trial,ee_rms") and len(rows) == 6
    config = json.loads((out / "config.json").read_text())
    assert config["learner"]["params"]["init_alpha"] == 0.001  # Table I, planar2
    assert config["run"]["init"] == "scratch" and set(
        config["trials_to_converge_by_threshold_factor"]
    ) == {"1.05", "1.1", "1.25", "1.5"}
    assert (out / "learner.npz").exists() and (out / "learning_curve.png").exists()
    corr = tmp_path / "corr"
    assert main(["correspond", "youbot", "planar2", "--planar", "--out", str(corr)]) == 0
    with np.load(corr / "correspondences.npz") as f:
        assert f["X_source"].shape == (1440, 20) and f["X_target"].shape == (1440, 8)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["transfer", "--source", "pincher", "--target", "youbot", "--latent-dim", "40"],
            r"latent_dim=40 is out of range: valid range is \[1, 16\]",
        ),
        (["transfer", "--source", "pincher", "--target", "pincher"], "transfer needs two robots"),
        (["reproduce", "E9"], "unknown experiment 'E9'"),
    ],
)
def test_bad_arguments_fail_fast_with_one_line(argv, message, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "Traceback" not in err
    assert not (tmp_path / "store" / "runs").exists() or not list(
        (tmp_path / "store" / "runs").iterdir()
    )


def test_kernel_warm_up_says_so_only_when_it_is_slow(capsys, monkeypatch):
    """Before a run, the learners' kernels are compiled (or loaded from numba's cache); only a
    slow warm-up — a compile after an install — prints its one-line notice, to stderr."""
    from interrobot.commands import _common
    from interrobot.learners import LEARNERS

    monkeypatch.setattr(_common, "_WARMED", set())
    monkeypatch.setattr(_common, "COMPILE_NOTICE_AFTER", 600.0)
    _common.warm_up_learners(LEARNERS.names() + ["lgp:w_gen=0.7"])  # every learner's loop calls
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(_common, "COMPILE_NOTICE_AFTER", 0.0)
    _common.warm_up_learners(["lwpr"])  # warmed already in this process: nothing to do
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(_common, "_WARMED", set())
    _common.warm_up_learners(["lwpr", "lwpr"])  # however slow, loading compiled kernels is quiet
    assert capsys.readouterr().err == ""
    _common.warm_up_learners([])
    assert capsys.readouterr().err == ""


def test_kernel_warm_up_notice_needs_a_compile(capsys, monkeypatch):
    """The notice fires when numba compiles (a cold cache: its "numba:compile" event) and the
    warm-up has taken COMPILE_NOTICE_AFTER, once; never for kernels numba loads from its cache
    (issue 23: it fired under load with a warm cache)."""
    import numba

    from interrobot.commands import _common

    def compiles(names, robot="youbot"):
        @numba.njit(cache=False)
        def fresh(x):  # a new function: numba compiles it (twice: two signatures)
            return x + 1

        fresh(1)
        fresh(1.0)

    monkeypatch.setattr(_common, "compile_learner_kernels", compiles)
    monkeypatch.setattr(_common, "_WARMED", set())
    monkeypatch.setattr(_common, "COMPILE_NOTICE_AFTER", 0.0)
    _common.warm_up_learners(["lwpr"])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("compiling the numba kernels of lwpr (")
    monkeypatch.setattr(_common, "_WARMED", set())
    monkeypatch.setattr(_common, "COMPILE_NOTICE_AFTER", 600.0)  # a quick compile: quiet
    _common.warm_up_learners(["lwpr"])
    assert capsys.readouterr().err == ""


def test_transfer_shows_the_source_runs_it_computes_first(tmp_path, monkeypatch):
    """``transfer``'s bar sat at 0 while the source's scratch run was computed: the source run
    now has a bar of its own, before the target's (and none when it is in the store)."""
    from interrobot.commands import _common
    from interrobot.engine.spec import RunSpec
    from interrobot.engine.store import Store

    bars, done = [], set()

    class Bar:
        def close(self):
            pass

    def progress_bar(n, desc):
        bars.append(desc)
        return None, Bar()

    monkeypatch.setattr(_common, "progress_bar", progress_bar)
    monkeypatch.setattr(_common, "warm_up_learners", lambda names: None)
    monkeypatch.setattr(_common, "run", lambda store, spec, **kw: done.add(spec.key) or {})
    monkeypatch.setattr(Store, "has", lambda self, spec: spec.key in done)
    spec = RunSpec(init="transfer-pa", target="planar2", star="1", source="youbot", latent_dim=5,
                   n_trials=5, n_source_trials=5, planar=True)  # fmt: skip
    _common.run_with_bar(Store(tmp_path), spec, "planar2 from youbot")
    assert bars == ["youbot (source), scratch", "planar2 from youbot"]
    bars.clear()
    done.discard(spec.key)
    _common.run_with_bar(Store(tmp_path), spec, "again")
    assert bars == ["again"]  # the source run is in the store: no bar for it
