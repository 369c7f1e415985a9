"""Baseline forecasters, with the ESN's window conventions (as :mod:`sklearn.dummy`).

The baselines a user should try first (:class:`RepeatLastForecaster`,
:class:`LaggedRidgeForecaster`) and the comparison models of the paper's Table III
(:class:`LinearExtrapolationForecaster`, :class:`MLPForecaster`, :class:`LSTMForecaster`).
Every baseline takes primers ``X`` of shape ``(n_windows, n_primer, n_channels)`` (or one
2-D primer) and returns ``(n_windows, horizon, n_channels)`` forecasts, like
:class:`sktactile.esn.ESNRegressor` with a ``horizon``. Each reports ``n_weights_``, the
number of parameters fitted to data.
"""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from sktactile.esn._base import ForecastDataMixin, SequenceRegressorMixin, split_plan
from sktactile.esn._direct import plan_features
from sktactile.linear_model._multistep import apply_readout, factor_readout, held_out_readouts
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows
from sktactile.utils import import_optional_dependency, limit_blas_threads
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context
from sktactile.utils._tags import set_sequence_tags
from sktactile.utils._validation import check_nd_array

__all__ = [
    "LSTMForecaster",
    "LagStream",
    "LaggedRidgeForecaster",
    "LinearExtrapolationForecaster",
    "MLPForecaster",
    "RepeatLastForecaster",
]


def _sequences(X, name="X", ndim_ok=(2, 3)):
    arr = check_nd_array(X, input_name=name)
    if arr.ndim not in ndim_ok:
        raise ValueError(
            f"{name} must be 2-D (n_steps, n_channels) or 3-D (n_windows, n_steps, n_channels); "
            f"got shape {arr.shape}."
        )
    return (arr[None], True) if arr.ndim == 2 else (arr, False)


# Windows forecast with one BLAS thread (their product is latency-bound).
_FEW_WINDOWS = 16


class _ForecasterMixin(VersionedStateMixin, conformal.IntervalForecasterMixin,
                       SequenceRegressorMixin):
    """Shared validation, scoring, intervals and tags of the window forecasters."""

    # the steps every forecaster forecasts
    _parameter_constraints: dict = {"horizon": [Interval(Integral, 1, None, closed="left")]}

    # whether fit needs the futures y (the MLP emits them; the others learn from X alone)
    _requires_y = False

    def __sklearn_tags__(self):
        return set_sequence_tags(super().__sklearn_tags__(), target_required=self._requires_y)

    def _check_fit_windows(self, X, y):
        X3, was_2d = _sequences(X)
        if y is None:
            if self._requires_y:
                raise ValueError(
                    f"{type(self).__name__} requires y to be passed, but the target y is None: "
                    "give the futures that follow each primer."
                )
            return X3, None, was_2d
        Y3, y_2d = _sequences(y, "y")
        if y_2d != was_2d or Y3.shape[0] != X3.shape[0] or Y3.shape[2] != X3.shape[2]:
            raise ValueError(
                f"The futures y of shape {np.shape(y)} do not match the primers X of shape "
                f"{np.shape(X)}: expected (n_windows, n_future, n_channels) with the same "
                "windows and channels."
            )
        return X3, Y3, was_2d

    def _check_predict_windows(self, X):
        check_is_fitted(self)
        X3, was_2d = _sequences(X)
        if X3.shape[2] != self.n_features_in_:
            raise ValueError(
                f"X has {X3.shape[2]} features, but {type(self).__name__} is expecting "
                f"{self.n_features_in_} features as input."
            )
        return X3, was_2d

    def _set_scaling(self, S):
        """Set ``center_``, ``scale_``: channel means and deviations (1 if constant) of ``S``."""
        flat = S.reshape(-1, S.shape[2])
        self.center_ = flat.mean(axis=0)
        scale = flat.std(axis=0)
        self.scale_ = np.where(scale > 0, scale, 1.0)

    def predict(self, X):
        """Forecast ``horizon`` steps after each primer.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
            Primers.

        Returns
        -------
        y_pred : ndarray of shape (n_windows, horizon, n_channels) or (horizon, n_channels)
            Forecasts.
        """
        X3, was_2d = self._check_predict_windows(X)
        out = self._forecast(X3)
        return out[0] if was_2d else out

    def _refit_calibration(self, X3, Y3):
        """Calibration from the forecasts of clones refitted without each block.

        The generic fallback of the forecasters without a held-out choice of their own
        (the MLP, the LSTM): ``cv`` contiguous blocks of training windows held out in
        turn, each forecast by a clone fitted on the others (``cv`` more fits). None
        with ``cv=None``, without futures ``Y3`` of ``horizon`` steps, or with fewer
        than two blocks.
        """
        from sklearn.base import clone

        if self.cv is None or Y3 is None or Y3.shape[1] < self.horizon:
            return None
        n, H = X3.shape[0], self.horizon
        blocks = ridge.contiguous_blocks(n, self.cv)
        if len(blocks) < 2:
            return None
        residuals = np.empty((n, H, Y3.shape[2]))
        for rows in blocks:
            train = np.ones(n, dtype=bool)
            train[rows] = False
            part = clone(self).set_params(cv=None).fit(X3[train], Y3[train])
            residuals[rows] = Y3[rows, :H] - part._forecast(X3[rows])
        return conformal.ConformalCalibration.from_residuals(residuals)


