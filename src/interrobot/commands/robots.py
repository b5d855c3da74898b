"""``interrobot robots``: the registered robots with DoF, limits, gains and stars."""

from __future__ import annotations

import argparse

import numpy as np

from interrobot.learners.lwpr import lwpr_settings
from interrobot.robots import get_spec, load_robot, robot_names
from interrobot.scenarios import format_star_speeds, star_speeds


def add_parser(sub) -> None:
    p = sub.add_parser(
        "robots",
        help="list the robots with DoF, torque limits, gains and stars",
        description=(
            "List the registered robots (the paper's youBot, PhantomX Pincher, 3-DoF and 2-link "
            "arms) with their degrees of freedom, torque limits, PID gains and LWPR settings "
            "(the paper's Table I), their star tasks (centre [m], ray length, trial length) and "
            "each star's peak desired joint speed against the joint velocity limit."
        ),
    )
    p.set_defaults(func=run)


def _star_text(spec) -> str:
    return ", ".join(
        f"{key}: c=({', '.join(f'{v:.3f}' for v in s.center)}) r={s.ray_length:.3f} m "
        f"{2 * s.n_rays * s.half_ray_time:.1f} s"
        for key, s in spec.stars.items()
    )


def run(args: argparse.Namespace) -> int:
    rows = []
    for name in robot_names():
        spec = get_spec(name)
        robot = load_robot(name)
        rows.append(
            [
                name,
                str(robot.n_dof),
                "/".join(f"{v:g}" for v in np.unique(robot.torque_limits)),
                f"{spec.pid.p:g}/{spec.pid.i:g}/{spec.pid.d:g}",
                "{init_D:g}/{init_alpha:g}".format(**lwpr_settings(spec)),
                _star_text(spec),
            ]
        )
    header = ["robot", "DoF", "torque limit [N·m]", "PID P/I/D", "LWPR init_D/alpha", "stars"]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, ["-" * w for w in widths], *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    print()
    print("Peak desired joint speed of each star against the joint's velocity limit:")
    for line in format_star_speeds(star_speeds()):
        print(line)
    return 0
