"""``interrobot setup``: write a robot card for a user's MJCF arm, with automatic choices."""

from __future__ import annotations

import argparse
import os

from interrobot.commands._common import prepare_out_file
from interrobot.control import OracleFeedForward, run_trial
from interrobot.exceptions import InterrobotError, InvalidParameterError
from interrobot.robots import autosetup
from interrobot.robots.card import load_card, write_card
from interrobot.robots.robot import Robot
from interrobot.robots.spec import PIDGains
from interrobot.trajectories import joint_trajectory, star_path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "setup",
        help="write a robot card (TOML) for your own MJCF arm, choosing home, stars and gains",
        description=(
            "Choose settings for an arm from its MJCF and write them to a robot card, printing "
            "each choice and why: a home away from singularities and joint limits (unless the "
            "MJCF has a 'home' keyframe), two 7-ray stars sized to the arm's reach where IK "
            "reaches every point with margin, per-joint PID gains from the arm's inertia at "
            "home (checked by a PID-only and an oracle trial on both stars) and LWPR settings. "
            "The card is yours to edit; every command accepts its path where it takes a robot."
        ),
    )
    p.add_argument("mjcf", metavar="ARM.xml", help="the arm's MJCF file")
    p.add_argument("--ee-site", required=True, help="name of the end-effector site")
    p.add_argument("--out", default=None, help="card file (default: ARM.toml beside ARM.xml)")
    p.add_argument(
        "--convert-actuators",
        action="store_true",
        help="drive position/velocity servo actuators' joints with torque motors (their "
        "forcerange or the joint's actuatorfrcrange is the torque limit)",
    )
    p.add_argument(
        "--omega",
        type=float,
        default=None,
        help="closed-loop natural frequency of every joint [rad/s] (default 25)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing card")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the card, printing each automatic choice and its check (over 60 lines: the choices
    are printed in the order they are made, each beside the step that makes it)."""

    out = args.out if args.out is not None else os.path.splitext(args.mjcf)[0] + ".toml"
    if not out.lower().endswith(".toml"):
        raise InvalidParameterError(f"--out must be a .toml file, got {out!r}")
    prepare_out_file(out)
    if os.path.exists(out) and not args.force:
        raise InvalidParameterError(
            f"{out!r} exists (a card is yours to edit): give --force to overwrite it, or --out"
        )
    omega = autosetup.OMEGA if args.omega is None else args.omega
    if not omega > 0:
        raise InvalidParameterError(f"--omega must be > 0 rad/s, got {args.omega}")
    robot = Robot.from_mjcf(
        args.mjcf,
        ee_site=args.ee_site,
        pid=PIDGains(1.0, 0.0, 0.1),  # provisional
        convert_actuators=args.convert_actuators,
    )
    name = os.path.splitext(os.path.basename(out))[0]
    card_dir = os.path.dirname(os.path.abspath(out))
    fields: dict = {
        "mjcf": os.path.relpath(os.path.abspath(args.mjcf), card_dir),
        "ee_site": args.ee_site,
        "name": name,
    }
    why: dict[str, str] = {}
    print(f"{robot.name}: {robot.n_dof} hinge joints {robot.joint_names}")
    print(f"torque limits {robot.torque_limits.tolist()} N·m: read from the MJCF's actuators")
    if args.convert_actuators:
        fields["convert_actuators"] = True
    if _has_home_key(robot):
        print(f"home {robot.home.round(4).tolist()} rad: the MJCF's 'home' keyframe (kept there)")
    else:
        choice = autosetup.choose_home(robot)
        robot.home = choice.value
        fields["home"] = [float(v) for v in choice.value]
        why["home"] = f"automatic: {choice.why}"
        print(f"home {fields['home']} rad: {choice.why}")
    stars = autosetup.choose_stars(robot)
    fields["stars"] = stars.value
    why["stars"] = f"automatic: {stars.why}"
    for part in stars.why.split("; "):
        print(part)
    pid, checks = _gains(robot, stars.value, omega)
    fields["pid"] = {"p": list(pid.value.p), "i": list(pid.value.i), "d": list(pid.value.d)}
    why["pid"] = f"automatic: {pid.why}; " + "; ".join(checks)
    print(f"PID gains: P {list(pid.value.p)}, I {list(pid.value.i)}, D {list(pid.value.d)}")
    print(f"  why: {pid.why}")
    for line in checks:
        print(f"  {line}")
    lwpr = autosetup.choose_lwpr(robot.n_dof)
    fields["lwpr"] = {"init_D": lwpr.value[0], "init_alpha": lwpr.value[1]}
    why["lwpr"] = f"automatic: {lwpr.why}"
    print(f"LWPR: {lwpr.why}")
    write_card(out, fields, why)
    load_card(out)  # what was written loads back (and its stars pass the same checks)
    print(f"wrote {out}: use it wherever a robot name goes, e.g. 'interrobot track {out}'")
    return 0


def _has_home_key(robot) -> bool:
    import mujoco

    return mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0


def _gains(robot, stars: dict, omega: float):
    """Gains from :func:`autosetup.choose_pid`, lowered (ω × 0.7) until a PID-only and an oracle
    trial on every star are stable and within the torque limits; returns the choice and one line
    per star with the two errors."""

    trajs = {k: joint_trajectory(robot, star_path(s)) for k, s in stars.items()}
    for _attempt in range(5):
        choice = autosetup.choose_pid(robot, omega)
        robot.set_gains(choice.value)
        lines, ok = [], True
        for key, traj in trajs.items():
            _, pid = run_trial(robot, traj, None, learn=False)
            _, oracle = run_trial(robot, traj, OracleFeedForward(robot), learn=False)
            ok &= not (pid.diverged or oracle.diverged)
            ok &= pid.peak_torque_ratio < 1.0 and oracle.peak_torque_ratio < 1.0
            lines.append(
                f"star {key}: PID-only error {pid.ee_rms * 1e3:.2f} mm (peak torque "
                f"{pid.peak_torque_ratio * 100:.0f}% of the limit), oracle feed-forward "
                f"{oracle.ee_rms * 1e3:.3f} mm ({oracle.peak_torque_ratio * 100:.0f}%)"
            )
        if ok:
            return choice, lines
        print(f"  ω = {omega:g} rad/s: unstable or at the torque limit ({'; '.join(lines)})")
        omega *= 0.7
    raise InterrobotError(
        f"{robot.name}: no PID gains down to ω = {omega / 0.7:.3g} rad/s track the stars stably "
        "within the torque limits; check the torque limits and masses, or give [pid] in a card"
    )
