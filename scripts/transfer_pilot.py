"""Pilot of the transfer methods beyond the paper on seeds 0-4 (never 5-9), for choosing E6.

Each method pre-trains the target's learner with the library (``transfer.methods``,
``transfer.maps``, ``learners.residual``) and learns online as a run does; the summary uses the
measures of docs/protocol.md (``experiments.metrics``). Usage:

    PYTHONPATH=src python scripts/transfer_pilot.py --store /tmp/tl_store --seeds 0,1 --workers 2
"""

from __future__ import annotations

import argparse
import json
import os
from multiprocessing import Pool

import numpy as np
from sklearn.base import clone

from interrobot.analysis import metrics as M
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.learners import make_learner
from interrobot.learning import learn_online
from interrobot.robots import load_robot
from interrobot.scenarios import star_key, star_trajectory
from interrobot.studies.transfer_methods.residual import residual_on
from interrobot.transfer import PCAProcrustes
from interrobot.transfer.maps import RidgeMap
from interrobot.transfer.methods import (
    map_experience,
    pretrain_with_strength,
    select_trials,
    trial_rows,
)

N_TRIALS, N_SOURCE = 30, 15
D = 16  # youbot <-> pincher

#: name -> (map, selection kwargs, combine: None | "residual" | "confidence", prior strength)
METHODS = {
    "paper (PA, 15 trials)": ("pa", {}, None, 1.0),
    "PA, last 5": ("pa", {"last": 5}, None, 1.0),
    "ridge map": ("ridge", {}, None, 1.0),
    "ridge map, last 5": ("ridge", {"last": 5}, None, 1.0),
    "PA + residual": ("pa", {}, "residual", 1.0),
    "ridge + residual": ("ridge", {}, "residual", 1.0),
    "PA + confidence blend": ("pa", {}, "confidence", 1.0),
    "PA, strength 0.25 (subsample)": ("pa", {}, None, 0.25),
}


def _map(kind: str):
    return PCAProcrustes(latent_dim=D) if kind == "pa" else RidgeMap(alpha=0.1)


def one(job) -> dict:
    root, out, target, source, star, seed, name = job
    slug = "".join(c if c.isalnum() else "_" for c in name)
    path = os.path.join(out, f"{target}_{star}_{seed}_{slug}.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    kind, sel, combine, strength = METHODS[name]
    store = Store(root)
    src_spec = RunSpec(target=source, star=star, init="scratch", n_trials=N_TRIALS)
    src_errors = [t["ee_rms"] for t in store.load(src_spec)["trials"]][:N_SOURCE]
    Xs_exp, tau_s = store.experience(src_spec)
    per_trial = len(Xs_exp) // N_TRIALS
    rows = trial_rows(select_trials(src_errors, **sel), per_trial)
    experience = np.hstack([Xs_exp, tau_s])[rows]
    bs, bt = store.babbling(source, seed), store.babbling(target, seed)
    fmap = _map(kind).fit(bs.full(), bt.full())
    robot = load_robot(target)
    X, tau = map_experience(fmap, experience, robot.n_dof)
    traj = star_trajectory(robot, target, star_key(target, star, False))
    fresh = make_learner(target, traj)
    learner = clone(fresh)
    stats = pretrain_with_strength(learner, X, tau, strength)
    if combine is not None:
        learner = residual_on(learner, fresh, combine)
    res = learn_online(robot, traj, learner, N_TRIALS, keep_experience=False)
    rec = {"errors": res.errors.tolist(), "trial_length": traj.duration,
           "babbling_time": bt.duration, **stats}
    with open(path, "w") as f:
        json.dump(rec, f)
    return rec


def summarise(root, out, seeds, names):
    store = Store(root)
    print("| target | method | trial 1 [mm] | trial 30 [mm] | sum [mm] | excess saving | "
          "TTA ratio at 2.0 / 1.78 / 1.58 / 1.41 / 1.25 × plateau | saving strict | "
          "saving median3 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for target, source in (("youbot", "pincher"), ("pincher", "youbot")):
        scratch = [np.array([t["ee_rms"] for t in store.load(
            RunSpec(target=target, star=s, init="scratch", n_trials=N_TRIALS))["trials"]])
            for s in ("1", "2")]
        T = store.load(RunSpec(target=target, star="1", init="scratch",
                               n_trials=N_TRIALS))["trial_length"]
        rows = {"scratch": [(scratch, 0.0)] * len(seeds)}
        for name in names:
            rows[name] = []
            for seed in seeds:
                recs = [one((root, out, target, source, s, seed, name)) for s in ("1", "2")]
                rows[name].append(([np.array(r["errors"]) for r in recs],
                                   recs[0]["babbling_time"]))
        for name, per_seed in rows.items():
            t1 = np.mean([[e[0] for e in errs] for errs, _ in per_seed]) * 1e3
            t30 = np.mean([[e[-1] for e in errs] for errs, _ in per_seed]) * 1e3
            t30_star = [np.mean([errs[k][-1] for errs, _ in per_seed]) * 1e3 for k in (0, 1)]
            total = np.mean([sum(e.sum() for e in errs) for errs, _ in per_seed]) * 1e3
            ex = np.mean([M.excess_error_saving(errs, scratch) for errs, _ in per_seed])
            r = np.array([M.time_to_accuracy_ratio(errs, scratch, T, b) for errs, b in per_seed])
            tta = " / ".join(f"{v:.2f}" for v in r.mean(axis=0))
            s_strict = np.mean([M.training_time_saving(errs, scratch, T, b, "strict")["saving"]
                                for errs, b in per_seed])
            s_med = np.mean([M.training_time_saving(errs, scratch, T, b, "median3")["saving"]
                             for errs, b in per_seed])
            print(f"| {target} | {name} | {t1:.2f} | {t30:.2f} ({t30_star[0]:.2f}, "
                  f"{t30_star[1]:.2f}) | {total:.1f} | {100 * ex:.0f} % | {tta} | "
                  f"{100 * s_strict:.0f} % | {100 * s_med:.0f} % |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default="/tmp/tl_store")
    ap.add_argument("--out", default="/tmp/tl_pilot")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--methods", default=";".join(METHODS), help="names separated by ;")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    assert all(0 <= s <= 4 for s in seeds), "seeds 5-9 are reserved for the reported numbers"
    os.makedirs(args.out, exist_ok=True)
    store = Store(args.store)
    for robot in ("youbot", "pincher"):  # scratch runs and babbling first (shared pieces)
        for s in ("1", "2"):
            run(store, RunSpec(target=robot, star=s, init="scratch", n_trials=N_TRIALS))
        for seed in seeds:
            store.babbling(robot, seed)
    names = args.methods.split(";")
    jobs = [(args.store, args.out, t, src, s, seed, name)
            for name in names
            for t, src in (("youbot", "pincher"), ("pincher", "youbot"))
            for seed in seeds for s in ("1", "2")]
    with Pool(args.workers) as pool:
        for i, _ in enumerate(pool.imap_unordered(one, jobs), 1):
            print(f"{i}/{len(jobs)} runs", flush=True)
    summarise(args.store, args.out, seeds, names)


if __name__ == "__main__":
    main()
