"""The store verifies what it reads: one corruption test per file kind (issue 14, item 2-3).

Each test copies a clean store of two tiny runs (planar2, star 1, five trials: scratch and
random), corrupts one file, reruns the grid and checks: the file is reported once, in one line
(a CorruptStoreWarning naming it), set aside as ``.corrupt``, recomputed, and every number of the
rerun is identical to the clean run's. Also: stale temporary files of killed writers are removed
when a store opens, and a report is rewritten as a whole or not at all.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from interrobot.analysis.experiment import Experiment
from interrobot.analysis.report import write_report
from interrobot.engine.runner import run_grid
from interrobot.engine.store import CorruptStoreWarning, Store, remove_stale_tmp
from interrobot.storage import read_record, write_record

from .records import computed_numbers, finished_store

EXP = Experiment(
    name="S1",
    title="store test: planar2 from the youbot",
    pairs=(("youbot", "planar2"),),
    stars=("1",),
    inits=("scratch", "random"),
    latent_dims=(2,),
    planar=True,
)
SPECS = EXP.runs((0,), n_trials=5, n_source_trials=5)
SCRATCH = next(s for s in SPECS if s.init == "scratch")
RANDOM = next(s for s in SPECS if s.init == "random")


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """A finished store of SPECS, and their records."""
    return finished_store(tmp_path_factory, SPECS)


@pytest.fixture
def copy(clean, tmp_path):
    root, _ = clean
    dst = tmp_path / "store"
    shutil.copytree(root, dst)
    return Store(dst)


def _truncate(path, keep: float = 0.5) -> None:
    data = open(path, "rb").read()
    with open(path, "wb") as f:
        f.write(data[: int(len(data) * keep)])


def _rerun_reports_once(
    store: Store, path: str, clean_records: list[dict], aside: str | None = None
) -> str:
    """Rerun the grid: one CorruptStoreWarning naming ``path``, ``aside`` (default ``path``: the
    record that is invalid with it) set aside and recomputed, the same numbers as the clean run.
    Returns the warning's text."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        records = run_grid(store.root, SPECS, progress=False)
    found = [w for w in caught if issubclass(w.category, CorruptStoreWarning)]
    assert len(found) == 1, [str(w.message) for w in found]
    text = str(found[0].message)
    assert "\n" not in text and text.startswith(path), text
    aside = path if aside is None else aside
    assert os.path.exists(aside + ".corrupt") and os.path.exists(aside) and os.path.exists(path)
    assert computed_numbers(records) == computed_numbers(clean_records)
    return text


def _edit_record(path, change) -> None:
    """Rewrite a record with a valid checksum (a deliberate edit, not damage)."""
    rec = read_record(path)
    rec.pop("sha256", None)
    change(rec)
    write_record(path, rec)


def _tamper(path) -> None:
    """Change one number and keep the old checksum (an edit by hand)."""
    rec = json.loads(open(path).read())
    rec["trials"][0]["ee_rms"] *= 0.5
    with open(path, "w") as f:
        json.dump(rec, f)


@pytest.mark.parametrize(
    ("corrupt", "why"),
    [
        (lambda p: _truncate(p), "not a readable JSON record"),
        (lambda p: open(p, "w").close(), "not a readable JSON record"),
        (lambda p: open(p, "w").write("{}"), "the record's spec is not the run"),
        (lambda p: open(p, "w").write("[1, 2]"), "a record must be a JSON object"),
        (
            lambda p: _edit_record(p, lambda r: r.update(trials=r["trials"][:3])),
            "3 trials recorded, the run has 5",
        ),
        (
            lambda p: _edit_record(p, lambda r: r["trials"][1].pop("ee_rms")),
            "trial 2 lacks ee_rms",
        ),
        (_tamper, "checksum mismatch"),
    ],
    ids=["truncated", "empty", "empty-object", "not-an-object", "trials-cut", "field-missing",
         "edited"],
)
def test_corrupt_run_record_is_reported_and_recomputed(corrupt, why, copy, clean):
    path = copy.result_path(RANDOM)
    corrupt(path)
    assert why in _rerun_reports_once(copy, path, clean[1])


