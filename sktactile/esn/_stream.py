"""ESNStream: the real-time driver of a fitted ESNRegressor, one frame at a time.

What every mode shares lives here (the reservoir state, the last frames and past states,
checks of a frame and of a plan); what a forecast is made of lives with its strategy:
``_direct.DirectStream``, ``_recursive.RecursiveStream``, and
``_regressor.RegressionStream`` for sequence regression.
"""

import copy

import numpy as np

from sktactile.esn import _reservoir as reservoir
from sktactile.utils._docstrings import fill_doc


class ESNStream:
    """Real-time driver of a fitted :class:`ESNRegressor` (see :meth:`ESNRegressor.stream`).

    Parameters
    ----------
    estimator : ESNRegressor
        A fitted estimator.
    horizon : int or None
        Steps forecast at each update (None for sequence regression).
    intervals : object, default=None
        The intervals of the forecasts, static or adapted online (made by
        :meth:`ESNRegressor.stream` from ``coverage`` and ``adaptation_rate``); None
        without.
    learning_period : int, default=None
        Learn as the frames come, solving the readout every ``learning_period`` rows
        (see :meth:`ESNRegressor.stream`), on a copy of the estimator; None: the
        readout stays.

    Attributes
    ----------
    n_seen : int
        Frames received since creation or the last :meth:`reset`.
    n_learnt : int
        Rows (windows, or frames of the recursive strategy) learnt, with
        ``learning_period``.
    state : ndarray of shape (n_reservoir,)
        Current reservoir state (a copy).
    coverage : float or None
        The coverage of the intervals (None without).
    miscoverage : ndarray of shape (horizon,) or None
        The miscoverage level of each lead time: ``1 - coverage``, or adapted online.
    """

    def __init__(self, estimator, horizon, intervals=None, learning_period=None):
        if learning_period is not None:
            if getattr(estimator, "_online", None) is None:
                raise ValueError(
                    "A stream learns into the readout's sums that fit and partial_fit "
                    "keep; this model keeps none (fitted by an earlier version): refit "
                    "it, then ask for stream(learning_period=...)."
                )
            estimator = copy.deepcopy(estimator)  # the stream learns on its own copy
        self.learning_period = learning_period
        self.n_learnt = 0
        self._est = estimator
        self._intervals = intervals
        self._W = estimator.W_
        self._W_in = estimator.W_in_
        self._b = estimator.bias_
        self._leak = estimator.leak_rates_
        self._center = estimator.center_
        self._scale = estimator.scale_
        self._n_features = estimator.n_features_in_
        self._k = getattr(estimator, "n_readout_frames_", 0)
        # states kept for the direct readout: _past[-1 - d] is the state d steps ago
        self._delays = getattr(estimator, "state_delays_", np.zeros(1, dtype=np.intp))
        self._known = getattr(estimator, "known_future_", np.empty(0, dtype=np.intp))
        self._outputs = getattr(estimator, "output_channels_", None)
        self._kernels = reservoir.numba_kernels()
        self._layers = estimator._layers()  # a deep reservoir's layer bounds, or None
        self.horizon = horizon
        self.reset()

    def reset(self):
        """Forget every frame: zero state."""
        self._x = np.zeros(self._W.shape[0])
        self._tmp = np.empty_like(self._x)
        self._frames = np.zeros((max(self._k, 1), self._n_features))
        self._past = np.zeros((int(self._delays[0]) + 1, self._W.shape[0]))
        self.n_seen = 0
        if getattr(self, "_intervals", None) is not None:
            self._intervals.reset()
        return self

    @property
    def estimator_(self):
        """The estimator the stream forecasts with.

        With ``learning_period``, a copy of the fitted estimator that learns.
        """
        return self._est

    def _learn_row(self, z, y):
        """Add the readout row ``z -> y`` (standardised) to the kept sums as a call of its
        own; solve every ``learning_period`` rows. The fitted alpha stays: a stream's rows
        overlap their neighbours, so holding them out would leak."""
        est = self._est
        online = est._online
        online.add_row(int(online.call_blocks(1)[0]), z, y, est.forgetting_factor)
        online.rechoose = False
        self.n_learnt += 1
        if self.n_learnt % self.learning_period == 0:
            self._solve_learnt()
            est._set_size()
            self._set_readout()

    def _solve_learnt(self):
        """Solve the estimator's readout from its kept sums: set by each mode that learns."""
        raise NotImplementedError

    def _set_readout(self):
        """Read the estimator's readout into the stream's arrays: set by each mode that
        learns."""
        raise NotImplementedError

    @property
    def coverage(self):
        """The coverage of the intervals (``stream(coverage=...)``); None without."""
        return None if self._intervals is None else self._intervals.coverage

    @property
    def miscoverage(self):
        """The miscoverage level ``alpha`` of each lead time, shape (horizon,).

        ``1 - coverage`` without adaptation; adapted online (adaptive conformal
        inference) with ``stream(adaptation_rate=...)``. None without intervals.
        """
        return None if self._intervals is None else self._intervals.miscoverage.copy()

    @property
    def state(self):
        """The current reservoir state (a copy), shape (n_reservoir,)."""
        return self._x.copy()

    def _plan_steps(self):
        """Steps of the plan that :meth:`update` takes with ``known_future``."""
        return self.horizon

    def _check_plan(self, plan):
        if not self._known.size:
            if plan is not None:
                raise ValueError("plan is only taken by estimators fitted with known_future.")
            return None
        H = self._plan_steps()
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
                f"frame must have shape ({self._n_features},) (the channels the model was "
                f"fitted on); got {u.shape}."
                + (" If these are raw taxels, fit the model as a pipeline, e.g. "
                   "sktactile.pipeline.make_pipeline(TekscanSectioner(), estimator): its "
                   "stream() sections each frame." if u.size > self._n_features else "")
            )
        if not np.all(np.isfinite(u)):
            raise ValueError("frame contains NaN or infinity.")
        u = (u - self._center) / self._scale
        if self._layers is None:
            self._kernels["advance"](self._x, u, self._W, self._W_in, self._b, self._leak,
                                     self._tmp)
        else:
            self._kernels["advance_layers"](self._x, u, self._W, self._W_in, self._b,
                                            self._leak, self._layers, self._tmp)
        self._x[:] = self._tmp
        self._frames[:-1] = self._frames[1:]
        self._frames[-1] = u
        if self._past.shape[0] > 1:
            self._past[:-1] = self._past[1:]
            self._past[-1] = self._x
        self.n_seen += 1
        return u

    @fill_doc
    def update(self, frame, plan=None, *, return_interval=False, blend=None,
               blend_weights=None):
        """Advance by one measured frame and return the forecast from there.

        Parameters
        ----------
        %(stream_frame_plan)s
        return_interval : bool, default=False
            Also return the forecast's interval at the stream's ``coverage``: the one
            of ``predict_interval`` without adaptation, adapted online with
            ``adaptation_rate`` (see :meth:`ESNRegressor.stream`).
        blend, blend_weights : array-like of shape (n_blend, n_features), default=None
            The recursive strategy only: the first ``n_blend`` steps of the rollout are
            pulled toward ``blend`` (in the input's units) by ``blend_weights`` (in
            ``[0, 1]``), as :meth:`ESNRegressor.rollout` does; how
            :class:`~sktactile.fusion.FusionStream` feeds its audio forecasts back.

        Returns
        -------
        forecast : ndarray of shape (horizon, n_outputs_), or (n_outputs,) without horizon
            The forecast from this frame on (in the input's units), or, for sequence
            regression, the prediction for this frame.
        interval : ndarray of shape (horizon, n_outputs_, 2)
            Lower and upper bounds (only with ``return_interval=True``).
        """
        plan_std = self._check_plan(plan)
        blend_std = (None if blend is None and blend_weights is None
                     else self._check_stream_blend(blend, blend_weights, plan_std))
        if return_interval and self._intervals is None:
            raise ValueError(
                "This stream has no interval calibration: the forecaster has none for its "
                f"steps ({self._est._calibration_requirement})."
            )
        u = self._advance(frame)
        forecast = self._forecast(u, plan_std) if blend_std is None else \
            self._forecast_blended(u, *blend_std)
        intervals = self._intervals
        if intervals is None:
            return forecast
        measured = (u[self._outputs] * self._scale[self._outputs] + self._center[self._outputs]
                    if intervals.adaptation_rate > 0 else None)
        interval = intervals.step(measured, forecast, self.n_seen > intervals.n_warmup,
                                  return_interval)
        return (forecast, interval) if return_interval else forecast

    def _check_stream_blend(self, blend, blend_weights, plan_std):
        """Standardised (targets, weights) of ``update``'s blend (recursive streams)."""
        raise ValueError(
            "blend is taken by the streams of the recursive strategy only "
            "(ESNRegressor(strategy='recursive')): the others do not feed their "
            "forecast back."
        )

    def _forecast(self, u, plan_std):
        """The output after the frame ``u`` (standardised) was fed: set by each mode."""
        raise NotImplementedError
