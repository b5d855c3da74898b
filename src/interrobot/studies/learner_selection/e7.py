"""E7: learners × initialisations on E1's pairs (issue 12): does the paper's finding — transfer
speeds up learning — hold beyond LWPR, and which learner should a user pick?

Every registered learner of the comparison (``learners``) learns youbot ↔ pincher, both stars,
from scratch, from random babbling, from the paper's transfer (PCA + PA, d = 16) and from the
transfer method issue 15 chose (E6-select), with its
registered default hyper-parameters. Trials to converge are judged against the same learner's
scratch plateau (θ = 1.1 × median of its last 5 scratch trials, docs/protocol.md, "Metrics") and, to
compare learners, against LWPR's θ; the errors themselves are absolute.
"""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.claims import claim, fmt_pct
from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.analysis.groups import (
    Group,
    convergence,
    fmt_pm,
    fmt_trials,
    mean_trials,
    scratch_group,
    trials_per_seed,
)
from interrobot.analysis.metrics import (
    convergence_threshold,
    saving,
    training_time,
    trials_to_converge,
)
from interrobot.analysis.tables import cell
from interrobot.engine.inits import INITS
from interrobot.engine.spec import PAPER_LEARNER
from interrobot.learners import LEARNERS
from interrobot.plotting import plain_log_ticks, save_figure
from interrobot.storage import write_csv
from interrobot.studies.transfer_methods.e6 import CHOSEN as TRANSFER_CHOSEN


def _cells(groups, exp: Experiment):
    """(learner, target, star, init, group) of every cell the grid ran, in table order."""
    for learner in exp.learners:
        for target in exp.targets():
            for star in exp.stars:
                for init in exp.inits:
                    g = cell(groups, exp, target, star, init, learner)
                    if g is not None:
                        yield learner, target, star, init, g


def _wall_per_trial(g: Group) -> float:
    """Mean wall time of one online trial [s] over the cell's runs (the records' own times)."""
    return float(np.mean([t["wall_time"] for r in g.records for t in r["trials"]]))


def _row(groups, exp: Experiment, learner, target, star, init, g: Group) -> dict:
    n = len(g.records)
    own = scratch_group(groups, target, star, exp.planar, learner)
    paper = scratch_group(groups, target, star, exp.planar, PAPER_LEARNER)
    theta_paper = convergence_threshold(paper.errors[0])
    m, sd, n_fail = mean_trials(convergence(g, own), g.n_trials)
    mp, sdp, n_failp = mean_trials([trials_to_converge(e, theta_paper) for e in g.errors],
                                   g.n_trials)  # fmt: skip
    e = g.errors * 1e3
    summed = e.sum(axis=1)
    return {
        "learner": learner,
        "target": target,
        "star": star,
        "init": init,
        "seeds": n,
        "trials_mean": m,
        "trials_sd": sd,
        "not_converged": n_fail,
        "trials_to_lwpr_theta_mean": mp,
        "trials_to_lwpr_theta_sd": sdp,
        "not_reaching_lwpr_theta": n_failp,
        "summed_error_mm_mean": float(summed.mean()),
        "summed_error_mm_sd": float(summed.std()),
        "first_error_mm": float(e[:, 0].mean()),
        "first_error_sd_mm": float(e[:, 0].std()),
        "final_error_mm": float(e[:, -1].mean()),
        "final_error_sd_mm": float(e[:, -1].std()),
        "wall_per_trial_s": _wall_per_trial(g),
        "trial_length_s": g.trial_length,
        "init_wall_time_s": float(np.mean([r["init_wall_time"] for r in g.records])),
        "_md": [
            LEARNERS.get(learner).label,
            target,
            star,
            _label(init),
            fmt_trials(m, sd, n_fail, n),
            fmt_trials(mp, sdp, n_failp, n),
            fmt_pm(summed, n),
            fmt_pm(e[:, 0], n),
            fmt_pm(e[:, -1], n),
            f"{_wall_per_trial(g):.2f}",
            f"{float(np.mean([r['init_wall_time'] for r in g.records])):.1f}",
        ],
    }


