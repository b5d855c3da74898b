"""Initialisations of the target's learner before online learning, and their registry.

An initialisation gets the store, the run's spec and a fresh learner; it trains the learner
offline (or not) and returns the learner to learn online with, the babbling time the target
spent for it (counted in training time) and statistics for the run record.

- ``scratch``: an empty learner (the paper's "uninitialized");
- ``random``: trained on the target's own motor babbling;
- ``transfer-<map>`` for every registered map (:data:`interrobot.transfer.MAPS`): trained on a
  source robot's scratch experience of the same star, mapped into the target's domain by the map
  fitted on correspondences.

A new initialisation is a ``prepare`` function plus one ``INITS.add`` line.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from interrobot.learning import pretrain
from interrobot.registry import Registry

if TYPE_CHECKING:
    from interrobot.experiments.runs import RunSpec
    from interrobot.experiments.store import Store

#: Shared pieces an initialisation may need before its runs (the runner makes them first).
TARGET_BABBLING = "target-babbling"
SOURCE_BABBLING = "source-babbling"
SOURCE_SCRATCH = "source-scratch"


@dataclass
class Prepared:
    """What an initialisation hands to online learning.

    learner: The learner to learn online with (the one given, or a wrapper around it).
    babbling_time: Robot time the target spent collecting data for it [s].
    stats: Extra fields for the run record (map errors, sample counts, ...).
    """

    learner: Any
    babbling_time: float = 0.0
    stats: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Initialisation:
    """A registered initialisation.

    prepare: ``(store, spec, learner) -> Prepared``.
    label: Name in figures and tables.
    needs_source: Runs take a source robot and a latent dimension (transfer).
    needs: Shared pieces of :data:`TARGET_BABBLING`, :data:`SOURCE_BABBLING`,
        :data:`SOURCE_SCRATCH` the runner computes before these runs.
    seeded: Whether runs differ by seed (``scratch`` is deterministic: one run serves all).
    map: The transfer map it uses (``transfer-<map>``), else None.
    description: One line for ``--help``.
    """

    prepare: Callable[[Store, RunSpec, Any], Prepared]
    label: str
    needs_source: bool = False
    needs: tuple[str, ...] = ()
    seeded: bool = True
    map: str | None = None
    description: str = ""


def _scratch(store: Store, spec: RunSpec, learner) -> Prepared:
    return Prepared(learner)


def _random(store: Store, spec: RunSpec, learner) -> Prepared:
    data = store.babbling(spec.target, spec.seed, spec.planar)
    pretrain(learner, data.X, data.tau)
    return Prepared(learner, data.duration)


def _transfer(store: Store, spec: RunSpec, learner) -> Prepared:
    X, tau, stats = transferred_samples(store, spec)
    pretrain(learner, X, tau)
    return Prepared(learner, store.babbling(spec.target, spec.seed, spec.planar).duration, stats)


def _transfer_init(name: str) -> Initialisation | None:
    """``transfer-<map>`` for every registered map."""
    from interrobot.transfer import MAPS

    prefix = "transfer-"
    if not name.startswith(prefix) or name[len(prefix) :] not in MAPS.names():
        return None
    map_name = name[len(prefix) :]
    entry = MAPS.get(map_name)
    return Initialisation(
        _transfer,
        f"transfer-{entry.label}",
        needs_source=True,
        needs=(TARGET_BABBLING, SOURCE_BABBLING, SOURCE_SCRATCH),
        map=map_name,
        description=f"the source's experience mapped by {entry.description}",
    )


def _transfer_names() -> list[str]:
    from interrobot.transfer import MAPS

    return [f"transfer-{m}" for m in MAPS.names()]


INITS: Registry[Initialisation] = Registry(
    "initialisation", fallback=_transfer_init, derived_names=_transfer_names
)
INITS.add("scratch", Initialisation(_scratch, "scratch", seeded=False, description="empty learner"))
INITS.add(
    "random",
    Initialisation(
        _random, "random", needs=(TARGET_BABBLING,), description="the target's own motor babbling"
    ),
)


def make_map(spec: RunSpec):
    """A fresh, unfitted instance of the map of a transfer run."""
    from interrobot.transfer import MAPS

    return MAPS.get(INITS.get(spec.init).map).factory(spec.latent_dim, spec.seed)


def transferred_samples(store: Store, spec: RunSpec) -> tuple[np.ndarray, np.ndarray, dict]:
    """The source's scratch experience mapped into the target's domain, and the map's stats."""
    from interrobot.robots import load_robot
    from interrobot.transfer.base import resolve_latent_dim

    # Check d against both domains (4·DoF columns each) before any robot is simulated.
    resolve_latent_dim(
        spec.latent_dim, 4 * load_robot(spec.source).n_dof, 4 * load_robot(spec.target).n_dof
    )
    source_scratch = spec.source_scratch()
    Xs_exp, tau_s = store.experience(source_scratch)
    per_trial = len(Xs_exp) // source_scratch.n_trials
    m = per_trial * spec.n_source_trials
    experience = np.hstack([Xs_exp[:m], tau_s[:m]])
    bs = store.babbling(spec.source, spec.seed, spec.planar)
    bt = store.babbling(spec.target, spec.seed, spec.planar)
    Xs, Xt = bs.full(), bt.full()
    heldout = heldout_map_error(spec, Xs, Xt, bt.session)
    fmap = make_map(spec).fit(Xs, Xt)
    mapped = fmap.transform(experience)
    n_tgt = Xt.shape[1] // 4  # x = (q, q̇, q̈, τ)
    stats = {
        "map_heldout_nmse": heldout,
        "n_transferred": int(m),
        "n_correspondences": len(Xs),
        "source_dof": Xs.shape[1] // 4,
    }
    if hasattr(fmap, "n_clusters_"):
        stats["lpa_n_clusters"] = int(fmap.n_clusters_)
    return mapped[:, : 3 * n_tgt], mapped[:, 3 * n_tgt :], stats


def heldout_split(session: np.ndarray) -> np.ndarray:
    """Held-out correspondences: the last sixth of each babbling session (two of its twelve
    lines); True marks a held-out row."""
    test = np.zeros(len(session), dtype=bool)
    for s in np.unique(session):
        idx = np.flatnonzero(session == s)
        test[idx[-len(idx) // 6 :]] = True
    return test


def heldout_map_error(spec: RunSpec, Xs: np.ndarray, Xt: np.ndarray, session: np.ndarray) -> float:
    """Normalised MSE of the run's map on held-out correspondences, fitted on the rest."""
    from interrobot.transfer import normalised_mse

    test = heldout_split(session)
    fmap = make_map(spec).fit(Xs[~test], Xt[~test])
    return float(np.mean(normalised_mse(Xt[test], fmap.transform(Xs[test]))))
