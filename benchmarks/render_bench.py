"""Wall time of rendering a trial to MP4: the youbot's 8.4 s Star 1 trial at 30 fps, 640×480.

    python benchmarks/render_bench.py [--robot youbot] [--fps 30] [--size 640x480] [--repeats 3]

Target (issue 11): <= 10 s for the 253 frames (rendering and encoding) on this 2-core machine.
Prints the best of the repeats, the median, the frames per second and the load average: the
machine is shared, so a loaded machine's numbers are slower; compare runs made in one go.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from interrobot.commands.render import parse_size
from interrobot.control import run_trial
from interrobot.render import gl_backend, render_trial
from interrobot.robots import load_robot
from interrobot.scenarios import star_trajectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="youbot")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    robot = load_robot(args.robot)
    log, _ = run_trial(robot, star_trajectory(robot, args.robot, "1"))
    backend = gl_backend()
    walls, n = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            start = time.perf_counter()
            info = render_trial(
                log, robot, os.path.join(tmp, f"t{i}.mp4"), fps=args.fps, size=parse_size(args.size)
            )
            walls.append(time.perf_counter() - start)
            n = info.n_frames
    best, median = min(walls), float(np.median(walls))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"{args.robot}: {log.t[-1]:.1f} s trial, {n} frames {args.size} at {args.fps:g} fps "
        f"({backend}): best {best:.1f} s ({n / best:.0f} frames/s), median {median:.1f} s "
        f"over {args.repeats}; target <= 10 s; load average {load:.1f} on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
