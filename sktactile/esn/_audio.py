"""AudioESNForecaster: an echo state network over Mel frames, one-shot tactile forecast."""

from numbers import Integral, Real

import numpy as np
from sklearn.utils import check_array
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.esn._base import (
    READOUT_CONSTRAINTS,
    SequenceRegressorMixin,
    _BaseESN,
    _RidgeChoice,
)
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows
from sktactile.utils._conformal import IntervalForecasterMixin
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._sklearn_compat import Interval, _fit_context
from sktactile.utils._tags import set_sequence_tags
from sktactile.utils._validation import check_3d_input


@fill_doc
class AudioESNForecaster(IntervalForecasterMixin, SequenceRegressorMixin, _BaseESN):
    """Echo state network over Mel-spectrogram frames forecasting tactile steps in one shot.

    The Mel frames of each window (e.g. 1.5 s of audio in 0.1 s windows, 32 bands, from
    :class:`~sktactile.preprocessing.MelSpectrogram`) are fed through a leaky-integrator
    reservoir in order, starting from a zero state. A ridge readout on the final state
    (and on the last ``n_readout_frames`` frames) predicts the next ``horizon`` tactile
    steps at once (the paper's audio model, Section III-D: 10 steps from 1.5 s of audio).

    Read more in the :ref:`User Guide <esn>`.

    Parameters
    ----------
    %(n_reservoir_spectral_radius)s

    input_scaling : float or array-like, default=1.0
        Scale of the uniform input weights: one value, one value per Mel band, or one
        value per group of bands (``g`` values split the bands into ``g`` contiguous equal
        groups: 4 values for 32 bands scale bands 1-8, 9-16, 17-24 and 25-32, as in the
        paper's Table II).

    %(bias_scaling)s

    leak_rate : float, default=1.0
        Leaking rate in ``(0, 1]``.

    %(connectivity)s

    alpha : float or "auto", default="auto"
        Ridge regularisation of the readout (the bias is not penalised); ``"auto"``
        chooses it from ``alphas`` by the held-out error over ``cv`` contiguous blocks of
        windows, as :class:`~sktactile.esn.ESNRegressor` does (stored in ``alpha_``).

    %(alphas)s

    cv : int, default=5
        Number of contiguous blocks of training windows held out in turn by
        ``alpha="auto"``, ``readout_rank="auto"`` and the calibration of
        :meth:`predict_interval` (with ``fit``'s ``groups``: the most folds of whole
        groups).

    horizon : int, default=10
        Tactile steps forecast at once, used when ``y`` is 3-D (a future).

    n_readout_frames : int, default=1
        Number of final Mel frames fed to the readout beside the final reservoir state
        (skip connections); 0: the state only. Windows shorter than this use all their
        frames.

    channels : array-like of int, default=None
        Indices along the last axis of a 3-D ``y`` of the tactile channels to predict
        (e.g. ``(0, 1, 2)``, the palm's CoP x, CoP y and force among the 39 sectioner
        channels); None: every channel of ``y``.

    readout_rank : int, "auto" or None, default=128
        Rank of the readout, factored as :class:`~sktactile.esn.ESNRegressor`'s direct
        readout: for a 3-D ``y``, the ``horizon * n_channels`` target columns projected
        on ``horizon_rank`` shapes over the steps, then the coordinates reduced to
        ``readout_rank`` components (``readout_``, ``readout_basis_``,
        ``horizon_basis_``), where that saves weights; ``"auto"`` chooses the pair from
        the grids by the held-out error of ``alpha="auto"``'s blocks (the fewest weights
        within 0.1 % of the least error); None: no reduction. With the paper's 10 steps
        and the defaults nothing is reduced: the readout is small already.

    %(readout_ranks)s

    horizon_rank : int, "auto" or None, default=16
        Shapes over the ``horizon`` steps of a 3-D ``y`` (see ``readout_rank``); None
        or ``horizon`` or more: no projection. Unused for 1-D and 2-D ``y``.

    %(horizon_ranks)s

    readout_dtype : {"float64", "float32"} or numpy type, default="float64"
        The precision of the readout's weights (``readout_``, ``readout_basis_``) and
        of its product in ``predict`` and in each stream update; the readout is solved
        in float64 either way. ``"float32"`` halves the readout's bytes, speeds its
        product up and moves the forecasts by a few 1e-6 of the channels' training
        standard deviations at most (on the main job's windows: 3e-6, median 1e-7).

    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier windows at each :meth:`partial_fit` call (data ``j`` calls
        old weigh ``forgetting_factor ** j``: a weighted batch ridge). :meth:`fit`
        ignores it.

    standardize : bool, default=True
        Centre and scale each Mel band with its training mean and standard deviation
        before it enters the reservoir (dB values are far from the unit range).

    random_state : int, RandomState instance or None, default=None
        Seed of the reservoir weights.

    Attributes
    ----------
    W_in_ : ndarray of shape (n_reservoir, n_features_in_)
        Input weights (scaled per band).

    W_ : ndarray of shape (n_reservoir, n_reservoir)
        Recurrent weights.

    %(bias_)s

    %(leak_rates_)s

    readout_ : ndarray of shape (1 + n_reservoir + n_readout_frames_ * n_features_in_, readout_rank_)
        Ridge readout; rows are the bias, the final state and the last frames (oldest
        first); columns are its components (``features @ readout_ @ readout_basis_``
        are the coordinates, expanded over ``horizon_basis_``) or, without reduction,
        the coordinates themselves (the flattened targets, ``horizon * n_channels``
        step-major for a 3-D ``y``, without projection).

    readout_basis_ : ndarray of shape (readout_rank_, n_coordinates) or None
        The readout's components in the coordinates of the targets (orthonormal rows);
        None without reduction.

    horizon_basis_ : ndarray of shape (horizon, horizon_rank_) or None
        Shapes over the steps of a 3-D ``y``'s targets (orthonormal columns); None
        without projection.

    readout_rank_ : int
        Rank of the readout (the number of coordinates or features, whichever is
        smaller, without reduction).

    horizon_rank_ : int
        Shapes over the steps (``horizon`` without projection; 1 for 1-D and 2-D
        ``y``).

    readout_rank_errors_ : ndarray of shape (n_horizon_ranks, n_ranks)
        Held-out squared error of each pair of the grids; only with
        ``readout_rank="auto"`` or ``horizon_rank="auto"``.

    n_weights_ : int
        Readout weights fitted to the data.

    nbytes_ : int
        Bytes of the fitted arrays: about the size of the pickled model.

    center_, scale_ : ndarray of shape (n_features_in_,)
        Band means and scales (zeros and ones with ``standardize=False``).

    n_readout_frames_ : int
        Frames fed to the readout (``min(n_readout_frames, n_frames)``).

    n_frames_in_ : int
        Frames per window seen in ``fit``.

    channels_ : ndarray of int or None
        Channels of ``y`` predicted (3-D ``y``); None for 1-D/2-D ``y``.

    n_features_in_ : int
        Number of Mel bands.

    feature_names_in_ : ndarray of shape (n_features_in_,)
        Band names, when fitted on a 2-D DataFrame.

    calibration_ : object or None
        The interval calibration of :meth:`predict_interval`, from the held-out
        forecasts of the training windows by the readouts of the other ``cv`` blocks (or
        groups), summarised (error scale per output, quantiles of the normalised errors
        per block of steps); None where fewer than two blocks could be held out.

    See Also
    --------
    sktactile.esn.ESNRegressor : The tactile ESN (open-loop forecaster).
    sktactile.fusion.WeightedFusion : Blends this forecast into the tactile rollout.
    sktactile.preprocessing.MelSpectrogram : Raw audio to Mel frames.

    Notes
    -----
    Shapes. ``X`` is 3-D ``(n_windows, n_frames, n_mels)``: each window a sequence of
    frames. A 2-D ``X`` ``(n_windows, n_mels)`` is read as windows of a single frame, so
    the windows stay the samples and scikit-learn's common checks apply as to any
    regressor. The shape of ``y`` sets the output: a 3-D ``y`` ``(n_windows, n_future,
    n_channels)`` is the tactile future after each window, of which the first
    ``horizon`` steps (``n_future >= horizon``) of the ``channels`` are learnt, and
    :meth:`predict` returns ``(n_windows, horizon, n_selected_channels)``; a 1-D or 2-D
    ``y`` ``(n_windows[, n_targets])`` holds per-window targets, returned with the same
    shape. Every window in one call must have the ``n_frames_in_`` frames seen in fit.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import AudioESNForecaster
    >>> rng = np.random.RandomState(0)
    >>> loudness = rng.uniform(-1, 1, size=200)        # hidden cause, heard and felt
    >>> frames = loudness[:, None, None] + 0.05 * rng.randn(200, 15, 8)  # 15 frames, 8 bands
    >>> future = loudness[:, None, None] * np.linspace(1, 2, 10)[None, :, None]  # 10 steps
    >>> future = np.repeat(future, 3, axis=2)          # 3 tactile channels
    >>> model = AudioESNForecaster(n_reservoir=50, horizon=10, random_state=0)
    >>> model.fit(frames[:150], future[:150]).predict(frames[150:]).shape
    (50, 10, 3)
    >>> bool(model.score(frames[150:], future[150:]) > 0.9)
    True
    """

    _parameter_constraints: dict = {
        **_BaseESN._parameter_constraints,
        "horizon": [Interval(Integral, 1, None, closed="left")],
        "n_readout_frames": [Interval(Integral, 0, None, closed="left")],
        "channels": [None, "array-like"],
        **READOUT_CONSTRAINTS,
        "forgetting_factor": [Interval(Real, 0, 1, closed="right")],
    }

    def __init__(
        self,
        n_reservoir=100,
        *,
        spectral_radius=0.9,
        input_scaling=1.0,
        bias_scaling=1.0,
        leak_rate=1.0,
        connectivity=0.1,
        alpha="auto",
        alphas=None,
        cv=5,
        horizon=10,
        n_readout_frames=1,
        channels=None,
        readout_rank=128,
        readout_ranks=None,
        horizon_rank=16,
        horizon_ranks=None,
        readout_dtype="float64",
        forgetting_factor=1.0,
        standardize=True,
        random_state=None,
    ):
        self.n_reservoir = n_reservoir
        self.spectral_radius = spectral_radius
        self.input_scaling = input_scaling
        self.bias_scaling = bias_scaling
        self.leak_rate = leak_rate
        self.connectivity = connectivity
        self.alpha = alpha
        self.alphas = alphas
        self.cv = cv
        self.horizon = horizon
        self.n_readout_frames = n_readout_frames
        self.channels = channels
        self.readout_rank = readout_rank
        self.readout_ranks = readout_ranks
        self.horizon_rank = horizon_rank
        self.horizon_ranks = horizon_ranks
        self.readout_dtype = readout_dtype
        self.forgetting_factor = forgetting_factor
        self.standardize = standardize
        self.random_state = random_state

    def __sklearn_tags__(self):
        return set_sequence_tags(super().__sklearn_tags__(), target_required=True)

    def _chooses_from_data(self):
        return isinstance(self.alpha, str) or self._chooses_readout_factors()

    # ------------------------------------------------------------------ validation
    def _validate_X(self, X, *, reset):
        """Validate Mel frames; return a 3-D float array (n_windows, n_frames, n_mels)."""
        ndim = getattr(X if hasattr(X, "ndim") else np.asarray(X), "ndim", 2)
        if ndim == 3:
            X3 = check_3d_input(
                self, X, reset=reset,
                empty_message="Mel frame sequences need at least one frame and one band",
                features_note=" (Mel bands)",
            )
        elif ndim > 3:
            raise ValueError(
                f"X must be 3-D Mel frames (n_windows, n_frames, n_mels) or 2-D "
                f"(n_windows, n_mels) single frames; got {ndim} dimensions."
            )
        else:
            X3 = validate_data(self, X, reset=reset, dtype=np.float64)[:, None, :]
        if reset:
            self.n_frames_in_ = X3.shape[1]
        elif X3.shape[1] != self.n_frames_in_:
            raise ValueError(
                f"X has {X3.shape[1]} Mel frames per window, but {type(self).__name__} was "
                f"fitted on {self.n_frames_in_}; the readout needs windows of the same "
                "length (same clip length and Mel window/overlap)."
            )
        return X3

    def _validate_y(self, y, n):
        if y is None:
            raise ValueError(
                f"{type(self).__name__} requires y to be passed, but the target y is None: "
                "give the tactile future after each window (n_windows, n_future, "
                "n_channels) or per-window targets."
            )
        y_arr = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        if y_arr.ndim == 0 or y_arr.ndim > 3 or y_arr.shape[0] != n:
            raise ValueError(
                f"y must have one entry per window of X ({n}): shape ({n},), ({n}, "
                f"n_targets) or ({n}, n_future, n_channels); got {y_arr.shape}."
            )
        if y_arr.ndim < 3:
            if self.channels is not None:
                raise ValueError(
                    "channels selects tactile channels of a 3-D y (n_windows, n_future, "
                    f"n_channels); got a {y_arr.ndim}-D y of shape {y_arr.shape}."
                )
            return y_arr.reshape(n, -1), None, y_arr.shape[1:]
        if y_arr.shape[1] < self.horizon:
            raise ValueError(
                f"y holds {y_arr.shape[1]} future steps per window, fewer than "
                f"horizon={self.horizon}."
            )
        C = y_arr.shape[2]
        if self.channels is None:
            channels = np.arange(C)
        else:
            channels = np.asarray(self.channels)
            if (
                channels.ndim != 1
                or channels.size == 0
                or not np.issubdtype(channels.dtype, np.integer)
                or channels.min() < 0
                or channels.max() >= C
                or np.unique(channels).size != channels.size
            ):
                raise ValueError(
                    f"channels must be distinct integer indices in [0, {C}) of the "
                    f"{C} channels of y; got {self.channels!r}."
                )
        Y = y_arr[:, : self.horizon][:, :, channels]
        return Y.reshape(n, -1), channels, (self.horizon, channels.size)

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, groups=None):
        """Fit the readout on the final reservoir states of the Mel frame sequences.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_frames, n_mels) or (n_windows, n_mels)
            Mel frames of each window (a 2-D ``X``: one frame per window).

        y : array-like of shape (n_windows,), (n_windows, n_targets) or \
                (n_windows, n_future, n_channels)
            Targets; a 3-D ``y`` is the tactile future after each window (the first
            ``horizon`` steps of the ``channels`` are learnt).

        groups : array-like of shape (n_windows,), default=None
            Group of each window (its trial): whole groups are held out (as in
            :meth:`ESNRegressor.fit`) instead of ``cv`` contiguous blocks, by
            ``alpha="auto"`` and by the calibration of :meth:`predict_interval`.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        return ridge.fit_keeping_sums(self, X, y, groups)

    def _fit(self, X, y, groups, keep_sums=False):
        X3 = self._validate_X(X, reset=True)
        n, T, B = X3.shape
        Y, channels, out_shape = self._validate_y(y, n)
        folds = self._group_folds(groups, n, always=True)
        self._draw_reservoir(B, self._rng())
        self._fit_standardizer(X3.reshape(-1, B))
        self.n_readout_frames_ = min(self.n_readout_frames, T)
        Z = self._features(X3)
        # `cv` blocks even with a numeric alpha: the held-out forecasts of the intervals;
        # without groups, contiguous blocks purged of the neighbours whose futures
        # overlap a held-out window's (windows cut from one recording at a stride
        # shorter than the horizon)
        width = 0
        if folds is None and len(out_shape) == 2:
            width = ridge.purge_width(Y.reshape((n,) + tuple(out_shape)))
        held = ridge.HeldOutRows(n, self.cv, folds, width)
        if self._chooses_from_data():
            held.warn(stacklevel=5)
        fold = held.fold
        # fewer windows than features: the readout from the rows, else from their Gram
        # sums; the same numbers
        from_rows = ridge_rows.use_rows(n, Z.shape[1], Y.shape[1], held.n_blocks)
        blocks = held.blocks_of(Z, Y, from_rows)
        solve, _ = self._choose_ridge(blocks, "training windows")
        readout = None if from_rows else solve(sum(b[0] for b in blocks),
                                               sum(b[1] for b in blocks))
        n_channels = out_shape[-1] if len(out_shape) == 2 else Y.shape[1]
        self.readout_, self.readout_basis_, self.horizon_basis_ = self._fit_factored_readout(
            blocks, solve, readout, "training windows", n_channels)
        self.channels_ = channels
        self._out_shape = tuple(int(s) for s in out_shape)
        self.calibration_ = None
        if held.n_blocks >= 2 and conformal.calibrating():
            rows = np.arange(n) if from_rows else Z
            pred = self._held_out_readouts(rows, fold, blocks, solve, n_channels)
            self.calibration_ = conformal.ConformalCalibration.from_residuals(
                (Y - pred).reshape((n,) + self._out_shape))
        if keep_sums:
            Yc = self._targets_on_basis(Y, n_channels)
            if from_rows:
                coords = ridge.KeptRows(Z, Yc, fold)
            else:  # each block's Gram matrix, its targets on the basis
                coords = []
                for k, b in enumerate(blocks):
                    z, yc = Z[fold == k], Yc[fold == k]
                    coords.append((b[0], z.T @ yc, np.einsum("ij,ij->j", yc, yc)))
            self._online = ridge.OnlineSums(coords, self.cv, groups, folds)
        self._set_size()
        return self

    def _n_target_channels(self, n_columns):
        """Channels of the ``n_columns`` target columns: those of a 3-D ``y``, or each
        per-window target a channel of its own."""
        return self._out_shape[-1] if len(self._out_shape) == 2 else n_columns

    @_fit_context(prefer_skip_nested_validation=True)
    @fill_doc
    def partial_fit(self, X, y, groups=None):
        """Fit the readout on one more part of the training windows.

        The first call fits as :meth:`fit` does (drawing the reservoir, setting the
        standardisation, the horizon basis and the ranks) and keeps the readout's sums
        per held-out block; each later call adds its windows' sums (the earlier ones
        weighed by ``forgetting_factor``), chooses ``alpha`` again (``alpha="auto"``)
        from all the held-out sums when the call has ``groups`` (without, the fitted alpha
        stays: windows cut from one recording overlap), and solves the readout again (reduced to the first
        call's ``readout_rank_``). With ``standardize=False`` (or parts that share the
        first call's scaling) and no horizon basis (``horizon_rank >= horizon`` or None,
        as by default), it equals :meth:`fit` on all the parts at once for a numeric
        ``alpha``. A later call's windows are held out as one block (each call in turn,
        or each of its ``groups``); the interval calibration is the first call's.

        %(partial_fit_after_fit)s

        Parameters
        ----------
        X : array-like of shape (n_windows, n_frames, n_mels) or (n_windows, n_mels)
            Mel frames of each window, as in :meth:`fit`.
        y : array-like
            Targets, as in :meth:`fit` (the fitted shape per window).
        %(partial_fit_groups)s
        """
        if ridge.is_first_partial_fit(self, "readout_"):
            return ridge.fit_keeping_sums(self, X, y, groups)
        check_is_fitted(self)
        X3 = self._validate_X(X, reset=False)
        n = X3.shape[0]
        Y, channels, out_shape = self._validate_y(y, n)
        if tuple(out_shape) != self._out_shape or (
                channels is not None and not np.array_equal(channels, self.channels_)):
            raise ValueError(
                f"y holds targets of shape {tuple(out_shape)} per window; the model "
                f"was fitted on {self._out_shape}."
            )
        if groups is not None:
            ridge.group_folds(groups, n, self.cv)  # the label check
        Z = self._features(X3)
        Yc = self._targets_on_basis(Y, self._n_target_channels(Y.shape[1]))
        online = self._online
        k = online.call_blocks(n, groups)
        sums = ridge.BlockSums(n, 1, k)
        sums.add(Z, Yc)
        online.add_call(sums.by_block(), self.forgetting_factor)
        online.rechoose = groups is not None
        self._solve_online()
        self.online_nbytes_ = self._online.nbytes
        return self

    def _solve_online(self):
        blocks = self._online.sums()
        if isinstance(self.alpha, str) and not self._online.rechoose:
            solve = _RidgeChoice([None], [float(self.alpha_)], [None]).solve
        else:
            solve, _ = self._choose_ridge(blocks, "training windows")
        readout = solve(sum(b[0] for b in blocks), sum(b[1] for b in blocks))
        n_channels = self._n_target_channels(readout.shape[1])
        self._set_online_readout(blocks, solve, readout, n_channels)
        self._set_size()

    _calibration_requirement = (
        "fit holds out at least two blocks of training windows (cv, or two groups); give "
        "more windows"
    )

    def _features(self, X3):
        """Readout features [1, final state, last frames] of standardized windows."""
        U = self._standardize(X3)
        n, T, B = U.shape
        x = self._final_states(U)
        k = self.n_readout_frames_
        Z = np.empty((n, 1 + x.shape[1] + k * B))
        Z[:, 0] = 1.0
        Z[:, 1 : 1 + x.shape[1]] = x
        if k:
            Z[:, 1 + x.shape[1] :] = U[:, T - k :].reshape(n, k * B)
        return Z

    # ------------------------------------------------------------------ predict
    def predict(self, X):
        """Forecast the tactile steps (or targets) after each window of Mel frames.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_frames_in_, n_mels) or (n_windows, n_mels)
            Mel frames.

        Returns
        -------
        y_pred : ndarray
            ``(n_windows, horizon, n_selected_channels)`` when fitted on a 3-D ``y``;
            otherwise shaped like the ``y`` of fit for these windows.
        """
        check_is_fitted(self)
        X3 = self._validate_X(X, reset=False)
        Yp = self._apply_readout(self._features(X3))
        return Yp.reshape((X3.shape[0],) + self._out_shape)

    def stream(self, *, coverage=0.9):
        """Return a real-time driver: ``update(frames)`` -> the forecast of that clip.

        The audio ESN reads a whole clip's Mel frames (its reservoir runs over them from
        the zero state), so each update forecasts from the frames it is given: with a
        :class:`sktactile.pipeline.Pipeline` ``MelSpectrogram -> AudioESNForecaster``,
        the Mel step's stream hands it the frames of the last clip after each batch of
        audio samples (one new Mel frame computed per update), a live audio forecast.

        Parameters
        ----------
        coverage : float, default=0.9
            Coverage of the intervals ``update(frames, return_interval=True)`` returns
            (those of :meth:`predict_interval`).

        Returns
        -------
        stream : AudioStream
            ``update(frames) -> (horizon, n_channels)`` (the shape of one window's
            :meth:`predict`), ``reset()``.
        """
        check_is_fitted(self)
        return AudioStream(self, coverage)

    def _score_select(self, y_true, y_pred):
        """The first ``horizon`` steps of the ``channels`` of a 3-D ``y`` (or ``y`` itself)."""
        if y_pred.ndim == 3 and y_true.ndim == 3:
            channels = self.channels_ if self.channels_ is not None else slice(None)
            y_true = y_true[:, : self.horizon][:, :, channels]
        return y_true


class AudioStream:
    """The stream of a fitted :class:`AudioESNForecaster` (its ``stream()``).

    Parameters
    ----------
    estimator : AudioESNForecaster
        The fitted forecaster.
    coverage : float
        Coverage of the intervals.

    Attributes
    ----------
    n_seen : int
        Updates since the last :meth:`reset`.
    horizon : int
        The forecaster's ``horizon``.
    """

    def __init__(self, estimator, coverage):
        self._est = estimator
        self.coverage = coverage
        self.horizon = estimator.horizon
        self.reset()

    def reset(self):
        """Forget the updates (each forecast reads only its own frames)."""
        self.n_seen = 0

    def update(self, frames, *, return_interval=False):
        """The forecast (and interval) of one clip's Mel frames.

        Parameters
        ----------
        frames : array-like of shape (n_frames, n_mels)
            The clip's Mel frames (a Mel stream's output).
        return_interval : bool, default=False
            Also return the interval at the stream's ``coverage``.

        Returns
        -------
        forecast : ndarray
            One window's :meth:`AudioESNForecaster.predict`.
        interval : ndarray
            Its interval (with ``return_interval=True``).
        """
        X = np.asarray(frames, dtype=np.float64)[None]
        self.n_seen += 1
        if return_interval:
            interval = self._est.predict_interval(X, coverage=self.coverage)[0]
            return self._est.predict(X)[0], interval
        return self._est.predict(X)[0]
