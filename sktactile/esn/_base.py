"""The private base of the ESN family: parameters, reservoir draw, standardisation, readout.

Like ``_BaseRidge`` for scikit-learn's ridge family, :class:`_BaseESN` holds what every
echo state network estimator shares (``ESNRegressor``, ``AudioESNForecaster``): the
reservoir parameters and their constraints, the draw of the fixed weights, the channel
standardisation, the final states of a batch of sequences (Numba for small batches, BLAS
for large ones), the ridge readout with ``alpha="auto"`` (chosen by held-out error from
per-fold Gram matrices) and the R² ``score``. Subclasses add only what differs.
"""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state

from sktactile.esn import _reservoir as reservoir
from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows
from sktactile.utils._scoring import sequence_r2_score
from sktactile.utils._sklearn_compat import Interval, StrOptions


def fold_members(folds):
    """Indices of the sequences of each fold, from the fold of each sequence."""
    return [np.flatnonzero(folds == k) for k in range(int(folds.max()) + 1)]


def as_sequences(arr, name):
    """(T, C) -> (1, T, C); (n, T, C) unchanged; anything else is an error."""
    if arr.ndim == 2:
        return arr[None], True
    if arr.ndim == 3:
        return arr, False
    raise ValueError(
        f"{name} must be 2-D (n_steps, n_channels) for one sequence or 3-D (n_sequences, "
        f"n_steps, n_channels) for a batch; got an array with {arr.ndim} dimensions of shape "
        f"{arr.shape}."
    )


def split_plan(X3, horizon, known, *, where):
    """Primer (n, P, C) and plan (n, horizon, n_known) of ``X3`` with known future channels.

    ``X3`` holds each primer followed by ``horizon`` steps of the plan; only the ``known``
    channels are read there. Shared by every forecaster that takes ``known_future``.
    """
    H = horizon
    if X3.shape[1] <= H:
        raise ValueError(
            f"With known_future, X holds the primer followed by horizon={H} steps of the "
            f"plan; got {X3.shape[1]} steps {where}, so no primer is left."
        )
    primer, plan = X3[:, :-H], X3[:, -H:][:, :, known]
    if not np.all(np.isfinite(primer)):
        raise ValueError(f"The primers of X {where} contain NaN or infinity.")
    if not np.all(np.isfinite(plan)):
        raise ValueError(
            f"The plan of the known_future channels {known.tolist()} (the last "
            f"horizon={H} steps of X) {where} contains NaN or infinity."
        )
    return primer, plan


# The parameters of the factored readout of the estimators that forecast many steps at
# once from one readout (the direct strategy, the audio ESN).
READOUT_CONSTRAINTS = {
    "readout_rank": [None, Interval(Integral, 1, None, closed="left"), StrOptions({"auto"})],
    "readout_ranks": [None, "array-like"],
    "horizon_rank": [None, Interval(Integral, 1, None, closed="left"), StrOptions({"auto"})],
    "horizon_ranks": [None, "array-like"],
    "readout_dtype": [StrOptions({"float64", "float32"}), type],
}


