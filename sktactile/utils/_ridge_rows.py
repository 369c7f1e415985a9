"""Ridge readouts computed from the rows: the n x n form of :mod:`sktactile.utils._ridge`.

:mod:`~sktactile.utils._ridge` works on Gram sums over blocks of rows, ``D x D`` arrays
for ``D`` features, and its held-out errors multiply them by every target column (a
direct readout has ``horizon * channels`` of them: 11,700 for 300 steps of 39 channels).
With fewer rows ``n`` than features the same numbers follow from ``n x n`` arrays: the
feature kernel ``F diag(1 / w) F^T`` and the target Gram ``Y Y^T``. :class:`RowForm`
holds the rows and computes, in that form, what the Gram form computes from the sums:

* :meth:`RowForm.cv_errors`: the held-out squared error of each ridge strength, each block
  held out in turn (as :func:`~sktactile.utils._ridge.ridge_cv_errors`);
* :meth:`RowForm.coordinates`: the readout solved on all rows, with its fitted values, in
  any linear coordinates of the target columns (the factored readout's);
* :meth:`RowForm.held_out`: held-out forecasts of chosen rows in those coordinates (the
  interval calibration's);
* :meth:`RowForm.block_sums`: the Gram sums themselves, where a caller needs them.

The algebra: with the bias unpenalised and the penalty ``alpha * w_j`` on feature ``j``,
the ridge readout of training rows ``T`` is ``W = M Y_T``, a map on the training targets:
``W_F = diag(1 / w) F_T^T C Q diag(1 / (lambda + alpha)) Q^T C`` and the bias row
``1 / n_T - mean(F_T) W_F``, where ``C`` centres and ``Q, lambda`` are the eigenvectors and
eigenvalues of the centred kernel ``C F_T diag(1 / w) F_T^T C`` (the push-through identity
``(A^T A + alpha I)^-1 A^T = A^T (A A^T + alpha I)^-1``). A held-out error
``|Y_k - Z_k M Y_T|^2`` then needs ``Y`` only through ``Y Y^T``, and every alpha costs
``n_T^2`` operations after one eigendecomposition per block. Which form runs is a matter
of cost only (:func:`use_rows`): the results are the same to round-off.
"""

import contextlib

import numpy as np

from sktactile.utils import _ridge as ridge
from sktactile.utils._threads import limit_blas_threads

# the form forced by :func:`forced_form` (tests and benchmarks compare the two): None
# (chosen by shape), "rows" or "gram"
_FORCED = None


@contextlib.contextmanager
def forced_form(form):
    """Within the block, fits compute their readout in ``form`` ("rows", "gram", or None:
    the cheaper for the shape). For tests and benchmarks."""
    global _FORCED
    if form not in (None, "rows", "gram"):
        raise ValueError(f'form must be None, "rows" or "gram"; got {form!r}.')
    before, _FORCED = _FORCED, form
    try:
        yield
    finally:
        _FORCED = before


def use_rows(n_rows, n_features, n_targets=None, n_blocks=5):
    """Whether a readout of ``n_rows`` rows, ``n_features`` features and ``n_targets``
    target columns, held out in ``n_blocks`` blocks, is computed from its rows.

    By the cost of each form (multiply-adds, an eigendecomposition counted as ten per
    cubed size): from the rows, the target Gram and the fitted values (``2 n^2 K``), the
    kernel (``n^2 D``) and one ``n x n`` eigendecomposition per block; from the sums,
    their accumulation (``n D K + n D^2``) and, per block, the products of the held-out
    errors (``2 D^2 K``) and a ``D x D`` eigendecomposition. Without ``n_targets``: the
    rows when there are fewer of them than features.
    """
    if _FORCED is not None:
        return _FORCED == "rows"
    if n_targets is None:
        return n_rows < n_features
    n, D, K, m = float(n_rows), float(n_features), float(n_targets), float(n_blocks)
    rows = 2 * n * n * K + n * n * D + m * 10 * n**3
    gram = n * D * K + n * D * D + m * (2 * D * D * K + 10 * D**3)
    return rows < gram


def _inverse_diagonal(lam, alphas):
    """``1 / (lam + alpha)`` for each alpha (columns); alpha = 0: the pseudo-inverse (as
    :func:`~sktactile.utils._ridge.ridge_cv_errors`)."""
    alphas = np.atleast_1d(np.asarray(alphas, dtype=float))
    R = np.empty((lam.size, alphas.size))
    pos = alphas > 0
    R[:, pos] = 1.0 / (lam[:, None] + alphas[None, pos])
    top = lam.max() if lam.size else 0.0
    R[:, ~pos] = np.where(lam > 1e-12 * top, 1.0 / np.where(lam > 0, lam, 1.0), 0.0)[:, None]
    return R


