"""The tiny transfer case the transfer tests share: planar2 (in the plane) as the target of the
youbot, 5 trials of 5 source trials, d = 5."""

from __future__ import annotations

from interrobot.engine.store import Store

SMALL = dict(target="planar2", star="1", seed=0, source="youbot", latent_dim=5, n_trials=5,
             n_source_trials=5, planar=True)  # fmt: skip


def with_small_experience(store: Store) -> Store:
    """The source's "scratch experience" replaced by 50 of its babbling samples (10 per source
    trial): the maps and their fits are the real ones, without a scratch run to wait for."""
    d = store.babbling("youbot", 0, True)
    store.experience = lambda spec: (d.X[:50], d.tau[:50])
    return store
