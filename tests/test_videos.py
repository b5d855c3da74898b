"""Where users meet the renders: ``learn --video`` (first and last trial); the E4 video of
``reproduce``'s report is the paper study's (tests/studies/paper/test_e4_video.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from interrobot.cli import main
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