class RowForm:
    """Readout rows ``Z`` (n, D), first column ones (the unpenalised bias), to targets
    ``Y`` (n, K), with the held-out block of each row (``fold``: ``0 .. n_blocks - 1``).

    The kernels, target Grams and eigendecompositions are computed once and kept, so that
    the alpha choice, the readout and the held-out forecasts share them.
    """

    def __init__(self, Z, Y, fold, purged=None):
        self.Z = np.ascontiguousarray(Z, dtype=np.float64)
        self.Y = np.ascontiguousarray(Y, dtype=np.float64)
        self.fold = np.asarray(fold, dtype=np.intp)
        # per block, the rows left out of its training rows beside its own (purged
        # folds: the neighbours that share samples with the held-out windows)
        self.purged = purged
        if self.Z.shape[0] != self.Y.shape[0] or self.fold.shape != (self.Z.shape[0],):
            raise ValueError("Z, Y and fold must have one entry per row")
        self.n_blocks = int(self.fold.max()) + 1 if self.fold.size else 0
        self._kernels, self._grams, self._eigs = {}, {}, {}

    @property
    def n_rows(self):
        return self.Z.shape[0]

    @property
    def n_features(self):
        return self.Z.shape[1]

    @property
    def n_targets(self):
        return self.Y.shape[1]

    def _threads(self):
        return ridge._solve_threads(self.n_rows)

    # ------------------------------------------------------------------ n x n arrays
    @staticmethod
    def _key(a):
        return None if a is None else np.asarray(a).tobytes()

    def kernel(self, weights=None):
        """``F diag(1 / w) F^T`` for the features ``F`` (every column but the bias) and
        the penalty weights ``w`` (``weights[1:]``; None: ones)."""
        key = self._key(weights)
        if key not in self._kernels:
            F = self.Z[:, 1:]
            Fs = F if weights is None else F / np.asarray(weights, dtype=float)[None, 1:]
            with limit_blas_threads(ridge._product_threads(self.n_rows ** 2 * F.shape[1])):
                K = Fs @ F.T
            self._kernels[key] = (K + K.T) / 2
        return self._kernels[key]

    def target_gram(self, cols=None):
        """``Y[:, cols] Y[:, cols]^T`` (None: every column)."""
        key = self._key(cols)
        if key not in self._grams:
            Y = self.Y if cols is None else self.Y[:, cols]
            with limit_blas_threads(ridge._product_threads(self.n_rows ** 2 * Y.shape[1])):
                self._grams[key] = Y @ Y.T
        return self._grams[key]

    def _train(self, k):
        """The rows that fit when block ``k`` is held out (None: every row)."""
        if k is None:
            return np.arange(self.n_rows)
        train = self.fold != k
        if self.purged is not None:
            train[self.purged[k]] = False
        return np.flatnonzero(train)

    def _eig(self, weights, k):
        """``(T, lam, Qc)``: the training rows without block ``k``, the eigenvalues and
        the (centred) eigenvectors of their centred kernel."""
        key = (self._key(weights), k)
        if key not in self._eigs:
            T = self._train(k)
            if T.size == 0:
                raise ValueError("every training fold needs at least one row")
            Kt = self.kernel(weights)[np.ix_(T, T)]
            with limit_blas_threads(self._threads()):
                Kc = Kt - Kt.mean(axis=0)[None, :]
                Kc -= Kc.mean(axis=1)[:, None]
                lam, Q = np.linalg.eigh((Kc + Kc.T) / 2)
                lam = np.clip(lam, 0.0, None)
                Qc = Q - Q.mean(axis=0)[None, :]
            self._eigs[key] = (T, lam, Qc)
        return self._eigs[key]

    # ------------------------------------------------------------------ held-out errors
    def cv_errors(self, alphas, weights=None, groups=None):
        """Held-out squared errors for each alpha, each block held out in turn: the
        numbers of :func:`~sktactile.utils._ridge.ridge_cv_errors` on the blocks' sums
        (with ``weights``: on the sums of the features scaled by ``1 / sqrt(w)``).

        Returns ``(n_alphas,)``, or ``(n_alphas, n_groups)`` with ``groups`` (column
        indices of the targets, one array per group).
        """
        alphas = np.asarray(alphas, dtype=float)
        cols = [None] if groups is None else [np.asarray(g, dtype=int) for g in groups]
        grams = [self.target_gram(g) for g in cols]
        K = self.kernel(weights)
        errors = np.zeros((alphas.size, len(cols)))
        for k in range(self.n_blocks):
            held = np.flatnonzero(self.fold == k)
            if not held.size:
                continue
            T, lam, Qc = self._eig(weights, k)
            n_T = T.size
            with limit_blas_threads(self._threads()):
                Kx = K[np.ix_(held, T)]
                # the held-out rows' cross kernel, centred on the training rows
                P = (Kx - K[np.ix_(T, T)].mean(axis=0)[None, :]) @ Qc
                PP = P.T @ P
                R = _inverse_diagonal(lam, alphas)
                for j, KY in enumerate(grams):
                    KTT, KkT = KY[np.ix_(T, T)], KY[np.ix_(held, T)]
                    B = (KkT - KTT.mean(axis=0)[None, :]) @ Qc
                    u = np.einsum("ji,ji->i", P, B)
                    M = PP * (Qc.T @ KTT @ Qc)
                    e0 = (float(np.trace(KY[np.ix_(held, held)])) - 2.0 * KkT.sum() / n_T
                          + held.size * KTT.sum() / n_T**2)
                    errors[:, j] += e0 - 2.0 * (u @ R) + np.einsum("ia,ia->a", R, M @ R)
        return errors[:, 0] if groups is None else errors

    def yty(self):
        """Sum of ``Y**2`` per target column over every row."""
        return np.einsum("ij,ij->j", self.Y, self.Y)

    # ------------------------------------------------------------------ readouts
    def _dual(self, alpha, weights, k):
        """``(T, A)``: the training rows and the map ``A = C Q diag(1 / (lam + alpha))
        Q^T C`` (n_T, n_T) of the readout ``W_F = diag(1 / w) F_T^T A Y_T``."""
        T, lam, Qc = self._eig(weights, k)
        with limit_blas_threads(self._threads()):
            g = _inverse_diagonal(lam, [alpha])[:, 0]
            return T, (Qc * g[None, :]) @ Qc.T

    def _hat(self, alpha, weights, k, rows):
        """``(T, Hat)``: the forecasts of ``rows`` by the readout of the rows without
        block ``k`` are ``Hat @ Y_T``."""
        T, A = self._dual(alpha, weights, k)
        K = self.kernel(weights)
        with limit_blas_threads(self._threads()):
            Kx = K[np.ix_(rows, T)] - K[np.ix_(T, T)].mean(axis=0)[None, :]
            return T, Kx @ A + 1.0 / T.size

    def _weights_map(self, alpha, weights, B):
        """The readout ``(D, r)`` of the training targets ``B = Y @ P`` (n, r), every row
        fitting: ``[1 / n - mean(F) W_F; W_F]`` with ``W_F = diag(1 / w) F^T A B``."""
        _, A = self._dual(alpha, weights, None)
        F = self.Z[:, 1:]
        with limit_blas_threads(ridge._product_threads(F.size * B.shape[1])):
            AB = A @ B
            WF = F.T @ AB
        if weights is not None:
            WF /= np.asarray(weights, dtype=float)[1:, None]
        bias = B.mean(axis=0) - F.mean(axis=0) @ WF
        return np.vstack([bias[None, :], WF])

    def _groups(self, choice):
        """``(columns, alpha, weights)`` of each group of target columns of a
        ``_RidgeChoice`` (an infinite alpha: the zero readout, skipped)."""
        if choice.groups == [None]:
            parts = [(slice(None), choice.alphas[0], choice.weights[0])]
        else:
            parts = list(zip(choice.groups, choice.alphas, choice.weights, strict=True))
        return [(g, float(a), w) for g, a, w in parts if np.isfinite(a)]

    def fitted(self, choice):
        """The fitted values ``Z W`` (n, K) of the readout of every row (the training
        rows' forecasts): their Gram matrix is ``W^T G W``, the ``E^T E`` of the
        factored readout's shapes and components."""
        rows = np.arange(self.n_rows)
        parts = self._groups(choice)
        threads = ridge._product_threads(self.Y.size * self.n_rows)
        if len(parts) == 1 and parts[0][0] == slice(None):  # one product, no copy
            _, Hat = self._hat(parts[0][1], parts[0][2], None, rows)
            with limit_blas_threads(threads):
                return Hat @ self.Y
        out = np.zeros_like(self.Y)
        for g, a, w in parts:
            _, Hat = self._hat(a, w, None, rows)
            with limit_blas_threads(threads):
                out[:, g] = Hat @ self.Y[:, g]
        return out

    def fitted_by_step(self, choice, n_channels):
        """The fitted values by step: ``(n_steps, n_channels * n)``, row ``h`` holding step
        ``h`` of every channel of every row (channel-major). The hat matrix of the rows
        is symmetric, so this is ``Y^T Hat`` reshaped, without a transposed copy: what
        the horizon basis reads."""
        rows = np.arange(self.n_rows)
        K = self.n_targets
        out = np.zeros((K, self.n_rows))
        threads = ridge._product_threads(self.Y.size * self.n_rows)
        for g, a, w in self._groups(choice):
            _, Hat = self._hat(a, w, None, rows)
            with limit_blas_threads(threads):
                if isinstance(g, slice) and g == slice(None):
                    np.matmul(self.Y.T, (Hat + Hat.T) / 2, out=out)
                else:
                    out[g] = self.Y[:, g].T @ ((Hat + Hat.T) / 2)
        return out.reshape(K // n_channels, -1)

    def coordinates(self, choice, project):
        """The readout of every row and its fitted values in the coordinates
        ``project(B, cols)`` of the target columns (linear; as for
        ``_RidgeChoice.solve_projected``): ``(left (D, r), fitted (n, r))``."""
        left = fit = None
        rows = np.arange(self.n_rows)
        for g, a, w in self._groups(choice):
            B = project(self.Y[:, g], g)
            part = self._weights_map(a, w, B)
            _, Hat = self._hat(a, w, None, rows)
            f = Hat @ B
            left = part if left is None else left + part
            fit = f if fit is None else fit + f
        if left is None:  # every column is the zero readout
            B = project(np.zeros((self.n_rows, self.n_targets)), slice(None))
            left, fit = np.zeros((self.n_features, B.shape[1])), B
        return left, fit

    def held_out(self, choice, rows, project):
        """Forecasts of ``rows`` (indices) by the readout of the blocks other than their
        own, in the coordinates ``project(B, cols)``: ``(rows.size, r)``."""
        rows = np.asarray(rows, dtype=np.intp)
        parts = self._groups(choice)
        # the coordinates are linear row by row: every row's projected once
        coords = [project(self.Y[:, g], g) for g, _, _ in parts]
        out = np.zeros((rows.size, project(self.Y[:1], slice(None)).shape[1]))
        for k in range(self.n_blocks):
            mine = np.flatnonzero(self.fold[rows] == k)
            if not mine.size:
                continue
            for (_, a, w), B in zip(parts, coords, strict=True):
                T, Hat = self._hat(a, w, k, rows[mine])
                out[mine] += Hat @ B[T]
        return out

    def full_readout(self, choice):
        """The readout ``W`` (D, K) of every row, every target column."""
        K = self.n_targets
        return self.coordinates(choice, lambda B, cols: _scatter(B, cols, K))[0]

    def block_sums(self):
        """The blocks' Gram sums ``[(Z_k^T Z_k, Z_k^T Y_k, sum of Y_k**2 per column)]``,
        in block order (those of :class:`~sktactile.utils._ridge.BlockSums`), with the
        sums of the purged rows ``(G_purged, ZtY_purged)`` after them for purged folds."""
        out = []
        for k in range(self.n_blocks):
            held = self.fold == k
            if held.any():
                z, y = self.Z[held], self.Y[held]
                block = (*ridge.accumulate_gram(z, y), np.einsum("ij,ij->j", y, y))
                if self.purged is not None and len(self.purged[k]):
                    p = self.purged[k]
                    block = block + ridge.accumulate_gram(self.Z[p], self.Y[p])
                out.append(block)
        return out


def _scatter(B, cols, n_cols):
    """``B``'s columns placed at ``cols`` of ``n_cols`` (zeros elsewhere)."""
    out = np.zeros((B.shape[0], n_cols))
    out[:, cols] = B
    return out


def factored_readout(form, choice, n_channels, horizon_rank, rank):
    """:func:`~sktactile.utils._ridge.factored_readout` of the readout of every row of
    ``form`` (the ridge choice ``choice``), computed from the rows: the shapes over the
    steps and the components are those of the fitted values, ``Z W``, whose Gram matrix
    is the ``W^T G W`` the Gram form reads through a root of ``G``.

    Returns ``(left, basis, phi)`` as the Gram form does.
    """
    K = form.n_targets
    H = K // n_channels
    phi = None
    if horizon_rank is not None:
        phi = ridge.horizon_basis_of_steps(form.fitted_by_step(choice, n_channels),
                                           horizon_rank)
    if phi is None and rank is not None:
        # the components of the fitted values in target space, then the readout of the
        # targets' coordinates on them
        V = ridge._principal_directions(form.fitted(choice), rank)
        basis = np.ascontiguousarray(V.T)
        left, _ = form.coordinates(choice, lambda B, cols: B @ V[cols])
        return left, basis, None
    if phi is None:
        return form.full_readout(choice), None, None
    left, fit = form.coordinates(
        choice, lambda B, cols: ridge.project_columns(B, cols, phi, None, n_channels, H))
    if rank is None:
        return left, None, phi
    V = ridge._principal_directions(fit, rank)
    with limit_blas_threads(ridge._product_threads(left.size * max(1, V.shape[1]))):
        return left @ V, np.ascontiguousarray(V.T), phi