def test_scratch_record_cut_to_fewer_trials_is_recomputed(copy, clean):
    """The issue's case: a record edited to keep fewer trials than its spec was used silently."""
    path = copy.result_path(SCRATCH)
    _edit_record(path, lambda r: r.update(trials=r["trials"][:3]))
    assert "3 trials recorded, the run has 5" in _rerun_reports_once(copy, path, clean[1])


def test_truncated_experience_is_reported_and_recomputed(copy, clean):
    path = copy.experience_path(SCRATCH)
    _truncate(path)
    text = _rerun_reports_once(copy, path, clean[1], copy.result_path(SCRATCH))
    assert "not a readable .npz archive" in text
    with np.load(path) as f, np.load(os.path.join(clean[0], "cache", os.path.basename(path))) as g:
        assert np.array_equal(f["X"], g["X"]) and np.array_equal(f["tau"], g["tau"])


def test_truncated_first_trial_log_is_reported_and_recomputed(copy, clean):
    path = copy.first_log_path(RANDOM)
    _truncate(path)
    text = _rerun_reports_once(copy, path, clean[1], copy.result_path(RANDOM))
    assert "not a readable .npz archive" in text


def test_truncated_babbling_is_reported_and_recomputed(copy, clean):
    """The babbling is verified when a run reads it: here the random run, redone (its record
    removed, as when a new run needs the same babbling)."""
    path = copy.babbling_path("planar2", 0, True)
    _truncate(path)
    os.remove(copy.result_path(RANDOM))
    text = _rerun_reports_once(copy, path, clean[1])
    assert "not a readable .npz archive" in text
    with np.load(path) as f, np.load(os.path.join(clean[0], "cache", os.path.basename(path))) as g:
        assert all(np.array_equal(f[k], g[k]) for k in g.files)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporary_files_of_dead_writers_are_removed_on_open(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    dead = _dead_pid()
    old = time.time() - 3600
    stale = [runs / f"a.json.tmp-{dead}", runs / f"b_first.npz.tmp-{dead}.npz"]
    young = runs / f"c.json.tmp-{dead}"  # a writer on another host may still be writing it
    alive = runs / f"d.json.tmp-{os.getppid()}"
    keep = runs / "e.json"
    for p in [*stale, young, alive, keep]:
        p.write_text("x")
    for p in [*stale, alive, keep]:
        os.utime(p, (old, old))
    Store(tmp_path)
    assert not any(p.exists() for p in stale)
    assert young.exists() and alive.exists() and keep.exists()
    assert remove_stale_tmp(str(runs), min_age=0) == [str(young)]


def test_report_is_rewritten_whole_or_not_at_all(clean, tmp_path, monkeypatch):
    """A figure that fails leaves the previous report, CSVs and figures as they were."""
    from interrobot.analysis import report

    root, records = clean
    out = tmp_path / "report"
    args = dict(command="test", wall_time=0.0, seeds=(0,))
    write_report(Store(root), [EXP], records, str(out), **args)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert {"report.md", "summary.json", "S1_table.csv", "S1_star1_learning.png"} <= set(before)

    def broken(*a, **kw):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report, "learning_curve_figures", broken)
    with pytest.raises(RuntimeError, match="figure failed"):
        write_report(Store(root), [EXP], records, str(out), **{**args, "command": "second"})
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # no temporary folder left
    monkeypatch.undo()
    write_report(Store(root), [EXP], records, str(out), **{**args, "command": "third"})
    assert "`third`" in (out / "report.md").read_text()
    assert json.loads((out / "summary.json").read_text())["command"] == "third"


def test_run_made_with_other_learner_settings_is_refused_and_kept(copy):
    """A run key names the learner, not its defaults: a record whose learner had other settings
    (a default changed since) is neither reused nor overwritten; one line names the setting."""
    from interrobot.exceptions import StaleRunError

    path = copy.result_path(RANDOM)
    rec = read_record(path)
    name = next(k for k, v in sorted(rec["learner"]["params"].items()) if type(v) is float)
    old = rec["learner"]["params"][name]
    _edit_record(path, lambda r: r["learner"]["params"].update({name: old * 2}))
    before = open(path, "rb").read()
    with pytest.raises(StaleRunError) as info:
        run_grid(copy.root, SPECS, progress=False)
    text = str(info.value)
    assert "\n" not in text and text.startswith(path), text
    assert f"{name} {json.dumps(old * 2)} (now {json.dumps(old)})" in text
    assert "variant" in text and "--out" in text
    assert open(path, "rb").read() == before
    assert not os.path.exists(path + ".corrupt")
    assert copy.has(SCRATCH)  # the other run still matches


