"""Transfer methods beyond the paper (issue 15): the candidate initialisations and the
ablations that diagnose the paper's transfer (``inits``), the residual learner of round 3
(``residual``), experiments E6-select*, E6-r3, E6b and E6-ablate (``e6``), round 4's
E6-select-r4 and E6-r4, round 5's E6-select-r5 and E6 (``r4``), and the selection command
(``select``)."""

# The initialisations first: the experiments name them.
from interrobot.studies.transfer_methods import inits  # noqa: F401, I001  (registration)
from interrobot.studies.transfer_methods import e6, e6_ablate, r4  # noqa: F401  (registration)
from interrobot.studies.transfer_methods import select  # noqa: E402

#: The study's commands (``interrobot select-transfer``).
COMMANDS = (select,)
