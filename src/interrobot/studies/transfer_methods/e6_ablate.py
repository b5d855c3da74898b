"""E6-ablate: which part of the paper's transferred samples limits it (issue 15's diagnosis).

On E1's pairs (youbot ↔ pincher, PA, d = 16), both stars: the paper's transfer (all 15 source
trials), its last 5 trials only, and two diagnostics on the same mapped samples — the labels
replaced by the target's true torques (an oracle: ``mj_inverse`` of the target) and q̇, q̈
replaced by the time derivatives of the mapped q (mapped torques kept) — beside scratch and the
target's own babbling. Diagnostics are not methods: nothing is selected here. The report is
E6's (time to accuracy, excess error, map error by group) after a table of trial 1, trial 30 and
the summed error.
"""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.claims import claim
from interrobot.analysis.experiment import Experiment
from interrobot.analysis.groups import fmt_pm
from interrobot.analysis.tables import cell, label
from interrobot.storage import write_csv
from interrobot.studies.transfer_methods import e6

NAME = "E6-ablate"
ABLATIONS = ("transfer-pa-last5", "ablate-true-torques", "ablate-derived-velocities")
#: The issue's throwaway script, youbot ← pincher, seed 0, Star 1 (trial 1 / trial 30 / sum, mm).
ISSUE = "issue 15 (seed 0, a script): youbot Star 1"
#: Trial 30 within this factor of scratch's counts as "no plateau above scratch" (E6's goal).
TOLERANCE = e6.GOAL["final"]


