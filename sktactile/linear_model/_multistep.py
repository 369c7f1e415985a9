"""The multi-step ridge readout that every direct forecaster fits: one implementation.

:class:`MultiStepReadoutMixin` holds the readout machinery shared by the estimators that
map feature rows to many target columns at once (the ESN family, :class:`MultiStepRidge`,
the lagged ridge): the ridge strength chosen by held-out error over blocks or groups of
rows (per block of forecast steps, and the penalty ratio of feature groups), the factored
readout (shapes over the horizon, reduced rank), the held-out forecasts of the interval
calibration, the readout's product and its size. Each computes in whichever form is
cheaper for the shape: from the rows (:mod:`sktactile.utils._ridge_rows`, fewer rows
than features) or from the Gram sums (:mod:`sktactile.utils._ridge`), with the same
results. :class:`MultiStepRidge` is the public estimator on it: the readout on a user's
own feature rows.
"""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_array
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows
from sktactile.utils._conformal import IntervalForecasterMixin
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._scoring import sequence_r2_score
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context


class MultiStepReadoutMixin:
    """The multi-step ridge readout (not public): alpha choice, factors, held-out
    forecasts, product and size. Reads the parameters ``alpha``, ``alphas``, ``cv``,
    ``readout_rank``, ``readout_ranks``, ``horizon_rank``, ``horizon_ranks`` and
    ``readout_dtype``."""

    def _chooses_from_data(self):
        """Whether fit holds out blocks of rows to choose something (``alpha="auto"``)."""
        return isinstance(self.alpha, str)

    def _chooses_readout_factors(self):
        """Whether ``readout_rank`` or ``horizon_rank`` is ``"auto"``."""
        return "auto" in (self.readout_rank, self.horizon_rank)

    def _n_blocks(self):
        """Blocks of training rows kept apart: ``cv`` when something is chosen, else 1."""
        return self.cv if self._chooses_from_data() else 1

    def _group_folds(self, groups, n_sequences, always=False):
        """Held-out fold of each training sequence given its group, or None.

        When fit chooses something by held-out error (``alpha="auto"``, or a rank with
        ``readout_rank="auto"``) and there are at least two groups, whole groups are held
        out: :class:`~sklearn.model_selection.GroupKFold` with ``min(cv, n_groups)``
        splits (:func:`~sktactile.utils._ridge.group_folds`, the rule the baselines and
        the fusion share). None (the estimator's own blocks) without ``groups``, when
        nothing is held out or with a single group. Checked before any work: one label
        per training sequence. ``always``: the folds even when nothing is chosen
        (forecasters hold them out for the interval calibration).
        """
        folds = ridge.group_folds(groups, n_sequences, self.cv)
        return folds if (always or self._chooses_from_data()) else None

    def _alpha_grid(self):
        if self.alphas is None:
            return ridge.default_alphas()
        grid = np.asarray(self.alphas, dtype=float).ravel()
        if grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid < 0):
            raise ValueError(
                f"alphas must be a non-empty array of finite values >= 0; got {self.alphas!r}."
            )
        return grid

    def _solve_readout(self, blocks, rows_name, groups=None, penalty_weights=None,
                       zero_candidate=False):
        """Ridge readout from per-block sums ``[(G_k, ZtY_k, yty_k), ...]``.

        The choice of :meth:`_choose_ridge`, solved on all rows. Returns the readout
        and, with ``penalty_weights``, the chosen candidate (one per group with
        ``groups``).
        """
        solve, choice = self._choose_ridge(blocks, rows_name, groups, penalty_weights,
                                           zero_candidate)
        readout = solve(sum(b[0] for b in blocks), sum(b[1] for b in blocks))
        return readout if penalty_weights is None else (readout, choice)

    def _choose_ridge(self, blocks, rows_name, groups=None, penalty_weights=None,
                      zero_candidate=False):
        """Choose the ridge strength from per-block sums; return ``(solve, choice)``.

        ``solve(G, ZtY)`` solves the readout with what was chosen, on any sums (all
        blocks, or all but one for a held-out error); ``choice`` is the chosen
        candidate of ``penalty_weights`` (0 without; one per group with ``groups``).

        With a numeric ``alpha`` nothing is chosen. With ``alpha="auto"`` each alpha of
        the grid is scored by its held-out squared error over the blocks
        (:func:`~sktactile.utils._ridge.ridge_cv_errors`); the best is stored in
        ``alpha_`` (and the errors in ``alpha_errors_``). ``groups`` (column indices of
        the targets, one array per group; only with ``alpha="auto"``) gives each group
        the alpha of least held-out error on its own columns: ``alpha_`` is then one per
        group. ``penalty_weights`` (candidates of shape ``(n_candidates, n_features)``,
        each entry > 0, the bias's unused) makes the penalty of feature ``f``
        ``alpha * w[f]``: with ``alpha="auto"`` every candidate is scored with every
        alpha and the best pair taken (per group), with a number there must be one
        candidate. ``alpha_errors_`` has the shape ``([n_candidates,] n_alphas [,
        n_groups])``, the first axis only with more than one candidate.
        ``zero_candidate`` (only with ``alpha="auto"``) also scores the zero readout,
        bias included (held-out error: the held-out targets' sum of squares); where it
        wins (per group) those readout columns are 0 and the alpha is ``inf``. With
        fewer than two blocks there is nothing to hold out: the error says so.
        """
        rows = isinstance(blocks, ridge_rows.RowForm)
        n_features = blocks.n_features if rows else blocks[0][0].shape[0]
        n_blocks = blocks.n_blocks if rows else len(blocks)
        weights = (np.ones((1, n_features)) if penalty_weights is None
                   else np.asarray(penalty_weights, dtype=float))
        if not isinstance(self.alpha, str):
            if weights.shape[0] != 1:
                raise ValueError("a numeric alpha takes one set of penalty weights")
            self.alpha_ = float(self.alpha)
            self.__dict__.pop("alpha_errors_", None)  # from an earlier fit with "auto"
            return ridge.RidgeChoice([None], [self.alpha_], [weights[0]]).solve, 0
        if n_blocks < 2:
            raise ValueError(
                f'alpha="auto" holds out blocks of {rows_name} to choose the ridge '
                f"strength, but the training data have only {n_blocks} such block "
                f"(n_samples = {n_blocks}); give more training data or set alpha to "
                "a number."
            )
        grid = self._alpha_grid()
        errors = []
        for w in weights:
            if rows:  # from the rows: the same numbers
                plain = np.all(w[1:] == 1.0)
                errors.append(blocks.cv_errors(grid, None if plain else w, groups))
                continue
            # a penalty alpha * w on a feature is the plain penalty alpha on the
            # feature scaled by d = 1 / sqrt(w)
            d = 1.0 / np.sqrt(w)
            d[0] = 1.0
            scaled = blocks if np.all(d == 1.0) else [
                (b[0] * d[:, None] * d[None, :], b[1] * d[:, None], b[2])
                + ((b[3] * d[:, None] * d[None, :], b[4] * d[:, None]) if len(b) > 3 else ())
                for b in blocks
            ]
            errors.append(ridge.ridge_cv_errors(scaled, grid, groups))
        errors = np.stack(errors)  # (n_candidates, n_alphas[, n_groups])
        self.alpha_errors_ = errors if errors.shape[0] > 1 else errors[0]
        flat = errors.reshape(errors.shape[0] * grid.size, -1)
        best = np.argmin(flat, axis=0)
        choice, alpha = best // grid.size, grid[best % grid.size]
        if zero_candidate:
            # held-out error of predicting 0: the held-out targets' sum of squares
            yty = (blocks.yty() if rows
                   else sum(np.asarray(b[2], dtype=float) for b in blocks))
            zero = (np.array([np.sum(yty)]) if groups is None
                    else np.array([np.sum(yty[np.asarray(g)]) for g in groups]))
            alpha = np.where(zero < flat[best, np.arange(best.size)], np.inf, alpha)
        if groups is None:
            self.alpha_ = float(alpha[0])
            return ridge.RidgeChoice([None], [self.alpha_], [weights[choice[0]]]).solve, \
                int(choice[0])
        self.alpha_ = alpha
        return ridge.RidgeChoice(groups, alpha, weights[choice]).solve, choice

    def _int_grid(self, name, default):
        values = getattr(self, name)
        if values is None:
            return default
        grid = np.asarray(values).ravel()
        if grid.size == 0 or not np.issubdtype(grid.dtype, np.integer) or np.any(grid < 1):
            raise ValueError(
                f"{name} must be a non-empty array of integers >= 1; got {values!r}."
            )
        return np.unique(grid).astype(int)

    def _fit_factored_readout(self, blocks, solve, readout, rows_name, n_channels):
        """Factor a readout fitted on ``blocks`` (``horizon_rank``, ``readout_rank``).

        ``readout`` (D, n_steps * n_channels) has step-major columns. Its columns are
        projected on the ``horizon_rank`` leading shapes over the steps and reduced to
        ``readout_rank`` components (:func:`~sktactile.utils._ridge.factored_readout`).
        With ``"auto"`` the pair is chosen from the grids by held-out error over the
        same blocks as the alpha (:func:`~sktactile.utils._ridge.factored_cv_errors`;
        each block's readout solved by ``solve`` on the others, with the alpha already
        chosen): the pair with the fewest weights among those within
        ``_RANK_TOLERANCE`` of the least error. Sets ``readout_rank_``,
        ``horizon_rank_`` and (with "auto") ``readout_rank_errors_``; returns
        ``(readout_, readout_basis_, horizon_basis_)`` in ``readout_dtype``.
        """
        dtype = np.dtype(self.readout_dtype)
        if dtype not in (np.float64, np.float32):
            raise ValueError(
                f"readout_dtype must be 'float64' or 'float32'; got {self.readout_dtype!r}."
            )
        rows = isinstance(blocks, ridge_rows.RowForm)
        D, K = (blocks.n_features, blocks.n_targets) if rows else readout.shape
        n_blocks = blocks.n_blocks if rows else len(blocks)
        H = K // n_channels
        self.__dict__.pop("readout_rank_errors_", None)  # from an earlier fit with "auto"
        auto = [p for p in ("horizon_rank", "readout_rank") if getattr(self, p) == "auto"]
        # a horizon rank of H steps or more projects on every step: no projection
        if self.horizon_rank == "auto":
            ks = [k for k in self._int_grid("horizon_ranks", ridge.default_horizon_ranks())
                  if k < H] or [None]
        else:
            ks = [None if self.horizon_rank is None or self.horizon_rank >= H
                  else int(self.horizon_rank)]
        full = D + K  # a rank no readout reaches: no reduction
        if self.readout_rank == "auto":
            ranks = self._int_grid("readout_ranks", ridge.default_ranks())
        else:
            ranks = np.array([full if self.readout_rank is None else int(self.readout_rank)])
        k, rank = ks[0], int(ranks[0])
        if auto:
            if n_blocks < 2:
                named = " and ".join(f'{p}="auto"' for p in auto)
                raise ValueError(
                    f"{named} holds out blocks of {rows_name} to choose the readout's "
                    f"factors, but the training data have only {n_blocks} such block "
                    f"(n_samples = {n_blocks}); give more training data or set "
                    f"{' and '.join(auto)} to a number (or None: no reduction)."
                )
            # the choice of the factors' ranks runs on the Gram sums in either form
            sums = blocks.block_sums() if rows else blocks
            errors = ridge.factored_cv_errors(sums, solve, n_channels, ks, ranks)
            self.readout_rank_errors_ = errors
            sizes = np.array([[_factored_weights(D, H, n_channels, kk, r) for r in ranks]
                              for kk in ks])
            near = errors <= errors.min() + _RANK_TOLERANCE * abs(errors.min())
            i, j = np.unravel_index(np.argmin(np.where(near, sizes, np.inf)), sizes.shape)
            k, rank = ks[i], int(ranks[j])
        coords = (H if k is None else k) * n_channels
        # a reduction that would not save weights is not made
        reduce = None if rank * (D + coords) >= D * coords else rank
        if rows:
            left, basis, phi = ridge_rows.factored_readout(blocks, solve.__self__,
                                                           n_channels, k, reduce)
        else:
            left, basis, phi = ridge.factored_readout(sum(b[0] for b in blocks), readout,
                                                      n_channels, k, reduce)
        self.horizon_rank_ = int(H if phi is None else phi.shape[1])
        self.readout_rank_ = int(min(D, coords) if basis is None else basis.shape[0])
        return tuple(None if a is None else a.astype(dtype, copy=False)
                     for a in (left, basis, phi))

    def _targets_on_basis(self, Y, n_channels):
        """Step-major target rows (m, n_steps * n_channels) in the coordinates of the
        fitted horizon basis (m, k * n_channels); unchanged without one (what a later
        ``partial_fit`` call adds to the kept sums)."""
        phi = self._readout_factors()[2]
        if phi is None:
            return Y
        return ridge.to_horizon_basis(Y, np.asarray(phi, dtype=np.float64), n_channels)

    def _set_online_readout(self, blocks, solve, readout, n_channels):
        """Factor the readout solved from the kept sums (a later ``partial_fit`` call).

        Without a horizon basis, as :meth:`_fit_factored_readout` does at ``fit``; with
        one (kept from the first call, ``readout`` in its coordinates), reduced again to
        the first call's ``readout_rank_`` (if it was reduced) on those coordinates.
        """
        _, basis, phi = self._readout_factors()
        if phi is None:
            self.readout_, self.readout_basis_, self.horizon_basis_ = \
                self._fit_factored_readout(blocks, solve, readout, "training windows",
                                           n_channels)
            return
        if basis is None:
            left = readout
        else:
            left, basis = ridge.reduced_rank(sum(b[0] for b in blocks), readout,
                                             self.readout_rank_)
            self.readout_rank_ = int(left.shape[1])
        dtype = np.dtype(self.readout_dtype)
        self.readout_ = left.astype(dtype, copy=False)
        self.readout_basis_ = None if basis is None else basis.astype(dtype, copy=False)

    def _readout_factors(self):
        """The fitted readout's factors ``(readout_, readout_basis_, horizon_basis_)``
        (a basis None where the readout is not factored on it)."""
        return self.readout_, self.readout_basis_, self.horizon_basis_

    def _held_out_readouts(self, Z, fold, blocks, solve, n_channels):
        """:func:`held_out_readouts` of this readout's factors."""
        _, basis, phi = self._readout_factors()
        return held_out_readouts(Z, fold, blocks, solve, n_channels, phi, basis)

    def _apply_readout(self, Z):
        """:func:`apply_readout` of this readout's factors."""
        return apply_readout(Z, *self._readout_factors())

    def _set_size(self):
        """``n_weights_`` (readout weights) and ``nbytes_`` (every fitted array, the
        interval calibration's included)."""
        factors = self._readout_factors()
        self.n_weights_ = int(sum(a.size for a in factors if a is not None))
        self.nbytes_ = int(sum(v.nbytes for k, v in vars(self).items()
                               if k.endswith("_") and not k.startswith("_")
                               and isinstance(v, np.ndarray)))
        cal = getattr(self, "calibration_", None)
        if cal is not None:  # the interval calibration's arrays
            self.nbytes_ += int(cal.scale.nbytes + cal.quantiles.nbytes)


