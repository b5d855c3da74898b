"""Results on disk: the pieces runs share and every finished run, written atomically.

A :class:`Store` keeps each robot's babbling for a seed, each scratch run's experience (the
samples a transfer run maps), each run's first-trial log and each finished run's record. A rerun
reuses them, and an interrupted one loses nothing finished: every file is written to a temporary
name and renamed into place, the run record last (its presence means "finished").

Everything read back is verified — checksum, schema, shapes, the trial count against the spec —
and a file that fails is reported in one line (a :class:`CorruptStoreWarning`) and recomputed,
never used (``docs/reliability.md``).
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import time
import warnings

import numpy as np

from interrobot.control import TrialLog
from interrobot.engine.spec import BASELINE, RunSpec
from interrobot.exceptions import CorruptFileError, OlderStoreFileError, StaleRunError
from interrobot.learners import LEARNERS, declared_settings, load_learner, make_learner
from interrobot.learning import BABBLE_LINES, LINE_TIME, BabblingData, babble, babbling_lines
from interrobot.realism import IDEAL, realism_settings, true_robot
from interrobot.robots import load_robot, robot_key
from interrobot.scenarios import check_babbling_dims, star_key, star_spec, star_trajectory
from interrobot.storage import (
    RECORD_CHECKSUM,
    RECORD_OWNER,
    check_owner,
    file_sha256,
    json_text,
    load_npz_checked,
    read_record,
    save_npz_atomic,
)


class CorruptStoreWarning(UserWarning):
    """A store file failed verification; it is recomputed."""


#: The one warning about a store's files written before they named their run (per store).
OLDER_STORE = (
    "store {root}: its files were written by an older interrobot and do not name the run they "
    "belong to, so they are not trusted; recomputing the runs that read them"
)
# The older-store warnings this process issued (the runner's _WarnOnce skips them too).
ISSUED_ONCE: set[str] = set()


def older_store_once(message: str) -> bool:
    """Whether ``message`` is an older store's warning not yet issued by this process (it is
    then counted as issued): one line per store, whichever process meets its files first."""
    head, tail = OLDER_STORE.split("{root}")
    if message in ISSUED_ONCE or not (message.startswith(head) and message.endswith(tail)):
        return False
    ISSUED_ONCE.add(message)
    return True


def file_owner(path: str) -> str:
    """What a store file names inside itself as its owner: its file name without ``.npz``, which
    holds its run key (``logs/KEY_first.npz``, ``cache/experience_KEY.npz``) or cache key
    (``cache/babble_ROBOT_seedN.npz``)."""
    return os.path.basename(path).removesuffix(".npz")


#: A temporary file of :func:`interrobot.storage.atomic_path`: ``NAME.tmp-PID[SUFFIX]``.
_TMP = re.compile(r"\.tmp-(\d+)")
#: Seconds a temporary file of a dead process must be old before it is removed: on a shared
#: file system a Dask worker on another host has a process id this host does not know, and its
#: file is young while being written.
STALE_TMP_AGE = 60.0
# Stores already cleaned by this process (a worker opens one per task).
_CLEANED: set[str] = set()


def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists on this host (``kill(pid, 0)``)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # exists but not ours, or not a valid id: leave it
    return True


def remove_stale_tmp(folder: str, min_age: float = STALE_TMP_AGE) -> list[str]:
    """Remove the temporary files (``*.tmp-PID*``) in ``folder`` of processes that are gone
    (left by a worker killed while writing), at least ``min_age`` s old; returns their paths."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    now = time.time()
    for name in names:
        m = _TMP.search(name)
        if m is None or pid_alive(int(m[1])):
            continue
        path = os.path.join(folder, name)
        try:
            if now - os.lstat(path).st_mtime >= min_age and not os.path.isdir(path):
                os.remove(path)
                removed.append(path)
        except OSError:
            pass  # gone already, or not ours to remove
    return removed


#: Fields every trial row of a run record has (numbers).
TRIAL_FIELDS = ("ee_rms", "joint_rms", "peak_torque_ratio", "wall_time")


#: The store's folders (made by the first write into each).
FOLDERS = ("cache", "runs", "logs", "learners")


