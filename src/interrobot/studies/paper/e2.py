"""E2: youbot ↔ arm3, both stars, d = 7 (Fig. 7)."""

from __future__ import annotations

from interrobot.analysis.claims import claim, fmt_pct, helps, saving_per_seed
from interrobot.analysis.experiment import EXPERIMENTS, Experiment


def claims(groups, exp: Experiment) -> list[dict]:
    """Transfer from the smaller arm still helps the youbot, less than the E1 source does; and
    transfer the other way helps the smaller arm."""
    out = []
    init = exp.inits[-1]
    (small, big), (_, small_target) = exp.pairs
    ref_source, ref_d = exp.options["compare_with"]
    s_small = saving_per_seed(groups, big, init, exp.stars, source=small)
    s_ref = saving_per_seed(groups, big, init, exp.stars, source=ref_source, d=ref_d)
    if s_small is not None:
        measured = f"{small} → {big} {fmt_pct(s_small)}" + (
            f", {ref_source} → {big} {fmt_pct(s_ref)}" if s_ref is not None else ""
        )
        if not helps(s_small):
            verdict = "not reproduced"
        elif s_ref is None:
            verdict = "partly"
        else:
            verdict = "reproduced" if s_small.mean() < s_ref.mean() else "partly"
        out.append(
            claim(
                f"Transfer from the 3-DoF arm still helps the {big}, less than from the "
                f"{ref_source}",
                "Fig. 7a",
                measured,
                verdict,
            )
        )
    s = saving_per_seed(groups, small_target, init, exp.stars, source=big)
    if s is not None:
        out.append(
            claim(
                f"Transfer from the {big} helps the 3-DoF arm",
                "Fig. 7b",
                fmt_pct(s),
                "reproduced" if helps(s) else "not reproduced",
            )
        )
    return out


EXPERIMENTS.add(
    "E2",
    Experiment(
        name="E2",
        title="youbot <-> arm3, Star 1 and 2, d = 7",
        pairs=(("arm3", "youbot"), ("youbot", "arm3")),
        stars=("1", "2"),
        inits=("scratch", "random", "transfer-pa"),
        latent_dims=(7,),
        claim="Fig. 7: transfer from arm3 still helps the youbot, less than from the pincher",
        claims=claims,
        options={"compare_with": ("pincher", 16)},
    ),
)
