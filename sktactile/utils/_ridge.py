"""Ridge readouts from sums over blocks of rows: solve, held-out errors, reduced rank.

The library's one module of ridge linear algebra, shared by the ESN family and the
baselines. A readout maps the features ``Z = [1, F]`` of a row (first column the bias,
never penalised) to its targets ``Y``. Everything here works on sums over blocks of rows,
``(Z_k^T Z_k, Z_k^T Y_k, sum of Y_k**2 per target column)``, so the rows are read once:

* :func:`ridge_solve`: the readout for one ridge strength (a penalty weight per feature);
* :func:`ridge_cv_errors`: the held-out squared error of each ridge strength, each block
  held out in turn, in closed form (no second pass over the rows);
* :func:`reduced_rank`: the readout projected on the ``r`` leading principal directions
  of its fitted values (reduced-rank ridge regression), as two factors;
  :func:`rank_cv_errors`: the held-out squared error of each rank, from the same sums;
* :class:`BlockSums`: the sums, accumulated per block of rows;
* :class:`OnlineSums`: the sums kept from one ``partial_fit`` call to the next, with
  forgetting;
* :func:`group_folds`: the held-out folds of ``fit(..., groups=...)``, whole groups.
"""

import collections
import warnings

import numpy as np
import scipy.linalg

from sktactile.utils._threads import limit_blas_threads

# Up to this many readout features the dense solves run on one BLAS thread: a few
# milliseconds each, where more threads gain nothing on an idle machine and, beside
# other busy processes, spin-wait: a 214 x 214 eigh took 1.3 s with two threads and
# 0.02 s with one on the 2-core machine with a benchmark running beside it.
_ONE_THREAD_MAX_FEATURES = 1024
# Products of more multiply-adds than this (a direct readout's features by its
# horizon * channels targets) run on every BLAS thread: there the work between two
# synchronisations is large.
_ONE_THREAD_MAX_FLOPS = 2e8


def _solve_threads(n_features, n_targets=1):
    small = (n_features <= _ONE_THREAD_MAX_FEATURES
             and n_features * n_features * n_targets <= _ONE_THREAD_MAX_FLOPS)
    return 1 if small else None


def _product_threads(flops):
    return 1 if flops <= _ONE_THREAD_MAX_FLOPS else None


def default_alphas():
    """The grid of ridge strengths searched by ``alpha="auto"``: 1e-4 ... 1e6."""
    return np.logspace(-4, 6, 21)


def default_ranks():
    """The ranks searched by ``readout_rank="auto"``: 1, 2, 4, ..., 128."""
    return 2 ** np.arange(8)


def default_horizon_ranks():
    """The horizon ranks searched by ``horizon_rank="auto"``: 2, 4, 8, 16, 32."""
    return 2 ** np.arange(1, 6)


def contiguous_blocks(n_rows, n_blocks):
    """Split ``range(n_rows)`` into ``min(n_blocks, n_rows)`` contiguous slices."""
    edges = np.linspace(0, n_rows, min(n_blocks, n_rows) + 1).round().astype(int)
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


def group_folds(groups, n_sequences, cv):
    """Held-out fold of each training sequence given its group, or None.

    The one rule of ``fit(..., groups=...)`` for every estimator that chooses something by
    held-out error: whole groups are held out,
    :class:`~sklearn.model_selection.GroupKFold` with ``min(cv, n_groups)`` splits. None
    (the estimator's own blocks) without ``groups`` or with a single group (nothing to
    keep apart). Checked before any work: one label per training sequence.
    """
    if groups is None:
        return None
    labels = np.asarray(groups)
    if labels.ndim != 1 or labels.shape[0] != n_sequences:
        raise ValueError(
            f"groups must hold one label per training sequence of X: shape "
            f"({n_sequences},); got {labels.shape} (a 2-D X is one sequence)."
        )
    codes = np.unique(labels, return_inverse=True)[1].ravel()
    n_groups = int(codes.max()) + 1 if codes.size else 0
    if n_groups < 2:
        return None
    from sklearn.model_selection import GroupKFold

    folds = np.empty(n_sequences, dtype=np.intp)
    splitter = GroupKFold(n_splits=min(cv, n_groups))
    for k, (_, held_out) in enumerate(splitter.split(codes, groups=codes)):
        folds[held_out] = k
    return folds


def fold_splits(folds):
    """``(train, test)`` indices of each fold, from the fold of each sequence (as
    :func:`group_folds` gives it), in the form of a scikit-learn splitter's ``split``."""
    return [(np.flatnonzero(folds != k), np.flatnonzero(folds == k))
            for k in range(int(folds.max()) + 1)]


def accumulate_gram(features, targets, G=None, ZtY=None):
    """Add ``features^T features`` and ``features^T targets`` to running sums."""
    with limit_blas_threads(None):
        g = features.T @ features
        zy = features.T @ targets
    if G is None:
        return g, zy
    G += g
    ZtY += zy
    return G, ZtY


