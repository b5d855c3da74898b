"""Knowledge transfer between robots: maps between two robots' data domains (paper §IV-B).

A new map is its own module plus one ``MAPS.add`` line below; it is then also the
initialisation ``transfer-<name>`` of every command and experiment.
"""

from interrobot.transfer.base import MAPS, MapEntry, TransferMap, normalised_mse
from interrobot.transfer.lpa import LocalProcrustes
from interrobot.transfer.maps import GroupwiseProcrustes, OrthogonalProcrustes, RidgeMap
from interrobot.transfer.pca_pa import PCAProcrustes

MAPS.add(
    "pa",
    MapEntry(
        lambda d, seed: PCAProcrustes(latent_dim=d), "PA", "PCA + Procrustes Analysis (linear)"
    ),
)
MAPS.add(
    "lpa",
    MapEntry(
        lambda d, seed: LocalProcrustes(n_clusters="auto", latent_dim=d, random_state=seed),
        "LPA",
        "Local Procrustes Analysis (GMM-gated local PCA + PA, K chosen on held-out lines)",
    ),
)

# Beyond the paper (issue 15): α = 0.1 had the lowest held-out correspondence error of the ridge
# maps on seeds 0-4 (docs/transfer.md); it needs no latent dimension (d is ignored).
MAPS.add(
    "ridge",
    MapEntry(
        lambda d, seed: RidgeMap(alpha=0.1),
        "ridge",
        "ridge regression, row to row (no d)",
        latent=False,
    ),
)
MAPS.add(
    "opa",
    MapEntry(
        lambda d, seed: OrthogonalProcrustes(latent_dim=d),
        "OPA",
        "PCA + orthogonal Procrustes (rotation and scale in the latent space)",
    ),
)
MAPS.add(
    "grouped",
    MapEntry(
        lambda d, seed: GroupwiseProcrustes(),
        "grouped-PA",
        "one PCA + PA per variable group q, q̇, q̈, τ",
        latent=False,
    ),
)

__all__ = [
    "GroupwiseProcrustes",
    "OrthogonalProcrustes",
    "RidgeMap",
    "MAPS",
    "LocalProcrustes",
    "MapEntry",
    "PCAProcrustes",
    "TransferMap",
    "normalised_mse",
]