def _label(init: str) -> str:
    return INITS.get(init).label


def _savings(groups, exp: Experiment) -> list[str]:
    """Training time saving vs the same learner's scratch over both stars (Table II's rule)."""
    lines = [
        "| learner | target | init | total time [s] | saving vs the learner's scratch |",
        "|---|---|---|---|---|",
    ]
    for learner in exp.learners:
        for target in exp.targets():
            scratch_time = None
            for init in exp.inits:
                cells = [cell(groups, exp, target, s, init, learner) for s in exp.stars]
                if any(c is None for c in cells):
                    continue
                times = training_time([trials_per_seed(groups, c) for c in cells],
                                      cells[0].trial_length, cells[0].babbling_time)  # fmt: skip
                if init == "scratch":
                    scratch_time = times.mean()
                    sav = "–"
                else:
                    sav = "–" if scratch_time is None else fmt_pct(saving(times, scratch_time))
                lines.append(
                    f"| {LEARNERS.get(learner).label} | {target} | {_label(init)} | "
                    f"{times.mean():.1f} ± {times.std():.1f} | {sav} |"
                )
    return lines


def learning_figure(groups, exp: Experiment, out: str) -> str | None:
    """Learning curves per learner (colour) and initialisation (line style), one panel per
    (target, star) the grid ran (mean over seeds)."""
    import matplotlib.pyplot as plt  # pyplot picks a backend: loaded when a figure is drawn


    panels = [
        (t, s)
        for t in exp.targets()
        for s in exp.stars
        if any(cell(groups, exp, t, s, "scratch", lr) for lr in exp.learners)
    ]
    if not panels:
        return None
    styles = ["-", ":", "--", "-."]
    colours = plt.get_cmap("tab10" if len(exp.learners) <= 10 else "tab20").colors
    ncol = min(2, len(panels))
    nrow = (len(panels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.2 * ncol, 4.4 * nrow), squeeze=False,
                             layout="constrained")  # fmt: skip
    legend = {}
    for ax, (target, star) in zip(axes.flat, panels, strict=False):
        for i, learner in enumerate(exp.learners):
            for j, init in enumerate(exp.inits):
                g = cell(groups, exp, target, star, init, learner)
                if g is None:
                    continue
                e = g.errors * 1e3
                label = f"{LEARNERS.get(learner).label}, {_label(init)}"
                (line,) = ax.plot(np.arange(1, e.shape[1] + 1), e.mean(axis=0),
                                  color=colours[i % len(colours)], ls=styles[j % len(styles)],
                                  lw=1.5)  # fmt: skip
                legend.setdefault(label, line)
        ax.set_yscale("log")
        plain_log_ticks(ax.yaxis)
        ax.set_xlabel("trial")
        ax.set_ylabel("end-effector RMS error [mm]")
        ax.set_title(f"{target}, Star {star}")
        ax.grid(alpha=0.3, which="both")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    # One legend for all panels, below them: with many cells it would cover a panel's curves.
    fig.legend(list(legend.values()), list(legend), loc="outside lower center", fontsize=7,
               ncol=2 if len(legend) > 8 else 3)  # fmt: skip
    fig.suptitle(f"{exp.name}: learners × initialisations (mean over seeds)")
    path = os.path.join(out, f"{exp.name}_learning.png")
    save_figure(fig, path)
    return path


