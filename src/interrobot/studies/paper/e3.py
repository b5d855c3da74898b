"""E3: youbot ↔ planar2 in 2-D, 0.5 s half-rays, d = 5 (Fig. 8)."""

from __future__ import annotations

from interrobot.analysis.claims import claim, fmt_pct, helps, saving_per_seed
from interrobot.analysis.experiment import EXPERIMENTS, Experiment


def claims(groups, exp: Experiment) -> list[dict]:
    """Little gain for the big arm from the 2-link arm, a gain the other way."""
    init = exp.inits[-1]
    (small, big), _ = exp.pairs
    to_big = saving_per_seed(groups, big, init, exp.stars, planar=True, source=small)
    to_small = saving_per_seed(groups, small, init, exp.stars, planar=True, source=big)
    if to_big is None or to_small is None:
        return []
    ok = helps(to_small) and to_small.mean() > to_big.mean()
    return [
        claim(
            "In 2-D, little gain for the youbot from the 2-link arm, a gain the other way",
            "Fig. 8",
            f"to {big} {fmt_pct(to_big)}, to {small} {fmt_pct(to_small)}",
            "reproduced" if ok else "not reproduced",
        )
    ]


EXPERIMENTS.add(
    "E3",
    Experiment(
        name="E3",
        title="youbot <-> planar2 in 2-D, 0.5 s half-rays, d = 5",
        pairs=(("planar2", "youbot"), ("youbot", "planar2")),
        stars=("1", "2"),
        inits=("scratch", "random", "transfer-pa"),
        latent_dims=(5,),
        planar=True,
        claim="Fig. 8: little gain for the youbot, a gain for the 2-link arm",
        claims=claims,
    ),
)
