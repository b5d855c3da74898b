"""Learners on recorded robot data (``interrobot offline``; docs/offline.md).

A data set is rows x = (q, q̇, q̈) → τ with a training and a test part (:func:`read_dataset`).
Each online learner streams the training rows once (or ``passes`` times) in their recorded
order, as the control loop would meet them: predict the row, then learn it
(:func:`prequential`: the prequential error curve); then it predicts the test rows one at a time.
Its settings come from the training rows alone (the registered ``LearnerEntry.data_settings``
rule). Two batch references run beside them (:data:`BASELINES`): linear ridge and an exact GP
on a subsample. :func:`evaluate` writes ``results.json``, ``results.csv`` and the curves'
figure, each learner's result as it finishes (an interrupted run keeps those; a rerun with the
same data, seed and passes reuses them).
"""

from __future__ import annotations

import csv
import hashlib
import os
import re
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.io
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.linear_model import RidgeCV
from tqdm import tqdm

from interrobot import __version__
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners import LEARNERS
from interrobot.learners.base import (
    Ability,
    abilities_of,
    canonical_learner,
    data_scales,
    n_receptive_fields,
    nmse,
    save_learner,
)
from interrobot.learners.per_output import PerOutput
from interrobot.plotting import plot_prequential
from interrobot.storage import file_sha256, json_types, read_json, write_csv, write_json

__all__ = [
    "BASELINES", "Dataset", "default_learners", "evaluate", "parse_columns", "prequential",
    "read_dataset",
]  # fmt: skip

#: The named layout's arrays (the IAS data sets'); the hyper-parameter split is optional.
NAMED = ("X_train", "Y_train", "X_test", "Y_test")
HYPER = ("X_hyper", "Y_hyper")
SUFFIXES = (".mat", ".npz", ".csv")
#: Rows of the exact GP: its hyper-parameters are fitted on GP_HYPER_ROWS of them per output
#: (sklearn's ML-II gradient holds an (n, n, n_params) array: 4000 rows × 23 parameters would be
#: 2.9 GB per output and hours on 2 shared cores; 500 rows: 46 MB), then the GP with those is
#: conditioned on all GP_ROWS (a 4000² Cholesky factor, 0.13 GB). Timings: docs/offline.md.
GP_ROWS = 4000
GP_HYPER_ROWS = 500
#: Prequential curve: the mean normalised squared error over windows of this many rows.
CURVE_WINDOW = 500


@dataclass(frozen=True)
class Dataset:
    """A recorded data set: inputs X (rows, n_in) and outputs Y (rows, n_out) of each part."""

    name: str
    X_train: np.ndarray
    Y_train: np.ndarray
    X_test: np.ndarray
    Y_test: np.ndarray
    hyper: tuple[np.ndarray, np.ndarray] | None
    sha256: str

    @property
    def n_inputs(self) -> int:
        return self.X_train.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.Y_train.shape[1]

    def describe(self) -> dict:
        return {
            "name": self.name, "sha256": self.sha256, "n_inputs": self.n_inputs,
            "n_outputs": self.n_outputs, "n_train": len(self.X_train), "n_test": len(self.X_test),
            "n_hyper": 0 if self.hyper is None else len(self.hyper[0]),
        }  # fmt: skip


# -- reading -------------------------------------------------------------------------------------


def parse_columns(text: str) -> list[int]:
    """``"1-21"`` or ``"1,3,5-7"``: 1-based column numbers as 0-based indices, in order."""
    cols: list[int] = []
    for part in str(text).split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m or int(m.group(1)) < 1 or (m.group(2) and int(m.group(2)) < int(m.group(1))):
            raise InvalidParameterError(
                f"columns {text!r}: expected 1-based numbers and ranges such as 1-21 or 1,3,5-7"
            )
        lo = int(m.group(1))
        cols.extend(range(lo - 1, int(m.group(2) or lo)))
    if len(set(cols)) != len(cols):
        raise InvalidParameterError(f"columns {text!r}: a column is named twice")
    return cols


