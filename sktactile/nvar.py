"""Next-generation reservoir computing: a nonlinear vector autoregression (NVAR) forecaster.

The NG-RC of Gauthier et al. (Nature Communications 12, 5564, 2021; reservoirpy's
``NVAR(delay, order, strides)``): no random reservoir, but a feature vector made of the
constant, the last ``delay`` frames taken every ``strides`` steps (the linear part) and
the unique monomials of order 2 to ``order`` (or of order ``order`` only) of those
values (the nonlinear part), read out by ridge regression. :class:`NVARForecaster` is
that feature map over the library's ridge readouts, by one of two strategies:

- ``strategy="direct"``: the multi-step readout of the lagged ridge
  (:class:`~sktactile.baselines.LaggedRidgeForecaster`, which it extends), one readout
  to every step of the ``horizon`` at once, the ridge strength chosen by held-out error
  over blocks or groups (purged blocks of overlapping windows), interval calibration,
  ``partial_fit``;
- ``strategy="recursive"`` (the paper's, for generative use): a one-step readout fitted
  on the teacher-forced features of every training step, rolled out by feeding each
  forecast back as the next frame, the ridge strength chosen by the error of such
  rollouts from held-out blocks, which also calibrate its intervals.
"""

import functools
import itertools
import warnings
from numbers import Integral

import numpy as np

from sktactile.baselines import LaggedRidgeForecaster, LagStream
from sktactile.esn._direct import plan_features
from sktactile.esn._recursive import peak
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils import limit_blas_threads
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._sklearn_compat import Interval, StrOptions

__all__ = ["NVARForecaster", "nvar_features"]

# A recursive forecast farther than this many training standard deviations from the
# training mean (and more than twice as far as its primer) is reported as diverged, as
# the ESN's; the held-out rollouts that choose alpha count an error at most this large.
_DIVERGENCE_STD = 10.0
# Held-out rollouts per block that choose alpha (fewer where they would compute more
# than _CHOICE_BUDGET feature values in all), and of the interval calibration in all.
_CHOICE_ROLLOUTS = 64
_CHOICE_BUDGET = 20_000_000
_MAX_ROLLOUTS = 1024
# A diverged held-out rollout's error in the calibration (standardised units): finite
# and far beyond any other, within float32 once in the input's units.
_DIVERGED_ERROR = 1e20


@functools.cache
def _monomials(n_linear, order, monomials="all"):
    """Column index tuples of the unique monomials of order 2 .. ``order`` (``"highest"``:
    of order ``order`` only) of ``n_linear`` values, one (n_monomials, degree) array per
    degree."""
    lowest = order if monomials == "highest" else 2
    return tuple(np.array(list(itertools.combinations_with_replacement(range(n_linear), d)),
                          dtype=np.intp).reshape(-1, d)
                 for d in range(max(2, lowest), order + 1))


def nvar_features(linear, order, *, monomials="all"):
    """The constant, ``linear`` (n, d) and its unique monomials of order 2 .. ``order``.

    Parameters
    ----------
    linear : ndarray of shape (n_rows, n_linear)
        The linear part (the delayed frames, side by side).
    order : int
        Highest order of the monomials (1: the linear part only).
    monomials : {"all", "highest"}, default="all"
        The monomials of every order from 2 to ``order``, or of order ``order`` only
        (reservoirpy's ``NVAR``; the same at ``order=2``; none at ``order=1``).

    Returns
    -------
    features : ndarray of shape (n_rows, 1 + n_linear + n_monomials)
        ``[1, linear, degree-2 monomials (combinations with replacement, in
        lexicographic order), degree-3 ones, ...]``.
    """
    if monomials not in ("all", "highest"):
        raise ValueError(f'monomials must be "all" or "highest"; got {monomials!r}.')
    parts = [np.ones((linear.shape[0], 1)), linear]
    for combos in _monomials(linear.shape[1], order, monomials):
        parts.append(np.prod(linear[:, combos], axis=2))
    return np.concatenate(parts, axis=1)