class _UnfittedForecasterMixin(_ForecasterMixin):
    """A forecaster that learns nothing from data: ``fit`` records the channel count."""

    # parameters fitted to data (computed at prediction time where there are any)
    _n_weights = 0

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Record the channel count (nothing to learn).

        Parameters
        ----------
        X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
            Primers.
        y : array-like of shape (n_windows, n_future, n_channels), default=None
            Futures that follow the primers; checked against ``X`` and otherwise unused.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        X3, Y3, _ = self._check_fit_windows(X, y)
        self.n_features_in_ = X3.shape[2]
        self.n_weights_ = self._n_weights
        self.calibration_ = (self._training_calibration(X3, Y3) if conformal.calibrating()
                             else None)
        return self

    # the shortest primer the forecast reads
    _min_primer = 1

    _calibration_requirement = (
        "nothing is fitted, so the errors of its forecasts of the training windows are "
        "held-out errors; fit it on primers with futures y of at least horizon steps, or "
        "on sequences longer than horizon"
    )

    def _training_calibration(self, X3, Y3):
        """Calibration from the forecasts of the training windows (nothing is fitted).

        With futures ``Y3`` of ``horizon`` steps or more, each primer and its future;
        without, windows cut from the sequences of ``X3`` (every origin that leaves
        ``horizon`` steps after it, evenly subsampled). None without either.
        """
        H, C = self.horizon, X3.shape[2]
        p = self._min_primer
        if Y3 is not None:
            if Y3.shape[1] < H or X3.shape[1] < p:
                return None
            primers, futures = X3, Y3[:, :H]
        else:
            n, T, _ = X3.shape
            t = np.arange(p, T - H + 1)
            if not t.size:
                return None
            seq, origin = np.repeat(np.arange(n), t.size), np.tile(t, n)
            pick = conformal.calibration_rows(seq.size, H * C)
            seq, origin = seq[pick], origin[pick]
            primers = X3[seq[:, None], origin[:, None] - p + np.arange(p)]
            futures = X3[seq[:, None], origin[:, None] + np.arange(H)]
        return conformal.ConformalCalibration.from_residuals(futures - self._forecast(primers))


class RepeatLastForecaster(_UnfittedForecasterMixin, BaseEstimator):
    """Repeat the last frame of each primer over the horizon (persistence).

    The first baseline of any forecast: a model that does not beat it has learnt
    nothing about the future. Nothing is fitted (``n_weights_`` is 0).

    Parameters
    ----------
    horizon : int, default=300
        Steps to forecast.

    Attributes
    ----------
    n_features_in_ : int
        Number of channels.
    n_weights_ : int
        Parameters fitted to data (0).
    calibration_ : object or None
        Interval calibration of :meth:`predict_interval` from the forecasts of the
        training windows (nothing is fitted, so their errors are held-out errors); None
        without futures or sequences longer than ``horizon``.

    See Also
    --------
    LaggedRidgeForecaster : The strongest simple learnt baseline.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.baselines import RepeatLastForecaster
    >>> X = np.arange(6.0).reshape(1, 3, 2)
    >>> RepeatLastForecaster(horizon=2).fit(X).predict(X)
    array([[[4., 5.],
            [4., 5.]]])
    """

    _parameter_constraints: dict = {**_ForecasterMixin._parameter_constraints}

    def __init__(self, horizon=300):
        self.horizon = horizon

    def _forecast(self, X3):
        return np.repeat(X3[:, -1:], self.horizon, axis=1)


