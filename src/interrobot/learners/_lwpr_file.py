"""Reading and checking LWPR model files (the ``.npz`` format of ``docs/lwpr.md``).

A model file is untrusted input: the numba kernels index their arrays without bounds checks, so
every shape, dtype, count and range they rely on is checked here before a model is built, and
anything else (a truncated, empty, bit-flipped, text or foreign file, an edited value) raises
:class:`~interrobot.exceptions.InvalidInputError` in one line naming the file and the field.
Private; the public entry points are :meth:`interrobot.learners.lwpr.LWPR.save` and ``load``.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners import _lwpr_kernels as K
from interrobot.storage import NPZ_CHECKSUM, npz_checksum

FILE_FORMAT = "interrobot-lwpr"
# 2: rf_vec gained the H and R traces of the full metric gradient, fprm the dist_gradient slot.
# 3: fprm gained the regression and add_rule slots (and params "regression", "add_rule");
#    version-2 files load as "pls", "count".
# 4: fprm gained the fallback slot (and params "fallback"); version-2 and 3 files load as "zero".
FILE_VERSION = 4
OLDEST_VERSION = 2
#: (version that added it, parameter, value before, its fprm code), in fprm slot order.
ADDED_SETTINGS = (
    (3, "regression", "pls", K.PLS),
    (3, "add_rule", "count", K.ADD_COUNT),
    (4, "fallback", "zero", K.FALLBACK_ZERO),
)
CHECKSUM_KEY = "sha256"  # optional (files written before it was added have none)

FLOAT_STATE = ("gstat", "rf_c", "rf_M", "rf_md", "rf_mat", "rf_vec", "rf_sc")
INT_STATE = ("n_rf", "n_pruned", "rf_int")
SETUP = ("fprm", "norm_in", "norm_out", "init_M", "init_D", "init_alpha")
KEYS = frozenset(("meta_json",) + SETUP + FLOAT_STATE + INT_STATE)
META_KEYS = frozenset(("format", "version", "params", "n_features_in", "n_outputs", "y_1d"))
KERNEL_NAMES = {K.GAUSSIAN: "gaussian", K.BISQUARE: "bisquare"}


class _Bad(Exception):
    """A problem with one field; turned into the one-line InvalidInputError by read()."""

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")


def checksum(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes, in sorted name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == CHECKSUM_KEY:
            continue
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


#: The estimator's own check of its hyper-parameters, ``(params, n_in, n_out) -> params``
#: (``LWPR``'s; passed in by its ``load``, which imports this module).
Validator = Callable[[dict[str, Any], int, int], dict[str, Any]]


def read(
    path: str | os.PathLike, validated: Validator, param_names: set[str]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The checked meta dict and arrays of a model file; ``validated`` checks the stored
    hyper-parameters, whose names must be ``param_names``.

    File-system errors (missing file, a folder, no permission) propagate as ``OSError``; every
    problem with the content raises :class:`InvalidInputError`.
    """
    shown = os.fspath(path)
    if os.path.isdir(shown):
        raise IsADirectoryError(f"{shown!r} is a folder, not an LWPR model file")
    with open(shown, "rb") as fh:
        data = fh.read()
    try:
        arrays = _read_members(data)
    except _Bad as exc:
        raise InvalidInputError(f"{shown}: not an {FILE_FORMAT} file ({_one_line(exc)})") from None
    try:
        meta = _check(arrays, validated, param_names)
    except _Bad as exc:
        raise InvalidInputError(f"{shown}: invalid {FILE_FORMAT} file: {_one_line(exc)}") from None
    return meta, arrays


#: DEFLATE expands at most 1032:1, so a compressed member that declares more is forged.
DEFLATE_MAX_RATIO = 1032


def member_size_ok(info: zipfile.ZipInfo, size: int) -> bool:
    """Whether a member's declared size can be genuine in a file of ``size`` bytes: stored, at
    most the file; DEFLATE-compressed (written since issue 27), at most 1032 × its compressed
    size, which is at most the file. Reading a member never allocates more than it declares."""
    if info.compress_type == zipfile.ZIP_STORED:
        return info.file_size <= size
    return (
        info.compress_type == zipfile.ZIP_DEFLATED
        and info.compress_size <= size
        and info.file_size <= DEFLATE_MAX_RATIO * info.compress_size + 64
    )


