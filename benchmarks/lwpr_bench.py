"""LWPR throughput: cross 2D, a growing 6-input inverse-dynamics stream, and per-call costs.

Run:  .venv/bin/python benchmarks/lwpr_bench.py [--quick] [--repeats N] [--only NAME]
Cold numba cache (compile times):  NUMBA_CACHE_DIR=$(mktemp -d) ... --only first-call
Side by side with the reference C library (built outside the project, docs/lwpr.md "Speed"):
      ... --only cross --reference REF_DIR/lwpr_reference_driver

Prints one block per benchmark; the numbers in docs/lwpr.md come from this script. Timings on a
shared 2-core machine vary (up to 2x between identical runs), so each measurement is repeated and
the median reported; the first call in a fresh process (numba cache load, or compilation when the
cache is cold) is timed separately.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np

T_START = time.perf_counter()
from interrobot.learners.lwpr import LWPR  # noqa: E402 (timed import)

T_IMPORT = time.perf_counter() - T_START


def cross2d(X: np.ndarray) -> np.ndarray:
    return np.maximum.reduce(
        [
            np.exp(-10 * X[:, 0] ** 2),
            np.exp(-50 * X[:, 1] ** 2),
            1.25 * np.exp(-5 * (X[:, 0] ** 2 + X[:, 1] ** 2)),
        ]
    )


def two_link_inverse_dynamics(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Joint torques [N m] of a planar two-link arm under gravity: inputs (N, 2) each."""
    m1, m2, l1, r1, r2, i1, i2, g = 1.0, 0.8, 0.5, 0.25, 0.2, 0.03, 0.02, 9.81
    a = i1 + i2 + m1 * r1**2 + m2 * (l1**2 + r2**2)
    b = m2 * l1 * r2
    c = i2 + m2 * r2**2
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    g1 = (m1 * r1 + m2 * l1) * g * np.cos(q[:, 0]) + m2 * r2 * g * np.cos(q[:, 0] + q[:, 1])
    g2 = m2 * r2 * g * np.cos(q[:, 0] + q[:, 1])
    tau1 = (
        (a + 2 * b * c2) * qdd[:, 0]
        + (c + b * c2) * qdd[:, 1]
        - b * s2 * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2)
        + g1
    )
    tau2 = (c + b * c2) * qdd[:, 0] + c * qdd[:, 1] + b * s2 * qd[:, 0] ** 2 + g2
    return np.stack([tau1, tau2], axis=1)


def id_stream(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A 6-input stream (q, qd, qdd of two joints) along smooth random trajectories that keep
    visiting new states, so the model keeps creating receptive fields."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    q = np.zeros((n, 2))
    qd = np.zeros((n, 2))
    qdd = np.zeros((n, 2))
    for j in range(2):
        for _ in range(4):
            amp, f, ph = rng.uniform(0.2, 0.8), rng.uniform(0.05, 0.6), rng.uniform(0, 2 * np.pi)
            w = 2 * np.pi * f
            q[:, j] += amp * np.sin(w * t + ph)
            qd[:, j] += amp * w * np.cos(w * t + ph)
            qdd[:, j] += -amp * w**2 * np.sin(w * t + ph)
    X = np.hstack([q, qd, qdd])
    return X, two_link_inverse_dynamics(q, qd, qdd)


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_first_call() -> None:
    X = np.random.default_rng(0).uniform(-1, 1, size=(10, 2))
    m = LWPR()
    t0 = time.perf_counter()
    m.partial_fit(X, X[:, 0])
    t_fit = time.perf_counter() - t0
    t0 = time.perf_counter()
    m.predict(X, return_conf=True)
    t_pred = time.perf_counter() - t0
    print("== first calls in this process (numba cache load, or compile when cold)")
    print(f"import interrobot.learners.lwpr: {T_IMPORT:.2f} s")
    print(f"first partial_fit: {t_fit:.2f} s, first predict: {t_pred:.2f} s")


def bench_cross(repeats: int, reference: str | None = None, rounds: int = 15) -> None:
    g = np.linspace(-1, 1, 41)
    grid = np.ascontiguousarray(np.array(np.meshgrid(g, g)).reshape(2, -1).T)
    truth = cross2d(grid)
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(500, 2))
    y = cross2d(X) + rng.normal(0, 0.1, size=500)
    order = np.concatenate([rng.permutation(500) for _ in range(20)])
    Xs, ys = np.ascontiguousarray(X[order]), np.ascontiguousarray(y[order])
    params = dict(init_D=50.0, init_alpha=250.0, w_gen=0.2)

    def train() -> LWPR:
        return LWPR(**params).fit(Xs, ys)

    model = train()
    t_upd = median_time(train, repeats)
    t_pred = median_time(lambda: model.predict(grid), repeats)
    t_conf = median_time(lambda: model.predict(grid, return_conf=True), repeats)
    nmse, n_rf = [], []
    for seed in range(5):
        r = np.random.default_rng(seed)
        Xt = r.uniform(-1, 1, size=(500, 2))
        yt = cross2d(Xt) + r.normal(0, 0.1, size=500)
        m = LWPR(**params)
        for _ in range(20):
            o = r.permutation(500)
            m.partial_fit(Xt[o], yt[o])
        nmse.append(np.mean((m.predict(grid) - truth) ** 2) / np.var(truth))
        n_rf.append(int(m.n_receptive_fields_[0]))
    print("== cross 2D: 500 points x 20 epochs = 10 000 updates; 41 x 41 grid predictions")
    print(f"nMSE per seed 0-4: {' '.join(f'{v:.4f}' for v in nmse)}; mean {np.mean(nmse):.4f}")
    print(f"RFs per seed: {' '.join(map(str, n_rf))}")
    print(f"updates/s: {len(Xs) / t_upd:,.0f}  ({t_upd * 1e3:.1f} ms per 10 000)")
    print(f"predictions/s: {len(grid) / t_pred:,.0f}; with confidence: {len(grid) / t_conf:,.0f}")
    if reference:
        side_by_side(reference, train, Xs, ys, repeats, len(grid), rounds)