def report(ctx, exp: Experiment):
    """Per learner: trials to converge, summed error, first and final error, time per trial;
    the savings; the learning curves."""
    rows = [_row(ctx.groups, exp, *c) for c in _cells(ctx.groups, exp)]
    md = [r.pop("_md") for r in rows]
    write_csv(os.path.join(ctx.out, f"{exp.name}_learners.csv"), rows)
    lines = [
        "Hyper-parameters: each learner's registered defaults (LWPR: the paper's Table I; "
        "I-SSGPR and LGP: chosen by E7-select on arm3, seeds 0-4, docs/protocol.md). "
        "Trials to converge: against the learner's own scratch θ, and "
        "against LWPR's θ (the same bar for every learner); summed error: Σ over trials of the "
        "trial's RMS error; s/trial: wall time of one online trial; init: offline "
        "pre-training (babbling or transfer and the fit) [s].",
        "",
        "| learner | target | star | init | trials (own θ) | trials (LWPR's θ) | summed error "
        "[mm] | trial 1 [mm] | trial 30 [mm] | s/trial | init [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *("| " + " | ".join(c) + " |" for c in md),
        "",
        "Training time (trials to converge × trial length per star, plus babbling):",
        "",
        *_savings(ctx.groups, exp),
        "",
    ]
    fig = learning_figure(ctx.groups, exp, ctx.out)
    if fig:
        lines += [f"![{ctx.name(fig)}]({ctx.name(fig)})", ""]
    return lines, rows


def claims(groups, exp: Experiment) -> list[dict]:
    return [*_not_worse_than_lwpr(groups, exp), *_transfer_helps_first_trial(groups, exp)]


def _not_worse_than_lwpr(groups, exp: Experiment) -> list[dict]:
    """Every (target, star, init) cell where a new learner's mean trial-30 error exceeds
    LWPR's in the same cell."""
    new = [lr for lr in exp.learners if lr != PAPER_LEARNER]
    worse, n_cmp = {lr: [] for lr in new}, {lr: 0 for lr in new}
    for learner, target, star, init, g in _cells(groups, exp):
        if learner == PAPER_LEARNER:
            continue
        ref = cell(groups, exp, target, star, init, PAPER_LEARNER)
        if ref is None:
            continue
        n_cmp[learner] += 1
        e, e_ref = g.errors[:, -1].mean(), ref.errors[:, -1].mean()
        if e > e_ref:
            worse[learner].append(
                f"{target} S{star} {_label(init)} ({e * 1e3:.2f} vs {e_ref * 1e3:.2f} mm)"
            )
    if not any(n_cmp.values()):
        return []
    parts = [
        f"{LEARNERS.get(lr).label} worse on {len(w)} of {n_cmp[lr]} cells"
        + (": " + "; ".join(w) if w else "")
        for lr, w in worse.items()
    ]
    return [
        claim(
            "No new learner is worse than LWPR on the trial-30 error of every robot and star",
            "issue 12 (not in the paper)",
            "; ".join(parts),
            "reproduced" if not any(worse.values()) else "not reproduced",
        )
    ]


def _transfer_helps_first_trial(groups, exp: Experiment) -> list[dict]:
    """Transfer (the experiment's transfer initialisation) starts each learner lower than its
    own scratch run, on every robot and star."""
    transfer = next((i for i in exp.inits if i.startswith("transfer-")), None)
    if transfer is None:
        return []
    parts, ok, n = [], True, 0
    for learner in exp.learners:
        cells = []
        for target in exp.targets():
            for star in exp.stars:
                s = cell(groups, exp, target, star, "scratch", learner)
                t = cell(groups, exp, target, star, transfer, learner)
                if s is None or t is None:
                    continue
                e_s, e_t = s.errors[0, 0], t.errors[:, 0].mean()
                n += 1
                ok &= e_t < e_s
                mark = "" if e_t < e_s else " (not lower)"
                cells.append(f"{target} S{star} {e_s * 1e3:.1f} → {e_t * 1e3:.1f}{mark}")
        if cells:
            parts.append(f"{LEARNERS.get(learner).label}: " + ", ".join(cells))
        else:
            parts.append(f"{LEARNERS.get(learner).label}: no transfer runs in the grid")
    if not n:
        return []
    return [
        claim(
            "Transfer helps each learner's first trial (lower than its scratch first trial)",
            "Figs. 4-5 for LWPR; issue 12 for the others",
            "first-trial error scratch → transfer [mm]: " + "; ".join(parts),
            "reproduced" if ok else "not reproduced",
        )
    ]