class BlockSums:
    """Gram sums of readout rows, kept per block of rows (for held-out choices).

    The blocks are ``n_blocks`` contiguous runs of rows, or, given ``labels`` (the block
    of each row, ``0 .. n_blocks - 1``), the rows of each label. Each block holds
    ``[Z^T Z, Z^T Y, sum of Y**2 per target column]``; rows are added in order with
    :meth:`add`.
    """

    def __init__(self, n_rows, n_blocks, labels=None):
        self.labels = labels
        if labels is not None:
            n_blocks = int(labels.max()) + 1 if labels.size else 1
            self.edges = None
        else:
            self.edges = np.linspace(0, n_rows, max(1, min(n_blocks, n_rows)) + 1).round()
            self.edges = self.edges.astype(int)
            n_blocks = len(self.edges) - 1
        self.blocks = [None] * n_blocks
        self.row = 0

    def add(self, Z, Y):
        """Add the rows ``Z`` (features) and ``Y`` (targets) that follow the last ones."""
        r0, r1 = self.row, self.row + Z.shape[0]
        if self.labels is not None:
            lab = self.labels[r0:r1]
            for k in np.unique(lab):
                rows = lab == k
                self._accumulate(k, Z[rows], Y[rows])
        else:
            for k in range(len(self.blocks)):
                a, b = max(r0, self.edges[k]), min(r1, self.edges[k + 1])
                if b > a:
                    self._accumulate(k, Z[a - r0 : b - r0], Y[a - r0 : b - r0])
        self.row = r1

    def _accumulate(self, k, z, y):
        G, ZtY = accumulate_gram(z, y)
        yty = np.einsum("ij,ij->j", y, y)
        if self.blocks[k] is None:
            self.blocks[k] = [G, ZtY, yty]
        else:
            self.blocks[k][0] += G
            self.blocks[k][1] += ZtY
            self.blocks[k][2] += yty

    def sums(self):
        """The blocks that received rows, as ``(G_k, ZtY_k, yty_k)`` tuples."""
        return [tuple(b) for b in self.blocks if b is not None]

    def by_block(self):
        """``{block: (G_k, ZtY_k, yty_k)}`` of the blocks that received rows (the block
        numbers are the labels' when given)."""
        return {k: tuple(b) for k, b in enumerate(self.blocks) if b is not None}

    def row_blocks(self, rows):
        """The position in :meth:`sums` of the block of each row index of ``rows``, for
        rows not added (every block that any of ``rows`` falls in counts as filled)."""
        rows = np.asarray(rows, dtype=np.intp)
        block = (self.labels[rows] if self.labels is not None
                 else np.searchsorted(self.edges, rows, side="right") - 1)
        return np.unique(block, return_inverse=True)[1].ravel().astype(np.intp)

    def fold_of(self, rows):
        """The position in :meth:`sums` of the block of each row index of ``rows``."""
        rows = np.asarray(rows, dtype=np.intp)
        if self.labels is not None:
            block = self.labels[rows]
        else:
            block = np.searchsorted(self.edges, rows, side="right") - 1
        filled = np.cumsum([b is not None for b in self.blocks]) - 1
        return filled[block]


KeptRows = collections.namedtuple("KeptRows", "Z Y fold")
KeptRows.__doc__ = """Readout rows ``Z`` (n, D) and targets ``Y`` (n, K) with the held-out
block of each row: what :class:`OnlineSums` keeps of a first call of fewer rows than
features."""


class OnlineSums:
    """Readout sums kept from one ``partial_fit`` call to the next, per held-out block.

    Starts from the blocks of the first call (those of ``fit``: ``cv`` contiguous blocks,
    or the folds of its groups); each later call's rows go to one block, in turn (call
    ``i`` to block ``i mod n_blocks``), or, given groups, each group to its own block (a
    group seen before to the block it had; a new one to the next in turn). Before a call
    is added every sum is weighed by the forgetting factor, so that the part ``j`` calls
    old weighs ``factor ** j``: the sums of a weighted batch ridge. The weighing is one
    number (the stored sums times ``weight`` are the sums), so that forgetting costs
    nothing per call; the stored sums are rescaled when that number gets small.
    """

    def __init__(self, blocks, cv, groups=None, folds=None, rng=None):
        """``blocks``: the first call's ``(G_k, ZtY_k, yty_k)``; at least ``cv`` blocks in
        all; ``groups`` and ``folds`` (the fold of each training sequence, as
        :func:`group_folds` gives it, or None): each group's block remembered; ``rng``:
        the first call's random generator, which the later calls go on with. ``blocks``
        a :class:`KeptRows` instead: the first call's rows, kept as they are (fewer rows
        than features: smaller than their sums) and summed per block when the sums are
        first needed."""
        self._cv = cv
        self._rows_kept = None
        if isinstance(blocks, KeptRows):
            Z, Y, fold = blocks
            self._rows_kept = (np.array(Z, dtype=float), np.array(Y, dtype=float),
                               np.asarray(fold, dtype=np.intp))
            self._blocks = None
        else:
            self._blocks = self._padded(blocks, cv)
        self.block_of_label = ({} if folds is None else
                               {g: int(f) for g, f in zip(np.asarray(groups).tolist(), folds,
                                                          strict=True)})
        self.rng = rng
        self.n_calls = 1
        self.weight = 1.0
        # whether the solve of the last call chooses alpha again (the call had groups)
        self.rechoose = False
        # whether alpha was chosen by something the sums do not hold (the recursive
        # strategy's open-loop forecasts): it then stays
        self.fixed_alpha = False

    @staticmethod
    def _padded(blocks, cv):
        blocks = [None if b is None else [np.array(a, dtype=float) for a in b]
                  for b in blocks]
        return blocks + [None] * max(0, cv - len(blocks))

    @property
    def blocks(self):
        """The per-block sums ``[G_k, ZtY_k, yty_k]`` (None: a block without rows yet)."""
        if self._blocks is None:  # the kept rows, summed now
            Z, Y, fold = self._rows_kept
            sums = BlockSums(Z.shape[0], 1, fold)
            sums.add(Z, Y)
            self._blocks = self._padded([sums.by_block().get(k) for k in
                                         range(int(fold.max()) + 1)], self._cv)
            self._rows_kept = None
        return self._blocks

    @blocks.setter
    def blocks(self, value):
        self._blocks, self._rows_kept = value, None

    def __setstate__(self, state):
        if "blocks" in state:  # pickled before the rows could be kept
            state["_blocks"] = state.pop("blocks")
            state.setdefault("_rows_kept", None)
            state.setdefault("_cv", len(state["_blocks"]))
        self.__dict__.update(state)

    # rows buffered by add_row before they are added to the sums in one product each
    _ROW_BUFFER = 64
    # the inverse of the penalised Gram matrix and the readout solved with it
    # (:class:`RidgeUpdate`), kept for a rank-m update by the next small call; any other
    # change of the sums drops it (None: none; a class default, so that a model pickled
    # before it existed has it too)
    update = None

    def add_row(self, k, z, y, factor):
        """Forget by ``factor``, then add one row ``z -> y`` (a call of one window) to
        block ``k``. The rows are buffered and added :attr:`_ROW_BUFFER` at a time (one
        matrix product instead of an outer product per row); every read of the sums
        adds them first."""
        self.update = None
        self.decay(factor)
        buf = getattr(self, "_rows", None)
        if buf is None or buf[0].shape[1] != z.size or buf[1].shape[1] != y.size:
            self._flush()
            buf = self._rows = [np.empty((self._ROW_BUFFER, z.size)),
                                np.empty((self._ROW_BUFFER, y.size)),
                                np.empty(self._ROW_BUFFER, dtype=np.intp),
                                np.empty(self._ROW_BUFFER), 0]
        i = buf[4]
        buf[0][i], buf[1][i], buf[2][i], buf[3][i] = z, y, k, 1.0 / self.weight
        buf[4] = i + 1
        if buf[4] == self._ROW_BUFFER:
            self._flush()

    def _flush(self):
        buf = getattr(self, "_rows", None)
        if buf is None or not buf[4]:
            return
        n = buf[4]
        Z, Y, blocks, w = buf[0][:n], buf[1][:n], buf[2][:n], buf[3][:n]
        for k in np.unique(blocks):
            rows = blocks == k
            Zw = Z[rows] * w[rows, None]
            yy = np.einsum("i,ij,ij->j", w[rows], Y[rows], Y[rows])
            # products of at most 64 rows: one BLAS thread (two took 86 ms instead of 3
            # for the first flush of the main job's model, waking the thread pool)
            with limit_blas_threads(1):
                G, ZtY = Zw.T @ Z[rows], Zw.T @ Y[rows]
            if self.blocks[k] is None:
                self.blocks[k] = [G, ZtY, yy]
            else:
                self.blocks[k][0] += G
                self.blocks[k][1] += ZtY
                self.blocks[k][2] += yy
        buf[4] = 0

    def decay(self, factor):
        """Weigh every sum by ``factor`` (the forgetting of one call)."""
        self.weight *= float(factor)
        if self.weight < 1e-150:
            self._flush()  # the buffered rows' weights are on the current scale
            for b in self.blocks:
                if b is not None:
                    for a in b:
                        a *= self.weight
            self.weight = 1.0

    def call_blocks(self, n_sequences, groups=None):
        """The block of each sequence of a new call (advances the turn)."""
        n = len(self.blocks)
        if groups is None:
            out = np.full(n_sequences, self.n_calls % n, dtype=np.intp)
        else:
            out = np.empty(n_sequences, dtype=np.intp)
            for i, label in enumerate(np.asarray(groups).tolist()):
                if label not in self.block_of_label:
                    self.block_of_label[label] = len(self.block_of_label) % n
                out[i] = self.block_of_label[label]
        self.n_calls += 1
        return out

    def add(self, k, G, ZtY, yty):
        """Add the sums of some rows to block ``k``."""
        w = 1.0 / self.weight
        if self.blocks[k] is None:
            self.blocks[k] = [np.array(G, dtype=float) * w, np.array(ZtY, dtype=float) * w,
                              np.array(yty, dtype=float) * w]
        elif w == 1.0:
            self.blocks[k][0] += G
            self.blocks[k][1] += ZtY
            self.blocks[k][2] += yty
        else:
            for a, b in zip(self.blocks[k], (G, ZtY, yty), strict=True):
                a += w * np.asarray(b)

    def add_call(self, call_blocks, factor):
        """Forget by ``factor``, then add a call's sums ``{block: (G, ZtY, yty)}``."""
        self.update = None
        self.decay(factor)
        for k, b in call_blocks.items():
            self.add(int(k), *b)

    def sums(self):
        """The blocks that received rows, as ``(G_k, ZtY_k, yty_k)`` tuples."""
        self._flush()
        w = self.weight
        return [tuple(a if w == 1.0 else a * w for a in b) for b in self.blocks
                if b is not None]

    @property
    def nbytes(self):
        buf = getattr(self, "_rows", None)
        extra = 0 if buf is None else sum(a.nbytes for a in buf[:4])
        if self.update is not None:
            extra += self.update.nbytes
        if self._blocks is None:
            return int(sum(a.nbytes for a in self._rows_kept)) + extra
        return int(sum(a.nbytes for b in self._blocks if b is not None for a in b)) + extra


