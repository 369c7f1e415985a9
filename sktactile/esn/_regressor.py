"""ESNRegressor: a leaky-integrator echo state network with a ridge readout."""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.utils import check_array
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.esn import _reservoir as reservoir
from sktactile.esn._base import SequenceRegressorMixin, _BaseESN, fold_members
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context
from sktactile.utils._validation import check_3d_input

# A forecast farther than this many training standard deviations from the training mean
# is reported as diverged (ForecastDivergenceWarning).
_DIVERGENCE_STD = 10.0
# Elements of the targets block accumulated at once by the direct readout.
_DIRECT_CHUNK = 4_000_000
# Steps of the plan of known future channels read by a direct readout (equally spaced over
# the horizon): enough to follow a motion over a few seconds, few enough to keep the
# readout small.
_PLAN_POINTS = 30


def _peak(a):
    """Largest absolute value of each row (window) of ``a``: shape ``a.shape[:1]``."""
    flat = a.reshape(a.shape[0], -1)
    return np.maximum(flat.max(axis=1), -flat.min(axis=1))


def plan_features(plan, degree):
    """Readout features of the plan of known future channels (standardised).

    ``plan`` (m, H, n_known) is sampled at ``min(H, 30)`` equally spaced steps and
    expanded into its powers ``1 .. degree`` (so a readout can learn a smooth nonlinear
    response to the planned motion, e.g. to the sine of a planned angle); returns
    ``(m, n_points * n_known * degree)``.
    """
    m, H, _ = plan.shape
    idx = np.linspace(0, H - 1, min(H, _PLAN_POINTS)).round().astype(int)
    p = plan[:, idx].reshape(m, -1)
    return np.concatenate([p**d for d in range(1, degree + 1)], axis=1)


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


_INPUT_ALPHA_RATIOS = (1.0, 0.1, 0.01)


def _step_block_edges(horizon):
    """Edges of the blocks of forecast steps 1, 2, 3-4, 5-8, ...: block i is steps
    ``edges[i] .. edges[i + 1] - 1`` (0-based)."""
    edges = [0]
    while edges[-1] < horizon:
        edges.append(min(horizon, max(1, 2 * edges[-1])))
    return np.array(edges)


