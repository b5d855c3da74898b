"""Held-out correspondence error by variable group for several transfer maps (issue 15, (e)).

Seeds 0-4 only (5-9 are reserved for the reported numbers). Usage:

    PYTHONPATH=src python scripts/map_fidelity.py --store /tmp/tl_store
"""

from __future__ import annotations

import argparse

import numpy as np

from interrobot.diagnostics import heldout_group_nmse
from interrobot.engine.store import Store
from interrobot.transfer import PCAProcrustes
from interrobot.transfer.maps import GroupwiseProcrustes, OrthogonalProcrustes, RidgeMap

D = {frozenset(("youbot", "pincher")): 16, frozenset(("youbot", "arm3")): 7}


def maps(d: int) -> dict:
    return {
        f"PA d={d}": PCAProcrustes(latent_dim=d),
        "PA d=8": PCAProcrustes(latent_dim=min(8, d)),
        f"orthoPA d={d}": OrthogonalProcrustes(latent_dim=d),
        "groupPA same": GroupwiseProcrustes(source="same"),
        "groupPA all": GroupwiseProcrustes(source="all"),
        "ridge 1e-3": RidgeMap(alpha=1e-3),
        "ridge 1e-1": RidgeMap(alpha=1e-1),
        "ridge quad 1e-2": RidgeMap(alpha=1e-2, quadratic_state=True),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default="/tmp/tl_store")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    assert all(s <= 4 for s in seeds), "seeds 5-9 are reserved for the reported numbers"
    store = Store(args.store)
    pairs = [("pincher", "youbot"), ("youbot", "pincher"), ("arm3", "youbot"), ("youbot", "arm3")]
    print("| source → target | map | q | q̇ | q̈ | τ | all |")
    print("|---|---|---|---|---|---|---|")
    for src, tgt in pairs:
        d = D[frozenset((src, tgt))]
        rows: dict[str, list] = {}
        for seed in seeds:
            bs, bt = store.babbling(src, seed), store.babbling(tgt, seed)
            for name, m in maps(d).items():
                r = heldout_group_nmse(m, bs.full(), bt.full(), bt.session)
                rows.setdefault(name, []).append([r[g] for g in ("q", "qd", "qdd", "tau", "all")])
        for name, v in rows.items():
            mean = np.mean(v, axis=0)
            cells = " | ".join(f"{x:.3f}" for x in mean)
            print(f"| {src} → {tgt} | {name} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
