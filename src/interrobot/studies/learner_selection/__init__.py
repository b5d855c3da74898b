"""Learner selection beyond the paper (issue 12): E7-select (hyper-parameters, seeds 0-4), E7
(LWPR, I-SSGPR and LGP on the paper's pairs) and the GP pre-training study.

Builds on :mod:`interrobot.studies.transfer_methods` (E7 compares the transfer method chosen
there): delete both together."""

from interrobot.studies.learner_selection import (  # noqa: E402
    calibration,
    e7,  # noqa: F401  (registration)
    gp_pretraining,
)

#: The study's commands (``interrobot gp-pretraining``, ``interrobot learner-calibration``).
COMMANDS = (gp_pretraining, calibration)
