"""sktime's forecasting interface for the library's window forecasters (the "sktime" extra).

:class:`TactileForecaster` is an sktime forecaster (a
:class:`sktime.forecasting.base.BaseForecaster`) made of any window forecaster of the
library (:class:`~sktactile.esn.ESNRegressor`,
:class:`~sktactile.baselines.LaggedRidgeForecaster`,
:class:`~sktactile.baselines.RepeatLastForecaster`,
:class:`~sktactile.nvar.NVARForecaster`, ...): ``fit(y, fh=...)`` cuts primer/future
windows from the series ``y`` (:func:`~sktactile.preprocessing.make_windows`) and fits a
clone of the forecaster on them with ``horizon = max(fh)``; ``predict`` forecasts from
the last ``n_primer`` observations; ``predict_interval`` gives the forecaster's conformal
intervals in sktime's format; ``update`` moves the cutoff and the primer (and, with
``update_params=True``, learns from the new windows by the forecaster's ``partial_fit``).

sktime is imported by this module only: ``import sktactile`` does not need it.
"""

import numpy as np
import pandas as pd
from sklearn.base import clone

from sktactile.preprocessing import make_windows, window_starts
from sktactile.utils import import_optional_dependency

__all__ = ["TactileForecaster"]

BaseForecaster = import_optional_dependency(
    "sktime.forecasting.base", purpose="sktime's forecasting interface (sktactile.sktime)"
).BaseForecaster