def apply_readout(Z, left, basis=None, horizon_basis=None):
    """The readout of the feature rows Z, step-major, in float64: ``Z @ left``,
    ``@ basis``, expanded over ``horizon_basis`` (in the readout's precision)."""
    out = Z.astype(left.dtype, copy=False) @ left
    if basis is not None:
        out = out @ basis
    if horizon_basis is not None:
        out = ridge.from_horizon_basis(out, horizon_basis,
                                       out.shape[1] // horizon_basis.shape[1])
    return out.astype(np.float64, copy=False)


def factor_readout(blocks, choice, n_channels, horizon_rank, readout_rank):
    """The readout of ``blocks`` (rows or Gram sums) under the ridge ``choice``, factored:
    ``(left, basis, horizon_basis)`` with ``horizon_rank`` shapes over the steps (None,
    or the number of steps or more: none) and ``readout_rank`` components (None, or a
    rank that would not save weights: none), as the direct ESN's readout; unfactored,
    ``(W, None, None)``."""
    rows = isinstance(blocks, ridge_rows.RowForm)
    D, K = ((blocks.n_features, blocks.n_targets) if rows
            else blocks[0][1].shape)
    H = K // n_channels
    k = None if horizon_rank is None or horizon_rank >= H else int(horizon_rank)
    coords = (H if k is None else k) * n_channels
    reduce = (None if readout_rank is None or readout_rank * (D + coords) >= D * coords
              else int(readout_rank))
    if rows:
        return ridge_rows.factored_readout(blocks, choice, n_channels, k, reduce)
    G = sum(b[0] for b in blocks)
    W = choice.solve(G, sum(b[1] for b in blocks))
    if k is None and reduce is None:
        return W, None, None
    return ridge.factored_readout(G, W, n_channels, k, reduce)


def held_out_readouts(Z, fold, blocks, solve, n_channels, horizon_basis=None,
                      readout_basis=None):
    """Forecasts ``(n_rows, n_steps * n_channels)`` of each feature row of ``Z`` by the
    readout of the blocks other than its own (``fold``, positions in ``blocks``).
    From the rows (``blocks`` a :class:`~sktactile.utils._ridge_rows.RowForm`), ``Z``
    holds the indices of the rows instead of their features.

    Each block's readout is the ridge choice ``solve`` of the fit on the other blocks'
    sums (a purged fold: without its neighbours' rows either), in the coordinates of the
    fitted readout's factors (``horizon_basis``, ``readout_basis``): one solve per group
    of target columns with as many right-hand sides as the readout has components, or,
    unfactored, as the block has held-out rows where they are fewer than the target
    columns. The held-out forecasts of the interval calibration; none of them reads a
    row of its block.
    """
    phi, basis = (None if a is None else np.asarray(a, dtype=np.float64)
                  for a in (horizon_basis, readout_basis))
    rows = isinstance(blocks, ridge_rows.RowForm)
    K = blocks.n_targets if rows else blocks[0][1].shape[1]

    def project(B, cols):
        return ridge.project_columns(B, cols, phi, basis, n_channels, K // n_channels)

    choice = solve.__self__
    if rows:
        return ridge.expand_columns(blocks.held_out(choice, Z, project), phi, basis,
                                    n_channels)
    G_all = sum(b[0] for b in blocks)
    Z_all = sum(b[1] for b in blocks)
    out = np.empty((Z.shape[0], K))
    for k, block in enumerate(blocks):
        held = np.flatnonzero(fold == k)
        if not held.size:
            continue
        sums = ridge.training_sums(G_all, Z_all, block)
        if phi is None and basis is None and held.size < K:
            out[held] = choice.forecast_rows(*sums, Z[held])
        else:
            left = choice.solve_projected(*sums, project)
            out[held] = ridge.expand_columns(Z[held] @ left, phi, basis, n_channels)
    return out


# Held-out errors this close to the least (relative) count as equal: of those factored
# readouts, the one with the fewest weights is taken.
_RANK_TOLERANCE = 1e-3


def _factored_weights(D, H, C, horizon_rank, rank):
    """Weights of a factored readout of D features and H steps of C channels."""
    k = H if horizon_rank is None else min(horizon_rank, H)
    coords = k * C
    shapes = 0 if horizon_rank is None else H * k
    return min(rank * (D + coords), D * coords) + shapes


def step_block_edges(horizon):
    """Edges of the blocks of forecast steps 1, 2, 3-4, 5-8, ...: block i is steps
    ``edges[i] .. edges[i + 1] - 1`` (0-based)."""
    edges = [0]
    while edges[-1] < horizon:
        edges.append(min(horizon, max(1, 2 * edges[-1])))
    return np.array(edges)


def step_block_columns(edges, n_channels):
    """The step-major target columns of each block of steps of ``edges``."""
    return [np.arange(a * n_channels, b * n_channels)
            for a, b in zip(edges[:-1], edges[1:], strict=True)]


class MultiStepRidge(VersionedStateMixin, MultiStepReadoutMixin, IntervalForecasterMixin,
                     RegressorMixin, BaseEstimator):
    """Ridge regression to many target columns at once, the readout of the forecasters.

    The readout that every direct forecaster of the library fits on its own feature rows
    (an ESN's states and last frames, the lagged frames of the lagged ridge), usable on
    a user's features: lagged frames, polynomial features, the states of another
    reservoir. One row ``x`` maps to ``[1, x] @ W``, the bias unpenalised. Beside a
    plain ridge it holds what long multi-step forecasts need:

    * ``alpha="auto"``: the ridge strength of least held-out squared error over ``cv``
      contiguous blocks of rows, or over whole groups (``fit(..., groups=...)``,
      :class:`~sklearn.model_selection.GroupKFold` with ``min(cv, n_groups)`` splits), in
      closed form for every alpha of the grid; with ``alpha_per_step`` one alpha per
      block of forecast steps (1, 2, 3-4, 5-8, ...);
    * ``penalty_weights``: a penalty ``alpha * w_j`` per feature (e.g. a smaller one on
      the last frames than on the states); several candidate rows are chosen between by
      the same held-out error;
    * the factored readout: the target columns projected on ``horizon_rank`` shapes over
      the steps shared by the channels, and reduced to ``readout_rank`` components
      (reduced-rank ridge regression), ``"auto"`` chosen by held-out error;
    * :meth:`predict_interval`: conformal intervals from the held-out forecasts of the
      same blocks;
    * :meth:`partial_fit` (also after :meth:`fit`): more rows added to the kept sums,
      with forgetting.

    It computes in whichever form is cheaper for the shape: from the rows (``n x n``
    kernels and target Grams, up to about twice as many rows as features) or from the Gram
    sums (``D x D``); the results are the same to round-off.

    Parameters
    ----------
    alpha : float >= 0 or "auto", default="auto"
        Ridge strength; ``"auto"`` chooses it from ``alphas`` by held-out error.
    alphas : array-like, default=None
        The grid of ``alpha="auto"`` (None: ``1e-4 ... 1e6``, 21 values).
    cv : int >= 2, default=5
        Contiguous blocks of rows held out by ``alpha="auto"`` and the calibration (rows
        in time order: neighbouring rows of one recording share a block), or the most
        folds of ``groups``.
    penalty_weights : array-like of shape (n_features,) or (n_candidates, n_features), \
            default=None
        Relative penalty of each feature (> 0; None: ones). Several rows are candidates
        (with ``alpha="auto"``): the pair of candidate and alpha of least held-out error
        is taken (per block of steps with ``alpha_per_step``).
    alpha_per_step : bool, default=False
        One alpha per block of forecast steps (3-D ``y``, ``alpha="auto"``).
    readout_rank : int >= 1, "auto" or None, default=None
        Components of the reduced-rank readout (None: no reduction).
    readout_ranks : array-like of int, default=None
        The grid of ``readout_rank="auto"`` (None: 1, 2, 4, ..., 128).
    horizon_rank : int >= 1, "auto" or None, default=None
        Shapes over the steps (3-D ``y``) the target columns are projected on (None:
        none).
    horizon_ranks : array-like of int, default=None
        The grid of ``horizon_rank="auto"`` (None: 2, 4, 8, 16, 32).
    readout_dtype : {"float64", "float32"}, default="float64"
        Storage of the fitted factors (float32 halves the model).
    forgetting_factor : float in (0, 1], default=1.0
        Weight of the rows of each earlier call at each :meth:`partial_fit` call.

    Attributes
    ----------
    alpha_ : float or ndarray of shape (n_steps,)
        The ridge strength (per step with ``alpha_per_step``).
    alpha_errors_ : ndarray
        Held-out squared errors of the grid (``alpha="auto"``).
    penalty_weights_ : ndarray of shape (n_features,) or (n_steps, n_features)
        The chosen penalty weights (ones without ``penalty_weights``).
    readout_ : ndarray of shape (n_features + 1, r)
        Weights from ``[1, x]`` to the readout's coordinates.
    readout_basis_ : ndarray of shape (r, n_coordinates) or None
        The components (None without reduction).
    horizon_basis_ : ndarray of shape (n_steps, k) or None
        The shapes over the steps (None without).
    readout_rank_, horizon_rank_ : int
        The ranks used.
    calibration_ : object or None
        The interval calibration (None with fewer than two held-out blocks).
    n_weights_, nbytes_ : int
        Weights of the factors; bytes of every fitted array.
    online_nbytes_ : int
        Bytes of the sums kept for :meth:`partial_fit`.
    n_features_in_ : int
        Features seen in ``fit``.

    See Also
    --------
    sklearn.linear_model.RidgeCV : one alpha by generalised cross-validation.
    sktactile.esn.ESNRegressor : whose direct strategy fits this readout on reservoir
        states.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.linear_model import MultiStepRidge
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(200, 12))
    >>> steps = np.arange(20)[:, None] / 5
    >>> y = (np.sin(steps) * X[:, None, :3] + np.cos(steps) * X[:, None, 3:6]
    ...      + 0.01 * rng.normal(size=(200, 20, 3)))           # 20 steps of 3 channels
    >>> model = MultiStepRidge(horizon_rank=4).fit(X, y)
    >>> model.predict(X[:2]).shape
    (2, 20, 3)
    >>> model.horizon_rank_, model.n_weights_
    (4, 236)
    """

    _parameter_constraints: dict = {
        "alpha": [Interval(Real, 0, None, closed="left"), StrOptions({"auto"})],
        "alphas": [None, "array-like"],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "penalty_weights": [None, "array-like"],
        "alpha_per_step": ["boolean"],
        "forgetting_factor": [Interval(Real, 0, 1, closed="right")],
        "readout_rank": [None, Interval(Integral, 1, None, closed="left"),
                         StrOptions({"auto"})],
        "readout_ranks": [None, "array-like"],
        "horizon_rank": [None, Interval(Integral, 1, None, closed="left"),
                         StrOptions({"auto"})],
        "horizon_ranks": [None, "array-like"],
        "readout_dtype": [StrOptions({"float64", "float32"}), type],
    }

    _calibration_requirement = "it needs at least two blocks of rows (cv) to hold out"

    def __init__(self, alpha="auto", *, alphas=None, cv=5, penalty_weights=None,
                 alpha_per_step=False, readout_rank=None, readout_ranks=None,
                 horizon_rank=None, horizon_ranks=None, readout_dtype="float64",
                 forgetting_factor=1.0):
        self.alpha = alpha
        self.alphas = alphas
        self.cv = cv
        self.penalty_weights = penalty_weights
        self.alpha_per_step = alpha_per_step
        self.readout_rank = readout_rank
        self.readout_ranks = readout_ranks
        self.horizon_rank = horizon_rank
        self.horizon_ranks = horizon_ranks
        self.readout_dtype = readout_dtype
        self.forgetting_factor = forgetting_factor

    # ------------------------------------------------------------------ checks
    def _check_y(self, y, n, reset):
        """``y`` as rows ``(n, K)`` and the shape of one row's target."""
        if y is None:
            raise ValueError(f"{type(self).__name__} requires y to be passed, but the "
                             "target y is None.")
        Y = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        if Y.ndim not in (1, 2, 3) or Y.shape[0] != n:
            raise ValueError(
                f"y must have shape ({n},), ({n}, n_targets) or ({n}, n_steps, "
                f"n_channels): one target row per row of X; got {Y.shape}."
            )
        shape = Y.shape[1:]
        if not reset and shape != self._out_shape:
            raise ValueError(
                f"y must have the target shape of the first fit, {self._out_shape} per "
                f"row; got {shape}."
            )
        return Y.reshape(n, -1), shape

    def _penalty_candidates(self, D):
        """``(n_candidates, D)`` penalty weights of ``[1, x]`` (the bias's unused)."""
        if self.penalty_weights is None:
            return np.ones((1, D))
        w = np.atleast_2d(np.asarray(self.penalty_weights, dtype=float))
        if w.ndim != 2 or w.shape[1] != D - 1:
            raise ValueError(
                f"penalty_weights must have shape ({D - 1},) or (n_candidates, {D - 1}): "
                f"one weight per feature; got {np.shape(self.penalty_weights)}."
            )
        if not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError("penalty_weights must be finite and > 0.")
        if w.shape[0] > 1 and not isinstance(self.alpha, str):
            raise ValueError(
                'several candidate rows of penalty_weights need alpha="auto" to choose '
                f"between them; got alpha={self.alpha!r}."
            )
        return np.hstack([np.ones((w.shape[0], 1)), w])

    def _column_groups(self):
        """The target columns of each block of steps (``alpha_per_step``), or None."""
        if not self.alpha_per_step:
            return None, None
        if len(self._out_shape) != 2 or not isinstance(self.alpha, str):
            raise ValueError(
                "alpha_per_step=True chooses one alpha per block of forecast steps and "
                'needs a 3-D y (n_rows, n_steps, n_channels) and alpha="auto"; got y rows '
                f"of shape {self._out_shape} and alpha={self.alpha!r}."
            )
        edges = step_block_edges(self._out_shape[0])
        return step_block_columns(edges, self._out_shape[1]), edges

    def _n_channels(self):
        return self._out_shape[-1] if len(self._out_shape) == 2 else int(
            np.prod(self._out_shape, dtype=int))

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, groups=None):
        """Fit the readout (and keep its sums for a later :meth:`partial_fit`).

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            Feature rows.
        y : array-like of shape (n_rows,), (n_rows, n_targets) or \
                (n_rows, n_steps, n_channels)
            Targets of each row (3-D: a forecast's steps and channels).
        groups : array-like of shape (n_rows,), default=None
            Group of each row (its trial or recording): whole groups are held out
            instead of contiguous blocks.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        X = validate_data(self, X, reset=True, dtype=np.float64)
        n = X.shape[0]
        Y, self._out_shape = self._check_y(y, n, reset=True)
        for name in ("readout_basis_", "horizon_basis_", "readout_rank_errors_"):
            self.__dict__.pop(name, None)
        folds = ridge.group_folds(groups, n, self.cv)
        if folds is None:
            folds = np.empty(n, dtype=np.intp)
            for k, sl in enumerate(ridge.contiguous_blocks(n, self.cv)):
                folds[sl] = k
        Z = np.hstack([np.ones((n, 1)), X])
        weights = self._penalty_candidates(Z.shape[1])
        cols, edges = self._column_groups()
        n_channels = self._n_channels()
        from_rows = ridge_rows.use_rows(n, Z.shape[1], Y.shape[1], int(folds.max()) + 1)
        if from_rows:
            blocks = ridge_rows.RowForm(Z, Y, folds)
        else:
            sums = ridge.BlockSums(n, 1, folds)
            sums.add(Z, Y)
            blocks = sums.sums()
        solve, choice = self._choose_ridge(blocks, "rows", cols, penalty_weights=weights)
        readout = None if from_rows else solve(sum(b[0] for b in blocks),
                                               sum(b[1] for b in blocks))
        self.readout_, self.readout_basis_, self.horizon_basis_ = self._fit_factored_readout(
            blocks, solve, readout, "rows", n_channels)
        chosen = weights[np.atleast_1d(choice)][:, 1:]
        if cols is None:
            self.penalty_weights_ = chosen[0]
        else:
            self.alpha_ = np.repeat(self.alpha_, np.diff(edges))
            self.penalty_weights_ = np.repeat(chosen, np.diff(edges), axis=0)
        self.calibration_ = None
        n_blocks = blocks.n_blocks if from_rows else len(blocks)
        if n_blocks >= 2 and conformal.calibrating():
            keep = conformal.calibration_rows(n, Y.shape[1])
            held = keep if from_rows else Z[keep]
            fold = np.unique(folds, return_inverse=True)[1].ravel()[keep]
            pred = self._held_out_readouts(held, fold, blocks, solve, n_channels)
            self.calibration_ = conformal.ConformalCalibration.from_residuals(
                (Y[keep] - pred).reshape((keep.size,) + self._out_shape))
        # the sums a later partial_fit adds to, in the targets' coordinates
        Yc = self._targets_on_basis(Y, n_channels)
        kept = []
        for k in range(int(folds.max()) + 1):
            rows = folds == k
            if rows.any():
                kept.append((*ridge.accumulate_gram(Z[rows], Yc[rows]),
                             np.einsum("ij,ij->j", Yc[rows], Yc[rows])))
        self._online = ridge.OnlineSums(kept, self.cv, groups,
                                        None if groups is None else folds)
        self._ridge_choice = solve.__self__
        self.online_nbytes_ = self._online.nbytes
        self._set_size()
        return self

    @_fit_context(prefer_skip_nested_validation=True)
    def partial_fit(self, X, y, groups=None):
        """Add rows to the readout's kept sums and solve again (also after :meth:`fit`).

        The first call fits as :meth:`fit` does (and fixes the penalty candidate, the
        factors' shapes over the steps); each later call weighs the kept sums by
        ``forgetting_factor``, adds its rows as one held-out block (in turn, or each
        group to its own) and solves again: with ``groups``, ``alpha="auto"`` chooses
        the alpha (and the penalty candidate) again from the accumulated held-out sums;
        without, the fitted choice stays (rows of one recording overlap their
        neighbours in earlier calls). With a
        numeric alpha and no horizon basis, the readout after the calls equals
        :meth:`fit` on all the rows at once.

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            Feature rows.
        y : array-like
            Targets, as in :meth:`fit`.
        groups : array-like of shape (n_rows,), default=None
            Group of each row.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        if ridge.is_first_partial_fit(self, "readout_"):
            return self.fit(X, y, groups)
        if self.alpha_per_step and self.horizon_basis_ is not None:
            raise ValueError(
                "alpha_per_step=True chooses an alpha per block of forecast steps, which "
                "the later partial_fit calls cannot do on the horizon basis "
                f"(horizon_rank={self.horizon_rank!r}): set horizon_rank=None to learn in "
                "parts with alpha_per_step."
            )
        X = validate_data(self, X, reset=False, dtype=np.float64)
        n = X.shape[0]
        Y, _ = self._check_y(y, n, reset=False)
        if groups is not None:
            ridge.group_folds(groups, n, self.cv)  # the label check
        online = self._online
        n_channels = self._n_channels()
        Z = np.hstack([np.ones((n, 1)), X])
        sums = ridge.BlockSums(n, 1, online.call_blocks(n, groups))
        sums.add(Z, self._targets_on_basis(Y, n_channels))
        online.add_call(sums.by_block(), self.forgetting_factor)
        blocks = online.sums()
        if groups is not None and isinstance(self.alpha, str):
            # independent groups: alpha (and the penalty candidate) chosen again from
            # the accumulated held-out sums, as fit chooses them
            cols, edges = self._column_groups()
            solve, choice = self._choose_ridge(
                blocks, "rows", cols, penalty_weights=self._penalty_candidates(Z.shape[1]))
            chosen = self._penalty_candidates(Z.shape[1])[np.atleast_1d(choice)][:, 1:]
            if cols is None:
                self.penalty_weights_ = chosen[0]
            else:
                self.alpha_ = np.repeat(self.alpha_, np.diff(edges))
                self.penalty_weights_ = np.repeat(chosen, np.diff(edges), axis=0)
            self._ridge_choice = solve.__self__
        else:
            solve = self._ridge_choice.solve
        readout = solve(sum(b[0] for b in blocks), sum(b[1] for b in blocks))
        self._set_online_readout(blocks, solve, readout, n_channels)
        self.online_nbytes_ = online.nbytes
        self._set_size()
        return self

    # ------------------------------------------------------------------ predict
    def predict(self, X):
        """Predict the targets of each row.

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            Feature rows.

        Returns
        -------
        y_pred : ndarray of shape (n_rows,) + the target shape of ``fit``
            Predictions.
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        out = self._apply_readout(np.hstack([np.ones((X.shape[0], 1)), X]))
        return out.reshape((X.shape[0],) + self._out_shape)

    def score(self, X, y, sample_weight=None):
        """R² of the prediction over every target column (and step).

        Parameters
        ----------
        X : array-like of shape (n_rows, n_features)
            Feature rows.
        y : array-like
            True targets, shaped as in :meth:`fit`.
        sample_weight : array-like of shape (n_rows,), default=None
            Weight of each row.

        Returns
        -------
        score : float
            R² (uniform average over columns; a column at rounding level counts as
            constant, as scikit-learn's ``force_finite`` treats a constant target).
        """
        pred = self.predict(X)
        return sequence_r2_score(np.asarray(y, dtype=np.float64).reshape(pred.shape), pred,
                                 sample_weight)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags
