"""``interrobot select-transfer STORE``: choose E6's transfer method on the selection seeds by
the rule declared in docs/protocol.md ("Choosing the transfer method").

STORE is the store of a ``reproduce E6-select --seeds 0-4`` run (or of the selection experiment
named by ``--experiment``, e.g. E6-select-babble; E6-select-r4 is judged by round 4's rule:
achieved fractions with intervals, trial 30 non-inferior first). Prints the E6 table of those
seeds and the chosen method; reads no run of any other seed. The candidates are the experiment's
initialisations other than scratch, random and the paper's transfer-pa. ``--realism`` reads
the runs of a selection made under a realism preset (``reproduce ... --realism NAME``).
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from interrobot.analysis.experiment import get_experiments
from interrobot.analysis.groups import group_records
from interrobot.arguments import format_seeds, seeds_type
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidParameterError
from interrobot.realism import IDEAL, canonical_realism
from interrobot.studies.transfer_methods import r4
from interrobot.studies.transfer_methods.e6 import candidates, table


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "select-transfer",
        help="choose the transfer method beyond the paper on the selection seeds (study)",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("store", help="store folder of the selection experiment's runs")
    p.add_argument("--seeds", type=seeds_type, default=tuple(range(5)),
                   help="selection seeds (default 0-4; 5-9 are for the reports)")  # fmt: skip
    p.add_argument("--experiment", default="E6-select",
                   help="the selection experiment (default E6-select)")  # fmt: skip
    p.add_argument("--realism", default=IDEAL, metavar="NAME[:setting=value,...]",
                   help="the realism preset its runs were made under (reproduce --realism; "
                   "default ideal)")  # fmt: skip
    p.set_defaults(func=run)
    return p


def choose(groups, exp) -> tuple[str, dict[str, tuple[float, float]]]:
    """The rule: the candidate with the lowest mean over targets of its worst mean
    time-to-accuracy ratio, ties broken by the larger excess-error saving; returns it and every
    scored candidate's (worst ratio, -excess saving)."""
    score = {}
    for init, sums in candidates(groups, exp).items():
        worst = float(np.mean([np.max(s["ratio_mean"]) for s in sums]))
        excess = float(np.mean([s["excess"].mean() for s in sums]))
        score[init] = (worst, -excess)
    if not score:
        raise InvalidParameterError(
            f"no candidate of {exp.name} has finished runs for every target at these seeds"
        )
    return min(score, key=score.get), score


def run(args: argparse.Namespace) -> int:
    if not os.path.isdir(args.store):
        raise InvalidParameterError(f"store {args.store!r} is not a folder")
    (exp,) = get_experiments([args.experiment])
    store = Store(args.store)
    realism = canonical_realism(args.realism)
    records = [store.load(s) for s in exp.runs(args.seeds, realism=realism) if store.has(s)]
    groups = group_records(records)
    if exp.options.get("rule") == "achieved":  # round 4's measures and rule
        print("\n".join(_achieved_lines(groups, exp, args.seeds)))
        return 0
    _, md = table(groups, exp)
    print("\n".join(md))
    chosen, score = choose(groups, exp)
    for init, (worst, excess) in score.items():
        print(f"{init}: mean over targets of the worst mean ratio {worst:.3f}, "
              f"excess-error saving {-excess:.3f}")  # fmt: skip
    print(f"chosen on seeds {format_seeds(args.seeds)}: {chosen}")
    return 0


def _achieved_lines(groups, exp, seeds) -> list[str]:
    """Round 4's table, each candidate's score and the choice, as lines to print."""
    _, md = r4.table(groups, exp)
    chosen, score = r4.choose(groups, exp)
    if chosen is None:
        raise InvalidParameterError(
            f"no candidate of {exp.name} has finished runs for every target at these seeds"
        )
    lines = list(md)
    for init, (ok, frac, excess) in score.items():
        lines.append(f"{init}: trial 30 non-inferior on every star {'yes' if ok else 'no'}, mean "
                     f"over targets of the smallest mean achieved fraction {frac:.3f}, "
                     f"excess-error saving {excess:.3f}")  # fmt: skip
    lines.append(f"chosen on seeds {format_seeds(seeds)}: {chosen}")
    return lines
