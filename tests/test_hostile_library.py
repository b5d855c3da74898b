"""Hostile input to the library (issue 14): every case must end in one clear line, write nothing
and never reach a numba kernel or MuJoCo with something that could crash them."""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import zipfile

import mujoco
import numpy as np
import pytest

from interrobot.exceptions import (
    InvalidInputError,
    InvalidModelError,
    InvalidParameterError,
    NotFittedError,
)
from interrobot.learners import _lwpr_kernels as K
from interrobot.learners._lwpr_file import ADDED_SETTINGS
from interrobot.learners.lwpr import LWPR, load
from interrobot.robots.robot import Robot
from interrobot.robots.spec import PIDGains

from .conftest import PID, TWO_LINK_XML


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg, msg
    return msg


def _listing(folder) -> list[str]:
    return sorted(os.listdir(folder))


# ------------------------------------------------------------------ 1. LWPR.load


@pytest.fixture(scope="module")
def lwpr_model() -> LWPR:
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(300, 3))
    return LWPR(init_D=20.0).fit(X, np.sin(X).sum(axis=1))


@pytest.fixture
def saved(tmp_path, lwpr_model) -> str:
    path = str(tmp_path / "model.npz")
    lwpr_model.save(path)
    return path


def _arrays(path: str) -> dict[str, np.ndarray]:
    with np.load(path) as f:
        return dict(f)


def _edited(path: str, keep_checksum: bool = False, **changes) -> str:
    """A copy of the file with some arrays replaced, as an old file (no checksum) by default."""
    arrays = _arrays(path)
    arrays.pop("__sha256__", None)  # the storage layer's checksum (tested in test_store.py)
    if not keep_checksum:
        del arrays["sha256"]
    for key, change in changes.items():
        arrays[key] = change(arrays[key]) if callable(change) else change
    out = os.path.join(os.path.dirname(path), "edited.npz")
    np.savez(out, **arrays)
    return out


def _meta(change):
    def edit(a):
        meta = json.loads(str(a))
        change(meta)
        return np.array(json.dumps(meta))

    return edit


def _load_fails(path: str) -> str:
    folder = os.path.dirname(path)
    before = _listing(folder)
    with pytest.raises(InvalidInputError) as exc:
        load(path)
    assert _listing(folder) == before
    return _one_line(exc)


def _as_version(version):
    """A meta edit: the file as ``version`` wrote it, without the parameters added since."""
    def edit(m):
        m.update(version=version)
        for since, name, *_ in ADDED_SETTINGS:
            if since > version:
                del m["params"][name]
    return edit


@pytest.mark.parametrize("version, slots", [(2, K.F_REGRESSION), (3, K.F_FALLBACK)])
def test_lwpr_older_files_load_with_the_settings_they_had(saved, lwpr_model, version, slots):
    """Files written before the regression and add_rule settings (version 2) or the fallback
    (version 3), without those parameters and fprm slots, load as the PLS, "count", "zero"
    models they are and predict exactly as before."""
    old = _edited(saved, meta_json=_meta(_as_version(version)), fprm=lambda f: f[:slots])
    model = load(old)
    assert (model.regression, model.add_rule, model.fallback) == ("pls", "count", "zero")
    assert model._s_fprm.shape == (K.NFPRM,) and model._s_fprm[K.F_FALLBACK] == K.FALLBACK_ZERO
    X = np.random.default_rng(1).uniform(-1, 1, size=(50, 3))
    np.testing.assert_array_equal(model.predict(X), lwpr_model.predict(X))


def test_lwpr_newer_file_versions_are_refused(saved):
    newer = _edited(saved, meta_json=_meta(lambda m: m.update(version=5)))
    assert _load_fails(newer).endswith(
        "meta_json: format 'interrobot-lwpr' version 5, expected 'interrobot-lwpr' version 2 to 4"
    )


def test_lwpr_rls_model_round_trips_and_edits_are_refused(tmp_path):
    X = np.random.default_rng(2).uniform(-1, 1, size=(300, 3))
    y = np.sin(2 * X[:, 0]) + X[:, 1] * X[:, 2]
    model = LWPR(init_D=5.0, regression="rls", init_S2=0.01).fit(X, y)
    path = str(tmp_path / "rls.npz")
    model.save(path)
    back = load(path)
    assert back.regression == "rls"
    np.testing.assert_array_equal(back.predict(X[:40]), model.predict(X[:40]))
    back.partial_fit(X[:20], y[:20])  # and it goes on learning as the original would
    model.partial_fit(X[:20], y[:20])
    np.testing.assert_array_equal(back.predict(X[:40]), model.predict(X[:40]))
    nreg = _edited(path, rf_int=lambda a: np.where(np.arange(a.shape[-1]) == K.NREG, 2, a))
    assert _load_fails(nreg).endswith("rf_int: an rls RF has one regression (projection count 1)")
    grad = _edited(path, fprm=lambda f: np.where(np.arange(len(f)) == K.F_DIST_GRAD, 1.0, f))
    assert "fprm: regression='rls' needs dist_gradient='leading'" in _load_fails(grad)


