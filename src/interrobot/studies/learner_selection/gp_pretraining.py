"""``interrobot gp-pretraining {select,report} STORE``: why pre-training hurts the GP learners
(issue 12) — the diagnosis grids and their tables.

``select`` is E7-select's grid (arm3 <- youbot, d = 7, both stars, scratch and transfer-pa,
seeds 0-4) for the candidates declared in docs/protocol.md ("GP learners after pre-training");
it prints each cell and applies the rule declared there. ``report`` is E7's grid
(youbot <-> pincher, d = 16, seeds 5-9) for the given learners and pre-trained
initialisations, never used for choosing. With ``--run`` the missing runs are made first (one
worker), else only the finished ones are read.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.engine.runner import run_grid
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidParameterError
from interrobot.studies.learner_selection.e7 import (
    PRETRAIN_DEFAULTS,
    PRETRAIN_LEARNERS,
    pretrain_choice,
)

SELECT_SEEDS = (0, 1, 2, 3, 4)
REPORT_SEEDS = (5, 6, 7, 8, 9)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "gp-pretraining",
        help="the GP pre-training diagnosis grids and tables (study)",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("phase", choices=("select", "report"))
    p.add_argument("store", help="store folder")
    p.add_argument("--learners", nargs="+", default=None,
                   help="learners or variants (default: the declared candidates)")  # fmt: skip
    p.add_argument("--inits", nargs="+", default=None,
                   help="initialisations (report only; default: E7's)")  # fmt: skip
    p.add_argument("--targets", nargs="+", default=None, help="only these targets' cells")
    p.add_argument("--run", action="store_true", help="make the missing runs first")
    p.set_defaults(func=run)
    return p


def grid(phase: str, learners: tuple[str, ...], inits: tuple[str, ...] | None):
    """The phase's specs: E7-select's or E7's experiment with these learners (and inits)."""
    exp = EXPERIMENTS.get("E7-select" if phase == "select" else "E7")
    exp = dataclasses.replace(exp, learners=learners, **({"inits": inits} if inits else {}))
    return exp.runs(SELECT_SEEDS if phase == "select" else REPORT_SEEDS)


def cells(store: Store, specs) -> dict:
    """(learner, target, star, init) -> {seed: errors [mm] of the trials}, finished runs."""
    out: dict = {}
    targets = {t.target for t in specs if t.init != "scratch"}
    for s in specs:
        if s.init == "scratch" and s.target not in targets:
            continue  # a source's scratch run: not a cell of the table
        if store.has(s):
            e = np.array([t["ee_rms"] for t in store.load(s)["trials"]]) * 1e3
            out.setdefault((s.learner, s.target, s.star, s.init), {})[s.seed] = e
    return out


def table_lines(table: dict) -> list[str]:
    """The cells as a Markdown table."""
    lines = [
        "| learner | target | star | init | seeds | trial 1 [mm] | last trial [mm] | "
        "summed [mm] | summed per seed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (learner, target, star, init), runs in sorted(table.items()):
        E = np.array([runs[k] for k in sorted(runs)])
        per = " ".join(f"{v:.0f}" for v in E.sum(axis=1))
        lines.append(
            f"| `{learner}` | {target} | {star} | {init} | "
            f"{','.join(map(str, sorted(runs)))} | {E[:, 0].mean():.2f} | "
            f"{E[:, -1].mean():.2f} | {E.sum(axis=1).mean():.1f} | {per} |"
        )
    return lines


def run(args: argparse.Namespace) -> int:
    learners = tuple(args.learners or PRETRAIN_DEFAULTS + PRETRAIN_LEARNERS)
    inits = tuple(args.inits) if args.inits else None
    if args.phase == "select" and inits:
        raise InvalidParameterError("--inits is for report; select runs E7-select's inits")
    specs = grid(args.phase, learners, inits)
    if args.targets:
        specs = [s for s in specs if s.target in args.targets]
    if args.run:
        # Seed by seed: a run stopped early has every cell at fewer seeds, not some cells at all.
        run_grid(args.store, sorted(specs, key=lambda s: s.seed), workers=1, progress=False)
    table = cells(Store(args.store), specs)
    print("\n".join(table_lines(table)))
    if args.phase == "select":
        for family, (best, scores) in pretrain_choice(table).items():
            shown = ", ".join(f"{k}: {v:.1f}" for k, v in scores.items())
            print(f"{family}: mean summed error over the pre-trained cells: {shown} -> {best}")
    return 0