class RidgeUpdate:
    """A ridge readout kept with the inverse of its penalised Gram matrix, for rank-m
    updates: ``P = (G + alpha diag(pen))^-1`` and ``W = P @ ZtY`` (``pen`` as in
    :func:`ridge_solve`). Adding ``m`` rows ``Z -> T`` is the Woodbury identity,
    ``O(D**2 m + D K m)`` instead of a new solve's ``O(D**3 + D**2 K)``; the result
    equals the solve on the sums with the rows added (to round-off). ``P`` and ``W`` are
    C-ordered float64 (updated in place).
    """

    def __init__(self, G, W, alpha, weights=None, n_unpenalized=1):
        self.P = np.ascontiguousarray(ridge_inverse(G, alpha, weights, n_unpenalized))
        self.W = np.array(W, dtype=np.float64, order="C")

    def add_rows(self, Z, T):
        """Add the rows ``Z`` (m, D) with targets ``T`` (m, K) in place, one by one
        (Sherman-Morrison: the Woodbury identity of rank m as m steps of rank 1, each a
        pair of matrix-vector products and of in-place rank-1 updates, BLAS ``dger``);
        returns ``W``."""
        from scipy.linalg.blas import dger

        P, W = self.P, self.W
        # one BLAS thread: these products take tens of microseconds, and handing them to
        # two threads made a row take 1 ms instead of 0.14 (2-core machine)
        with limit_blas_threads(1):
            for z, t in zip(np.asarray(Z, dtype=np.float64),
                            np.asarray(T, dtype=np.float64), strict=True):
                pz = P @ z
                c = 1.0 / (1.0 + z @ pz)
                r = t - z @ W
                # on the transposed (Fortran-ordered) views, so that dger writes in
                # place: P -= c pz pz^T, W += c pz r^T
                dger(-c, pz, pz, a=P.T, overwrite_a=1)
                dger(c, r, pz, a=W.T, overwrite_a=1)
        return W

    @property
    def nbytes(self):
        return int(self.P.nbytes + self.W.nbytes)


def _equilibrated(G, alpha, weights, n_unpenalized):
    """``(A_s, d)``: the penalised matrix ``A = G + alpha P`` (``P`` as in
    :func:`ridge_solve`) Jacobi-scaled, ``A_s = A / d d^T`` with ``d = sqrt(diag(A))``."""
    D = G.shape[0]
    A = G.copy()
    pen = np.full(D, float(alpha))
    if weights is not None:
        pen *= weights
    pen[:n_unpenalized] = 0.0
    A[np.diag_indices(D)] += pen
    d = np.sqrt(np.clip(np.diag(A), np.finfo(float).tiny, None))
    return A / d[:, None] / d[None, :], d


def ridge_inverse(G, alpha, weights=None, n_unpenalized=1):
    """``(G + alpha P)^-1``, ``P`` the penalty of :func:`ridge_solve` (Jacobi-scaled,
    Cholesky; the pseudo-inverse where the matrix is singular)."""
    A_s, d = _equilibrated(G, alpha, weights, n_unpenalized)
    D = G.shape[0]
    with limit_blas_threads(_solve_threads(D, D)):
        try:
            factor = scipy.linalg.cho_factor(A_s, check_finite=False)
            inv = scipy.linalg.cho_solve(factor, np.eye(D), check_finite=False)
        except np.linalg.LinAlgError:
            inv = np.linalg.pinv(A_s, hermitian=True)
    inv = inv / d[:, None] / d[None, :]
    return (inv + inv.T) / 2


