"""Experiment E7 (learners × initialisations) on a few seeds, with its report.

    PYTHONPATH=src python scripts/e7_small.py [--seeds 5 6] [--workers 1] [--trials 30]
        [--out results/e7] [--only LEARNER:INIT ...] [--report-only]

Until ``reproduce`` takes seed ranges this runs the E7 grid through the library
(``get_experiments``, ``Experiment.runs``, ``run_grid``, ``write_report``); finished runs in
OUT/store are reused, so an interrupted run continues where it stopped. Seeds 5-9 are the
reporting seeds (issue 12: hyper-parameters chosen on seeds 0-4). On a busy machine ``--only``
computes a part of the grid first (e.g. ``issgpr:transfer-pa``; the scratch baselines always),
and ``--report-only`` writes the report from the grid's runs finished so far (it says how many).
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time

from interrobot.experiments.registry import get_experiments
from interrobot.experiments.report import write_report
from interrobot.experiments.runner import run_grid
from interrobot.experiments.store import Store


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[5, 6])
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--out", default="results/e7")
    p.add_argument("--only", nargs="+", default=[], metavar="LEARNER:INIT")
    p.add_argument("--report-only", action="store_true")
    args = p.parse_args()
    exp = get_experiments(["E7"])[0]
    seeds = tuple(args.seeds)
    grid = exp.runs(seeds, n_trials=args.trials)
    specs = grid
    if args.only:
        only = {tuple(o.split(":")) for o in args.only}
        specs = [s for s in grid if s.init == "scratch" or (s.learner, s.init) in only]
    root = os.path.join(args.out, "store")
    store = Store(root)
    if args.report_only:
        specs = [s for s in grid if store.has(s)]
        print(f"report of {len(specs)} of the {len(grid)} runs of E7 (seeds {list(seeds)})")
    n_computed = sum(not store.has(s) for s in specs)
    print(f"{len(specs)} runs of E7 (seeds {list(seeds)}), {n_computed} to compute; store {root}")
    start = time.perf_counter()
    records = run_grid(root, specs, workers=args.workers)
    wall = time.perf_counter() - start
    if len(specs) < len(grid):
        print(f"partial: {len(specs)} of the grid's {len(grid)} runs")
    path = write_report(
        store,
        [exp],
        records,
        args.out,
        command="python " + " ".join(shlex.quote(a) for a in sys.argv),
        wall_time=wall,
        seeds=seeds,
        n_computed=n_computed,
    )
    print(f"done in {wall / 60:.1f} min; report: {path}")


if __name__ == "__main__":
    main()
