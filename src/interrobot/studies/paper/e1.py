"""E1: youbot ↔ pincher, both stars, four initialisations, d = 16 (Figs. 4-5, Table II), and E4:
the first trial and the transferred joints (Fig. 6), drawn from E1's runs."""

from __future__ import annotations

import numpy as np

from interrobot.analysis.claims import claim, fmt_pct, helps, record_values, saving_per_seed
from interrobot.analysis.experiment import EXPERIMENTS, FIGURE_ONLY, Experiment
from interrobot.analysis.figures import first_trial_figures, first_trial_video
from interrobot.analysis.groups import find_group, trials_per_seed
from interrobot.analysis.report import standard_sections
from interrobot.exceptions import RenderBackendError

#: The paper's Table II: trials to converge (Star 1, Star 2), total time [s], saving [%].
PAPER_TABLE_II = {
    "pincher": {
        "scratch": ((12, 9), 176.4, None),
        "random": ((12, 4), 148.4, 15.8),
        "transfer": ((3, 4), 72.8, 58.7),
    },
    "youbot": {
        "scratch": ((9, 20), 243.6, None),
        "random": ((6, 20), 232.4, 4.6),
        "transfer": ((4, 5), 89.6, 63.2),
    },
}


def claims(groups, exp: Experiment) -> list[dict]:
    return [
        *_scratch_learns(groups, exp),
        *_lighter_learns_faster(groups, exp),
        *_transfer_saves(groups, exp),
        *_linear_suffices(groups, exp),
        *_first_trial_lower(groups, exp),
        *_first_trial_safer(groups, exp),
    ]


def _transfer_inits(exp: Experiment) -> list[str]:
    return [i for i in exp.inits if i.startswith("transfer-")]


def _scratch_learns(groups, exp):
    ok, parts, robots, stars = True, [], [], set()
    for target in exp.targets():
        for star in exp.stars:
            g = find_group(groups, target, star, "scratch")
            if g is None:
                continue
            e = g.errors[0]
            parts.append(f"{target} S{star}: {e[0] * 1e3:.1f} → {e[-1] * 1e3:.2f} mm")
            ok &= e[-1] < 0.5 * e[0]
            robots += [target] if target not in robots else []
            stars.add(star)
    if not parts:
        return []
    # Claim only what the numbers cover: the robots and stars the grid ran (--quick: one robot).
    who = {1: f"The {robots[0]} learns", 2: "Both robots learn"}.get(
        len(robots), f"All {len(robots)} robots learn"
    )
    what = "each star" if len(stars) > 1 else f"Star {stars.pop()}"
    return [
        claim(
            f"{who} {what} from scratch (error falls over trials)",
            "errors decrease (Figs. 4-5)",
            "; ".join(parts),
            "reproduced" if ok else "not reproduced",
        )
    ]


def _lighter_learns_faster(groups, exp):
    light, heavy = exp.options["lighter"]
    per = {}
    for robot in (light, heavy):
        per[robot] = [
            trials_per_seed(groups, g)[0]
            for s in exp.stars
            if (g := find_group(groups, robot, s, "scratch")) is not None
        ]
    if not (per[light] and per[heavy]):
        return []
    paper = " vs ".join(f"{r} {PAPER_TABLE_II[r]['scratch'][0]}" for r in (light, heavy))
    measured = " vs ".join(f"{r} {tuple(int(t) for t in per[r])}" for r in (light, heavy))
    return [
        claim(
            f"The lighter {light} converges in fewer scratch trials than the {heavy}",
            paper,
            measured,
            "reproduced" if sum(per[light]) < sum(per[heavy]) else "not reproduced",
        )
    ]


def _transfer_saves(groups, exp):
    out = []
    d = exp.latent_dims[0]
    for target in exp.targets():
        paper_t = PAPER_TABLE_II[target]["transfer"][2]
        paper_r = PAPER_TABLE_II[target]["random"][2]
        best = None
        for init in _transfer_inits(exp):
            s = saving_per_seed(groups, target, init, exp.stars, source=exp.source_of(target), d=d)
            if s is not None and (best is None or s.mean() > best[1].mean()):
                best = (init, s)
        if best is None:
            continue
        if best[1].mean() >= paper_t - 20:
            verdict = "reproduced"
        else:
            verdict = "partly" if helps(best[1]) else "not reproduced"
        out.append(
            claim(
                f"Transfer saves training time of the {target}",
                f"{paper_t} %",
                f"{fmt_pct(best[1])} ({best[0]})",
                verdict,
            )
        )
        r = saving_per_seed(groups, target, "random", exp.stars)
        if r is not None:
            better = helps(best[1]) and r.mean() < best[1].mean()
            out.append(
                claim(
                    f"Random initialisation helps the {target} less than transfer (which helps)",
                    f"random {paper_r} % vs transfer {paper_t} %",
                    f"random {fmt_pct(r)} vs transfer {fmt_pct(best[1])}",
                    "reproduced" if better else "not reproduced",
                )
            )
    return out


