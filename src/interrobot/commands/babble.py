"""``interrobot babble``: motor babbling, PID-only tracking of random lines near both stars."""

from __future__ import annotations

import argparse
import os

from interrobot.commands._common import (
    add_cache,
    add_realism,
    add_robot,
    add_seed_out,
    prepare_out,
)
from interrobot.engine.store import Store
from interrobot.realism import check_realism
from interrobot.robots import get_spec
from interrobot.scenarios import check_babbling_dims


def add_parser(sub) -> None:
    p = sub.add_parser(
        "babble",
        help="motor babbling: PID-only tracking of random lines near both stars",
        description=(
            "Motor babbling (paper IV-A): random straight lines of random length, 0.6 s each, "
            "near Star 1 and Star 2, tracked by PID only. Writes babbling.npz with X = (q, qd, "
            "qdd), tau, the end-effector positions and the star index of every sample; under "
            "--realism, as the arm's sensors measure them (its seed draws the realism's noise "
            "and perturbation)."
        ),
    )
    add_robot(p)
    p.add_argument("--planar", action="store_true", help="lines in the star plane (E3)")
    add_realism(p)
    add_seed_out(p, "results/babble")
    add_cache(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    get_spec(args.robot)
    check_realism(args.robot, args.realism)  # a card's [realism] values too
    prepare_out(args.out)
    prepare_out(args.cache, "--cache")
    check_babbling_dims(args.robot, args.planar)  # before the store makes its folder
    store = Store(args.cache or args.out)
    data = store.babbling(args.robot, args.seed, args.planar, args.realism)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "babbling.npz")
    data.save(path)
    print(
        f"{args.robot}: {len(data.X)} babbling samples ({data.duration:.1f} s of PID-only "
        f"tracking of random lines near both stars) -> {path}"
    )
    print("arrays: X = (q, qd, qdd) per sample, tau, x_ee, session (star index)")
    return 0