def ridge_solve(G, ZtY, alpha, n_unpenalized=1, weights=None):
    """Solve ``(G + alpha P) W = ZtY`` for the ridge readout.

    ``G = Z^T Z`` is the Gram matrix of the features ``Z = [1, x, u]``; ``P`` is the
    diagonal of ``weights`` (None: ones) except for the first ``n_unpenalized`` entries,
    which are 0 (the bias is not penalised).
    Features are equilibrated (Jacobi scaling) and the system solved by Cholesky through
    :func:`scipy.linalg.solve`; when LAPACK reports the matrix singular or
    ill-conditioned, the minimum-norm least-squares solution (:func:`scipy.linalg.lstsq`,
    SVD based) is used instead.
    """
    A_s, d = _equilibrated(G, alpha, weights, n_unpenalized)
    D = G.shape[0]
    B_s = ZtY / d[:, None]
    with limit_blas_threads(_solve_threads(D, int(np.prod(ZtY.shape[1:])))):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                W_s = scipy.linalg.solve(A_s, B_s, assume_a="pos", check_finite=False)
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgWarning):
            W_s = scipy.linalg.lstsq(A_s, B_s, check_finite=False, lapack_driver="gelsd")[0]
    return W_s / d[:, None]


class RidgeChoice:
    """A chosen ridge readout: per group of target columns, an alpha and penalty weights.

    ``groups`` ``[None]`` means all columns; an alpha of ``inf`` makes those columns 0
    (the zero readout).
    """

    def __init__(self, groups, alphas, weights):
        self.groups, self.alphas, self.weights = groups, alphas, weights

    def solve(self, G, ZtY):
        if self.groups == [None]:
            a = self.alphas[0]
            return (np.zeros_like(ZtY) if np.isinf(a)
                    else ridge_solve(G, ZtY, a, weights=self.weights[0]))
        readout = np.zeros_like(ZtY)
        for g, a, w in zip(self.groups, self.alphas, self.weights, strict=True):
            if np.isfinite(a):
                readout[:, g] = ridge_solve(G, ZtY[:, g], a, weights=w)
        return readout

    def forecast_rows(self, G, ZtY, Z):
        """``Z @ solve(G, ZtY)`` for a few rows ``Z``, without the readout: the penalised
        Gram matrix is symmetric, so each group's solve takes the rows as right-hand
        sides (as many as rows, where the readout has as many as target columns)."""
        groups = [slice(None)] if self.groups == [None] else self.groups
        out = np.zeros((Z.shape[0], ZtY.shape[1]))
        for g, a, w in zip(groups, self.alphas, self.weights, strict=True):
            if np.isfinite(a):
                out[:, g] = ridge_solve(G, Z.T, a, weights=w).T @ ZtY[:, g]
        return out

    def solve_projected(self, G, ZtY, project):
        """The readout of :meth:`solve` mapped by ``project(columns, column_indices)``.

        ``project`` is linear (the coordinates of a factored readout,
        :func:`project_columns`), so each group's columns are
        projected before they are solved: one solve per group with as many right-hand
        sides as coordinates, instead of one per target column.
        """
        groups = [slice(None)] if self.groups == [None] else [
            slice(int(g[0]), int(g[-1]) + 1)
            if np.array_equal(g, np.arange(g[0], g[-1] + 1)) else g for g in self.groups]
        out = None
        for g, a, w in zip(groups, self.alphas, self.weights, strict=True):
            part = project(ZtY[:, g], g)
            part = (np.zeros_like(part) if np.isinf(a)
                    else ridge_solve(G, part, a, weights=w))
            out = part if out is None else out + part
        return out


def training_sums(G_all, Z_all, fold):
    """The sums a held-out block's readout is fitted on: every block's but its own, and
    but the rows purged beside it (a fold ``(G_k, ZtY_k, yty_k, G_purged, ZtY_purged)``:
    the neighbours that share samples with the held-out windows, see
    :func:`purge_width`)."""
    G, Zy = G_all - fold[0], Z_all - fold[1]
    if len(fold) > 3:
        G, Zy = G - fold[3], Zy - fold[4]
    return G, Zy


# Consecutive windows read by purge_width to find the stride.
_OVERLAP_PAIRS = 64


