"""ESNRegressor: a leaky-integrator echo state network with a ridge readout.

The estimator holds the parameters, the checks of its data, sequence regression
(``horizon=None``) and the dispatch to its two forecasting strategies, each in a module
of its own: ``_direct.py`` (:class:`~sktactile.esn._direct.DirectStrategy`, the default)
and ``_recursive.py`` (:class:`~sktactile.esn._recursive.RecursiveStrategy`, the
paper's); the stream of each mode is a subclass of :class:`~sktactile.esn.ESNStream`.
"""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.utils.validation import check_is_fitted

from sktactile.esn import _reservoir as reservoir
from sktactile.esn._base import (
    READOUT_CONSTRAINTS,
    ForecastDataMixin,
    SequenceRegressorMixin,
    _BaseESN,
)
from sktactile.esn._direct import DirectStrategy, DirectStream
from sktactile.esn._recursive import RecursiveStrategy, RecursiveStream, reach
from sktactile.esn._stream import ESNStream
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils._conformal import IntervalForecasterMixin
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context


@fill_doc
class ESNRegressor(IntervalForecasterMixin, SequenceRegressorMixin, ForecastDataMixin,
                   DirectStrategy, RecursiveStrategy, _BaseESN):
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
    %(n_reservoir_spectral_radius)s

    input_scaling : float or array-like, default=1.0
        Scale of the uniform input weights: one value, one value per input channel, or
        one value per group of channels (``g`` values split the channels into ``g``
        contiguous equal groups; ``g`` must divide the number of channels).

    %(bias_scaling)s

    leak_rate : float, default=1.0
        Leaking rate ``a`` in ``(0, 1]``; 1 means no leaky integration.

    time_constants : array-like of shape (n_groups,), default=None
        Relative time constants in ``(0, 1]``. The units are split into ``n_groups``
        groups of equal size and group ``k`` leaks at ``leak_rate * time_constants[k]``,
        as in the paper (a few time-constant groups instead of one rate per unit).
        None gives every unit ``leak_rate``.

    %(connectivity)s

    n_layers : int, default=1
        The direct strategy and sequence regression: stacked reservoirs (a deep ESN, Gallicchio et al. 2017). The
        ``n_reservoir`` units are split into ``n_layers`` equal layers (``n_layers``
        must divide ``n_reservoir``): the first is driven by the input, each next one
        by the new state of the one before (within the same step), each with its own
        recurrent weights rescaled to ``spectral_radius``; the readout reads every
        layer's state, at every delay of ``state_delays``. With ``time_constants`` of
        ``n_layers`` values each layer leaks at its own rate (a multi-timescale deep
        reservoir). 1: one reservoir. ``state_delays`` reads one reservoir at several
        past steps; the layers instead filter the input through several reservoirs in
        series, each slower and smoother than the last (see the user guide).

    layer_scaling : float, default=1.0
        Scale of the uniform weights from each layer to the next (``n_layers > 1``).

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

    %(alphas)s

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
        one sequence) held out in turn by ``alpha="auto"`` and ``readout_rank="auto"``
        and, in forecasting mode, by the calibration of :meth:`predict_interval` (with
        ``fit``'s ``groups``: the most folds of whole groups).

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

    readout_rank : int, "auto" or None, default=128
        Direct strategy: the rank of the readout. The ridge readout from the features
        to the ``horizon * n_outputs`` future values is factored in two steps: its
        columns are projected on ``horizon_rank`` shapes over the steps, then the
        coordinates on the shapes are reduced to the ``readout_rank`` leading principal
        directions of their fitted values on the training windows (reduced-rank ridge
        regression; a reduction that would not save weights is not made). The
        forecast is ``features @ readout_ @ readout_basis_`` expanded over
        ``horizon_basis_``: about ``readout_rank * (n_features + horizon_rank *
        n_outputs)`` weights instead of ``n_features * horizon * n_outputs``, and as
        many fewer operations in ``predict`` and in each stream update. The defaults
        (16 shapes, rank 128) keep 1.9 % of the full readout's weights for
        ``ESNRegressor(horizon=300)`` on 39 channels, and forecast as well as the full
        readout on every task of ``benchmarks/bench_forecast_quality.py`` (see the
        user guide). ``"auto"``: the pair (``horizon_rank``, ``readout_rank``) of the
        grids with the fewest weights among those whose held-out error is within
        0.1 % of the least, over the same blocks (or groups) as ``alpha="auto"`` and
        at the alpha chosen for the full readout (each block adds one solve and one
        factoring, from the same Gram matrices); held out over few blocks (two
        trials) it chooses smaller factors than the whole training set supports.
        None: no reduction. The recursive strategy and sequence regression read out
        ``n_outputs`` columns and are never factored.

    %(readout_ranks)s

    horizon_rank : int, "auto" or None, default=16
        Direct strategy: the number of shapes over the horizon that every channel's
        forecast is a combination of (``horizon_basis_``). The first step is a shape
        of its own (the smallest change from the last frame weighs little in the
        steps' variance, yet it is what a controller reads first); the others are the
        leading principal directions over the later steps of the readout's fitted
        values, pooled over the channels. ``"auto"``: chosen with ``readout_rank`` (see
        there); None, or ``horizon`` or more: every step is its own coordinate (no
        projection). 16 shapes suit futures that are smooth over the horizon (touch,
        motion, weather); a signal that oscillates many times within it needs more, or
        the recursive strategy (see Notes).

    %(horizon_ranks)s

    readout_dtype : {"float64", "float32"} or numpy type, default="float64"
        Direct strategy: the precision of the readout's weights (``readout_``, ``readout_basis_``) and
        of its product in ``predict`` and in each stream update; the readout is solved
        in float64 either way. ``"float32"`` halves the readout's bytes, speeds its
        product up and moves the forecasts by a few 1e-6 of the channels' training
        standard deviations at most (on the main job's windows: 3e-6, median 1e-7).

    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier data at each :meth:`partial_fit` call (and at each window a
        learning stream feeds the readout, :meth:`stream`): before a call's sums are
        added, the kept ones are multiplied by it, so that data ``j`` calls old weigh
        ``forgetting_factor ** j`` (a weighted batch ridge; the penalty is not weighed).
        1: nothing is forgotten. Below 1 the model follows a drift, over about ``1 / (1 -
        forgetting_factor)`` calls. :meth:`fit` ignores it.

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

    %(bias_)s

    %(leak_rates_)s

    readout_ : ndarray
        Ridge readout. Sequence regression and the recursive strategy: shape
        ``(1 + n_reservoir [+ n_features_in_], n_outputs_)``, rows the bias, the states
        and (with skip connections) the inputs; with ``target="delta"`` the identity
        that adds the last frame is included. Direct strategy: shape ``(n_features,
        readout_rank_)``, rows the bias, the states at ``state_delays_``, the last
        frames (oldest first) and the plan features of the ``known_future`` channels,
        columns the readout's components; without reduction (``readout_basis_`` None)
        the columns are the coordinates of the forecast themselves (``horizon_rank_ *
        n_outputs_``, or the ``horizon * n_outputs_`` targets, step-major, without
        ``horizon_basis_``), in standardised units.

    readout_basis_ : ndarray of shape (readout_rank_, horizon_rank_ * n_outputs_) or None
        Direct strategy: the components in the coordinates of the forecast
        (orthonormal rows; columns shape-major); None without reduction and in the
        other modes.

    horizon_basis_ : ndarray of shape (horizon, horizon_rank_) or None
        Direct strategy: the shapes over the steps (orthonormal columns) that each
        channel's coordinates weigh: the standardised forecast of a window is
        ``horizon_basis_ @ (features @ readout_ @ readout_basis_).reshape(horizon_rank_,
        n_outputs_)``; None without projection and in the other modes.

    readout_rank_ : int
        Direct strategy: the rank of the readout (``readout_rank``, or the one chosen;
        fewer where the fitted values have lower rank; without reduction the number of
        coordinates or features, whichever is smaller).

    horizon_rank_ : int
        Direct strategy: the number of shapes over the horizon (``horizon`` without
        projection).

    readout_rank_errors_ : ndarray of shape (n_horizon_ranks, n_ranks)
        Held-out squared error (standardised units) of each pair of the grids (rows
        ``horizon_ranks`` below ``horizon``, or the one horizon rank given; columns
        ``readout_ranks``, or the one rank given); only with ``readout_rank="auto"`` or
        ``horizon_rank="auto"`` (direct strategy).

    n_weights_ : int
        Readout weights fitted to the data (``readout_.size``, plus the sizes of
        ``readout_basis_`` and ``horizon_basis_`` for a factored readout).

    nbytes_ : int
        Bytes of the fitted arrays (readout, reservoir weights, standardisation, interval
        calibration): about the size of the pickled model.

    online_nbytes_ : int
        Bytes of what :meth:`fit` and :meth:`partial_fit` keep for the next
        :meth:`partial_fit` call: the readout's sums per held-out block, or, after a fit
        of fewer windows than readout features, the rows themselves (smaller; pickled
        with the model, beside ``nbytes_``).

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

    calibration_ : object or None
        Forecasting mode: the interval calibration of :meth:`predict_interval`, from the
        held-out forecasts of the training windows by the readouts of the other blocks
        (or groups) of ``cv``, kept small (the error scale per step and channel, the
        quantiles of the normalised errors per block of lead times); None where fewer
        than two blocks could be held out.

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
    into its rollout) and forecasts any number of steps from one fitted model. On a
    noise-free generative task the recursive strategy is far ahead: on Mackey-Glass
    (``benchmarks/bench_esn.py``, section 3: 500 units, NRMSE over 84 generated steps,
    mean of five reservoir draws) it gives 2.6e-4, reservoirpy's ESN 1.1e-3, the direct
    strategy 1.6e-2 with the full readout (``horizon_rank=None, readout_rank=None``)
    and 0.21 with the default 16 shapes, which cannot follow a chaotic series over 500
    steps. A recursive rollout that goes more than 10 training standard deviations from the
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
        "n_layers": [Interval(Integral, 1, None, closed="left")],
        "layer_scaling": [Interval(Real, 0, None, closed="left")],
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
        time_constants=None,
        connectivity=0.1,
        n_layers=1,
        layer_scaling=1.0,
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
        self.time_constants = time_constants
        self.connectivity = connectivity
        self.n_layers = n_layers
        self.layer_scaling = layer_scaling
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
        self.readout_rank = readout_rank
        self.readout_ranks = readout_ranks
        self.horizon_rank = horizon_rank
        self.horizon_ranks = horizon_ranks
        self.readout_dtype = readout_dtype
        self.forgetting_factor = forgetting_factor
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
    def _calibration_requirement(self):
        if self.horizon is None:
            return ("intervals are forecast intervals, and horizon=None is sequence "
                    "regression; set horizon")
        return (f"fit holds out at least two blocks of training windows (cv={self.cv}, or "
                "two groups) with futures of horizon steps; give more windows, or fit "
                "with their futures y")

    @property
    def _direct(self):
        return self.horizon is not None and self.strategy == "direct"

    def _chooses_from_data(self):
        return isinstance(self.alpha, str) or (self._direct and self._chooses_readout_factors())

    # ------------------------------------------------------------------ validation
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
            frame) look better than they are on a new recording. In forecasting mode
            the held-out forecasts that calibrate :meth:`predict_interval` come from the
            same folds, with any ``alpha``. Ignored by sequence regression with a
            numeric ``alpha``, and with a single group. In a search, route it with scikit-learn's
            metadata routing (``set_fit_request(groups=True)``).

        Returns
        -------
        self : object
            Fitted estimator.
        """
        return ridge.fit_keeping_sums(self, X, y, groups)

    # the parameters that only some modes read: (the parameters, the modes that read them)
    _MODE_PARAMETERS = (
        (("n_readout_frames", "state_delays", "input_alpha_ratio", "readout_rank",
          "readout_ranks", "horizon_rank", "horizon_ranks", "readout_dtype"),
         "the direct strategy (horizon set, strategy='direct')"),
        (("skip_connections",),
         "the recursive strategy and sequence regression (strategy='recursive', or "
         "horizon=None)"),
        (("strategy", "target"), "forecasting (horizon set)"),
        (("known_future_degree",), "the direct strategy with known_future"),
    )

    def _mode(self):
        if self.horizon is None:
            return "regression"
        return "direct" if self.strategy == "direct" else "recursive"

    def _warn_ignored_parameters(self):
        """Warn of each parameter set away from its default that this mode does not read
        (as scikit-learn's LogisticRegression warns of ``l1_ratio``)."""
        mode = self._mode()
        reads = {
            "the direct strategy (horizon set, strategy='direct')": mode == "direct",
            "the recursive strategy and sequence regression (strategy='recursive', or "
            "horizon=None)": mode in ("recursive", "regression"),
            "forecasting (horizon set)": mode != "regression",
            "the direct strategy with known_future": (mode == "direct"
                                                      and self.known_future is not None),
        }
        defaults = type(self)().get_params()
        here = {"direct": "the direct strategy", "recursive": "strategy='recursive'",
                "regression": "sequence regression (horizon=None)"}[mode]
        if self.n_layers == 1 and self.layer_scaling != defaults["layer_scaling"]:
            warnings.warn(
                f"layer_scaling={self.layer_scaling!r} is only read by a deep reservoir "
                "(n_layers > 1); it has no effect with n_layers=1.", UserWarning,
                stacklevel=4)
        for names, modes in self._MODE_PARAMETERS:
            if reads[modes]:
                continue
            for name in names:
                value, default = getattr(self, name), defaults[name]
                same = (np.array_equal(np.asarray(value, dtype=object),
                                       np.asarray(default, dtype=object))
                        if np.ndim(value) or np.ndim(default) else value == default)
                if not same:
                    warnings.warn(
                        f"{name}={value!r} is only read by {modes}; it has no effect with "
                        f"{here}.", UserWarning, stacklevel=4)

    def _check_layers(self):
        """Refuse a deep reservoir where it is not built (before any work)."""
        if self.n_layers == 1:
            return
        if self._mode() == "recursive":
            raise ValueError(
                f"n_layers={self.n_layers} (a deep reservoir) is built for the direct "
                "strategy and sequence regression; the recursive strategy folds its "
                "readout into one reservoir update (strategy='recursive'). Set n_layers=1 "
                "or strategy='direct'.")
        if self.n_reservoir % self.n_layers:
            raise ValueError(
                f"n_layers={self.n_layers} splits the n_reservoir={self.n_reservoir} units "
                "into equal layers: n_layers must divide n_reservoir.")

    def _fit(self, X, y, groups, keep_sums=False):
        self._warn_ignored_parameters()
        if self.alpha_per_step and not (self._direct and isinstance(self.alpha, str)):
            raise ValueError(
                "alpha_per_step=True chooses one alpha per block of forecast steps and "
                'needs horizon set, strategy="direct" and alpha="auto"; got '
                f"horizon={self.horizon!r}, strategy={self.strategy!r}, alpha={self.alpha!r}."
            )
        S, P, targets, y_1d = self._validate_fit_data(X, y)
        # the factored readout of an earlier direct fit, gone before another mode's fit;
        # its factors are None in every mode but the direct one (which sets them)
        for name in ("readout_rank_", "horizon_rank_", "readout_rank_errors_", "calibration_"):
            self.__dict__.pop(name, None)
        self.readout_basis_ = self.horizon_basis_ = None
        # forecasting holds out folds even with a numeric alpha: the interval calibration
        folds = self._group_folds(groups, S.shape[0], always=self.horizon is not None)
        C = S.shape[2]
        tc = self._check_time_constants()
        self._check_layers()
        rng = self._rng()
        self._draw_reservoir(C, rng, tc, self.n_layers, self.layer_scaling)
        if self.horizon is None:
            self._fit_standardizer(S.reshape(-1, C))
            readout, blocks = self._fit_regression(self._standardize(S), targets, rng, folds)
            self.readout_ = readout[:, 0] if y_1d else readout
            self.n_outputs_ = targets.shape[2]
        else:
            self._fit_standardizer(S.reshape(-1, C))
            U = self._standardize(S)
            self.n_outputs_ = self.output_channels_.size
            if self._direct:
                blocks = self._fit_direct(U, P, rng, folds, keep_sums)
            else:
                blocks = self._fit_recursive(U, P, rng, folds, keep_sums)
        if keep_sums:
            self._online = ridge.OnlineSums(blocks, self.cv, groups, folds, rng)
            self._online.fixed_alpha = (not self._direct and self.horizon is not None
                                        and isinstance(self.alpha, str)
                                        and P is not None and S.shape[0] >= 2)
        self._set_size()
        return self

    def _fit_regression(self, U, targets, rng, folds=None):
        n, T, _ = U.shape
        sums = self._block_sums(n, max(T - self.n_warmup, 0), folds)
        self._teacher_forced_rows(U, targets, rng, sums)
        return self._solve_readout(sums.sums(), "training steps"), sums.sums()

    @_fit_context(prefer_skip_nested_validation=True)
    @fill_doc
    def partial_fit(self, X, y=None, groups=None):
        """Fit the readout on one more part of the training data.

        The first call fits as :meth:`fit` does (and draws the reservoir, sets the
        standardisation, the horizon basis, the factors' ranks and the penalty ratio)
        and keeps the readout's sums per held-out block; each later call adds the sums
        of its windows (after weighing the earlier ones by ``forgetting_factor``) and
        solves the readout again from all of them. With ``alpha="auto"`` and ``groups``
        (independent trials or recordings), ``alpha`` (and the penalty ratio, and the
        alphas of ``alpha_per_step``) is chosen again from the accumulated held-out sums;
        without ``groups`` the fitted choice stays: a later call's windows overlap their
        neighbours in the earlier calls, and holding them out against those leaks (on a
        seismogram, re-choosing by call made the online error 31 % worse than the static
        model's, keeping the alpha 2 % better; ``benchmarks/bench_online.py``). What the
        first call fixed
        stays: with ``standardize=False`` (or parts that share the first's scaling),
        ``noise=0`` and ``horizon_rank=None``, the readout after ``k`` calls equals the
        readout of :meth:`fit` on the ``k`` parts at once with a numeric ``alpha`` (to
        round-off); with a horizon basis, it is the ridge on the targets' coordinates on
        the first call's basis. A later call's rows are held out as one block (each call
        in turn, or each of its ``groups``). A call of a few windows with the fitted
        choice kept (no ``groups``, ``forgetting_factor=1``; direct strategy, no
        ``"auto"`` ranks) updates the readout by the Woodbury identity from the
        inverse Gram matrix kept by the call before, the same readout to round-off; a
        reduced rank (the default ``readout_rank=128``) is then reduced again, an
        eigendecomposition: for the main job's model 29 ms with the default, 0.7 ms with
        ``readout_rank=None`` (see the :ref:`User Guide <online>`). The recursive
        strategy keeps the
        first call's open-loop choice of ``alpha``, and the interval calibration is the
        first call's (adapt it in the stream with ``adaptation_rate``). :meth:`fit`
        starts over.

        %(partial_fit_after_fit)s

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences, as in :meth:`fit` (the fitted channels).
        y : array-like, default=None
            Targets or futures, as in :meth:`fit`.
        %(partial_fit_sequence_groups)s

        Notes
        -----
        The kept sums are ``(D**2 + D * n_targets)`` numbers per block (``D`` the readout
        features; ``n_targets`` the coordinates of the targets: ``horizon_rank_ *
        n_outputs_`` with a horizon basis, ``horizon * n_outputs_`` without), and, after
        a call of a few windows, the inverse (``D**2``) and the readout's coordinates;
        pickled with the model; ``online_nbytes_`` gives their size.
        """
        if ridge.is_first_partial_fit(self, "readout_"):
            return ridge.fit_keeping_sums(self, X, y, groups)
        self._partial_fit(X, y, groups)
        self.online_nbytes_ = self._online.nbytes
        return self

    def _partial_fit(self, X, y, groups):
        if self._direct and self.alpha_per_step and self.horizon_basis_ is not None:
            raise ValueError(
                "alpha_per_step=True chooses an alpha per block of forecast steps, which "
                "the later partial_fit calls cannot do on the horizon basis "
                f"(horizon_rank={self.horizon_rank!r}): set horizon_rank=None to learn in "
                "parts with alpha_per_step."
            )
        S, P, targets, _ = self._validate_fit_data(X, y, reset=False)
        n = S.shape[0]
        if groups is not None:
            ridge.group_folds(groups, n, self.cv)  # the label check
        U = self._standardize(S)
        online = self._online
        online.rechoose = groups is not None
        turn = (online.n_calls, dict(online.block_of_label))
        try:
            if self._direct:
                steps = self._direct_partial_rows(U, P)  # checked before the turn advances
                self._partial_direct(U, steps, online.call_blocks(n, groups), online.rng)
            elif self.horizon is None:
                sums = self._block_sums(n, max(S.shape[1] - self.n_warmup, 0),
                                        online.call_blocks(n, groups))
                self._teacher_forced_rows(U, targets, online.rng, sums)
                online.add_call(sums.by_block(), self.forgetting_factor)
                blocks = online.sums()
                readout = (self._solve_readout(blocks, "training steps") if online.rechoose
                           else ridge.ridge_solve(sum(b[0] for b in blocks),
                                                  sum(b[1] for b in blocks), self.alpha_))
                self.readout_ = readout[:, 0] if self.readout_.ndim == 1 else readout
            else:
                sums = self._teacher_forced_sums(U, online.call_blocks(n, groups), online.rng)
                online.add_call(sums, self.forgetting_factor)
                self._solve_recursive_online()
        except ValueError:
            online.n_calls, online.block_of_label = turn  # nothing was added
            raise
        self._set_size()

    def _block_sums(self, n, rows_per_sequence, folds, n_blocks=None):
        """Fold sums of ``n`` sequences' readout rows (sequence-major): ``cv`` contiguous
        blocks for ``alpha="auto"`` (one for a number; ``n_blocks`` if given), or each row
        in its sequence's fold.
        """
        n_blocks = self._n_blocks() if n_blocks is None else n_blocks
        return ridge.BlockSums(n * rows_per_sequence, n_blocks,
                               None if folds is None else np.repeat(folds, rows_per_sequence))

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

    def final_states(self, X):
        """The reservoir state after each sequence of ``X``, run from the zero state.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Input sequences (the fitted channels, in their units).

        Returns
        -------
        states : ndarray of shape (n_reservoir,) or (n_sequences, n_reservoir)
            What :meth:`rollout` starts from (``initial_states``), and what a stream
            holds (:attr:`ESNStream.state`) after the same frames.
        """
        check_is_fitted(self)
        X3, was_2d = self._validate_X(X, reset=False)
        states = self._final_states(self._standardize(X3))
        return states[0] if was_2d else states

    def rollout(self, X, n_steps=None, *, blend=None, blend_weights=None,
                initial_states=None):
        """Open-loop forecast after each primer, its first steps pulled toward ``blend``.

        The recursive strategy's rollout (as :meth:`predict` forecasts), with a hook
        into the loop: the readout ``y`` of a step ``h`` below ``blend.shape[1]`` is
        replaced by ``y + blend_weights[h] * (blend[:, h] - y)`` (per channel) before it
        is stored and fed back, so the correction carries through the later steps. It
        is how :class:`~sktactile.fusion.WeightedFusion` feeds its audio forecasts back
        into the tactile rollout; without ``blend`` it is :meth:`predict`'s forecast.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_features) or (n_sequences, n_steps, n_features)
            Primers (the fitted channels, in their units).
        n_steps : int, default=None
            Steps to forecast; None: ``horizon``.
        blend : array-like of shape (n_sequences, n_blend, n_features), default=None
            Values (in the input's units) that the first ``n_blend`` steps are pulled
            toward; ``(n_blend, n_features)`` for a 2-D ``X``.
        blend_weights : array-like of shape (n_blend, n_features), default=None
            Weight of ``blend`` at each of its steps and channels, in ``[0, 1]`` (0 leaves
            a step as the readout gives it, 1 replaces it); required with ``blend``.
        initial_states : array-like of shape (n_sequences, n_reservoir), default=None
            The states after each primer, :meth:`final_states` of ``X`` (so that several
            rollouts from the same primers run them once); None: computed here.

        Returns
        -------
        y_pred : ndarray of shape (n_sequences, n_steps, n_features)
            The forecast of every input channel (the rollout feeds back all of them);
            ``(n_steps, n_features)`` for a 2-D ``X``.
        """
        check_is_fitted(self)
        if self.horizon is None or self._direct or self.known_future_.size:
            raise ValueError(
                "rollout needs a forecaster of the recursive strategy without known_future "
                f"(horizon set, strategy='recursive'); this one has horizon={self.horizon!r}, "
                f"strategy={self.strategy!r}, known_future={self.known_future!r}."
            )
        X3, was_2d = self._validate_X(X, reset=False)
        n, _, C = X3.shape
        H = self.horizon if n_steps is None else n_steps
        if isinstance(H, bool) or not isinstance(H, Integral) or H < 1:
            raise ValueError(f"n_steps must be a positive integer or None; got {n_steps!r}.")
        targets = weights = None
        if blend is not None or blend_weights is not None:
            targets, weights = self._check_blend(blend, blend_weights, n, C, was_2d)
        U = self._standardize(X3)
        if initial_states is None:
            x = self._final_states(U)
        else:
            x = np.asarray(initial_states, dtype=np.float64)
            if was_2d and x.ndim == 1:
                x = x[None]
            if x.shape != (n, self.n_reservoir) or not np.all(np.isfinite(x)):
                raise ValueError(
                    f"initial_states must be finite, of shape ({n}, {self.n_reservoir}) (the "
                    f"final_states of X); got {x.shape}."
                )
        pred = self._rollout_from(x, U[:, -1], int(H), None, targets, weights)
        self._warn_if_diverged(pred, "in rollout", reach(U, targets, weights))
        pred *= self.scale_
        pred += self.center_
        return pred[0] if was_2d else pred

    def _check_blend(self, blend, blend_weights, n, C, was_2d):
        """Standardised blend targets (n, n_blend, C) and their weights (n_blend, C)."""
        if blend is None or blend_weights is None:
            raise ValueError("blend and blend_weights go together: give both or neither.")
        targets = np.asarray(blend, dtype=np.float64)
        if was_2d and targets.ndim == 2:
            targets = targets[None]
        weights = np.asarray(blend_weights, dtype=np.float64)
        if targets.ndim != 3 or targets.shape[0] != n or targets.shape[2] != C:
            raise ValueError(
                f"blend must have shape ({n}, n_blend, {C}) (per primer, step and channel); "
                f"got {np.shape(blend)}."
            )
        if weights.shape != targets.shape[1:]:
            raise ValueError(
                f"blend_weights must have shape {targets.shape[1:]} (n_blend, n_features), "
                f"as blend's steps and channels; got {weights.shape}."
            )
        if not (np.all(weights >= 0) and np.all(weights <= 1)):
            raise ValueError("blend_weights must lie in [0, 1].")
        if not np.all(np.isfinite(targets)):
            raise ValueError("blend contains NaN or infinity.")
        targets = (targets - self.center_) / self.scale_
        return np.ascontiguousarray(targets), np.ascontiguousarray(weights)

    def _forecast(self, X3):
        """Forecast ``horizon`` steps after each sequence of X3, in the input's units."""
        known = self.known_future_
        plan = None
        if known.size:
            X3, plan_raw = self._split_plan(X3, known, where="in predict")
            plan = (plan_raw - self.center_[known]) / self.scale_[known]
        if self._direct:
            return self._forecast_direct(X3, plan)
        return self._forecast_recursive(X3, plan)

    def _regress(self, U):
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        n, T, C = U.shape
        K = self.n_outputs_
        out = np.empty((n, T, K))
        kernels = reservoir.numba_kernels()
        readout = self._readout_2d()
        layers = self._layers()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH and layers is None:
            kernels["regress_batch"](
                U, W, W_in, b, leak, np.ascontiguousarray(readout.T),
                self.skip_connections, out,
            )
            return out
        N = self.n_reservoir
        per_chunk = max(1, reservoir._CHUNK_ROWS // T)
        for s in range(0, n, per_chunk):
            Uc = U[s : s + per_chunk]
            states = reservoir.run_states_numpy(Uc, W, W_in, b, leak, layers=layers)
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
    def stream(self, horizon=None, *, coverage=0.9, adaptation_rate=0.0, n_warmup=0,
               learning_period=None):
        """Return a stateful object for real-time use, one frame at a time.

        Parameters
        ----------
        horizon : int, default=None
            Steps to forecast at each update; defaults to the fitted ``horizon`` (the
            direct strategy forecasts at most the fitted ``horizon``).

        coverage : float, default=0.9
            Coverage of the intervals that ``update(frame, return_interval=True)``
            returns with each forecast (calibrated as :meth:`predict_interval`'s, whose
            interval they equal without adaptation; only for the calibrated steps).

        adaptation_rate : float, default=0.0
            Step ``gamma`` of adaptive conformal inference (Gibbs and Candès, 2021):
            after each frame, the miscoverage level of lead time ``k`` moves by
            ``gamma * (1 - coverage - err)``, ``err`` the fraction of channels the
            interval of the forecast made ``k`` frames before missed at this frame, so
            that the coverage holds when the data drift from the training data. 0: no
            adaptation (the static interval). A few hundredths follow a drift within
            about ``1 / gamma`` frames.

        n_warmup : int, default=0
            Frames after :meth:`~ESNStream.reset` whose forecasts do not adapt the
            intervals (the reservoir's washout: those forecasts come from a primer
            shorter than the training ones), nor, with ``learning_period``, are learnt.

        learning_period : int, default=None
            After :meth:`partial_fit`: the stream learns as it goes, on a copy of the
            estimator (``stream.estimator_``). Direct strategy: each window whose future
            has now been measured (the features of the forecast made ``horizon`` frames
            ago, the frames since) is added to the readout's sums, as a
            :meth:`partial_fit` call of that one window (weighing the earlier data by
            ``forgetting_factor``), and the readout is solved again every
            ``learning_period`` windows; its readout after ``n`` learnt windows equals
            the one of ``partial_fit`` called on each of those windows (their primers
            all the frames since the :meth:`~ESNStream.reset`) when the solve falls on
            the same window. Recursive strategy: each frame's teacher-forced row (the
            state and frame before it -> it) is added the same way, and the one-step
            readout solved every ``learning_period`` rows (with the first call's
            ``alpha_``). Adding is a fraction of a millisecond; a solve costs what a
            :meth:`partial_fit` call's does: choose the period for the budget per frame
            (:ref:`online`). None: the readout stays.

        Returns
        -------
        stream : ESNStream
            ``stream.update(frame)`` advances the reservoir by one measured frame of shape
            ``(n_features,)`` and returns the forecast ``(horizon, n_outputs_)`` from
            there (``horizon=None`` estimators return the prediction ``(n_outputs,)``
            for this frame); with ``known_future``, ``stream.update(frame, plan)`` takes
            the plan ``(horizon, n_known)`` of the steps after the frame.
            ``stream.update(frame, return_interval=True)`` returns ``(forecast,
            interval)``, the interval ``(horizon, n_outputs_, 2)``.
            ``stream.reset()`` starts over. After the frames of a primer, the forecast
            equals ``predict`` on that primer (and its interval, without adaptation,
            ``predict_interval``).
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
        intervals = conformal.check_stream_intervals(
            getattr(self, "calibration_", None), horizon, coverage, adaptation_rate, n_warmup)
        if learning_period is not None:
            if not isinstance(learning_period, Integral) or learning_period < 1:
                raise ValueError(
                    f"learning_period must be a positive integer; got {learning_period!r}.")
            if self.horizon is None:
                raise ValueError(
                    "A stream learns a forecaster's readout (learning_period); this "
                    "estimator has horizon=None (sequence regression): learn it with "
                    "partial_fit instead."
                )
            if self.alpha_per_step and self.horizon_basis_ is not None:
                raise ValueError(
                    "alpha_per_step=True with a horizon basis cannot be learnt in parts "
                    "(see partial_fit): set horizon_rank=None.")
        if self.horizon is None:
            out = RegressionStream(self, horizon)
        else:
            stream = DirectStream if self._direct else RecursiveStream
            out = stream(self, horizon, intervals, learning_period, n_warmup)
        self._warm_up_stream(out if learning_period is None else None, horizon, intervals)
        return out

    def _warm_up_stream(self, stream, horizon, intervals):
        """One update of ``stream`` (then reset), or of a throwaway stream like it when it
        learns, so that its first real update does not pay for loading the compiled
        kernels from Numba's disk cache (about 150 ms in a fresh process, e.g. after
        loading a saved model) and for its first touch of its buffers; later calls cost
        one update."""
        import copy

        scratch = stream
        if scratch is None:
            kind = DirectStream if self._direct else RecursiveStream
            scratch = kind(self, horizon, copy.deepcopy(intervals), None, 0)
        known = self.known_future_
        plan = (np.broadcast_to(self.center_[known], (scratch._plan_steps(), known.size))
                if known.size else None)
        frame = self.center_
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            scratch.update(frame, plan, return_interval=intervals is not None)
            if self.horizon is not None and not self._direct and plan is None:
                # the blended rollout's kernel (the fusion's stream feeds back through it)
                zeros = np.zeros((1, frame.size))
                scratch.update(frame, blend=zeros + frame, blend_weights=zeros)
        scratch.reset()




class RegressionStream(ESNStream):
    """The stream of sequence regression: the readout of the state after each frame."""

    def __init__(self, estimator, horizon):
        super().__init__(estimator, horizon)
        self._W_outT = np.ascontiguousarray(estimator._readout_2d().T)
        self._skip = bool(estimator.skip_connections)
        self._y_1d = estimator.readout_.ndim == 1

    def _forecast(self, u, plan_std):
        y = np.empty(self._W_outT.shape[0])
        self._kernels["readout"](self._x, u, self._W_outT, self._skip, y)
        return y[0] if self._y_1d else y
