"""``interrobot offline`` (issue 25): readers, the prequential loop, nMSE, the baselines, the CLI.

The real data sets are never in the repository: every file here is written by the test."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import scipy.io
from sklearn.linear_model import Ridge

from interrobot import offline
from interrobot.cli import main
from interrobot.exceptions import InvalidInputError, InvalidParameterError
from interrobot.learners import LWPR
from interrobot.learners.base import nmse, pick_by_validation, validation_scores
from interrobot.learners.rff import ISSGPR
from interrobot.offline import fit_exact_gp, parse_columns, prequential, read_dataset


def _rows(n: int, seed: int = 0, n_in: int = 3):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, n_in))
    Y = np.column_stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 1], X[:, 2] ** 2 - X[:, 0]])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def _named(path, n_train=120, n_test=40, **extra):
    X, Y = _rows(n_train + n_test)
    arrays = dict(X_train=X[:n_train], Y_train=Y[:n_train], X_test=X[n_train:],
                  Y_test=Y[n_train:], **extra)  # fmt: skip
    if str(path).endswith(".mat"):
        scipy.io.savemat(path, arrays)
    else:
        np.savez(path, **arrays)
    return arrays


# -- readers -------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_named_layout(tmp_path, suffix):
    path = tmp_path / f"d{suffix}"
    Xh, Yh = _rows(30, seed=5)
    a = _named(path, X_hyper=Xh, Y_hyper=Yh)
    d = read_dataset(path)
    np.testing.assert_array_equal(d.X_train, a["X_train"])
    np.testing.assert_array_equal(d.Y_test, a["Y_test"])
    np.testing.assert_array_equal(d.hyper[1], Yh)
    assert (d.n_inputs, d.n_outputs, d.name) == (3, 2, "d")


def test_one_matrix_mat_with_columns_and_a_test_file(tmp_path):
    X, Y = _rows(100)
    M = np.hstack([Y[:, :1], X, Y[:, 1:]])  # outputs around the inputs
    scipy.io.savemat(tmp_path / "train.mat", {"sarcos_inv": M[:70]})
    scipy.io.savemat(tmp_path / "test.mat", {"sarcos_inv_test": M[70:]})
    d = read_dataset(tmp_path / "train.mat", "2-4", "1,5", test=tmp_path / "test.mat")
    np.testing.assert_array_equal(d.X_train, X[:70])
    np.testing.assert_array_equal(d.Y_train, Y[:70])
    np.testing.assert_array_equal(d.X_test, X[70:])
    assert d.hyper is None


def test_csv_with_header_keeps_the_last_rows_for_testing(tmp_path):
    X, Y = _rows(50)
    path = tmp_path / "log.csv"
    np.savetxt(path, np.hstack([X, Y]), delimiter=",", header="q,qd,qdd,tau1,tau2", comments="")
    d = read_dataset(path, "1-3", "4-5", test_share=0.2)
    assert (len(d.X_train), len(d.X_test)) == (40, 10)
    np.testing.assert_allclose(d.Y_test, Y[40:], rtol=1e-15)


def test_parse_columns():
    assert parse_columns("1-3,5") == [0, 1, 2, 4]
    for bad in ("0-3", "3-1", "a", "1,1", ""):
        with pytest.raises(InvalidParameterError, match="columns"):
            parse_columns(bad)


def _bad(tmp_path, match, *args, **arrays):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(InvalidInputError, match=match) as info:
        read_dataset(path, *args)
    assert "\n" not in str(info.value)


def test_bad_shapes_nan_rows_and_columns_are_one_line(tmp_path):
    X, Y = _rows(20)
    _bad(tmp_path, "X_train must be a 2-D", X_train=X[:, 0], Y_train=Y, X_test=X, Y_test=Y)
    _bad(tmp_path, "X_train has 20 rows but Y_train has 19", X_train=X, Y_train=Y[:19],
         X_test=X, Y_test=Y)  # fmt: skip
    _bad(tmp_path, "test part has 2 inputs", X_train=X, Y_train=Y, X_test=X[:, :2], Y_test=Y)
    Xn = X.copy()
    Xn[7, 1] = np.nan
    _bad(tmp_path, r"X_test has 1 row\(s\) with NaN .*row 8", X_train=X, Y_train=Y, X_test=Xn,
         Y_test=Y)  # fmt: skip
    _bad(tmp_path, "has 5 columns; --inputs/--outputs name column", "1-3", "4-6",
         m=np.hstack([X, Y]))  # fmt: skip
    _bad(tmp_path, r"column\(s\) \[3\] are both inputs and outputs", "1-3", "3-4",
         m=np.hstack([X, Y]))  # fmt: skip
    _bad(tmp_path, "needs --inputs and --outputs", m=np.hstack([X, Y]))
    _bad(tmp_path, "expected the arrays", "1-3", "4-5", a=X, b=Y)
    _bad(tmp_path, r"test output\(s\) \[2\] are constant", X_train=X, Y_train=Y, X_test=X,
         Y_test=np.column_stack([Y[:, 0], np.ones(20)]))  # fmt: skip


def test_unreadable_files(tmp_path):
    junk = tmp_path / "junk.mat"
    junk.write_bytes(b"not a mat file at all")
    with pytest.raises(InvalidInputError, match="not a readable .mat data file"):
        read_dataset(junk)
    with pytest.raises(InvalidInputError, match="expected a .mat, .npz, .csv file"):
        read_dataset(tmp_path / "data.txt")
    with pytest.raises(InvalidInputError, match="no such file"):
        read_dataset(tmp_path / "missing.npz")


# -- the loop and the score ----------------------------------------------------------------------


def test_prequential_matches_a_plain_loop():
    """Predict each row with the model of the rows before it, then learn it; twice."""
    X, Y = _rows(150)
    settings = dict(init_D=4.0, init_alpha=0.01)
    err, spent = prequential(LWPR(**settings), X, Y, passes=2)
    ref_model = LWPR(**settings)
    ref = []
    for _ in range(2):
        for x, y in zip(X, Y, strict=True):
            if ref:  # nothing to predict with before the first row
                ref.append((ref_model.predict(x[None, :])[0] - y) ** 2)
            else:
                ref.append(np.full(2, np.nan))
            ref_model.partial_fit(x[None, :], y[None, :])
    np.testing.assert_allclose(err, np.array(ref), rtol=1e-10, atol=1e-14)
    assert spent > 0


def test_prequential_through_a_stream_matches_a_plain_loop(monkeypatch):
    """I-SSGPR streams (learn_stream, here 200 rows a call): the same errors as one
    predict_one then update_one per row, over two passes; the progress counts every row."""
    monkeypatch.setattr(offline, "STREAM_ROWS", 200)
    X, Y = _rows(230)
    settings = dict(n_features=20, optimize=False, random_state=3)
    seen = []
    err, spent = prequential(ISSGPR(**settings), X, Y, passes=2, progress=seen.append)
    ref_model = ISSGPR(**settings)
    ref = [np.full(2, np.nan)]
    ref_model.update_one(X[0], Y[0])
    for i in range(1, 2 * len(X)):
        x, y = X[i % len(X)], Y[i % len(X)]
        ref.append((ref_model.predict_one(x) - y) ** 2)
        ref_model.update_one(x, y)
    np.testing.assert_allclose(err, np.array(ref), rtol=1e-9, atol=1e-13)
    assert sum(seen) == 2 * len(X) and spent > 0


def test_nmse_is_mse_over_the_variance_of_each_output():
    rng = np.random.default_rng(1)
    T = rng.standard_normal((50, 3)) * [1.0, 10.0, 0.1]
    P = T + rng.standard_normal((50, 3)) * 0.1
    want = [np.mean((P[:, j] - T[:, j]) ** 2) / np.mean((T[:, j] - T[:, j].mean()) ** 2)
            for j in range(3)]  # fmt: skip
    np.testing.assert_allclose(nmse(T, P), want, rtol=1e-12)
    assert nmse(T, np.tile(T.mean(axis=0), (50, 1))) == pytest.approx([1.0, 1.0, 1.0])
    with pytest.raises(InvalidInputError, match="constant"):
        nmse(np.ones((5, 1)), np.zeros((5, 1)))


def test_curve_is_windowed_mean_of_normalised_errors():
    err = np.vstack([[np.nan, np.nan], np.arange(10.0).reshape(5, 2)])
    c = offline.curve(err, np.array([1.0, 2.0]), window=2)
    e = (np.arange(10.0).reshape(5, 2) / [1.0, 2.0]).mean(axis=1)
    assert c["rows"] == [3, 5, 6]
    np.testing.assert_allclose(c["nmse"], [e[:2].mean(), e[2:4].mean(), e[4:].mean()])


# -- the baselines -------------------------------------------------------------------------------


def test_exact_gp_on_a_tiny_set(tmp_path):
    _named(tmp_path / "d.npz", n_train=150, n_test=50)
    d = read_dataset(tmp_path / "d.npz")
    gp = fit_exact_gp(d, seed=0, rows=100, hyper_rows=60)
    assert (gp["settings"]["rows"], gp["settings"]["hyper_rows"]) == (100, 60)
    score = nmse(d.Y_test, gp["predictions"])
    ridge = nmse(d.Y_test, offline.fit_ridge(d, 0)["predictions"])
    assert np.all(score < 0.01) and np.all(score < ridge)  # smooth, nearly noise-free
    again = fit_exact_gp(d, seed=0, rows=100, hyper_rows=60)
    np.testing.assert_array_equal(again["predictions"], gp["predictions"])


def test_exact_gp_reference_matches_the_posterior_mean_written_out(tmp_path):
    """With all rows and the kernel fixed, the GP's mean is k*ᵀ (K + σn² I)⁻¹ y."""
    _named(tmp_path / "d.npz", n_train=60, n_test=20)
    d = read_dataset(tmp_path / "d.npz")
    gp = fit_exact_gp(d, seed=0, rows=60, hyper_rows=60)
    sx = d.X_train.std(axis=0)
    for j, kern in enumerate(gp["settings"]["kernels"]):
        sf2, ell, sn2 = kern["signal_var"], np.array(kern["length_scale"]), kern["noise_var"]
        Z, Zt = d.X_train / sx, d.X_test / sx
        y = d.Y_train[:, j]
        mu, sd = y.mean(), y.std()

        def k(A, B, sf2=sf2, ell=ell):
            diff = (A[:, None, :] - B[None, :, :]) / ell
            return sf2 * np.exp(-0.5 * (diff**2).sum(-1))

        # sklearn adds alpha = 1e-10 to the diagonal
        alpha = np.linalg.solve(k(Z, Z) + (sn2 + 1e-10) * np.eye(len(Z)), (y - mu) / sd)
        np.testing.assert_allclose(mu + sd * k(Zt, Z) @ alpha, gp["predictions"][:, j],
                                   rtol=1e-7, atol=1e-9)  # fmt: skip


