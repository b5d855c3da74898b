"""``interrobot render``: a video of a trial, or of several side by side or as ghost arms.

Logs are trial ``.npz`` files (``interrobot track`` writes ``trial.npz``; a folder holding one
works too) or, with ``--store DIR``, run keys of a store (``reproduce`` and ``learn`` write one):
``KEY`` or ``KEY:first`` is a run's first trial, ``KEY:last`` its last.
"""

from __future__ import annotations

import argparse
import os

from interrobot.commands._common import parse_size, prepare_out_file, size_type
from interrobot.control import TrialLog
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import InvalidParameterError
from interrobot.render import check_trials, comparison_frame, render_comparison
from interrobot.robots import load_robot
from interrobot.storage import read_record

EXAMPLES = """examples:
  interrobot track youbot --star 2 --out results/track
  interrobot render youbot results/track/trial.npz
  interrobot render youbot --store results/reproduce/store youbot_star2_scratch_n5_lwpr_seed0 \\
      --compare youbot_star2_transfer-pa_from-pincher_d16_src15_n5_lwpr_seed0 --png
  interrobot render youbot --store results/learn KEY:first --compare KEY:last --layout ghost
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``render`` subcommand to ``subparsers`` (of ``argparse``)."""
    p = subparsers.add_parser(
        "render",
        help="video (MP4/GIF) of a trial or a comparison of trials",
        description=(
            "Replay trial logs in MuJoCo's renderer (headless: EGL, else OSMesa) and write an "
            "MP4: the arm, the desired star (grey), the end-effector path and the time and error "
            "in an overlay, in real time by default. Several logs are shown side by side, or "
            "with --layout ghost as translucent arms in one scene."
        ),
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("robot", help="robot that made the logs (see 'interrobot robots')")
    p.add_argument(
        "log", help="trial .npz file (or a folder with trial.npz); with --store: a run key"
    )
    p.add_argument(
        "--store", help="a run store folder: LOG and --compare are run keys (KEY[:first|:last])"
    )
    p.add_argument(
        "--compare", nargs="+", default=[], metavar="LOG", help="further logs to compare with"
    )
    p.add_argument(
        "--labels", nargs="+", metavar="LABEL", help="one label per log (default: from the logs)"
    )
    p.add_argument(
        "--layout", choices=["side", "ghost"], default="side", help="comparison layout (side)"
    )
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (default 30)")
    p.add_argument(
        "--size",
        default="640x480",
        type=size_type,
        help="WIDTHxHEIGHT of one panel in pixels (default 640x480)",
    )
    p.add_argument(
        "--camera",
        help="camera of the model, or 'auto' to frame the logged star (default: the model's "
        "'stars' camera, else auto)",
    )
    p.add_argument(
        "--speed", type=float, default=1.0, help="trial seconds per video second (default 1)"
    )
    p.add_argument("--gif", action="store_true", help="write a GIF too")
    p.add_argument("--png", action="store_true", help="write the last frame as a PNG too")
    p.add_argument("--out", help="output .mp4 (default: beside the log, or in STORE/videos)")
    p.set_defaults(func=run)
    return p


def load_log(ref: str, store_root: str | None):
    """(label, TrialLog) of a log reference: a file, a folder with trial.npz, or a run key."""

    if store_root is None:
        path = os.path.join(ref, "trial.npz") if os.path.isdir(ref) else ref
        if not os.path.isfile(path):
            raise InvalidParameterError(f"trial log {ref!r} does not exist (a .npz file)")
        log = TrialLog.load(path)  # a file that is not a trial log: CorruptFileError
        name = os.path.basename(os.path.dirname(os.path.abspath(path)))
        return name, log

    key, _, which = ref.partition(":")
    which = which or "first"
    if which not in ("first", "last"):
        raise InvalidParameterError(f"a run key ends in :first or :last, got {ref!r}")
    result = os.path.join(store_root, "runs", key + ".json")
    if not os.path.isdir(os.path.join(store_root, "runs")):
        raise InvalidParameterError(f"{store_root!r} is not a run store (no runs/ folder)")
    if not os.path.isfile(result):
        runs = sorted(f[:-5] for f in os.listdir(os.path.join(store_root, "runs")))
        raise InvalidParameterError(
            f"store {store_root!r} has no finished run {key!r}; its runs are "
            f"{', '.join(runs) or 'none'}"
        )
    store = Store(store_root)
    spec = RunSpec(**read_record(result)["spec"])
    log = store.first_log(spec) if which == "first" else store.last_log(spec)
    n = spec.n_trials if which == "last" else 1
    return f"{spec.init}, trial {n}", log


def run(args: argparse.Namespace) -> int:
    """Render the logs of ``args`` (see :func:`add_parser`); returns the exit status."""

    size = parse_size(args.size)
    refs = [args.log, *args.compare]
    if args.store is not None and not os.path.isdir(args.store):
        raise InvalidParameterError(f"--store {args.store!r} is not a folder")
    loaded = [load_log(r, args.store) for r in refs]
    if args.labels is not None and len(args.labels) != len(refs):
        raise InvalidParameterError(
            f"--labels gives {len(args.labels)} labels for {len(refs)} logs"
        )
    labels = args.labels or _unique([label for label, _ in loaded])
    trials = dict(zip(labels, (log for _, log in loaded), strict=True))
    robot = load_robot(args.robot)
    check_trials(trials, robot)  # another robot's log is refused before anything is written
    out = args.out or _default_out(args, refs)
    if not out.lower().endswith(".mp4"):
        raise InvalidParameterError(f"--out must end in .mp4, got {out!r}")
    prepare_out_file(out)
    common = dict(layout=args.layout, size=size, camera=args.camera)
    info = render_comparison(trials, robot, out, fps=args.fps, speed=args.speed, **common)
    written = [info.path]
    if args.gif:
        gif = render_comparison(
            trials, robot, out[:-4] + ".gif", fps=args.fps, speed=args.speed, **common
        )
        written.append(gif.path)
    if args.png:
        written.append(comparison_frame(trials, robot, out[:-4] + ".png", **common))
    print(
        f"{info.n_frames} frames of {info.size[0]}x{info.size[1]} at {info.fps:g} fps "
        f"({info.backend}, {info.wall_time:.1f} s) -> {', '.join(written)}"
    )
    return 0


def _unique(labels: list[str]) -> list[str]:
    """Labels made distinct by a number where two logs would share one."""
    if len(set(labels)) == len(labels):
        return labels
    return [f"{label} ({i + 1})" for i, label in enumerate(labels)]


def _default_out(args: argparse.Namespace, refs: list[str]) -> str:
    if args.store is not None:
        name = "_vs_".join(r.replace(":", "-") for r in refs)[:180]
        return os.path.join(args.store, "videos", name + ".mp4")
    ref = refs[0]
    base = os.path.join(ref, "trial") if os.path.isdir(ref) else os.path.splitext(ref)[0]
    return base + ("_comparison" if len(refs) > 1 else "") + ".mp4"