@fill_doc
class LaggedRidgeForecaster(ForecastDataMixin, _ForecasterMixin, BaseEstimator):
    """Ridge regression from the last frames of each primer to all future steps at once.

    The strongest simple baseline of the forecasting benchmark: the last ``k`` frames
    (standardised per channel, flattened) are mapped by one ridge regression to the
    change of every channel over the ``horizon`` steps from the last frame (a "direct"
    multi-step forecast). The number of frames ``k`` (``lags``) and the ridge strength
    (``alphas``) are chosen together by the held-out squared error over ``cv``
    contiguous blocks of the training windows (with ``fit``'s ``groups``: whole groups,
    as the ESNs' ``alpha="auto"``), from Gram matrices (each candidate is one solve), as
    :class:`sklearn.linear_model.RidgeCV` does for ``alpha``.

    Parameters
    ----------
    lags : int or array-like of int, default=(1, 2, 4, 8, 16)
        Candidate numbers of last frames; one int fixes it.
    %(ridge_alphas)s
    cv : int, default=5
        Number of contiguous blocks of training windows (or of the training steps of
        each sequence of ``X``, without ``y``) held out in turn to choose the lags and
        alpha (with ``fit``'s ``groups``: the most folds of whole groups, as
        :class:`~sktactile.esn.ESNRegressor`'s ``cv``).
    %(horizon_target)s
    known_future : array-like of int, default=None
        Channels whose future is known (a planned motion), as in
        :class:`~sktactile.esn.ESNRegressor`: ``X`` holds the primer followed by
        ``horizon`` steps of the plan, and the plan is fed to the ridge beside the lags;
        ``y`` and the forecast hold the other channels.
    known_future_degree : int, default=3
        Powers of the plan fed to the ridge (the plan features of
        :class:`~sktactile.esn.ESNRegressor`'s direct readout).
    horizon_rank : int, default=None
        Shapes over the ``horizon`` steps that every channel's forecast is a combination
        of, and ``readout_rank`` components of the coordinates on them: the factored
        readout of :class:`~sktactile.esn.ESNRegressor`'s direct strategy (its
        defaults, 16 and 128, make it compact and its product, in ``predict`` and each
        stream update, that much cheaper), fitted at the chosen lags and alpha. None
        (default): every step its own coordinate, no reduction (the full ridge, the
        baseline). A model with factors does not go on by :meth:`partial_fit`.
    readout_rank : int, default=None
        See ``horizon_rank``; None: no reduction.
    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier windows at each :meth:`partial_fit` call (data ``j``
        calls old weigh ``forgetting_factor ** j``: a weighted batch ridge). :meth:`fit`
        ignores it.

    Attributes
    ----------
    n_lags_ : int
        Frames used.
    alpha_ : float
        Ridge strength used.
    cv_errors_ : ndarray of shape (n_lags, n_alphas)
        Held-out squared error (standardised units) of each candidate.
    coef_ : ndarray of shape (n_coef_rows, horizon * n_outputs) or (n_coef_rows, r)
        Readout: bias, lags (oldest first), plan features; columns step-major,
        standardised (factored: to the coordinates, then ``@ readout_basis_``,
        expanded over ``horizon_basis_``).
    readout_basis_ : ndarray of shape (r, n_coordinates) or None
        The components of ``readout_rank`` (None without reduction).
    horizon_basis_ : ndarray of shape (horizon, horizon_rank) or None
        The shapes over the steps (None without).
    %(lagged_fitted_channels)s
    n_weights_ : int
        Parameters fitted to data (the factors' sizes: ``coef_.size`` unfactored).
    nbytes_ : int
        Bytes of the fitted arrays and the interval calibration: about the size of the
        pickled model.
    online_nbytes_ : int
        Bytes of the sums (or rows) kept for :meth:`partial_fit`.
    calibration_ : object
        Interval calibration of :meth:`predict_interval`: the held-out forecasts of the
        training windows by the ridge of the other ``cv`` blocks, summarised (error
        scale per step and channel, quantiles of the normalised errors per block of lead
        times).

    See Also
    --------
    RepeatLastForecaster : Persistence.
    sktactile.esn.ESNRegressor : Its direct strategy adds reservoir states to these lags.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.baselines import LaggedRidgeForecaster
    >>> t = np.arange(3000) * 0.1
    >>> s = np.c_[np.sin(t), np.cos(t)]
    >>> W = np.stack([s[i : i + 60] for i in range(0, 2900, 7)])
    >>> model = LaggedRidgeForecaster(horizon=20).fit(W[:, :40], W[:, 40:])
    >>> model.n_lags_ >= 2, bool(model.score(W[:, :40], W[:, 40:]) > 0.99)
    (True, True)
    """

    _parameter_constraints: dict = {
        **_ForecasterMixin._parameter_constraints,
        "lags": [Interval(Integral, 1, None, closed="left"), "array-like"],
        "alphas": [None, "array-like"],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "target": [StrOptions({"delta", "absolute"})],
        "known_future": [None, "array-like"],
        "known_future_degree": [Interval(Integral, 1, None, closed="left")],
        "horizon_rank": [None, Interval(Integral, 1, None, closed="left")],
        "readout_rank": [None, Interval(Integral, 1, None, closed="left")],
        "forgetting_factor": [Interval(Real, 0, 1, closed="right")],
    }

    def __init__(self, lags=(1, 2, 4, 8, 16), *, alphas=None, cv=5, horizon=300,
                 target="delta", known_future=None, known_future_degree=3,
                 horizon_rank=None, readout_rank=None, forgetting_factor=1.0):
        self.lags = lags
        self.alphas = alphas
        self.cv = cv
        self.horizon = horizon
        self.target = target
        self.known_future = known_future
        self.known_future_degree = known_future_degree
        self.horizon_rank = horizon_rank
        self.readout_rank = readout_rank
        self.forgetting_factor = forgetting_factor

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = self.known_future is not None
        return tags

    def stream(self, *, coverage=0.9, adaptation_rate=0.0, n_warmup=0):
        """Return a real-time driver: ``update(frame)`` -> the forecast from there.

        The stream keeps the last ``n_lags_`` frames (zeros before the first) and
        forecasts from them after each frame as :meth:`predict` does from a primer's
        last frames (a recursive NVAR forecaster: its rollout): after the frames of a
        primer, the forecast equals ``predict`` on it. ``update(frame, return_interval=True)`` also returns the interval, as the
        ESN's stream does (its ``coverage``, ``adaptation_rate`` and ``n_warmup``).

        Parameters
        ----------
        coverage : float, default=0.9
            Coverage of the intervals.
        adaptation_rate : float, default=0.0
            Step of the adaptive conformal inference of the intervals (see
            :meth:`sktactile.esn.ESNRegressor.stream`); 0: none.
        n_warmup : int, default=0
            Frames after a reset whose forecasts do not adapt the intervals.

        Returns
        -------
        stream : LagStream
            ``update(frame) -> (horizon, n_outputs)``, ``reset()``.
        """
        check_is_fitted(self)
        if self.known_future_.size:
            raise ValueError(
                "stream() of a forecaster fitted with known_future is not available: its "
                "features need the plan after each frame; use predict on each primer "
                "followed by its plan."
            )
        intervals = conformal.check_stream_intervals(
            self.calibration_, self.horizon, coverage, adaptation_rate, n_warmup)
        return self._stream_type()(self, intervals)

    def _stream_type(self):
        """The stream of :meth:`stream` (a subclass's feature map may roll out)."""
        return LagStream

    def _lag_candidates(self):
        """The numbers of last frames to choose among (sorted, checked)."""
        lags = np.unique(np.atleast_1d(np.asarray(self.lags, dtype=int)))
        if lags.min() < 1:
            raise ValueError(f"lags must be positive integers; got {self.lags!r}.")
        return lags

    def _features(self, U, t, k, plan):
        m = U.shape[0]
        parts = [np.ones((m, 1)), U[:, t - k : t].reshape(m, -1)]
        if plan is not None:
            parts.append(plan_features(plan, self.known_future_degree))
        return np.concatenate(parts, axis=1)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None, groups=None):
        """Choose the lags and alpha, then fit the ridge.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
            Primers (with ``known_future``: followed by ``horizon`` steps of the plan).
        y : array-like of shape (n_windows, n_future, n_channels), default=None
            Futures; None: windows are cut from each sequence of ``X`` at every step
            with ``horizon`` steps after it.
        groups : array-like of shape (n_windows,), default=None
            Group of each training sequence of ``X`` (the trial or recording a window
            was cut from). The lags and alpha are then chosen by holding out whole
            groups (:class:`~sklearn.model_selection.GroupKFold` with ``min(cv,
            n_groups)`` splits) instead of ``cv`` contiguous blocks, the rule of the
            ESNs' ``fit``: overlapping windows of one recording make a held-out window's
            fitted neighbours favour too weak a penalty and too many lags. Ignored with
            a single group. In a search, route it with scikit-learn's metadata routing
            (``set_fit_request(groups=True)``).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        return ridge.fit_keeping_sums(self, X, y, groups)

    def _fit(self, X, y, groups, keep_sums=False):
        # validation and the primer/future join: the forecasters' one set of rules
        S, P, _, _ = self._validate_fit_data(X, y)
        folds = ridge.group_folds(groups, S.shape[0], self.cv)
        lags = self._lag_candidates()
        n, L, C = S.shape
        H = self.horizon
        first = P if P is not None else int(lags.max())
        shortest = int(lags.min())
        lags = lags[lags <= first]
        if lags.size == 0 or first + H > L:
            raise ValueError(
                f"{type(self).__name__} needs primers of at least {shortest} "
                f"steps followed by horizon={H} steps; got sequences of {L} steps with "
                f"{first} before the first forecast."
            )
        self._fit_standardisation(S)
        U = (S - self.center_) / self.scale_
        steps = np.arange(first, L - H + 1)
        grid = self._alpha_grid()
        errors = np.full((lags.size, grid.size), np.inf)
        candidates = []
        n_rows = n * steps.size
        # without groups the blocks are contiguous runs of windows: those that share
        # samples with a held-out block (overlapping windows of one recording, or the
        # next horizon steps of one sequence) are purged from its training rows, as the
        # ESN's
        width = 0 if folds is not None else (H if steps.size > 1 else ridge.purge_width(S))
        held = ridge.HeldOutRows(n_rows, self.cv, folds, width, steps.size)
        held.warn(chosen="the lags and the ridge strength", numeric_alpha=False)
        for i, k in enumerate(lags):
            Z, Y = self._rows(U, steps, k)  # rows sequence-major
            # the choice from the rows or from their Gram sums, whichever costs less; the
            # same numbers
            from_rows = ridge_rows.use_rows(Z.shape[0], Z.shape[1], Y.shape[1], self.cv)
            blocks = held.blocks_of(Z, Y, from_rows)
            if held.n_blocks >= 2:
                errors[i] = (blocks.cv_errors(grid) if from_rows
                             else ridge.ridge_cv_errors(blocks, grid))
            candidates.append(blocks)
        if np.all(~np.isfinite(errors)):
            raise ValueError(
                f"{type(self).__name__} chooses lags and alpha on held-out windows and needs at "
                f"least 2 training windows; got {n * steps.size}."
            )
        i, j = np.unravel_index(int(np.argmin(errors)), errors.shape)
        blocks = candidates[i]
        self.n_lags_ = int(lags[i])
        self.alpha_ = float(grid[j])
        self.cv_errors_ = errors
        choice = ridge.RidgeChoice([None], [self.alpha_], [None])
        self.coef_, self.readout_basis_, self.horizon_basis_ = factor_readout(
            blocks, choice, self.output_channels_.size, self.horizon_rank,
            self.readout_rank)
        self.n_weights_ = int(sum(a.size for a in (self.coef_, self.readout_basis_,
                                                   self.horizon_basis_) if a is not None))
        self.calibration_ = (self._ridge_calibration(U, steps, blocks, held.fold)
                             if conformal.calibrating() else None)
        if keep_sums:
            kept = (ridge.KeptRows(blocks.Z, blocks.Y, blocks.fold)
                    if isinstance(blocks, ridge_rows.RowForm) else [b[:3] for b in blocks])
            self._online = ridge.OnlineSums(kept, self.cv, groups, folds)
        self._set_nbytes()
        return self

    def _set_nbytes(self):
        """``nbytes_``: every fitted array and the interval calibration's."""
        self.nbytes_ = int(sum(v.nbytes for k, v in vars(self).items()
                               if k.endswith("_") and not k.startswith("_")
                               and isinstance(v, np.ndarray)))
        cal = self.calibration_
        if cal is not None:  # the interval calibration's arrays
            self.nbytes_ += int(cal.scale.nbytes + cal.quantiles.nbytes)

    @_fit_context(prefer_skip_nested_validation=True)
    @fill_doc
    def partial_fit(self, X, y=None, groups=None):
        """Fit the ridge on one more part of the training windows.

        The first call fits as :meth:`fit` does (choosing the lags, which then stay, and
        the standardisation) and keeps the ridge's sums per held-out block; each later
        call adds its windows' sums (after weighing the earlier ones by
        ``forgetting_factor``), chooses ``alpha`` again from all the held-out sums when
        the call has ``groups`` (without, the windows overlap the earlier calls' and the
        fitted alpha stays; see :meth:`ESNRegressor.partial_fit
        <sktactile.esn.ESNRegressor.partial_fit>`), and solves. With parts that share the first call's standardisation the ridge
        equals :meth:`fit`'s on all the parts at once, for the same lags and alpha. A
        later call's windows are held out as one block (each call in turn, or each of
        its ``groups``). The interval calibration is the first call's.

        %(partial_fit_after_fit)s

        Parameters
        ----------
        %(partial_fit_primers)s
        """
        if ridge.is_first_partial_fit(self, "coef_"):
            return ridge.fit_keeping_sums(self, X, y, groups)
        check_is_fitted(self)
        S, P, _, _ = self._validate_fit_data(X, y, reset=False)  # the fitted channels
        Z, Y, rows_per_sequence = self._partial_rows(S, P)
        n = S.shape[0]
        if groups is not None:
            ridge.group_folds(groups, n, self.cv)  # the label check
        online = self._online
        sums = ridge.BlockSums(Z.shape[0], 1, np.repeat(online.call_blocks(n, groups),
                                                        rows_per_sequence))
        sums.add(Z, Y)
        online.add_call(sums.by_block(), self.forgetting_factor)
        blocks = online.sums()
        grid = self._alpha_grid()
        if grid.size > 1 and groups is not None and self._rechooses_alpha():
            errors = ridge.ridge_cv_errors(blocks, grid)
            self.alpha_ = float(grid[int(np.argmin(errors))])
            self.cv_errors_ = errors[None]
        self.coef_ = ridge.ridge_solve(
            sum(b[0] for b in blocks), sum(b[1] for b in blocks), self.alpha_)
        self.online_nbytes_ = online.nbytes
        self._set_nbytes()
        return self

    def _partial_rows(self, S, P):
        """The readout rows ``(Z, Y, rows per sequence)`` of a later ``partial_fit``
        call's sequences ``S`` (primers of ``P`` steps), checked against the fit."""
        if self.readout_basis_ is not None or self.horizon_basis_ is not None:
            raise ValueError(
                f"This {type(self).__name__} has a factored readout (horizon_rank="
                f"{self.horizon_rank!r}, readout_rank={self.readout_rank!r}), which "
                "partial_fit does not refit: set both to None to learn in parts.")
        L = S.shape[1]
        H, k = self.horizon, self.n_lags_
        first = P if P is not None else k
        if first < k or first + H > L:
            raise ValueError(
                f"{type(self).__name__} reads the last n_lags_={k} frames and learns "
                f"from horizon={H} steps after them; got sequences of {L} steps with "
                f"{first} before the first forecast."
            )
        steps = np.arange(first, L - H + 1)
        Z, Y = self._rows((S - self.center_) / self.scale_, steps, k)
        return Z, Y, steps.size

    def _rechooses_alpha(self):
        """Whether a ``partial_fit`` call with ``groups`` chooses ``alpha`` again from the
        held-out sums (the direct readout's errors are those sums')."""
        return True

    def _alpha_grid(self):
        return (ridge.default_alphas() if self.alphas is None
                else np.asarray(self.alphas, dtype=float).ravel())

    def _readout(self, Z):
        """The readout's forecast rows of the feature rows ``Z`` (standardised)."""
        return apply_readout(Z, self.coef_, self.readout_basis_, self.horizon_basis_)

    def _rows(self, U, steps, k):
        """Readout rows (features, targets) of the windows cut at ``steps``
        (sequence-major)."""
        n, H = U.shape[0], self.horizon
        out, known = self.output_channels_, self.known_future_
        Z, Y = [], []
        for t in steps:
            plan = U[:, t : t + H][:, :, known] if known.size else None
            Z.append(self._features(U, t, k, plan))
            fut = U[:, t : t + H][:, :, out]
            if self.target == "delta":
                fut = fut - U[:, t - 1 : t, out]
            Y.append(fut.reshape(n, -1))
        return (np.stack(Z, axis=1).reshape(n * steps.size, -1),
                np.stack(Y, axis=1).reshape(n * steps.size, -1))

    _calibration_requirement = (
        "it needs at least two blocks of training windows (cv) to hold out; give more "
        "windows"
    )

    def _ridge_calibration(self, U, steps, blocks, row_fold):
        """Calibration from held-out forecasts of the training windows.

        Each kept window is forecast by the ridge of the blocks other than its own
        (those of the lag and alpha choice), with the chosen lags and alpha:
        ``Z_w (G - G_k + alpha I)^-1 (Z^T Y - Z_k^T Y_k)``, solved for the held-out
        windows' features (as many right-hand sides as windows, not as target columns).
        """
        rows = isinstance(blocks, ridge_rows.RowForm)
        if (blocks.n_blocks if rows else len(blocks)) < 2:
            return None
        n, H = U.shape[0], self.horizon
        out, known = self.output_channels_, self.known_future_
        keep = conformal.calibration_rows(n * steps.size, H * out.size)
        solve = ridge.RidgeChoice([None], [self.alpha_], [None]).solve
        if rows:  # the rows are the targets: held-out forecasts of the kept ones
            Z, truth = keep, blocks.Y[keep]
        else:
            seq, origin = keep // steps.size, steps[keep % steps.size]
            Z = np.empty((keep.size, self.coef_.shape[0]))
            for t in np.unique(origin):
                at = np.flatnonzero(origin == t)
                Ut = U[seq[at]]
                plan = Ut[:, t : t + H][:, :, known] if known.size else None
                Z[at] = self._features(Ut, t, self.n_lags_, plan)
            truth = U[seq[:, None], origin[:, None] + np.arange(H)][:, :, out]
            if self.target == "delta":
                truth = truth - U[seq, origin - 1][:, None, out]
        pred = held_out_readouts(Z, row_fold[keep], blocks, solve, out.size,
                                 self.horizon_basis_, self.readout_basis_)
        residuals = (truth.reshape(keep.size, -1) - pred).reshape(-1, H, out.size)
        return conformal.ConformalCalibration.from_residuals(residuals * self.scale_[out])

    def _fit_standardisation(self, S):
        """``center_`` and ``scale_`` of the training sequences ``S``: the channel means and
        deviations (1 where a deviation is at rounding level of the data)."""
        flat = S.reshape(-1, S.shape[2])
        self.center_ = flat.mean(axis=0)
        sd = flat.std(axis=0)
        self.scale_ = np.where(sd > 1e-12 * max(1.0, np.abs(self.center_).max()), sd, 1.0)

    def _standardized_primers(self, X):
        """``predict``'s primers, checked and standardised: ``(U, plan, was_2d)``, the plan
        (standardised, None without ``known_future``) split from the primers' last steps."""
        check_is_fitted(self)
        arr = check_nd_array(X, input_name="X",
                             ensure_all_finite=self.known_future is None)
        X3, was_2d = (arr[None], True) if arr.ndim == 2 else (arr, False)
        if X3.ndim != 3 or X3.shape[2] != self.n_features_in_:
            raise ValueError(
                f"X must be (n_windows, n_steps, {self.n_features_in_}) or (n_steps, "
                f"{self.n_features_in_}); got shape {arr.shape}."
            )
        plan = None
        known = self.known_future_
        if known.size:
            X3, plan = split_plan(X3, self.horizon, known, where="in predict")
            plan = (plan - self.center_[known]) / self.scale_[known]
        k = self.n_lags_
        if X3.shape[1] < k:
            raise ValueError(f"The model reads the last {k} frames; got primers of {X3.shape[1]}.")
        return (X3 - self.center_) / self.scale_, plan, was_2d

    @fill_doc
    @fill_doc
    def predict(self, X):
        """Forecast ``horizon`` steps after each primer.

        %(lagged_predict_sections)s
        """
        U, plan, was_2d = self._standardized_primers(X)
        k, out = self.n_lags_, self.output_channels_
        # a few windows: one product too small to share, which on every BLAS thread
        # waits for the busiest core (8-12 ms instead of 0.1 with other jobs running)
        with limit_blas_threads(1 if U.shape[0] <= _FEW_WINDOWS else None):
            pred = self._readout(self._features(U, U.shape[1], k, plan)).reshape(
                U.shape[0], self.horizon, out.size
            )
        if self.target == "delta":
            pred += U[:, -1:, out]
        pred = pred * self.scale_[out] + self.center_[out]
        return pred[0] if was_2d else pred