def selection(groups, exp: Experiment) -> list[dict]:
    """The selection rule of docs/protocol.md (E7-select): per learner family (the name before
    ``:``), the candidate with the smallest mean summed 30-trial error over the grid's cells
    (each target, star and initialisation; a seeded cell averaged over its seeds). A candidate
    missing a cell is not eligible; a tie goes to the family's registered default, else to the
    candidate listed first."""
    rows = []
    for learner in exp.learners:
        cells = [(t, s, i) for t in exp.targets() for s in exp.stars for i in exp.inits]
        sums = [cell(groups, exp, t, s, i, learner) for t, s, i in cells]
        complete = all(g is not None for g in sums)
        score = float(np.mean([g.errors.sum(axis=1).mean() * 1e3 for g in sums])) if complete \
            else float("inf")  # fmt: skip
        rows.append({"learner": learner, "family": learner.split(":")[0], "score_mm": score,
                     "cells": sum(g is not None for g in sums), "of": len(cells)})  # fmt: skip
    for family in dict.fromkeys(r["family"] for r in rows):
        mine = [r for r in rows if r["family"] == family]
        # sorted() is stable and the default is listed first: a tie keeps the default.
        best = sorted(mine, key=lambda r: (r["score_mm"], r["learner"] != family))[0]
        for r in mine:
            r["chosen"] = r is best and np.isfinite(r["score_mm"])
    return rows


def _chosen_mark(row: dict) -> str:
    if row["learner"] == PAPER_LEARNER:
        return "Table I"
    return "**yes**" if row["chosen"] else ""


