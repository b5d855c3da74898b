"""``interrobot learner-calibration``: how well each learner's predictive variance is
calibrated on held-out data from the star (docs/learners.md, "Calibration").

The data: LWPR (the registered default) learns the star from scratch for ``--trials`` trials,
keeping every measured sample; each learner, built by the registry with its default settings,
is fitted on all but the last trial (one batch: I-SSGPR and LGP choose their hyper-parameters
by marginal likelihood on it, LWPR learns it sample by sample) and predicts the last trial,
which it has not seen. Printed: the fraction of held-out torques inside the 95 % interval
(mean ± 1.96 predictive s.d., noise included; target 0.9-0.99), the same per joint, and the
torque RMSE. A measurement, not a timed test.
"""

from __future__ import annotations

import argparse

import numpy as np

from interrobot.arguments import int_in, seed_type
from interrobot.exceptions import InvalidParameterError
from interrobot.learners import LEARNERS, make_learner
from interrobot.learners.base import Ability, abilities_of
from interrobot.learning import learn_online
from interrobot.robots import get_spec, load_robot
from interrobot.scenarios import star_trajectory

#: The band a calibrated 95 % interval's coverage falls in.
TARGET = (0.9, 0.99)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "learner-calibration",
        help="calibration of each learner's predictive variance on held-out data (study)",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--cases", nargs="+", default=["youbot:2"], metavar="ROBOT:STAR",
                   help="robots and stars (default youbot:2)")  # fmt: skip
    p.add_argument("--learners", nargs="+", default=["lwpr", "issgpr", "lgp"],
                   help="registered learners or variants (default lwpr issgpr lgp)")  # fmt: skip
    p.add_argument("--trials", type=int_in(2, 1000, "the number of trials"), default=4,
                   help="LWPR trials; the last is held out (default 4)")  # fmt: skip
    p.add_argument("--seed", type=seed_type, default=0, help="seed of seeded learners")
    p.set_defaults(func=run)
    return p


def predict_with_std(model, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and predictive s.d. of a learner that declares one (LWPR calls it confidence)."""
    can = abilities_of(model)
    if Ability.PREDICTIVE_STD in can:
        return model.predict(X, return_std=True)
    if Ability.CONFIDENCE in can:
        return model.predict(X, return_conf=True)
    raise InvalidParameterError(
        f"{type(model).__name__} gives no predictive standard deviation to calibrate"
    )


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


def _case(text: str) -> tuple[str, str]:
    robot, sep, star = text.partition(":")
    if not sep or star not in ("1", "2"):
        raise InvalidParameterError(f"a case is ROBOT:STAR with star 1 or 2, got {text!r}")
    get_spec(robot)  # an unknown robot lists the valid ones
    return robot, star


def run(args: argparse.Namespace) -> int:
    cases = [_case(c) for c in args.cases]
    for name in args.learners:
        LEARNERS.get(name)  # refused before any work
    last = args.trials
    print(f"fit on trials 1-{last - 1} of an LWPR scratch run, held out: trial {last}")
    print("| robot | star | learner | inside the 95 % interval | per joint | torque RMSE [N·m] |")
    print("|---|---|---|---|---|---|")
    for robot_name, star in cases:
        for name, frac, per_joint, rmse in calibration(
            robot_name, star, args.learners, args.trials, args.seed
        ):
            verdict = "met" if TARGET[0] <= frac <= TARGET[1] else (
                "over-conservative" if frac > TARGET[1] else "over-confident")  # fmt: skip
            joints = " ".join(f"{v:.2f}" for v in per_joint)
            print(f"| {robot_name} | {star} | {name} | {frac:.3f} ({verdict}) | {joints} | "
                  f"{rmse:.3f} |")  # fmt: skip
    return 0