def test_lwpr_saved_file_has_checksum_and_old_files_without_it_load(saved, lwpr_model):
    assert re.fullmatch("[0-9a-f]{64}", str(_arrays(saved)["sha256"]))
    X = np.random.default_rng(1).uniform(-1, 1, size=(50, 3))
    for path in (saved, _edited(saved)):
        np.testing.assert_array_equal(load(path).predict(X), lwpr_model.predict(X))


INVALID = "edited.npz: invalid interrobot-lwpr file: "
EDITS = {
    "n_features_in=5": (
        dict(meta_json=_meta(lambda m: m.update(n_features_in=5))),
        "meta_json: n_features_in=5, n_outputs=1 do not match the arrays (rf_c has shape "
        "(1, {n_rf}, 3), norm_in (3,), norm_out (1,))",
    ),
    "params w_gen=5.0": (
        dict(meta_json=_meta(lambda m: m["params"].update(w_gen=5.0))),
        "meta_json: params: The 'w_gen' parameter of LWPR must be a float in the range (0.0, 1.0)."
        " Got 5.0 instead.",
    ),
    "params unknown name": (
        dict(meta_json=_meta(lambda m: m["params"].update(speed=1))),
        "meta_json: params: unexpected or missing names ['speed']",
    ),
    "fprm w_gen=5.0": (
        dict(fprm=lambda f: np.r_[5.0, f[1:]]),
        "fprm: The 'w_gen' parameter of LWPR must be a float in the range (0.0, 1.0). Got 5.0 "
        "instead.",
    ),
    "fprm kernel=7": (
        dict(fprm=lambda f: np.where(np.arange(len(f)) == K.F_KERNEL, 7.0, f)),
        "fprm: kernel (slot 12) must be 0 or 1; got 7.0",
    ),
    "fprm fallback=0.5": (
        dict(fprm=lambda f: np.where(np.arange(len(f)) == K.F_FALLBACK, 0.5, f)),
        "fprm: fallback (slot 16) must be 0 or 1; got 0.5",
    ),
    "NaN in rf_c": (dict(rf_c=lambda c: c * np.nan), "rf_c: has non-finite values (NaN or inf)"),
    "rf_c wrong shape": (
        dict(rf_c=lambda c: c[:, :, :2]),
        "rf_c: has shape (1, {n_rf}, 2), expected (1, {n_rf}, 3) (n_features_in=3, n_outputs=1, "
        "{n_rf} RF slots)",
    ),
    "rf_mat wrong shape": (
        dict(rf_mat=lambda c: c[:, :10]),
        "rf_mat: has shape (1, 10, 8, 3, 3), expected (1, {n_rf}, 8, 3, 3) (n_features_in=3, "
        "n_outputs=1, {n_rf} RF slots)",
    ),
    "n_rf beyond slots": (
        dict(n_rf=lambda c: c + 100),
        "n_rf: RF counts [{n_rf100}] must be in [0, {n_rf}] (the RF slots)",
    ),
    "projections 0": (
        dict(rf_int=lambda c: c * 0),
        "rf_int: number of projections must be in [1, 3] for every RF in use",
    ),
    "projections > n": (
        dict(rf_int=lambda c: c * 0 + 9),
        "rf_int: number of projections must be in [1, 3] for every RF in use",
    ),
    "float32": (
        dict(rf_vec=lambda c: c.astype(np.float32)),
        "rf_vec: has dtype <f4, expected float64",
    ),
    "big-endian": (dict(rf_c=lambda c: c.astype(">f8")), "rf_c: has dtype >f8, expected float64"),
    "int as float": (dict(n_rf=lambda c: c.astype(float)), "n_rf: has dtype <f8, expected int64"),
    "negative norm_in": (
        dict(norm_in=lambda c: -c),
        "norm_in: norm_in must be a positive finite scalar or (3,) array (one scale per input); "
        "got array([-1., -1., -1.])",
    ),
    "init_M not factor": (
        dict(init_M=lambda c: 2 * c),
        "init_M: is not the Cholesky factor of init_D (init_D = init_Mᵀ init_M)",
    ),
    "rf_md not diagonal": (dict(rf_md=lambda c: c + 1), "rf_md: must equal the diagonal of rf_M"),
    "lambda > 1": (
        dict(rf_vec=lambda c: np.where(np.arange(K.NVEC_FILE)[:, None] == K.LAM, 2.0, c)),
        "rf_vec: forgetting factors must be in (0, 1]",
    ),
    "negative count": (
        dict(gstat=lambda c: np.r_[-1.0, c[1:]]),
        "gstat: sample count must be a whole number >= 0; got -1.0",
    ),
    "meta not JSON": (dict(meta_json=np.array("{oops")), "meta_json: not JSON: Expecting "
                      "property name enclosed in double quotes: line 1 column 2 (char 1)"),
}