class TactileForecaster(BaseForecaster):
    """An sktime forecaster from a window forecaster of sktactile.

    sktime forecasts one series from its past (``fit(y, fh=...)``, ``predict()``);
    sktactile's forecasters learn from windows, each a primer of ``n_primer`` steps
    followed by the ``horizon`` steps that follow it. This adapter joins the two: ``fit``
    cuts windows of ``n_primer + max(fh)`` steps from ``y`` (one every ``stride`` steps,
    the last one ending at the last observation), fits a clone of ``estimator`` with
    ``horizon = max(fh)`` on them, and ``predict`` forecasts from the last ``n_primer``
    observations, keeping the steps of ``fh``. The channels of a multivariate ``y`` (a
    DataFrame) are forecast together, as the estimator's channels; a univariate ``y``
    (a Series) is one channel.

    Parameters
    ----------
    estimator : estimator, default=None
        A window forecaster with a ``horizon`` parameter, ``fit(X, y)`` on primers
        ``(n_windows, n_primer, n_channels)`` and futures ``(n_windows, horizon,
        n_channels)``, ``predict`` and ``predict_interval``: an
        :class:`~sktactile.esn.ESNRegressor` (its ``horizon`` set by ``fit``), a
        :class:`~sktactile.baselines.LaggedRidgeForecaster`,
        :class:`~sktactile.baselines.RepeatLastForecaster` or
        :class:`~sktactile.nvar.NVARForecaster`. It is cloned, never fitted in place.
        None: ``LaggedRidgeForecaster()``, deterministic and with nothing to tune by
        hand (its lags and ridge strength are chosen by held-out error).
    n_primer : int, default=150
        Primer length in steps: the observations each forecast reads (those before the
        cutoff, for ``predict``), as in :func:`~sktactile.preprocessing.make_windows`.
    stride : int, default=1
        Steps between the starts of consecutive training windows, as in
        :func:`~sktactile.preprocessing.make_windows`; the windows are placed so that
        the last one ends at the last observation of ``y``.

    Attributes
    ----------
    estimator_ : estimator
        The fitted clone of ``estimator``, with ``horizon = max(fh)``.
    horizon_ : int
        The steps the fitted estimator forecasts: the largest step of ``fh``.
    n_windows_ : int
        Windows the estimator has learnt from (those of ``fit``, and those that
        ``update`` gave to its ``partial_fit``).
    primer_ : ndarray of shape (n_primer, n_channels)
        The last ``n_primer`` observations: the primer of the next forecast.
    cutoff : pandas index
        sktime's cutoff: the time of the last observation seen.

    See Also
    --------
    sktactile.preprocessing.make_windows : The windows cut from ``y``.
    sktactile.model_selection.backtest : Rolling-origin backtests of a window forecaster.

    Notes
    -----
    sktime's tags: ``capability:multivariate`` (uni- and multivariate ``y``),
    ``capability:pred_int`` (``predict_interval``, ``predict_quantiles``), and
    ``capability:update``; ``capability:exogenous`` is False (``X`` is accepted and
    ignored), ``requires-fh-in-fit`` is True (the horizon is fitted), and
    ``capability:insample`` is False (only steps after the cutoff; sktime refuses an
    in-sample ``fh``). Missing values are refused (``capability:missing_values``
    False).

    ``update(y, update_params=False)`` moves the cutoff and the primer to the new
    observations, the fitted model unchanged. ``update(y, update_params=True)``
    (sktime's default) also gives the windows that end in the new observations to the
    estimator's ``partial_fit``, which continues from the fitted model (its scaling,
    lags and choices as fitted; see the estimators' ``partial_fit``): no refit, and no
    need to keep the whole series. An estimator without ``partial_fit``
    (:class:`~sktactile.baselines.RepeatLastForecaster`) learns nothing from data, and
    its fit stays.

    The intervals are the estimator's conformal intervals (see the :ref:`User Guide
    <intervals>`): ``predict_interval(coverage=c)`` is ``estimator_.predict_interval(
    primer_, coverage=c)`` at the steps of ``fh``, and ``predict_quantiles(alpha=a)``
    reads the central interval of coverage ``|1 - 2a|``.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> from sktactile.sktime import TactileForecaster
    >>> t = np.arange(400) * 0.1
    >>> y = pd.DataFrame({"force": np.sin(t), "cop_x": np.cos(0.5 * t)})
    >>> forecaster = TactileForecaster(n_primer=40).fit(y, fh=[1, 5, 10])
    >>> forecaster.predict().shape
    (3, 2)
    >>> bounds = forecaster.predict_interval(coverage=0.9)  # (variable, coverage, bound)
    >>> bounds.shape
    (3, 4)
    >>> bool((bounds["force", 0.9, "lower"] <= forecaster.predict()["force"]).all())
    True
    """

    _tags = {
        "authors": ["sktactile developers"],
        "maintainers": ["sktactile developers"],
        "python_dependencies": None,
        "capability:multivariate": True,
        "capability:exogenous": False,
        "capability:insample": False,
        "capability:pred_int": True,
        "capability:pred_int:insample": False,
        "capability:missing_values": False,
        "capability:update": True,
        "y_inner_mtype": "pd.DataFrame",
        "X_inner_mtype": "pd.DataFrame",
        "requires-fh-in-fit": True,
        "fit_is_empty": False,
    }

    def __init__(self, estimator=None, *, n_primer=150, stride=1):
        self.estimator = estimator
        self.n_primer = n_primer
        self.stride = stride
        super().__init__()
        # an estimator that draws at random (an ESN) without a seed forecasts differently
        # from one fit to the next: sktime's tag says so (the adapter has no randomness)
        params = estimator.get_params() if hasattr(estimator, "get_params") else {}
        if "random_state" in params and params["random_state"] is None:
            self.set_tags(**{"property:randomness": "stochastic"})

    # ------------------------------------------------------------------ fit
    def _fit(self, y, X, fh):
        """Cut windows of ``n_primer + max(fh)`` steps from ``y`` and fit the clone.

        Parameters
        ----------
        y : pd.DataFrame
            The series, time on the rows, one column per channel.
        X : pd.DataFrame or None
            Ignored (``capability:exogenous`` is False).
        fh : ForecastingHorizon
            The steps to forecast (all after the cutoff).

        Returns
        -------
        self : TactileForecaster
            Fitted forecaster.
        """
        estimator = self._checked_estimator()
        horizon = int(np.max(fh.to_relative(self.cutoff).to_numpy()))
        values = self._values(y)
        n_steps = values.shape[0]
        # the window arithmetic's own checks first (n_primer, stride: integers >= 1)
        window_starts(n_steps, n_primer=self.n_primer, horizon=horizon, stride=self.stride)
        length = self.n_primer + horizon
        if n_steps < length:
            raise ValueError(
                f"{type(self).__name__} cuts training windows of n_primer + horizon = "
                f"{self.n_primer} + {horizon} = {length} observations (n_primer={self.n_primer} "
                f"primer steps followed by horizon={horizon} steps, the largest of fh) and "
                f"needs a series of at least {length} observations; got {n_steps}. Give a "
                "longer series, a smaller n_primer or a shorter fh."
            )
        # the last window ends at the last observation: the most recent data are learnt
        offset = (n_steps - length) % self.stride
        windows = make_windows(values[None, offset:], n_primer=self.n_primer,
                               horizon=horizon, stride=self.stride)
        self.estimator_ = clone(estimator).set_params(horizon=horizon)
        self.estimator_.fit(windows.X, windows.y)
        self.horizon_ = horizon
        self.n_windows_ = int(windows.X.shape[0])
        self._columns = y.columns
        # the observations a later update needs: the last window's length less one (the
        # primer, and the windows that the next observations complete)
        self._recent = values[-(length - 1):]
        self._n_seen = n_steps
        self._phase = offset  # window starts are phase + k * stride
        self._last_time = y.index[-1]
        return self

    def _checked_estimator(self):
        if self.estimator is None:
            from sktactile.baselines import LaggedRidgeForecaster

            return LaggedRidgeForecaster()
        params = self.estimator.get_params() if hasattr(self.estimator, "get_params") else {}
        missing = [m for m in ("fit", "predict", "predict_interval")
                   if not hasattr(self.estimator, m)]
        if "horizon" not in params or missing:
            raise TypeError(
                f"{type(self).__name__}'s estimator must be a window forecaster with a "
                "horizon parameter and fit, predict and predict_interval methods (an "
                "ESNRegressor, LaggedRidgeForecaster, RepeatLastForecaster, "
                f"NVARForecaster, ...); got {self.estimator!r}."
            )
        if params.get("known_future") is not None:
            raise ValueError(
                f"{type(self).__name__} forecasts every channel of y from its past and "
                "ignores X, so an estimator with known_future (the plan of some channels "
                f"after each primer) cannot be fed; got known_future="
                f"{params['known_future']!r}. Use the estimator directly for a plan."
            )
        return self.estimator

    @staticmethod
    def _values(y):
        return y.to_numpy(dtype=np.float64)

    @property
    def primer_(self):
        """The last ``n_primer`` observations, shape (n_primer, n_channels)."""
        if not hasattr(self, "_recent"):
            raise AttributeError(f"{type(self).__name__} is not fitted: it has no primer_.")
        return self._recent[-self.n_primer:]

    # ------------------------------------------------------------------ predict
    def _steps(self, fh):
        """The 0-based rows of the fitted horizon that ``fh`` asks for."""
        return fh.to_relative(self.cutoff).to_numpy().astype(np.intp) - 1

    def _predict(self, fh, X):
        """Forecast from the last ``n_primer`` observations, at the steps of ``fh``.

        Parameters
        ----------
        fh : ForecastingHorizon
            The steps to forecast (those of ``fit``).
        X : pd.DataFrame or None
            Ignored: the library's forecasters take no exogenous series here.

        Returns
        -------
        y_pred : pd.DataFrame
            The forecasts, indexed by the absolute times of ``fh``.
        """
        forecast = self.estimator_.predict(self.primer_)  # (horizon, n_channels)
        return pd.DataFrame(forecast[self._steps(fh)], index=fh.to_absolute_index(self.cutoff),
                            columns=self._columns)

    def _predict_interval(self, fh, X, coverage):
        """The estimator's conformal intervals at the steps of ``fh``.

        Parameters
        ----------
        fh : ForecastingHorizon
            The steps to forecast (those of ``fit``).
        X : pd.DataFrame or None
            Ignored.
        coverage : list of float
            Coverages, each in (0, 1).

        Returns
        -------
        pred_int : pd.DataFrame
            Rows the absolute times of ``fh``; columns ``(variable, coverage,
            "lower"/"upper")``.
        """
        coverage = [float(c) for c in coverage]
        # (horizon, n_channels, n_coverages, 2): channel-major, then coverage, then bound
        primer = self.primer_
        positive = [c for c in coverage if c > 0]
        bounds = np.empty((self.horizon_, len(self._columns), len(coverage), 2))
        if positive:
            bounds[:, :, [c > 0 for c in coverage]] = self.estimator_.predict_interval(
                primer, coverage=positive)
        if len(positive) < len(coverage):
            # coverage 0 (sktime's median, alpha=0.5, of predict_quantiles): the
            # conformal interval of level 0 is the forecast itself
            bounds[:, :, [c == 0 for c in coverage]] = self.estimator_.predict(primer)[
                :, :, None, None]
        steps = self._steps(fh)
        columns = pd.MultiIndex.from_product([self._columns, coverage, ["lower", "upper"]])
        return pd.DataFrame(bounds[steps].reshape(steps.size, -1),
                            index=fh.to_absolute_index(self.cutoff), columns=columns)

    # ------------------------------------------------------------------ update
    def _update(self, y, X=None, update_params=True):
        """Take the observations of ``y`` after the last one seen.

        Parameters
        ----------
        y : pd.DataFrame
            New observations (those at or before the last one seen are ignored).
        X : pd.DataFrame or None
            Ignored.
        update_params : bool, default=True
            Whether the estimator learns from the windows that end in the new
            observations (by its ``partial_fit``, where it has one).

        Returns
        -------
        self : TactileForecaster
            Updated forecaster.
        """
        new = y.loc[y.index > self._last_time]
        if not len(new):
            return self
        values = self._values(new)
        joined = np.concatenate([self._recent, values])
        length = self.n_primer + self.horizon_
        if update_params and hasattr(self.estimator_, "partial_fit"):
            # the windows whose last step is new: starts after n_seen - length, on the
            # stride grid of fit; ``joined`` starts at n_seen - (length - 1)
            first = self._n_seen - length + 1
            skip = (self._phase - first) % self.stride
            part = joined[skip:]
            if window_starts(part.shape[0], n_primer=self.n_primer, horizon=self.horizon_,
                             stride=self.stride).size:
                windows = make_windows(part[None], n_primer=self.n_primer,
                                       horizon=self.horizon_, stride=self.stride)
                self.estimator_.partial_fit(windows.X, windows.y)
                self.n_windows_ += int(windows.X.shape[0])
        self._recent = joined[-(length - 1):]
        self._n_seen += values.shape[0]
        self._last_time = new.index[-1]
        return self

    # ------------------------------------------------------------------ tests
    @classmethod
    def get_test_params(cls, parameter_set="default"):
        """Small, fast parameter sets for sktime's checks: each window forecaster.

        Parameters
        ----------
        parameter_set : str, default="default"
            Name of the set; every name gives the same sets.

        Returns
        -------
        params : list of dict
            One parameter set per adapted forecaster: tiny models and short primers,
            so that sktime's series of 10 to 50 observations give a few windows.
        """
        from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
        from sktactile.esn import ESNRegressor
        from sktactile.nvar import NVARForecaster

        return [
            {"estimator": LaggedRidgeForecaster(lags=(1, 2), cv=2, horizon=1), "n_primer": 3},
            {"estimator": ESNRegressor(5, horizon=1, cv=2, n_readout_frames=2,
                                       state_delays=1, random_state=0),
             "n_primer": 4, "stride": 2},
            {"estimator": NVARForecaster(delay=2, order=2, cv=2, horizon=1), "n_primer": 3},
            {"estimator": RepeatLastForecaster(horizon=1), "n_primer": 2},
        ]
