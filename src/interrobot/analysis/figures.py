"""The report's figures, over what an experiment declares: learning curves per star (Figs. 4, 5,
7, 8), the latent-dimension sweep (E5) and the first-trial comparison (Fig. 6)."""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.experiment import Experiment
from interrobot.analysis.groups import (
    Groups,
    convergence,
    find_group,
    mean_trials,
    scratch_group,
)
from interrobot.analysis.metrics import convergence_threshold
from interrobot.analysis.tables import label, robot_label, targets
from interrobot.engine.inits import INITS, transferred_samples
from interrobot.engine.spec import BASELINE, RunSpec
from interrobot.engine.store import Store
from interrobot.plotting import (
    LINE_STYLES,
    MARKERS,
    plain_log_ticks,
    plot_first_trials,
    plot_transferred_joints,
    save_figure,
)
from interrobot.render import render_first_trials
from interrobot.robots import load_robot


def learning_curve_figures(groups: Groups, experiment: Experiment, out: str) -> list[str]:
    """One figure per star: a panel per target, a curve per initialisation (mean, min-max)."""
    import matplotlib.pyplot as plt  # pyplot picks a backend: loaded when a figure is drawn

    paths = []
    tgts = targets(groups, experiment)
    for star in experiment.stars:
        fig, axes = plt.subplots(1, len(tgts), figsize=(6 * len(tgts), 4.2), squeeze=False)
        for ax, target in zip(axes[0], tgts, strict=True):
            _learning_panel(ax, groups, experiment, target, star)
        n = max((len(g.records) for g in groups.values() if g.target in tgts), default=0)
        spread = "mean and min-max over seeds" if n > 1 else "one seed"
        fig.suptitle(f"{experiment.name}: Star {star} ({spread})")
        path = os.path.join(out, f"{experiment.name}_star{star}_learning.png")
        save_figure(fig, path)
        paths.append(path)
    return paths


def _learning_panel(ax, groups: Groups, experiment: Experiment, target: str, star: str) -> None:
    theta = convergence_threshold(scratch_group(groups, target, star, experiment.planar).errors[0])
    cells = [
        g
        for k, g in groups.items()
        if k[0] == target
        and k[1] == star
        and k[5] == experiment.planar
        and g.init in experiment.inits
        and (g.latent_dim is None or g.latent_dim in experiment.latent_dims)
    ]
    order = sorted(cells, key=lambda g: (experiment.inits.index(g.init), g.latent_dim or 0))
    for i, g in enumerate(order):
        e = g.errors * 1e3
        trials = np.arange(1, e.shape[1] + 1)
        name = label(g.init)
        if g.source:
            sweep = len(experiment.latent_dims) > 1
            name += f" from {g.source}" + (f" (d={g.latent_dim})" if sweep else "")
        # Line style and markers differ too: curves that coincide (PA and LPA with one
        # cluster) stay visible.
        ax.plot(trials, e.mean(axis=0), color=f"C{i}", lw=1.6, label=name,
                ls=LINE_STYLES[i % len(LINE_STYLES)], marker=MARKERS[i % len(MARKERS)],
                markevery=(i % 3, 3), ms=4)  # fmt: skip
        if e.shape[0] > 1:
            ax.fill_between(trials, e.min(axis=0), e.max(axis=0), color=f"C{i}", alpha=0.18)
    ax.axhline(theta * 1e3, color="k", ls=":", lw=1, label="threshold θ")
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel("trial")
    ax.set_ylabel("end-effector RMS error [mm]")
    ax.set_title(f"transfer to {robot_label(target)}" + (" (2-D)" if experiment.planar else ""))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.18), ncol=2,
              frameon=False)  # below the axes: never over the curves  # fmt: skip


def latent_sweep_rows(groups: Groups, experiment: Experiment) -> list[dict]:
    """Trials to converge, first-trial error and map error per latent dimension of a sweep."""
    source, target = experiment.pairs[0]
    star, init = experiment.stars[0], experiment.inits[-1]
    scratch = scratch_group(groups, target, star, experiment.planar)
    rows = []
    for d in experiment.latent_dims:
        g = find_group(groups, target, star, init, experiment.planar, source, d)
        if g is None:
            continue
        m, sd, n_fail = mean_trials(convergence(g, scratch), g.n_trials)
        rows.append(
            {
                "latent_dim": d,
                "seeds": len(g.records),
                "trials_mean": m,
                "trials_sd": sd,
                "not_converged": n_fail,
                "first_error_mm": float(g.errors[:, 0].mean() * 1e3),
                "first_error_sd_mm": float(g.errors[:, 0].std() * 1e3),
                "map_heldout_nmse": float(np.mean([r["map_heldout_nmse"] for r in g.records])),
            }
        )
    return rows