def purge_width(S):
    """Neighbouring windows of ``S`` (n, L, C) that share samples with a window: 0 when
    consecutive windows do not overlap.

    Windows cut from one recording at a stride ``s < L`` share ``L - s`` steps with the
    next: ``ceil(L / s) - 1`` neighbours on each side overlap it. A held-out block of
    windows is separated from the fitted ones by that many windows (purged folds, as
    ``TimeSeriesSplit(gap=...)``); the stride is read from the first pair of
    consecutive windows that overlap (a window whose first frame recurs in the one
    before it, the rest matching).
    """
    n, L = S.shape[:2]
    if n < 2 or L < 2:
        return 0
    # the first pairs tell: windows cut from one recording overlap from the first pair
    # on (of each recording; a batch of several recordings has its boundaries between)
    for i in range(min(n - 1, _OVERLAP_PAIRS)):
        hits = np.flatnonzero(np.all(S[i, 1:] == S[i + 1, 0], axis=-1)) + 1
        for s in hits:
            if np.array_equal(S[i, s:], S[i + 1, : L - s]):
                return int(-(-L // s)) - 1
    return 0


def window_overlap(X, y=None):
    """:func:`purge_width` of primers ``X`` (n, P, C), read with their futures ``y``
    (n, H, C) where ``y`` has their windows and channels (else of ``X`` alone)."""
    S = X
    if (isinstance(y, np.ndarray) and y.ndim == 3 and y.shape[0] == X.shape[0]
            and y.shape[2] == X.shape[2]):
        S = np.concatenate([X, y], axis=1)
    return purge_width(S)


def purged_labels(n_rows, n_blocks, width, sequence=None):
    """Sub-block labels of ``n_rows`` rows in ``n_blocks`` contiguous blocks, for folds
    purged by ``width`` rows: ``3 k`` the first ``width`` rows of block ``k``, ``3 k + 2``
    its last ``width``, ``3 k + 1`` the rest. None where a block is too short to keep
    ``width`` rows apart on both sides (``2 width + 1`` rows).

    Held out, block ``k`` is fitted without itself and without the last ``width`` rows
    of block ``k - 1`` and the first ``width`` of block ``k + 1``
    (:func:`purged_folds`). With ``sequence`` (the sequence of each row, rows
    sequence-major), an edge row counts only where its neighbour across the edge is of
    its own sequence: rows of two sequences share no sample.
    """
    labels = np.empty(n_rows, dtype=np.intp)
    for k, sl in enumerate(contiguous_blocks(n_rows, n_blocks)):
        size = sl.stop - sl.start
        if size < 2 * width + 1:
            return None
        part = np.ones(size, dtype=np.intp)
        part[:width], part[size - width :] = 0, 2
        if sequence is not None:
            own = sequence[sl]
            before = sequence[sl.start - 1] if sl.start > 0 else -1
            after = sequence[sl.stop] if sl.stop < n_rows else -1
            part[(part == 0) & (own != before)] = 1
            part[(part == 2) & (own != after)] = 1
        labels[sl] = 3 * k + part
    return labels


def purged_block_labels(n_rows, n_blocks, width, sequence=None):
    """:func:`purged_labels` in as many of ``n_blocks`` contiguous blocks as can each keep
    ``width`` rows apart on both sides; None without overlap (``width`` 0) or where not
    even two blocks fit (the caller warns)."""
    n_fit = min(n_blocks, n_rows // (2 * width + 1)) if width else 0
    return purged_labels(n_rows, n_fit, width, sequence) if n_fit >= 2 else None


def purged_folds(sub_blocks):
    """Folds ``(G_k, ZtY_k, yty_k, G_purged, ZtY_purged)`` from the sums of the
    sub-blocks of :func:`purged_labels` (``{label: (G, ZtY, yty)}``)."""
    n_blocks = max(sub_blocks) // 3 + 1

    def total(labels):
        parts = [sub_blocks[j] for j in labels if j in sub_blocks]
        return tuple(sum(p[i] for p in parts) for i in range(3)) if parts else None

    out = []
    for k in range(n_blocks):
        own = total([3 * k, 3 * k + 1, 3 * k + 2])
        purged = total([j for j in (3 * k - 1, 3 * k + 3) if 0 <= j < 3 * n_blocks])
        if purged is None:
            out.append(own)
        else:
            out.append(own + purged[:2])
    return out


class HeldOutRows:
    """Which training rows of a readout are held out together: the one rule of every
    forecaster's held-out choice and interval calibration.

    ``n_rows`` rows, sequence-major (``rows_per_sequence`` of each of the sequences).
    With ``folds`` (the fold of each sequence, :func:`group_folds`) a row is held out with
    its sequence's fold. Without, the rows fall in ``n_blocks`` contiguous blocks; when
    neighbouring rows share samples (``width`` rows on each side, :func:`purge_width`)
    the blocks are purged (:func:`purged_block_labels`: each held out without its
    neighbours' nearest ``width`` rows), in as many blocks as can keep them apart. Where
    not even two can, ``overlapping`` is True and :meth:`warn` says so.

    Attributes: ``labels`` (the sub-block of each row of purged folds, else None),
    ``fold`` (the held-out block of each row, ``0 .. n_blocks - 1``), ``purged`` (per
    block, the rows left out of its training rows beside its own; None unpurged),
    ``n_blocks``.
    """

    def __init__(self, n_rows, n_blocks, folds=None, width=0, rows_per_sequence=1):
        self.n_rows, self.width = int(n_rows), int(width)
        # rows of one sequence (windows cut at each of its steps) overlap their
        # neighbours of that sequence only
        sequence = (np.arange(n_rows) // rows_per_sequence if rows_per_sequence > 1
                    else None)
        self.labels = (purged_block_labels(n_rows, n_blocks, width, sequence)
                       if folds is None and width else None)
        self.overlapping = bool(folds is None and width and self.labels is None
                                and n_rows >= 2)
        if self.labels is not None:
            self.fold = self.labels // 3
            self.purged = [np.flatnonzero((self.labels == 3 * k - 1)
                                          | (self.labels == 3 * k + 3))
                           for k in range(int(self.fold.max()) + 1)]
            self._layout = (n_rows, 1, self.labels)
        else:
            rows = None if folds is None else np.repeat(folds, rows_per_sequence)
            self._layout = (n_rows, n_blocks, rows)
            self.fold = BlockSums(*self._layout).row_blocks(np.arange(n_rows))
            self.purged = None
        self.n_blocks = int(self.fold.max()) + 1 if self.fold.size else 0

    def block_sums(self):
        """An empty :class:`BlockSums` that keeps the blocks (sub-blocks) apart."""
        return BlockSums(*self._layout)

    def folds_of(self, sums):
        """The held-out folds ``[(G_k, ZtY_k, yty_k[, G_purged, ZtY_purged]), ...]`` of
        the filled :meth:`block_sums`."""
        return purged_folds(sums.by_block()) if self.labels is not None else sums.sums()

    def row_form(self, Z, Y):
        """The rows themselves, with these folds (:class:`~._ridge_rows.RowForm`)."""
        from sktactile.utils._ridge_rows import RowForm

        return RowForm(Z, Y, self.fold, self.purged)

    def blocks_of(self, Z, Y, from_rows):
        """The folds of the rows ``Z``, ``Y``: a :class:`~._ridge_rows.RowForm`, or
        (``from_rows`` False) their sums."""
        if from_rows:
            return self.row_form(Z, Y)
        sums = self.block_sums()
        sums.add(Z, Y)
        return self.folds_of(sums)

    def warn(self, chosen="the ridge strength", errors="held-out errors",
             numeric_alpha=True, stacklevel=5):
        """Warn (:class:`~sktactile.exceptions.OverlappingWindowsWarning`) when the rows
        overlap their neighbours and are too few to purge."""
        if not self.overlapping:
            return
        from sktactile.exceptions import OverlappingWindowsWarning  # above utils

        remedy = ", more windows, or a numeric alpha" if numeric_alpha else " or more windows"
        warnings.warn(
            f"The {self.n_rows} training windows overlap their neighbours ({self.width} on "
            f"each side), too many to hold out two blocks apart from the rest: the "
            f"{errors} that choose {chosen} (and the interval calibration) score windows "
            "against fitted neighbours that share their samples. Give groups (the trial "
            f"or recording of each window){remedy}.", OverlappingWindowsWarning,
            stacklevel=stacklevel)


def ridge_cv_errors(folds, alphas, groups=None):
    """Held-out squared errors of the ridge readout for each alpha, from Gram matrices.

    ``folds`` holds, per block of training rows, ``(G_k, ZtY_k, yty_k)``: the Gram matrix
    ``Z_k^T Z_k`` of the features ``Z = [1, F]`` (first column the bias, unpenalised), the
    cross products ``Z_k^T Y_k`` and the sum of ``Y_k**2`` (a number, or one per target
    column). For each block ``k`` the readout is solved on all the other blocks
    (``G - G_k``) and its squared error on block ``k`` is computed from block ``k``'s
    sums alone: no row is touched again, and each alpha costs a few operations on
    ``D x D`` arrays after one eigendecomposition per block.

    With the bias unpenalised, the readout of the training rows is
    ``W_F = V diag(1 / (e + alpha)) V^T B`` (``V, e`` the eigenvectors and eigenvalues of
    the centred Gram matrix of ``F``, ``B`` the centred cross products) and
    ``b = ybar - mbar W_F``; the held-out error
    ``|Y_k - Z_k W|^2 = yty_k - 2 tr(W^T Z_k^T Y_k) + tr(W^T G_k W)`` is expanded in the
    eigenbasis, for every alpha at once. The error of a group of target columns is the
    same sum over its columns only (``yty_k`` must then be given per column).

    Parameters
    ----------
    folds : list of tuple
        ``(G_k, ZtY_k, yty_k)`` per block of rows.
    alphas : array-like of shape (n_alphas,)
        Ridge strengths.
    groups : list of array-like of int, default=None
        Column indices of the targets, one array per group whose error is wanted
        separately (each group can then take its own alpha); None: one error over all
        columns.

    Returns
    -------
    errors : ndarray of shape (n_alphas,) or (n_alphas, n_groups)
        Sum over blocks of the held-out squared error (of each group).
    """
    alphas = np.asarray(alphas, dtype=float)
    G_all = sum(f[0] for f in folds)
    Z_all = sum(f[1] for f in folds)
    if groups is not None and any(np.ndim(f[2]) == 0 for f in folds):
        raise ValueError("errors per group of columns need yty_k per column")
    cols = [slice(None)] if groups is None else [np.asarray(g, dtype=int) for g in groups]
    errors = np.zeros((alphas.size, len(cols)))
    D, K = G_all.shape[0], Z_all.shape[1]
    big = _product_threads(D * D * K)
    for fold in folds:
        G_k, Z_k, yty_k = fold[:3]
        with limit_blas_threads(_solve_threads(D)):
            G, Zy = training_sums(G_all, Z_all, fold)
            n = G[0, 0]
            if n <= 0:
                raise ValueError("every training fold needs at least one row")
            s, FtF = G[1:, 0], G[1:, 1:]
            z0, FtY = Zy[0], Zy[1:]
            mbar, ybar = s / n, z0 / n
            S = FtF - np.outer(s, s) / n
            e, V = np.linalg.eigh((S + S.T) / 2)
            e = np.clip(e, 0.0, None)
        with limit_blas_threads(big):
            Q = V.T @ (FtY - np.outer(s, z0) / n)
            VF_k = V.T @ Z_k[1:]
        with limit_blas_threads(_solve_threads(D)):
            c = V.T @ mbar
            n_k, s_k, H_k = G_k[0, 0], G_k[1:, 0], G_k[1:, 1:]
            z0_k = Z_k[0]
            t_k = V.T @ s_k
            Hv = V.T @ H_k @ V
            # 1 / (e + alpha) for every alpha (columns); alpha = 0: the pseudo-inverse
            R = np.empty((e.size, alphas.size))
            pos = alphas > 0
            R[:, pos] = 1.0 / (e[:, None] + alphas[None, pos])
            R[:, ~pos] = np.where(e > 1e-12 * e.max(), 1.0 / np.where(e > 0, e, 1.0), 0.0)[:, None]
            CR = c[:, None] * R
        yty_k = np.asarray(yty_k, dtype=float)
        for j, g in enumerate(cols):
            Q_g = Q[:, g]
            with limit_blas_threads(big if groups is None else _product_threads(Q_g.size * D)):
                QQ = Q_g @ Q_g.T
            with limit_blas_threads(_solve_threads(D)):
                qy = Q_g @ ybar[g]
                u = np.einsum("ij,ij->i", Q_g, VF_k[:, g])
                qz0 = Q_g @ z0_k[g]
                yz = float(ybar[g] @ z0_k[g])
                yy = float(ybar[g] @ ybar[g])
                yty = float(np.sum(yty_k if yty_k.ndim == 0 else yty_k[g]))
                QQCR = QQ @ CR
                cross = yz - CR.T @ qz0 + R.T @ u
                bb = yy - 2.0 * (CR.T @ qy) + np.einsum("ia,ia->a", CR, QQCR)
                bs = np.einsum("ia,ia->a", R * t_k[:, None], qy[:, None] - QQCR)
                quad = np.einsum("ia,ia->a", R, (QQ * Hv) @ R)
                errors[:, j] += yty - 2.0 * cross + n_k * bb + 2.0 * bs + quad
    return errors[:, 0] if groups is None else errors


# ----------------------------------------------------------------------------- factored readout
def gram_root(G):
    """``R`` with ``R^T R = G`` for a symmetric positive semi-definite ``G``.

    The upper Cholesky factor where ``G`` is positive definite (1 ms for 400 features),
    else from the eigendecomposition (30 ms). The readout's factors depend on ``G``
    only through ``R^T R`` (:func:`reduced_rank`, :func:`horizon_basis`), so any root
    gives them.
    """
    with limit_blas_threads(_solve_threads(G.shape[0])):
        S = (G + G.T) / 2
        try:
            return scipy.linalg.cholesky(S, lower=False, check_finite=False)
        except np.linalg.LinAlgError:
            lam, U = np.linalg.eigh(S)
            return np.sqrt(np.clip(lam, 0.0, None))[:, None] * U.T


def _leading(C, n):
    """The ``n`` leading eigenvectors of ``C`` with their eigenvalues, fewer where the
    rest are zero (to rounding)."""
    s2, U = np.linalg.eigh((C + C.T) / 2)
    s2, U = s2[::-1], U[:, ::-1]
    keep = int(np.sum(s2 > max(s2[0], 0.0) * C.shape[0] * np.finfo(float).eps)) if s2.size else 0
    r = min(int(n), keep)
    return s2[:r], U[:, :r]


def _principal_directions(E, n):
    """The ``n`` leading right singular vectors of ``E`` (D, K): ``(K, r)``, ``r <= n``.

    From the smaller of the two Gram matrices, ``E^T E`` (K by K) or ``E E^T`` (D by D).
    """
    D, K = E.shape
    with limit_blas_threads(_product_threads(D * min(D, K) * max(D, K))):
        C = E.T @ E if K <= D else E @ E.T
    with limit_blas_threads(_solve_threads(C.shape[0])):
        s2, U = _leading(C, n)
    if K <= D:
        return U
    with limit_blas_threads(_product_threads(D * K * max(1, U.shape[1]))):
        return (E.T @ U) / np.sqrt(np.maximum(s2, np.finfo(float).tiny))


def horizon_basis(E, n_channels, rank):
    """The leading shapes over the steps of the fitted values, shared by the channels.

    ``E = R W`` (D, n_steps * n_channels, step-major columns) with ``R^T R = G``, the
    Gram matrix of the training features: the fitted values of channel ``c`` over the
    steps are ``Z W_c``, and their Gram matrix over the steps is ``E_c^T E_c``. The
    shapes are the first step itself, then the eigenvectors of ``sum_c E_c^T E_c`` over
    the later steps by decreasing eigenvalue: the principal directions over the steps of
    every channel's fitted values at once. Returns ``Phi`` of shape ``(n_steps, k)``,
    orthonormal columns, ``k <= rank``.
    """
    D = E.shape[0]
    H = E.shape[1] // n_channels
    with limit_blas_threads(_product_threads(D * H * E.shape[1])):
        Et = E.reshape(D, H, n_channels).transpose(1, 0, 2).reshape(H, -1)
    return horizon_basis_of_steps(Et, rank)


def horizon_basis_of_steps(Et, rank):
    """:func:`horizon_basis` from ``Et`` (n_steps, m): each step's row holding that
    step of every channel of ``E`` (any order, the same in every row)."""
    H = Et.shape[0]
    with limit_blas_threads(_product_threads(H * Et.size)):
        M = Et @ Et.T
    # the first step is a shape of its own: the smallest change from the last frame, it
    # weighs little in the steps' variance, yet it is what a controller reads first
    phi = np.zeros((H, min(rank, H)))
    phi[0, 0] = 1.0
    with limit_blas_threads(_solve_threads(H)):
        later = _leading(M[1:, 1:], min(rank, H) - 1)[1]
    phi[1:, 1 : 1 + later.shape[1]] = later
    return phi[:, : 1 + later.shape[1]]


def to_horizon_basis(W, phi, n_channels):
    """Step-major columns (D, n_steps * C) -> their coordinates on ``phi``: (D, k * C)."""
    D = W.shape[0]
    return np.matmul(phi.T, W.reshape(D, -1, n_channels)).reshape(D, -1)


def from_horizon_basis(Wc, phi, n_channels):
    """Coordinates on ``phi`` (rows, k * C) -> step-major columns (rows, n_steps * C)."""
    m = Wc.shape[0]
    return np.matmul(phi, Wc.reshape(m, -1, n_channels)).reshape(m, -1)


def reduced_rank(G, W, rank, R=None):
    """The readout ``W`` projected on the ``rank`` leading directions of its fitted values.

    ``G = Z^T Z`` is the Gram matrix of the training features (``R``, with
    ``R^T R = G``, may be given instead of being computed). The fitted values ``Z W``
    (rows by target columns) have the principal directions ``v_1, v_2, ...`` in target
    space (the eigenvectors of ``W^T G W``, by decreasing eigenvalue); the reduced-rank
    readout is ``W V_r V_r^T``, the ridge readout whose fitted values are their best
    rank-``r`` approximation (reduced-rank ridge regression). Computed from ``E = R W``
    (``Z W = Q E`` for an orthonormal ``Q``), on the smaller of its two Gram matrices.

    Parameters
    ----------
    G : ndarray of shape (D, D)
        Gram matrix of the features.
    W : ndarray of shape (D, K)
        Readout.
    rank : int
        Rank wanted; fewer directions are kept where the fitted values have lower rank
        (none for a zero readout).
    R : ndarray of shape (D, D), default=None
        A root of ``G`` (:func:`gram_root`).

    Returns
    -------
    left : ndarray of shape (D, r)
        ``W V_r``: the weights from the features to the ``r`` components.
    basis : ndarray of shape (r, K)
        ``V_r^T``: the components in target space (orthonormal rows).
    """
    D, K = W.shape
    R = gram_root(G) if R is None else R
    with limit_blas_threads(_product_threads(D * D * K)):
        E = R @ W
    V = _principal_directions(E, rank)
    with limit_blas_threads(_product_threads(D * K * max(1, V.shape[1]))):
        return W @ V, np.ascontiguousarray(V.T)


def factored_readout(G, W, n_channels, horizon_rank, rank):
    """The readout ``W`` (step-major columns) in factored form.

    ``W ~ from_horizon_basis(left @ basis, Phi)``: its columns projected on the
    ``horizon_rank`` leading shapes over the steps (:func:`horizon_basis`; None: no
    projection, ``Phi`` None), then reduced to ``rank`` (:func:`reduced_rank` of the
    coordinates; None: no reduction, ``basis`` None and ``left`` the coordinates).

    Returns
    -------
    left : ndarray of shape (D, r) or (D, k * C)
    basis : ndarray of shape (r, k * C), or None
    phi : ndarray of shape (n_steps, k), or None
    """
    R = gram_root(G)
    phi = None
    if horizon_rank is not None:
        with limit_blas_threads(_product_threads(W.shape[0] * W.size)):
            E = R @ W
        phi = horizon_basis(E, n_channels, horizon_rank)
        W = to_horizon_basis(W, phi, n_channels)
    if rank is None:
        return W, None, phi
    left, basis = reduced_rank(G, W, rank, R)
    return left, basis, phi


def factored_cv_errors(folds, solve, n_channels, horizon_ranks, ranks):
    """Held-out squared errors of the factored readout for each horizon rank and rank.

    For each block ``k`` of ``folds`` (``(G_k, ZtY_k, yty_k)``, as for
    :func:`ridge_cv_errors`), the readout ``solve(G - G_k, ZtY - ZtY_k)`` of the other
    blocks is factored as by :func:`factored_readout` (its shapes over the steps and
    its components found on those blocks alone) and its squared error on block ``k``
    computed from block ``k``'s sums:
    ``yty_k - 2 tr(W_r^T Z_k^T Y_k) + tr(W_r^T G_k W_r)``. The shapes and the
    components are nested (orthonormal, by decreasing variance), so one factoring to the
    largest rank serves every rank of a horizon rank, and the leading shapes of the
    largest horizon rank serve the others.

    Parameters
    ----------
    folds : list of tuple
        ``(G_k, ZtY_k, yty_k)`` per block of rows.
    solve : callable
        ``solve(G, ZtY) -> W``, the full readout (with the chosen ridge strengths).
    n_channels : int
        Channels of the step-major target columns.
    horizon_ranks : list of int, or [None]
        Horizon ranks (>= 1); ``[None]``: no projection on shapes over the steps.
    ranks : array-like of int
        Ranks (>= 1).

    Returns
    -------
    errors : ndarray of shape (n_horizon_ranks, n_ranks)
        Sum over blocks of the held-out squared error.
    """
    ranks = np.asarray(ranks, dtype=int)
    G_all = sum(f[0] for f in folds)
    Z_all = sum(f[1] for f in folds)
    errors = np.zeros((len(horizon_ranks), ranks.size))
    projected = horizon_ranks[0] is not None
    for fold in folds:
        G_k, Z_k, yty_k = fold[:3]
        G, Zy = training_sums(G_all, Z_all, fold)
        W = solve(G, Zy)
        D = W.shape[0]
        R = gram_root(G)
        with limit_blas_threads(_product_threads(D * W.size)):
            E = R @ W
        if projected:
            phi = horizon_basis(E, n_channels, max(horizon_ranks))
            # coordinates on the leading shapes: the first k * C columns are those of k
            W, Z_k, E = (to_horizon_basis(a, phi, n_channels) for a in (W, Z_k, E))
        for i, k in enumerate(horizon_ranks):
            cols = slice(None) if k is None else slice(0, min(k, phi.shape[1]) * n_channels)
            V = _principal_directions(E[:, cols], int(ranks.max()))
            with limit_blas_threads(_product_threads(D * W[:, cols].size)):
                left = W[:, cols] @ V
                P = Z_k[:, cols] @ V  # the held-out cross products in the components
            with limit_blas_threads(_solve_threads(D)):
                # the error of the first r components, for every r from 0
                cross = np.cumsum(np.r_[0.0, np.einsum("ir,ir->r", left, P)])
                quad = np.cumsum(np.r_[0.0, np.einsum("ir,ir->r", left, G_k @ left)])
            r = np.minimum(ranks, V.shape[1])
            errors[i] += float(np.sum(yty_k)) - 2.0 * cross[r] + quad[r]
    return errors


def rank_cv_errors(folds, solve, ranks):
    """Held-out squared errors of the reduced-rank readout for each rank (no shapes over
    the steps): :func:`factored_cv_errors` with ``horizon_ranks=[None]``."""
    return factored_cv_errors(folds, solve, 1, [None], ranks)[0]


# ----------------------------------------------------------------------------- held-out readouts
def project_columns(B, cols, phi, basis, n_channels, n_steps):
    """Step-major target columns of ``B`` in the coordinates of a factored readout.

    ``B`` (D, n_cols) holds the target columns ``cols`` (indices into the step-major
    ``n_steps * n_channels`` columns, or a slice of them; whole steps) of cross products or of a readout. They
    are projected on the shapes over the steps ``phi`` (n_steps, k) (None: none) and the
    components ``basis`` (r, k * n_channels) (None: none): the result ``(D, r)`` is
    ``to_horizon_basis(B_full, phi) @ basis.T`` where ``B_full`` (D, n_steps *
    n_channels) holds ``B`` in its columns and zeros elsewhere (``B_full`` itself
    without either factor). Linear in ``B``, so a ridge solve commutes with it.
    """
    D = B.shape[0]
    if isinstance(cols, slice):
        cols = np.arange(n_steps * n_channels)[cols]
    cols = np.asarray(cols)
    steps = cols[:: n_channels] // n_channels
    coords = B
    if phi is None and basis is None:
        coords = np.zeros((D, n_steps * n_channels))
        coords[:, cols] = B
        return coords
    if phi is not None:
        with limit_blas_threads(_product_threads(D * B.shape[1] * phi.shape[1])):
            coords = np.matmul(phi[steps].T, B.reshape(D, steps.size, n_channels))
        coords = coords.reshape(D, -1)
    if basis is not None:
        if phi is None:
            basis = basis[:, cols]
        with limit_blas_threads(_product_threads(D * coords.shape[1] * basis.shape[0])):
            coords = coords @ basis.T
    return coords


def expand_columns(P, phi, basis, n_channels):
    """The inverse map of :func:`project_columns` on rows: coordinates ``P`` (m, r) to
    the step-major forecast columns (m, n_steps * n_channels)."""
    out = P if basis is None else P @ basis
    if phi is not None:
        out = from_horizon_basis(out, phi, n_channels)
    return out


def is_first_partial_fit(estimator, fitted_attr):
    """Whether this ``partial_fit`` of ``estimator`` is its first (it keeps no readout sums).

    Raises if ``estimator`` is fitted (``fitted_attr``) but keeps no sums (a model fitted
    and pickled before ``fit`` kept them): a later call needs the first call's sums, and
    starting over would lose the fitted model."""
    first = getattr(estimator, "_online", None) is None
    if first and hasattr(estimator, fitted_attr):
        raise ValueError(
            f"This {type(estimator).__name__} keeps no readout sums (it was fitted by a "
            "version whose fit kept none), so partial_fit cannot add to it: refit it with "
            "fit or partial_fit (both keep them)."
        )
    return first


def fit_keeping_sums(estimator, *data):
    """``fit`` (and a first ``partial_fit``) of an estimator that keeps its readout's sums.

    Drops what an earlier ``fit`` or ``partial_fit`` kept, fits through the estimator's
    ``_fit(*data, keep_sums=True)`` (which keeps the readout's sums per held-out block, or
    the rows themselves when they are fewer than the features, as ``_online``) and states
    their size in ``online_nbytes_``: a later ``partial_fit`` adds to them, after ``fit``
    as after a first ``partial_fit``."""
    estimator.__dict__.pop("_online", None)
    estimator._fit(*data, keep_sums=True)
    estimator.online_nbytes_ = estimator._online.nbytes
    return estimator