def _trials_of(groups, exp, init) -> list[float]:
    d = exp.latent_dims[0]
    return [
        t
        for s in exp.stars
        for tg in exp.targets()
        if (g := find_group(groups, tg, s, init, source=exp.source_of(tg), d=d)) is not None
        for t in trials_per_seed(groups, g)
    ]


def _linear_suffices(groups, exp):
    linear, local = exp.options["linear_vs_local"]
    pa, lpa = _trials_of(groups, exp, linear), _trials_of(groups, exp, local)
    if not (pa and lpa):
        return []
    diff = float(np.mean(pa) - np.mean(lpa))
    ks = record_values(groups, local, "lpa_n_clusters")
    if ks == [1]:  # LPA with one cluster is PA: the runs compare PA with itself
        verdict = "not testable (LPA chose K = 1 in every run: it is PA there)"
    else:
        verdict = "reproduced" if abs(diff) <= 2 else "not reproduced"
    return [
        claim(
            "Linear maps suffice: PA and LPA transfer about equally well",
            "PA ≈ LPA (PA slightly better early in Star 1)",
            f"mean trials PA {np.mean(pa):.1f}, LPA {np.mean(lpa):.1f}; LPA's validated "
            f"numbers of clusters: {', '.join(map(str, ks))}",
            verdict,
        )
    ]


def _first_trial_lower(groups, exp):
    linear = exp.options["linear_vs_local"][0]
    parts, ok = [], True
    for target in exp.targets():
        for star in exp.stars:
            s = find_group(groups, target, star, "scratch")
            t = find_group(
                groups, target, star, linear, source=exp.source_of(target), d=exp.latent_dims[0]
            )
            if s is None or t is None:
                continue
            e_s, e_t = s.errors[0, 0], t.errors[:, 0].mean()
            parts.append(f"{target} S{star}: {e_s * 1e3:.1f} → {e_t * 1e3:.1f} mm")
            ok &= e_t < e_s
    if not parts:
        return []
    return [
        claim(
            "Transfer starts online learning from a lower error than scratch",
            "Figs. 4-5 (first trials)",
            "first-trial error scratch → transfer-PA: " + "; ".join(parts),
            "reproduced" if ok else "not reproduced",
        )
    ]


def _first_trial_safer(groups, exp):
    target, star = exp.options["figure6"]
    linear = exp.options["linear_vs_local"][0]
    r = find_group(groups, target, star, "random")
    t = find_group(groups, target, star, linear, source=exp.source_of(target), d=exp.latent_dims[0])
    if r is None or t is None:
        return []
    er, et = r.errors[:, 0].mean(), t.errors[:, 0].mean()
    return [
        claim(
            f"Transfer makes the {target}'s first Star {star} trial safer than random init",
            "Fig. 6a",
            f"first-trial error random {er * 1e3:.1f} mm, transfer-PA {et * 1e3:.1f} mm",
            "reproduced" if et < er else "not reproduced",
        )
    ]


def report(ctx, exp: Experiment):
    """Table II, the per-star table and learning curves, then Fig. 6 (E4)."""

    lines, summary = standard_sections(ctx, exp)
    target, star = exp.options["figure6"]
    figs = first_trial_figures(ctx.store, ctx.groups, exp, target, star, ctx.out)
    if figs:
        lines += ["### E4: first trial and transferred joints (Fig. 6)", ""]
        lines += [f"![{ctx.name(f)}]({ctx.name(f)})" for f in figs]
        lines.append("")
        lines += _first_trial_video(ctx, exp, target, star)
    return lines, summary


def _first_trial_video(ctx, exp: Experiment, target: str, star: str) -> list[str]:
    """Fig. 6a as a video beside its PNG, linked from one frame; where nothing renders (no
    headless OpenGL or MP4 encoder) the report says so instead."""

    try:
        made = first_trial_video(ctx.store, ctx.groups, exp, target, star, ctx.out)
    except RenderBackendError as e:
        return [f"No video of the first trials: {e}", ""]
    if made is None:
        return []
    video, frame = (ctx.name(p) for p in made)
    return [
        f"The first trials as a video (scratch and each initialisation side by side; click "
        f"the frame): [![{target} Star {star}, first trials]({frame})]({video})",
        "",
    ]


EXPERIMENTS.add(
    "E1",
    Experiment(
        name="E1",
        title="youbot <-> pincher, Star 1 and 2, four initialisations, d = 16",
        pairs=(("pincher", "youbot"), ("youbot", "pincher")),
        stars=("1", "2"),
        inits=("scratch", "random", "transfer-pa", "transfer-lpa"),
        latent_dims=(16,),
        claim=(
            "Figs. 4-5, Table II: transfer saves 63.2 % of the youbot's training time and "
            "58.7 % of the pincher's; random initialisation 4.6 % and 15.8 %"
        ),
        quick_pairs=(("pincher", "youbot"),),
        paper_table=PAPER_TABLE_II,
        claims=claims,
        report=report,
        options={
            "lighter": ("pincher", "youbot"),
            "linear_vs_local": ("transfer-pa", "transfer-lpa"),
            "figure6": ("youbot", "2"),
        },
    ),
)
FIGURE_ONLY["E4"] = "E1"