def _arrays(path: str) -> dict[str, np.ndarray]:
    """The arrays of a .mat, .npz or .csv file (a CSV: one matrix, an optional header line)."""
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in SUFFIXES:
        raise InvalidInputError(f"{path}: expected a {', '.join(SUFFIXES)} file")
    try:
        if suffix == ".mat":
            return {k: v for k, v in scipy.io.loadmat(path).items() if not k.startswith("__")}
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if rows and not _numeric(rows[0]):
            rows = rows[1:]  # a header
        return {"csv": np.array(rows, dtype=float)}
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: no such file") from None
    except Exception as exc:  # any parser's failure: the file is not usable
        why = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise InvalidInputError(f"{path}: not a readable {suffix} data file ({why})") from None


def _numeric(row: list[str]) -> bool:
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True


def _matrix(path: str, name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype.kind not in "biuf" or a.ndim != 2 or min(a.shape) < 1:
        raise InvalidInputError(
            f"{path}: {name} must be a 2-D numeric matrix (rows × columns), got "
            f"{a.dtype} of shape {a.shape}"
        )
    a = np.ascontiguousarray(a, dtype=np.float64)
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        raise InvalidInputError(
            f"{path}: {name} has {int(bad.sum())} row(s) with NaN or infinite values (first: "
            f"row {int(np.flatnonzero(bad)[0]) + 1}); remove them"
        )
    return a


def _pair(path: str, names: tuple[str, str], X, Y) -> tuple[np.ndarray, np.ndarray]:
    X, Y = _matrix(path, names[0], X), _matrix(path, names[1], Y)
    if len(X) != len(Y):
        raise InvalidInputError(
            f"{path}: {names[0]} has {len(X)} rows but {names[1]} has {len(Y)}; expected equal"
        )
    return X, Y


def _split_columns(path: str, M: np.ndarray, inputs: str, outputs: str):
    cin, cout = parse_columns(inputs), parse_columns(outputs)
    width = M.shape[1]
    beyond = [c + 1 for c in cin + cout if c >= width]
    if beyond:
        raise InvalidInputError(
            f"{path}: has {width} columns; --inputs/--outputs name column(s) {beyond}"
        )
    if set(cin) & set(cout):
        raise InvalidInputError(
            f"{path}: column(s) {sorted(c + 1 for c in set(cin) & set(cout))} are both inputs "
            "and outputs"
        )
    return M[:, cin], M[:, cout]


def _one_matrix(path: str, arrays: dict) -> np.ndarray:
    if len(arrays) != 1:
        raise InvalidInputError(
            f"{path}: expected the arrays {', '.join(NAMED)} [{', '.join(HYPER)}] or one matrix "
            f"(with --inputs/--outputs); found {', '.join(sorted(arrays)) or 'none'}"
        )
    ((name, M),) = arrays.items()
    return _matrix(path, name, M)


def read_dataset(
    path: str | os.PathLike,
    inputs: str | None = None,
    outputs: str | None = None,
    test: str | os.PathLike | None = None,
    test_share: float = 0.2,
) -> Dataset:
    """Read a data set.

    Layouts: the named arrays ``X_train, Y_train, X_test, Y_test`` (and optionally ``X_hyper,
    Y_hyper``), as the IAS data sets have them; or one matrix (a .mat or .npz holding one
    array, or a .csv) whose columns ``inputs`` and ``outputs`` (e.g. ``"1-21"``, ``"22-28"``,
    1-based) are the inputs and outputs, as GPML's SARCOS files. A one-matrix file's test part is
    the file ``test`` (same layout), else its last ``test_share`` of rows.

    Raises:
        InvalidInputError: an unreadable file, a missing array, a bad shape, rows with NaN or
            infinite values, columns beyond the matrix: one line naming the file and the value.
    """
    path = os.fspath(path)
    arrays = _arrays(path)
    sha = file_sha256(path)
    if all(k in arrays for k in NAMED):
        if inputs is not None or outputs is not None or test is not None:
            raise InvalidInputError(
                f"{path}: has the named arrays {', '.join(NAMED)}; --inputs, --outputs and "
                "--test are for a one-matrix file"
            )
        Xtr, Ytr = _pair(path, NAMED[:2], arrays["X_train"], arrays["Y_train"])
        Xte, Yte = _pair(path, NAMED[2:], arrays["X_test"], arrays["Y_test"])
        hyper = None
        if any(k in arrays for k in HYPER):
            hyper = _pair(path, HYPER, arrays.get("X_hyper", np.empty(0)),
                          arrays.get("Y_hyper", np.empty(0)))  # fmt: skip
    else:
        if inputs is None or outputs is None:
            found = ", ".join(sorted(arrays)) or "none"
            raise InvalidInputError(
                f"{path}: a one-matrix file ({found}) needs --inputs and --outputs (e.g. "
                f"--inputs 1-21 --outputs 22-28); the named layout needs {', '.join(NAMED)}"
            )
        Xtr, Ytr = _split_columns(path, _one_matrix(path, arrays), inputs, outputs)
        hyper = None
        if test is not None:
            test = os.fspath(test)
            Xte, Yte = _split_columns(test, _one_matrix(test, _arrays(test)), inputs, outputs)
            sha = hashlib.sha256((sha + file_sha256(test)).encode()).hexdigest()
        else:
            if not 0.0 < test_share < 1.0:
                raise InvalidParameterError(f"test share must be in (0, 1), got {test_share}")
            cut = int(round(len(Xtr) * (1.0 - test_share)))
            Xtr, Xte, Ytr, Yte = Xtr[:cut], Xtr[cut:], Ytr[:cut], Ytr[cut:]
    parts = {"training": (Xtr, Ytr), "test": (Xte, Yte)}
    if hyper is not None:
        parts["hyper-parameter"] = hyper
    for part, (X, Y) in parts.items():
        if X.shape[1] != Xtr.shape[1] or Y.shape[1] != Ytr.shape[1]:
            raise InvalidInputError(
                f"{path}: the {part} part has {X.shape[1]} inputs and {Y.shape[1]} outputs; the "
                f"training part {Xtr.shape[1]} and {Ytr.shape[1]}"
            )
        if len(X) < 2:
            raise InvalidInputError(f"{path}: the {part} part has {len(X)} row(s); expected >= 2")
    const = [int(j) + 1 for j in np.flatnonzero(Yte.var(axis=0) <= 0)]
    if const:
        raise InvalidInputError(f"{path}: test output(s) {const} are constant: nMSE undefined")
    name = os.path.splitext(os.path.basename(path))[0]
    return Dataset(name, Xtr, Ytr, Xte, Yte, hyper, sha)


# -- the prequential loop ------------------------------------------------------------------------


def _one_sample_calls(learner) -> tuple[Callable, Callable]:
    """``predict(x) -> (n_out,)`` and ``update(x, y)`` for one row: the learner's declared
    single-sample paths, else its batch methods on a one-row batch."""
    have = abilities_of(learner)
    if Ability.PREDICT_ONE in have:
        predict = learner.predict_one
    else:

        def predict(x):
            return np.asarray(learner.predict(x[None, :])).reshape(-1)

    if Ability.UPDATE_ONE in have:
        update = learner.update_one
    else:

        def update(x, y):
            learner.partial_fit(x[None, :], y[None, :])

    return predict, update


#: Rows between progress calls of :func:`prequential`, and per ``learn_stream`` call (a call
#: converts the model's state there and back: for I-SSGPR O(m² n_out), 1 % of 1000 rows).
PROGRESS_ROWS = 200
STREAM_ROWS = 1000


def prequential(learner, X: np.ndarray, Y: np.ndarray, passes: int = 1, progress=None):
    """Stream the rows in order ``passes`` times: predict each row, then learn it.

    The first row of the first pass has no prediction (nothing learned yet): its error is NaN.
    Returns (squared errors (passes·n, n_out), seconds spent in the updates; for a learner that
    streams, :attr:`~interrobot.learners.base.Ability.LEARN_STREAM`, in its stream calls, which
    make the predictions too). ``progress(k)`` is called after every k rows.
    """
    if Ability.LEARN_STREAM in abilities_of(learner):
        return _streamed(learner, X, Y, passes, progress)
    predict, update = _one_sample_calls(learner)
    n = len(X)
    err = np.full((passes * n, Y.shape[1]), np.nan)
    spent = 0.0
    clock = time.perf_counter
    for p in range(passes):
        for i in range(n):
            k = p * n + i
            x, y = X[i], Y[i]
            if k:
                err[k] = (predict(x) - y) ** 2
            t0 = clock()
            update(x, y)
            spent += clock() - t0
            if progress is not None and (k + 1) % PROGRESS_ROWS == 0:
                progress(PROGRESS_ROWS)
    if progress is not None:
        progress((passes * n) % PROGRESS_ROWS)
    return err, spent


def _streamed(learner, X: np.ndarray, Y: np.ndarray, passes: int, progress):
    """:func:`prequential` through the learner's ``learn_stream``, STREAM_ROWS rows a call; the
    first row initialises the model, as ``update`` would."""
    _, update = _one_sample_calls(learner)
    rows = np.tile(np.arange(len(X)), passes)
    err = np.full((len(rows), Y.shape[1]), np.nan)
    clock = time.perf_counter
    t0 = clock()
    update(X[0], Y[0])
    spent = clock() - t0
    if progress is not None:
        progress(1)
    for a in range(1, len(rows), STREAM_ROWS):
        idx = rows[a : a + STREAM_ROWS]
        Xs, Ys = X[idx], Y[idx]
        t0 = clock()
        P = learner.learn_stream(Xs, Ys)
        spent += clock() - t0
        err[a : a + len(idx)] = (P - Ys) ** 2
        if progress is not None:
            progress(len(idx))
    return err, spent


def predict_rows(learner, X: np.ndarray) -> tuple[np.ndarray, float]:
    """Predictions one row at a time (the control loop's call) and the seconds they took."""
    predict, _ = _one_sample_calls(learner)
    t0 = time.perf_counter()
    P = np.array([predict(x) for x in X])
    return P, time.perf_counter() - t0


def curve(err: np.ndarray, scale: np.ndarray, window: int = CURVE_WINDOW) -> dict:
    """The prequential curve: mean over outputs of the squared error / ``scale`` (the training
    targets' variance), averaged over consecutive windows of rows (the first row excluded)."""
    e = (err[1:] / scale).mean(axis=1)
    ends = np.arange(window, len(e) + 1, window)
    if len(ends) == 0 or ends[-1] != len(e):
        ends = np.append(ends, len(e))
    starts = np.concatenate([[0], ends[:-1]])
    means = [float(e[a:b].mean()) for a, b in zip(starts, ends, strict=True)]
    return {"rows": (ends + 1).tolist(), "nmse": means}


def warm_up(learner, X: np.ndarray, Y: np.ndarray) -> None:
    """Run a copy's calls on a few rows so numba compiles (or loads) its kernels before timing."""
    copy = clone(learner)
    copy.partial_fit(X[:4], Y[:4])
    predict, update = _one_sample_calls(copy)
    update(X[4], Y[4])
    predict(X[5])
    if Ability.LEARN_STREAM in abilities_of(copy):
        copy.learn_stream(X[5:7], Y[5:7])


def _model_description(learner) -> dict:
    rfs = n_receptive_fields(learner)
    if isinstance(learner, PerOutput):
        rfs = [r for e in learner.estimators_ for r in n_receptive_fields(e) or []] or None
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "learner")
        save_learner(learner, path)
        size = os.path.getsize(path)
    out = {"model_bytes": size, "receptive_fields": rfs}
    params = learner.get_params()
    if "n_features" in params:
        out["features"] = 2 * int(params["n_features"])  # cos and sin of each frequency
    if hasattr(learner, "n_models_"):
        out["local_models"] = int(learner.n_models_)
    return out


