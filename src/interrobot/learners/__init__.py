"""Learners of inverse dynamics τ = D(q, q̇, q̈), and their registry.

A new learner is its own module plus one ``LEARNERS.add`` line below.
"""

from interrobot.learners.base import (
    LEARNERS,
    Learner,
    LearnerEntry,
    make_learner,
    norm_in_for,
    save_learner,
)
from interrobot.learners.lwpr import LWPR, default_lwpr
from interrobot.learners.rff import RFFRegressor, default_rff

LEARNERS.add(
    "lwpr",
    LearnerEntry(
        default_lwpr, "LWPR", "learner.npz", "LWPR, the paper's learner, Table I settings"
    ),
)
LEARNERS.add(
    "rff",
    LearnerEntry(default_rff, "RFF-RLS", "learner.pkl", "random Fourier features + exact RLS"),
)

__all__ = [
    "LEARNERS",
    "LWPR",
    "Learner",
    "LearnerEntry",
    "RFFRegressor",
    "make_learner",
    "norm_in_for",
    "save_learner",
]