def test_a_wrapping_learners_settings_are_checked_too(copy):
    """A physics-prior run records the rigid-body part's settings beside the key's LWPR: reused
    while they are this version's, refused in one line once a default changed, and refused
    when they name a learner this version does not have."""
    from interrobot.exceptions import StaleRunError
    from interrobot.studies.transfer_methods.inits import physics_learner, used_learner

    path = copy.result_path(RANDOM)
    entry = used_learner(physics_learner(RANDOM, key_learner(RANDOM)))
    _edit_record(path, lambda r: r.update(entry))
    assert copy.has(RANDOM)
    # A setting the record does not name (added since) counts at its default, as for the key's.
    _edit_record(path, lambda r: r["learner_used_settings"]["params"].pop("update_rbd"))
    assert copy.has(RANDOM)
    weight = entry["learner_used_settings"]["params"]["rbd"]["prior_weight"]
    _edit_record(path, lambda r: r["learner_used_settings"]["params"]["rbd"].update(
        prior_weight=weight * 2))  # fmt: skip
    with pytest.raises(StaleRunError) as info:
        copy.has(RANDOM)
    text = str(info.value)
    assert "\n" not in text and "rbd-lwpr settings rbd" in text and "--out" in text
    _edit_record(path, lambda r: r["learner_used_settings"].update(kind="no-such-learner"))
    with pytest.raises(StaleRunError, match="no-such-learner"):
        copy.has(RANDOM)
    odd_entries = ("rbd-lwpr", ["rbd-lwpr"], {"kind": ["x"]},
                   {**entry["learner_used_settings"], "not_compared": [["residual"]]})  # fmt: skip
    for odd in odd_entries:  # hand-edited: one line, no traceback
        _edit_record(path, lambda r, odd=odd: r.update(learner_used_settings=odd))
        with pytest.raises(StaleRunError, match="not reused"):
            copy.has(RANDOM)


def key_learner(spec):
    """The key's learner of ``spec``, as a run builds it."""
    from interrobot.learners import make_learner
    from interrobot.robots import load_robot
    from interrobot.scenarios import star_key, star_trajectory

    robot = load_robot(spec.target)
    traj = star_trajectory(robot, spec.target, star_key(spec.target, spec.star, spec.planar))
    return make_learner(spec.target, traj, spec.learner)


def test_learner_settings_compare_as_stored_floats_to_round_off():
    from interrobot.engine.store import _same

    assert _same({"a": [1.0, 2.0], "b": "x"}, {"a": [1.0, 2.0 * (1 + 1e-12)], "b": "x"})
    assert not _same({"a": [1.0, 2.0]}, {"a": [1.0, 2.0 * (1 + 1e-6)]})
    assert not _same({"a": [1.0, 2.0]}, {"a": [1.0, 2.0, 3.0]})
    assert not _same({"a": 1.0}, {"a": 1.0, "b": None})
    assert not _same({"a": True}, {"a": 1})


def test_a_setting_added_since_the_run_counts_at_its_default(copy, clean):
    """A record made before a learner gained a setting does not name it: it is reused while this
    version leaves that setting at the class default, and refused once it does not."""
    from interrobot.exceptions import StaleRunError
    from interrobot.learners.lwpr import LWPR

    path = copy.result_path(RANDOM)
    params = read_record(path)["learner"]["params"]
    at_default = next(k for k, v in sorted(params.items()) if v == LWPR().get_params()[k])
    _edit_record(path, lambda r: r["learner"]["params"].pop(at_default))
    assert copy.has(RANDOM)
    # A declared setting (the task-derived input scales are a function of the key, not compared).
    moved = next(k for k in ("init_D", "init_alpha") if params[k] != LWPR().get_params()[k])
    _edit_record(path, lambda r: r["learner"]["params"].pop(moved))
    with pytest.raises(StaleRunError, match=f"{moved} "):
        copy.has(RANDOM)
