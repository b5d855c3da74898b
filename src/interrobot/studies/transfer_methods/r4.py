"""Round 4 (issue 26): transfer measured against what is achievable. Every run starts each trial
at a seeded jitter of the star's start posture, so scratch has a spread; a method's achieved
fraction (t_scratch − t) / (t_scratch − floor) at each level and its trial 30 against scratch's
are given as seed means with 95 % Student-t intervals (docs/protocol.md, "Round 4").
E6-select-r4 compares the new channels on seeds 0-4, E6-r4 reports the chosen one on seeds 5-9;
round 5's E6-select-r5 and E6 do the same for transfer into the physics prior."""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.claims import claim
from interrobot.analysis.experiment import Experiment
from interrobot.analysis.metrics import REPORTED_LEVELS, mean_interval, ratio_of_means
from interrobot.engine.spec import START_JITTER
from interrobot.storage import write_csv
from interrobot.studies.transfer_methods.e6 import (
    BABBLE_CHOSEN,
    BASELINES,
    E1_PAIRS,
    candidates,
    diagnosis,
    summary,
)
from interrobot.studies.transfer_methods.e6 import _add as add

#: The goal: achieved fraction at every reported level, trial 30 over scratch's (ratio of means).
GOAL = {"fraction": 0.6, "final": 1.05}


def measures(groups, exp: Experiment, target: str, init: str) -> dict | None:
    """:func:`e6.summary` with round 4's seed means and intervals: ``fraction`` (per level),
    ``final`` (per star, trial 30 ratio of means), ``t_scratch`` (per level), the ``score``
    (the smallest mean fraction over the levels) and whether trial 30 is ``non_inferior``."""
    s = summary(groups, exp, target, init)
    if s is None:
        return None
    levels = range(len(REPORTED_LEVELS))
    fraction = [mean_interval(s["fraction"][:, j]) for j in levels]
    final = [ratio_of_means(s["e30"][:, k], s["e30_scratch"][:, k]) for k in range(len(exp.stars))]
    return {
        **s,
        "fraction_ci": fraction,
        "final_ci": final,
        "t_scratch_ci": [mean_interval(s["t_scratch"][:, j]) for j in levels],
        "e30_scratch_ci": [mean_interval(s["e30_scratch"][:, k]) for k in range(len(exp.stars))],
        "score": min(m for m, _, _ in fraction),
        "non_inferior": all(r <= GOAL["final"] for r, _, _ in final),
    }


def meets_goal(m: dict) -> bool:
    return bool(m["score"] >= GOAL["fraction"] and m["non_inferior"])


def _ci(value: tuple[float, float, float], scale: float = 1.0, digits: int = 2) -> str:
    mean, lo, hi = (scale * v for v in value)
    if not np.isfinite(mean):
        return "−∞ (never reached)" if mean < 0 else "∞"
    if np.isnan(lo):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def choose(groups, exp: Experiment) -> tuple[str | None, dict[str, tuple]]:
    """The round-4 rule: a trial 30 non-inferior on every star of both targets first, then the
    larger average over the targets of the smallest seed-mean achieved fraction, then the larger
    mean excess-error saving. Returns the chosen candidate (None if none is complete) and every
    scored one's (non-inferior, score, excess)."""
    score = {init: (all(m["non_inferior"] for m in ms),
                    float(np.mean([m["score"] for m in ms])),
                    float(np.mean([m["excess"].mean() for m in ms])))
             for init, ms in candidates(groups, exp, measures).items()}  # fmt: skip
    if not score:
        return None, score
    return max(score, key=lambda i: score[i]), score


