"""Diagnostics of transfer: map quality per variable group, and what an initialised learner is.

Issue 15 asks *why* transfer stops helping after the first trials. Two views:

- :func:`heldout_group_nmse`: a map's normalised MSE on held-out correspondences, averaged within
  each variable group of x = (q, q̇, q̈, τ). The held-out rows are the last sixth of each babbling
  session (two of its twelve lines), the split ``engine.runs._heldout_error`` uses.
- :func:`learner_summary` / :func:`compare_learners`: receptive-field counts and the per-RF
  sample counts of an LWPR, e.g. a transfer-initialised learner against scratch's at the same
  trial.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import clone

from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners.base import Ability, require
from interrobot.transfer import normalised_mse

#: Variable groups of a transfer-domain row x = (q, q̇, q̈, τ), n columns each.
GROUPS = ("q", "qd", "qdd", "tau")


def heldout_mask(session: np.ndarray, fraction_denominator: int = 6) -> np.ndarray:
    """True for the held-out rows: the last 1/``fraction_denominator`` of each session."""
    session = np.asarray(session).reshape(-1)
    if fraction_denominator < 2:
        raise InvalidParameterError(
            f"fraction_denominator must be >= 2, got {fraction_denominator}"
        )
    test = np.zeros(len(session), dtype=bool)
    for s in np.unique(session):
        idx = np.flatnonzero(session == s)
        test[idx[-len(idx) // fraction_denominator :]] = True  # (-n) // d = -ceil(n / d)
    return test


def group_nmse(X_true: np.ndarray, X_pred: np.ndarray) -> dict[str, float]:
    """Mean normalised MSE of each variable group (q, q̇, q̈, τ) of rows with 4·n columns.

    Per column: mean squared error / variance of the true column (1 for a constant column, as
    :func:`interrobot.transfer.normalised_mse`); then the mean over the group's n columns.
    """

    X_true = np.asarray(X_true, dtype=float)
    X_pred = np.asarray(X_pred, dtype=float)
    if X_true.shape != X_pred.shape or X_true.ndim != 2 or X_true.shape[1] % 4:
        raise InvalidInputError(
            "X_true and X_pred must have the same shape (m, 4·n) for x = (q, q̇, q̈, τ); got "
            f"{X_true.shape} and {X_pred.shape}"
        )
    per_col = normalised_mse(X_true, X_pred)
    n = X_true.shape[1] // 4
    return {g: float(per_col[i * n : (i + 1) * n].mean()) for i, g in enumerate(GROUPS)}


def heldout_group_nmse(
    fmap, X_source: np.ndarray, X_target: np.ndarray, session: np.ndarray
) -> dict[str, float]:
    """Fit a clone of ``fmap`` on the training correspondences and return its held-out
    :func:`group_nmse`, plus ``"all"``: the mean over every target column (the number runs
    report as ``map_heldout_nmse``).

    Args:
        fmap: An unfitted (or fitted: it is cloned) TransferMap.
        X_source, X_target: Correspondences (n, 4·n_s) and (n, 4·n_t), row i paired with row i.
        session: (n,) babbling session of each row (``BabblingData.session`` of the target).
    """
    test = heldout_mask(session)
    if len(test) != len(X_source) or len(X_source) != len(X_target):
        raise InvalidInputError(
            f"{len(X_source)} source rows, {len(X_target)} target rows, {len(test)} sessions"
        )
    m = clone(fmap).fit(X_source[~test], X_target[~test])
    pred = m.transform(X_source[test])
    out = group_nmse(X_target[test], pred)

    out["all"] = float(np.mean(normalised_mse(X_target[test], pred)))
    return out


def learner_summary(learner) -> dict:
    """Receptive fields of a fitted LWPR, per output.

    Returns:
        dict with ``n_data`` (samples seen), ``n_rf`` (list, per output) and, per output, the
        RFs' sample counts ``rf_n_data`` (the first projection's forgetting-discounted count)
        and ``rf_sum_w`` (its activation-weighted count), each summarised as ``median``,
        ``q10``, ``q90``, ``total`` in lists over outputs.
    """
    require(learner, Ability.RECEPTIVE_FIELDS, "learner_summary")
    n_out = int(learner.n_outputs_)
    n_rf = [int(v) for v in learner.n_receptive_fields_]
    out: dict = {"n_data": int(learner.n_data_), "n_rf": n_rf}
    for key in ("rf_n_data", "rf_sum_w"):
        out[key] = {"median": [], "q10": [], "q90": [], "total": []}
    for o in range(n_out):
        rfs = learner.receptive_fields(o)
        for key, field in (("rf_n_data", "n_data"), ("rf_sum_w", "sum_w")):
            v = np.array([rf[field][0] for rf in rfs]) if rfs else np.zeros(1)
            out[key]["median"].append(float(np.median(v)))
            out[key]["q10"].append(float(np.quantile(v, 0.1)))
            out[key]["q90"].append(float(np.quantile(v, 0.9)))
            out[key]["total"].append(float(v.sum()))
    return out


def compare_learners(learners: dict) -> dict[str, dict]:
    """:func:`learner_summary` of several learners (e.g. {"scratch": ..., "transfer": ...}),
    plus, for each, the ratios of its mean RF count and mean median sample count to the first's."""
    if not learners:
        raise InvalidParameterError("compare_learners needs at least one learner")
    out = {k: learner_summary(v) for k, v in learners.items()}
    ref = next(iter(out.values()))
    for s in out.values():
        s["rf_ratio"] = float(np.mean(s["n_rf"]) / max(np.mean(ref["n_rf"]), 1e-12))
        s["rf_n_data_ratio"] = float(
            np.mean(s["rf_n_data"]["median"]) / max(np.mean(ref["rf_n_data"]["median"]), 1e-12)
        )
    return out
