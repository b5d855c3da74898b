"""E6: transfer methods beyond the paper against the paper's transfer, judged by the
threshold-free measures of docs/protocol.md (time to accuracy, excess error) and the robust
convergence rule beside the strict one. E6 runs on E1's pairs (youbot ↔ pincher, d = 16), E6b on
E2's (youbot ↔ arm3, d = 7). The methods' settings were chosen on seeds 0-4
(interrobot select-transfer); the report's numbers are meant for seeds 5-9."""

from __future__ import annotations

import os

import numpy as np

from interrobot.analysis.claims import claim
from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.analysis.groups import find_group
from interrobot.analysis.metrics import (
    REPORTED_LEVELS,
    achieved_fraction,
    excess_error_saving,
    floor_time,
    level_grid,
    time_to_accuracy,
    training_time_saving,
)
from interrobot.analysis.tables import cell
from interrobot.diagnostics import heldout_group_nmse
from interrobot.engine.inits import INITS
from interrobot.engine.spec import SEEDED_OPTIONS
from interrobot.exceptions import InvalidParameterError
from interrobot.learning import BABBLE_LINES
from interrobot.plotting import plot_time_to_accuracy
from interrobot.storage import write_csv
from interrobot.transfer import MAPS

#: The issue's goal: time ratio, excess-error and robust-time savings, trial-30 tolerance.
GOAL = {"ratio": 0.5, "excess": 0.5, "robust": 0.5, "final": 1.05}


def _cells(groups, exp: Experiment, target: str, init: str):
    """(the init's cells, scratch cells) over the experiment's stars, or None."""

    cells = [cell(groups, exp, target, s, init) for s in exp.stars]
    scratch = [find_group(groups, target, s, "scratch", exp.planar) for s in exp.stars]
    if any(c is None for c in cells + scratch):
        return None
    return cells, scratch


def _by_seed(g) -> dict:
    return dict(zip((r["spec"]["seed"] for r in g.records), g.errors, strict=True))


def _shared(g) -> bool:
    """A deterministic scratch cell (no seeded run option): its one run serves every seed."""
    return len(g.records) == 1 and not any(
        k in SEEDED_OPTIONS for k, _ in g.records[0]["spec"].get("options", ())
    )


def summary(groups, exp: Experiment, target: str, init: str) -> dict | None:
    """Per seed: time-to-accuracy ratios at the reported levels, the achieved fractions there
    (round 4), excess-error saving, strict and robust training-time savings, and each star's
    trial-30 error beside scratch's. The scratch run of the same seed is the reference (one
    deterministic scratch run serves every seed when the runs have no start jitter)."""
    found = _cells(groups, exp, target, init)
    if found is None:
        return None
    cells, scratch = found
    T, B = cells[0].trial_length, cells[0].babbling_time
    floor = floor_time([T] * len(cells))
    # Stars paired by seed: a partial grid may lack a star's run, or hold them in another order.
    by_seed = [_by_seed(g) for g in cells]
    ref = [{None: g.errors[0]} if _shared(g) else _by_seed(g) for g in scratch]
    rows = []
    for seed in sorted(set.intersection(*(set(d) for d in by_seed))):
        if not all(None in d or seed in d for d in ref):
            continue  # its scratch run is not there yet
        e = [d[seed] for d in by_seed]
        s_err = [d.get(None, d.get(seed)) for d in ref]
        t = time_to_accuracy(e, s_err, T, B, REPORTED_LEVELS).time
        t_s = time_to_accuracy(s_err, s_err, T, 0.0, REPORTED_LEVELS).time
        rows.append(
            {
                "ratio": t / t_s,
                "fraction": achieved_fraction(t, t_s, floor),
                "t_scratch": t_s,
                "excess": excess_error_saving(e, s_err),
                "strict": training_time_saving(e, s_err, T, B, "strict")["saving"],
                "robust": training_time_saving(e, s_err, T, B, "median3")["saving"],
                "e30": np.array([a[-1] for a in e]),
                "e30_scratch": np.array([b[-1] for b in s_err]),
            }
        )
    if not rows:
        return None
    col = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return {
        "seeds": len(rows),
        "ratio_mean": col["ratio"].mean(axis=0),
        "ratio_worst": col["ratio"].max(axis=0),
        "final_worst": float(np.max(col["e30"] / col["e30_scratch"])),
        **col,
    }