def select_report(ctx, exp: Experiment):
    """E7-select: the candidates' table, the chosen setting per family, and E7's own tables."""
    rows = selection(ctx.groups, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_selection.csv"), rows)
    lines = [
        "Selection rule (docs/protocol.md, declared before the runs): per learner, the setting "
        "with the smallest mean summed error of the 30 trials over the cells below (a seeded "
        "cell: mean over its seeds, 0-4). These cases (target arm3) are not among E7's "
        "reported ones. LWPR is not tuned (the paper's Table I): its row is for comparison.",
        "",
        "| candidate | mean summed error [mm] | cells | chosen |",
        "|---|---|---|---|",
        *(f"| `{r['learner']}` | {r['score_mm']:.1f} | {r['cells']}/{r['of']} | "
          f"{_chosen_mark(r)} |" for r in rows),  # fmt: skip
        "",
    ]
    more, table = report(ctx, exp)
    return lines + more, {"selection": rows, "cells": table}


EXPERIMENTS.add(
    "E7",
    Experiment(
        name="E7",
        title="learners × initialisations: youbot <-> pincher, Star 1 and 2, d = 16",
        pairs=(("pincher", "youbot"), ("youbot", "pincher")),
        stars=("1", "2"),
        # The paper's transfer and the method issue 15 chose (E6-select, seeds 0-4).
        inits=("scratch", "random", "transfer-pa", *TRANSFER_CHOSEN),
        latent_dims=(16,),
        claim="(beyond the paper) the paper's findings are for LWPR only; its conclusion asks "
        "whether they hold for other learners",
        claims=claims,
        report=report,
        in_sensitivity=False,  # its cells are per learner; the sensitivity table is LWPR's
        in_default=False,  # beyond the paper, and 3x the paper's grid: run by name
        learners=("lwpr", "issgpr", "lgp"),
    ),
)

#: Hyper-parameter candidates of the learners beyond LWPR (LWPR keeps the paper's Table I), each
#: family's default before the selection first. Every setting a candidate differs in from any
#: default, before or after the selection, is spelt out: a variant is relative to the current
#: default, and a run's key names the variant, not every setting.
SELECT_LEARNERS = (
    "lwpr",
    "issgpr:n_features=100",
    "issgpr:n_features=200",
    "issgpr:length_scale=0.5,min_length_scale=0.5,n_features=100",
    "issgpr:length_scale=0.5,min_length_scale=0.5,n_features=200",
    "lgp:max_local=100,w_gen=0.5",
    "lgp:length_scale=0.5,max_local=100,min_length_scale=0.5,w_gen=0.5",
    "lgp:length_scale=0.3,max_local=100,min_length_scale=0.3,w_gen=0.5",
    "lgp:length_scale=0.5,max_local=100,min_length_scale=0.5,w_gen=0.7",
    # Round 2, added after round 1's arm3 scratch runs left every LGP candidate 2-12x above
    # LWPR's trial-30 error: more samples per local model, or more (narrower) local models.
    "lgp:max_local=300,w_gen=0.5",
    "lgp:max_local=100,w_gen=0.9",
    "lgp:max_local=300,w_gen=0.9",
)
EXPERIMENTS.add(
    "E7-select",
    Experiment(
        name="E7-select",
        title="choosing the learners' hyper-parameters: arm3 <- youbot, Star 1 and 2, d = 7",
        pairs=(("youbot", "arm3"),),
        stars=("1", "2"),
        inits=("scratch", "transfer-pa"),
        latent_dims=(7,),
        claim="(beyond the paper) settings are chosen on cases E7 does not report",
        claims=claims,
        report=select_report,
        in_sensitivity=False,
        in_default=False,
        learners=SELECT_LEARNERS,
    ),
)

#: Issue 12's diagnosis of pre-training (docs/protocol.md, "GP learners after pre-training"):
#: the current defaults, spelt out (E7-select's records carry these names) ...
PRETRAIN_DEFAULTS = ("issgpr:n_features=200", "lgp:max_local=300,w_gen=0.9")
#: ... and the candidates, declared before their runs. ``optimize=False``: the pre-training
#: batch is learned with the from-scratch hyper-parameters (no likelihood fit);
#: ``keep_first_batch=False`` (LGP): the batch fits the hyper-parameters but no local model
#: keeps its samples. Both off would be the scratch run.
PRETRAIN_LEARNERS = (
    "issgpr:n_features=200,optimize=False",
    "lgp:max_local=300,optimize=False,w_gen=0.9",
    "lgp:keep_first_batch=False,max_local=300,w_gen=0.9",
)


def pretrain_choice(table: dict, seeds: tuple[int, ...] = (0, 1, 2, 3, 4)) -> dict:
    """The rule of docs/protocol.md ("GP learners after pre-training") on E7-select's cells.

    Args:
        table: (learner, target, star, init) -> {seed: (n_trials,) errors}.
        seeds: The selection seeds a pre-trained cell must have, every one.

    Returns:
        family -> (chosen learner or None, {candidate: score [the table's units]}): per family
        (the name before ``:``), among ``PRETRAIN_DEFAULTS`` and ``PRETRAIN_LEARNERS``, the
        smallest mean over the pre-trained cells (every init but scratch, each target and star)
        of the seeds' mean summed error; a candidate missing a cell or a seed scores inf; a tie
        keeps the default.
    """
    cells = sorted({(t, s, i) for (_, t, s, i) in table if i != "scratch"})
    out = {}
    for family in dict.fromkeys(c.split(":")[0] for c in PRETRAIN_DEFAULTS):
        names = [c for c in PRETRAIN_DEFAULTS + PRETRAIN_LEARNERS if c.split(":")[0] == family]
        scores = {}
        for name in names:
            runs = [table.get((name, *c), {}) for c in cells]
            ok = cells and all(set(seeds) <= set(r) for r in runs)
            scores[name] = (
                float(np.mean([np.mean([np.sum(r[k]) for k in seeds]) for r in runs]))
                if ok
                else float("inf")
            )
        # min() keeps the first of equal scores: the default is listed first.
        best = min(names, key=lambda n: scores[n])
        out[family] = (best if np.isfinite(scores[best]) else None, scores)
    return out
