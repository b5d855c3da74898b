"""E5: latent-dimension sweep, pincher → youbot, Star 2, PCA + PA (section V-B)."""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.claims import claim
from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.analysis.figures import latent_sweep_figure, latent_sweep_rows
from interrobot.analysis.groups import find_group, fmt_trials, trials_per_seed
from interrobot.storage import write_csv


def claims(groups, exp: Experiment) -> list[dict]:
    """Latent dimensions below ``low_below`` barely transfer; the largest d suffices."""
    (source, target), star, init = exp.pairs[0], exp.stars[0], exp.inits[-1]
    best_d, low_below = max(exp.latent_dims), exp.options["low_below"]

    def cell(d):
        return find_group(groups, target, star, init, source=source, d=d)

    best = cell(best_d)
    low = [g for d in exp.latent_dims if d < low_below and (g := cell(d)) is not None]
    if best is None or not low:
        return []
    t_best = trials_per_seed(groups, best).mean()
    t_low = np.mean([trials_per_seed(groups, g).mean() for g in low])
    e_best = best.errors[:, 0].mean()
    e_low = np.mean([g.errors[:, 0].mean() for g in low])
    return [
        claim(
            f"Latent dimensions below {low_below} barely transfer; d = {best_d} suffices",
            f"d < {low_below} barely transfers",
            f"d ≤ {max(g.latent_dim for g in low)}: {t_low:.1f} trials, first error "
            f"{e_low * 1e3:.1f} mm; d = {best_d}: {t_best:.1f} trials, {e_best * 1e3:.1f} mm",
            "reproduced" if t_low > t_best or e_low > e_best else "not reproduced",
        )
    ]


def report(ctx, exp: Experiment):
    """The sweep's table (CSV and Markdown) and figure."""

    rows = latent_sweep_rows(ctx.groups, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_latent_dim.csv"), rows)
    fig = latent_sweep_figure(ctx.groups, exp, rows, ctx.out)
    md = [
        "| d | trials to converge | first-trial error [mm] | map held-out nMSE |",
        "|---|---|---|---|",
    ]
    for r in rows:
        trials = fmt_trials(r["trials_mean"], r["trials_sd"], r["not_converged"], r["seeds"])
        md.append(
            f"| {r['latent_dim']} | {trials} | {r['first_error_mm']:.2f}"
            + (f" ± {r['first_error_sd_mm']:.2f}" if r["seeds"] > 1 else "")
            + f" | {r['map_heldout_nmse']:.3f} |"
        )
    return [*md, "", f"![{exp.name}]({ctx.name(fig)})", ""], rows


EXPERIMENTS.add(
    "E5",
    Experiment(
        name="E5",
        title="latent dimension sweep, pincher -> youbot, Star 2, PCA+PA",
        pairs=(("pincher", "youbot"),),
        stars=("2",),
        inits=("scratch", "transfer-pa"),
        latent_dims=(2, 4, 6, 8, 10, 12, 14, 16),
        claim="Section V-B: d < 10 barely transfers any useful knowledge; d = 16 suffices",
        claims=claims,
        report=report,
        in_sensitivity=False,
        options={"low_below": 10},
    ),
)