def build_learner(name: str, settings: dict):
    """The learner ``name`` with a data-set rule's settings: its estimator, or, for settings
    ``{"outputs": [settings of output 1, ...]}``, a :class:`PerOutput` of one per output."""
    estimator = LEARNERS.get(name).estimator
    if "outputs" in settings:
        return PerOutput([estimator(**s) for s in settings["outputs"]])
    return estimator(**settings)


def run_online(name: str, data: Dataset, seed: int, passes: int, settings: dict, bar=None) -> dict:
    """One online learner on a data set: its settings, prequential stream, test score."""
    learner = build_learner(name, settings)
    warm_up(learner, data.X_train, data.Y_train)
    t0 = time.perf_counter()
    err, spent = prequential(learner, data.X_train, data.Y_train, passes,
                             None if bar is None else bar.update)  # fmt: skip
    P, pred_s = predict_rows(learner, data.X_test)
    score = nmse(data.Y_test, P)
    n_up = passes * len(data.X_train)
    return {
        "kind": "online", "nmse": score.tolist(), "nmse_mean": float(score.mean()),
        "updates_per_s": n_up / spent, "predictions_per_s": len(P) / pred_s,
        "seconds": time.perf_counter() - t0, **_model_description(learner),
        "prequential": curve(err, data.Y_train.var(axis=0)),
    }  # fmt: skip


