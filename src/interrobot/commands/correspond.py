"""``interrobot correspond``: correspondences between two robots (same lines, retargeted)."""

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
from interrobot.storage import save_npz_atomic


def add_parser(sub) -> None:
    p = sub.add_parser(
        "correspond",
        help="collect correspondences between two robots (same babbling lines, retargeted)",
        description=(
            "The same random task-space lines, drawn in star coordinates and mapped into each "
            "robot's star frame (kinematic retargeting), tracked by PID; samples with the same "
            "time step are correspondences. Writes correspondences.npz (X_source, X_target); "
            "under --realism, both arms' measured samples."
        ),
    )
    add_robot(p, "source", "source robot")
    add_robot(p, "target", "target robot")
    p.add_argument("--planar", action="store_true", help="lines in the star plane (E3)")
    add_realism(p)
    add_seed_out(p, "results/correspond")
    add_cache(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    get_spec(args.source), get_spec(args.target)  # both names checked before any simulation
    for robot in (args.source, args.target):
        check_realism(robot, args.realism)
    prepare_out(args.out)
    prepare_out(args.cache, "--cache")
    store = Store(args.cache or args.out)
    source = store.babbling(args.source, args.seed, args.planar, args.realism)
    target = store.babbling(args.target, args.seed, args.planar, args.realism)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "correspondences.npz")
    save_npz_atomic(path, X_source=source.full(), X_target=target.full(), session=target.session)
    print(
        f"{len(source.X)} correspondences {args.source} ({source.full().shape[1]}-D) <-> "
        f"{args.target} ({target.full().shape[1]}-D), rows x = (q, qd, qdd, tau) paired by "
        f"time step -> {path}"
    )
    return 0
