"""Real-time factor of the online learning loop against the PID-only loop, in one run.

    python benchmarks/learning_bench.py [--robot youbot] [--star 2] [--trials 30]
        [--learner NAME]  (any registered learner)

Targets: LWPR (issue 4): the youbot learning from scratch over 30 trials at >= 50x real time;
I-SSGPR and local GP regression (issue 12): >= 25x
(simulated seconds per wall-clock second). The PID-only loop is timed in the same process, on the
same trajectory, interleaved with the learning trials, and the ratio of the two is reported:
the machine is noisy, ratios measured in one run are what to compare.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from interrobot.control import run_trial
from interrobot.learners import LEARNERS, make_learner
from interrobot.learning import LearnerFeedForward
from interrobot.robots import load_robot
from interrobot.scenarios import star_trajectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="youbot")
    parser.add_argument("--star", default="2")
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--learner", default="lwpr", choices=LEARNERS.names())
    args = parser.parse_args()

    robot = load_robot(args.robot)
    traj = star_trajectory(robot, args.robot, args.star)
    learner = make_learner(args.robot, traj, args.learner)
    target = 50 if args.learner == "lwpr" else 25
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
    print(f"{args.robot} star {args.star}, {args.learner}, {args.trials} trials from scratch")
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
