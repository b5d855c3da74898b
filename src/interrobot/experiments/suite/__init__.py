"""The paper's experiments (PROTOCOL.md section 6), one module each: its grid, its claims and its
report sections, registered in :data:`interrobot.experiments.registry.EXPERIMENTS`."""

from interrobot.experiments.suite import e1, e2, e3, e5, e6, e6_ablate, e7  # noqa: F401