@pytest.mark.parametrize("case", EDITS, ids=list(EDITS))
def test_lwpr_load_refuses_edited_field(saved, case):
    changes, expected = EDITS[case]
    n_rf = _arrays(saved)["rf_c"].shape[1]
    expected = expected.replace("{n_rf}", str(n_rf)).replace("{n_rf100}", str(n_rf + 100))
    assert _load_fails(_edited(saved, **changes)) == os.path.join(
        os.path.dirname(saved), INVALID + expected
    )


def test_lwpr_load_refuses_edit_behind_checksum(saved):
    edit = _meta(lambda m: m["params"].update(w_gen=0.2))
    path = _edited(saved, keep_checksum=True, meta_json=edit)
    assert _load_fails(path).endswith(
        INVALID + "sha256: does not match the content (the file was changed)"
    )


def _write(path: str, data: bytes) -> str:
    with open(path, "wb") as f:
        f.write(data)
    return path


def test_lwpr_load_refuses_foreign_files(tmp_path, saved):
    data = open(saved, "rb").read()
    text = _write(str(tmp_path / "t.npz"), b"hello\n")
    empty = _write(str(tmp_path / "e.npz"), b"")
    half = _write(str(tmp_path / "h.npz"), data[: len(data) // 2])
    npy = str(tmp_path / "a.npy")
    np.save(npy, np.zeros(3))
    other = str(tmp_path / "o.npz")
    np.savez(other, x=np.zeros(3))
    squeezed = str(tmp_path / "c.npz")  # compressed as save writes it since issue 27: loads
    np.savez_compressed(squeezed, **_arrays(saved))
    X = np.random.default_rng(1).uniform(-1, 1, size=(20, 3))
    np.testing.assert_array_equal(load(squeezed).predict(X), load(saved).predict(X))
    bzip = str(tmp_path / "b.npz")  # another compression than DEFLATE
    with zipfile.ZipFile(bzip, "w", zipfile.ZIP_BZIP2) as zf:
        for name, a in _arrays(saved).items():
            buf = io.BytesIO()
            np.save(buf, a)
            zf.writestr(name + ".npy", buf.getvalue())
    pickled = str(tmp_path / "p.npz")
    np.savez(pickled, **{**_arrays(saved), "rf_c": np.array([object()], dtype=object)})
    not_zip = "not a NumPy .npz archive: File is not a zip file"
    cases = {
        text: not_zip,
        empty: "file: it is empty",
        half: not_zip,
        npy: not_zip,
        other: "meta_json: missing",
        bzip: "gstat: not stored or DEFLATE-compressed, or larger than the file can hold (a forged "
        "size)",
        pickled: "rf_c: unreadable: it holds Python objects",
    }
    for path, why in cases.items():
        msg = _load_fails(path)
        assert msg == f"{path}: not an interrobot-lwpr file ({why})" or msg.startswith(
            f"{path}: not an interrobot-lwpr file (file: {why}"
        ), msg


def test_a_member_declaring_more_than_deflate_can_expand_is_refused():
    """Reading a member allocates what it declares: a forged size is refused before."""
    from interrobot.learners._lwpr_file import DEFLATE_MAX_RATIO, member_size_ok

    info = zipfile.ZipInfo("rf_mat.npy")
    info.compress_type, info.compress_size = zipfile.ZIP_DEFLATED, 1000
    info.file_size = DEFLATE_MAX_RATIO * 1000
    assert member_size_ok(info, 5000)
    info.file_size = DEFLATE_MAX_RATIO * 1000 + 65
    assert not member_size_ok(info, 5000)
    info.file_size = 10
    assert not member_size_ok(info, 999)  # compressed data larger than the file
    info.compress_type, info.file_size = zipfile.ZIP_STORED, 6000
    assert not member_size_ok(info, 5000) and member_size_ok(info, 6000)


def test_lwpr_load_truncated_at_every_length_fails_cleanly(tmp_path, saved):
    data = open(saved, "rb").read()
    path = str(tmp_path / "cut.npz")
    for n in range(0, len(data), 997):
        _write(path, data[:n])
        assert _load_fails(path).startswith(f"{path}: not an interrobot-lwpr file (")


def test_lwpr_load_bit_flips_fail_cleanly_or_change_nothing(tmp_path, saved, lwpr_model):
    """Flip one bit at every 7th byte: each file is refused in one line, or (a flip in a zip
    header field nobody reads, e.g. a time stamp) loads the identical model."""
    data = open(saved, "rb").read()
    path = str(tmp_path / "flip.npz")
    X = np.random.default_rng(2).uniform(-1, 1, size=(30, 3))
    refused = 0
    for i in range(0, len(data), 7):
        flipped = bytearray(data)
        flipped[i] ^= 0x10
        _write(path, bytes(flipped))
        try:
            model = load(path)
        except InvalidInputError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(path)
            refused += 1
        else:
            np.testing.assert_array_equal(model.predict(X), lwpr_model.predict(X))
    assert refused > 0.9 * len(range(0, len(data), 7))


def test_lwpr_load_folder_and_missing_file(tmp_path):
    with pytest.raises(IsADirectoryError, match="is a folder, not an LWPR model file"):
        load(tmp_path)
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "none.npz")


def test_lwpr_save_refuses_invalid_params_and_writes_nothing(tmp_path, lwpr_model):
    with pytest.raises(NotFittedError):
        LWPR().save(tmp_path / "a.npz")
    model = LWPR(init_D=20.0).fit(np.zeros((3, 3)), np.zeros(3))
    model.set_params(w_gen=5.0)
    with pytest.raises(InvalidParameterError) as exc:
        model.save(tmp_path / "b.npz")
    assert _one_line(exc) == (
        "The 'w_gen' parameter of LWPR must be a float in the range (0.0, 1.0). Got 5.0 instead."
    )
    assert _listing(tmp_path) == []


# ------------------------------------------------------------------ 3. robots and MJCF

ASSETS = os.path.join(os.path.dirname(__file__), "..", "src", "interrobot", "robots", "assets")


def _xml(tmp_path, extra: str = "", actuator: str | None = None) -> str:
    """The conftest's two-link arm with extra top-level MJCF elements."""
    xml = TWO_LINK_XML.replace("</mujoco>", extra + "\n</mujoco>")
    if actuator is not None:
        xml = xml.replace('<motor joint="j2" ctrlrange="-40 40"/>', actuator)
    path = tmp_path / "arm.xml"
    path.write_text(xml)
    return str(path)


COUPLINGS = {
    "joint equality": (
        '<equality><joint name="couple" joint1="j1" joint2="j2"/></equality>',
        "equality constraints (joint couple)",
    ),
    "weld": ('<equality><weld body1="l2"/></equality>', "equality constraints (weld #0)"),
    "connect": (
        '<equality><connect name="pin" body1="l2" anchor="0 0 0.1"/></equality>',
        "equality constraints (connect pin)",
    ),
}
TENDONS = {
    "stiff tendon": '<tendon><fixed name="t" stiffness="5"><joint joint="j1" coef="1"/>'
    '<joint joint="j2" coef="-1"/></fixed></tendon>',
    "limited tendon": '<tendon><fixed name="t" range="-0.1 0.1"><joint joint="j1" coef="1"/>'
    '<joint joint="j2" coef="1"/></fixed></tendon>',
}


@pytest.mark.parametrize("case", COUPLINGS, ids=list(COUPLINGS))
def test_mjcf_with_equality_constraint_is_refused(tmp_path, case):
    extra, what = COUPLINGS[case]
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(_xml(tmp_path, extra), ee_site="ee", pid=PID)
    assert _one_line(exc) == (
        f"model 'arm' has {what}: they couple joints or bodies, which the per-joint controller "
        "cannot handle; remove them"
    )


@pytest.mark.parametrize("case", TENDONS, ids=list(TENDONS))
def test_mjcf_with_coupling_tendon_is_refused(tmp_path, case):
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(_xml(tmp_path, TENDONS[case]), ee_site="ee", pid=PID)
    assert _one_line(exc) == (
        "model 'arm' has tendons ['t'] with limits, springs, damping, friction or armature: they "
        "couple joints, which the per-joint controller cannot handle; remove them"
    )


def test_mjcf_passive_tendon_is_accepted(tmp_path):
    tendon = '<tendon><fixed name="t"><joint joint="j1" coef="1"/></fixed></tendon>'
    assert Robot.from_mjcf(_xml(tmp_path, tendon), ee_site="ee", pid=PID).n_dof == 2


def test_mjcf_filtered_actuator_is_refused(tmp_path):
    general = '<general joint="j2" dyntype="filter" dynprm="0.05" ctrlrange="-40 40"/>'
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(_xml(tmp_path, actuator=general), ee_site="ee", pid=PID)
    assert _one_line(exc) == (
        "model 'arm': actuators ['#1'] have activation dynamics (dyntype): a Robot needs plain "
        "torque motors"
    )


# An actuator is matched to its joint by its transmission, not by its place in the list.
_MOTORS = '<motor joint="j1" ctrlrange="-40 40"/>\n    <motor joint="j2" ctrlrange="-40 40"/>'


def _arm_with(tmp_path, actuators: str, extra: str = "") -> str:
    path = tmp_path / "arm.xml"
    xml = TWO_LINK_XML.replace(_MOTORS, actuators)
    path.write_text(xml.replace("</mujoco>", extra + "</mujoco>"))
    return str(path)


def test_mjcf_actuators_out_of_joint_order_drive_their_joints(tmp_path):
    j1, j2 = '<motor joint="j1" ctrlrange="-40 40"/>', '<motor joint="j2" ctrlrange="-7 7"/>'
    ordered = Robot.from_mjcf(_arm_with(tmp_path, j1 + j2), ee_site="ee", pid=PID)
    swapped = Robot.from_mjcf(_arm_with(tmp_path, j2 + j1), ee_site="ee", pid=PID)
    np.testing.assert_array_equal(swapped.torque_limits, [40.0, 7.0])
    for robot in (ordered, swapped):
        robot.reset(np.array([0.3, -0.4]))
        s = robot.step(np.array([1.0, 9.0]), np.array([0.3, -0.4]), np.zeros(2))
        assert s.tau[1] == 7.0  # the second joint's torque is clipped at its own limit
        for _ in range(20):
            robot.step(np.array([1.0, -2.0]), np.array([0.3, -0.4]), np.zeros(2))
    np.testing.assert_array_equal(ordered.q, swapped.q)


@pytest.mark.parametrize(
    "actuators, message",
    [
        ('<motor name="a" joint="j1" ctrlrange="-1 1"/><motor name="b" joint="j1" '
         'ctrlrange="-1 1"/><motor name="c" joint="j2" ctrlrange="-1 1"/>',
         "model 'arm': joint 'j1' is driven by 2 actuators ['a', 'b']: a Robot needs exactly one "
         "torque motor per hinge joint (remove all but one)"),
        ('<motor name="a" joint="j1" ctrlrange="-1 1"/>',
         "model 'arm': joint 'j2' is driven by 0 actuators []: a Robot needs exactly one torque "
         "motor per hinge joint"),
        ('<motor name="a" joint="j1" ctrlrange="-1 1"/><motor name="t2" tendon="t" '
         'ctrlrange="-1 1"/>',
         "model 'arm': actuator 't2' drives tendon 't' (joints ['j2']), not a joint: a Robot "
         "needs one torque motor on each hinge joint (joint=\"...\" in the actuator)"),
        ('<motor name="a" joint="j1" ctrlrange="-1 1"/><motor name="s" site="ee" '
         'gear="1 0 0 0 0 0" ctrlrange="-1 1"/>',
         "model 'arm': actuator 's' has a site transmission, not a joint: a Robot needs one "
         "torque motor on each hinge joint (joint=\"...\" in the actuator)"),
    ],
    ids=["two on one joint", "a joint without", "through a tendon", "at a site"],
)
def test_mjcf_actuators_not_one_per_joint_are_refused_naming_them(tmp_path, actuators, message):
    tendon = '<tendon><fixed name="t"><joint joint="j2" coef="2"/></fixed></tendon>'
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(_arm_with(tmp_path, actuators, tendon), ee_site="ee", pid=PID)
    assert _one_line(exc) == message


@pytest.mark.parametrize(
    "gains, expected",
    [
        (dict(p=-1.0, i=0.0, d=0.1), "PID gain p must be a finite number >= 0 [N·m/rad] or a "
         "sequence of them (one per joint); got -1.0"),
        (dict(p=1.0, i=float("nan"), d=0.1), "PID gain i must be a finite number >= 0 "
         "[N·m/(rad·s)] or a sequence of them (one per joint); got nan"),
        (dict(p=1.0, i=0.0, d=[0.1, -0.1]), "PID gain d must be a finite number >= 0 [N·m·s/rad] "
         "or a sequence of them (one per joint); got [0.1, -0.1]"),
        (dict(p="abc", i=0.0, d=0.1), "PID gain p must be a finite number >= 0 [N·m/rad] or a "
         "sequence of them (one per joint); got 'abc'"),
        (dict(p=True, i=0.0, d=0.1), "PID gain p must be a finite number >= 0 [N·m/rad] or a "
         "sequence of them (one per joint); got True"),
    ],
)
def test_pid_gains_must_be_finite_and_non_negative(gains, expected):
    with pytest.raises(InvalidParameterError) as exc:
        PIDGains(**gains)
    assert _one_line(exc) == expected


def test_pid_gains_per_joint():
    model = mujoco.MjModel.from_xml_string(TWO_LINK_XML)
    robot = Robot(model, ee_site="ee", pid=PIDGains(p=[5.0, 3.0], i=0.01, d=(0.1, 0.2)))
    np.testing.assert_array_equal(robot.model.actuator_biasprm[:, 1], [-5.0, -3.0])
    with pytest.raises(InvalidParameterError) as exc:
        Robot(model, ee_site="ee", pid=PIDGains(p=[5.0, 3.0, 1.0], i=0.01, d=0.1))
    assert _one_line(exc) == (
        "PID gain p of 'robot' has 3 values but the arm has 2 joints: give one value, or one per "
        "joint"
    )
    with pytest.raises(InvalidParameterError) as exc:
        Robot(model, ee_site="ee", pid=(5.0, 0.01, 0.1))
    assert _one_line(exc) == (
        "pid of 'robot' must be a PIDGains(p=..., i=..., d=...); got (5.0, 0.01, 0.1)"
    )


def test_per_joint_equal_gains_track_like_scalar_gains():
    model = mujoco.MjModel.from_xml_string(TWO_LINK_XML)
    home = np.array([0.5, 1.2])
    results = []
    for pid in (PID, PIDGains(p=[PID.p] * 2, i=[PID.i] * 2, d=[PID.d] * 2)):
        robot = Robot(model, ee_site="ee", pid=pid, home=home)
        results.append([robot.step(np.zeros(2), home + 0.05, np.zeros(2)).tau for _ in range(5)])
    assert np.abs(results[0]).max() > 0.1
    np.testing.assert_array_equal(results[0], results[1])


@pytest.mark.parametrize(
    "limits, expected",
    [
        ([1.0, 2.0], "must be a scalar or have shape (3,), one per actuated joint; got shape (2,)"),
        ("abc", "must be a number or one number per joint [N·m]; got 'abc'"),
        ([1.0, "x", 2.0], "must be a number or one number per joint [N·m]; got [1.0, 'x', 2.0]"),
        ([1.0, -2.0, 3.0], "must be finite and > 0 [N·m]; got [1.0, -2.0, 3.0]"),
        (float("inf"), "must be finite and > 0 [N·m]; got [inf, inf, inf]"),
        (0.0, "must be finite and > 0 [N·m]; got [0.0, 0.0, 0.0]"),
    ],
)
def test_torque_limits_shape_and_value(limits, expected):
    with pytest.raises(InvalidParameterError) as exc:
        Robot.from_mjcf(
            os.path.join(ASSETS, "arm3.xml"), ee_site="ee", pid=PID, torque_limits=limits
        )
    assert _one_line(exc) == "torque_limits of 'arm3' " + expected


def test_mjcf_folder_and_bad_path(tmp_path):
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(tmp_path, ee_site="ee", pid=PID)
    assert _one_line(exc) == f"MJCF path {str(tmp_path)!r} is a folder, not an MJCF file"
    with pytest.raises(InvalidParameterError) as exc:
        Robot.from_mjcf(None, ee_site="ee", pid=PID)
    assert _one_line(exc) == "MJCF path must be a file path; got None"


def test_ee_site_none_is_refused_without_crashing():
    """MuJoCo's binding passes None on as a NULL name and mj_name2id dereferences it (the
    interpreter died with SIGSEGV): run it in a child so a regression cannot kill the tests."""
    code = (
        "from interrobot.robots.robot import Robot; from interrobot.robots.spec import PIDGains\n"
        f"Robot.from_mjcf({os.path.join(ASSETS, 'arm3.xml')!r}, ee_site=None, "
        "pid=PIDGains(p=20, i=0.01, d=0.5))"
    )
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(__file__), "..", "src"))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert proc.stderr.strip().splitlines()[-1] == (
        "interrobot.exceptions.InvalidParameterError: ee_site of 'arm3' must be the name of a "
        "site (a non-empty string); got None; its sites are ['ee']"
    )
    for site in ("", 3):
        with pytest.raises(InvalidParameterError, match="must be the name of a site"):
            Robot.from_mjcf(os.path.join(ASSETS, "arm3.xml"), ee_site=site, pid=PID)