class LagStream:
    """The stream of a fitted :class:`LaggedRidgeForecaster` (or NVAR forecaster).

    Parameters
    ----------
    estimator : LaggedRidgeForecaster
        The fitted forecaster.
    intervals : object or None
        Its stream intervals (made by ``stream()``).

    Attributes
    ----------
    n_seen : int
        Frames since the last :meth:`reset`.
    horizon : int
        Steps of each forecast.
    """

    def __init__(self, estimator, intervals=None):
        self._est = estimator
        self._intervals = intervals
        self.horizon = int(estimator.horizon)
        self._k = int(estimator.n_lags_)
        self._C = int(estimator.n_features_in_)
        self._out = estimator.output_channels_
        self.coverage = None if intervals is None else intervals.coverage
        self.reset()

    def reset(self):
        """Forget every frame (zeros before the next ones)."""
        self._frames = np.zeros((1, self._k, self._C))
        self.n_seen = 0
        if self._intervals is not None:
            self._intervals.reset()

    def update(self, frame, *, return_interval=False):
        """Advance by one frame; return the forecast from there (and its interval).

        Parameters
        ----------
        frame : array-like of shape (n_channels,)
            The newest frame.
        return_interval : bool, default=False
            Also return the interval at the stream's coverage.

        Returns
        -------
        forecast : ndarray of shape (horizon, n_outputs)
            The forecast from this frame on, in the input's units.
        interval : ndarray of shape (horizon, n_outputs, 2)
            Lower and upper bounds (only with ``return_interval=True``).
        """
        est = self._est
        u = np.asarray(frame, dtype=np.float64)
        if u.shape != (self._C,) or not np.all(np.isfinite(u)):
            raise ValueError(
                f"frame must be a finite array of shape ({self._C},); got shape {u.shape}."
            )
        if return_interval and self._intervals is None:
            raise ValueError(
                "This stream has no interval calibration: the forecaster has none "
                f"({est._calibration_requirement})."
            )
        self._frames[0, :-1] = self._frames[0, 1:]
        self._frames[0, -1] = (u - est.center_) / est.scale_
        self.n_seen += 1
        forecast = self._forecast()
        intervals = self._intervals
        if intervals is None:
            return forecast
        measured = u[self._out] if intervals.adaptation_rate > 0 else None
        interval = intervals.step(measured, forecast, self.n_seen > intervals.n_warmup,
                                  return_interval)
        return (forecast, interval) if return_interval else forecast

    def _forecast(self):
        """The forecast from the kept frames, in the input's units: the direct readout
        of their features (a recursive NVAR's stream: the rollout)."""
        est, out = self._est, self._out
        with limit_blas_threads(1):
            z = est._features(self._frames, self._k, self._k, None)
            pred = est._readout(z).reshape(self.horizon, out.size)
        if est.target == "delta":
            pred += self._frames[0, -1, out]
        return pred * est.scale_[out] + est.center_[out]