# -- settings and the whole command --------------------------------------------------------------


def test_settings_do_not_depend_on_the_test_rows(tmp_path):
    a = _named(tmp_path / "a.npz")
    np.savez(tmp_path / "b.npz", **{**a, "Y_test": a["Y_test"] * 3.0 + 1.0})
    runs = [offline.evaluate(read_dataset(tmp_path / f"{n}.npz"), ["lwpr", "issgpr", "lgp"],
                             tmp_path / f"out-{n}", baselines=(), progress=False)
            for n in "ab"]  # fmt: skip
    for name in ("lwpr", "issgpr", "lgp"):
        assert runs[0]["learners"][name]["settings"] == runs[1]["learners"][name]["settings"]
        assert runs[0]["learners"][name]["nmse"] != runs[1]["learners"][name]["nmse"]


def test_cli_end_to_end_and_rerun_reuses(tmp_path, capsys):
    _named(tmp_path / "d.npz")
    out = tmp_path / "out"
    args = ["offline", str(tmp_path / "d.npz"), "--learner", "lwpr", "--learner",
            "lgp:max_local=50", "--baselines", "ridge", "--out", str(out),
            "--seed", "3"]  # fmt: skip
    assert main(args) == 0
    results = json.loads((out / "results.json").read_text())
    assert list(results["learners"]) == ["lwpr", "lgp:max_local=50", "ridge"]
    lw = results["learners"]["lwpr"]
    assert len(lw["nmse"]) == 2 and lw["nmse_mean"] == pytest.approx(np.mean(lw["nmse"]))
    assert lw["updates_per_s"] > 0 and lw["receptive_fields"] and lw["model_bytes"] > 0
    assert results["learners"]["lgp:max_local=50"]["settings"]["max_local"] == 50
    assert (out / "prequential.png").stat().st_size > 0
    csv_rows = (out / "results.csv").read_text().splitlines()
    assert csv_rows[0].startswith("learner,kind,nmse_mean,nmse_1,nmse_2") and len(csv_rows) == 4
    assert "lwpr" in capsys.readouterr().out
    before = (out / "learners" / "lwpr.json").read_text()
    assert main(args) == 0  # the finished learners are reused, not recomputed
    assert (out / "learners" / "lwpr.json").read_text() == before
    assert results["code"] == offline.code_fingerprint()
    kept = json.loads(before)  # as if made by another version of the learners: recomputed
    kept["key"]["code"], kept["result"]["nmse_mean"] = "0" * 16, -1.0
    (out / "learners" / "lwpr.json").write_text(json.dumps(kept))
    assert main(args) == 0
    assert json.loads((out / "results.json").read_text())["learners"]["lwpr"]["nmse_mean"] > 0


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    X, Y = _rows(20)
    X[3, 0] = np.inf
    np.savez(tmp_path / "d.npz", X_train=X, Y_train=Y, X_test=X, Y_test=Y)
    assert main(["offline", str(tmp_path / "d.npz"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("interrobot: error: ") and "row 4" in err and "\n" not in err
    assert not os.path.exists(tmp_path / "o")
    _named(tmp_path / "good.npz")
    assert main(["offline", str(tmp_path / "good.npz"), "--learner", "lwpr", "--baselines", "svm",
                 "--out", str(tmp_path / "o")]) == 2  # fmt: skip
    assert "unknown baseline" in capsys.readouterr().err


@pytest.mark.parametrize("with_hyper", [False, True])
def test_validation_pick_is_a_plain_loops_choice(with_hyper):
    X, Y = _rows(200, seed=3)
    hyper = _rows(50, seed=4) if with_hyper else None
    alphas = (1e3, 1e-3, 10.0, 1e-3)  # the best twice: the earlier one wins

    def make(a):
        return Ridge(alpha=a)

    if with_hyper:
        (Xf, Yf), (Xv, Yv) = (X, Y), hyper
    else:  # the last fifth of the recorded rows
        (Xf, Yf), (Xv, Yv) = (X[:160], Y[:160]), (X[160:], Y[160:])
    scores = []
    for a in alphas:
        P = Ridge(alpha=a).fit(Xf, Yf).predict(Xv)
        scores.append(np.mean(np.mean((Yv - P) ** 2, axis=0) / Yv.var(axis=0)))
    expected = alphas[int(np.argmin(scores))]
    assert pick_by_validation(alphas, make, X, Y, hyper) == expected == 1e-3
    assert pick_by_validation(alphas[::-1][:3], make, X, Y, hyper) == 1e-3


def test_lgp_rule_chooses_w_gen_by_validation():
    from interrobot.learners.lgp import DATA_W_GEN, LocalGPR, lgp_data_settings

    X, Y = _rows(300, seed=5)
    settings = lgp_data_settings(X, Y, seed=0)
    assert settings["w_gen"] in DATA_W_GEN and settings["max_local"] == 100
    kernel = {k: v for k, v in settings.items() if k != "w_gen"}
    scores = []
    for w in DATA_W_GEN:
        P = LocalGPR(w_gen=w, **kernel).fit(X[:240], Y[:240]).predict(X[240:])
        scores.append(float(nmse(Y[240:], P).mean()))
    assert settings["w_gen"] == DATA_W_GEN[int(np.argmin(np.round(scores, 12)))]


def test_validation_ladder_stops_at_the_first_step_that_scores_worse():
    X, Y = _rows(200, seed=3)
    fitted = []

    def make(a):
        fitted.append(a)
        return Ridge(alpha=a)

    def score(a):
        P = Ridge(alpha=a).fit(X[:160], Y[:160]).predict(X[160:])
        return float(np.mean(np.mean((Y[160:] - P) ** 2, axis=0) / Y[160:].var(axis=0)))

    steps = (1e4, 1e3, 1e2, 1e-3, 1e5, 1e-6)  # better, better, ..., then worse at 1e5
    scores = [score(a) for a in steps]
    stop = next(i for i in range(1, len(steps)) if scores[i] > scores[i - 1])
    got = validation_scores(steps, make, X, Y, ladder=True, measure=lambda m, Xv: len(Xv))
    assert fitted == list(steps[: stop + 1])  # nothing beyond the first worse step is fitted
    assert [c for c, _, _ in got] == list(steps[: stop + 1])
    np.testing.assert_allclose([s for _, s, _ in got], scores[: stop + 1], rtol=1e-9)
    assert {n for _, _, n in got} == {40}  # measured on the 40 validation rows


def test_active_cost_counts_what_a_plain_loop_counts():
    from interrobot.learners import _lwpr_kernels as K
    from interrobot.learners.lwpr import EXTRA_PROJECTION_COST, active_cost, output_costs

    X, Y = _rows(300, seed=2)
    for kernel in ("gaussian", "bisquare"):
        model = LWPR(init_D=4.0, init_alpha=0.01, kernel=kernel, norm_in=X.std(axis=0),
                     add_threshold=0.99, init_S2=0.1).fit(X, Y)  # fmt: skip
        rows, code = X[::3], 0 if kernel == "gaussian" else 1
        want, fields = np.zeros(model.n_outputs_), 0
        for o in range(model.n_outputs_):
            for rf in model.receptive_fields(o):
                for x in rows / X.std(axis=0):
                    d = x - rf["c"]
                    if K._kernel_w(float(d @ rf["D"] @ d), code) > K.W_ACTIVE:
                        want[o] += 1 + EXTRA_PROJECTION_COST * (rf["nreg"] - 2)
                        fields += 1
        np.testing.assert_allclose(output_costs(model, rows, rows=len(rows)), want / len(rows))
        assert active_cost(model, rows, rows=len(rows)) == pytest.approx(want.sum() / len(rows))
        assert want.min() > 0
        assert fields < want.sum()  # some fields grew beyond their first two projections
        assert 0 < fields / len(rows) < sum(model.n_receptive_fields_)
    # rls fields: each counts its O(n²) update's cost (2 fields of 2 projections at 21 inputs).
    from interrobot.learners.lwpr import rls_field_cost

    assert (rls_field_cost(3), rls_field_cost(21), rls_field_cost(42)) == (1.0, 2.0, 8.0)
    X6 = np.hstack([X, X**2])  # 6 inputs
    model = LWPR(init_D=4.0, regression="rls", init_S2=0.1, norm_in=X6.std(axis=0)).fit(X6, Y)
    fields = sum(
        K._kernel_w(float((x - rf["c"]) @ rf["D"] @ (x - rf["c"])), 0) > K.W_ACTIVE
        for o in range(model.n_outputs_) for rf in model.receptive_fields(o)
        for x in X6[::3] / X6.std(axis=0)
    )  # fmt: skip
    got = active_cost(model, X6[::3], rows=len(X6[::3]))
    assert got == pytest.approx(fields * rls_field_cost(6) / len(X6[::3])) and fields > 0


def test_lwpr_rule_chooses_fields_along_two_ladders_within_the_cost_bound(monkeypatch):
    """The rule against a plain reimplementation: PLS and rls init_D ladders, then the ridge
    ladders at the best rls step within the bound, at three bounds."""
    from interrobot.learners import lwpr as lwpr_module
    from interrobot.learners.lwpr import (
        DATA_INIT_D,
        DATA_RLS_RIDGE,
        DATA_RLS_RIDGE_LADDERS,
        active_cost,
        data_settings,
        output_costs,
    )
    from interrobot.learners.rff import data_kernel

    X, Y = _rows(300, seed=5)
    X = X * [1.0, 5.0, 0.2]  # inputs of different spread: the standardised ones are the same
    ell = np.asarray(data_kernel(X, Y, 0)["length_scale"])
    shape = np.exp(np.log(ell).mean()) ** 2 / ell**2
    base = dict(init_alpha=0.01, fallback="nearest", norm_in=X.std(axis=0), norm_out=Y.std(axis=0))

    def fit(extra):  # settings, score, cost, and each output's cost and score
        model = LWPR(**extra, **base).fit(X[:240], Y[:240])
        each = nmse(Y[240:], model.predict(X[240:]))
        costs = output_costs(model, X[240:])
        return extra, float(each.mean()), active_cost(model, X[240:]), costs, each

    fitted = []
    rls = {"regression": "rls", "init_S2": DATA_RLS_RIDGE}
    for extra in ({}, rls):
        for ladder in (list(DATA_INIT_D), [list(d * shape) for d in DATA_INIT_D]):
            for i, c in enumerate(ladder):  # a plain ladder: in order, until a step is worse
                fitted.append(fit({"init_D": c, **extra}))
                if i and fitted[-1][1] > fitted[-2][1]:
                    break
    chosen, tried, kinds = set(), [], []
    for bound in (1e9, sorted(f[2] for f in fitted)[2], -1.0):  # all, some, none within
        monkeypatch.setattr(lwpr_module, "DATA_MAX_ACTIVE", bound)
        entries = list(fitted)
        rls_within = [f for f in fitted if "regression" in f[0] and f[2] <= bound]
        if rls_within:
            at, at_score = min(rls_within, key=lambda f: f[1])[:2]
            for ridges in DATA_RLS_RIDGE_LADDERS:  # down, then up, each until a step is worse
                before = at_score
                for r in ridges:
                    entries.append(fit({"init_D": at["init_D"], "regression": "rls",
                                        "init_S2": r}))  # fmt: skip
                    if entries[-1][1] > before:
                        break
                    before = entries[-1][1]
        within = [f for f in entries if f[2] <= bound]
        want = min(within, key=lambda f: f[1]) if within else min(entries, key=lambda f: f[2])
        # Each output's own best, if they differ, fit the bound together and validate better.
        picks = [min(within, key=lambda f, o=o: f[4][o]) for o in range(2)] if within else []
        own = (any(p is not want for p in picks) and sum(p[3][o] for o, p in enumerate(picks))
               <= bound and np.mean([p[4][o] for o, p in enumerate(picks)]) < want[1])  # fmt: skip
        settings = data_settings(X, Y, seed=0)
        per = settings["outputs"] if own else [settings]
        assert len(per) == (2 if own else 1) and (own or "outputs" not in settings)
        for o, (got, w) in enumerate(zip(per, picks if own else [want], strict=True)):
            w = dict(w[0])
            np.testing.assert_allclose(got.pop("init_D"), w.pop("init_D"), rtol=1e-12)
            assert {k: got[k] for k in set(got) - set(base)} == w
            assert got["init_alpha"] == 0.01 and got["fallback"] == "nearest"
            np.testing.assert_allclose(got["norm_in"], X.std(axis=0))
            np.testing.assert_allclose(got["norm_out"], Y.std(axis=0)[o] if own else Y.std(0))
        chosen.add(want[0].get("regression", "pls"))
        kinds.append(own)
        tried.append({f[0]["init_S2"] for f in entries if "init_S2" in f[0]})
    assert chosen == {"pls", "rls"}  # the bounds reach both kinds of field
    # The ridge ladders stop at a worse step (the first bound) and run to an end (the second).
    assert tried[:2] == [{1e-3, 1e-2, 0.1}, {1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0}]
    assert set(kinds) == {True, False}  # per-output settings at some bound, shared at another


def test_code_fingerprint_follows_the_sources_or_else_the_version(monkeypatch):
    import hashlib

    import interrobot

    here = offline.code_fingerprint()
    assert len(here) == 16 and here == offline.code_fingerprint()

    def unreadable(path):
        raise PermissionError(13, "Permission denied", path)

    monkeypatch.setattr(offline.os, "listdir", unreadable)
    want = hashlib.sha256(f"interrobot {interrobot.__version__}".encode()).hexdigest()[:16]
    assert offline.code_fingerprint() == want != here