def trial_table(groups, exp: Experiment) -> tuple[list[dict], list[str]]:
    """Per target, star and init: trial 1, trial 30 and the sum of the trial errors [mm], mean
    ± s.d. over seeds, and how far the part an ablation replaced was from its replacement."""

    md = [
        "| target | star | init | trial 1 [mm] | trial 30 [mm] | sum of the trials [mm] | "
        "replaced part's nMSE |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = []
    for target in dict.fromkeys(t for _, t in exp.pairs):
        for star in exp.stars:
            for init in exp.inits:
                g = cell(groups, exp, target, star, init)
                if g is None:
                    continue
                e, n = g.errors * 1e3, len(g.records)
                rep = [
                    r["ablation_replaced_nmse"] for r in g.records if "ablation_replaced_nmse" in r
                ]
                rows.append({
                    "target": target, "star": star, "init": init, "seeds": n,
                    "trial1_mm": float(e[:, 0].mean()), "trial1_sd_mm": float(e[:, 0].std()),
                    "trial30_mm": float(e[:, -1].mean()), "trial30_sd_mm": float(e[:, -1].std()),
                    "sum_mm": float(e.sum(axis=1).mean()), "sum_sd_mm": float(e.sum(axis=1).std()),
                    "replaced_nmse": float(np.mean(rep)) if rep else None,
                })  # fmt: skip
                md.append(
                    f"| {target} | {star} | {label(init)} | {fmt_pm(e[:, 0], n)} | "
                    f"{fmt_pm(e[:, -1], n)} | {fmt_pm(e.sum(axis=1), n)} | "
                    + ("–" if not rep else f"{np.mean(rep):.2f}")
                    + " |"
                )
    return rows, md


def report(ctx, exp: Experiment):
    rows, md = trial_table(ctx.groups, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_trials.csv"), rows)
    lines = [
        "Ablations of the paper's transfer (diagnostics, not methods; nothing is selected here). "
        "Trial errors in mm, mean ± s.d. over seeds. *Replaced part's nMSE*: normalised MSE of "
        "the mapped torques against the target's true ones (true torques), or of the mapped "
        "q̇, q̈ against those derived from the mapped q (derived velocities).",
        "",
        *md,
        "",
    ]
    e6_lines, _ = e6.report(ctx, exp)
    return lines + e6_lines, rows


def _final_ratio(groups, exp, target, init) -> list[float] | None:
    """Per star: the init's trial 30 (mean over seeds) over scratch's."""
    found = e6._cells(groups, exp, target, init)
    if found is None:
        return None
    cells, scratch = found
    return [
        float(g.errors[:, -1].mean() / s.errors[0, -1]) for g, s in zip(cells, scratch, strict=True)
    ]


def _first(groups, exp, target, init) -> list[float] | None:
    """Per star: the init's trial 1 (mean over seeds) [m]."""
    found = e6._cells(groups, exp, target, init)
    return None if found is None else [float(g.errors[:, 0].mean()) for g in found[0]]


def _removes_plateau(groups, exp, target, init, what: str) -> dict | None:
    """Claim: where the paper's transfer ends > 5 % above scratch, ``init`` does not."""
    paper = _final_ratio(groups, exp, target, "transfer-pa")
    other = _final_ratio(groups, exp, target, init)
    if paper is None or other is None:
        return None
    plateau = [k for k, r in enumerate(paper) if r > TOLERANCE]
    fixed = [k for k in plateau if other[k] <= TOLERANCE]
    lower = [k for k in plateau if other[k] < paper[k]]
    if plateau and len(fixed) == len(plateau) and all(r <= TOLERANCE for r in other):
        verdict = "reproduced"
    elif plateau and len(lower) == len(plateau):
        verdict = "partly"
    else:
        verdict = "not reproduced"
    measured = (
        "; ".join(
            f"Star {s}: paper's {p:.2f}, {init} {o:.2f}"
            for s, p, o in zip(exp.stars, paper, other, strict=True)
        )
        + " (trial 30 / scratch's, mean over seeds)"
    )
    if not plateau:
        measured += "; the paper's transfer ends within 5 % of scratch on every star here"
    return claim(
        f"{exp.name}: {what} — the {target}'s trial 30 within 5 % of scratch's on every star, "
        "where the paper's transfer ends more than 5 % above it",
        ISSUE + ": trial 30 paper's 1.52, true torques 1.26, last 5 1.23, scratch 1.29 mm",
        measured,
        verdict,
    )


def claims(groups, exp: Experiment) -> list[dict]:
    out = []
    for target in dict.fromkeys(t for _, t in exp.pairs):
        for init, what in (
            ("ablate-true-torques", "labels, not states, make the plateau (true torques)"),
            ("transfer-pa-last5", "transferring only the source's last 5 trials removes it"),
        ):
            c = _removes_plateau(groups, exp, target, init, what)
            if c is not None:
                out.append(c)
        t1 = {i: _first(groups, exp, target, i)
              for i in ("scratch", "transfer-pa", "ablate-derived-velocities")}  # fmt: skip
        if any(v is None for v in t1.values()):
            continue
        # Share of the paper's first-trial gain over scratch that derived velocities keep.
        scr, paper, derived = t1["scratch"], t1["transfer-pa"], t1["ablate-derived-velocities"]
        kept = [(s - d) / (s - p) if s > p else float("nan")
                for s, p, d in zip(scr, paper, derived, strict=True)]  # fmt: skip
        out.append(
            claim(
                f"{exp.name}: with q̇ and q̈ recomputed from the mapped q, the {target}'s trial 1 "
                "keeps less than half of the paper's transfer's gain over scratch on every star",
                ISSUE + ": trial 1 scratch 18.4, paper's 5.9, derived velocities 16.7 mm",
                "; ".join(
                    f"Star {s}: scratch {a * 1e3:.1f}, paper's {b * 1e3:.1f}, derived "
                    f"{c * 1e3:.1f} mm (keeps {k:.0%})"
                    for s, a, b, c, k in zip(exp.stars, scr, paper, derived, kept, strict=True)
                ),
                "reproduced" if all(k < 0.5 for k in kept) else "not reproduced",
            )
        )
    return out


e6._add(NAME, "ablations of the paper's transfer (diagnosis), youbot <-> pincher, d = 16",
        e6.E1_PAIRS, ABLATIONS, 16, "issue 15's diagnosis: what limits the paper's transfer",
        report=report, claims=claims, diagnostics=True,
        options={"selection": "nothing is chosen here: the runs are diagnostics."})  # fmt: skip