# ------------------------------------------------------------------ 2. overflowing scales

BEYOND = "beyond what LWPR can learn (1e+100 x {s}[{j}] = 1e+100): rescale it or set {s}"
BEYOND_X = BEYOND.replace("{s}", "norm_in")
BEYOND_Y = BEYOND.replace("{s}", "norm_out")


def _stream3(n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(n, 3))
    return X, np.sin(X).sum(axis=1)


def test_lwpr_fit_refuses_overflowing_y_and_stays_unfitted():
    X, y = _stream3()
    model = LWPR()
    with pytest.raises(InvalidInputError) as exc:
        model.fit(X, y * 1e300)
    peak = np.abs(y * 1e300).max()
    assert _one_line(exc) == f"y column 0 has a value of magnitude {peak:.3g}, " + BEYOND_Y.format(
        j=0
    )
    assert not hasattr(model, "n_features_in_")


def test_lwpr_refuses_overflowing_columns_everywhere():
    X, y = _stream3()
    model = LWPR().fit(X, y)
    before = model.predict(X)
    big = X.copy()
    big[5, 2] = 3e200
    x_msg = "X column 2 has a value of magnitude 3e+200, " + BEYOND_X.format(j=2)
    calls = [
        lambda: model.partial_fit(big, y),
        lambda: model.update_one(big[5], 1.0),
        lambda: model.partial_fit(big[5], 1.0),
        lambda: model.predict(big),
        lambda: model.predict(big[5]),
        lambda: model.predict_one(big[5]),
        lambda: model.predict_one(big[5], return_conf=True),
    ]
    for call in calls:
        with pytest.raises(InvalidInputError) as exc:
            call()
        assert _one_line(exc) == x_msg
    with pytest.raises(InvalidInputError) as exc:
        model.update_one(X[0], 2e150)
    assert _one_line(exc) == "y column 0 has a value of magnitude 2e+150, " + BEYOND_Y.format(j=0)
    np.testing.assert_array_equal(model.predict(X), before)  # unchanged by the refused calls
    assert model.n_data_ == len(X)