#: The initialisations every E6 experiment may hold beside its candidates (the physics prior
#: without transfer, round 5's reference, is one: it carries nothing from another robot).
BASELINES = ("scratch", "random", "transfer-pa", "rbd-prior")


def candidates(groups, exp: Experiment, measure=summary) -> dict[str, list[dict]]:
    """Each candidate of ``exp`` (an initialisation other than the baselines) with finished runs
    for every target: its ``measure(groups, exp, target, init)`` per target."""
    out = {}
    for init in exp.inits:
        if init not in BASELINES:
            ms = [measure(groups, exp, t, init) for t in exp.targets()]
            if all(m is not None for m in ms):
                out[init] = ms
    return out


def meets_goal(s: dict) -> bool:
    return bool(
        np.all(s["ratio_mean"] <= GOAL["ratio"])
        and s["excess"].mean() >= GOAL["excess"]
        and s["robust"].mean() >= GOAL["robust"]
    )


def _methods(exp: Experiment) -> list[str]:
    return [i for i in exp.inits if i != "scratch"]


def _pct(a) -> str:
    a = 100 * np.atleast_1d(a)
    return f"{a.mean():.0f} ± {a.std():.0f} %"


def _ratios(r: np.ndarray) -> str:
    return " / ".join("∞" if not np.isfinite(x) else f"{x:.2f}" for x in r)


def _by_level(prefix: str, values) -> dict:
    return {f"{prefix}{c:g}": float(v) for c, v in zip(REPORTED_LEVELS, values, strict=True)}


