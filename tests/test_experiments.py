"""Experiment grids: shared pieces, executors, resuming, and the report, on a small grid."""

from __future__ import annotations

import os

import numpy as np
import pytest

from interrobot.engine.runner import run_grid, stages
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import CorruptFileError, InvalidParameterError

# planar2 learns from the youbot in 2-D: the cheapest grid that has every kind of run.
SMALL = dict(target="planar2", star="1", n_trials=5, n_source_trials=5, planar=True)
GRID = [
    RunSpec(init="scratch", **SMALL),
    RunSpec(init="random", seed=0, **SMALL),
    RunSpec(init="transfer-pa", seed=0, source="youbot", latent_dim=5, **SMALL),
    RunSpec(init="random", seed=1, **SMALL),
]


def _numbers(records):
    """What must agree bit for bit (wall-clock times excluded)."""
    return [
        (r["key"], [(t["ee_rms"], t["joint_rms"], t["peak_torque_ratio"]) for t in r["trials"]])
        for r in records
    ]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    root = tmp_path_factory.mktemp("serial")
    return root, run_grid(root, GRID, workers=1, progress=False)


def test_stages_put_shared_pieces_first():
    first, rest = stages(GRID)
    kinds = {(k, a[0].key if k == "run" else a) for k, a in first}
    assert ("babble", ("planar2", 0, True)) in kinds and ("babble", ("youbot", 0, True)) in kinds
    assert ("run", "planar_youbot_star1_scratch_n5_lwpr_seed0") in kinds  # transfer's source
    assert ("run", GRID[0].key) in kinds
    assert [a[0] for _, a in rest] == GRID[1:]


def test_grid_records_and_learning(serial):
    _, records = serial
    assert [r["key"] for r in records] == [s.key for s in GRID]
    transfer = records[2]
    assert transfer["n_transferred"] == 5 * 700 and transfer["map_heldout_nmse"] > 0
    for r in records:
        e = [t["ee_rms"] for t in r["trials"]]
        assert len(e) == 5 and e[-1] < e[0]
    # seeds change the babbling lines, hence the random-init run
    assert _numbers([records[1]])[0][1] != _numbers([records[3]])[0][1]


def test_rerun_reuses_finished_runs(serial):
    root, records = serial
    mtimes = {f: os.path.getmtime(root / "runs" / f) for f in os.listdir(root / "runs")}
    again = run_grid(root, GRID, workers=1, progress=False)
    assert _numbers(again) == _numbers(records)
    assert mtimes == {f: os.path.getmtime(root / "runs" / f) for f in os.listdir(root / "runs")}


def test_processes_and_dask_give_identical_results(serial, tmp_path):
    _, records = serial
    on_processes = run_grid(tmp_path / "procs", GRID, workers=2, progress=False)
    on_dask = run_grid(tmp_path / "dask", GRID, dask_address="local:2", progress=False)
    assert _numbers(on_processes) == _numbers(records)
    assert _numbers(on_dask) == _numbers(records)


def test_a_transfer_spec_needs_a_source():
    with pytest.raises(InvalidParameterError, match="needs a source robot"):
        RunSpec(target="youbot", star="1", init="transfer-pa")


def test_run_record_has_what_a_report_needs(serial):
    root, _ = serial
    store = Store(root)
    rec = run(store, GRID[2])  # finished: loaded, not redone
    assert rec["babbling_time"] == pytest.approx(14.4)
    log = store.first_log(GRID[2])
    assert log.n_done == 700 and np.all(np.isfinite(log.x_ee))


def test_store_keeps_the_first_and_the_last_trial_log(serial):
    """learn --video renders trial 1 and the last trial: both logs are kept, and each is the
    trial its record describes."""
    root, _ = serial
    store = Store(root)
    spec = GRID[1]
    rec = store.load(spec)
    first, last = store.first_log(spec), store.last_log(spec)
    assert first.metrics().ee_rms == rec["trials"][0]["ee_rms"]
    assert last.metrics().ee_rms == rec["trials"][-1]["ee_rms"]
    assert not np.array_equal(first.q, last.q)
    os.remove(store.path("logs", spec.key + "_last.npz"))
    with pytest.raises(CorruptFileError, match="no last-trial log"):
        store.last_log(spec)