def test_lwpr_scale_limit_follows_norm_in_and_nan_keeps_its_message():
    X, y = _stream3()
    model = LWPR(norm_in=[1.0, 1.0, 1e110], init_D=1.0).fit(X * [1, 1, 1e105], y)
    model.update_one(X[0] * [1, 1, 1e105], 0.5)  # 1e105 < 1e100 x norm_in[2]
    with pytest.raises(InvalidInputError) as exc:
        model.update_one(np.array([np.nan, 0.0, 0.0]), 0.5)
    assert _one_line(exc) == "X must be finite (no NaN or inf)"


@pytest.mark.parametrize("which", ["source", "target"])
@pytest.mark.parametrize("make", ["pa", "lpa"])
def test_transfer_maps_refuse_overflowing_columns(which, make):
    from interrobot.transfer.lpa import LocalProcrustes
    from interrobot.transfer.pca_pa import PCAProcrustes

    rng = np.random.default_rng(4)
    Xs = rng.normal(size=(200, 4))
    Xt = Xs @ rng.normal(size=(4, 3))
    name = f"X_{which}"
    data = {"source": Xs.copy(), "target": Xt.copy()}
    data[which][17, 1] = 1e200
    model = PCAProcrustes(latent_dim=2) if make == "pa" else LocalProcrustes(latent_dim=2)
    with pytest.raises(InvalidInputError) as exc:
        model.fit(data["source"], data["target"])
    assert _one_line(exc) == (
        f"{name} column 1 has a value of magnitude 1e+200 (row 17), beyond 1e+100: its squares "
        "would overflow; rescale the column"
    )
    assert not hasattr(model, "n_features_source_")
    if which == "source":
        model.fit(Xs, Xt)
        with pytest.raises(InvalidInputError, match="X_source column 1 has a value of magnitude"):
            model.transform(data["source"])