# -- the batch references ------------------------------------------------------------------------


def _subsample(n: int, k: int, seed: int) -> np.ndarray:
    if n <= k:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=k, replace=False))


def fit_ridge(data: Dataset, seed: int) -> dict:
    """Linear ridge regression on all training rows (inputs standardised, a bias, the penalty
    by efficient leave-one-out over 1e-6 … 1e3)."""
    del seed  # deterministic
    sx, _ = data_scales(data.X_train, data.Y_train)
    t0 = time.perf_counter()
    model = RidgeCV(alphas=np.logspace(-6, 3, 10)).fit(data.X_train / sx, data.Y_train)
    fit_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    P = model.predict(data.X_test / sx)
    return {"predictions": P, "fit_seconds": fit_s, "predict_seconds": time.perf_counter() - t0,
            "settings": {"alpha": float(model.alpha_), "rows": len(data.X_train)}}  # fmt: skip


def fit_exact_gp(data: Dataset, seed: int, rows: int = GP_ROWS, hyper_rows: int = GP_HYPER_ROWS):
    """The exact GP reference: per output, its own kernel σf²·ARD-RBF + white noise on inputs
    standardised by the training set and the output standardised; the kernel's ML-II optimum
    (L-BFGS-B from ℓ = 1, σf² = 1, σn² = 0.01, no restarts) on ``hyper_rows`` training rows drawn
    with ``seed`` (the hyper-parameter split's rows instead, when the data set has one), then
    the GP with that kernel conditioned on ``rows`` training rows drawn with ``seed``."""
    sx, _ = data_scales(data.X_train, data.Y_train)
    Xh, Yh = data.hyper if data.hyper is not None else (data.X_train, data.Y_train)
    ih = _subsample(len(Xh), hyper_rows, seed)
    ic = _subsample(len(data.X_train), rows, seed + 1)
    Xc, Yc = data.X_train[ic] / sx, data.Y_train[ic]
    P = np.empty((len(data.X_test), data.n_outputs))
    kernels, fit_s, cond_s, pred_s = [], 0.0, 0.0, 0.0
    for j in range(data.n_outputs):
        mu, sd = Yc[:, j].mean(), Yc[:, j].std() or 1.0
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(data.n_inputs), (1e-2, 1e3)) + \
            WhiteKernel(1e-2, (1e-8, 1.0))  # fmt: skip
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)  # a bound reached is an answer
            gp = GaussianProcessRegressor(kernel, random_state=seed)
            gp.fit(Xh[ih] / sx, (Yh[ih, j] - mu) / sd)
        t1 = time.perf_counter()
        ref = GaussianProcessRegressor(gp.kernel_, optimizer=None).fit(Xc, (Yc[:, j] - mu) / sd)
        t2 = time.perf_counter()
        P[:, j] = mu + sd * ref.predict(data.X_test / sx)
        pred_s += time.perf_counter() - t2
        fit_s, cond_s = fit_s + t1 - t0, cond_s + t2 - t1
        k = gp.kernel_
        kernels.append({"signal_var": float(k.k1.k1.constant_value),
                        "length_scale": np.atleast_1d(k.k1.k2.length_scale).tolist(),
                        "noise_var": float(k.k2.noise_level)})  # fmt: skip
    return {
        "predictions": P, "fit_seconds": fit_s + cond_s, "predict_seconds": pred_s,
        "settings": {"rows": len(ic), "hyper_rows": len(ih), "kernel": "per output",
                     "hyper_seconds": fit_s, "condition_seconds": cond_s, "kernels": kernels},
    }  # fmt: skip