def side_by_side(
    driver: str, train, Xs: np.ndarray, ys: np.ndarray, repeats: int, n_grid: int, rounds: int
):
    """The reference library's driver on the same stream, alternating with ours in `rounds`
    rounds of `repeats` runs each (the median of each round); the order within a round alternates
    too, since whichever runs first after the switch of process runs slower (cold caches), so both
    see the same machine load and the same switches. The ratio reported is the median of the
    rounds' ratios, with its quartiles."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "stream.f64")
        np.concatenate([[len(Xs)], np.column_stack([Xs, ys]).ravel()]).tofile(path)
        print(
            f"== side by side with the reference library ({driver}), same stream, {rounds} rounds"
            f" of {repeats} runs, order alternating"
        )

        def reference() -> tuple[float, str, float]:
            out = subprocess.run(
                [driver, path, str(repeats)], capture_output=True, text=True, check=True
            ).stdout.split("\n")
            rows = [line.split() for line in out if line.strip()]
            return (
                statistics.median(float(r[0]) for r in rows),
                rows[0][1],
                statistics.median(float(r[2]) for r in rows),
            )

        ratios = []
        for rnd in range(rounds):
            if rnd % 2 == 0:
                ours = median_time(train, repeats)
                theirs, n_rf, pred = reference()
            else:
                theirs, n_rf, pred = reference()
                ours = median_time(train, repeats)
            ratios.append(theirs / ours)
            print(
                f"round {rnd + 1}: ours {len(Xs) / ours:,.0f} updates/s, reference "
                f"{len(Xs) / theirs:,.0f} ({n_rf} RFs, {n_grid / pred:,.0f} predictions/s):"
                f" {theirs / ours:.2f}x"
            )
        q1, med, q3 = np.quantile(ratios, [0.25, 0.5, 0.75])
        print(f"ours / reference updates/s: median {med:.2f}x (quartiles {q1:.2f}-{q3:.2f}x)")


def bench_growth(n: int, window: int) -> None:
    X, Y = id_stream(n)
    LWPR().fit(X[:10], Y[:10]).predict(X[:10])  # load the compiled kernels outside the timing
    scale = np.ptp(X, axis=0)
    model = LWPR(init_D=400.0, init_alpha=100.0, w_gen=0.2, norm_in=scale, norm_out=np.ptp(Y, 0))
    print(f"== growing stream: two-link inverse dynamics, 6 inputs, 2 outputs, {n} samples,")
    print("   init_D 400 (inputs scaled to unit range), init_alpha 100, w_gen 0.2")
    print(f"{'samples':>15} {'RFs per output':>16} {'updates/s':>10}")
    for start in range(0, n, window):
        stop = min(start + window, n)
        t0 = time.perf_counter()
        model.partial_fit(X[start:stop], Y[start:stop])
        dt = time.perf_counter() - t0
        rfs = "/".join(str(int(k)) for k in model.n_receptive_fields_)
        print(f"{start:>7}-{stop:<7} {rfs:>16} {(stop - start) / dt:>10,.0f}")
    t_pred = median_time(lambda: model.predict(X[-window:]), 3)
    print(f"predictions/s at the end: {window / t_pred:,.0f}")


def bench_per_call(n_train: int, calls: int) -> None:
    """The online loop of the paper's youbot: predict(x) then update(x, y), one sample at a time,
    15 inputs (q, qd, qdd of 5 joints) and 5 outputs."""
    rng = np.random.default_rng(1)
    t = np.arange(n_train + calls) * 0.01
    phases = rng.uniform(0, 2 * np.pi, size=5)
    freqs = rng.uniform(0.1, 0.5, size=5)
    q = np.sin(2 * np.pi * freqs * t[:, None] + phases)
    qd = 2 * np.pi * freqs * np.cos(2 * np.pi * freqs * t[:, None] + phases)
    qdd = -((2 * np.pi * freqs) ** 2) * q
    X = np.ascontiguousarray(np.hstack([q, qd, qdd]))
    Y = np.ascontiguousarray(np.sin(X[:, :5]) * 3 + 0.5 * X[:, 5:10] + 0.1 * X[:, 10:])
    model = LWPR(init_D=30.0, init_alpha=0.01, norm_in=np.ptp(X, axis=0))
    model.fit(X[:n_train], Y[:n_train])
    Xc, Yc = X[n_train:], Y[n_train:]
    rfs = "/".join(str(int(k)) for k in model.n_receptive_fields_)

    def per_call(fn) -> float:
        t0 = time.perf_counter()
        for i in range(calls):
            fn(i)
        return (time.perf_counter() - t0) / calls * 1e6

    snapshot = model.__getstate__()
    res = {}
    res["predict_one(x)"] = per_call(lambda i: model.predict_one(Xc[i]))
    res["predict(x)"] = per_call(lambda i: model.predict(Xc[i]))
    res["predict_one(x, conf)"] = per_call(lambda i: model.predict_one(Xc[i], return_conf=True))
    model.__setstate__(dict(snapshot))
    res["update_one(x, y)"] = per_call(lambda i: model.update_one(Xc[i], Yc[i]))
    model.__setstate__(dict(snapshot))
    res["partial_fit(x, y)"] = per_call(lambda i: model.partial_fit(Xc[i], Yc[i]))
    model.__setstate__(dict(snapshot))

    def loop(i: int) -> None:
        model.predict_one(Xc[i])
        model.update_one(Xc[i], Yc[i])

    res["predict_one + update_one"] = per_call(loop)
    model.__setstate__(dict(snapshot))
    # The same period fused: the update with sample i, then the prediction at sample i + 1.
    nxt = np.vstack([Xc[1:], Xc[-1:]])
    res["update_predict_one"] = per_call(lambda i: model.update_predict_one(Xc[i], Yc[i], nxt[i]))
    model.__setstate__(dict(snapshot))
    batch = np.ascontiguousarray(Xc)
    t0 = time.perf_counter()
    model.partial_fit(batch, Yc)
    res["partial_fit, per sample of a batch"] = (time.perf_counter() - t0) / calls * 1e6
    t0 = time.perf_counter()
    model.predict(batch)
    res["predict, per sample of a batch"] = (time.perf_counter() - t0) / calls * 1e6
    print(f"== per call: 15 inputs, 5 outputs, init_D 30, init_alpha 0.01; RFs per output {rfs}")
    for name, us in res.items():
        print(f"{name:>36}: {us:8.1f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter growing stream")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--reference", help="the reference library's driver (cross 2D side by side)")
    ap.add_argument("--rounds", type=int, default=15, help="side-by-side rounds (--reference)")
    ap.add_argument(
        "--only", choices=["first-call", "cross", "per-call", "growth"], help="one benchmark"
    )
    args = ap.parse_args()
    run = {args.only} if args.only else {"first-call", "cross", "per-call", "growth"}
    if "first-call" in run:
        bench_first_call()
    if "cross" in run:
        bench_cross(args.repeats, args.reference, args.rounds)
    if "per-call" in run:
        bench_per_call(n_train=5000, calls=2000)
    if "growth" in run:
        bench_growth(n=20_000 if args.quick else 60_000, window=2000)


if __name__ == "__main__":
    main()