class _BlockSums:
    """Gram sums of readout rows, kept per block of rows (for ``alpha="auto"``).

    The blocks are ``n_blocks`` contiguous runs of rows, or, given ``labels`` (the block
    of each row, ``0 .. n_blocks - 1``), the rows of each label. Each block holds
    ``[Z^T Z, Z^T Y, sum of Y**2 per target column]``.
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
        G, ZtY = reservoir.accumulate_gram(z, y)
        yty = np.einsum("ij,ij->j", y, y)
        if self.blocks[k] is None:
            self.blocks[k] = [G, ZtY, yty]
        else:
            self.blocks[k][0] += G
            self.blocks[k][1] += ZtY
            self.blocks[k][2] += yty

    def sums(self):
        return [tuple(b) for b in self.blocks if b is not None]


class ESNRegressor(SequenceRegressorMixin, _BaseESN):
    """Echo state network regressor and open-loop forecaster.

    A leaky-integrator echo state network (Lukoševičius, 2012): a fixed random sparse
    reservoir driven by the input sequence, and a linear readout fitted by ridge
    regression on the reservoir states (and, with skip connections, on the inputs).

    With ``horizon=None`` it is a sequence regressor: ``y`` holds one target per time
    step of ``X``. With ``horizon=H`` it is a forecaster of the ``H`` steps that follow
    each sequence of ``X``, by one of two strategies:

    - ``strategy="direct"`` (default): one ridge readout from the reservoir state at the
      end of the primer and the last ``n_readout_frames`` frames to all ``H`` future
      steps at once. No prediction is fed back, so the forecast cannot diverge.
    - ``strategy="recursive"`` (the paper's): one-step-ahead prediction, rolled out by
      feeding each prediction back as the next input.

    With ``target="delta"`` (default) the readout learns the change from the last
    measured frame, so that a readout shrunk by the ridge falls back to repeating the
    last frame and the forecast starts where the measurement ends.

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
        Feed the inputs to the readout beside the states (the recursive strategy and
        sequence regression; the direct strategy reads ``n_readout_frames`` frames).

    alpha : float or "auto", default="auto"
        Ridge regularisation of the readout (the bias is not penalised). ``"auto"``
        chooses it from ``alphas`` by the held-out error over ``cv`` contiguous blocks
        of the training data (as :class:`~sklearn.linear_model.RidgeCV`): the error of
        the forecast itself for ``strategy="direct"`` and, when futures ``y`` are given,
        for ``strategy="recursive"`` (held-out windows rolled out in open loop); the
        one-step error otherwise. The states and Gram matrices are computed once;
        each alpha costs one solve. The choice is stored in ``alpha_``.

    alphas : array-like, default=None
        Grid searched by ``alpha="auto"``; None: ``numpy.logspace(-4, 6, 21)``.

    input_alpha_ratio : float or "auto", default=1.0
        Direct strategy: the ridge penalty of the readout's weights on the inputs it
        reads directly (the last ``n_readout_frames`` frames and the plan of
        ``known_future``), as a multiple of ``alpha`` (the penalty of the states'
        weights). The frames are few and informative, the states many and
        correlated, and need not share one penalty; 1 (the default) gives them the
        same. A lower ratio helped on some sets and hurt on others (see the user
        guide): search it with the other hyperparameters. ``"auto"``: chosen
        with ``alpha="auto"`` among ``(1, 0.1, 0.01)`` by the same held-out error
        (two to three times the fit time: the held-out errors are computed once per
        ratio);
        with a numeric ``alpha``, 1. The choice is stored in ``input_alpha_ratio_``.

    alpha_per_step : bool, default=False
        With ``alpha="auto"`` and the direct strategy: choose one alpha for each block
        of forecast steps (steps 1, 2, 3-4, 5-8, 9-16, ..., each block twice as long as
        the last) by the held-out error of those steps alone, as
        :class:`~sklearn.linear_model.RidgeCV` does with ``alpha_per_target``. Early
        steps, which the last frame already predicts well, can then take a stronger
        penalty (closer to repeating the last frame, with ``target="delta"``) than late
        ones. With ``target="delta"`` each block may also repeat the last frame
        exactly (a zero readout, bias included: ``alpha_`` is then ``inf`` for its
        steps) when that has the lower held-out error: the forecast then starts no
        worse than the last frame wherever the training data say so. The held-out
        errors of every block come from the same Gram matrices
        (no second pass over the data; each block adds a few operations on
        feature-by-feature arrays per alpha, and one solve).

    cv : int, default=5
        Number of contiguous blocks of training sequences (or of training steps, for
        one sequence) held out in turn by ``alpha="auto"`` (with ``fit``'s ``groups``:
        the most folds of whole groups).

    n_warmup : int, default=0
        Steps at the start of each training sequence whose states are discarded before
        the readout is fitted (the reservoir starts from a zero state).

    horizon : int, default=None
        None: sequence regression, ``y`` aligned with the steps of ``X``. An int ``H``:
        open-loop forecasting of ``H`` steps.

    strategy : {"direct", "recursive"}, default="direct"
        How ``H`` steps are forecast (see above); only with ``horizon``.

    target : {"delta", "absolute"}, default="delta"
        What the forecasting readout learns: the change from the last measured frame
        (``"delta"``) or the values themselves (``"absolute"``, the paper's).

    n_readout_frames : int, default=4
        Frames at the end of the primer fed to the direct readout beside the final
        state (0: the state only).

    state_delays : int or array-like of int, default=8
        Where in the primer the direct readout reads the reservoir state. A list gives
        the steps before the primer's end (0: the final state only, as the paper's
        readout); an int ``n`` reads ``n`` states evenly spread over the training
        primers of ``T`` steps (the distinct delays ``j * T // n``, ``j < n``; without
        futures ``y``, over the steps before the first forecast). Several states give
        the readout the trajectory of the reservoir through the primer, not only where
        it ends; each adds ``n_reservoir`` readout features.

    known_future : array-like of int, default=None
        Channels of ``X`` whose future is known when the forecast is made (a robot's
        planned motion, e.g. the commanded wrist angle). ``X`` then holds the primer
        followed by ``horizon`` steps of the plan: only the ``known_future`` channels
        are read there (the others may be NaN); ``y`` and the forecast hold the other
        channels only. The direct readout reads the plan; the recursive rollout feeds
        the plan instead of its own prediction of those channels.

    known_future_degree : int, default=3
        The direct readout reads the plan at 30 equally spaced steps of the horizon
        (all steps for a shorter horizon) with its powers ``1 .. known_future_degree``,
        so that it can learn a smooth nonlinear response to the planned motion (such
        as the sine of a planned angle); 1 reads the plan linearly.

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

    readout_ : ndarray
        Ridge readout. Sequence regression and the recursive strategy: shape
        ``(1 + n_reservoir [+ n_features_in_], n_outputs_)``, rows the bias, the states
        and (with skip connections) the inputs; with ``target="delta"`` the identity
        that adds the last frame is included. Direct strategy: rows the bias, the states
        at ``state_delays_``, the last frames (oldest first) and the plan features of the
        ``known_future`` channels; columns the ``horizon * n_outputs_`` targets, step-major, in
        standardised units.

    alpha_ : float or ndarray of shape (horizon,)
        Ridge strength used (``alpha``, or the one chosen by ``alpha="auto"``); with
        ``alpha_per_step``, the strength of each forecast step (``inf``: the step
        repeats the last frame).

    alpha_errors_ : ndarray of shape ([n_ratios,] n_alphas [, n_step_blocks])
        Held-out squared error (standardised units) of each alpha of the grid; only
        with ``alpha="auto"``. Direct strategy with ``input_alpha_ratio="auto"``: first
        axis the candidate ratios; with ``alpha_per_step``, one column per block of
        steps (1, 2, 3-4, 5-8, ...).

    input_alpha_ratio_ : float or ndarray of shape (horizon,)
        Direct strategy: the penalty ratio of the inputs read directly (see
        ``input_alpha_ratio``); with ``alpha_per_step``, one per forecast step (``nan``
        where the step repeats the last frame).

    center_ : ndarray of shape (n_features_in_,)
        Input channel means (zeros when ``standardize=False``).

    scale_ : ndarray of shape (n_features_in_,)
        Input channel scales (ones when ``standardize=False``).

    known_future_ : ndarray of int
        Channels read from the plan (empty without ``known_future``).

    output_channels_ : ndarray of int
        Channels of ``X`` that are forecast (forecasting mode).

    n_readout_frames_ : int
        Frames fed to the direct readout.

    state_delays_ : ndarray of int
        The distinct ``state_delays``, largest (oldest state) first: the order of the
        states among the direct readout's rows.

    n_features_in_ : int
        Number of input channels.

    feature_names_in_ : ndarray of shape (n_features_in_,)
        Names of the input channels, when fitted on a DataFrame.

    n_outputs_ : int
        Number of output channels.

    See Also
    --------
    sktactile.esn.AudioESNForecaster : ESN over Mel frames predicting tactile steps.
    sktactile.baselines.LaggedRidgeForecaster : The strongest simple baseline.
    sklearn.linear_model.RidgeCV : The readout's linear model and its alpha choice.

    Notes
    -----
    Data conventions: a 2-D ``X`` of shape ``(n_steps, n_channels)`` is one sequence
    (the samples of scikit-learn's checks are then time steps); a 3-D ``X`` of shape
    ``(n_sequences, n_steps, n_channels)`` is a batch of sequences (windows), and
    cross-validation splits along its first axis.

    In forecasting mode ``fit(X, y)`` learns from each sequence of ``X`` followed by its
    future in ``y`` of shape ``(n_sequences, n_future, n_channels)``; ``fit(X)`` from
    the sequences of ``X`` alone (every step that has ``horizon`` steps after it, for
    the direct strategy; one-step-ahead prediction, for the recursive one).
    ``predict(X)`` returns ``(n_sequences, horizon, n_channels)``.

    Choosing a strategy: the direct strategy is the default because it won on every
    series of ``benchmarks/bench_forecast_quality.py`` (simulated palm CoP and real
    recorded series) and cannot diverge; the recursive strategy is the paper's, is
    needed by :class:`~sktactile.fusion.WeightedFusion` (the audio blend is fed back
    into its rollout) and forecasts any number of steps from one fitted model. A
    recursive rollout that goes more than 10 training standard deviations from the
    training mean, and more than twice as far as its primer, raises a
    :class:`~sktactile.exceptions.ForecastDivergenceWarning`.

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
    >>> esn = ESNRegressor(n_reservoir=50, horizon=50, random_state=0)
    >>> esn.fit(primers, futures).predict(primers).shape
    (34, 50, 2)
    >>> bool(esn.score(primers, futures) > 0.99)
    True
    """

    _parameter_constraints: dict = {
        **_BaseESN._parameter_constraints,
        "time_constants": [None, "array-like"],
        "noise": [Interval(Real, 0, None, closed="left")],
        "skip_connections": ["boolean"],
        "alpha_per_step": ["boolean"],
        "input_alpha_ratio": [Interval(Real, 0, None, closed="neither"),
                              StrOptions({"auto"})],
        "n_warmup": [Interval(Integral, 0, None, closed="left")],
        "horizon": [None, Interval(Integral, 1, None, closed="left")],
        "strategy": [StrOptions({"direct", "recursive"})],
        "target": [StrOptions({"delta", "absolute"})],
        "n_readout_frames": [Interval(Integral, 0, None, closed="left")],
        "state_delays": [Interval(Integral, 1, None, closed="left"), "array-like"],
        "known_future": [None, "array-like"],
        "known_future_degree": [Interval(Integral, 1, None, closed="left")],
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
        alpha="auto",
        alphas=None,
        input_alpha_ratio=1.0,
        alpha_per_step=False,
        cv=5,
        n_warmup=0,
        horizon=None,
        strategy="direct",
        target="delta",
        n_readout_frames=4,
        state_delays=8,
        known_future=None,
        known_future_degree=3,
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
        self.alphas = alphas
        self.input_alpha_ratio = input_alpha_ratio
        self.alpha_per_step = alpha_per_step
        self.cv = cv
        self.n_warmup = n_warmup
        self.horizon = horizon
        self.strategy = strategy
        self.target = target
        self.n_readout_frames = n_readout_frames
        self.state_delays = state_delays
        self.known_future = known_future
        self.known_future_degree = known_future_degree
        self.standardize = standardize
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.input_tags.allow_nan = self.known_future is not None
        tags.target_tags.required = self.horizon is None
        tags.target_tags.multi_output = True
        return tags

    @property
    def _direct(self):
        return self.horizon is not None and self.strategy == "direct"

    # ------------------------------------------------------------------ validation
    def _validate_X(self, X, *, reset):
        """Validate X as one (2-D) or several (3-D) sequences; return (X3, was_2d)."""
        arr = X if hasattr(X, "ndim") else np.asarray(X)
        ndim = getattr(arr, "ndim", 2)
        finite = self.known_future is None
        if ndim == 3:
            X3 = check_3d_input(
                self, X, reset=reset, ensure_all_finite=finite,
                empty_message="sequences need at least one step and one channel",
            )
            return X3, False
        if ndim > 3:
            _as_sequences(arr, "X")  # raises with the shape
        X2 = validate_data(self, X, reset=reset, dtype=np.float64, ensure_all_finite=finite)
        return X2[None], True

    def _check_known(self, C):
        """(known channels, forecast channels) of C input channels."""
        if self.known_future is None:
            return np.empty(0, dtype=np.intp), np.arange(C)
        if self.horizon is None:
            raise ValueError(
                "known_future names channels whose future is known during a forecast; it "
                "needs horizon (forecasting mode), got horizon=None."
            )
        known = np.atleast_1d(np.asarray(self.known_future))
        if (
            known.ndim != 1 or known.size == 0
            or not np.issubdtype(known.dtype, np.integer)
            or known.min() < 0 or known.max() >= C
            or np.unique(known).size != known.size
        ):
            raise ValueError(
                f"known_future must be distinct channel indices in [0, {C}); got "
                f"{self.known_future!r}."
            )
        if known.size == C:
            raise ValueError(
                f"known_future names all {C} channels: at least one channel must be left "
                "to forecast."
            )
        known = np.sort(known).astype(np.intp)
        return known, np.setdiff1d(np.arange(C), known).astype(np.intp)

    def _split_plan(self, X3, known, *, where):
        return split_plan(X3, self.horizon, known, where=where)

    def _validate_fit_data(self, X, y):
        """Return (X3, was_2d, inputs, targets, y_1d) or, forecasting, the full sequences."""
        X3, was_2d = self._validate_X(X, reset=True)
        n, T, C = X3.shape
        known, outputs = self._check_known(C)
        self.known_future_, self.output_channels_ = known, outputs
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
            return X3, None, y_arr.reshape(n, T, -1), y_arr.ndim == len(expected)
        # forecasting: the full training sequences S (primer, then future) and where the
        # primers end (P)
        if known.size:
            if y is None:
                if not np.all(np.isfinite(X3)):
                    raise ValueError(
                        "fit(X) without y learns from X itself, which must then be finite "
                        "everywhere; give the futures of the forecast channels as y, or "
                        "X without NaN."
                    )
                S, P = X3, None
            else:
                primer, plan = self._split_plan(X3, known, where="in fit")
                S = self._join_future(primer, plan, y, known, outputs, was_2d)
                P = primer.shape[1]
        else:
            S, P = X3, None
            if y is not None:
                y_arr = check_array(y, allow_nd=True, dtype=np.float64, input_name="y")
                Y3, y_2d = _as_sequences(y_arr, "y")
                if y_2d != was_2d or Y3.shape[0] != n or Y3.shape[2] != C:
                    raise ValueError(
                        f"The futures y of shape {y_arr.shape} do not match the primers X of "
                        f"shape {(T, C) if was_2d else (n, T, C)}: expected "
                        f"{f'(n_future, {C})' if was_2d else f'({n}, n_future, {C})'}."
                    )
                S, P = np.concatenate([X3, Y3], axis=1), T
        if S.shape[1] < 2:
            raise ValueError(
                f"Forecasting needs sequences of at least 2 steps to learn one-step-ahead "
                f"prediction; got {S.shape[1]} step (n_samples = {S.shape[1]})."
            )
        return S, P, None, False

    def _join_future(self, primer, plan, y, known, outputs, was_2d):
        n, P, C = primer.shape
        H = self.horizon
        y_arr = check_array(y, allow_nd=True, dtype=np.float64, input_name="y")
        Y3, y_2d = _as_sequences(y_arr, "y")
        if y_2d != was_2d or Y3.shape != (n, H, outputs.size):
            expected = (H, outputs.size) if was_2d else (n, H, outputs.size)
            raise ValueError(
                f"With known_future={known.tolist()}, y holds the futures of the "
                f"{outputs.size} forecast channels: expected shape {expected}, got "
                f"{y_arr.shape}."
            )
        future = np.empty((n, H, C))
        future[:, :, known] = plan
        future[:, :, outputs] = Y3
        return np.concatenate([primer, future], axis=1)


    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None, groups=None):
        """Fit the readout.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences (primers, in forecasting mode; with ``known_future``, each
            primer followed by ``horizon`` steps of the plan).

        y : array-like, default=None
            ``horizon=None``: targets aligned with the steps of ``X``, shape
            ``(n_steps,)``/``(n_steps, n_outputs)`` or ``(n_sequences, n_steps[, n_outputs])``.
            ``horizon=H``: optional futures that follow each sequence of ``X``, shape
            ``(n_future, n_features)`` or ``(n_sequences, n_future, n_features)``
            (with ``known_future``: ``(n_sequences, H, n_forecast_channels)``).

        groups : array-like of shape (n_sequences,), default=None
            Group of each training sequence (the trial or recording a window was cut
            from). With ``alpha="auto"`` the held-out blocks are then whole groups
            (:class:`~sklearn.model_selection.GroupKFold` with ``min(cv, n_groups)``
            splits) instead of ``cv`` contiguous blocks: windows cut from one recording
            overlap, and a held-out window whose neighbours were fitted makes the
            weaker penalty (and the model's first steps, against repeating the last
            frame) look better than they are on a new recording. Ignored with a numeric
            ``alpha`` or a single group. In a search, route it with scikit-learn's
            metadata routing (``set_fit_request(groups=True)``).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        if self.alpha_per_step and not (self._direct and isinstance(self.alpha, str)):
            raise ValueError(
                "alpha_per_step=True chooses one alpha per block of forecast steps and "
                'needs horizon set, strategy="direct" and alpha="auto"; got '
                f"horizon={self.horizon!r}, strategy={self.strategy!r}, alpha={self.alpha!r}."
            )
        S, P, targets, y_1d = self._validate_fit_data(X, y)
        folds = self._group_folds(groups, S.shape[0])
        C = S.shape[2]
        tc = self._check_time_constants()
        rng = self._rng()
        self._draw_reservoir(C, rng, tc)
        if self.horizon is None:
            self._fit_standardizer(S.reshape(-1, C))
            readout = self._fit_regression(self._standardize(S), targets, rng, folds)
            self.readout_ = readout[:, 0] if y_1d else readout
            self.n_outputs_ = targets.shape[2]
            return self
        self._fit_standardizer(S.reshape(-1, C))
        U = self._standardize(S)
        self.n_outputs_ = self.output_channels_.size
        if self._direct:
            self._fit_direct(U, P, rng, folds)
        else:
            self._fit_recursive(U, P, rng, folds)
        return self

    def _teacher_forced_rows(self, U, targets, rng, sums):
        """Add the rows ``[1, x(t), u(t)] -> target(t)`` of every sequence to ``sums``."""
        n, T, C = U.shape
        N = self.n_reservoir
        w = self.n_warmup
        if w >= T:
            raise ValueError(
                f"n_warmup={self.n_warmup} must be smaller than the number of training steps "
                f"of each sequence, which is {T} (n_samples = {T}); lower n_warmup or give "
                "longer sequences."
            )
        K = targets.shape[2]
        D = 1 + N + (C if self.skip_connections else 0)
        per_chunk = max(1, reservoir._CHUNK_ROWS // T)
        for start in range(0, n, per_chunk):
            Uc = U[start : start + per_chunk]
            states = reservoir.run_states_numpy(
                Uc, self.W_, self.W_in_, self.bias_, self.leak_rates_,
                noise=self.noise, rng=rng,
            )
            m = Uc.shape[0] * (T - w)
            Z = np.empty((m, D))
            Z[:, 0] = 1.0
            Z[:, 1 : 1 + N] = states[:, w:].reshape(m, N)
            if self.skip_connections:
                Z[:, 1 + N :] = Uc[:, w:].reshape(m, C)
            sums.add(Z, targets[start : start + per_chunk, w:].reshape(m, K))

    def _fit_regression(self, U, targets, rng, folds=None):
        n, T, _ = U.shape
        sums = self._block_sums(n, max(T - self.n_warmup, 0), folds)
        self._teacher_forced_rows(U, targets, rng, sums)
        return self._solve_readout(sums.sums(), "training steps")

    def _block_sums(self, n, rows_per_sequence, folds):
        """Fold sums of ``n`` sequences' readout rows (sequence-major): ``cv`` contiguous
        blocks for ``alpha="auto"`` (one for a number), or each row in its sequence's fold.
        """
        return _BlockSums(n * rows_per_sequence, self.cv if isinstance(self.alpha, str) else 1,
                          None if folds is None else np.repeat(folds, rows_per_sequence))

    # ---------------------------------------------------------------- recursive
    def _fit_recursive(self, U, P, rng, folds=None):
        n, L, C = U.shape
        inputs, nxt = U[:, :-1], U[:, 1:]
        targets = nxt - inputs if self.target == "delta" else nxt
        rows_per_sequence = max(L - 1 - self.n_warmup, 0)
        if isinstance(self.alpha, str) and P is not None and n >= 2:
            # held-out error of the open-loop forecast: blocks of whole sequences
            if folds is None:
                edges = _BlockSums(n, self.cv).edges
                members = [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
            else:
                members = fold_members(folds)
            seq_blocks = []
            for rows in members:
                held_in, held_targets = inputs[rows], targets[rows]
                part = _BlockSums(len(held_in) * rows_per_sequence, 1)
                self._teacher_forced_rows(held_in, held_targets, rng, part)
                seq_blocks.append((rows, part.sums()[0]))
            readout = self._recursive_alpha_by_forecast(U, P, seq_blocks)
        else:
            sums = self._block_sums(n, rows_per_sequence, folds)
            self._teacher_forced_rows(inputs, targets, rng, sums)
            readout = self._solve_readout(sums.sums(), "training steps")
        self.readout_ = self._with_identity(readout)
        self._check_closed_loop(U, P)

    def _with_identity(self, readout):
        """Add the last frame to a delta readout (rows for the inputs are made if needed)."""
        if self.target != "delta":
            return readout
        N = self.n_reservoir
        C = self.n_features_in_
        if readout.shape[0] == 1 + N:
            readout = np.vstack([readout, np.zeros((C, readout.shape[1]))])
        readout = readout.copy()
        readout[1 + N :] += np.eye(C)
        return readout

    def _recursive_alpha_by_forecast(self, U, P, seq_blocks):
        """Choose alpha by the open-loop error on held-out blocks of whole sequences."""
        grid = self._alpha_grid()
        if len(seq_blocks) < 2:
            raise ValueError(
                'alpha="auto" holds out blocks of training sequences to choose the ridge '
                f"strength, but there is only {len(seq_blocks)}; give more sequences or set "
                "alpha to a number."
            )
        G_all = sum(b[1][0] for b in seq_blocks)
        Z_all = sum(b[1][1] for b in seq_blocks)
        H = min(self.horizon, U.shape[1] - P)
        outputs = self.output_channels_
        errors = np.zeros(grid.size)
        for rows, (G_k, Z_k, _) in seq_blocks:
            primer, truth = U[rows, :P], U[rows, P : P + H][:, :, outputs]
            plan = U[rows, P : P + H][:, :, self.known_future_]
            for i, a in enumerate(grid):
                readout = self._with_identity(reservoir.ridge_solve(G_all - G_k, Z_all - Z_k, a))
                with np.errstate(over="ignore", invalid="ignore"):
                    pred = self._rollout(primer, H, readout, plan)[:, :, outputs]
                    err = float(np.sum((pred - truth) ** 2))
                errors[i] += err if np.isfinite(err) else np.inf
        best = int(np.argmin(errors))
        self.alpha_ = float(grid[best])
        self.alpha_errors_ = errors
        return reservoir.ridge_solve(G_all, Z_all, self.alpha_)

    def _check_closed_loop(self, U, P):
        """Warn at fit when the rollout from training primers diverges."""
        m = min(U.shape[0], reservoir._NUMBA_MAX_BATCH)
        start = P if P is not None else max(1, U.shape[1] // 2)
        plan = None
        if self.known_future_.size:
            H = min(self.horizon, U.shape[1] - start)
            plan = U[:m, start : start + H][:, :, self.known_future_]
        else:
            H = self.horizon
        if H < 1:
            return
        with np.errstate(over="ignore", invalid="ignore"):
            pred = self._rollout(U[:m, :start], H, self.readout_, plan)
        self._warn_if_diverged(pred, "on its training primers", _peak(U[:m, :start]))

    def _plan_blend(self, plan, horizon):
        """Blend targets and weights that feed the plan of the known channels (or None)."""
        if plan is None or not plan.shape[-1]:
            return None, None
        n, C = plan.shape[0], self.n_features_in_
        targets = np.zeros((n, horizon, C))
        targets[:, :, self.known_future_] = plan[:, :horizon]
        weights = np.zeros((horizon, C))
        weights[:, self.known_future_] = 1.0
        return targets, weights

    def _rollout(self, U, horizon, readout=None, plan=None, *, targets=None, weights=None):
        """Standardised recursive forecast (n, horizon, C) after each standardised primer.

        The ESN family's one open-loop rollout: the readout of a step ``h`` below
        ``targets.shape[1]`` is pulled to ``targets[:, h]`` by ``weights[h]`` (per channel,
        in ``[0, 1]``) before it is fed back (see
        :func:`~sktactile.esn._reservoir.rollout_numpy`); the plan of the
        ``known_future`` channels is fed so (weight 1), and
        :class:`~sktactile.fusion.WeightedFusion` blends its audio forecasts so.
        """
        readout = self._readout_2d() if readout is None else readout
        if targets is None:
            targets, weights = self._plan_blend(plan, horizon)
        x = self._final_states(np.ascontiguousarray(U))
        return self._rollout_from(x, U[:, -1], horizon, readout, targets, weights)

    def _rollout_from(self, x, u, horizon, readout=None, targets=None, weights=None):
        """The rollout of :meth:`_rollout` from primed states ``x`` after inputs ``u``."""
        W, W_in, leak = self.W_, self.W_in_, self.leak_rates_
        readout = self._readout_2d() if readout is None else readout
        F, f = reservoir.closed_loop_matrix(W, W_in, self.bias_, readout)
        n, C = u.shape
        out = np.empty((n, horizon, C))
        if targets is None:
            targets = np.empty((n, 0, C))
            weights = np.empty((0, C))
        kernels = reservoir.blend_kernels()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH:
            for i in range(n):
                kernels["blend_rollout"](x[i], np.ascontiguousarray(u[i]), F, f, leak, W_in,
                                         np.ascontiguousarray(targets[i]), weights, out[i])
            return out
        for s in range(0, n, reservoir._BATCH):
            sl = slice(s, s + reservoir._BATCH)
            reservoir.rollout_numpy(x[sl], u[sl], F, f, leak, horizon, out=out[sl],
                                    targets=targets[sl], weights=weights, W_in=W_in)
        return out

    def _warn_if_diverged(self, pred_std, where, primer_peak):
        """Warn when a standardised forecast went far out: more than 10 training std from
        the training mean, and more than twice as far as its own primer went.

        ``primer_peak`` (n_windows,): how far each primer went (see :func:`_peak`), so that
        a primer measured far from the training data (a re-grasp, a heavier load) is not
        taken for divergence when its forecast stays there. Reductions per window, a small
        cost next to the rollout; NaN warns.
        """
        if not pred_std.size:
            return
        peak = _peak(pred_std.reshape(primer_peak.size, -1))
        limit = np.maximum(_DIVERGENCE_STD, 2.0 * primer_peak)
        bad = ~(peak <= limit)
        if bad.any():
            worst = float(np.max(peak[bad]))
            warnings.warn(
                f"The recursive forecast {where} reaches {worst:.3g} training standard "
                f"deviations from the training mean (more than {_DIVERGENCE_STD:g}, and more "
                "than twice as far as its primer): the closed loop is unstable. Use "
                "alpha='auto' or a larger alpha, a smaller "
                "spectral_radius or input_scaling, target='delta', or strategy='direct' "
                "(no feedback loop).",
                ForecastDivergenceWarning,
                stacklevel=3,
            )

    # ---------------------------------------------------------------- direct
    def _check_state_delays(self, T):
        """The delays of ``state_delays`` (largest first), for training primers of T steps
        (T is only read by an int ``state_delays``)."""
        if isinstance(self.state_delays, Integral) and not isinstance(self.state_delays, bool):
            n = int(self.state_delays)
            return np.unique(np.arange(n) * T // n)[::-1].astype(np.intp)
        d = np.atleast_1d(np.asarray(self.state_delays))
        if (
            d.ndim != 1 or d.size == 0 or not np.issubdtype(d.dtype, np.integer)
            or d.min() < 0 or np.unique(d).size != d.size
        ):
            raise ValueError(
                f"state_delays must be distinct integers >= 0 (steps before the end of "
                f"the primer); got {self.state_delays!r}."
            )
        return np.sort(d)[::-1].astype(np.intp)

    def _check_primer_length(self, T, where):
        """Raise if primers of T steps are too short for the direct readout's reads."""
        k, d = self.n_readout_frames_, int(self.state_delays_[0])
        if T < k or T <= d:
            raise ValueError(
                f"The direct readout reads the last n_readout_frames={k} frames and the "
                f"state {d} steps before the end of each primer (state_delays); got "
                f"primers of {T} steps {where}: give longer primers or lower "
                "n_readout_frames / state_delays."
            )

    def _direct_start(self, P, L):
        """First and last step t at which a direct sample is cut from a sequence of L."""
        k = self.n_readout_frames
        H = self.horizon
        if P is None:
            # a list of delays is checked (and its largest read) before the start is known;
            # an int spreads over the steps before the first forecast
            spread = isinstance(self.state_delays, Integral) and not isinstance(
                self.state_delays, bool
            )
            d = 0 if spread else int(self._check_state_delays(None)[0])
            first = max(self.n_warmup, k, d + 1, 1)
        else:
            first = P
        self.state_delays_ = self._check_state_delays(first)
        self._check_primer_length(first, "in fit")
        if first + H > L:
            raise ValueError(
                f"The direct strategy learns from steps followed by horizon={H} steps; the "
                f"training sequences have {L} steps, {first} of which come before the first "
                "forecast (the primer, or n_warmup and n_readout_frames without y): give "
                "futures y of at least horizon steps, or longer sequences."
            )
        return first, L - H

    def _direct_features(self, x, U, t, plan):
        """Rows [1, x, last k frames, plan]; x (m, n_delays * N): the states read at t."""
        m = x.shape[0]
        k = self.n_readout_frames_
        C = U.shape[2]
        parts = [np.ones((m, 1)), x]
        if k:
            parts.append(U[:, t - k : t].reshape(m, k * C))
        if plan is not None and plan.size:
            parts.append(plan_features(plan, self.known_future_degree))
        return np.concatenate(parts, axis=1)

    def _direct_targets(self, U, t):
        outputs = self.output_channels_
        fut = U[:, t : t + self.horizon][:, :, outputs]
        if self.target == "delta":
            fut = fut - U[:, t - 1 : t, outputs]
        return fut.reshape(fut.shape[0], -1)

    def _fit_direct(self, U, P, rng, folds=None):
        n, L, C = U.shape
        H = self.horizon
        self.n_readout_frames_ = self.n_readout_frames
        first, last = self._direct_start(P, L)
        steps = np.arange(first, last + 1)
        known = self.known_future_
        sums = self._block_sums(n, steps.size, folds)
        per_chunk = max(1, _DIRECT_CHUNK // (steps.size * H * max(1, self.n_outputs_)))
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        for s in range(0, n, per_chunk):
            Uc = U[s : s + per_chunk]
            if steps.size == 1 and not self.state_delays_[0]:
                states = reservoir.run_states_numpy(
                    Uc[:, :first], W, W_in, b, leak, noise=self.noise, rng=rng, last_only=True
                )[:, None]
            else:
                states = reservoir.run_states_numpy(
                    Uc[:, :last], W, W_in, b, leak, noise=self.noise, rng=rng
                )
            # rows ordered sequence-major, so blocks of rows are blocks of sequences
            Z = []
            Y = []
            for t in steps:
                plan = Uc[:, t : t + H][:, :, known] if known.size else None
                if states.shape[1] == 1:
                    x = states[:, 0]
                else:
                    x = states[:, t - 1 - self.state_delays_].reshape(len(Uc), -1)
                Z.append(self._direct_features(x, Uc, t, plan))
                Y.append(self._direct_targets(Uc, t))
            Z = np.stack(Z, axis=1).reshape(-1, Z[0].shape[1])
            Y = np.stack(Y, axis=1).reshape(-1, Y[0].shape[1])
            sums.add(Z, Y)
        n_features = Z.shape[1]
        # the frames and the plan follow the bias and the states
        n_inputs = n_features - 1 - self.state_delays_.size * self.n_reservoir
        if isinstance(self.input_alpha_ratio, str):
            auto = isinstance(self.alpha, str) and n_inputs
            ratios = np.array(_INPUT_ALPHA_RATIOS if auto else (1.0,))
        else:
            ratios = np.array([float(self.input_alpha_ratio)])
        weights = np.ones((ratios.size, n_features))
        weights[:, n_features - n_inputs :] = ratios[:, None]
        groups = edges = None
        if self.alpha_per_step:
            edges = _step_block_edges(H)
            n_out = self.n_outputs_
            groups = [np.arange(a * n_out, b * n_out)
                      for a, b in zip(edges[:-1], edges[1:], strict=True)]
        self.readout_, choice = self._solve_readout(
            sums.sums(), "training windows", groups, penalty_weights=weights,
            zero_candidate=self.alpha_per_step and self.target == "delta",
        )
        self.input_alpha_ratio_ = ratios[choice]
        if self.alpha_per_step:
            self.alpha_ = np.repeat(self.alpha_, np.diff(edges))
            # a step that repeats the last frame has no readout, so no penalty ratio
            self.input_alpha_ratio_ = np.where(
                np.isinf(self.alpha_), np.nan,
                np.repeat(self.input_alpha_ratio_, np.diff(edges)))
        else:
            self.input_alpha_ratio_ = float(self.input_alpha_ratio_)

    # ------------------------------------------------------------------ predict
    def _readout_2d(self):
        return self.readout_.reshape(self.readout_.shape[0], -1)

    def predict(self, X):
        """Predict targets (``horizon=None``) or forecast ``horizon`` steps after each sequence.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences; in forecasting mode, the primers (with ``known_future``,
            each followed by ``horizon`` steps of the plan).

        Returns
        -------
        y_pred : ndarray
            ``horizon=None``: shaped like the ``y`` of fit for these sequences.
            ``horizon=H``: ``(H, n_outputs_)`` for 2-D ``X``, ``(n_sequences, H,
            n_outputs_)`` for 3-D ``X``.
        """
        check_is_fitted(self)
        X3, was_2d = self._validate_X(X, reset=False)
        if self.horizon is not None:
            out = self._forecast(X3)
        else:
            out = self._regress(self._standardize(X3))
            if self.readout_.ndim == 1:
                out = out[..., 0]
        return out[0] if was_2d else out

    def _forecast(self, X3):
        """Forecast ``horizon`` steps after each sequence of X3, in the input's units."""
        H = self.horizon
        known, outputs = self.known_future_, self.output_channels_
        plan = None
        if known.size:
            X3, plan_raw = self._split_plan(X3, known, where="in predict")
            plan = (plan_raw - self.center_[known]) / self.scale_[known]
        if self._direct:
            T = X3.shape[1]
            self._check_primer_length(T, "in predict")
            U = self._standardize(X3)
            x = self._states_at(U, T - self.state_delays_)
            Z = self._direct_features(x, U, U.shape[1], plan)
            out = (Z @ self.readout_).reshape(U.shape[0], H, outputs.size)
            if self.target == "delta":
                out += U[:, -1:, outputs]
            return out * self.scale_[outputs] + self.center_[outputs]
        if plan is None and X3.shape[0] > reservoir._NUMBA_MAX_BATCH:
            return self._forecast_large_batch(X3, H)
        U = self._standardize(X3)
        pred = self._rollout(U, H, self.readout_, plan)
        self._warn_if_diverged(pred, "in predict", _peak(U))
        out = pred[:, :, outputs]
        return out * self.scale_[outputs] + self.center_[outputs]

    def _forecast_large_batch(self, X3, horizon):
        # The standardisation is folded into the input weights, so the primers are read
        # once; the rollout writes standardised forecasts (checked for divergence), mapped
        # to the input's units in place.
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        F, f = reservoir.closed_loop_matrix(W, W_in, b, self.readout_)
        n, _, C = X3.shape
        out = np.empty((n, horizon, C))
        W_in_raw = W_in / self.scale_
        b_raw = b - W_in_raw @ self.center_
        for s in range(0, n, reservoir._BATCH):
            Xc = X3[s : s + reservoir._BATCH]
            x = reservoir.run_states_numpy(Xc, W, W_in_raw, b_raw, leak, last_only=True)
            u = (Xc[:, -1] - self.center_) / self.scale_
            reservoir.rollout_numpy(x, u, F, f, leak, horizon, out=out[s : s + reservoir._BATCH])
        # how far each primer went, from its per-channel extremes (no standardised copy)
        hi = (X3.max(axis=1) - self.center_) / self.scale_
        lo = (X3.min(axis=1) - self.center_) / self.scale_
        self._warn_if_diverged(out, "in predict", np.maximum(hi.max(axis=1), -lo.min(axis=1)))
        out *= self.scale_
        out += self.center_
        return out

    def _regress(self, U):
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        n, T, C = U.shape
        K = self.n_outputs_
        out = np.empty((n, T, K))
        kernels = reservoir.numba_kernels()
        readout = self._readout_2d()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH:
            kernels["regress_batch"](
                U, W, W_in, b, leak, np.ascontiguousarray(readout.T),
                self.skip_connections, out,
            )
            return out
        N = self.n_reservoir
        per_chunk = max(1, reservoir._CHUNK_ROWS // T)
        for s in range(0, n, per_chunk):
            Uc = U[s : s + per_chunk]
            states = reservoir.run_states_numpy(Uc, W, W_in, b, leak)
            y = states @ readout[1 : 1 + N]
            if self.skip_connections:
                y += Uc @ readout[1 + N :]
            out[s : s + per_chunk] = y + readout[0]
        return out

    def _score_shape_hint(self):
        if self.horizon is None:
            return ""
        return (f"; in forecasting mode y must hold exactly horizon={self.horizon} steps per "
                "sequence")

    # ------------------------------------------------------------------ streaming
    def stream(self, horizon=None):
        """Return a stateful object for real-time use, one frame at a time.

        Parameters
        ----------
        horizon : int, default=None
            Steps to forecast at each update; defaults to the fitted ``horizon`` (the
            direct strategy forecasts at most the fitted ``horizon``).

        Returns
        -------
        stream : ESNStream
            ``stream.update(frame)`` advances the reservoir by one measured frame of shape
            ``(n_features,)`` and returns the forecast ``(horizon, n_outputs_)`` from
            there (``horizon=None`` estimators return the prediction ``(n_outputs,)``
            for this frame); with ``known_future``, ``stream.update(frame, plan)`` takes
            the plan ``(horizon, n_known)`` of the steps after the frame.
            ``stream.reset()`` starts over. After the frames of a primer, the forecast
            equals ``predict`` on that primer.
        """
        check_is_fitted(self)
        if horizon is None:
            horizon = self.horizon
        elif not isinstance(horizon, Integral) or horizon < 1:
            raise ValueError(f"horizon must be a positive integer; got {horizon!r}.")
        if self._direct and horizon > self.horizon:
            raise ValueError(
                f"The direct strategy forecasts the horizon={self.horizon} steps it was "
                f"fitted for; got stream(horizon={horizon})."
            )
        return ESNStream(self, horizon)


class ESNStream:
    """Real-time driver of a fitted :class:`ESNRegressor` (see :meth:`ESNRegressor.stream`).

    Parameters
    ----------
    estimator : ESNRegressor
        A fitted estimator.
    horizon : int or None
        Steps forecast at each update (None for sequence regression).

    Attributes
    ----------
    n_seen : int
        Frames received since creation or the last :meth:`reset`.
    state : ndarray of shape (n_reservoir,)
        Current reservoir state (a copy).
    """

    def __init__(self, estimator, horizon):
        self._est = estimator
        self._W = estimator.W_
        self._W_in = estimator.W_in_
        self._b = estimator.bias_
        self._leak = estimator.leak_rates_
        self._readout = estimator._readout_2d()
        self._W_outT = np.ascontiguousarray(self._readout.T)
        self._skip = bool(estimator.skip_connections)
        self._direct = estimator._direct
        self._recursive = estimator.horizon is not None and not self._direct
        if self._recursive:
            self._F, self._f = reservoir.closed_loop_matrix(
                self._W, self._W_in, self._b, self._readout
            )
        self._center = estimator.center_
        self._scale = estimator.scale_
        self._n_features = estimator.n_features_in_
        self._y_1d = estimator.readout_.ndim == 1
        self._k = getattr(estimator, "n_readout_frames_", 0)
        # states kept for the direct readout: _past[-1 - d] is the state d steps ago
        self._delays = getattr(estimator, "state_delays_", np.zeros(1, dtype=np.intp))
        self._known = getattr(estimator, "known_future_", np.empty(0, dtype=np.intp))
        self._outputs = getattr(estimator, "output_channels_", None)
        self._kernels = reservoir.numba_kernels()
        self.horizon = horizon
        self.reset()

    def reset(self):
        """Forget every frame: zero state."""
        self._x = np.zeros(self._W.shape[0])
        self._tmp = np.empty_like(self._x)
        self._frames = np.zeros((max(self._k, 1), self._n_features))
        self._past = np.zeros((int(self._delays[0]) + 1, self._W.shape[0]))
        self.n_seen = 0
        return self

    @property
    def state(self):
        """The current reservoir state (a copy), shape (n_reservoir,)."""
        return self._x.copy()

    def _check_plan(self, plan):
        if not self._known.size:
            if plan is not None:
                raise ValueError("plan is only taken by estimators fitted with known_future.")
            return None
        H = self._est.horizon if self._direct else self.horizon
        if plan is None:
            raise ValueError(
                f"This estimator reads the plan of the known_future channels "
                f"{self._known.tolist()}: call update(frame, plan) with plan of shape "
                f"({H}, {self._known.size})."
            )
        plan = np.asarray(plan, dtype=np.float64)
        if plan.ndim == 1 and self._known.size == 1:
            plan = plan[:, None]
        if plan.shape != (H, self._known.size) or not np.all(np.isfinite(plan)):
            raise ValueError(
                f"plan must be a finite array of shape ({H}, {self._known.size}); got "
                f"{plan.shape}."
            )
        return (plan - self._center[self._known]) / self._scale[self._known]

    def _advance(self, frame):
        """Check, standardise and feed one measured frame; return it standardised."""
        u = np.asarray(frame, dtype=np.float64)
        if u.shape != (self._n_features,):
            raise ValueError(
                f"frame must have shape ({self._n_features},); got {u.shape}."
            )
        if not np.all(np.isfinite(u)):
            raise ValueError("frame contains NaN or infinity.")
        u = (u - self._center) / self._scale
        self._kernels["advance"](self._x, u, self._W, self._W_in, self._b, self._leak, self._tmp)
        self._x[:] = self._tmp
        self._frames[:-1] = self._frames[1:]
        self._frames[-1] = u
        if self._past.shape[0] > 1:
            self._past[:-1] = self._past[1:]
            self._past[-1] = self._x
        self.n_seen += 1
        return u

    def _rollout(self, u, targets=None, weights=None):
        """Standardised recursive forecast (horizon, C) from the current state.

        ``targets`` (n_blend, C) and ``weights`` (n_blend, C) blend the first steps as in
        :meth:`ESNRegressor._rollout` (used by the plan and by
        :class:`~sktactile.fusion.FusionStream`).
        """
        C = self._n_features
        out = np.empty((self.horizon, C))
        if targets is None:
            self._kernels["rollout"](self._x, u, self._F, self._f, self._leak, out)
        else:
            reservoir.blend_kernels()["blend_rollout"](
                self._x, u, self._F, self._f, self._leak, self._W_in, targets, weights, out
            )
        self._est._warn_if_diverged(out, "in stream", _peak(u[None]))
        return out

    def update(self, frame, plan=None):
        """Advance by one measured frame and return the forecast from there.

        Parameters
        ----------
        frame : array-like of shape (n_features,)
            The newest measured frame.
        plan : array-like of shape (horizon, n_known), default=None
            The known future of the ``known_future`` channels after this frame (only
            for estimators fitted with ``known_future``).

        Returns
        -------
        forecast : ndarray of shape (horizon, n_outputs_), or (n_outputs,) without horizon
            The forecast from this frame on (in the input's units), or, for sequence
            regression, the prediction for this frame.
        """
        plan_std = self._check_plan(plan)
        u = self._advance(frame)
        if self._est.horizon is None:
            y = np.empty(self._W_outT.shape[0])
            self._kernels["readout"](self._x, u, self._W_outT, self._skip, y)
            return y[0] if self._y_1d else y
        outputs = self._outputs
        if self._direct:
            x = self._x if self._past.shape[0] == 1 else self._past[-1 - self._delays].ravel()
            parts = [np.ones(1), x]
            if self._k:
                parts.append(self._frames[-self._k :].ravel())
            if plan_std is not None:
                parts.append(plan_features(plan_std[None], self._est.known_future_degree)[0])
            H = self._est.horizon
            out = (np.concatenate(parts) @ self._readout).reshape(H, outputs.size)
            if self._est.target == "delta":
                out += u[outputs]
            out = out[: self.horizon]
        else:
            targets = weights = None
            if plan_std is not None:
                blend_targets, weights = self._est._plan_blend(plan_std[None], self.horizon)
                targets = blend_targets[0]
            out = self._rollout(u, targets, weights)[:, outputs]
        return out * self._scale[outputs] + self._center[outputs]