def _read_members(data: bytes) -> dict[str, np.ndarray]:
    """The arrays of a pickle-free npz, each size bounded (:func:`member_size_ok`)."""
    if not data:
        raise _Bad("file", "it is empty")
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise _Bad("file", f"not a NumPy .npz archive: {_one_line(exc)}") from None
    arrays: dict[str, np.ndarray] = {}
    with zf:
        infos = zf.infolist()
        names = [i.filename[:-4] if i.filename.endswith(".npy") else i.filename for i in infos]
        if "meta_json" not in names:
            raise _Bad("meta_json", "missing")
        unknown = sorted(set(names) - KEYS - {CHECKSUM_KEY, NPZ_CHECKSUM})
        if unknown or len(set(names)) != len(names):
            raise _Bad("file", f"unexpected members {unknown or names}")
        missing = sorted(KEYS - set(names))
        if missing:
            raise _Bad(missing[0], "missing")
        for info, name in zip(infos, names, strict=True):
            arrays[name] = _read_member(zf, info, name, len(data))
    stored = arrays.pop(NPZ_CHECKSUM, None)  # save_npz_atomic's checksum over all arrays
    if stored is not None and str(stored) != npz_checksum(arrays):
        raise _Bad("file", "checksum mismatch (the file was changed after writing)")
    return arrays


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, name: str, size: int) -> np.ndarray:
    if not member_size_ok(info, size):
        raise _Bad(
            name,
            "not stored or DEFLATE-compressed, or larger than the file can hold (a forged size)",
        )
    try:
        raw = zf.read(info)  # checks the member's CRC-32
        buf = io.BytesIO(raw)
        version = np.lib.format.read_magic(buf)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(buf)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(buf)
        else:
            raise ValueError(f"unsupported .npy version {version}")
        if dtype.hasobject:
            raise ValueError("it holds Python objects")
        if int(np.prod(shape, dtype=np.float64)) * dtype.itemsize > len(raw):  # a forged header
            raise ValueError(f"its header claims shape {shape}, more data than it holds")
        buf.seek(0)
        return np.lib.format.read_array(buf, allow_pickle=False)
    except (zipfile.BadZipFile, zlib.error, ValueError, EOFError, OSError, TypeError,
            KeyError) as e:  # fmt: skip
        raise _Bad(name, f"unreadable: {_one_line(e)}") from None


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


def _check(
    arrays: dict[str, np.ndarray], validated: Validator, expected: set[str]
) -> dict[str, Any]:
    """Check checksum, meta, parameters, shapes, dtypes and ranges; returns the meta dict."""
    meta = _check_meta(arrays["meta_json"])
    if CHECKSUM_KEY in arrays:
        stored = arrays[CHECKSUM_KEY]
        if stored.shape != () or stored.dtype.kind != "U":
            raise _Bad(CHECKSUM_KEY, "not a 0-d string")
        if str(stored) != checksum(arrays):
            raise _Bad(CHECKSUM_KEY, "does not match the content (the file was changed)")
    added = [a for a in ADDED_SETTINGS if a[0] > meta["version"]]
    if added:  # an older file: its models had the settings added since at these values
        if isinstance(meta["params"], dict):
            for _, name, value, _ in added:
                meta["params"].setdefault(name, value)
        if arrays["fprm"].shape == (K.NFPRM - len(added),) and arrays["fprm"].dtype == np.float64:
            arrays["fprm"] = np.append(arrays["fprm"], [float(code) for *_, code in added])
    n, n_out = meta["n_features_in"], meta["n_outputs"]
    # The counts in meta_json are wrong if two arrays agree with each other against them.
    c, n_in, n_o = arrays["rf_c"], arrays["norm_in"].shape, arrays["norm_out"].shape
    wrong_n = n_in != (n,) and n_in == c.shape[2:]
    wrong_out = n_o != (n_out,) and n_o == c.shape[:1]
    if c.ndim == 3 and (wrong_n or wrong_out):
        raise _Bad(
            "meta_json",
            f"n_features_in={n}, n_outputs={n_out} do not match the arrays (rf_c has shape "
            f"{c.shape}, norm_in {n_in}, norm_out {n_o})",
        )
    params = meta["params"]
    if set(params) != expected:
        odd = sorted(set(params) ^ expected)
        raise _Bad("meta_json", f"params: unexpected or missing names {odd}")
    try:
        validated(params, n, n_out)
    except InvalidParameterError as exc:
        raise _Bad("meta_json", f"params: {exc}") from None

    for name in FLOAT_STATE + SETUP:
        _dtype(arrays, name, np.float64)
    for name in INT_STATE:
        _dtype(arrays, name, np.int64)
    cap = arrays["rf_c"].shape[1]
    shapes = dict(
        fprm=(K.NFPRM,),
        norm_in=(n,),
        norm_out=(n_out,),
        init_M=(n, n),
        init_D=(n, n),
        init_alpha=(n, n),
        gstat=(1 + 2 * n,),
        n_rf=(n_out,),
        n_pruned=(n_out,),
        rf_c=(n_out, cap, n),
        rf_M=(n_out, cap, n, n),
        rf_md=(n_out, cap, n),
        rf_mat=(n_out, cap, K.NMAT, n, n),
        rf_vec=(n_out, cap, K.NVEC_FILE, n),
        rf_sc=(n_out, cap, K.NSC),
        rf_int=(n_out, cap, K.NINT),
    )
    for name, shape in shapes.items():
        if arrays[name].shape != shape:
            raise _Bad(
                name,
                f"has shape {arrays[name].shape}, expected {shape} "
                f"(n_features_in={n}, n_outputs={n_out}, {cap} RF slots)",
            )
        if name not in INT_STATE and not np.isfinite(arrays[name]).all():
            raise _Bad(name, "has non-finite values (NaN or inf)")
    if cap < 1:
        raise _Bad("rf_c", "has no RF slot (expected at least 1)")
    _check_setup(arrays, n, n_out, validated)
    _check_state(arrays, n, cap)
    return meta