def _label_sums(Z, Y, labels):
    """``{label: (Z^T Z, Z^T Y, sum of Y**2 per column)}`` of the rows of each label, as
    :class:`~sktactile.utils._ridge.BlockSums` gives them; labels in runs (the blocks of
    one sequence's steps, or of whole sequences) are summed run by run, from slices."""
    cuts = np.flatnonzero(np.diff(labels)) + 1
    if cuts.size >= 4 * np.unique(labels).size:  # scattered: one selection per label
        sums = ridge.BlockSums(Z.shape[0], 1, labels)
        sums.add(Z, Y)
        return sums.by_block()
    out = {}
    with limit_blas_threads(None):
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, labels.size], strict=True):
            z, y = Z[a:b], Y[a:b]
            part = (z.T @ z, z.T @ y, np.einsum("ij,ij->j", y, y))
            j = int(labels[a])
            out[j] = part if j not in out else tuple(s + p for s, p in zip(out[j], part,
                                                                              strict=True))
    return out


@fill_doc
class NVARForecaster(LaggedRidgeForecaster):
    """Nonlinear vector autoregression (next-generation reservoir computing).

    The features of a window ending at frame ``t`` are the constant, the linear part
    ``u(t), u(t - s), ..., u(t - (delay - 1) s)`` (``s`` = ``strides``; standardised
    channels, side by side, the newest first) and every unique monomial of order 2 to
    ``order`` of those ``delay * n_channels`` values (``monomials="highest"``: of order
    ``order`` only). For ``C`` channels and order 2 there are ``1 + d + d (d + 1) / 2``
    features, ``d = delay * C``: keep ``delay`` small for many channels. They are read
    out by one of two strategies:

    - ``strategy="direct"`` (default): one ridge readout maps them to the change of
      every channel over the ``horizon`` steps after ``t`` (or their values,
      ``target="absolute"``). The ridge strength is chosen from ``alphas`` by the
      held-out error, as the lagged ridge chooses it (over ``cv`` contiguous blocks of
      the training windows, the windows that overlap a held-out block purged; with
      ``fit``'s ``groups``, whole groups), from the readout's rows or its Gram sums,
      whichever costs less.
    - ``strategy="recursive"`` (the paper's, for generative use): one ridge readout
      maps them to the next frame's change (or value), fitted on the features of every
      step of the training sequences after the first ``n_lags_`` (teacher forcing), and
      :meth:`predict` rolls it out, each forecast fed back as the next frame, for
      ``horizon`` steps. The ridge strength is chosen from ``alphas`` by the error of
      rollouts from held-out blocks (see Notes), which also calibrate
      :meth:`predict_interval`.

    Read more in the :ref:`User Guide <esn>`.

    Parameters
    ----------
    delay : int, default=2
        Frames in the linear part (reservoirpy's ``delay``).
    strides : int, default=1
        Steps between two of them (reservoirpy's ``strides``).
    order : int, default=2
        Highest order of the monomials (1: a linear autoregression on strided lags).
    monomials : {"all", "highest"}, default="all"
        The monomials of every order from 2 to ``order``, or of order ``order`` only:
        the features of reservoirpy's ``NVAR`` (whose ``Ridge`` adds the constant as an
        unpenalised bias, as this readout does; see Notes). The same at ``order=2``;
        none at ``order=1``.
    strategy : {"direct", "recursive"}, default="direct"
        How ``horizon`` steps are forecast (see above), as
        :class:`~sktactile.esn.ESNRegressor`'s ``strategy``.
    %(ridge_alphas)s
    cv : int, default=5
        Contiguous blocks of training windows held out in turn to choose ``alpha``
        and to calibrate the intervals (with ``groups``: the most folds of whole
        groups; the recursive strategy on one sequence: blocks of its steps).
    %(horizon_target)s
    known_future : array-like of int, default=None
        Channels whose future is known (a planned motion), as in
        :class:`~sktactile.esn.ESNRegressor`: ``X`` holds the primer followed by
        ``horizon`` steps of the plan, fed to the readout beside the NVAR features.
        Direct strategy only.
    known_future_degree : int, default=3
        Powers of the plan fed to the readout.
    horizon_rank : int or None, default=16
        Direct strategy: the factored readout of
        :class:`~sktactile.baselines.LaggedRidgeForecaster` (shapes over the steps, then
        ``readout_rank`` components), with the defaults of the ESN's direct readout: on
        the water task the readout of ``delay=2`` (3,160 features) to 300 steps of 39
        channels keeps 0.8 % of the full readout's weights (2.3 MB instead of 296), its
        stream update takes 0.12 ms instead of 10, at the same error. None: every step
        its own coordinate (the full ridge). The recursive strategy reads out one step
        and ignores both (a warning when they are set away from their defaults).
    readout_rank : int or None, default=128
        Direct strategy: components of the coordinates on the shapes (see
        ``horizon_rank``); None: no reduction.
    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier windows at each :meth:`partial_fit` call.

    Attributes
    ----------
    n_lags_ : int
        Frames each window reads: ``(delay - 1) * strides + 1``.
    n_nvar_features_ : int
        Features of a window (constant, linear part, monomials; the plan's excluded).
    alpha_ : float
        Ridge strength used.
    cv_errors_ : ndarray of shape (1, n_alphas)
        Held-out squared error (standardised units) of each candidate: of the direct
        forecasts, or (recursive strategy) the mean over the held-out rollouts, steps
        and channels, each squared error capped at 100 (10 training standard
        deviations; a diverged rollout counts so); NaN for a single candidate, which
        the recursive strategy does not score.
    coef_ : ndarray of shape (n_coef_rows, horizon * n_outputs) or (n_coef_rows, n_outputs)
        Readout: its rows follow the features, its columns step-major, standardised
        (factored: to the coordinates of ``readout_basis_`` and ``horizon_basis_``, as
        the lagged ridge's); recursive strategy: the one-step readout, one column per
        channel.
    readout_basis_, horizon_basis_ : ndarray or None
        The direct readout's factors (None unfactored, and for the recursive strategy).
    %(lagged_fitted_channels)s
    n_weights_ : int
        Parameters fitted to data (``coef_.size``).
    nbytes_ : int
        Bytes of the fitted arrays (readout, standardisation, interval calibration):
        about the size of the pickled model, without the sums kept for
        :meth:`partial_fit`.
    calibration_ : object or None
        Interval calibration of :meth:`predict_interval`: the held-out forecasts of the
        training windows (see :class:`~sktactile.baselines.LaggedRidgeForecaster`), or
        (recursive strategy) the held-out rollouts; None where there are none.

    See Also
    --------
    sktactile.baselines.LaggedRidgeForecaster : The linear part alone, on the last frames.
    sktactile.esn.ESNRegressor : A random reservoir's states instead of monomials.

    Notes
    -----
    The recursive strategy's held-out blocks: with several training sequences, ``cv``
    contiguous blocks of whole sequences (overlapping windows purged from the
    neighbours' training sums; with ``groups``, whole groups); with one sequence,
    ``cv`` contiguous blocks of its steps, each fitted without the ``n_lags_`` steps on
    either side. Each block's readout, fitted on the other blocks' sums, is rolled out
    from primers inside the block (with futures ``y``: from the end of each primer)
    over steps that the block holds, ``horizon`` of them or, for the choice of alpha,
    as many as the sequences or half a block allow (at most 64 rollouts per block, as
    few as 8 for a large model).
    With a single candidate in ``alphas`` nothing is chosen and no rollout runs but
    the calibration's. A later :meth:`partial_fit` call keeps ``alpha_`` (the
    rollouts need the training series, which the kept sums do not hold), as the ESN's
    recursive strategy does, and the first call's calibration.

    reservoirpy 0.4.2's ``NVAR(delay, order, strides) >> Ridge(ridge=a)`` computes the
    linear part (newest first) and the monomials of order ``order`` only, and its
    ``Ridge`` fits an unpenalised bias: the features and the readout of
    ``NVARForecaster(delay, strides, order, monomials="highest",
    strategy="recursive", alphas=[a])`` on the same series, standardised beforehand
    (here every channel is standardised by the training mean and deviation before
    the features are made). ``benchmarks/bench_nvar.py`` compares the two.

    References
    ----------
    D. J. Gauthier, E. Bollt, A. Griffith and W. A. S. Barbosa, "Next generation reservoir
    computing", Nature Communications 12, 5564 (2021).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.nvar import NVARForecaster
    >>> t = np.arange(3000) * 0.1
    >>> s = np.c_[np.sin(t), np.cos(t)]
    >>> W = np.stack([s[i : i + 60] for i in range(0, 2900, 7)])
    >>> model = NVARForecaster(delay=2, order=2, horizon=20).fit(W[:, :40], W[:, 40:])
    >>> model.n_nvar_features_, bool(model.score(W[:, :40], W[:, 40:]) > 0.99)
    (15, True)
    >>> gen = NVARForecaster(delay=2, order=2, strategy="recursive", horizon=20).fit(s)
    >>> gen.coef_.shape, bool(gen.score(W[:, :40], W[:, 40:]) > 0.99)
    ((15, 2), True)
    """

    _parameter_constraints: dict = {
        **{k: v for k, v in LaggedRidgeForecaster._parameter_constraints.items()
           if k != "lags"},
        "delay": [Interval(Integral, 1, None, closed="left")],
        "strides": [Interval(Integral, 1, None, closed="left")],
        "order": [Interval(Integral, 1, None, closed="left")],
        "monomials": [StrOptions({"all", "highest"})],
        "strategy": [StrOptions({"direct", "recursive"})],
    }

    def __init__(self, delay=2, strides=1, order=2, *, monomials="all", strategy="direct",
                 alphas=None, cv=5, horizon=300, target="delta", known_future=None,
                 known_future_degree=3, horizon_rank=16, readout_rank=128,
                 forgetting_factor=1.0):
        self.delay = delay
        self.strides = strides
        self.order = order
        self.monomials = monomials
        self.strategy = strategy
        self.alphas = alphas
        self.cv = cv
        self.horizon = horizon
        self.target = target
        self.known_future = known_future
        self.known_future_degree = known_future_degree
        self.horizon_rank = horizon_rank
        self.readout_rank = readout_rank
        self.forgetting_factor = forgetting_factor

    def _lag_candidates(self):
        return np.array([(self.delay - 1) * self.strides + 1])

    def _fit(self, X, y, groups, keep_sums=False):
        if self.strategy == "recursive":
            self._fit_recursive(X, y, groups, keep_sums)
        else:
            super()._fit(X, y, groups, keep_sums)
        d = self.delay * self.n_features_in_
        self.n_nvar_features_ = int(
            1 + d + sum(len(c) for c in _monomials(d, self.order, self.monomials)))
        self._set_nbytes()
        return self

    def _features(self, U, t, k, plan):
        m = U.shape[0]
        frames = t - 1 - self.strides * np.arange(self.delay)  # the newest first
        parts = [nvar_features(U[:, frames].reshape(m, -1), self.order,
                               monomials=self.monomials)]
        if plan is not None:
            parts.append(plan_features(plan, self.known_future_degree))
        return np.concatenate(parts, axis=1)

    def _window_features(self, U, ends):
        """The features of the windows of every sequence of ``U`` that end before each
        step of ``ends``: (n * ends.size, n_nvar_features_), sequence-major (the rows of
        :meth:`_features` at each step, in one pass)."""
        frames = ends[:, None] - 1 - self.strides * np.arange(self.delay)
        linear = U[:, frames].reshape(U.shape[0] * ends.size, -1)
        return nvar_features(linear, self.order, monomials=self.monomials)

    def _rows(self, U, steps, k):
        # the lagged ridge's rows (the same numbers), every step in one pass
        if self.known_future_.size:
            return super()._rows(U, steps, k)
        n, H, out = U.shape[0], self.horizon, self.output_channels_
        fut = U[:, steps[:, None] + np.arange(H)][..., out]
        if self.target == "delta":
            fut = fut - U[:, steps - 1][:, :, None, out]
        return self._window_features(U, steps), fut.reshape(n * steps.size, -1)

    # ------------------------------------------------------------ recursive strategy
    def _fit_recursive(self, X, y, groups, keep_sums):
        for name, default in (("horizon_rank", 16), ("readout_rank", 128)):
            if getattr(self, name) != default:  # as the ESN warns of its mode's parameters
                warnings.warn(
                    f"{name}={getattr(self, name)!r} is only read by the direct strategy "
                    "(it factors the readout to every step); it has no effect with "
                    "strategy='recursive', which reads out one step.", UserWarning,
                    stacklevel=5)
        S, P, _, _ = self._validate_fit_data(X, y)
        if self.known_future_.size:
            raise ValueError(
                "strategy='recursive' does not take known_future: its rollout feeds its "
                "own forecasts back, not a plan; use strategy='direct', which reads the "
                "plan beside the features."
            )
        n, L, C = S.shape
        k = self.n_lags_ = int(self._lag_candidates()[0])
        if L <= k or (P is not None and P < k):
            raise ValueError(
                f"NVARForecaster(strategy='recursive') reads the last n_lags_={k} frames "
                f"and learns the next one: it needs primers of at least {k} steps and "
                f"sequences of more than {k}; got sequences of {L} steps"
                + ("." if P is None else f" with primers of {P}.")
            )
        folds = ridge.group_folds(groups, n, self.cv)
        self._fit_standardisation(S)
        U = (S - self.center_) / self.scale_
        rps = L - k  # rows per sequence: one per step after the first k
        Z, Y = self._one_step_rows(U)
        grid = self._alpha_grid()
        held_out = grid.size > 1 or conformal.calibrating()
        if held_out:
            labels, purged, row_fold = self._one_step_blocks(S, rps, folds)
            by_label = _label_sums(Z, Y, labels)
            blocks = (ridge.purged_folds(by_label) if purged
                      else [by_label[j] for j in sorted(by_label)])
            G_all = sum(b[0] for b in blocks)
            Z_all = sum(b[1] for b in blocks)
        else:  # one alpha and no calibration (a search's candidate): nothing held out
            G_all, Z_all = ridge.accumulate_gram(Z, Y)
            blocks = [(G_all, Z_all, np.einsum("ij,ij->j", Y, Y))]
        if grid.size > 1:
            self.cv_errors_ = self._rollout_alpha_errors(U, P, grid, blocks, G_all, Z_all,
                                                         row_fold)[None]
            self.alpha_ = float(grid[int(np.argmin(self.cv_errors_[0]))])
        else:
            self.alpha_ = float(grid[0])
            self.cv_errors_ = np.full((1, 1), np.nan)
        self.coef_ = ridge.ridge_solve(G_all, Z_all, self.alpha_)
        self.readout_basis_ = self.horizon_basis_ = None  # one step: never factored
        self.n_weights_ = int(self.coef_.size)
        self.calibration_ = (self._rollout_calibration(U, P, blocks, G_all, Z_all, row_fold)
                             if conformal.calibrating() else None)
        if keep_sums:
            self._online = (ridge.OnlineSums([b[:3] for b in blocks], self.cv, groups, folds)
                            if held_out else ridge.OnlineSums(blocks, self.cv))

    def _one_step_rows(self, U):
        """Teacher-forced rows: the features before each step ``t >= n_lags_`` of every
        sequence of ``U`` and the frame at ``t`` (its change, ``target="delta"``)."""
        n, L, C = U.shape
        steps = np.arange(self.n_lags_, L)
        nxt = U[:, steps]
        if self.target == "delta":
            nxt = nxt - U[:, steps - 1]
        return self._window_features(U, steps), nxt.reshape(n * steps.size, C)

    def _one_step_blocks(self, S, rps, folds):
        """The held-out blocks of the one-step rows (``rps`` per sequence of ``S``):
        ``(labels, purged, fold)``, the labels of :class:`~sktactile.utils._ridge.
        BlockSums` (sub-blocks where ``purged``) and the block of each row. Several
        sequences: blocks of whole sequences (:class:`~sktactile.utils._ridge.
        HeldOutRows` on the sequences, purged by their overlap); one: of its steps,
        purged by ``n_lags_`` rows (a row shares frames with that many on each side)."""
        n = S.shape[0]
        if n == 1:
            held, per_row = ridge.HeldOutRows(rps, self.cv, None, self.n_lags_), 1
        else:
            width = 0 if folds is not None else ridge.purge_width(S)
            held, per_row = ridge.HeldOutRows(n, self.cv, folds, width), rps
        held.warn(errors="held-out rollouts", numeric_alpha=False, stacklevel=8)
        purged = held.labels is not None
        labels = np.repeat(held.labels if purged else held.fold, per_row)
        return labels, purged, np.repeat(held.fold, per_row)

    def _held_out_origins(self, U, P, row_fold, horizon):
        """``(sequence, origin, block)`` of the held-out rollouts of ``horizon`` steps:
        from the end of each primer (futures given, several sequences), else from
        every step whose ``horizon`` rows lie in one block."""
        n, L, _ = U.shape
        k = self.n_lags_
        if P is not None and n >= 2:
            if L - P < horizon:
                return (np.empty(0, dtype=np.intp),) * 3
            seq, origin = np.arange(n), np.full(n, P)
        else:
            t = np.arange(k, L - horizon + 1)
            seq, origin = np.repeat(np.arange(n), t.size), np.tile(t, n)
        first = seq * (L - k) + origin - k  # the row that learns the frame at origin
        same = row_fold[first] == row_fold[first + horizon - 1]
        return seq[same], origin[same], row_fold[first[same]]

    def _fold_rollouts(self, U, seq, origin, fold, horizon, readouts):
        """Rollouts of ``horizon`` steps from the origins of each block by that block's
        readouts (``readouts[b]``: (n_readouts, D, C), the same number for every
        block): ``(n_readouts, n_origins, horizon, C)`` and the truth ``(n_origins,
        horizon, C)``, the origins sorted by block."""
        k = self.n_lags_
        order = np.argsort(fold, kind="stable")
        seq, origin, fold = seq[order], origin[order], fold[order]
        used, counts = np.unique(fold, return_counts=True)
        A = readouts[used[0]].shape[0]
        primers = U[seq[:, None], origin[:, None] - k + np.arange(k)]  # (n_origins, k, C)
        parts = np.split(primers, np.cumsum(counts)[:-1])
        # each block's primers once per readout (readout-major), rolled out together
        stacked = np.concatenate([np.tile(p, (A, 1, 1)) for p in parts])
        pred = self._rollout(stacked, horizon, [readouts[b] for b in used], counts)
        pred = np.concatenate([
            p.reshape(A, c, horizon, -1)
            for p, c in zip(np.split(pred, A * np.cumsum(counts)[:-1]), counts, strict=True)],
            axis=1)
        truth = U[seq[:, None], origin[:, None] + np.arange(horizon)]
        return pred, truth

    def _rollout_alpha_errors(self, U, P, grid, blocks, G_all, Z_all, row_fold):
        """Mean squared error of the held-out rollouts of each alpha (capped)."""
        n, L, C = U.shape
        k = self.n_lags_
        if n >= 2:  # blocks of whole sequences: from the primers' end, or anywhere
            horizon = min(self.horizon, L - (k if P is None else P))
        else:  # blocks of one sequence's steps: half the shortest
            horizon = min(self.horizon, max(1, int(np.bincount(row_fold).min()) // 2))
        seq, origin, fold = self._held_out_origins(U, P, row_fold, horizon)
        if len(blocks) < 2 or np.unique(fold).size < 2:
            raise ValueError(
                f"NVARForecaster(strategy='recursive') chooses alpha among {grid.size} "
                "candidates by rollouts from held-out blocks of the training data and needs "
                f"two blocks with a primer of n_lags_={k} frames and steps after it; got "
                f"{len(blocks)} block(s) of {n} sequence(s) of {L} steps. Give more or "
                "longer sequences, or one candidate (alphas=[a])."
            )
        # at most 64 rollouts per block, fewer (8 at least) where the rollouts of all the
        # candidates would compute more than _CHOICE_BUDGET feature values
        D = G_all.shape[0]
        per_block = int(np.clip(_CHOICE_BUDGET // (grid.size * len(blocks) * horizon * D),
                                8, _CHOICE_ROLLOUTS))
        keep = np.concatenate([
            mine[np.unique(np.linspace(0, mine.size - 1, per_block).round().astype(np.intp))]
            for mine in (np.flatnonzero(fold == b) for b in np.unique(fold))])
        readouts = [np.stack([ridge.ridge_solve(*ridge.training_sums(G_all, Z_all, block), a)
                              for a in grid]) for block in blocks]
        pred, truth = self._fold_rollouts(U, seq[keep], origin[keep], fold[keep], horizon,
                                          readouts)
        with np.errstate(invalid="ignore", over="ignore"):
            sq = (pred - truth) ** 2
        cap = _DIVERGENCE_STD**2
        sq = np.where(np.isfinite(sq), np.minimum(sq, cap), cap)
        return sq.reshape(grid.size, -1).mean(axis=1)

    def _rollout_calibration(self, U, P, blocks, G_all, Z_all, row_fold):
        """Interval calibration from rollouts of ``horizon`` steps from held-out
        origins, each by the readout of the other blocks (at ``alpha_``); None without
        two blocks or such an origin."""
        H = self.horizon
        seq, origin, fold = self._held_out_origins(U, P, row_fold, H)
        if len(blocks) < 2 or not seq.size:
            return None
        pick = conformal.calibration_rows(seq.size, H * U.shape[2])
        pick = pick[:: max(1, -(-pick.size // _MAX_ROLLOUTS))]
        readouts = [ridge.ridge_solve(*ridge.training_sums(G_all, Z_all, block),
                                      self.alpha_)[None] for block in blocks]
        pred, truth = self._fold_rollouts(U, seq[pick], origin[pick], fold[pick], H,
                                          readouts)
        with np.errstate(invalid="ignore", over="ignore"):
            residuals = truth - pred[0]
        residuals = np.where(np.isfinite(residuals), np.clip(
            residuals, -_DIVERGED_ERROR, _DIVERGED_ERROR), _DIVERGED_ERROR)
        return conformal.ConformalCalibration.from_residuals(residuals * self.scale_)

    def _rollout(self, primers, horizon, readouts, counts=None):
        """Standardised rollouts ``(N, horizon, C)`` from the primers ``(N, >= n_lags_,
        C)``: the features of the last frames (those of :meth:`_features`, written in
        place), the readout's next frame appended, ``horizon`` times. ``readouts`` (a
        list of (A_j, D, C)): the rows go to them in turn, ``A_j * counts[j]`` rows to
        stack ``j`` (``counts[j]`` primers per readout, readout-major); ``counts`` None:
        one readout (1, D, C) for all."""
        N, _, C = primers.shape
        k, d = self.n_lags_, self.delay * C
        offsets = 1 + self.strides * np.arange(self.delay)  # the newest first
        if counts is None:
            counts = [N]
        sizes = [W.shape[0] * c for W, c in zip(readouts, counts, strict=True)]
        edges = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
        combos = _monomials(d, self.order, self.monomials)
        ends = 1 + d + np.cumsum([len(c) for c in combos], dtype=np.intp)
        z = np.empty((N, int(ends[-1]) if combos else 1 + d))
        z[:, 0] = 1.0
        linear = z[:, 1 : 1 + d]
        buf = np.empty((N, k + horizon, C))
        buf[:, :k] = primers[:, -k:]
        delta = self.target == "delta"
        columns = list(zip(combos, np.r_[1 + d, ends[:-1]], ends, strict=True))
        # (rows, readout): a 2-D product where the stack holds one readout
        products = [(slice(a, b), W[0] if W.shape[0] == 1 else W, c)
                    for W, c, a, b in zip(readouts, counts, edges[:-1], edges[1:],
                                          strict=True)]
        with np.errstate(over="ignore", invalid="ignore"), limit_blas_threads(1):
            for t in range(k, k + horizon):
                linear[...] = buf[:, t - offsets].reshape(N, d)
                for c, a, b in columns:
                    z[:, a:b] = np.prod(linear[:, c], axis=2)
                for rows, W, c in products:
                    if W.ndim == 2:
                        buf[rows, t] = z[rows] @ W
                    else:
                        buf[rows, t] = np.matmul(z[rows].reshape(W.shape[0], c, -1),
                                                 W).reshape(-1, C)
                if delta:
                    buf[:, t] += buf[:, t - 1]
        return buf[:, k:]

    def _warn_if_diverged(self, pred, primers, where):
        """Warn (:class:`~sktactile.exceptions.ForecastDivergenceWarning`) where a
        standardised rollout went more than 10 training standard deviations from the
        training mean and more than twice as far as its primer (NaN warns)."""
        far = peak(pred)
        bad = ~(far <= np.maximum(_DIVERGENCE_STD, 2.0 * peak(primers)))
        if bad.any():
            from sktactile.exceptions import ForecastDivergenceWarning  # above nvar

            worst = float(np.max(far[bad]))
            reach = (f"reaches {worst:.3g} training standard deviations from the training "
                     "mean" if np.isfinite(worst) else "leaves the float range")
            warnings.warn(
                f"The recursive forecast {where} {reach} (more than {_DIVERGENCE_STD:g} "
                "training standard deviations, and more than twice as far as its primer): "
                "the rollout is unstable. Use a larger alpha (or several alphas, chosen by "
                "held-out rollouts), target='delta', or strategy='direct' (no feedback).",
                ForecastDivergenceWarning, stacklevel=3)

    @property
    def _calibration_requirement(self):
        if self.strategy != "recursive":
            return LaggedRidgeForecaster._calibration_requirement
        return (
            "strategy='recursive' calibrates from rollouts of horizon steps inside "
            "held-out blocks of the training data, and needs two blocks (cv) and, inside "
            f"a block, a primer of n_lags_ frames followed by horizon={self.horizon} "
            "steps; give longer sequences (or futures y of horizon steps) or more of them"
        )

    # ------------------------------------------------------------------ public API
    @fill_doc
    def partial_fit(self, X, y=None, groups=None):
        """Fit the ridge on one more part of the training windows (or sequences).

        Direct strategy: as :meth:`LaggedRidgeForecaster.partial_fit
        <sktactile.baselines.LaggedRidgeForecaster.partial_fit>`. Recursive strategy:
        the first call fits as :meth:`fit` does and keeps the one-step readout's sums
        per held-out block; each later call adds the teacher-forced rows of its
        sequences (every step after the first ``n_lags_``) as one block (each call in
        turn, or each of its ``groups``), after weighing the earlier sums by
        ``forgetting_factor``, and solves with the first call's ``alpha_``. With parts
        that share the first call's standardisation, the readout equals :meth:`fit`'s
        on all the parts at once for that alpha. The interval calibration is the first
        call's.

        Parameters
        ----------
        %(partial_fit_primers)s
        """
        return super().partial_fit(X, y, groups)

    def _partial_rows(self, S, P):
        if self.strategy != "recursive":
            return super()._partial_rows(S, P)
        L, C = S.shape[1:]
        k = self.n_lags_
        if L <= k:
            raise ValueError(
                f"NVARForecaster(strategy='recursive') reads the last n_lags_={k} frames "
                f"and learns the next one; got sequences of {L} steps."
            )
        if self.coef_.shape[1] != C:
            raise ValueError(
                "This NVARForecaster was fitted with strategy='direct': refit it with fit "
                "before partial_fit with strategy='recursive'."
            )
        Z, Y = self._one_step_rows((S - self.center_) / self.scale_)
        return Z, Y, L - k

    def _rechooses_alpha(self):
        # the recursive alpha is chosen by held-out rollouts, which the kept one-step
        # sums cannot score: the first call's stays
        return self.strategy != "recursive"

    @fill_doc
    def predict(self, X):
        """Forecast ``horizon`` steps after each primer.

        Direct strategy: the multi-step readout of the last frames. Recursive strategy:
        the one-step readout rolled out, each forecast fed back as the next frame (a
        :class:`~sktactile.exceptions.ForecastDivergenceWarning` where a rollout goes
        more than 10 training standard deviations from the training mean and more than
        twice as far as its primer).

        %(lagged_predict_sections)s
        """
        if self.strategy != "recursive":
            return super().predict(X)
        U, _, was_2d = self._standardized_primers(X)  # the recursive strategy has no plan
        pred = self._rollout(U, self.horizon, [self.coef_[None]])
        self._warn_if_diverged(pred, U, "in predict")
        pred = pred * self.scale_ + self.center_
        return pred[0] if was_2d else pred

    def _stream_type(self):
        """The stream of :meth:`stream`: the direct readout's, or the rollout's."""
        return _RolloutStream if self.strategy == "recursive" else super()._stream_type()


class _RolloutStream(LagStream):
    """The stream of a recursive :class:`NVARForecaster`: the rollout after each frame."""

    def _forecast(self):
        est = self._est
        pred = est._rollout(self._frames, self.horizon, [est.coef_[None]])
        est._warn_if_diverged(pred, self._frames, "in stream")
        return pred[0] * est.scale_ + est.center_