class _BaseESN(BaseEstimator):
    """Shared machinery of the echo state network estimators (not public)."""

    _parameter_constraints: dict = {
        "n_reservoir": [Interval(Integral, 1, None, closed="left")],
        "spectral_radius": [Interval(Real, 0, None, closed="left")],
        "input_scaling": [Interval(Real, 0, None, closed="left"), "array-like"],
        "bias_scaling": [Interval(Real, 0, None, closed="left")],
        "leak_rate": [Interval(Real, 0, 1, closed="right")],
        "connectivity": [Interval(Real, 0, 1, closed="right")],
        "alpha": [Interval(Real, 0, None, closed="left"), StrOptions({"auto"})],
        "alphas": [None, "array-like"],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "standardize": ["boolean"],
        "random_state": ["random_state"],
    }

    # ------------------------------------------------------------------ setup
    def _draw_reservoir(self, n_features, rng, time_constants=None):
        """Draw ``W_``, ``W_in_``, ``bias_`` and ``leak_rates_`` for ``n_features`` inputs."""
        scaling = reservoir.input_scaling_vector(self.input_scaling, n_features)
        if np.any(scaling < 0) or not np.all(np.isfinite(scaling)):
            raise ValueError(f"input_scaling must be finite and >= 0; got {self.input_scaling!r}.")
        N = self.n_reservoir
        self.W_ = reservoir.init_reservoir(N, self.connectivity, self.spectral_radius, rng)
        self.W_in_ = rng.uniform(-1.0, 1.0, size=(N, n_features)) * scaling
        self.bias_ = rng.uniform(-1.0, 1.0, size=N) * self.bias_scaling
        self.leak_rates_ = reservoir.unit_leak_rates(N, self.leak_rate, time_constants)

    def _check_time_constants(self):
        """``time_constants`` as a float array (None without), checked."""
        if getattr(self, "time_constants", None) is None:
            return None
        tc = np.asarray(self.time_constants, dtype=float).ravel()
        if tc.size < 1 or tc.size > self.n_reservoir:
            raise ValueError(
                f"time_constants must hold between 1 and n_reservoir={self.n_reservoir} "
                f"values; got {tc.size}."
            )
        if not np.all(np.isfinite(tc)) or np.any(tc <= 0) or np.any(tc > 1):
            raise ValueError(f"time_constants must lie in (0, 1]; got {tc.tolist()}.")
        return tc

    def _fit_standardizer(self, flat):
        """Set ``center_`` and ``scale_`` from the rows of ``flat`` (n_rows, n_features)."""
        n_features = flat.shape[1]
        if not self.standardize:
            self.center_ = np.zeros(n_features)
            self.scale_ = np.ones(n_features)
            return
        self.center_ = flat.mean(axis=0)
        scale = flat.std(axis=0)
        tiny = 1e-12 * max(1.0, float(np.abs(self.center_).max()))
        self.scale_ = np.where(scale > tiny, scale, 1.0)

    def _standardize(self, X):
        return np.ascontiguousarray((X - self.center_) / self.scale_)

    def _rng(self):
        return check_random_state(self.random_state)

    # ------------------------------------------------------------------ states
    def _final_states(self, U):
        """Reservoir states after each standardised sequence of U (n, T, C), from zero."""
        return self._states_at(U, (U.shape[1],))

    def _states_at(self, U, ends):
        """States after the first ``e`` steps of each sequence of U, for each e of ``ends``.

        ``ends`` is increasing; returns ``(n, len(ends) * N)``, the states side by side
        in the order of ``ends`` (one pass over the sequences).
        """
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        n, N = U.shape[0], W.shape[0]
        out = np.empty((n, len(ends) * N))
        kernels = reservoir.numba_kernels()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH:
            x = np.zeros(N)
            for i in range(n):
                x[:] = 0.0
                start = 0
                for j, end in enumerate(ends):
                    kernels["prime"](U[i, start:end], x, W, W_in, b, leak)
                    out[i, j * N : (j + 1) * N] = x
                    start = end
            return out
        for s in range(0, n, reservoir._BATCH):
            Uc = U[s : s + reservoir._BATCH]
            x, start = None, 0
            for j, end in enumerate(ends):
                x = reservoir.run_states_numpy(
                    Uc[:, start:end], W, W_in, b, leak, x0=x, last_only=True
                )
                out[s : s + reservoir._BATCH, j * N : (j + 1) * N] = x
                start = end
        return out

    # ------------------------------------------------------------------ readout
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
            return _RidgeChoice([None], [self.alpha_], [weights[0]]).solve, 0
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
            if rows:  # from the rows (fewer rows than features): the same numbers
                plain = np.all(w[1:] == 1.0)
                errors.append(blocks.cv_errors(grid, None if plain else w, groups))
                continue
            # a penalty alpha * w on a feature is the plain penalty alpha on the
            # feature scaled by d = 1 / sqrt(w)
            d = 1.0 / np.sqrt(w)
            d[0] = 1.0
            scaled = blocks if np.all(d == 1.0) else [
                (G_k * d[:, None] * d[None, :], Z_k * d[:, None], yty_k)
                for G_k, Z_k, yty_k in blocks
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
            return _RidgeChoice([None], [self.alpha_], [weights[choice[0]]]).solve, \
                int(choice[0])
        self.alpha_ = alpha
        return _RidgeChoice(groups, alpha, weights[choice]).solve, choice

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
        phi = getattr(self, "horizon_basis_", None)
        if phi is None:
            return Y
        return ridge.to_horizon_basis(Y, np.asarray(phi, dtype=np.float64), n_channels)

    def _set_online_readout(self, blocks, solve, readout, n_channels):
        """Factor the readout solved from the kept sums (a later ``partial_fit`` call).

        Without a horizon basis, as :meth:`_fit_factored_readout` does at ``fit``; with
        one (kept from the first call, ``readout`` in its coordinates), reduced again to
        the first call's ``readout_rank_`` (if it was reduced) on those coordinates.
        """
        if getattr(self, "horizon_basis_", None) is None:
            self.readout_, self.readout_basis_, self.horizon_basis_ = \
                self._fit_factored_readout(blocks, solve, readout, "training windows",
                                           n_channels)
            return
        if getattr(self, "readout_basis_", None) is None:
            left, basis = readout, None
        else:
            left, basis = ridge.reduced_rank(sum(b[0] for b in blocks), readout,
                                             self.readout_rank_)
            self.readout_rank_ = int(left.shape[1])
        dtype = np.dtype(self.readout_dtype)
        self.readout_ = left.astype(dtype, copy=False)
        self.readout_basis_ = None if basis is None else basis.astype(dtype, copy=False)

    def _held_out_readouts(self, Z, fold, blocks, solve, n_channels):
        """Forecasts ``(n_rows, n_steps * n_channels)`` of each feature row of ``Z`` by the
        readout of the blocks other than its own (``fold``, positions in ``blocks``).
        From the rows (``blocks`` a :class:`~sktactile.utils._ridge_rows.RowForm`),
        ``Z`` holds the indices of the rows instead of their features.

        Each block's readout is the ridge choice ``solve`` of the fit on the other
        blocks' sums, in the coordinates of the fitted readout's factors
        (``horizon_basis_``, ``readout_basis_``): one solve per group of target columns
        with as many right-hand sides as the readout has components. The held-out
        forecasts of the interval calibration; none of them reads a row of its block.
        """
        phi, basis = (None if a is None else np.asarray(a, dtype=np.float64)
                      for a in (getattr(self, "horizon_basis_", None),
                                getattr(self, "readout_basis_", None)))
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
        for k, (G_k, Z_k, _) in enumerate(blocks):
            held = np.flatnonzero(fold == k)
            if held.size:
                left = choice.solve_projected(G_all - G_k, Z_all - Z_k, project)
                out[held] = ridge.expand_columns(Z[held] @ left, phi, basis, n_channels)
        return out

    def _apply_readout(self, Z):
        """The readout of the feature rows Z, step-major, in float64: ``Z @ readout_``,
        ``@ readout_basis_``, expanded over ``horizon_basis_`` (in the readout's
        precision)."""
        out = Z.astype(self.readout_.dtype, copy=False) @ self.readout_
        basis = getattr(self, "readout_basis_", None)
        if basis is not None:
            out = out @ basis
        phi = getattr(self, "horizon_basis_", None)
        if phi is not None:
            out = ridge.from_horizon_basis(out, phi, out.shape[1] // phi.shape[1])
        return out.astype(np.float64, copy=False)

    def _set_size(self):
        """``n_weights_`` (readout weights) and ``nbytes_`` (every fitted array, the
        interval calibration's included)."""
        factors = [self.readout_, getattr(self, "readout_basis_", None),
                   getattr(self, "horizon_basis_", None)]
        self.n_weights_ = int(sum(a.size for a in factors if a is not None))
        self.nbytes_ = int(sum(v.nbytes for k, v in vars(self).items()
                               if k.endswith("_") and not k.startswith("_")
                               and isinstance(v, np.ndarray)))
        cal = getattr(self, "calibration_", None)
        if cal is not None:  # the interval calibration's arrays
            self.nbytes_ += int(cal.scale.nbytes + cal.quantiles.nbytes)


# Held-out errors this close to the least (relative) count as equal: of those factored
# readouts, the one with the fewest weights is taken.
_RANK_TOLERANCE = 1e-3


def _factored_weights(D, H, C, horizon_rank, rank):
    """Weights of a factored readout of D features and H steps of C channels."""
    k = H if horizon_rank is None else min(horizon_rank, H)
    coords = k * C
    shapes = 0 if horizon_rank is None else H * k
    return min(rank * (D + coords), D * coords) + shapes


# the chosen ridge readout (one mechanism for every readout: utils._ridge)
_RidgeChoice = ridge.RidgeChoice


class SequenceRegressorMixin(RegressorMixin):
    """``RegressorMixin`` whose ``score`` is the R² over the steps and channels of 3-D output.

    Shared by every sequence regressor (the ESN family, the baselines, the fusion):
    ``predict`` may return ``(n_sequences, n_steps, n_channels)``, which
    :class:`sklearn.base.RegressorMixin` cannot score.
    """

    def score(self, X, y, sample_weight=None):
        """Coefficient of determination R² of the prediction, over all steps and channels.

        3-D targets ``(n_sequences, n_steps, n_channels)`` are flattened to
        ``(n_sequences * n_steps, n_channels)`` and scored with
        :func:`sklearn.metrics.r2_score` (uniform average over channels).

        Parameters
        ----------
        X : array-like
            Input sequences, as in :meth:`predict`.
        y : array-like
            True targets or futures, shaped like ``predict(X)``.
        sample_weight : array-like of shape (n_sequences,), default=None
            Weight of each sequence (repeated over its steps).

        Returns
        -------
        score : float
            R² of ``predict(X)`` against ``y``.
        """
        y_pred = self.predict(X)
        return sequence_r2_score(self._score_target(y, y_pred), y_pred, sample_weight)

    def _score_target(self, y, y_pred):
        """``y`` checked, cut to what ``predict`` forecasts, and shaped like ``y_pred``."""
        from sklearn.utils import check_array

        y_true = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        y_true = self._score_select(y_true, y_pred)
        if y_true.shape != y_pred.shape:
            raise ValueError(
                f"y has shape {y_true.shape} but the prediction for X has shape "
                f"{y_pred.shape}{self._score_shape_hint()}."
            )
        return y_true

    def _score_select(self, y_true, y_pred):
        """The part of ``y`` that ``predict`` forecasts (subclasses select steps/channels)."""
        return y_true

    def _score_shape_hint(self):
        """Appended to the shape error of ``score`` (what ``y`` must hold)."""
        return ""