def _check_meta(a: np.ndarray) -> dict[str, Any]:
    if a.shape != () or a.dtype.kind != "U":
        raise _Bad("meta_json", f"expected a 0-d string, got dtype {a.dtype} shape {a.shape}")
    try:
        meta = json.loads(str(a))
    except ValueError as exc:
        raise _Bad("meta_json", f"not JSON: {_one_line(exc)}") from None
    if not isinstance(meta, dict):
        raise _Bad("meta_json", f"expected a JSON object, got {type(meta).__name__}")
    version = meta.get("version")
    known = type(version) is int and OLDEST_VERSION <= version <= FILE_VERSION
    if meta.get("format") != FILE_FORMAT or not known:
        raise _Bad(
            "meta_json",
            f"format {meta.get('format')!r} version {version!r}, "
            f"expected {FILE_FORMAT!r} version {OLDEST_VERSION} to {FILE_VERSION}",
        )
    if set(meta) != META_KEYS:
        raise _Bad("meta_json", f"unexpected or missing keys {sorted(set(meta) ^ META_KEYS)}")
    for key in ("n_features_in", "n_outputs"):
        v = meta[key]
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 100_000:
            raise _Bad("meta_json", f"{key} must be an integer in [1, 100000]; got {v!r}")
    if not isinstance(meta["y_1d"], bool) or (meta["y_1d"] and meta["n_outputs"] != 1):
        got = meta["y_1d"]
        raise _Bad("meta_json", f"y_1d must be a bool, True only with 1 output; got {got!r}")
    if not isinstance(meta["params"], dict):
        raise _Bad("meta_json", "params must be a JSON object")
    return meta


def _dtype(arrays: dict[str, np.ndarray], name: str, dtype: type) -> None:
    if arrays[name].dtype != np.dtype(dtype):  # non-native byte order is refused too
        raise _Bad(name, f"has dtype {arrays[name].dtype.str}, expected {np.dtype(dtype).name}")


def _check_setup(arrays: dict[str, np.ndarray], n: int, n_out: int, validated: Validator) -> None:
    """The kernels' parameter vector and initial metric, checked with the estimator's own rules
    (they are the validated parameters at the last fit, which later set_params may not match)."""
    fprm = arrays["fprm"]
    for slot, name in (
        (K.F_DIAG_ONLY, "diag_only"),
        (K.F_UPDATE_D, "update_D"),
        (K.F_META, "meta"),
        (K.F_KERNEL, "kernel"),
        (K.F_DIST_GRAD, "dist_gradient"),
        (K.F_REGRESSION, "regression"),
        (K.F_ADD_RULE, "add_rule"),
        (K.F_FALLBACK, "fallback"),
    ):
        if fprm[slot] not in (0.0, 1.0):
            raise _Bad("fprm", f"{name} (slot {slot}) must be 0 or 1; got {float(fprm[slot])!r}")
    as_params = dict(
        w_gen=float(fprm[K.F_W_GEN]),
        w_prune=float(fprm[K.F_W_PRUNE]),
        penalty=float(fprm[K.F_PENALTY]) * n,
        meta_rate=float(fprm[K.F_META_RATE]),
        init_lambda=float(fprm[K.F_INIT_LAMBDA]),
        final_lambda=float(fprm[K.F_FINAL_LAMBDA]),
        tau_lambda=float(fprm[K.F_TAU_LAMBDA]),
        init_S2=float(fprm[K.F_INIT_S2]),
        add_threshold=float(fprm[K.F_ADD_THRESHOLD]),
        diag_only=bool(fprm[K.F_DIAG_ONLY]),
        update_D=bool(fprm[K.F_UPDATE_D]),
        meta=bool(fprm[K.F_META]),
        kernel=KERNEL_NAMES[int(fprm[K.F_KERNEL])],
        dist_gradient="full" if fprm[K.F_DIST_GRAD] == K.GRAD_FULL else "leading",
        regression="rls" if fprm[K.F_REGRESSION] == K.RLS else "pls",
        add_rule="library" if fprm[K.F_ADD_RULE] == K.ADD_LIBRARY else "count",
        fallback="nearest" if fprm[K.F_FALLBACK] == K.FALLBACK_NEAREST else "zero",
        norm_in=arrays["norm_in"],
        norm_out=arrays["norm_out"],
        init_D=arrays["init_D"],
        init_alpha=arrays["init_alpha"],
    )
    try:
        p = validated(as_params, n, n_out)
    except InvalidParameterError as exc:
        names = ("norm_in", "norm_out", "init_D", "init_alpha")
        field = next((k for k in names if str(exc).startswith(k)), "fprm")
        raise _Bad(field, str(exc)) from None
    M = arrays["init_M"]
    if np.count_nonzero(np.tril(M, -1)) or not (np.diag(M) > 0).all():
        raise _Bad("init_M", "must be upper triangular with a positive diagonal")
    if not np.allclose(M.T @ M, p["init_D"], rtol=1e-9, atol=1e-12 * np.abs(p["init_D"]).max()):
        raise _Bad("init_M", "is not the Cholesky factor of init_D (init_D = init_Mᵀ init_M)")


