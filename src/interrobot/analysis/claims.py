"""Helpers for judging an experiment's claims against the measured results by stated rules.

Verdicts: "reproduced" (the rule holds), "partly" (the direction holds, the size does not; a
saving counts only if its mean exceeds its spread over seeds), "not reproduced", "not testable
(why)" (the runs cannot test it, e.g. LPA that chose one cluster is PA). A claim whose
cells the grid did not run is left out. Each experiment's own claims live beside its
registration, in its study (:mod:`interrobot.studies`).
"""

from __future__ import annotations

import numpy as np

from interrobot.analysis.groups import Groups, find_group, trials_per_seed
from interrobot.analysis.metrics import saving, training_time
from interrobot.engine.spec import BASELINE


def claim(text: str, paper: str, measured: str, verdict: str) -> dict:
    return {"claim": text, "paper": paper, "measured": measured, "verdict": verdict}


def saving_per_seed(
    groups: Groups, target, init, stars=("1", "2"), planar=False, source=None, d=None
) -> np.ndarray | None:
    """Training-time saving vs scratch [%] per seed over both stars (Table II's definition);
    None if the grid lacks a cell."""
    cells, scratch = [], []
    for star in stars:
        g = find_group(groups, target, star, init, planar, source, d)
        s = find_group(groups, target, star, BASELINE, planar)
        if g is None or s is None:
            return None
        cells.append(g)
        scratch.append(s)
    times = training_time(
        [trials_per_seed(groups, g) for g in cells], cells[0].trial_length, cells[0].babbling_time
    )
    scratch_time = training_time(
        [trials_per_seed(groups, s)[0] for s in scratch], cells[0].trial_length
    )
    return saving(times, scratch_time)


def helps(s: np.ndarray) -> bool:
    """A saving counts as real when its mean is positive and larger than its spread over seeds."""
    return bool(s.mean() > max(0.0, s.std()))


def fmt_pct(v) -> str:
    v = np.atleast_1d(v)
    return f"{v.mean():.1f} %" + (f" ± {v.std():.1f}" if len(v) > 1 else "")


def record_values(groups: Groups, init: str, key: str) -> list:
    """The distinct values of a run-record field over every run of ``init`` (e.g. LPA's validated
    numbers of clusters), sorted."""
    return sorted(
        {r[key] for g in groups.values() if g.init == init for r in g.records if key in r}
    )
