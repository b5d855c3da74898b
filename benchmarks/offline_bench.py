"""Issue 25's goal on a recorded data set (real SARCOS: ias_sarcos_data.mat, not in the repository;
docs/offline.md says where to get it), one pass over the training rows:

    python benchmarks/offline_bench.py ias_sarcos_data.mat [--repeats 3] [--out DIR]

1. accuracy: some online learner's test nMSE (mean over joints) at or below the exact GP's, and
   LWPR's within 2x of it (``interrobot offline``'s run, written to --out);
2. speed: every online learner at >= 1000 updates/s (21 inputs, 7 outputs: real time at 1 kHz).
   The stream is repeated ``--repeats`` times per learner, interleaved (learner A, B, C, A, B, C,
   ...), with the settings of run 1, and the median is reported: the machine's 2 cores are shared
   and identical runs vary by up to 2x.

With ``--reference DRIVER`` (benchmarks/lwpr_reference_dataset.c, built against the reference LWPR
library outside the project: docs/lwpr.md "Speed") the reference library also learns the same
rows, in the same order, with the settings LWPR's rule chose, and its test nMSE is printed beside
ours: is LWPR's distance from the GP this implementation's or the algorithm's? The library has
only PLS fields and predicts 0 where no field is active: when the rule chose recursive least
squares fields or the nearest field's fallback, both run PLS fields of the rule's init_D (the
class's other defaults, fallback "zero").
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile

import numpy as np

from interrobot.learners import LWPR
from interrobot.learners.base import nmse
from interrobot.offline import (
    build_learner,
    default_learners,
    evaluate,
    prequential,
    read_dataset,
    warm_up,
)

TARGET_UPDATES_PER_S = 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--learner", action="append")
    parser.add_argument("--out", default="results/offline-bench")
    parser.add_argument("--reference", help="the reference LWPR library's data-set driver")
    args = parser.parse_args()
    data = read_dataset(args.data)
    learners = args.learner or default_learners()
    res = evaluate(data, learners, args.out)["learners"]
    gp = res["gp"]["nmse_mean"]
    speeds = {n: [res[n]["updates_per_s"]] for n in learners}
    for _ in range(args.repeats - 1):
        for n in learners:
            model = build_learner(n, _settings(res[n]["settings"]))
            warm_up(model, data.X_train, data.Y_train)  # as the first run: compiled first
            _, spent = prequential(model, data.X_train, data.Y_train)
            speeds[n].append(len(data.X_train) / spent)
    print(f"{data.name}: {data.n_inputs} inputs, {data.n_outputs} outputs, "
          f"{len(data.X_train)} training rows, one pass; exact GP nMSE {gp:.4f}")  # fmt: skip
    for n in learners:
        med = statistics.median(speeds[n])
        runs = ", ".join(f"{v:.0f}" for v in speeds[n])
        verdict = "ok" if med >= TARGET_UPDATES_PER_S else "BELOW"
        print(f"  {n:<10} nMSE {res[n]['nmse_mean']:.4f} ({res[n]['nmse_mean'] / gp:.2f} x GP)  "
              f"updates/s median {med:.0f} (runs {runs}); {verdict} vs "
              f"{TARGET_UPDATES_PER_S:.0f}")  # fmt: skip
    best = min(res[n]["nmse_mean"] for n in learners)
    print(f"goal: an online learner at or below the GP: {'yes' if best <= gp else 'no'} "
          f"(best {best:.4f}); LWPR within 2x: "
          f"{'yes' if 'lwpr' in res and res['lwpr']['nmse_mean'] <= 2 * gp else 'no'}")  # fmt: skip
    if args.reference and "lwpr" in res and "outputs" in res["lwpr"]["settings"]:
        print("reference LWPR library: not run (LWPR's rule chose settings per output; the "
              "library's driver takes one setting for all)")  # fmt: skip
    elif args.reference and "lwpr" in res:
        shown = res["lwpr"]["settings"]
        pls = {k: v for k, v in shown.items() if k not in ("regression", "init_S2", "fallback")}
        ours = res["lwpr"]["nmse_mean"]
        if pls != shown:  # rls fields or fallback: ours with PLS fields of the same init_D
            model = LWPR(**_settings(pls))
            prequential(model, data.X_train, data.Y_train)
            ours = float(nmse(data.Y_test, model.predict(data.X_test)).mean())
        theirs, line = reference_lwpr(args.reference, data, pls)
        what = "settings" if pls == shown else "init_D, PLS fields"
        print(f"reference LWPR library, same rows and {what}: nMSE {theirs:.4f} "
              f"({theirs / gp:.2f} x GP; ours {ours:.4f}); seconds, RFs per output, RFs with "
              f"more than 2 projections: {line}")  # fmt: skip
    print(f"-> {os.path.join(args.out, 'results.json')}")


def reference_lwpr(driver: str, data, shown: dict) -> tuple[float, str]:
    """The reference library's test nMSE (mean over outputs) after one pass, and its driver's
    line, on the stream lwpr_reference_dataset.c reads."""
    n_in, n_out = data.n_inputs, data.n_outputs
    p = {**LWPR().get_params(), **shown}  # what the rule left out is at the class default
    parts = [
        [n_in, n_out, len(data.X_train), len(data.X_test)],
        np.broadcast_to(np.asarray(p["init_D"], dtype=float), (n_in,)),
        [p["init_alpha"], p["init_S2"], p["add_threshold"]],
        np.broadcast_to(np.asarray(p["norm_in"], dtype=float), (n_in,)),
        np.broadcast_to(np.asarray(p["norm_out"], dtype=float), (n_out,)),
        data.X_train, data.Y_train, data.X_test,
    ]  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        stream, pred = os.path.join(tmp, "stream.bin"), os.path.join(tmp, "pred.bin")
        with open(stream, "wb") as f:
            for a in parts:
                f.write(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        line = subprocess.run([driver, stream, "1", pred], check=True, capture_output=True,
                              text=True).stdout.strip()  # fmt: skip
        P = np.fromfile(pred).reshape(len(data.X_test), n_out)
    return float(nmse(data.Y_test, P).mean()), line


def _settings(shown: dict) -> dict:
    """results.json's settings back as the estimator's arguments (lists as arrays)."""
    if "outputs" in shown:
        return {"outputs": [_settings(s) for s in shown["outputs"]]}
    return {k: np.asarray(v) if isinstance(v, list) else v for k, v in shown.items()}


if __name__ == "__main__":
    main()