def _check_state(arrays: dict[str, np.ndarray], n: int, cap: int) -> None:
    """Counts and indices the kernels use to address arrays, and the value ranges they assume."""
    g = arrays["gstat"]
    if g[0] < 0 or g[0] != np.floor(g[0]):
        raise _Bad("gstat", f"sample count must be a whole number >= 0; got {float(g[0])!r}")
    if (g[1 + n :] < 0).any():
        raise _Bad("gstat", "input variances must be >= 0")
    n_rf = arrays["n_rf"]
    if ((n_rf < 0) | (n_rf > cap)).any():
        raise _Bad("n_rf", f"RF counts {n_rf.tolist()} must be in [0, {cap}] (the RF slots)")
    if (arrays["n_pruned"] < 0).any():
        raise _Bad("n_pruned", "must be >= 0")
    used = np.arange(cap)[None, :] < n_rf[:, None]  # (n_outputs, cap): slots in use
    rf_int = arrays["rf_int"][used]
    if ((rf_int[:, K.NREG] < 1) | (rf_int[:, K.NREG] > n)).any():
        raise _Bad("rf_int", f"number of projections must be in [1, {n}] for every RF in use")
    if arrays["fprm"][K.F_REGRESSION] == K.RLS and (rf_int[:, K.NREG] != 1).any():
        raise _Bad("rf_int", "an rls RF has one regression (projection count 1)")
    if not np.isin(rf_int[:, K.TRUST], (0, 1)).all():
        raise _Bad("rf_int", "trustworthy flag must be 0 or 1")
    rf_M = arrays["rf_M"][used]
    if np.count_nonzero(np.tril(rf_M, -1)):
        raise _Bad("rf_M", "must be upper triangular")
    if not np.array_equal(arrays["rf_md"][used], np.diagonal(rf_M, axis1=-2, axis2=-1)):
        raise _Bad("rf_md", "must equal the diagonal of rf_M")
    mat = arrays["rf_mat"][used]
    if (mat[:, K.ALPHA] <= 0).any():
        raise _Bad("rf_mat", "learning rates must be > 0")
    if ((mat[:, K.LOGA] < K.LOGA_MIN) | (mat[:, K.LOGA] > K.LOGA_MAX)).any():
        raise _Bad("rf_mat", f"log learning rates must be in [{K.LOGA_MIN}, {K.LOGA_MAX}]")
    vec = arrays["rf_vec"][used]
    lam = vec[:, K.LAM]
    if ((lam <= 0) | (lam > 1)).any():
        raise _Bad("rf_vec", "forgetting factors must be in (0, 1]")
    if (vec[:, K.SUMW] <= 0).any():
        raise _Bad("rf_vec", "sums of weights must be > 0")
    for slot, what in ((K.VARX, "variances"), (K.SSS2, "sums of squares"), (K.NDATA, "counts")):
        if (vec[:, slot] < 0).any():
            raise _Bad("rf_vec", f"{what} must be >= 0")
    if (vec[:, K.SECV2] < 0).any():
        raise _Bad("rf_vec", "error sums must be >= 0")
    if (arrays["rf_sc"][used][:, K.SUME2] < 0).any():
        raise _Bad("rf_sc", "error sums must be >= 0")