def test_transfer_result_check_names_the_column():
    from interrobot.transfer.base import check_result

    Y = np.zeros((3, 4))
    Y[2, 3] = np.inf
    with pytest.raises(InvalidInputError) as exc:
        check_result(Y, "X_target")
    assert _one_line(exc) == (
        "the mapped X_target overflowed (non-finite) in column 3, first at row 2: the input is "
        "too far outside the range of the training data"
    )


# ------------------------------------------------------------------ 5. numba's private option


def _numba_fix() -> str:
    import numba

    return (
        f"numba {numba.__version__}: the LWPR kernels rely on numba's private option _nrt=False "
        "(no reference counting when arrays are passed to helpers: 2.5-7x faster, "
        "docs/reliability.md); keep numba in the tested range of pyproject.toml or rework the "
        "kernels so they do not need it"
    )


def test_numba_private_nrt_option_still_accepted_and_effective():
    from numba import njit

    from interrobot.learners import _lwpr_kernels as K

    def helper(a, i):
        return a[i]

    def kernel(a):
        s = 0.0
        for i in range(a.shape[0]):
            s += inner(a, i)
        return s

    try:
        inner = njit(_nrt=False)(helper)
        fast = njit(nogil=True, _nrt=False)(kernel)
        assert fast(np.arange(4.0)) == 6.0
    except Exception as exc:  # a removed option fails at compile time
        pytest.fail(f"{_numba_fix()} ({type(exc).__name__}: {exc})")
    ir = "".join(fast.inspect_llvm().values())
    assert "NRT_incref" not in ir, f"{_numba_fix()}: _nrt=False no longer disables NRT"
    # The control: with reference counting on, the same code does count (the check can fail).
    inner = njit(helper)
    counted = njit(kernel)
    counted(np.arange(4.0))
    assert "NRT_incref" in "".join(counted.inspect_llvm().values())
    for kernel_fn in (K.partial_fit_batch, K.predict_batch):
        assert kernel_fn.targetoptions.get("_nrt") is False, _numba_fix()