class LinearExtrapolationForecaster(_UnfittedForecasterMixin, BaseEstimator):
    """Extrapolate the straight line through the end of each primer.

    The line is the least-squares fit, per channel, to the last ``window_steps + 1``
    samples of the primer (``window_steps=1``: the slope between the last two samples,
    the paper's "10 ms" predictor at 100 Hz; ``window_steps=300``: its "3000 ms" one).
    Nothing is learnt from data: the two coefficients per channel are computed at
    prediction time, so ``n_weights_`` is 2.

    Parameters
    ----------
    window_steps : int, default=1
        Span of the fitted line, in steps.
    horizon : int, default=300
        Steps to forecast.

    Attributes
    ----------
    n_features_in_ : int
        Number of channels.
    n_weights_ : int
        Coefficients per channel (2).
    calibration_ : object or None
        Interval calibration (see :class:`RepeatLastForecaster`).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.baselines import LinearExtrapolationForecaster
    >>> ramp = np.arange(10.0).reshape(1, 10, 1)
    >>> LinearExtrapolationForecaster(horizon=3).fit(ramp).predict(ramp).ravel()
    array([10., 11., 12.])
    """

    _n_weights = 2

    _parameter_constraints: dict = {
        **_ForecasterMixin._parameter_constraints,
        "window_steps": [Interval(Integral, 1, None, closed="left")],
    }

    def __init__(self, window_steps=1, *, horizon=300):
        self.window_steps = window_steps
        self.horizon = horizon

    @property
    def _min_primer(self):
        return self.window_steps + 1

    def _forecast(self, X3):
        k = self.window_steps + 1
        if X3.shape[1] < k:
            raise ValueError(
                f"window_steps={self.window_steps} needs primers of at least {k} steps; got "
                f"{X3.shape[1]}."
            )
        tail = X3[:, -k:]
        t = np.arange(k) - (k - 1) / 2.0
        slope = np.einsum("t,ntc->nc", t, tail) / np.sum(t**2)
        level_end = tail.mean(axis=1) + slope * (k - 1) / 2.0
        steps = np.arange(1, self.horizon + 1)[None, :, None]
        return level_end[:, None, :] + slope[:, None, :] * steps


