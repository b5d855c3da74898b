"""Where users meet the renders: ``learn --video`` (first and last trial) and the E4 video of
``reproduce``'s report, or the report's note where nothing renders."""

from __future__ import annotations

import json

import numpy as np
import pytest

from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.analysis.groups import group_records
from interrobot.analysis.report import ReportContext
from interrobot.cli import main
from interrobot.engine.store import Store
from interrobot.exceptions import RenderBackendError

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


def _read(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


def _backend_or_skip():
    from interrobot.render import gl_backend

    try:
        return gl_backend()
    except RenderBackendError as e:
        pytest.skip(str(e))


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """``interrobot learn planar2 --trials 5 --video 64x48``."""
    _backend_or_skip()
    out = tmp_path_factory.mktemp("learn")
    assert main(["learn", "planar2", "--trials", "5", "--video", "64x48", "--out", str(out)]) == 0
    return out


def test_learn_video_has_the_first_and_the_last_trial(learned):
    path = learned / "first_last.mp4"
    assert path.exists()
    meta, frames = _read(path)
    (record,) = [json.load(open(p)) for p in (learned / "runs").glob("*scratch*.json")]
    duration = record["trial_length"]
    assert meta["size"] == (128, 48)  # two 64x48 panels side by side
    assert abs(len(frames) - 30 * duration) <= 2  # real time at 30 fps
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 1  # it moves
    # the two panels show different trials (trial 1's path is off the star, trial 5's less so)
    left, right = frames[-1][:, :64].astype(int), frames[-1][:, 64:].astype(int)
    assert np.abs(left - right).mean() > 0.5


def test_bad_video_size_fails_before_learning(tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["learn", "planar2", "--trials", "5", "--video", "64", "--out", str(out)]) == 2
    assert "--size must be WIDTHxHEIGHT" in capsys.readouterr().err
    assert not (out / "metrics.csv").exists()


def _planar2_experiment() -> Experiment:
    return Experiment(
        name="V",
        title="video",
        pairs=(("youbot", "planar2"),),
        stars=("1",),
        inits=("scratch", "random"),
        latent_dims=(5,),
        planar=True,
        options={**EXPERIMENTS["E1"].options, "figure6": ("planar2", "1")},
    )


def test_e4_video_beside_its_png_and_linked(tmp_path, monkeypatch):
    """The report's hook renders scratch and random first trials (one-trial planar2 runs; the
    panels made small) and links the video from its frame."""
    import functools

    import interrobot.render as render
    from interrobot.engine.runner import run_grid
    from interrobot.studies.paper.e1 import _first_trial_video

    _backend_or_skip()
    exp = _planar2_experiment()
    root = tmp_path / "store"
    records = run_grid(root, exp.runs((0,), n_trials=1, n_source_trials=1), progress=False)
    small = functools.partial(render.render_first_trials, size=(64, 48))
    monkeypatch.setattr(render, "render_first_trials", small)
    ctx = ReportContext(Store(str(root)), group_records(records), str(tmp_path))
    text = "\n".join(_first_trial_video(ctx, exp, "planar2", "1"))
    assert "[![planar2 Star 1, first trials](E4_first_trial_paths_video.png)]" in text
    assert "(E4_first_trial_paths.mp4)" in text
    meta, frames = _read(tmp_path / "E4_first_trial_paths.mp4")
    assert meta["size"] == (128, 48)  # scratch and random side by side
    assert abs(len(frames) - 30 * records[0]["trial_length"]) <= 2
    left, right = frames[-1][:, :64].astype(int), frames[-1][:, 64:].astype(int)
    assert np.abs(left - right).mean() > 0.5  # two different first trials
    assert (tmp_path / "E4_first_trial_paths_video.png").stat().st_size > 500


def test_e4_video_missing_backend_is_a_note_not_a_failure(monkeypatch, tmp_path):
    import interrobot.analysis.figures as figures
    from interrobot.studies.paper.e1 import _first_trial_video

    def no_gl(*args, **kwargs):
        raise RenderBackendError("no headless OpenGL: install libegl1 or libosmesa6")

    monkeypatch.setattr(figures, "first_trial_video", no_gl)
    ctx = ReportContext(None, {}, str(tmp_path))
    lines = _first_trial_video(ctx, _planar2_experiment(), "planar2", "1")
    assert lines[0] == (
        "No video of the first trials: no headless OpenGL: install libegl1 or libosmesa6"
    )