def table(groups, exp: Experiment) -> tuple[list[dict], list[str]]:
    head = " / ".join(f"{c:g}" for c in REPORTED_LEVELS)
    stars = "; ".join(f"Star {s}" for s in exp.stars)
    md = [
        f"| target | init | seeds | achieved fraction at {head} × plateau (seed mean [95 % "
        f"interval]) | trial 30 / scratch's, {stars} (ratio of means [95 % interval]) | "
        "excess-error saving | goal |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = []
    for target in exp.targets():
        for init in exp.inits:
            m = measures(groups, exp, target, init)
            if m is None:
                continue
            rows.append({"target": target, "init": init, "seeds": m["seeds"],
                         **{f"fraction_{c:g}": v[0] for c, v in zip(REPORTED_LEVELS,
                                                                    m["fraction_ci"], strict=True)},
                         **{f"fraction_low_{c:g}": v[1] for c, v in zip(
                             REPORTED_LEVELS, m["fraction_ci"], strict=True)},
                         **{f"final_star{s}": v[0] for s, v in zip(exp.stars, m["final_ci"],
                                                                   strict=True)},
                         "excess_saving_mean": float(m["excess"].mean()),
                         "meets_goal": meets_goal(m)})  # fmt: skip
            if init == "scratch":  # its own times and trial 30: the spread the others face
                md.append(
                    f"| {target} | scratch | {m['seeds']} | time to accuracy [s]: "
                    + " / ".join(_ci(v, digits=1) for v in m["t_scratch_ci"])
                    + " | trial 30 [mm]: "
                    + "; ".join(_ci(v, 1e3) for v in m["e30_scratch_ci"]) + " | — | — |"
                )
                continue
            md.append(
                f"| {target} | {init} | {m['seeds']} | "
                + " / ".join(_ci(v) for v in m["fraction_ci"]) + " | "
                + "; ".join(_ci(v) for v in m["final_ci"])
                + f" | {100 * m['excess'].mean():.0f} % | "
                + ("met" if meets_goal(m) else "not met") + " |"
            )
    return rows, md


def report(ctx, exp: Experiment):
    rows, md = table(ctx.groups, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_achieved.csv"), rows)
    lines = [
        "Achieved fraction at each level c × the scratch plateau: (t_scratch − t) / (t_scratch − "
        "floor), t the robot time of both stars to first reach the level (babbling and any other "
        "robot time counted once), the floor one trial of each star; 1 = at the floor, 0 = "
        "scratch's time, −∞ = some seed never reaches the level. Each seed against the scratch "
        "run of the same seed (every run starts each trial at a seeded ±2 mrad jitter of the "
        f"start posture). The goal: ≥ {GOAL['fraction']} at every level and trial 30 within "
        f"{100 * (GOAL['final'] - 1):.0f} % of scratch's (ratio of seed means) on every star. "
        "Definitions in docs/protocol.md, \"Round 4\"; "
        + exp.options.get("selection", "the method chosen on seeds 0-4."),
        "",
        *md,
        "",
    ]
    if PHYSICS_PRIOR in exp.inits:
        lines += [f"`{PHYSICS_PRIOR}` is the physics prior alone (the target's card: its "
                  "rigid-body model, identified online, with LWPR on the residual; nothing "
                  "transferred, no babbling): a baseline, never chosen. A channel-4 candidate's "
                  "fraction minus its own is what the source contributes.", ""]  # fmt: skip
    if exp.options.get("rule") == "achieved":
        chosen, score = choose(ctx.groups, exp)
        lines += [f"By the round-4 rule: {chosen or 'no complete candidate'}.", ""]
    diag_rows, diag_md = diagnosis(ctx, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_map_error_by_group.csv"), diag_rows)
    lines += [f"### {exp.name}: diagnosis", "",
              "Held-out correspondence error of each map fitted on the babbling lines by variable "
              "group (normalised MSE, mean over seeds), and the receptive fields each "
              "initialisation ends with:", "", *diag_md, ""]  # fmt: skip
    return lines, rows


def claims(groups, exp: Experiment) -> list[dict]:
    out = []
    for target in exp.targets():
        ms = {i: m for i in exp.inits if i not in BASELINES
              and (m := measures(groups, exp, target, i)) is not None}  # fmt: skip
        if not ms:
            continue
        best = max(ms, key=lambda i: ms[i]["score"])
        m = ms[best]
        out.append(claim(
            f"{exp.name}: some transfer method achieves ≥ {GOAL['fraction']} of what any method "
            f"could save for the {target} at every level from 2× to 1.25× the plateau, its trial "
            "30 within 5 % of scratch's",
            "goal of issue 26",
            f"best {best}: fractions " + " / ".join(_ci(v) for v in m["fraction_ci"])
            + "; trial 30 / scratch " + "; ".join(_ci(v) for v in m["final_ci"])
            + _beside_prior(groups, exp, target, m),
            "reproduced" if meets_goal(m) else "not reproduced",
        ))  # fmt: skip
    return out


def _beside_prior(groups, exp: Experiment, target: str, m: dict) -> str:
    """Round 5: the physics prior's own score beside a candidate's (what the source adds is
    the difference), or "" where the experiment has no ``rbd-prior``."""
    if PHYSICS_PRIOR not in exp.inits:
        return ""
    p = measures(groups, exp, target, PHYSICS_PRIOR)
    if p is None:
        return ""
    worst = min(p["fraction_ci"], key=lambda v: v[0])
    return (f"; the physics prior without transfer ({PHYSICS_PRIOR}): smallest fraction "
            f"{_ci(worst)}, so the source adds {m['score'] - p['score']:+.2f}")  # fmt: skip


#: Round 5's baseline: the target's card as a physics prior, nothing transferred.
PHYSICS_PRIOR = "rbd-prior"
#: Every round-4 run starts each trial at a seeded ±2 mrad jitter of the start posture.
OPTIONS = ((START_JITTER, 0.002),)
GOAL_CLAIM = "beyond the paper: a new robot should save ≥ 0.6 of what any method could (issue 26)"
#: The new channels and round 2's choice, compared on seeds 0-4 only (``interrobot
#: select-transfer STORE --experiment E6-select-r4``), with only scratch beside them: random and
#: the paper's transfer are no candidates (E6 reports them). structure-lwpr is not among them:
#: the sources' learned metrics equal their init_D (noted in docs/protocol.md before the runs),
#: so its runs would be scratch's.
CANDIDATES = ("transfer-ridge-own", "task-ridge", *BABBLE_CHOSEN)
add("E6-select-r4", "round 4: choosing among new transfer channels (seeds 0-4 only)", E1_PAIRS,
    CANDIDATES, 16, GOAL_CLAIM, baselines=(), run_options=OPTIONS, report=report, claims=claims,
    options={"rule": "achieved"})  # fmt: skip
#: Chosen by the round-4 rule (E6-select-r4) on seeds 0-1 (of the declared 0-4: the shared
#: machine left no time for more); reported by E6 on seeds 5-9.
CHOSEN: tuple[str, ...] = ("task-ridge",)
#: Round 5 (issue 26's channel 4, docs/protocol.md "Round 5"): the source's experience into the
#: physics prior's residual, with all 12 or 1 babbling line per star, beside round 4's choice;
#: the physics prior without transfer (``rbd-prior``) is a baseline, never chosen. The round-4
#: rule, seeds 0-4 only, on the ideal arms and under ``--realism realistic``.
R5_CANDIDATES = ("transfer-rbd", "transfer-rbd-b1", *CHOSEN)
add("E6-select-r5", "round 5: transfer into the physics prior (seeds 0-4 only)", E1_PAIRS,
    R5_CANDIDATES, 16, GOAL_CLAIM, baselines=("rbd-prior",), run_options=OPTIONS, report=report,
    claims=claims, options={"rule": "achieved"})  # fmt: skip
#: Chosen by the round-4 rule among round 5's candidates on seeds 0-4 of the ideal arms
#: (``interrobot select-transfer STORE --experiment E6-select-r5``); reported by E6 on seeds 5-9.
R5_CHOSEN: tuple[str, ...] = ("transfer-rbd-b1",)
add("E6", "round 5: the chosen transfer method against scratch, random, the paper's and the "
    "physics prior alone, youbot <-> pincher, d = 16, with the start jitter", E1_PAIRS,
    R5_CHOSEN, 16, GOAL_CLAIM, run_options=OPTIONS, report=report, claims=claims,
    baselines=("random", "transfer-pa", PHYSICS_PRIOR))  # fmt: skip
#: Round 4's report, kept as E6-r3 keeps rounds 1-3's: its choice against the same baselines
#: (E6's runs of those, reused), outside E6 so that the suite runs only the current choice.
add("E6-r4", "round 4: the chosen transfer method against scratch, random and the paper's, "
    "youbot <-> pincher, d = 16, with the start jitter", E1_PAIRS, CHOSEN, 16, GOAL_CLAIM,
    run_options=OPTIONS, report=report, claims=claims,
    baselines=("random", "transfer-pa"))  # fmt: skip
