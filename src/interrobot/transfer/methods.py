"""Transfer methods beyond the paper, as pure functions on arrays (issue 15, item 3).

Each is the core of one registered initialisation: the registry entry loads the pieces (the
source's scratch experience and trial errors, the correspondences) and calls these.

- :func:`select_trials` / :func:`trial_rows`: experience selection by tracking quality (a).
- :func:`pretrain_with_strength`: a prior strength, transferred samples count as a fraction of
  the target's own (b).
- :func:`map_experience` and :func:`combine_sources`: (multi-source) mapped experience (d).
- The transferred model kept apart from the online one (c) is in the transfer-methods study
  (``interrobot.studies.transfer_methods.residual``); the maps with better velocity and torque
  fidelity are in ``transfer.maps`` (e).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError


def select_trials(
    trial_errors: Sequence[float],
    *,
    last: int | None = None,
    within: float | None = None,
    plateau_last: int = 5,
) -> np.ndarray:
    """Indices (0-based, increasing) of the source trials to transfer, by tracking quality.

    Args:
        trial_errors: The source's tracking error of each available trial [m] (e.g. the first
            15 of its scratch run: ``[t["ee_rms"] for t in record["trials"][:15]]``).
        last: Keep only the last ``last`` trials.
        within: Keep only the trials whose error is ≤ ``within`` × the source's plateau (the
            median of its last ``plateau_last`` available trials), e.g. 1.5.
        plateau_last: Trials the plateau is the median of.

    With both given, a trial must pass both; with neither, every finite trial is kept. Trials
    with a non-finite error (diverged) are never kept.
    """
    e = np.asarray(trial_errors, dtype=float).reshape(-1)
    if len(e) == 0:
        raise InvalidInputError("trial_errors is empty: no source trials to select from")
    keep = np.isfinite(e)
    if last is not None:
        if isinstance(last, bool) or not isinstance(last, int | np.integer) or last < 1:
            raise InvalidParameterError(f"last must be an integer >= 1, got {last!r}")
        keep[: max(0, len(e) - int(last))] = False
    if within is not None:
        if not (np.isfinite(within) and within >= 1.0):
            raise InvalidParameterError(f"within must be a finite factor >= 1, got {within!r}")
        tail = e[-min(plateau_last, len(e)) :]
        if not np.all(np.isfinite(tail)):
            raise InvalidInputError("the source's last trials diverged: no plateau to select by")
        keep &= e <= within * float(np.median(tail))
    idx = np.flatnonzero(keep)
    if len(idx) == 0:
        raise InvalidInputError(f"no source trial passes the selection (errors {e.tolist()})")
    return idx


def trial_rows(trials: Sequence[int], samples_per_trial: int, every: int = 1) -> np.ndarray:
    """Row indices of the given trials in an experience array that stores trials back to back
    (``samples_per_trial`` rows each, 840 for a star), keeping every ``every``-th sample."""
    if samples_per_trial < 1 or every < 1:
        raise InvalidParameterError(
            f"samples_per_trial and every must be >= 1, got {samples_per_trial}, {every}"
        )
    t = np.asarray(trials, dtype=int).reshape(-1)
    rows = (t[:, None] * samples_per_trial + np.arange(0, samples_per_trial, every)).reshape(-1)
    return rows


def pretrain_with_strength(
    learner, X: np.ndarray, y: np.ndarray, strength: float = 1.0, *, discount: bool
) -> dict:
    """Pre-train ``learner`` on transferred samples so that they count as ``strength`` (a
    fraction in (0, 1]) of the same number of the target's own samples.

    With ``discount`` (the learner declares ``discount(factor)``: LWPR scales its accumulated
    sufficient statistics) it is pre-trained on all samples and then discounted by ``strength``:
    its receptive fields and their local models stay, and the target's own data outweigh them
    sooner. Without (a fallback the caller chooses, for learners without sufficient statistics
    to scale) it is pre-trained on an evenly spaced ``strength`` fraction of the samples, which
    is the prior of that many samples.

    Returns:
        ``{"prior_strength": strength, "strength_method": "discount" | "subsample" | "none",
        "n_pretrained": rows trained on}``.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(X) == 0 or len(X) != len(y):
        raise InvalidInputError(f"X and y must be non-empty and paired, got {len(X)}, {len(y)}")
    if not (np.isfinite(strength) and 0.0 < strength <= 1.0):
        raise InvalidParameterError(f"strength must be in (0, 1], got {strength!r}")
    if strength == 1.0:
        learner.partial_fit(X, y)
        method, n = "none", len(X)
    elif discount:
        learner.partial_fit(X, y)
        learner.discount(float(strength))
        method, n = "discount", len(X)
    else:
        n = max(1, int(round(strength * len(X))))
        rows = np.unique(np.linspace(0, len(X) - 1, n).round().astype(int))
        learner.partial_fit(X[rows], y[rows])
        method, n = "subsample", len(rows)
    return {"prior_strength": float(strength), "strength_method": method, "n_pretrained": int(n)}


def map_experience(
    fmap, experience: np.ndarray, n_target_dof: int
) -> tuple[np.ndarray, np.ndarray]:
    """Map source rows x = (q, q̇, q̈, τ) with a fitted map; returns the target-domain learner
    inputs (m, 3·n) = (q̂, q̂̇, q̂̈) and labels τ̂ (m, n)."""
    if not hasattr(fmap, "n_features_source_"):
        raise NotFittedError("map_experience needs a fitted transfer map")
    mapped = fmap.transform(experience)
    if mapped.shape[1] != 4 * n_target_dof:
        raise InvalidInputError(
            f"the map outputs {mapped.shape[1]} columns, expected 4 × {n_target_dof}"
        )
    return mapped[:, : 3 * n_target_dof], mapped[:, 3 * n_target_dof :]


def combine_sources(
    parts: Sequence[tuple[np.ndarray, np.ndarray]], block: int | None = 840
) -> tuple[np.ndarray, np.ndarray]:
    """The union of several sources' mapped experience, ready for one pre-training pass.

    Args:
        parts: (X, τ) of each source, already in the target's domain.
        block: Interleave the sources in blocks of this many rows (one trial: 840), so that a
            learner with forgetting does not favour the source that comes last; None: one
            source after the other.
    """
    if not parts:
        raise InvalidInputError("combine_sources needs at least one source")
    widths = {(X.shape[1], y.shape[1]) for X, y in parts}
    if len(widths) != 1 or any(len(X) != len(y) for X, y in parts):
        raise InvalidInputError(f"sources disagree in shape: {sorted(widths)}")
    if block is None:
        return np.concatenate([X for X, _ in parts]), np.concatenate([y for _, y in parts])
    if block < 1:
        raise InvalidParameterError(f"block must be >= 1 or None, got {block}")
    order = []
    offsets = np.cumsum([0] + [len(X) for X, _ in parts])
    n_blocks = max(-(-len(X) // block) for X, _ in parts)
    for b in range(n_blocks):
        for s, (X, _) in enumerate(parts):
            lo = b * block
            if lo < len(X):
                order.append(offsets[s] + np.arange(lo, min(lo + block, len(X))))
    idx = np.concatenate(order)
    return (np.concatenate([X for X, _ in parts])[idx], np.concatenate([y for _, y in parts])[idx])
