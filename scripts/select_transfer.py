"""Choose E6's transfer method on seeds 0-4 by the rule declared in docs/protocol.md.

    python scripts/select_transfer.py STORE_ROOT [--seeds 0-4] [--experiment E6-select]

STORE_ROOT is the store of a ``reproduce E6-select --seeds 5`` run (seeds 0-4; or of the
selection experiment named by --experiment, e.g. E6-select-babble). Prints the E6 table of those
seeds and the chosen method; never reads seeds outside --seeds. The candidates are the
experiment's initialisations other than scratch, random and the paper's transfer-pa.
"""

from __future__ import annotations

import argparse

import numpy as np

from interrobot.analysis.experiment import get_experiments
from interrobot.analysis.groups import group_records
from interrobot.engine.store import Store
from interrobot.studies.transfer_methods.e6 import summary, table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store")
    parser.add_argument("--seeds", default="0-4", help="selection seeds (default 0-4)")
    parser.add_argument("--experiment", default="E6-select", help="the selection experiment")
    args = parser.parse_args()
    lo, hi = (int(v) for v in args.seeds.split("-"))
    seeds = tuple(range(lo, hi + 1))
    (exp,) = get_experiments([args.experiment])
    store = Store(args.store)
    records = [store.load(s) for s in exp.runs(seeds) if store.has(s)]
    groups = group_records(records)
    _, md = table(groups, exp)
    print("\n".join(md))
    score = {}
    for init in exp.inits:
        if init in ("scratch", "random", "transfer-pa"):
            continue
        sums = [summary(groups, exp, t, init) for t in ("youbot", "pincher")]
        if any(s is None for s in sums):
            continue
        worst = np.mean([np.max(s["ratio_mean"]) for s in sums])
        excess = np.mean([s["excess"].mean() for s in sums])
        score[init] = (worst, -excess)
        print(f"{init}: mean over targets of the worst mean ratio {worst:.3f}, "
              f"excess-error saving {excess:.3f}")  # fmt: skip
    chosen = min(score, key=score.get)
    print(f"chosen on seeds {list(seeds)}: {chosen}")


if __name__ == "__main__":
    main()