def test_numba_within_the_tested_range():
    import tomllib

    import numba

    with open(os.path.join(os.path.dirname(__file__), "..", "pyproject.toml"), "rb") as f:
        deps = tomllib.load(f)["project"]["dependencies"]
    spec = next(d for d in deps if d.startswith("numba"))
    have = tuple(int(p) for p in re.findall(r"\d+", numba.__version__)[:2])
    for op, version in re.findall(r"(>=|<)\s*([\d.]+)", spec):
        bound = tuple(int(p) for p in version.split(".")[:2])
        ok = have >= bound if op == ">=" else have < bound
        assert ok, f"numba is outside {spec!r}, the tested range: {_numba_fix()}"


# ------------------------------------------------------------------ 4. joint velocity limits


def _limited_xml(tmp_path, numerics: str) -> str:
    return _xml(tmp_path, f"<custom>{numerics}</custom>")


def test_velocity_limits_from_mjcf_and_argument(tmp_path):
    path = _limited_xml(tmp_path, '<numeric name="velocity_limit:j2" data="2.5"/>')
    robot = Robot.from_mjcf(path, ee_site="ee", pid=PID)
    np.testing.assert_array_equal(robot.velocity_limits, [np.inf, 2.5])
    robot = Robot.from_mjcf(path, ee_site="ee", pid=PID, velocity_limits=[1.0, 2.0])
    np.testing.assert_array_equal(robot.velocity_limits, [1.0, 2.0])
    from interrobot.robots import load_robot

    np.testing.assert_array_equal(load_robot("youbot").velocity_limits, [1.5708] * 5)


