"""The learner-selection study's commands: ``learner-calibration`` and ``gp-pretraining``."""

from __future__ import annotations

import numpy as np
import pytest

from interrobot.cli import main
from interrobot.engine.store import Store
from interrobot.learners import LWPR
from interrobot.studies.learner_selection.calibration import predict_with_std
from interrobot.studies.learner_selection.gp_pretraining import cells, grid, table_lines


def test_calibration_measures_a_run_and_prints_a_row_per_learner(capsys):
    assert main(["learner-calibration", "--cases", "planar2:1", "--trials", "2",
                 "--learners", "lwpr"]) == 0  # fmt: skip
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| planar2 |")]
    assert len(rows) == 1
    inside = float(rows[0].split("|")[4].split()[0])
    assert 0.0 <= inside <= 1.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--cases", "planar2:3"], "a case is ROBOT:STAR with star 1 or 2, got 'planar2:3'"),
        (["--cases", "nobot:1"], "unknown robot 'nobot'"),
        (["--learners", "nolearner"], "unknown learner 'nolearner'"),
    ],
)
def test_calibration_refuses_bad_cases_in_one_line(argv, message, capsys):
    assert main(["learner-calibration", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err


def test_predict_with_std_uses_the_declared_ability():
    X = np.random.default_rng(0).uniform(-1, 1, (50, 2))
    model = LWPR(init_D=4.0).fit(X, X[:, :1] ** 2)
    mean, std = predict_with_std(model, X[:3])  # LWPR declares its confidence
    assert mean.shape == std.shape == (3, 1)


def test_gp_pretraining_grid_and_table_of_an_empty_store(tmp_path, capsys):
    specs = grid("select", ("issgpr",), None)
    assert {s.learner for s in specs} == {"issgpr"} and {s.seed for s in specs} <= set(range(5))
    assert cells(Store(tmp_path), specs) == {}
    assert len(table_lines({})) == 2  # the header alone
    assert main(["gp-pretraining", "select", str(tmp_path), "--inits", "scratch"]) == 2
    assert "--inits is for report" in capsys.readouterr().err
