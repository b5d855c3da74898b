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
from interrobot.learners.lgp import LocalGPR, default_lgp
from interrobot.learners.lwpr import LWPR, default_lwpr
from interrobot.learners.rff import ISSGPR, RFFRegressor, default_issgpr

LEARNERS.add(
    "lwpr",
    LearnerEntry(
        default_lwpr, "LWPR", "learner.npz", "LWPR, the paper's learner, Table I settings", LWPR
    ),
)
LEARNERS.add(
    "issgpr",
    LearnerEntry(
        default_issgpr,
        "I-SSGPR",
        "learner.npz",
        "incremental sparse spectrum GP (Gijsberts & Metta 2013), ML-II on the first batch",
        ISSGPR,
    ),
)
# The name 0.1.0 used for the random-feature learner, which I-SSGPR now is.
LEARNERS.add("rff", LEARNERS.get("issgpr"))
LEARNERS.add(
    "lgp",
    LearnerEntry(
        default_lgp,
        "LGP",
        "learner.npz",
        "local GP regression (Nguyen-Tuong et al. 2009)",
        LocalGPR,
    ),
)

__all__ = [
    "LEARNERS",
    "LWPR",
    "Learner",
    "LearnerEntry",
    "ISSGPR",
    "LocalGPR",
    "RFFRegressor",
    "make_learner",
    "norm_in_for",
    "save_learner",
]
