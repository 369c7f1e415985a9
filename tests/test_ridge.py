"""The ridge linear algebra (sktactile.utils._ridge): solve, held-out errors, reduced rank.

Every closed form is checked against the computation it replaces: explicit refits on the
rows of the other blocks, and the SVD of explicitly computed fitted values.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sktactile.utils import _ridge as ridge


def _problem(rng, n=160, D=9, K=24, rank=3):
    """Features with a bias column and targets of low rank plus noise."""
    F = rng.randn(n, D) * rng.uniform(0.1, 3, D) + 1.5
    Z = np.c_[np.ones(n), F]
    Y = F @ rng.randn(D, rank) @ rng.randn(rank, K) + 0.3 * rng.randn(n, K) + 2.0
    return Z, Y


def _folds(Z, Y, blocks):
    return [(Z[b].T @ Z[b], Z[b].T @ Y[b], (Y[b] ** 2).sum(axis=0)) for b in blocks]


def _explicit_reduced_rank(Z, W, r):
    """W projected on the r leading right singular vectors of the fitted values Z W."""
    _, _, vt = np.linalg.svd(Z @ W, full_matrices=False)
    return W @ vt[:r].T @ vt[:r]


def test_ridge_solve_matches_closed_form_and_leaves_bias_unpenalized(rng):
    Z = np.c_[np.ones(200), rng.normal(size=(200, 5))]
    Y = Z @ rng.normal(size=(6, 2)) + 5.0 + 0.1 * rng.normal(size=(200, 2))
    alpha = 3.0
    W = ridge.ridge_solve(Z.T @ Z, Z.T @ Y, alpha)
    P = np.eye(6)
    P[0, 0] = 0
    assert_allclose(W, np.linalg.solve(Z.T @ Z + alpha * P, Z.T @ Y), rtol=1e-10)
    # adding a constant to the targets only moves the (unpenalised) bias
    W2 = ridge.ridge_solve(Z.T @ Z, Z.T @ (Y + 100.0), alpha)
    assert_allclose(W2[1:], W[1:], atol=1e-9)
    assert_allclose(W2[0] - W[0], 100.0, rtol=1e-9)


def test_ridge_solve_falls_back_on_singular_system(rng):
    # duplicated feature and no regularisation: singular normal equations
    a = rng.normal(size=(100, 1))
    Z = np.c_[np.ones(100), a, a]
    Y = 2.0 * a + 1.0
    W = ridge.ridge_solve(Z.T @ Z, Z.T @ Y, 0.0)
    assert np.all(np.isfinite(W))
    assert_allclose(Z @ W, Y, atol=1e-8)
    assert_allclose(W[1], W[2], rtol=1e-6)  # minimum-norm solution splits the weight


def test_ridge_cv_errors_equal_brute_force(rng):
    n, D, M = 150, 8, 5
    F = rng.randn(n, D) * rng.uniform(0.1, 3, D) + 2
    Z = np.c_[np.ones(n), F]
    Y = F @ rng.randn(D, M) + rng.randn(n, M) + 5
    blocks = ridge.contiguous_blocks(n, 4)
    folds = [(Z[b].T @ Z[b], Z[b].T @ Y[b], float((Y[b] ** 2).sum())) for b in blocks]
    alphas = np.logspace(-3, 3, 7)
    brute = []
    for a in alphas:
        total = 0.0
        for b in blocks:
            keep = np.ones(n, bool)
            keep[b] = False
            W = ridge.ridge_solve(Z[keep].T @ Z[keep], Z[keep].T @ Y[keep], a)
            total += np.sum((Y[b] - Z[b] @ W) ** 2)
        brute.append(total)
    assert_allclose(ridge.ridge_cv_errors(folds, alphas), brute, rtol=1e-9)


def test_ridge_cv_errors_per_group_of_columns_equal_brute_force(rng):
    n, D, M = 120, 6, 6
    F = rng.randn(n, D) * rng.uniform(0.1, 3, D) + 1
    Z = np.c_[np.ones(n), F]
    Y = F @ rng.randn(D, M) + rng.randn(n, M) * np.arange(1, M + 1)
    blocks = ridge.contiguous_blocks(n, 3)
    folds = [(Z[b].T @ Z[b], Z[b].T @ Y[b], (Y[b] ** 2).sum(axis=0)) for b in blocks]
    alphas = np.logspace(-2, 4, 7)
    groups = [np.array([0]), np.array([1, 2]), np.array([3, 4, 5])]
    brute = np.zeros((alphas.size, len(groups)))
    for i, a in enumerate(alphas):
        for b in blocks:
            keep = np.ones(n, bool)
            keep[b] = False
            W = ridge.ridge_solve(Z[keep].T @ Z[keep], Z[keep].T @ Y[keep], a)
            sq = ((Y[b] - Z[b] @ W) ** 2).sum(axis=0)
            brute[i] += [sq[g].sum() for g in groups]
    errors = ridge.ridge_cv_errors(folds, alphas, groups)
    assert_allclose(errors, brute, rtol=1e-9)
    assert_allclose(errors.sum(axis=1), ridge.ridge_cv_errors(folds, alphas), rtol=1e-9)
    scalar = [(G, ZY, float(np.sum(yy))) for G, ZY, yy in folds]
    with pytest.raises(ValueError, match="yty_k per column"):
        ridge.ridge_cv_errors(scalar, alphas, groups)


def test_ridge_solve_weights_scale_the_penalty_of_each_feature(rng):
    Z = np.c_[np.ones(50), rng.randn(50, 3)]
    Y = rng.randn(50, 2)
    G, ZY = Z.T @ Z, Z.T @ Y
    w = np.array([1.0, 1.0, 0.1, 10.0])
    expected = np.linalg.solve(G + 2.0 * np.diag([0.0, 1.0, 0.1, 10.0]), ZY)
    assert_allclose(ridge.ridge_solve(G, ZY, 2.0, weights=w), expected, rtol=1e-10)


@pytest.mark.parametrize("r", [1, 2, 5, 9])
def test_reduced_rank_equals_the_projection_of_the_fitted_values(rng, r):
    Z, Y = _problem(rng)
    G = Z.T @ Z
    W = ridge.ridge_solve(G, Z.T @ Y, 2.0)
    left, basis = ridge.reduced_rank(G, W, r)
    assert left.shape == (Z.shape[1], r) and basis.shape == (r, Y.shape[1])
    assert_allclose(basis @ basis.T, np.eye(r), atol=1e-10)
    assert_allclose(left @ basis, _explicit_reduced_rank(Z, W, r), rtol=1e-8, atol=1e-10)
    # the best rank-r approximation of the fitted values: no other rank-r basis does better
    other = np.linalg.qr(rng.randn(Y.shape[1], r))[0]
    assert (np.sum((Z @ W - Z @ left @ basis) ** 2)
            <= np.sum((Z @ W - Z @ W @ other @ other.T) ** 2))


def test_reduced_rank_keeps_no_more_directions_than_the_fitted_values_have(rng):
    Z, _ = _problem(rng)
    W = np.zeros((Z.shape[1], 12))
    W[:, :2] = rng.randn(Z.shape[1], 2)  # fitted values of rank 2; 10 columns of zeros
    left, basis = ridge.reduced_rank(Z.T @ Z, W, 8)
    assert basis.shape[0] == 2
    assert_allclose(left @ basis, W, atol=1e-10)
    assert_allclose(basis[:, 2:], 0.0, atol=1e-12)
    left, basis = ridge.reduced_rank(Z.T @ Z, np.zeros_like(W), 4)
    assert basis.shape == (0, 12) and left.shape == (Z.shape[1], 0)


def test_rank_cv_errors_equal_brute_force_refits(rng):
    Z, Y = _problem(rng)
    blocks = ridge.contiguous_blocks(Z.shape[0], 4)
    ranks = np.array([1, 2, 3, 6, 50])

    def solve(G, ZtY):
        return ridge.ridge_solve(G, ZtY, 3.0)

    brute = np.zeros(ranks.size)
    for b in blocks:
        keep = np.ones(Z.shape[0], bool)
        keep[b] = False
        W = solve(Z[keep].T @ Z[keep], Z[keep].T @ Y[keep])
        for i, r in enumerate(ranks):
            Wr = _explicit_reduced_rank(Z[keep], W, min(r, Z.shape[1]))
            brute[i] += np.sum((Y[b] - Z[b] @ Wr) ** 2)
    errors = ridge.rank_cv_errors(_folds(Z, Y, blocks), solve, ranks)
    assert_allclose(errors, brute, rtol=1e-9)
    # rank 3 is the targets' own: less held-out error than a lower rank
    assert errors[2] < errors[1] < errors[0]
    # a rank above the features' count is the full ridge readout's error
    assert_allclose(errors[-1], ridge.ridge_cv_errors(_folds(Z, Y, blocks), [3.0])[0],
                    rtol=1e-9)


def test_block_sums_by_labels_equal_the_sums_of_their_rows(rng):
    Z, Y = _problem(rng, n=30)
    labels = np.repeat([1, 0, 2], 10)
    sums = ridge.BlockSums(30, 5, labels=labels)
    sums.add(Z[:13], Y[:13])
    sums.add(Z[13:], Y[13:])
    for k, (G, ZtY, yty) in enumerate(sums.sums()):
        rows = labels == k
        assert_allclose(G, Z[rows].T @ Z[rows])
        assert_allclose(ZtY, Z[rows].T @ Y[rows])
        assert_allclose(yty, (Y[rows] ** 2).sum(axis=0))
    contiguous = ridge.BlockSums(30, 4)
    contiguous.add(Z, Y)
    assert [b.stop - b.start for b in ridge.contiguous_blocks(30, 4)] == list(
        np.diff(contiguous.edges))


def test_gram_root_of_a_definite_and_of_a_singular_gram_matrix(rng):
    Z = np.c_[np.ones(40), rng.randn(40, 4)]
    G = Z.T @ Z
    R = ridge.gram_root(G)  # positive definite: the upper Cholesky factor
    assert_allclose(R, np.triu(R))
    assert_allclose(R.T @ R, G, rtol=1e-12, atol=1e-10)
    S = np.c_[Z, Z[:, 1] + Z[:, 2]]  # a column that repeats two others: singular
    G = S.T @ S
    R = ridge.gram_root(G)
    assert_allclose(R.T @ R, G, rtol=1e-10, atol=1e-8)
    # the reduced rank is the same from either root
    W = rng.randn(S.shape[1], 7)
    eig = np.linalg.eigh(G)
    R_eig = np.sqrt(np.clip(eig[0], 0, None))[:, None] * eig[1].T
    a = np.dot(*ridge.reduced_rank(G, W, 3))
    b = np.dot(*ridge.reduced_rank(G, W, 3, R=R_eig))
    assert_allclose(a, b, rtol=1e-8, atol=1e-10)