def _check_folders(root: str) -> None:
    """The store's root and folders are folders where they exist, or one line says which is not."""
    if os.path.exists(root) and not os.path.isdir(root):
        raise CorruptFileError(f"store {root} is a file, not a folder: use another --out")
    for sub in FOLDERS:
        path = os.path.join(root, sub)
        if os.path.lexists(path) and not os.path.isdir(path):
            raise CorruptFileError(
                f"store {root}: {sub} is a file, not a folder: move it away or use another --out"
            )


class Store:
    """Results on disk under ``root``: pieces in ``cache/``, finished runs in ``runs/``, first-trial
    logs in ``logs/``."""

    def __init__(self, root: str | os.PathLike) -> None:
        # Folders are made by the first write, so a command refused before any work leaves none.
        self.root = os.fspath(root)
        _check_folders(self.root)  # before any work: a write into them would fail after it
        self._reported: set[str] = set()
        key = os.path.abspath(self.root)
        if key not in _CLEANED:  # once per process: temporary files of killed workers
            _CLEANED.add(key)
            for sub in FOLDERS:
                remove_stale_tmp(self.path(sub))

    def _corrupt(self, path: str, why: str | CorruptFileError) -> None:
        """Report a file that failed verification once, and move it aside (it is recomputed).
        Files of an older store are reported once for the whole store."""
        if isinstance(why, OlderStoreFileError):
            message = OLDER_STORE.format(root=self.root)
            if older_store_once(message):
                warnings.warn(message, CorruptStoreWarning, stacklevel=3)
        elif path not in self._reported:
            self._reported.add(path)
            warnings.warn(f"{why}; recomputing it", CorruptStoreWarning, stacklevel=3)
        try:
            os.replace(path, path + ".corrupt")
        except OSError:
            pass

    def path(self, *parts: str) -> str:
        return os.path.join(self.root, *parts)

    # -- babbling -------------------------------------------------------------------------
    def babbling_path(self, robot: str, seed: int, planar: bool = False,
                      realism: str = IDEAL) -> str:  # fmt: skip
        name = robot_key(robot)  # a card: its name and content hash
        if realism != IDEAL:
            name += "_" + re.sub(r"[^A-Za-z0-9_.=+-]", "-", realism)
        return self.path("cache", f"babble_{'planar_' if planar else ''}{name}_seed{seed}.npz")

    def babbling(self, robot: str, seed: int, planar: bool = False,
                 realism: str = IDEAL) -> BabblingData:  # fmt: skip
        """Motor babbling of ``robot`` near both stars (on its simulated arm under ``realism``,
        measured by its sensors). The lines depend on the seed only, drawn
        in star coordinates, so two robots with the same seed babble corresponding lines: their
        samples with equal index are the correspondences (kinematic retargeting)."""
        path = self.babbling_path(robot, seed, planar, realism)
        try:
            return BabblingData.load(path, file_owner(path))
        except FileNotFoundError:
            pass  # not yet made, or set aside by another worker meanwhile: make it
        except CorruptFileError as exc:
            self._corrupt(path, exc)
        check_babbling_dims(robot, planar)
        rng = np.random.default_rng([seed, 0xBABB1E])
        stars = [star_spec(robot, star_key(robot, s, planar)) for s in ("1", "2")]
        lines = babbling_lines(stars, rng, n_lines=BABBLE_LINES, planar=planar)
        arm = true_robot(robot, realism, seed, stream="babbling")
        data = babble(arm, stars, lines, line_time=LINE_TIME)
        self.save_babbling(robot, seed, planar, data, realism)
        return data

    def save_babbling(self, robot: str, seed: int, planar: bool, data: BabblingData,
                      realism: str = IDEAL) -> None:  # fmt: skip
        """Store ``data`` as ``robot``'s babbling of ``seed``, naming its cache key inside."""
        path = self.babbling_path(robot, seed, planar, realism)
        data.save(path, file_owner(path))

    # -- runs -----------------------------------------------------------------------------
    def result_path(self, spec: RunSpec) -> str:
        return self.path("runs", spec.key + ".json")

    def record(self, spec: RunSpec) -> dict | None:
        """The verified record of a finished run, or None (missing, or reported and set aside:
        the run is then redone). A run counts as finished only with its first-trial log (and,
        for a scratch run, its experience) intact."""
        path = self.result_path(spec)
        if not os.path.exists(path):
            return None
        try:
            rec = read_record(path)
            _check_record(rec, spec, path)
            owner = str(rec.get(RECORD_OWNER, spec.key))  # its spec is the run (checked above)
            check_owner(path, RECORD_CHECKSUM in rec, owner, spec.key)
            _check_learner_settings(rec, spec, path)
            _check_wrapper_settings(rec, spec, path)
            _check_realism_settings(rec, spec, path)
            self.first_log(spec)
            if spec.init == BASELINE:
                self._load_experience(spec)
        except FileNotFoundError as exc:
            self._corrupt(
                path, f"{path}: finished run without its {os.path.basename(exc.filename)}"
            )
            return None
        except CorruptFileError as exc:
            self._corrupt(path, exc)
            return None
        return rec

    def has(self, spec: RunSpec) -> bool:
        return self.record(spec) is not None

    def load(self, spec: RunSpec) -> dict:
        rec = self.record(spec)
        if rec is None:
            raise CorruptFileError(f"{self.result_path(spec)}: no valid record of this run")
        return rec

    def learner_path(self, spec: RunSpec) -> str:
        """Where ``learn`` and ``transfer`` keep the run's trained learner (``learners/KEY.EXT``,
        the extension of the learner's file name): keyed by the run, so it always belongs to
        the record of that key."""
        ext = os.path.splitext(LEARNERS.get(spec.learner).file_name)[1]
        return self.path("learners", spec.key + ext)

    def finished(self, spec: RunSpec, learner_path: str | None = None) -> dict | None:
        """The verified record of a finished run, or None; with ``learner_path``, None too
        unless its trained learner there is intact (:meth:`_learner_ok`). The record is read
        and verified once."""
        rec = self.record(spec)
        if rec is None or learner_path is None:
            return rec
        return rec if self._learner_ok(spec, learner_path, rec) else None

    def _learner_ok(self, spec: RunSpec, path: str, rec: dict) -> bool:
        """Whether the trained learner of ``spec`` at ``path`` (``learner_path``) is there and
        loads back, and is the file the run's record names (its SHA-256: a learner file of
        another run, swapped in, is not taken); one that is not is reported once and set aside
        (the run is redone)."""
        expected = rec.get("learner_file_sha256")
        try:
            if expected is not None and file_sha256(path) != expected:
                raise CorruptFileError(
                    f"{path}: not the learner of run {spec.key!r} (its SHA-256 differs from the "
                    "one the run's record names)"
                )
            load_learner(path, spec.learner)
        except FileNotFoundError:
            return False
        except CorruptFileError as exc:
            self._corrupt(path, exc)
            return False
        return True

    def experience_path(self, spec: RunSpec) -> str:
        return self.path("cache", "experience_" + spec.key + ".npz")

    def save_experience(self, spec: RunSpec, X: np.ndarray, tau: np.ndarray) -> None:
        path = self.experience_path(spec)
        save_npz_atomic(path, owner=file_owner(path), X=X, tau=tau)

    def experience(self, spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
        """All samples of a finished scratch run (the source's shareable experience);
        :func:`interrobot.engine.runs.run` does a run's scratch prerequisites first."""
        if not self.has(spec):
            raise CorruptFileError(
                f"run {spec.key!r} is not finished in {self.root!r}: its experience is needed "
                "first (interrobot.engine.runs.run does it)"
            )
        return self._load_experience(spec)

    def _load_experience(self, spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
        path = self.experience_path(spec)
        a = load_npz_checked(path, ("X", "tau"), file_owner(path))
        X, tau = a["X"], a["tau"]
        ok = X.ndim == 2 and tau.ndim == 2 and len(X) == len(tau) and X.shape[1] == 3 * tau.shape[1]
        if (
            not ok
            or len(X) % spec.n_trials
            or not (np.isfinite(X).all() and np.isfinite(tau).all())
        ):
            raise CorruptFileError(f"{path}: experience arrays of inconsistent shape or non-finite")
        return X, tau

    def first_log_path(self, spec: RunSpec) -> str:
        return self.path("logs", spec.key + "_first.npz")

    def first_log(self, spec: RunSpec) -> TrialLog:
        path = self.first_log_path(spec)
        return TrialLog.load(path, file_owner(path))

    def save_logs(self, spec: RunSpec, first: TrialLog, last: TrialLog) -> None:
        """The run's first- and last-trial logs, each naming itself (:func:`file_owner`)."""
        for log, path in ((first, self.first_log_path(spec)), (last, self.last_log_path(spec))):
            log.save(path, file_owner(path))

    def last_log_path(self, spec: RunSpec) -> str:
        return self.path("logs", spec.key + "_last.npz")

    def last_log(self, spec: RunSpec) -> TrialLog:
        """Log of the run's last trial (runs finished before it was kept have none)."""
        path = self.last_log_path(spec)
        if not os.path.exists(path):
            raise CorruptFileError(
                f"run {spec.key!r} in {self.root!r} has no last-trial log (it was made by an "
                "older version): rerun it in a new store"
            )
        return TrialLog.load(path, file_owner(path))


def _check_record(rec: dict, spec: RunSpec, path: str) -> None:
    """The record belongs to ``spec`` and has one row per trial of it, with numbers."""
    try:
        same = RunSpec(**rec["spec"]).key == spec.key  # the key names what the run computes
    except Exception:
        same = False
    if not same:
        raise CorruptFileError(f"{path}: the record's spec is not the run {spec.key!r}")
    trials = rec.get("trials")
    if not isinstance(trials, list) or len(trials) != spec.n_trials:
        n = len(trials) if isinstance(trials, list) else "no"
        raise CorruptFileError(f"{path}: {n} trials recorded, the run has {spec.n_trials}")
    for i, t in enumerate(trials):
        if not isinstance(t, dict) or not all(_is_number(t.get(k)) for k in TRIAL_FIELDS):
            raise CorruptFileError(f"{path}: trial {i + 1} lacks {', '.join(TRIAL_FIELDS)}")
    for k in ("trial_length", "babbling_time", "init_wall_time"):
        if not _is_number(rec.get(k)) or not math.isfinite(rec[k]):
            raise CorruptFileError(f"{path}: {k} missing or not a finite number")


def _check_learner_settings(rec: dict, spec: RunSpec, path: str) -> None:
    """The run's learner had the settings this version gives its key. The key names the learner
    (or variant), not its defaults: a run made before a default changed would otherwise be
    reused as if it were the new one. A setting the record does not name was added since; it
    matches if this version leaves it at its default (which keeps the earlier behaviour).
    Settings derived from the task (input scales) are a function of the key's robot and star and
    are not compared. Records older than the ``learner`` entry are not checked."""
    learner = rec.get("learner")
    stored = learner.get("params") if isinstance(learner, dict) else None
    if stored is None:
        return
    _refuse_changed(path, spec, spec.learner, stored, "learner settings", hint=(
        ", or name the old settings as a learner variant (NAME:param=value,...) to reuse the "
        "run"))  # fmt: skip


def _check_wrapper_settings(rec: dict, spec: RunSpec, path: str) -> None:
    """An initialisation that wraps the key's learner in another registered one (the physics
    prior's ``rbd-lwpr`` around the key's LWPR) records that learner's other settings
    (``learner_used_settings``: its kind, its settings except the task's and those it names as
    ``not_compared``, which the key's learner covers); they must be this version's too, compared
    as the key's learner's are. Records without the entry (older ones, and runs of the key's
    learner itself) are not checked."""
    used = rec.get("learner_used_settings")
    if used is None:
        return
    kind, stored = (used.get("kind"), used.get("params")) if isinstance(used, dict) else (used, 0)
    left = used.get("not_compared", ()) if isinstance(used, dict) else ()
    readable = isinstance(left, list | tuple) and all(isinstance(k, str) for k in left)
    if not (readable and isinstance(kind, str) and kind in LEARNERS and isinstance(stored, dict)):
        raise StaleRunError(
            f"{path}: run {spec.key!r} names its learner as {_short(used)}, not a learner of "
            "this version with its settings: it is not reused; write to a new --out folder"
        )
    _refuse_changed(path, spec, kind, stored, f"{kind} settings", set(left))


def _refuse_changed(
    path, spec: RunSpec, kind: str, stored: dict, what: str, left=(), hint: str = ""
) -> None:
    """StaleRunError naming each setting of learner ``kind`` (but the task-derived ones and
    ``left``) whose ``stored`` value differs from what this version gives ``spec``'s robot and
    star. A setting the record does not name was added since; it matches if this version leaves
    it at its default (which keeps the earlier behaviour)."""
    expected, defaults, skip = expected_learner_params(spec, kind)
    expected = {k: v for k, v in expected.items() if k not in left}
    stored = {**{k: defaults[k] for k in expected if k not in stored and k in defaults}, **stored}
    names = sorted((set(stored) | set(expected)) - set(skip))
    changed = [k for k in names if not _same(stored.get(k), expected.get(k))]
    if changed:
        diff = ", ".join(
            f"{k} {_short(stored.get(k))} (now {_short(expected.get(k))})" for k in changed
        )
        raise StaleRunError(
            f"{path}: run {spec.key!r} was made with {what} {diff}; this version's "
            f"defaults differ, so it is not reused: write to a new --out folder{hint}"
        )


def _check_realism_settings(rec: dict, spec: RunSpec, path: str) -> None:
    """The run's realism had the values this version gives its preset (the key names the
    preset, not its values; a record of the ideal arm names none)."""
    stored = rec.get("realism_settings")
    if stored is None and spec.realism == IDEAL:
        return
    now = realism_settings(spec.target, spec.realism)
    if not _same(stored, now):
        raise StaleRunError(
            f"{path}: run {spec.key!r} was made with other values of realism "
            f"{spec.realism!r} ({_short(stored)}, now {_short(now)}): it is not reused; write to "
            "a new --out folder, or name the old values as a variant (NAME:setting=value,...)"
        )


def expected_learner_params(
    spec: RunSpec, kind: str | None = None
) -> tuple[dict, dict, tuple[str, ...]]:
    """What a stored run's ``learner.params`` must equal to be reused: the settings this version
    gives the key's learner (or the registered learner ``kind``) on its robot, its class's
    defaults (a setting added after a run was made is at its default there) and the
    task-derived settings not compared. From the learner's declared settings (no robot or
    trajectory built); a learner that declares none is built."""
    kind = spec.learner if kind is None else kind
    declared = declared_settings(spec.target, kind)
    if declared is not None:
        params, skip = declared
        defaults = LEARNERS.get(kind).estimator().get_params()
        return json.loads(json_text(params)), json.loads(json_text(defaults)), skip
    params, defaults = json.loads(_built_learner_params(spec.target, spec.star, spec.planar,
                                                        kind))  # fmt: skip
    return params, defaults, ()


@functools.lru_cache(maxsize=256)
def _built_learner_params(target: str, star: str, planar: bool, learner: str) -> str:
    robot = load_robot(target)
    traj = star_trajectory(robot, target, star_key(target, star, planar))
    model = make_learner(target, traj, learner)
    return json_text([model.get_params(), type(model)().get_params()])


def _same(a, b) -> bool:
    """Equal as stored in JSON, floats to 1e-9 relative (their last digit may differ between
    NumPy versions)."""
    if isinstance(a, dict) or isinstance(b, dict):
        return isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys() and all(
            _same(a[k], b[k]) for k in a
        )
    if isinstance(a, list | tuple) or isinstance(b, list | tuple):
        return (
            isinstance(a, list | tuple)
            and isinstance(b, list | tuple)
            and len(a) == len(b)
            and all(_same(x, y) for x, y in zip(a, b, strict=True))
        )
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if _is_number(a) and _is_number(b):
        return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    return a == b


def _short(v) -> str:
    text = json.dumps(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)
