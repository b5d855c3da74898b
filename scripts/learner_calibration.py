"""Calibration of each learner's predictive variance on held-out data from the star.

    PYTHONPATH=src python scripts/learner_calibration.py [--cases youbot:2 pincher:1 ...]
        [--learners lwpr issgpr lgp] [--trials 4] [--seed 0]

The data (docs/learners.md): LWPR (the registered default) learns the star from scratch for
``--trials`` trials, keeping every measured sample; each learner, built by the registry with its
default hyper-parameters, is fitted on all but the last trial (one batch: I-SSGPR and LGP choose
their hyper-parameters by marginal likelihood on it, LWPR learns it sample by sample) and
predicts the last trial, which it has not seen. Printed: the fraction of held-out torques inside
the 95 % interval (mean ± 1.96 predictive s.d., noise included; target 0.9-0.99), the same per
joint, and the torque RMSE. Not a timed test: a measurement.
"""

from __future__ import annotations

import argparse

import numpy as np

from interrobot.learners import make_learner
from interrobot.learning import learn_online
from interrobot.robots import load_robot
from interrobot.scenarios import star_trajectory

TARGET = (0.9, 0.99)


def predict_with_std(model, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and predictive s.d. of any registered learner (LWPR names it ``return_conf``)."""
    try:
        return model.predict(X, return_std=True)
    except TypeError:
        return model.predict(X, return_conf=True)


def calibration(robot_name: str, star: str, learners: list[str], trials: int, seed: int):
    """Rows of (learner, fraction inside, per-joint fractions, RMSE) for one robot's star."""
    robot = load_robot(robot_name)
    traj = star_trajectory(robot, robot_name, star)
    run = learn_online(robot, traj, make_learner(robot_name, traj, "lwpr"), trials)
    n = traj.n_steps
    X, y = run.experience_X, run.experience_y
    Xtr, ytr, Xte, yte = X[:-n], y[:-n], X[-n:], y[-n:]
    rows = []
    for name in learners:
        model = make_learner(robot_name, traj, name)
        if "random_state" in model.get_params():
            model.set_params(random_state=seed)
        model.fit(Xtr, ytr)
        mean, std = predict_with_std(model, Xte)
        inside = np.abs(yte - mean) <= 1.96 * std
        rmse = float(np.sqrt(np.mean((yte - mean) ** 2)))
        rows.append((name, float(inside.mean()), inside.mean(axis=0), rmse))
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", nargs="+", default=["youbot:2"])
    p.add_argument("--learners", nargs="+", default=["lwpr", "issgpr", "lgp"])
    p.add_argument("--trials", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    print(
        f"fit on trials 1-{args.trials - 1} of an LWPR scratch run, held out: trial {args.trials}"
    )
    print("| robot | star | learner | inside the 95 % interval | per joint | torque RMSE [N·m] |")
    print("|---|---|---|---|---|---|")
    for case in args.cases:
        robot_name, star = case.split(":")
        for name, frac, per_joint, rmse in calibration(
            robot_name, star, args.learners, args.trials, args.seed
        ):
            verdict = "met" if TARGET[0] <= frac <= TARGET[1] else (
                "over-conservative" if frac > TARGET[1] else "over-confident")  # fmt: skip
            joints = " ".join(f"{v:.2f}" for v in per_joint)
            print(
                f"| {robot_name} | {star} | {name} | {frac:.3f} ({verdict}) | {joints} | "
                f"{rmse:.3f} |"
            )


if __name__ == "__main__":
    main()
