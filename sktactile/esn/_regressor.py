"""ESNRegressor: a leaky-integrator echo state network with a ridge readout."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context
from sklearn.metrics import r2_score
from sklearn.utils import check_array, check_random_state
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.esn import _reservoir as R
from sktactile.utils._validation import check_3d_input


def _as_sequences(arr, name):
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


class ESNRegressor(RegressorMixin, BaseEstimator):
    """Echo state network regressor and open-loop forecaster.

    A leaky-integrator echo state network (Lukoševičius, 2012): a fixed random sparse
    reservoir driven by the input sequence, and a linear readout fitted by ridge
    regression on the reservoir states (and, with skip connections, on the inputs).

    With ``horizon=None`` it is a sequence regressor: ``y`` holds one target per time
    step of ``X``. With ``horizon=H`` it is a forecaster: it learns one-step-ahead
    prediction and :meth:`predict` primes the reservoir on each sequence of ``X``, then
    rolls out ``H`` steps, feeding each prediction back as the next input.

    Read more in the :ref:`User Guide <esn>`.

    Parameters
    ----------
    n_reservoir : int, default=100
        Number of reservoir units.

    spectral_radius : float, default=0.9
        Largest absolute eigenvalue the recurrent matrix is rescaled to.

    input_scaling : float or array-like, default=1.0
        Scale of the uniform input weights: one value, one value per input channel, or
        one value per group of channels (``g`` values split the channels into ``g``
        contiguous equal groups; ``g`` must divide the number of channels).

    bias_scaling : float, default=1.0
        Scale of the uniform reservoir bias.

    leak_rate : float, default=1.0
        Leaking rate ``a`` in ``(0, 1]``; 1 means no leaky integration.

    time_constants : array-like of shape (n_groups,), default=None
        Relative time constants in ``(0, 1]``. The units are split into ``n_groups``
        groups of equal size and group ``k`` leaks at ``leak_rate * time_constants[k]``,
        as in the paper (a few time-constant groups instead of one rate per unit).
        None gives every unit ``leak_rate``.

    connectivity : float, default=0.1
        Fraction of non-zero entries of the recurrent matrix, in ``(0, 1]``.

    noise : float, default=0.0
        Amplitude of the uniform noise ``U(-noise, noise)`` added to the state update
        while the training states are collected (never at prediction).

    skip_connections : bool, default=True
        Feed the inputs to the readout beside the states.

    alpha : float, default=1e-6
        Ridge regularisation of the readout (the bias is not penalised).

    n_warmup : int, default=0
        Steps at the start of each training sequence whose states are discarded before
        the readout is fitted (the reservoir starts from a zero state).

    horizon : int, default=None
        None: sequence regression, ``y`` aligned with the steps of ``X``. An int ``H``:
        open-loop forecasting of ``H`` steps.

    standardize : bool, default=True
        Centre and scale each input channel with the training mean and standard
        deviation before it enters the reservoir (forecasts are mapped back to the
        original units), so that ``input_scaling`` does not depend on the units (mm, N).

    random_state : int, RandomState instance or None, default=None
        Seed of the reservoir weights and of the training noise.

    Attributes
    ----------
    W_in_ : ndarray of shape (n_reservoir, n_features_in_)
        Input weights.

    W_ : ndarray of shape (n_reservoir, n_reservoir)
        Recurrent weights, spectral radius ``spectral_radius``.

    bias_ : ndarray of shape (n_reservoir,)
        Reservoir bias.

    leak_rates_ : ndarray of shape (n_reservoir,)
        Leaking rate of each unit.

    readout_ : ndarray of shape (1 + n_reservoir [+ n_features_in_], n_outputs_)
        Ridge readout; rows are the bias, the states and (with skip connections) the
        inputs.

    center_ : ndarray of shape (n_features_in_,)
        Input channel means (zeros when ``standardize=False``).

    scale_ : ndarray of shape (n_features_in_,)
        Input channel scales (ones when ``standardize=False``).

    n_features_in_ : int
        Number of input channels.

    feature_names_in_ : ndarray of shape (n_features_in_,)
        Names of the input channels, when fitted on a DataFrame.

    n_outputs_ : int
        Number of output channels.

    See Also
    --------
    sktactile.esn.AudioESNForecaster : ESN over Mel frames predicting tactile steps.
    sklearn.linear_model.Ridge : The readout's linear model.

    Notes
    -----
    Data conventions: a 2-D ``X`` of shape ``(n_steps, n_channels)`` is one sequence
    (the samples of scikit-learn's checks are then time steps); a 3-D ``X`` of shape
    ``(n_sequences, n_steps, n_channels)`` is a batch of sequences (windows), and
    cross-validation splits along its first axis.

    In forecasting mode ``fit(X)`` learns one-step-ahead prediction on each sequence of
    ``X``; ``fit(X, y)`` on each sequence of ``X`` followed by its future in ``y`` of
    shape ``(n_sequences, n_future, n_channels)``. ``predict(X)`` returns
    ``(n_sequences, horizon, n_channels)``.

    Small batches (up to 32 sequences) and :meth:`stream` run compiled Numba kernels;
    larger batches run one BLAS product per step for the whole batch. BLAS is limited
    to one thread inside these loops, where more threads only add overhead.

    References
    ----------
    M. Lukoševičius, "A practical guide to applying echo state networks", in Neural
    Networks: Tricks of the Trade, Springer, 2012, pp. 659-686.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import ESNRegressor
    >>> t = np.arange(2000) * 0.05
    >>> signal = np.c_[np.sin(t), np.cos(0.5 * t)]
    >>> windows = np.stack([signal[i : i + 200] for i in range(0, 1700, 50)])
    >>> primers, futures = windows[:, :150], windows[:, 150:]
    >>> esn = ESNRegressor(n_reservoir=50, n_warmup=10, horizon=50, random_state=0)
    >>> esn.fit(primers, futures).predict(primers).shape
    (34, 50, 2)
    >>> bool(esn.score(primers, futures) > 0.99)
    True
    """

    _parameter_constraints: dict = {
        "n_reservoir": [Interval(Integral, 1, None, closed="left")],
        "spectral_radius": [Interval(Real, 0, None, closed="left")],
        "input_scaling": [Interval(Real, 0, None, closed="left"), "array-like"],
        "bias_scaling": [Interval(Real, 0, None, closed="left")],
        "leak_rate": [Interval(Real, 0, 1, closed="right")],
        "time_constants": [None, "array-like"],
        "connectivity": [Interval(Real, 0, 1, closed="right")],
        "noise": [Interval(Real, 0, None, closed="left")],
        "skip_connections": ["boolean"],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "n_warmup": [Interval(Integral, 0, None, closed="left")],
        "horizon": [None, Interval(Integral, 1, None, closed="left")],
        "standardize": ["boolean"],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        n_reservoir=100,
        *,
        spectral_radius=0.9,
        input_scaling=1.0,
        bias_scaling=1.0,
        leak_rate=1.0,
        time_constants=None,
        connectivity=0.1,
        noise=0.0,
        skip_connections=True,
        alpha=1e-6,
        n_warmup=0,
        horizon=None,
        standardize=True,
        random_state=None,
    ):
        self.n_reservoir = n_reservoir
        self.spectral_radius = spectral_radius
        self.input_scaling = input_scaling
        self.bias_scaling = bias_scaling
        self.leak_rate = leak_rate
        self.time_constants = time_constants
        self.connectivity = connectivity
        self.noise = noise
        self.skip_connections = skip_connections
        self.alpha = alpha
        self.n_warmup = n_warmup
        self.horizon = horizon
        self.standardize = standardize
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.target_tags.required = self.horizon is None
        tags.target_tags.multi_output = True
        return tags

    # ------------------------------------------------------------------ validation
    def _validate_X(self, X, *, reset):
        """Validate X as one (2-D) or several (3-D) sequences; return (X3, was_2d)."""
        arr = X if hasattr(X, "ndim") else np.asarray(X)
        if getattr(arr, "ndim", 2) == 3:
            X3 = check_3d_input(
                self, X, reset=reset,
                empty_message="sequences need at least one step and one channel",
            )
            return X3, False
        if getattr(arr, "ndim", 2) > 3:
            _as_sequences(arr, "X")  # raises with the shape
        X2 = validate_data(self, X, reset=reset, dtype=np.float64)
        return X2[None], True

    def _validate_fit_data(self, X, y):
        X3, was_2d = self._validate_X(X, reset=True)
        n, T, C = X3.shape
        if self.horizon is None:
            if y is None:
                raise ValueError(
                    f"{type(self).__name__} requires y to be passed, but the target y is None: "
                    "with horizon=None (sequence regression) give one target per time step "
                    "of X, or set horizon to forecast X itself."
                )
            y_arr = check_array(
                y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y"
            )
            expected = (T,) if was_2d else (n, T)
            if y_arr.shape[: len(expected)] != expected or y_arr.ndim > len(expected) + 1:
                raise ValueError(
                    f"y must have shape {expected} or {expected + ('n_outputs',)} to align "
                    f"with the steps of X of shape {X3.shape[1:] if was_2d else X3.shape}; "
                    f"got {y_arr.shape}."
                )
            y_1d = y_arr.ndim == len(expected)
            Y3 = y_arr.reshape(n, T, -1)
            inputs, targets = X3, Y3
        else:
            S = X3
            if y is not None:
                y_arr = check_array(y, allow_nd=True, dtype=np.float64, input_name="y")
                Y3, y_2d = _as_sequences(y_arr, "y")
                if y_2d != was_2d or Y3.shape[0] != n or Y3.shape[2] != C:
                    raise ValueError(
                        f"The futures y of shape {y_arr.shape} do not match the primers X of "
                        f"shape {(T, C) if was_2d else (n, T, C)}: expected "
                        f"{f'(n_future, {C})' if was_2d else f'({n}, n_future, {C})'}."
                    )
                S = np.concatenate([X3, Y3], axis=1)
            if S.shape[1] < 2:
                raise ValueError(
                    f"Forecasting needs sequences of at least 2 steps to learn one-step-ahead "
                    f"prediction; got {S.shape[1]} step (n_samples = {S.shape[1]})."
                )
            inputs, targets = S[:, :-1], S[:, 1:]
            y_1d = False
        n_steps = inputs.shape[1]
        if self.n_warmup >= n_steps:
            raise ValueError(
                f"n_warmup={self.n_warmup} must be smaller than the number of training steps "
                f"of each sequence, which is {n_steps} (n_samples = {n_steps}); lower "
                "n_warmup or give longer sequences."
            )
        return X3, inputs, targets, y_1d

    def _check_time_constants(self):
        if self.time_constants is None:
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

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit the readout.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences (primers, in forecasting mode).

        y : array-like, default=None
            ``horizon=None``: targets aligned with the steps of ``X``, shape
            ``(n_steps,)``/``(n_steps, n_outputs)`` or ``(n_sequences, n_steps[, n_outputs])``.
            ``horizon=H``: optional futures that follow each sequence of ``X``, shape
            ``(n_future, n_features)`` or ``(n_sequences, n_future, n_features)``.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        X3, inputs, targets, y_1d = self._validate_fit_data(X, y)
        C = X3.shape[2]
        tc = self._check_time_constants()
        scaling = R.input_scaling_vector(self.input_scaling, C)
        if np.any(scaling < 0) or not np.all(np.isfinite(scaling)):
            raise ValueError(f"input_scaling must be finite and >= 0; got {self.input_scaling!r}.")

        rng = check_random_state(self.random_state)
        N = self.n_reservoir
        self.W_ = R.init_reservoir(N, self.connectivity, self.spectral_radius, rng)
        self.W_in_ = rng.uniform(-1.0, 1.0, size=(N, C)) * scaling
        self.bias_ = rng.uniform(-1.0, 1.0, size=N) * self.bias_scaling
        self.leak_rates_ = R.unit_leak_rates(N, self.leak_rate, tc)

        if self.standardize:
            flat = (np.concatenate([inputs[:, :1], targets], axis=1) if self.horizon else X3)
            flat = flat.reshape(-1, C)
            self.center_ = flat.mean(axis=0)
            scale = flat.std(axis=0)
            self.scale_ = np.where(scale > 1e-12 * max(1.0, np.abs(self.center_).max()), scale, 1.0)
        else:
            self.center_ = np.zeros(C)
            self.scale_ = np.ones(C)

        U = (inputs - self.center_) / self.scale_
        Y = (targets - self.center_) / self.scale_ if self.horizon is not None else targets
        n, T, _ = U.shape
        K = Y.shape[2]
        w = self.n_warmup
        G = ZtY = None
        per_chunk = max(1, R._CHUNK_ROWS // T)
        D = 1 + N + (C if self.skip_connections else 0)
        for start in range(0, n, per_chunk):
            Uc = U[start : start + per_chunk]
            states = R.run_states_numpy(
                Uc, self.W_, self.W_in_, self.bias_, self.leak_rates_,
                noise=self.noise, rng=rng,
            )
            m = Uc.shape[0] * (T - w)
            Z = np.empty((m, D))
            Z[:, 0] = 1.0
            Z[:, 1 : 1 + N] = states[:, w:].reshape(m, N)
            if self.skip_connections:
                Z[:, 1 + N :] = Uc[:, w:].reshape(m, C)
            G, ZtY = R.accumulate_gram(Z, Y[start : start + per_chunk, w:].reshape(m, K), G, ZtY)
        readout = R.ridge_solve(G, ZtY, self.alpha)
        # Like Ridge.coef_, the readout is 1-D when y was 1-D, and predict follows it.
        self.readout_ = readout[:, 0] if y_1d else readout
        self.n_outputs_ = K
        return self

    # ------------------------------------------------------------------ predict
    def _weights(self):
        return (self.W_, self.W_in_, self.bias_, self.leak_rates_)

    def _readout_2d(self):
        return self.readout_.reshape(self.readout_.shape[0], -1)

    def predict(self, X):
        """Predict targets (``horizon=None``) or forecast ``horizon`` steps after each sequence.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences; in forecasting mode, the primers.

        Returns
        -------
        y_pred : ndarray
            ``horizon=None``: shaped like the ``y`` of fit for these sequences.
            ``horizon=H``: ``(H, n_features)`` for 2-D ``X``, ``(n_sequences, H,
            n_features)`` for 3-D ``X``.
        """
        check_is_fitted(self)
        X3, was_2d = self._validate_X(X, reset=False)
        if self.horizon is not None:
            out = self._forecast(X3, self.horizon)
        else:
            out = self._regress(np.ascontiguousarray((X3 - self.center_) / self.scale_))
            if self.readout_.ndim == 1:
                out = out[..., 0]
        return out[0] if was_2d else out

    def _forecast(self, X3, horizon):
        """Forecast ``horizon`` steps after each sequence of X3, in the input's units."""
        W, W_in, b, leak = self._weights()
        F, f = R.closed_loop_matrix(W, W_in, b, self.readout_, self.skip_connections)
        n, _, C = X3.shape
        out = np.empty((n, horizon, C))
        kernels = R.numba_kernels()
        if kernels is not None and n <= R._NUMBA_MAX_BATCH:
            U = np.ascontiguousarray((X3 - self.center_) / self.scale_)
            kernels["forecast_batch"](U, W, W_in, b, leak, F, f, out)
            out *= self.scale_
            out += self.center_
            return out
        # Large batches: the standardisation is folded into the input weights, so the
        # primers are read once, and the rollout writes forecasts in the input's units.
        W_in_raw = W_in / self.scale_
        b_raw = b - W_in_raw @ self.center_
        for s in range(0, n, R._BATCH):
            Xc = X3[s : s + R._BATCH]
            x = R.run_states_numpy(Xc, W, W_in_raw, b_raw, leak, last_only=True)
            u = (Xc[:, -1] - self.center_) / self.scale_
            R.rollout_numpy(x, u, F, f, leak, horizon, out=out[s : s + R._BATCH],
                            scale=self.scale_, center=self.center_)
        return out

    def _regress(self, U):
        W, W_in, b, leak = self._weights()
        n, T, C = U.shape
        K = self.n_outputs_
        out = np.empty((n, T, K))
        kernels = R.numba_kernels()
        if kernels is not None and n <= R._NUMBA_MAX_BATCH:
            kernels["regress_batch"](
                U, W, W_in, b, leak, np.ascontiguousarray(self._readout_2d().T),
                self.skip_connections, out,
            )
            return out
        N = self.n_reservoir
        per_chunk = max(1, R._CHUNK_ROWS // T)
        for s in range(0, n, per_chunk):
            Uc = U[s : s + per_chunk]
            states = R.run_states_numpy(Uc, W, W_in, b, leak)
            readout = self._readout_2d()
            y = states @ readout[1 : 1 + N]
            if self.skip_connections:
                y += Uc @ readout[1 + N :]
            out[s : s + per_chunk] = y + readout[0]
        return out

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
        """
        y_pred = self.predict(X)
        y_true = check_array(y, ensure_2d=False, allow_nd=True, dtype=np.float64, input_name="y")
        if y_true.shape != y_pred.shape:
            raise ValueError(
                f"y has shape {y_true.shape} but the prediction for X has shape "
                f"{y_pred.shape}; in forecasting mode y must hold exactly horizon="
                f"{self.horizon} steps per sequence."
            )
        if y_true.ndim == 3:
            n, T, C = y_true.shape
            if sample_weight is not None:
                sample_weight = np.repeat(np.asarray(sample_weight, dtype=float), T)
            y_true, y_pred = y_true.reshape(n * T, C), y_pred.reshape(n * T, C)
        return r2_score(y_true, y_pred, sample_weight=sample_weight)

    # ------------------------------------------------------------------ streaming
    def stream(self, horizon=None):
        """Return a stateful object for real-time use, one frame at a time.

        Parameters
        ----------
        horizon : int, default=None
            Steps to forecast at each update; defaults to the fitted ``horizon``.

        Returns
        -------
        stream : ESNStream
            ``stream.update(frame)`` advances the reservoir by one measured frame of shape
            ``(n_features,)`` and returns the forecast ``(horizon, n_features)`` from
            there (``horizon=None`` estimators return the prediction ``(n_outputs,)``
            for this frame); ``stream.reset()`` starts over. After the frames of a
            primer, the forecast equals ``predict`` on that primer.
        """
        check_is_fitted(self)
        if horizon is None:
            horizon = self.horizon
        elif not isinstance(horizon, Integral) or horizon < 1:
            raise ValueError(f"horizon must be a positive integer; got {horizon!r}.")
        return ESNStream(self, horizon)


class ESNStream:
    """Real-time driver of a fitted :class:`ESNRegressor` (see :meth:`ESNRegressor.stream`).

    Attributes
    ----------
    n_seen : int
        Frames received since creation or the last :meth:`reset`.
    state : ndarray of shape (n_reservoir,)
        Current reservoir state (a copy).
    """

    def __init__(self, estimator, horizon):
        self._W = estimator.W_
        self._W_in = estimator.W_in_
        self._b = estimator.bias_
        self._leak = estimator.leak_rates_
        self._readout = estimator._readout_2d()
        self._W_outT = np.ascontiguousarray(self._readout.T)
        self._skip = bool(estimator.skip_connections)
        if estimator.horizon is not None:
            self._F, self._f = R.closed_loop_matrix(
                self._W, self._W_in, self._b, self._readout, self._skip
            )
        self._skip = bool(estimator.skip_connections)
        self._center = estimator.center_
        self._scale = estimator.scale_
        self._n_features = estimator.n_features_in_
        self._y_1d = estimator.readout_.ndim == 1
        self.horizon = horizon
        self.reset()

    def reset(self):
        """Forget every frame: zero state."""
        self._x = np.zeros(self._W.shape[0])
        self._tmp = np.empty_like(self._x)
        self._u = None
        self.n_seen = 0
        return self

    @property
    def state(self):
        return self._x.copy()

    def update(self, frame):
        """Advance by one measured frame and return the forecast from there.

        Parameters
        ----------
        frame : array-like of shape (n_features,)

        Returns
        -------
        forecast : ndarray of shape (horizon, n_features), or (n_outputs,) without horizon
        """
        u = np.asarray(frame, dtype=np.float64)
        if u.shape != (self._n_features,):
            raise ValueError(
                f"frame must have shape ({self._n_features},); got {u.shape}."
            )
        if not np.all(np.isfinite(u)):
            raise ValueError("frame contains NaN or infinity.")
        u = (u - self._center) / self._scale
        kernels = R.numba_kernels()
        if kernels is not None:
            kernels["advance"](self._x, u, self._W, self._W_in, self._b, self._leak, self._tmp)
            self._x[:] = self._tmp
        else:  # pragma: no cover - numba is a core dependency
            self._x = R.run_states_numpy(
                u[None, None], self._W, self._W_in, self._b, self._leak, x0=self._x[None]
            )[0, -1]
        self._u = u
        self.n_seen += 1
        if self.horizon is None:
            y = np.empty(self._W_outT.shape[0])
            if kernels is not None:
                kernels["readout"](self._x, u, self._W_outT, self._skip, y)
            else:  # pragma: no cover
                y = self._readout[0] + self._x @ self._readout[1 : 1 + self._x.size]
                if self._skip:
                    y += u @ self._readout[1 + self._x.size :]
            return y[0] if self._y_1d else y
        out = np.empty((self.horizon, self._n_features))
        if kernels is not None:
            kernels["rollout"](self._x, u, self._F, self._f, self._leak, out)
        else:  # pragma: no cover
            out = R.rollout_numpy(
                self._x[None], u[None], self._F, self._f, self._leak, self.horizon
            )[0]
        return out * self._scale + self._center
