"""Maps with better velocity and torque fidelity: known-answer tests."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import ortho_group

from interrobot.exceptions import InvalidInputError, InvalidParameterError, NotFittedError
from interrobot.transfer import PCAProcrustes, normalised_mse
from interrobot.transfer.maps import GroupwiseProcrustes, OrthogonalProcrustes, RidgeMap


def test_orthogonal_procrustes_recovers_rotation_and_scale():
    rng = np.random.default_rng(0)
    S = rng.normal(size=(500, 6)) * np.array([3, 2.5, 2, 1.5, 1, 0.5])
    R = ortho_group.rvs(6, random_state=1)
    T = 0.7 * S @ R + 2.0
    m = OrthogonalProcrustes(latent_dim=6, whiten=False).fit(S, T)
    assert np.allclose(m.transform(S[:50]), T[:50], atol=1e-9)
    assert m.scale_ == pytest.approx(0.7)
    assert np.allclose(m.rotation_ @ m.rotation_.T, np.eye(6), atol=1e-12)
    # A non-orthogonal (shearing) relation is out of its reach but not of PA's.
    A = rng.normal(size=(6, 6))
    T2 = S @ A
    err_o = normalised_mse(T2, OrthogonalProcrustes(6, whiten=False).fit(S, T2).transform(S))
    err_pa = normalised_mse(T2, PCAProcrustes(6, whiten=False).fit(S, T2).transform(S))
    assert err_pa.mean() < 1e-9 < 1e-2 < err_o.mean()


def _grouped(rng, n=600, ns=2, nt=2, noise=0.0):
    """Each target group depends on the same source group only, with unequal group scales."""
    Xs = rng.normal(size=(n, 4 * ns)) * np.repeat([1.0, 3.0, 10.0, 0.3], ns)
    Xt = np.hstack(
        [Xs[:, g * ns : (g + 1) * ns] @ rng.normal(size=(ns, nt)) for g in range(4)]
    ) + noise * rng.normal(size=(n, 4 * nt))
    return Xs, Xt


def test_groupwise_map_is_exact_on_block_relations_where_global_pa_with_small_d_is_not():
    rng = np.random.default_rng(3)
    Xs, Xt = _grouped(rng)
    test = slice(500, None)
    g = GroupwiseProcrustes(latent_dim=2).fit(Xs[:500], Xt[:500])
    assert normalised_mse(Xt[test], g.transform(Xs[test])).max() < 1e-12
    assert g.transform(Xs[:3]).shape == (3, 8)
    pa = PCAProcrustes(latent_dim=2).fit(Xs[:500], Xt[:500])
    assert normalised_mse(Xt[test], pa.transform(Xs[test])).mean() > 0.3
    # source="all": group g of the target is PA(min(Ds, n_t)) from the whole source row.
    ga = GroupwiseProcrustes(source="all").fit(Xs[:500], Xt[:500])
    for k in range(4):
        ref = PCAProcrustes(latent_dim=2).fit(Xs[:500], Xt[:500, 2 * k : 2 * k + 2])
        assert np.allclose(ga.transform(Xs[test])[:, 2 * k : 2 * k + 2], ref.transform(Xs[test]))
    with pytest.raises(InvalidInputError, match="4 · DoF"):
        GroupwiseProcrustes().fit(Xs[:, :7], Xt)
    with pytest.raises(InvalidParameterError, match="source"):
        GroupwiseProcrustes(source="some").fit(Xs, Xt)


def test_ridge_map_linear_and_quadratic_state():
    rng = np.random.default_rng(4)
    Xs = rng.normal(size=(800, 8))  # state = first 4 columns
    lin = Xs @ rng.normal(size=(8, 4)) + 1.0
    quad = np.column_stack([Xs[:, 0] * Xs[:, 1], Xs[:, 2] ** 2, Xs[:, 3], Xs[:, 5]])
    test = slice(600, None)
    m = RidgeMap(alpha=0.0).fit(Xs[:600], lin[:600])
    assert normalised_mse(lin[test], m.transform(Xs[test])).max() < 1e-12
    plain = RidgeMap(alpha=0.0).fit(Xs[:600], quad[:600])
    assert normalised_mse(quad[test], plain.transform(Xs[test]))[:2].min() > 0.5
    q = RidgeMap(alpha=0.0, quadratic_state=True).fit(Xs[:600], quad[:600])
    assert normalised_mse(quad[test], q.transform(Xs[test])).max() < 1e-12
    # Against a plain least-squares computation with an intercept.
    F = np.hstack([Xs[:600], np.ones((600, 1))])
    W = np.linalg.lstsq(F, lin[:600], rcond=None)[0]
    assert np.allclose(m.transform(Xs[test]), np.hstack([Xs[test], np.ones((200, 1))]) @ W)
    with pytest.raises(InvalidParameterError, match="alpha"):
        RidgeMap(alpha=-1.0).fit(Xs, lin)
    with pytest.raises(NotFittedError):
        RidgeMap().transform(Xs)