#: The batch references: name → fit(data, seed) → predictions, timings, settings.
BASELINES: dict[str, Callable[[Dataset, int], dict]] = {"ridge": fit_ridge, "gp": fit_exact_gp}


def parse_baselines(text: str) -> tuple[str, ...]:
    """``"ridge,gp"`` or ``"none"``: the batch references to run (checked by :func:`evaluate`)."""
    return () if text.strip() == "none" else tuple(s.strip() for s in text.split(",") if s.strip())


def run_baseline(name: str, data: Dataset, seed: int) -> dict:
    out = BASELINES[name](data, seed)
    score = nmse(data.Y_test, out["predictions"])
    return {"kind": "batch", "nmse": score.tolist(), "nmse_mean": float(score.mean()),
            "updates_per_s": None, "predictions_per_s": len(data.X_test) / out["predict_seconds"],
            "seconds": out["fit_seconds"], "settings": out["settings"]}  # fmt: skip


def default_learners() -> list[str]:
    """The registered learners with a data-set rule, one name per learner (not its aliases)."""
    seen, names = set(), []
    for name in LEARNERS.names():
        entry = LEARNERS.get(name)
        if entry.data_settings is not None and id(entry) not in seen:
            seen.add(id(entry))
            names.append(name)
    return names


# -- a whole run ---------------------------------------------------------------------------------


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", name)


