"""Trials to converge and training time, exactly as PROTOCOL.md section 4 defines them.

The threshold θ of a (robot, star) pair is ``factor`` × the median tracking error of the last
``last`` trials of learning from scratch; the same θ judges every initialisation. A run converges
at the first trial k whose error and every later error are ≤ θ.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from interrobot.exceptions import InvalidParameterError

THRESHOLD_FACTORS = (1.05, 1.1, 1.25, 1.5)
#: The threshold is taken over this many last scratch trials.
LAST_TRIALS = 5


def convergence_threshold(
    scratch_errors: Sequence[float], factor: float = 1.1, last: int = LAST_TRIALS
) -> float:
    """θ = factor × median of the last ``last`` scratch errors [m]."""
    errors = np.asarray(scratch_errors, dtype=float)
    if factor <= 0:
        raise InvalidParameterError(f"factor must be > 0, got {factor}")
    if not 1 <= last <= len(errors):
        raise InvalidParameterError(
            f"last={last} must be between 1 and the number of scratch trials ({len(errors)})"
        )
    tail = errors[-last:]
    if not np.all(np.isfinite(tail)):
        raise InvalidParameterError(
            "the last scratch trials diverged (non-finite errors): no convergence threshold"
        )
    return float(factor * np.median(tail))


def trials_to_converge(errors: Sequence[float], threshold: float) -> int | None:
    """First trial (1-based) from which every error is ≤ threshold; None if none is.

    A diverged trial (NaN error) counts as above the threshold.
    """
    e = np.asarray(errors, dtype=float)
    ok = np.where(np.isfinite(e), e <= threshold, False)
    if len(ok) == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return int(bad[-1] + 2) if len(bad) else 1


def training_time(
    trials_by_star: Sequence[np.ndarray | float], trial_length: float, babbling_time: float = 0.0
) -> np.ndarray:
    """Training time [s] of Table II, per seed: every star's trials × trial length, plus the
    target's motor babbling once (random and transfer initialisations).

    A run that did not converge counts its number of trials (a lower bound, see
    :func:`trials_to_converge`'s callers).
    """
    return sum(np.asarray(t, dtype=float) for t in trials_by_star) * trial_length + babbling_time


def saving(times: np.ndarray, scratch_time: float | np.ndarray) -> np.ndarray:
    """Saving of training time against scratch [%]: 100 × (1 − time / time_scratch)."""
    return 100.0 * (1.0 - np.asarray(times, dtype=float) / np.mean(scratch_time))


def format_trials(trials: int | None, max_trials: int) -> str:
    return str(trials) if trials is not None else f">{max_trials}"
