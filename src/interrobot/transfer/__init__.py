"""Knowledge transfer between robots: maps between two robots' data domains (paper §IV-B).

A new map is its own module plus one ``MAPS.add`` line below; it is then also the
initialisation ``transfer-<name>`` of every command and experiment.
"""

from interrobot.transfer.base import MAPS, MapEntry, TransferMap, normalised_mse
from interrobot.transfer.lpa import LocalProcrustes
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

__all__ = [
    "MAPS",
    "LocalProcrustes",
    "MapEntry",
    "PCAProcrustes",
    "TransferMap",
    "normalised_mse",
]
