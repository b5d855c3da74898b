"""Real-time factor of the online learning loop against the PID-only loop, in one run.

    python benchmarks/learning_bench.py [--robot youbot [CARD.toml ...]] [--star 2] [--trials 30]
    python benchmarks/learning_bench.py --test-arms --star 1 --trials 20   # youbot, arm6, arm7

``--robot`` takes registry names and robot cards; ``--test-arms`` adds the test suite's 6-DoF and
7-DoF arms (tests/assets/arm6.toml, arm7.toml) after the youbot, measured in the same run.

Targets: LWPR (issue 4): the youbot learning from scratch over 30 trials at >= 50x real time;
LWPR on a 6-DoF arm (issue 13), I-SSGPR and local GP regression (issue 12): >= 25x
(simulated seconds per wall-clock second). The PID-only loop is timed in the same process, on the
same trajectory, interleaved with the learning trials, and the ratio of the two is reported:
the machine is noisy, ratios measured in one run are what to compare.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from interrobot.control import run_trial
from interrobot.learners import LEARNERS, make_learner
from interrobot.learning import LearnerFeedForward
from interrobot.robots import load_robot
from interrobot.scenarios import star_trajectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", default=["youbot"], help="names or robot cards")
    parser.add_argument("--test-arms", action="store_true", help="also the test arms arm6, arm7")
    parser.add_argument("--star", default="2")
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--learner", default="lwpr", choices=LEARNERS.names())
    args = parser.parse_args()
    robots = list(args.robot)
    if args.test_arms:
        assets = os.path.join(os.path.dirname(__file__), "..", "tests", "assets")
        robots += [os.path.join(assets, f"arm{n}.toml") for n in (6, 7)]
    for name in robots:
        bench(name, args)


def bench(name: str, args) -> None:
    robot = load_robot(name)
    traj = star_trajectory(robot, name, args.star)
    learner = make_learner(name, traj, args.learner)
    ff = LearnerFeedForward(learner)
    run_trial(robot, traj)  # warm-up of the PID loop; the learner's kernels load from cache
    learn_times, pid_times, errors = [], [], []
    for _ in range(args.trials):
        t0 = time.perf_counter()
        _, m = run_trial(robot, traj, ff, learn=True)
        t1 = time.perf_counter()
        run_trial(robot, traj)
        t2 = time.perf_counter()
        learn_times.append(t1 - t0)
        pid_times.append(t2 - t1)
        errors.append(m.ee_rms)
    sim = traj.duration * args.trials
    learn_rt = sim / sum(learn_times)
    pid_rt = sim / sum(pid_times)
    label = robot.name if name.endswith(".toml") else name
    print(
        f"{label} ({robot.n_dof} DoF) star {args.star}, {args.learner}, {args.trials} trials "
        "from scratch"
    )
    # LWPR on the youbot: issue 4's 50x; the GP learners (issue 12) and LWPR on a 6-DoF arm
    # (issue 13): 25x.
    target = 50 if args.learner == "lwpr" and name == "youbot" else 25
    print(f"  learning loop: {learn_rt:.0f}x real time (target >= {target}x)")
    print(f"  PID-only loop: {pid_rt:.0f}x real time (same run, interleaved)")
    print(f"  ratio learning / PID-only speed: {learn_rt / pid_rt:.2f}")
    first, last = np.mean(learn_times[:3]), np.mean(learn_times[-3:])
    print(f"  wall time per trial: first 3 {first * 1e3:.0f} ms, last 3 {last * 1e3:.0f} ms")
    rfs = getattr(learner, "n_receptive_fields_", None)
    if rfs is not None:
        print(f"  receptive fields per output at the end: {list(map(int, rfs))}")
    if hasattr(learner, "n_models_"):
        print(f"  local models at the end: {learner.n_models_}")
    print(
        f"  error trial 1 {errors[0] * 1e3:.2f} mm -> trial {args.trials} {errors[-1] * 1e3:.2f} mm"
    )


if __name__ == "__main__":
    main()