def latent_sweep_figure(groups: Groups, experiment: Experiment, rows: list[dict], out: str) -> str:
    """Trials to converge and first-trial error against d, beside scratch."""
    import matplotlib.pyplot as plt  # pyplot picks a backend: loaded when a figure is drawn


    source, target = experiment.pairs[0]
    star = experiment.stars[0]
    scratch = scratch_group(groups, target, star, experiment.planar)
    s_conv = convergence(scratch, scratch)[0]
    panels = (
        ("trials_mean", "trials_sd", "trials to converge",
         s_conv if s_conv is not None else scratch.n_trials, "linear"),
        ("first_error_mm", "first_error_sd_mm", "first-trial error [mm]",
         scratch.errors[0, 0] * 1e3, "log"),
    )  # fmt: skip
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    ds = [r["latent_dim"] for r in rows]
    for ax, (mean, sd, ylabel, scratch_value, scale) in zip(axes, panels, strict=True):
        ax.errorbar(ds, [r[mean] for r in rows], yerr=[r[sd] for r in rows], marker="o",
                    capsize=3, label=label(experiment.inits[-1]))  # fmt: skip
        ax.axhline(scratch_value, color="k", ls=":", label="scratch")
        ax.set_xlabel("latent dimension d")
        ax.set_ylabel(ylabel)
        ax.set_yscale(scale)
        if scale == "log":
            plain_log_ticks(ax.yaxis)
        ax.legend()
    fig.suptitle(f"{experiment.name}: {source} → {target}, Star {star}")
    path = os.path.join(out, f"{experiment.name}_latent_dim.png")
    save_figure(fig, path)
    return path


def first_trial_figures(
    store: Store, groups: Groups, experiment: Experiment, target: str, star: str, out: str
) -> list[str]:
    """Fig. 6: the first-trial paths of random vs the transfer initialisations (seed 0's runs)
    on ``target``'s ``star``, and the first joints of the source's experience mapped by the
    first transfer initialisation against the target's own (its scratch run's last trial)."""

    source = next(s for s, t in experiment.pairs if t == target)
    d = experiment.latent_dims[0]
    # Every initialisation, scratch too, as the video has it.
    logs, specs = _first_trial_logs(store, groups, experiment, target, star,
                                    list(experiment.inits))  # fmt: skip
    paths = []
    if logs:
        path = os.path.join(out, "E4_first_trial_paths.png")
        plot_first_trials(logs, path, f"{target}, Star {star}, first trial")
        paths.append(path)
    transfer_inits = [i for i in specs if INITS.get(i).needs_source]
    if transfer_inits:
        spec = specs[transfer_inits[0]]
        X_hat, _, _ = transferred_samples(store, spec)
        X_real, _ = store.experience(spec.scratch())
        n = X_hat.shape[1] // 3
        per_trial = len(X_real) // spec.scratch().n_trials
        path = os.path.join(out, "E4_transferred_joints.png")
        title = f"{source} joints mapped into the {target} domain ({label(spec.init)}, d={d})"
        plot_transferred_joints(X_real[-per_trial:, :n], X_hat[-per_trial:, :n], path, title=title)
        paths.append(path)
    return paths


def _first_trial_logs(store: Store, groups: Groups, experiment: Experiment, target: str,
                      star: str, inits: list[str]) -> tuple[dict, dict]:  # fmt: skip
    """Label -> first-trial log and init -> RunSpec of seed 0's run (the first record) of each
    of ``inits`` on ``target``'s ``star`` (transfer: from the experiment's source, first d)."""

    source = next(s for s, t in experiment.pairs if t == target)
    d = experiment.latent_dims[0]
    logs, specs = {}, {}
    for init in inits:
        transfer = INITS.get(init).needs_source
        g = find_group(groups, target, star, init, experiment.planar,
                       source if transfer else None, d if transfer else None)  # fmt: skip
        if g is None:
            continue
        spec = RunSpec(**g.records[0]["spec"])
        specs[init] = spec
        # scratch has no seed (one run); the others name theirs, as Fig. 6 always has
        name = label(init) if init == BASELINE else f"{label(init)} (seed {spec.seed})"
        logs[name] = store.first_log(spec)
    return logs, specs


def first_trial_video(
    store: Store, groups: Groups, experiment: Experiment, target: str, star: str, out: str
) -> tuple[str, str] | None:
    """Fig. 6a as a video: the first trials of scratch and of every other initialisation of the
    experiment on ``target``'s ``star`` side by side, ``E4_first_trial_paths.mp4`` and its last
    frame ``E4_first_trial_paths_video.png`` in ``out``; None if the grid has no such runs.

    Raises:
        RenderBackendError: No headless OpenGL or no MP4 encoder (the message says what to
            install).
    """

    logs, _ = _first_trial_logs(store, groups, experiment, target, star, list(experiment.inits))
    if len(logs) < 2:
        return None
    return render_first_trials(logs, load_robot(target), out)
