"""The E4 video of ``reproduce``'s report (the paper study's E1 hook), or the report's note
where nothing renders."""

from __future__ import annotations

import functools

import numpy as np

from interrobot.analysis import figures
from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.analysis.groups import group_records
from interrobot.analysis.report import ReportContext
from interrobot.engine.runner import run_grid
from interrobot.engine.store import Store
from interrobot.exceptions import RenderBackendError
from interrobot.studies.paper import e1

from ...test_videos import _backend_or_skip, _read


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
    _backend_or_skip()
    exp = _planar2_experiment()
    root = tmp_path / "store"
    records = run_grid(root, exp.runs((0,), n_trials=1, n_source_trials=1), progress=False)
    small = functools.partial(figures.render_first_trials, size=(64, 48))
    monkeypatch.setattr(figures, "render_first_trials", small)
    ctx = ReportContext(Store(str(root)), group_records(records), str(tmp_path))
    text = "\n".join(e1._first_trial_video(ctx, exp, "planar2", "1"))
    assert "[![planar2 Star 1, first trials](E4_first_trial_paths_video.png)]" in text
    assert "(E4_first_trial_paths.mp4)" in text
    meta, frames = _read(tmp_path / "E4_first_trial_paths.mp4")
    assert meta["size"] == (128, 48)  # scratch and random side by side
    assert abs(len(frames) - 30 * records[0]["trial_length"]) <= 2
    left, right = frames[-1][:, :64].astype(int), frames[-1][:, 64:].astype(int)
    assert np.abs(left - right).mean() > 0.5  # two different first trials
    assert (tmp_path / "E4_first_trial_paths_video.png").stat().st_size > 500


def test_e4_video_missing_backend_is_a_note_not_a_failure(monkeypatch, tmp_path):
    def no_gl(*args, **kwargs):
        raise RenderBackendError("no headless OpenGL: install libegl1 or libosmesa6")

    monkeypatch.setattr(e1, "first_trial_video", no_gl)
    ctx = ReportContext(None, {}, str(tmp_path))
    lines = e1._first_trial_video(ctx, _planar2_experiment(), "planar2", "1")
    assert lines[0] == (
        "No video of the first trials: no headless OpenGL: install libegl1 or libosmesa6"
    )