@fill_doc
class MLPForecaster(_ForecasterMixin, BaseEstimator):
    """A multilayer perceptron mapping the whole primer to the whole future in one shot.

    The paper's MLP design: the standardised primer, flattened, is the input, and the
    flattened future the output of a :class:`sklearn.neural_network.MLPRegressor`.

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, default=(30,)
        Hidden units per layer.
    horizon : int, default=300
        Steps to forecast; the futures given to ``fit`` must have this length.
    activation : {"tanh", "relu", "logistic", "identity"}, default="tanh"
        Activation of the hidden units.
    alpha : float, default=1e-4
        L2 penalty.
    learning_rate_init : float, default=1e-3
        Initial step size of the Adam solver.
    max_iter : int, default=200
        Epochs of the Adam solver.
    random_state : int, RandomState instance or None, default=None
        Seed of the network's initial weights and of the solver's shuffling.
    %(clone_calibration_cv)s

    Attributes
    ----------
    mlp_ : MLPRegressor
        The fitted network.
    center_, scale_ : ndarray of shape (n_features_in_,)
        Channel standardisation.
    n_features_in_ : int
    n_weights_ : int
        Weights and biases of the network.
    calibration_ : object or None
        Interval calibration (held-out error scale per step and channel, quantiles of
        the normalised errors per block of lead times); None with ``cv=None``.
    """

    _requires_y = True

    _parameter_constraints: dict = {
        **_ForecasterMixin._parameter_constraints,
        "hidden_layer_sizes": ["array-like"],
        "activation": [str],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "learning_rate_init": [Interval(Real, 0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
        "cv": [None, Interval(Integral, 2, None, closed="left")],
    }

    def __init__(
        self,
        hidden_layer_sizes=(30,),
        *,
        horizon=300,
        activation="tanh",
        alpha=1e-4,
        learning_rate_init=1e-3,
        max_iter=200,
        random_state=None,
        cv=None,
    ):
        self.hidden_layer_sizes = hidden_layer_sizes
        self.horizon = horizon
        self.activation = activation
        self.alpha = alpha
        self.learning_rate_init = learning_rate_init
        self.max_iter = max_iter
        self.random_state = random_state
        self.cv = cv

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit on primers ``X`` and their futures ``y`` of ``horizon`` steps (required).

        Parameters
        ----------
        X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
            Primers.
        y : array-like of shape (n_windows, n_future, n_channels), default=None
            Futures that follow the primers (required, ``horizon`` steps).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.neural_network import MLPRegressor

        X3, Y3, _ = self._check_fit_windows(X, y)
        if Y3.shape[1] != self.horizon:
            raise ValueError(
                f"The futures have {Y3.shape[1]} steps but horizon={self.horizon}: the MLP "
                "emits the whole future at once, so they must match."
            )
        C = X3.shape[2]
        self._set_scaling(np.concatenate([X3, Y3], axis=1))
        n = X3.shape[0]
        Xf = ((X3 - self.center_) / self.scale_).reshape(n, -1)
        Yf = ((Y3 - self.center_) / self.scale_).reshape(n, -1)
        self.mlp_ = MLPRegressor(
            hidden_layer_sizes=tuple(self.hidden_layer_sizes),
            activation=self.activation,
            alpha=self.alpha,
            learning_rate_init=self.learning_rate_init,
            max_iter=self.max_iter,
            random_state=check_random_state(self.random_state),
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.mlp_.fit(Xf, Yf)
        self.n_features_in_ = C
        self.n_primer_ = X3.shape[1]
        self.n_weights_ = int(sum(w.size for w in self.mlp_.coefs_)
                              + sum(b.size for b in self.mlp_.intercepts_))
        self.calibration_ = (self._refit_calibration(X3, Y3) if conformal.calibrating()
                             else None)
        return self

    _calibration_requirement = (
        "it calibrates by refitting on cv blocks of windows; set cv (an int)"
    )

    def _forecast(self, X3):
        if X3.shape[1] != self.n_primer_:
            raise ValueError(
                f"The MLP was fitted on primers of {self.n_primer_} steps; got {X3.shape[1]}."
            )
        n = X3.shape[0]
        Xf = ((X3 - self.center_) / self.scale_).reshape(n, -1)
        return self.mlp_.predict(Xf).reshape(n, self.horizon, -1) * self.scale_ + self.center_


def _sigmoid(v):
    return 0.5 * (1.0 + np.tanh(0.5 * v))


@fill_doc
class LSTMForecaster(_ForecasterMixin, BaseEstimator):
    """An LSTM run sequentially like the ESN: one-step-ahead training, open-loop rollout.

    Trained with PyTorch (optional dependency, CPU) by teacher forcing on each window
    (primer followed by its future); :meth:`predict` primes the cell on the primer and
    feeds each prediction back as the next input. The fitted weights are kept as NumPy
    arrays and prediction runs in NumPy, so a fitted model needs no PyTorch.

    Parameters
    ----------
    n_units : int, default=30
        LSTM hidden units.
    horizon : int, default=300
        Steps to forecast.
    n_epochs : int, default=30
        Passes over the training windows.
    batch_size : int, default=64
        Windows per gradient step.
    learning_rate : float, default=1e-2
        Adam step size.
    n_warmup : int, default=10
        Steps of each window not scored in the loss (the state starts at zero).
    random_state : int, RandomState instance or None, default=None
        Seed of the initial weights and of the batch order (PyTorch's global generator is
        forked and restored, not reseeded).
    %(clone_calibration_cv)s

    Attributes
    ----------
    weights_ : dict of ndarray
        ``W_ih`` (4U, C), ``W_hh`` (4U, U), ``b`` (4U,), ``W_out`` (C, U), ``b_out`` (C,),
        gates in PyTorch order (input, forget, cell, output).
    center_, scale_ : ndarray of shape (n_features_in_,)
    n_features_in_ : int
    n_weights_ : int
        Trainable parameters (PyTorch counts two bias vectors per layer).
    loss_curve_ : list of float
        Mean training loss per epoch.
    calibration_ : object or None
        Interval calibration (see :class:`MLPForecaster`); None with ``cv=None`` or
        without futures ``y``.
    """

    _parameter_constraints: dict = {
        **_ForecasterMixin._parameter_constraints,
        "n_units": [Interval(Integral, 1, None, closed="left")],
        "n_epochs": [Interval(Integral, 1, None, closed="left")],
        "batch_size": [Interval(Integral, 1, None, closed="left")],
        "learning_rate": [Interval(Real, 0, None, closed="neither")],
        "n_warmup": [Interval(Integral, 0, None, closed="left")],
        "random_state": ["random_state"],
        "cv": [None, Interval(Integral, 2, None, closed="left")],
    }

    def __init__(
        self,
        n_units=30,
        *,
        horizon=300,
        n_epochs=30,
        batch_size=64,
        learning_rate=1e-2,
        n_warmup=10,
        random_state=None,
        cv=None,
    ):
        self.n_units = n_units
        self.horizon = horizon
        self.n_epochs = n_epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.n_warmup = n_warmup
        self.random_state = random_state
        self.cv = cv

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit one-step-ahead on each primer (followed by its future when ``y`` is given).

        Parameters
        ----------
        X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
            Primers.
        y : array-like of shape (n_windows, n_future, n_channels), default=None
            Futures that follow the primers.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        X3, Y3, _ = self._check_fit_windows(X, y)
        S = X3 if Y3 is None else np.concatenate([X3, Y3], axis=1)
        if S.shape[1] - 1 <= self.n_warmup:
            raise ValueError(
                f"n_warmup={self.n_warmup} must be smaller than the {S.shape[1] - 1} training "
                "steps of each window."
            )
        torch = import_optional_dependency("torch", purpose="LSTMForecaster.fit")
        C = S.shape[2]
        self._set_scaling(S)
        Z = ((S - self.center_) / self.scale_).astype(np.float32)
        rng = check_random_state(self.random_state)
        seed = int(rng.randint(np.iinfo(np.int32).max))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            lstm = torch.nn.LSTM(C, self.n_units, batch_first=True)
            head = torch.nn.Linear(self.n_units, C)
            params = list(lstm.parameters()) + list(head.parameters())
            opt = torch.optim.Adam(params, lr=self.learning_rate)
            inputs = torch.from_numpy(Z[:, :-1])
            targets = torch.from_numpy(Z[:, 1:])
            w = self.n_warmup
            self.loss_curve_ = []
            for _ in range(self.n_epochs):
                order = rng.permutation(Z.shape[0])
                total = 0.0
                for start in range(0, len(order), self.batch_size):
                    idx = torch.from_numpy(order[start : start + self.batch_size])
                    out, _ = lstm(inputs[idx])
                    loss = torch.mean((head(out)[:, w:] - targets[idx][:, w:]) ** 2)
                    opt.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(params, 1.0)
                    opt.step()
                    total += float(loss.detach()) * len(idx)
                self.loss_curve_.append(total / Z.shape[0])
        to_np = lambda t: t.detach().numpy().astype(np.float64).copy()  # noqa: E731
        self.weights_ = {
            "W_ih": to_np(lstm.weight_ih_l0),
            "W_hh": to_np(lstm.weight_hh_l0),
            "b": to_np(lstm.bias_ih_l0) + to_np(lstm.bias_hh_l0),
            "W_out": to_np(head.weight),
            "b_out": to_np(head.bias),
        }
        self.n_features_in_ = C
        self.n_weights_ = int(sum(p.numel() for p in params))
        self.calibration_ = (self._refit_calibration(X3, Y3) if conformal.calibrating()
                             else None)
        return self

    _calibration_requirement = (
        "it calibrates by refitting on cv blocks of windows with their futures y; set cv "
        "(an int) and give y"
    )

    def _cell(self, u, h, c):
        wt = self.weights_
        U = self.n_units
        g = u @ wt["W_ih"].T + h @ wt["W_hh"].T + wt["b"]
        i, f, z, o = _sigmoid(g[:, :U]), _sigmoid(g[:, U : 2 * U]), np.tanh(g[:, 2 * U : 3 * U]), _sigmoid(g[:, 3 * U :])
        c = f * c + i * z
        h = o * np.tanh(c)
        return h, c

    def _forecast(self, X3):
        # prime the cell on each primer, then feed each prediction back as the next input
        Z = (X3 - self.center_) / self.scale_
        n = Z.shape[0]
        h = np.zeros((n, self.n_units))
        c = np.zeros((n, self.n_units))
        for t in range(Z.shape[1]):
            h, c = self._cell(Z[:, t], h, c)
        wt = self.weights_
        out = np.empty((n, self.horizon, self.n_features_in_))
        for k in range(self.horizon):
            y = h @ wt["W_out"].T + wt["b_out"]
            out[:, k] = y
            if k + 1 < self.horizon:
                h, c = self._cell(y, h, c)
        return out * self.scale_ + self.center_