@pytest.mark.parametrize(
    "numerics, expected",
    [
        ('<numeric name="velocity_limit:j9" data="1"/>',
         "model 'arm': custom numeric 'velocity_limit:j9' names no joint of the model"),
        ('<numeric name="velocity_limit:j1" data="-1"/>',
         "model 'arm': custom numeric 'velocity_limit:j1' must hold one speed > 0 [rad/s]; got "
         "[-1.0]"),
        ('<numeric name="velocity_limit:j1" data="1 2"/>',
         "model 'arm': custom numeric 'velocity_limit:j1' must hold one speed > 0 [rad/s]; got "
         "[1.0, 2.0]"),
    ],
)
def test_bad_velocity_limit_in_mjcf(tmp_path, numerics, expected):
    with pytest.raises(InvalidModelError) as exc:
        Robot.from_mjcf(_limited_xml(tmp_path, numerics), ee_site="ee", pid=PID)
    assert _one_line(exc) == expected


@pytest.mark.parametrize("limits", [[1.0], -1.0, "abc", float("nan")])
def test_bad_velocity_limits_argument(tmp_path, limits):
    with pytest.raises(InvalidParameterError, match="velocity_limits of 'arm' must be"):
        Robot.from_mjcf(_xml(tmp_path), ee_site="ee", pid=PID, velocity_limits=limits)


def test_fast_star_is_reported_before_the_run(two_link, two_link_star):
    import warnings

    from interrobot.exceptions import VelocityLimitError, VelocityLimitWarning
    from interrobot.learning import learn_online
    from interrobot.trajectories import check_speed, joint_trajectory, peak_speeds, star_path

    traj = joint_trajectory(two_link, star_path(two_link_star))
    peak, _ = peak_speeds(traj)
    assert (peak > 0).all() and np.isclose(peak, np.abs(traj.qd).max(axis=0), rtol=0.05).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_speed(two_link, traj)  # no limit stated: silent
    model = mujoco.MjModel.from_xml_string(TWO_LINK_XML)
    slow = Robot(model, ee_site="ee", pid=PID, home=two_link.home, velocity_limits=0.5 * peak.max())
    j = int(peak.argmax())
    with pytest.warns(VelocityLimitWarning) as record:
        check_speed(slow, traj, what="two_link star")
    msg = str(record[0].message)
    assert "\n" not in msg and msg.startswith(
        f"two_link star: the desired speed of joint j{j + 1} reaches {peak[j]:.3g} rad/s at t="
    )
    more = int((peak > 0.5 * peak.max()).sum()) - 1
    suffix = f" (and {more} more joint(s))" if more else ""
    assert msg.endswith(f"above its velocity limit {0.5 * peak.max():.3g} rad/s{suffix}")
    with pytest.raises(VelocityLimitError) as exc:
        learn_online(slow, traj, LWPR(), 1, strict_speed=True)  # refused before any trial
    assert str(exc.value).startswith("robot trajectory: the desired speed of joint")


def test_star_speed_table_flags_the_youbot_planar_stars():
    from interrobot.scenarios import format_star_speeds, star_speeds

    rows = star_speeds(["youbot"])
    flags = {r["star"]: r["exceeds"] for r in rows}
    assert flags == {"1": False, "2": False, "p1": True, "p2": True}
    assert all(r["limit"] == 1.5708 for r in rows)
    lines = format_star_speeds(rows)
    assert lines[0].split() == ["robot", "star", "joint", "peak", "rad/s", "limit", "rad/s"]
    assert sum(line.endswith("EXCEEDS") for line in lines) == 2
