"""Learners from scratch, side by side in one run: trial-1 and trial-N error, trials to converge
(the protocol's θ = 1.1 × median of the learner's own last 5 trials), wall time per trial.

    python scripts/learners_compare.py [--trials 30] [--cases youbot:2 youbot:1 pincher:1 ...]
        [--learners lwpr issgpr lgp] [--seed 0]

Also measures, on youbot Star 2, the calibration of the predictive variance: a learner is fitted
(one batch, hyper-parameters by marginal likelihood) on the experience of the first trials of an
LWPR run and tested on its last trial: the fraction of held-out torques inside the 95 % interval.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from interrobot.analysis.metrics import convergence_threshold, trials_to_converge
from interrobot.learners import make_learner
from interrobot.learners.lgp import default_lgp
from interrobot.learners.rff import default_issgpr
from interrobot.learning import learn_online
from interrobot.robots import get_spec, load_robot
from interrobot.scenarios import star_trajectory

FACTORIES = {"issgpr": default_issgpr, "lgp": default_lgp}


def build(name: str, robot: str, traj, seed: int):
    if name == "lwpr":
        return make_learner(robot, traj, "lwpr")
    learner = FACTORIES[name](get_spec(robot), traj)
    if "random_state" in learner.get_params():
        learner.set_params(random_state=seed)
    return learner


def calibration(trials: int, seed: int) -> None:
    robot = load_robot("youbot")
    traj = star_trajectory(robot, "youbot", "2")
    run = learn_online(robot, traj, make_learner("youbot", traj, "lwpr"), trials)
    n = traj.n_steps
    X, y = run.experience_X, run.experience_y
    Xtr, ytr, Xte, yte = X[: -n], y[: -n], X[-n:], y[-n:]
    for name in FACTORIES:
        model = build(name, "youbot", traj, seed).fit(Xtr, ytr)
        mean, std = model.predict(Xte, return_std=True)
        inside = np.mean(np.abs(yte - mean) <= 1.96 * std)
        rmse = np.sqrt(np.mean((yte - mean) ** 2))
        print(
            f"calibration youbot star 2 ({trials - 1} trials -> trial {trials}) {name}: "
            f"{inside:.3f} inside the 95% interval, torque RMSE {rmse:.4f} N·m"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--cases", nargs="+", default=["youbot:2", "youbot:1", "pincher:1", "pincher:2"])
    p.add_argument("--learners", nargs="+", default=["lwpr", "issgpr", "lgp"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--calibration-trials", type=int, default=4)
    args = p.parse_args()
    if args.calibration_trials:
        calibration(args.calibration_trials, args.seed)
    print("| robot | star | learner | trial 1 [mm] | trial N [mm] | trials to converge | s/trial |")
    print("|---|---|---|---|---|---|---|")
    for case in args.cases:
        robot_name, star = case.split(":")
        robot = load_robot(robot_name)
        traj = star_trajectory(robot, robot_name, star)
        for name in args.learners:
            t0 = time.perf_counter()
            e = learn_online(robot, traj, build(name, robot_name, traj, args.seed), args.trials,
                             keep_experience=False).errors
            wall = (time.perf_counter() - t0) / args.trials
            conv = trials_to_converge(e, convergence_threshold(e))
            print(
                f"| {robot_name} | {star} | {name} | {e[0] * 1e3:.2f} | {e[-1] * 1e3:.2f} | "
                f"{conv} | {wall:.2f} |", flush=True
            )


if __name__ == "__main__":
    main()