def code_fingerprint() -> str:
    """What a kept result was computed by: the first 16 hex digits of the SHA-256 of the
    learners package's and this module's source, so a result made before a rule or a learner
    changed is not reused."""
    root = os.path.dirname(os.path.abspath(__file__))
    learners = os.path.join(root, "learners")
    h = hashlib.sha256()
    try:
        names = sorted(f for f in os.listdir(learners) if f.endswith(".py"))
        files = [os.path.join(root, "offline.py"), *(os.path.join(learners, f) for f in names)]
        for path in files:
            with open(path, "rb") as f:
                h.update(os.path.basename(path).encode() + b"\0" + f.read())
    except OSError:  # an installation without readable sources: its version names the code
        h.update(f"interrobot {__version__}".encode())
    return h.hexdigest()[:16]


def evaluate(
    data: Dataset,
    learners: Sequence[str],
    out: str | os.PathLike,
    *,
    seed: int = 0,
    passes: int = 1,
    baselines: Sequence[str] = tuple(BASELINES),
    progress: bool = True,
) -> dict:
    """Run the learners and the baselines on ``data`` and write ``out``/results.json,
    results.csv and prequential.png; each finished learner is also kept in
    ``out``/learners/NAME.json, and reused by a later call with the same data, seed, passes
    and code (:func:`code_fingerprint`). Returns the results (as results.json holds them)."""
    names = [canonical_learner(n) for n in learners]
    for name in names:
        if LEARNERS.get(name).data_settings is None:
            raise InvalidParameterError(
                f"learner {name!r} declares no settings rule for a recorded data set "
                "(LearnerEntry.data_settings); the learners that do: "
                + ", ".join(n for n in LEARNERS.names() if LEARNERS.get(n).data_settings)
            )
    unknown = [b for b in baselines if b not in BASELINES]
    if unknown:
        raise InvalidParameterError(f"unknown baseline(s) {unknown}; valid: {', '.join(BASELINES)}")
    out = os.fspath(out)
    os.makedirs(os.path.join(out, "learners"), exist_ok=True)
    head = {"data": data.describe(), "seed": seed, "passes": passes, "code": code_fingerprint()}
    results: dict[str, dict] = {}
    for name in [*names, *baselines]:
        path = os.path.join(out, "learners", _safe(name) + ".json")
        if os.path.exists(path):
            try:
                kept = read_json(path)
            except (OSError, ValueError):
                kept = None
            if isinstance(kept, dict) and kept.get("key") == json_types({**head, "learner": name}):
                results[name] = kept["result"]
                continue
        if name in BASELINES:
            if progress:  # beside the progress bars (the batch fit has none), on stderr
                tqdm.write(f"{data.name}: {name} (batch reference) ...", file=sys.stderr)
            result = run_baseline(name, data, seed)
        else:
            entry = LEARNERS.get(name)
            t0 = time.perf_counter()
            settings = entry.data_settings(data.X_train, data.Y_train, seed, data.hyper)
            rule_s = time.perf_counter() - t0
            total = passes * len(data.X_train)
            with tqdm(total=total, desc=f"{data.name}: {name}", unit="row", leave=False,
                      dynamic_ncols=True, disable=not progress) as bar:  # fmt: skip
                result = run_online(name, data, seed, passes, settings, bar)
            result["settings"] = _shown(settings)
            result["settings_seconds"] = rule_s
        results[name] = json_types(result)
        write_json(path, {"key": json_types({**head, "learner": name}), "result": results[name]})
        write_outputs(out, head, results)
    return {**head, "learners": results}


