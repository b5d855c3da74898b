"""Options and set-up that several subcommands share; choices come from the registries."""

from __future__ import annotations

import argparse
import os

from interrobot.exceptions import InvalidParameterError


def add_robot(p: argparse.ArgumentParser, name: str = "robot", help: str = "robot") -> None:
    p.add_argument(
        name, help=f"{help}: a name (see 'interrobot robots') or a robot card (CARD.toml)"
    )


def add_star(p: argparse.ArgumentParser) -> None:
    p.add_argument("--star", choices=["1", "2"], default="1", help="which star (default 1)")


def add_learning(p: argparse.ArgumentParser) -> None:
    from interrobot.learners import LEARNERS

    p.add_argument("--trials", type=int, default=30, help="online trials (default 30)")
    p.add_argument(
        "--learner",
        choices=LEARNERS.names(),
        default="lwpr",
        help="; ".join(f"{n}: {LEARNERS.get(n).description}" for n in LEARNERS.names()),
    )


def add_source_trials(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--source-trials",
        type=int,
        default=15,
        help="scratch trials of the source whose samples are transferred (default 15: 12600)",
    )


def add_video(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--video",
        nargs="?",
        const="640x480",
        default=None,
        metavar="WxH",
        help="also render the first and the last trial side by side to first_last.mp4 "
        "(optional panel size, default 640x480; needs headless OpenGL and imageio-ffmpeg)",
    )


def add_cache(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--cache",
        default=None,
        help="folder of shared results (babbling, scratch runs) to reuse; default: --out",
    )


def add_seed_out(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", default=default_out, help=f"output folder (default {default_out})")


def check_trials(args: argparse.Namespace) -> None:
    from interrobot.experiments.metrics import LAST_TRIALS

    if args.trials < LAST_TRIALS:
        raise InvalidParameterError(
            f"--trials must be >= {LAST_TRIALS}, got {args.trials}: the convergence threshold "
            f"is the median of the last {LAST_TRIALS} scratch trials"
        )


def progress_bar(total: int, desc: str):
    """A tqdm bar over trials, showing the last trial's error; returns (callback, bar)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="trial", leave=False, dynamic_ncols=True)

    def update(trial, metrics):
        bar.set_postfix_str(f"error {metrics.ee_rms * 1e3:.2f} mm")
        bar.update(1)

    return update, bar


def run_with_bar(store, spec, desc: str, learner_path: str | None = None) -> dict:
    """A run (or its stored record) with a progress bar over its trials."""
    from interrobot.experiments.runs import run

    if store.has(spec) and (learner_path is None or os.path.exists(learner_path)):
        return store.load(spec)
    update, bar = progress_bar(spec.n_trials, desc)
    try:
        return run(store, spec, progress=update, learner_path=learner_path)
    finally:
        bar.close()


def learn_and_report(args: argparse.Namespace, spec, desc: str, extra_fn=None) -> dict:
    """What ``learn`` and ``transfer`` share: the run with a bar, its scratch baseline, and
    metrics.csv, learning_curve.png, config.json and the learner file in ``args.out``.

    ``extra_fn(store, record) -> dict`` adds fields to config.json. With ``args.video`` (a
    panel size) also first_last.mp4, the first and the last trial side by side.
    """
    from interrobot.commands.render import parse_size
    from interrobot.experiments.run_summary import describe, write_run_outputs
    from interrobot.experiments.runs import BASELINE
    from interrobot.experiments.store import Store
    from interrobot.learners import LEARNERS

    video = getattr(args, "video", None)
    video_size = None if video is None else parse_size(video)  # a bad size fails before the run
    store = Store(args.cache or args.out)
    os.makedirs(args.out, exist_ok=True)
    learner_path = os.path.join(args.out, LEARNERS.get(spec.learner).file_name)
    record = run_with_bar(store, spec, desc, learner_path)
    scratch = (
        record
        if spec.init == BASELINE
        else run_with_bar(store, spec.scratch(), f"{spec.target} star {spec.star} scratch baseline")
    )
    extra = extra_fn(store, record) if extra_fn is not None else None
    summary = write_run_outputs(args.out, spec, record, scratch, extra)
    print(describe(spec, summary))
    print(
        f"wrote {args.out}/metrics.csv, learning_curve.png, config.json, "
        f"{os.path.basename(learner_path)}"
    )
    if video_size is not None:
        from interrobot.experiments.run_summary import render_run_video

        info = render_run_video(store, spec, os.path.join(args.out, "first_last.mp4"), video_size)
        print(f"wrote {info.path} ({info.n_frames} frames, {info.wall_time:.1f} s)")
    return summary
