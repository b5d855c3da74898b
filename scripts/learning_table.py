"""Learning from scratch and from random initialisation per robot and star, from a store.

python scripts/learning_table.py results/full/store      # Markdown tables for docs/results.md
"""

from __future__ import annotations

import glob
import json
import os
import sys

import numpy as np

from interrobot.analysis.metrics import convergence_threshold, format_trials, trials_to_converge


def main(store: str) -> None:
    records = [json.load(open(f)) for f in sorted(glob.glob(os.path.join(store, "runs", "*.json")))]
    scratch = {}
    for r in records:
        s = r["spec"]
        if s["init"] == "scratch" and s["n_trials"] == 30:
            scratch[(s["target"], s["star"], s["planar"])] = np.array(
                [t["ee_rms"] for t in r["trials"]]
            )
    print("| robot | star | trial 1 [mm] | trial 30 [mm] | trials to converge | RFs per output |")
    print("|---|---|---|---|---|---|")
    rfs = {
        (r["spec"]["target"], r["spec"]["star"], r["spec"]["planar"]): r["n_receptive_fields"]
        for r in records
        if r["spec"]["init"] == "scratch"
    }
    for (robot, star, planar), e in sorted(scratch.items()):
        theta = convergence_threshold(e)
        name = f"{robot} (2-D star, 0.5 s)" if planar and robot == "youbot" else robot
        print(
            f"| {name} | {star} | {e[0] * 1e3:.2f} | {e[-1] * 1e3:.2f} | "
            f"{format_trials(trials_to_converge(e, theta), 30)} | {rfs[(robot, star, planar)][0]} |"
        )
    print()
    print("| robot | star | init | trial 1 [mm] | trial 30 [mm] | trials to converge (per seed) |")
    print("|---|---|---|---|---|---|")
    for robot in ("youbot", "pincher"):
        for star in ("1", "2"):
            e0 = scratch[(robot, star, False)]
            theta = convergence_threshold(e0)
            runs = [
                np.array([t["ee_rms"] for t in r["trials"]])
                for r in records
                if r["spec"]["init"] == "random"
                and r["spec"]["target"] == robot
                and r["spec"]["star"] == star
                and not r["spec"]["planar"]
            ]
            conv = [format_trials(trials_to_converge(e, theta), 30) for e in runs]
            first = np.array([e[0] for e in runs]) * 1e3
            last = np.array([e[-1] for e in runs]) * 1e3
            print(
                f"| {robot} | {star} | scratch | {e0[0] * 1e3:.2f} | {e0[-1] * 1e3:.2f} | "
                f"{format_trials(trials_to_converge(e0, theta), 30)} |"
            )
            print(
                f"| {robot} | {star} | random | {first.mean():.2f} ± {first.std():.2f} | "
                f"{last.mean():.2f} ± {last.std():.2f} | {', '.join(conv)} |"
            )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/full/store")