def table(groups, exp: Experiment) -> tuple[list[dict], list[str]]:
    head = "/".join(f"{c:g}" for c in REPORTED_LEVELS)
    md = [
        f"| target | init | time ratio at {head} × plateau (mean; worst seed) | excess-error "
        "saving | saving, robust rule | saving, strict rule | worst trial 30 / scratch |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = []
    for target in dict.fromkeys(t for _, t in exp.pairs):
        for init in _methods(exp):
            s = summary(groups, exp, target, init)
            if s is None:
                continue
            rows.append(
                {
                    "target": target,
                    "init": init,
                    "seeds": s["seeds"],
                    **_by_level("ratio_", s["ratio_mean"]),
                    **_by_level("ratio_worst_", s["ratio_worst"]),
                    "excess_saving_mean": float(s["excess"].mean()),
                    "robust_saving_mean": float(s["robust"].mean()),
                    "strict_saving_mean": float(s["strict"].mean()),
                    "final_over_scratch_worst": float(s["final_worst"]),
                    "meets_goal": meets_goal(s),
                }
            )  # fmt: skip
            md.append(
                f"| {target} | {init} | {_ratios(s['ratio_mean'])}; {_ratios(s['ratio_worst'])} "
                f"| {_pct(s['excess'])} | {_pct(s['robust'])} | {_pct(s['strict'])} | "
                f"{s['final_worst']:.2f} |"
            )
    return rows, md


def figures(groups, exp: Experiment, out: str) -> list[str]:
    """Time to accuracy per target and star: one curve per initialisation, spread over seeds."""

    paths = []
    for target in dict.fromkeys(t for _, t in exp.pairs):
        for k, star in enumerate(exp.stars):
            curves, levels = {}, None
            for init in exp.inits:
                found = _cells(groups, exp, target, init)
                if found is None:
                    continue
                cells, scratch = found
                s_err = [scratch[k].errors[0]]
                levels = level_grid(s_err) if levels is None else levels
                B = cells[k].babbling_time
                curves[init] = np.array(
                    [time_to_accuracy([e], s_err, cells[k].trial_length, B, levels).time
                     for e in cells[k].errors]
                )  # fmt: skip
            if not curves:
                continue
            path = os.path.join(out, f"{exp.name}_{target}_star{star}_time_to_accuracy.png")
            title = f"{exp.name}: {target}, Star {star} (babbling counted on each star here)"
            plot_time_to_accuracy(levels, curves, path, title=title)
            paths.append(path)
    return paths


def diagnosis(ctx, exp: Experiment) -> tuple[list[dict], list[str]]:
    """Why transfer helps or not: each map's held-out correspondence error by variable group
    (q, q̇, q̈, τ; mean over the seeds of the grid), fitted on the babbling lines its
    initialisations use (all, or the first k of each star), and how many receptive fields the
    learner ends with after each initialisation against scratch (trial 30, mean over outputs)."""

    settings = [INITS.get(i).settings() for i in exp.inits if INITS.get(i).needs_source]
    maps = sorted({(t.map, t.babble_lines or BABBLE_LINES) for t in settings})
    rows = []
    md = ["| target ← source | map | babbling lines per star | q | q̇ | q̈ | τ | all |",
          "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for source, target in exp.pairs:
        seeds = sorted({r["spec"]["seed"] for g in ctx.groups.values() if g.target == target
                        and g.init != "scratch" for r in g.records})  # fmt: skip
        if not seeds:  # a partial grid (--quick, an interrupted run) has no runs of this pair
            continue
        for name, lines in maps:
            errs = []
            for seed in seeds:
                bs = ctx.store.babbling(source, seed, exp.planar)
                bt = ctx.store.babbling(target, seed, exp.planar)
                if lines < BABBLE_LINES:
                    bs, bt = (b.first_lines(lines, BABBLE_LINES) for b in (bs, bt))
                fmap = MAPS.get(name).factory(exp.latent_dims[0], seed)
                errs.append(heldout_group_nmse(fmap, bs.full(), bt.full(), bt.session))
            mean = {k: float(np.mean([e[k] for e in errs])) for k in errs[0]}
            rows.append({"target": target, "source": source, "map": name,
                         "babble_lines": lines, **mean})  # fmt: skip
            md.append(f"| {target} ← {source} | {name} | {lines} | " + " | ".join(
                f"{mean[k]:.3f}" for k in ("q", "qd", "qdd", "tau", "all")) + " |")  # fmt: skip
    md += ["", "| target | init | receptive fields per output, trial 30 (mean over seeds) |",
           "|---|---|---|"]  # fmt: skip
    for target in dict.fromkeys(t for _, t in exp.pairs):
        for init in exp.inits:
            for g in (g for g in ctx.groups.values() if g.target == target and g.init == init):
                rf = [r["n_receptive_fields"] for r in g.records]
                n = [np.mean(v) for v in rf if v]
                if n:
                    md.append(f"| {target} | {init} (star {g.star}) | {np.mean(n):.0f} |")
    return rows, md


def report(ctx, exp: Experiment):
    rows, md = table(ctx.groups, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_methods.csv"), rows)
    figs = figures(ctx.groups, exp, ctx.out)
    lines = [
        "Time to accuracy: robot time for both stars to first reach each level (× the scratch "
        "plateau), babbling counted once, over scratch's; ≤ 0.5 at every level is the goal. "
        "Excess error: the area between the learning curve and the plateau, saving vs scratch. "
        "Robust rule: a centred running median of 3 trials must stay ≤ θ. Definitions in "
        "docs/protocol.md; " + exp.options.get("selection", "settings chosen on seeds 0-4."),
        "",
        *md,
        "",
        *(f"![{ctx.name(f)}]({ctx.name(f)})" for f in figs),
        "",
    ]
    diag_rows, diag_md = diagnosis(ctx, exp)
    write_csv(os.path.join(ctx.out, f"{exp.name}_map_error_by_group.csv"), diag_rows)
    lines += [
        f"### {exp.name}: diagnosis",
        "",
        "Held-out correspondence error of each map by variable group (normalised MSE, mean over "
        "seeds; 1 = no better than the mean), and the receptive fields each initialisation ends "
        "with:",
        "",
        *diag_md,
        "",
    ]
    return lines, rows


def claims(groups, exp: Experiment) -> list[dict]:
    out = []
    for target in dict.fromkeys(t for _, t in exp.pairs):
        sums = {i: s for i in _methods(exp) if (s := summary(groups, exp, target, i))}
        if not sums:
            continue
        best = min(sums, key=lambda i: float(np.max(sums[i]["ratio_mean"])))
        s = sums[best]
        out.append(
            claim(
                f"{exp.name}: some transfer method halves the {target}'s robot time to every "
                "level from 2× to 1.25× the plateau, saves ≥ 50 % of excess error and of "
                "training time (robust rule)",
                "goal of issue 15 (the paper: 63 % / 59 % by its strict rule)",
                f"best {best}: ratios {_ratios(s['ratio_mean'])}, excess {_pct(s['excess'])}, "
                f"robust {_pct(s['robust'])}, strict {_pct(s['strict'])}",
                "reproduced" if meets_goal(s) else "not reproduced",
            )
        )
        worst = {i: float(v["final_worst"]) for i, v in sums.items()}
        ok = [i for i, w in worst.items() if w <= GOAL["final"]]
        out.append(
            claim(
                f"{exp.name}: trial 30 of the {target} no more than 5 % above scratch's",
                "goal of issue 15",
                "; ".join(f"{i} {w:.2f}" for i, w in worst.items()),
                "reproduced" if best in ok else "not reproduced",
            )
        )
    return out


#: The candidates, compared on seeds 0-4 by the rule of docs/protocol.md (E6-select).
CANDIDATES = ("transfer-ridge", "transfer-ridge-last5", "transfer-ridge-s0.3", "transfer-pa-s0.3")
E1_PAIRS = (("pincher", "youbot"), ("youbot", "pincher"))
GOAL_CLAIM = "beyond the paper: a new robot should need half the robot time (issue 15)"


def _add(name: str, title: str, pairs, methods: tuple[str, ...], d: int, paper: str, *,
         report=report, claims=claims, diagnostics: bool = False,
         options: dict | None = None, baselines: tuple[str, ...] = ("random", "transfer-pa"),
         run_options: tuple = ()) -> None:  # fmt: skip
    """Register one experiment of this family: scratch and ``baselines`` (random and the
    paper's transfer) beside ``methods``, analysed by this module (or the given
    ``report``/``claims``, ``options`` for the analysis: ``selection``, how the settings were
    chosen), its runs with ``run_options`` (round 4: the start jitter), run by name only.
    Diagnostic initialisations (ablations, oracles) are refused unless ``diagnostics``: they are
    never candidates for a method."""

    bad = [m for m in methods if INITS.get(m).diagnostic]
    if bad and not diagnostics:
        raise InvalidParameterError(f"{name}: {', '.join(bad)} are diagnostics, not methods")
    EXPERIMENTS.add(
        name,
        Experiment(
            name=name,
            title=title,
            pairs=pairs,
            stars=("1", "2"),
            inits=("scratch", *baselines, *methods),
            latent_dims=(d,),
            claim=paper,
            claims=claims,
            report=report,
            in_sensitivity=False,
            in_default=False,
            options=options or {},
            run_options=run_options,
        ),
    )


_add("E6-select", "choosing the transfer method beyond the paper (seeds 0-4 only)", E1_PAIRS,
     (*CANDIDATES, "transfer-ridge-multi"), 16, GOAL_CLAIM)  # fmt: skip
#: Chosen on seeds 0-4 by interrobot select-transfer (E6-select); reported on seeds 5-9.
CHOSEN = ("transfer-ridge-s0.3",)
#: Round 2 (issue 15, fewer babbling lines): the chosen method with its map fitted on the first
#: k babbling lines of each star, beside it with all 12; the same rule, seeds 0-4 only
#: (``interrobot select-transfer STORE --experiment E6-select-babble``).
BABBLE_CANDIDATES = ("transfer-ridge-s0.3-b6", "transfer-ridge-s0.3-b3", "transfer-ridge-s0.3-b1",
                     "transfer-pa-s0.3-b3")  # fmt: skip
_add("E6-select-babble", "choosing how many babbling lines transfer needs (seeds 0-4 only)",
     E1_PAIRS, (*CHOSEN, *BABBLE_CANDIDATES), 16, GOAL_CLAIM)  # fmt: skip
#: Chosen on seeds 0-4 by the same rule among them (E6-select-babble); reported by E6.
BABBLE_CHOSEN = ("transfer-ridge-s0.3-b1",)
#: Round 3 (issue 15's method (c)): the transferred model kept apart, beside round 2's choice;
#: the same rule, seeds 0-4 only (``interrobot select-transfer STORE --experiment
#: E6-select-apart``).
APART_CANDIDATES = ("transfer-ridge-res", "transfer-ridge-res-b1", "transfer-ridge-conf",
                    "transfer-pa-res")  # fmt: skip
_add("E6-select-apart", "choosing a transferred model kept apart (seeds 0-4 only)", E1_PAIRS,
     (*BABBLE_CHOSEN, *APART_CANDIDATES), 16, GOAL_CLAIM)  # fmt: skip
#: Rounds 1-3's report (no start jitter: one scratch run for every seed).
_add("E6-r3", "rounds 1-3: the chosen transfer methods against the paper's, youbot <-> pincher",
     E1_PAIRS, (*CHOSEN, *BABBLE_CHOSEN), 16, GOAL_CLAIM)  # fmt: skip
_add("E6b", "transfer methods beyond the paper, youbot <-> arm3, d = 7",
     (("arm3", "youbot"), ("youbot", "arm3")), CHOSEN, 7,
     "beyond the paper: the same methods between more different arms")  # fmt: skip
