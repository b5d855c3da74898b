"""An experiment over a user's own arm (a robot card): the E1 grid with the card as target.

``interrobot reproduce --target CARD [--source ROBOT]`` runs it: scratch, random and
transfer-<map> initialisations of the card's arm on both its stars, the source's experience
mapped by each map, with the standard report (trials to converge, training time, learning curves)
and one claim: does transfer save training time on this arm?
"""

from __future__ import annotations

from interrobot.analysis.claims import claim, fmt_pct, helps, saving_per_seed
from interrobot.analysis.experiment import Experiment
from interrobot.engine.spec import BASELINE
from interrobot.robots import get_spec, load_robot
from interrobot.transfer.base import resolve_latent_dim

__all__ = ["card_experiment"]


def _claims(groups, exp: Experiment) -> list[dict]:
    (source, target), = exp.pairs
    out = []
    for init in exp.inits:
        if init == BASELINE:
            continue
        s = saving_per_seed(groups, target, init, exp.stars, source=source)
        if s is None:
            continue
        verdict = "reproduced" if helps(s) else "not reproduced"
        out.append(
            claim(
                f"{init} saves training time on the card's arm (source {source})",
                "Table II (the paper's arms: 59-63 % with transfer)",
                fmt_pct(s),
                verdict,
            )
        )
    return out


def card_experiment(
    target: str,
    source: str = "youbot",
    *,
    stars: tuple[str, ...] = ("1", "2"),
    maps: tuple[str, ...] = ("pa",),
    latent_dim: int = 16,
) -> Experiment:
    """The grid of ``reproduce --target CARD``.

    Args:
        target: A robot card's path (or a registry name).
        source: The robot whose experience is transferred.
        stars: Star numbers.
        maps: Transfer maps (``transfer-<map>`` initialisations).
        latent_dim: Latent dimension d, at most 4 × the smaller robot's DoF.
    """

    spec = get_spec(target)
    d = resolve_latent_dim(latent_dim, 4 * load_robot(source).n_dof, 4 * load_robot(target).n_dof)
    return Experiment(
        name=f"OWN-{spec.name}",
        title=f"{source} -> {spec.name}: scratch, random and transfer on the card's stars, d = {d}",
        pairs=((source, target),),
        stars=tuple(stars),
        inits=(BASELINE, "random", *(f"transfer-{m}" for m in maps)),
        latent_dims=(d,),
        claim="does the paper's transfer save training time on your own arm?",
        claims=_claims,
    )
