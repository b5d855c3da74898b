"""The report's figures say what their data say: curves that coincide stay visible, log axes
read as plain numbers, the legend sits off the data, and Fig. 6 has every initialisation's
panel (scratch too, as the video) with named axes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from interrobot.analysis import figures  # noqa: E402
from interrobot.analysis.experiment import Experiment  # noqa: E402
from interrobot.analysis.groups import group_records  # noqa: E402
from interrobot.plotting import plain_log_ticks, plot_first_trials  # noqa: E402

from .records import curve, record  # noqa: E402

EXP = Experiment(name="F", title="figures", pairs=(("pincher", "youbot"),), stars=("1",),
                 inits=("scratch", "random", "transfer-pa", "transfer-lpa"), latent_dims=(16,),
                 options={"figure6": ("youbot", "1")})  # fmt: skip


def _groups():
    recs = [record("youbot", "1", "scratch", curve(20))]
    for seed in (0, 1):
        recs.append(record("youbot", "1", "random", curve(18), seed))
        for init in ("transfer-pa", "transfer-lpa"):  # identical curves, as PA and LPA with K=1
            recs.append(record("youbot", "1", init, curve(6), seed, "pincher", 16))
    return group_records(recs)


def test_coinciding_curves_differ_in_style_and_the_legend_is_off_the_data():
    fig, ax = plt.subplots()
    figures._learning_panel(ax, _groups(), EXP, "youbot", "1")
    curves = [ln for ln in ax.get_lines() if ln.get_label() != "threshold θ"]
    assert len(curves) == 4
    styles = {(str(ln.get_linestyle()), ln.get_marker()) for ln in curves}
    assert len(styles) == 4  # before: four solid lines, PA hidden under LPA
    fig.canvas.draw()
    legend, axes = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert legend.y1 <= axes.y0  # below the axes, never over a curve
    plt.close(fig)


def test_log_ticks_are_plain_numbers():
    fig, ax = plt.subplots()
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    major, minor = ax.yaxis.get_major_formatter(), ax.yaxis.get_minor_formatter()
    assert [major(v, 0) for v in (1.0, 10.0, 0.1)] == ["1", "10", "0.1"]
    assert [minor(v, 0) for v in (20.0, 30.0, 0.5, 0.7)] == ["20", "", "0.5", ""]
    plt.close(fig)


class _Log:
    """The parts of a TrialLog the path figure reads: a circle, tracked with an offset."""

    def __init__(self, offset: float):
        t = np.linspace(0, 2 * np.pi, 50)
        self.x_d = np.stack([0.3 + 0 * t, 0.05 * np.cos(t), 0.3 + 0.05 * np.sin(t)], axis=1)
        self.x_ee = self.x_d + offset
        self.n_done = len(t) - 1


def test_first_trial_paths_name_their_axes(tmp_path):
    path = tmp_path / "paths.png"
    captured = {}
    real_close = plt.close

    def keep(fig):
        captured["fig"] = fig

    plt.close = keep  # look at the figure before it is closed
    try:
        plot_first_trials({"scratch": _Log(0.01), "random": _Log(0.005)}, path)
    finally:
        plt.close = real_close
    axes = captured["fig"].axes
    assert [a.get_xlabel() for a in axes] == ["in-plane axis 1 [mm]"] * 2
    assert [a.get_ylabel() for a in axes] == ["in-plane axis 2 [mm]"] * 2  # before: "[mm]" only
    real_close(captured["fig"])
    assert path.stat().st_size > 1000


def test_fig6_has_a_panel_for_every_initialisation_scratch_too(monkeypatch, tmp_path):
    class Store:
        def first_log(self, spec):
            return _Log(0.01)

    shown = {}
    monkeypatch.setattr(figures, "plot_first_trials",
                        lambda logs, path, title="": shown.update(logs))  # fmt: skip
    monkeypatch.setattr(figures, "plot_transferred_joints", lambda *a, **k: None)
    monkeypatch.setattr(figures, "transferred_samples",
                        lambda store, spec: (np.zeros((4, 15)),) * 3)  # fmt: skip
    monkeypatch.setattr(Store, "experience", lambda self, spec: (np.zeros((30, 15)), None),
                        raising=False)  # fmt: skip
    figures.first_trial_figures(Store(), _groups(), EXP, "youbot", "1", str(tmp_path))
    assert list(shown)[0] == "scratch"  # before: random and the transfers only
    assert len(shown) == 4
