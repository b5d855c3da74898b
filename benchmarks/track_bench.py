"""Real-time factor of the PID-only tracking loop (simulated seconds per wall-clock second).

    python benchmarks/track_bench.py [--robot youbot] [--trials 10]

Target (issue 2): >= 100x real time for the youbot on a 2-core machine. The figure is the median
over trials; the machine is noisy, so compare runs made in one go. The same loop under the
``realistic`` preset (sensors, torque lag and model error around every physics step) is reported
beside it, as its cost relative to the ideal loop.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from interrobot.control import OracleFeedForward, run_trial
from interrobot.realism import IDEAL, true_robot
from interrobot.scenarios import star_trajectory


def realtime_factor(robot_name: str, trials: int, oracle: bool = False,
                    realism: str = IDEAL) -> float:  # fmt: skip
    robot = true_robot(robot_name, realism)
    traj = star_trajectory(robot, robot_name, "1")
    ff = OracleFeedForward(robot) if oracle else None
    run_trial(robot, traj, ff)  # warm-up
    factors = []
    for _ in range(trials):
        start = time.perf_counter()
        run_trial(robot, traj, ff)
        factors.append(traj.duration / (time.perf_counter() - start))
    return float(np.median(factors))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="youbot")
    parser.add_argument("--trials", type=int, default=10)
    args = parser.parse_args()
    pid = realtime_factor(args.robot, args.trials)
    oracle = realtime_factor(args.robot, args.trials, oracle=True)
    real = realtime_factor(args.robot, args.trials, realism="realistic")
    print(f"{args.robot}: PID-only loop {pid:.0f}x real time (target >= 100x)")
    print(f"{args.robot}: PID + oracle (mj_inverse) loop {oracle:.0f}x real time")
    print(f"{args.robot}: PID-only loop under 'realistic' {real:.0f}x real time "
          f"({pid / real:.2f}x the ideal loop's cost)")


if __name__ == "__main__":
    main()