def _shown(settings: dict) -> dict:
    """Settings as results.json shows them (arrays as lists, rounded; per output, each's)."""
    if "outputs" in settings:
        return {"outputs": [_shown(s) for s in settings["outputs"]]}
    return {k: np.round(np.asarray(v, dtype=float), 6).tolist()
            if isinstance(v, np.ndarray) else v for k, v in settings.items()}  # fmt: skip


def write_outputs(out: str, head: dict, results: dict) -> None:
    """results.json, results.csv (one row per learner) and prequential.png of what is done."""
    write_json(os.path.join(out, "results.json"), {**head, "learners": results})
    rows = []
    for name, r in results.items():
        row = {"learner": name, "kind": r["kind"], "nmse_mean": r["nmse_mean"]}
        row.update({f"nmse_{j + 1}": v for j, v in enumerate(r["nmse"])})
        row.update(updates_per_s=r["updates_per_s"], predictions_per_s=r["predictions_per_s"],
                   seconds=r["seconds"], model_bytes=r.get("model_bytes"),
                   receptive_fields=sum(r.get("receptive_fields") or []) or None)  # fmt: skip
        rows.append(row)
    write_csv(os.path.join(out, "results.csv"), rows)
    curves = {n: r["prequential"] for n, r in results.items() if "prequential" in r}
    refs = {n: r["nmse_mean"] for n, r in results.items() if r["kind"] == "batch"}
    if curves:
        plot_prequential(curves, refs, os.path.join(out, "prequential.png"),
                         title=f"{head['data']['name']}: prequential error, {head['passes']} "
                         f"pass(es)")  # fmt: skip
