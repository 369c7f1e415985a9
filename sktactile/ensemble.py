"""Ensembles of independently drawn forecasters (``ReservoirEnsembleForecaster``).

An echo state network's forecast depends on the draw of its reservoir: the benchmarks
report every random model as the mean over five draws of its weights. The meta-estimator
here makes that protocol a model: ``n_estimators`` clones of one forecaster, each with
its own ``random_state`` drawn from the ensemble's, fitted on the same data, forecasting
the average of their forecasts (as :class:`sklearn.ensemble.BaggingRegressor` without
resampling). It uses its members through their public methods only (``fit``,
``partial_fit``, ``predict``, ``predict_interval``, ``stream``) and their documented
size attributes.
"""

import inspect
from numbers import Integral

import numpy as np
from sklearn import config_context
from sklearn.base import BaseEstimator, MetaEstimatorMixin, clone, is_classifier
from sklearn.pipeline import Pipeline
from sklearn.utils import check_random_state, get_tags
from sklearn.utils.metaestimators import available_if
from sklearn.utils.parallel import Parallel, delayed
from sklearn.utils.validation import check_is_fitted

from sktactile.esn._base import SequenceRegressorMixin
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils._docstrings import fill_doc
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import HasMethods, Interval, _fit_context

__all__ = ["EnsembleStream", "ReservoirEnsembleForecaster"]

# The seeds drawn for the members, as scikit-learn's ensembles draw them.
_MAX_INT = np.iinfo(np.int32).max


def _random_state_params(estimator):
    """The names of ``estimator``'s parameters that seed it (``random_state`` and, in a
    Pipeline or another meta-estimator, every ``<step>__random_state``), sorted."""
    return sorted(key for key in estimator.get_params(deep=True)
                  if key == "random_state" or key.endswith("__random_state"))


def _with_seeds(estimator, seed):
    """An unfitted clone of ``estimator`` with each of its ``random_state`` parameters set
    from ``seed`` (scikit-learn's ``_set_random_states`` rule: one draw per parameter,
    in sorted order, from ``RandomState(seed)``)."""
    member = clone(estimator)
    rng = np.random.RandomState(seed)
    member.set_params(**{key: int(rng.randint(_MAX_INT))
                         for key in _random_state_params(member)})
    return member


def _final_step(estimator):
    """The final step of a Pipeline and its name, or ``(estimator, None)``."""
    if isinstance(estimator, Pipeline):
        name, final = estimator.steps[-1]
        return final, name
    return estimator, None


def _takes_groups(estimator, method):
    """Whether ``estimator.<method>`` takes ``groups`` (a Pipeline's: its final step's)."""
    final, _ = _final_step(estimator)
    fit = getattr(final, method, None)
    return fit is not None and "groups" in inspect.signature(fit).parameters


def _fit_member(estimator, X, y, groups, method):
    """``estimator.<method>(X, y)``, with ``groups`` where given (a Pipeline routes them to
    its final step); returns the fitted estimator."""
    fit = getattr(estimator, method)
    if groups is None:
        fit(X, y)
        return estimator
    _, name = _final_step(estimator)
    key = "groups" if name is None else f"{name}__groups"
    # the members get the groups from this fit, whatever their metadata requests
    with config_context(enable_metadata_routing=False):
        fit(X, y, **{key: groups})
    return estimator


def _mean_of(arrays):
    """The mean of equally shaped arrays, summed in their order (a new float64 array)."""
    it = iter(arrays)
    first = np.asarray(next(it), dtype=np.float64)
    total, k = None, 1
    for a in it:
        a = np.asarray(a, dtype=np.float64)
        if a.shape != first.shape:
            raise ValueError(
                f"The members' outputs differ in shape ({first.shape} and {a.shape}); an "
                "ensemble averages outputs of one shape.")
        total = np.add(first, a) if total is None else np.add(total, a, out=total)
        k += 1
    if total is None:
        return np.array(first, dtype=np.float64)
    total /= k
    return total


def _members_have(attr):
    """``available_if`` check: whether the members (before fit, the estimator) have
    ``attr``."""

    def check(self):
        members = getattr(self, "estimators_", None) or [self._template()]
        return all(hasattr(member, attr) for member in members)

    return check


def _has_interval(self):
    return self.cv is not None or _members_have("predict_interval")(self)


class ReservoirEnsembleForecaster(VersionedStateMixin, MetaEstimatorMixin,
                                  SequenceRegressorMixin, BaseEstimator):
    """Average of the forecasts of independently drawn copies of one forecaster.

    ``n_estimators`` clones of ``estimator``, each with its own ``random_state`` drawn
    from this ensemble's ``random_state`` (so each draws its own reservoir), are fitted
    on the same data; :meth:`predict`, :meth:`predict_interval` and the :meth:`stream`
    forecast the average of their forecasts. It is the five-draw protocol of the
    benchmarks as a model (:class:`sklearn.ensemble.BaggingRegressor` without
    resampling). The cost is that of its members: ``n_estimators`` times one model's
    fit, forecast, stream update, weights and bytes.

    Read more in the :ref:`User Guide <esn>`.

    Parameters
    ----------
    estimator : estimator, default=None
        The forecaster (or regressor) to copy: any estimator with ``fit`` and
        ``predict`` and at least one ``random_state`` parameter (its own, or a Pipeline
        step's ``<step>__random_state``), e.g. an
        :class:`~sktactile.esn.ESNRegressor`, an
        :class:`~sktactile.baselines.MLPForecaster` or a
        :class:`~sktactile.pipeline.Pipeline` ending in one. None:
        ``ESNRegressor(30, horizon=300)``. Its ``random_state`` values are replaced by
        the members' draws. Checked before anything is fitted.

    n_estimators : int, default=5
        Number of members (independent draws).

    cv : int, cross-validation generator or None, default=None
        How :meth:`predict_interval` is calibrated (see Notes). None: from the members'
        own calibrations (the average of their intervals; no extra fit). An int: the
        ensemble's own held-out forecasts, from ensembles fitted without each of ``cv``
        contiguous blocks of the training windows (the neighbours that overlap a held-out
        block left out of its fit, as the ESNs' purged folds), or, with ``fit``'s
        ``groups``, without each of the most folds of whole groups
        (:class:`~sklearn.model_selection.GroupKFold` with ``min(cv, n_groups)`` splits,
        the ESNs' rule); a splitter is used as it is (with the groups). Each fold fits
        ``n_estimators`` more members.

    n_jobs : int, default=None
        Members fitted in parallel by joblib (``fit``, ``partial_fit`` and the folds of
        ``cv``); None means 1 outside a :func:`joblib.parallel_backend` context, -1 all
        processors. The fitted members do not depend on it.

    random_state : int, RandomState instance or None, default=None
        Seed of the members' seeds: ``n_estimators`` integers are drawn from it, and
        each member's ``random_state`` parameters are set from its integer, as
        :class:`~sklearn.ensemble.BaggingRegressor` sets its estimators'. An int gives
        the same members on every fit.

    Attributes
    ----------
    estimators_ : list of estimators
        The fitted members.

    n_features_in_ : int
        Number of input channels (the members').

    feature_names_in_ : ndarray of shape (n_features_in_,)
        Names of the input channels, when the members were fitted on a DataFrame.

    calibration_ : object or None
        With an int or splitter ``cv``: the ensemble's interval calibration (its
        held-out forecasts' errors, summarised as for
        :class:`~sktactile.esn.ESNRegressor`); None otherwise (``cv=None`` reads the
        members' calibrations), and where the training data hold no held-out forecast
        (a 2-D ``X``, futures ``y`` not given, fewer than two folds).

    n_weights_ : int
        Weights fitted to data: the sum of the members' ``n_weights_`` (only when every
        member reports one).

    nbytes_ : int
        Bytes of the fitted arrays: the sum of the members' ``nbytes_`` (only when every
        member reports one), plus the ensemble's calibration.

    See Also
    --------
    sktactile.esn.ESNRegressor : The default member.
    sklearn.ensemble.BaggingRegressor : The same averaging, with bootstrap resampling.
    sklearn.ensemble.VotingRegressor : The average of given, different regressors.

    Notes
    -----
    Intervals. The error of the average is smaller than a member's, so a member's
    calibration describes a larger error than the ensemble's. ``cv=None`` (the default)
    returns the average of the members' intervals at the same coverage: centred on the
    average forecast, as wide as the members' intervals on average. Wherever every member's
    interval holds the measured value, so does this one (the average's error is at
    most the members' mean error), and the members' errors are strongly correlated
    (one model, one data set), so the intervals are conservative in practice: wider
    than needed, at a coverage at or above the nominal one (held-out trials of the
    tests' synthetic series, five 10-unit members: 0.91-0.93 at 0.9 over six draws of
    the series, the members alone 0.89-0.91). It is not a finite-sample guarantee: the
    members' own guarantees only bound the miss rate by ``n_estimators`` times theirs.
    An int ``cv`` calibrates the ensemble itself by split conformal prediction on its
    held-out forecasts (the guarantee of :class:`~sktactile.esn.ESNRegressor`'s
    intervals, for the average): on the same series 0.89-0.91, 7 % narrower, at ``cv``
    times the members' fits more. With few groups (two trials: two folds, each
    ensemble fitted on half the data) the held-out ensembles are worse than the
    fitted one and these intervals are conservative too.
    The stream's intervals are of the same kind: the average of the members' stream
    intervals (each adapted on its own with ``adaptation_rate``), or the ensemble's
    calibration (adapted by the ensemble).

    Cost and gain (``benchmarks/bench_ensemble.py``, five 30-unit members, the mean over
    five ensembles): fit, predict and stream update cost 5.0-5.5 times one member's,
    the weights and bytes 5 times; the average of the forecasts adds up to 9 % to the
    five members' own predict (92 windows of 300 x 39 values) and 4 % to their stream
    updates. The error falls by 7.4 % (5.8-9.5 %) against the mean single draw on the
    simulated water set (92 training windows, where the draws differ most), by
    0.8-3.0 % on the real series; larger members gain less (100 units: 5.6 % on water,
    0.3-1.9 % on the real series). One readout over the members' joined states (one ESN
    whose reservoir is the members' reservoirs side by side) is a different model,
    measured there too: on water it gains 10.2 %, on two of the three real series less
    than the average.

    :meth:`stream` makes the members' streams with ``horizon`` and the intervals'
    parameters, their other parameters at their defaults (an
    :class:`~sktactile.esn.ESNRegressor`'s stream does not learn here).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.ensemble import ReservoirEnsembleForecaster
    >>> from sktactile.esn import ESNRegressor
    >>> t = np.arange(2000) * 0.05
    >>> signal = np.c_[np.sin(t), np.cos(0.5 * t)]
    >>> windows = np.stack([signal[i : i + 200] for i in range(0, 1700, 50)])
    >>> primers, futures = windows[:, :150], windows[:, 150:]
    >>> ensemble = ReservoirEnsembleForecaster(
    ...     ESNRegressor(20, horizon=50), n_estimators=3, random_state=0)
    >>> ensemble.fit(primers, futures).predict(primers).shape
    (34, 50, 2)
    >>> average = np.mean([m.predict(primers) for m in ensemble.estimators_], axis=0)
    >>> bool(np.allclose(ensemble.predict(primers), average))
    True
    >>> ensemble.n_weights_ == sum(m.n_weights_ for m in ensemble.estimators_)
    True
    """

    _parameter_constraints: dict = {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "n_estimators": [Interval(Integral, 1, None, closed="left")],
        "cv": [None, "cv_object"],
        "n_jobs": [None, Integral],
        "random_state": ["random_state"],
    }

    def __init__(self, estimator=None, *, n_estimators=5, cv=None, n_jobs=None,
                 random_state=None):
        self.estimator = estimator
        self.n_estimators = n_estimators
        self.cv = cv
        self.n_jobs = n_jobs
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        member = get_tags(self._template())
        # the members' inputs and targets are the ensemble's
        tags.input_tags = member.input_tags
        tags.target_tags = member.target_tags
        return tags

    # ------------------------------------------------------------------ members
    def _template(self):
        """The estimator the members are copies of (the default when None)."""
        if self.estimator is None:
            from sktactile.esn import ESNRegressor

            return ESNRegressor(30, horizon=300)
        return self.estimator

    def _checked_template(self, groups, method):
        """The template, checked before anything is fitted."""
        template = self._template()
        name = type(template).__name__
        if is_classifier(template):
            raise ValueError(
                f"{type(self).__name__} averages forecasts; estimator={name} is a "
                "classifier, whose labels have no average (use "
                "sklearn.ensemble.VotingClassifier)."
            )
        if not _random_state_params(template):
            raise ValueError(
                f"estimator={name} has no random_state parameter, so its "
                f"n_estimators={self.n_estimators} copies would all be the same model; "
                f"{type(self).__name__} averages independent draws of a random "
                "forecaster (such as ESNRegressor)."
            )
        if groups is not None and not _takes_groups(template, method):
            raise ValueError(
                f"groups were given, but {name}.{method} takes no groups: they would be "
                "ignored. Fit without groups."
            )
        return template

    def _draw_members(self, template):
        """Unfitted members, each with its own seeds drawn from ``random_state``."""
        seeds = check_random_state(self.random_state).randint(_MAX_INT,
                                                               size=self.n_estimators)
        return [_with_seeds(template, seed) for seed in seeds]

    def _fit_members(self, members, X, y, groups, method):
        return Parallel(n_jobs=self.n_jobs)(
            delayed(_fit_member)(member, X, y, groups, method) for member in members)

    def _set_fitted(self):
        """The attributes read from the fitted members."""
        first = self.estimators_[0]
        for name in ("n_features_in_", "feature_names_in_"):
            self.__dict__.pop(name, None)
            if hasattr(first, name):
                setattr(self, name, getattr(first, name))
        for name in ("n_weights_", "nbytes_"):
            self.__dict__.pop(name, None)
            values = [getattr(member, name, None) for member in self.estimators_]
            if all(v is not None for v in values):
                setattr(self, name, int(sum(values)))
        cal = self.calibration_
        if cal is not None and hasattr(self, "nbytes_"):
            self.nbytes_ += int(cal.scale.nbytes + cal.quantiles.nbytes)

    # ------------------------------------------------------------------ fit
    @_fit_context(prefer_skip_nested_validation=False)
    def fit(self, X, y=None, groups=None):
        """Fit ``n_estimators`` independently drawn copies of ``estimator``.

        Parameters
        ----------
        X : array-like of shape (n_sequences, n_steps, n_features) or (n_steps, n_features)
            Input sequences, as the members' ``fit`` takes them (primers, for
            forecasters).

        y : array-like, default=None
            Futures (forecasters) or targets, as the members' ``fit`` takes them.

        groups : array-like of shape (n_sequences,), default=None
            Group of each training sequence (the trial or recording a window was cut
            from), passed to every member's ``fit`` (a Pipeline's final step's), and
            held out whole by the calibration of an int ``cv``. An error when the
            members' ``fit`` takes none.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        template = self._checked_template(groups, "fit")
        self.estimators_ = self._fit_members(self._draw_members(template), X, y, groups,
                                             "fit")
        self.calibration_ = (self._fold_calibration(X, y, groups)
                             if self.cv is not None and conformal.calibrating() else None)
        self._set_fitted()
        return self

    @available_if(_members_have("partial_fit"))
    @_fit_context(prefer_skip_nested_validation=False)
    def partial_fit(self, X, y=None, groups=None):
        """Fit every member on one more part of the training data (their ``partial_fit``).

        The first call draws the members and calls their ``partial_fit`` (for an
        :class:`~sktactile.esn.ESNRegressor`, its ``fit`` with the readout's sums kept);
        each later call passes its part to every member's ``partial_fit``, so the
        ensemble after ``k`` calls is the average of the members after ``k`` calls. A
        model fitted by :meth:`fit` goes on the same way. The members and the
        ensemble's calibration (an int ``cv``) are the first call's.

        Parameters
        ----------
        X : array-like of shape (n_sequences, n_steps, n_features) or (n_steps, n_features)
            Input sequences, as in :meth:`fit`.

        y : array-like, default=None
            Futures or targets, as in :meth:`fit`.

        groups : array-like of shape (n_sequences,), default=None
            Group of each sequence, passed to every member's ``partial_fit``.

        Returns
        -------
        self : object
            Fitted estimator.
        """
        template = self._checked_template(groups, "partial_fit")
        members = getattr(self, "estimators_", None)
        if members is None:
            self.estimators_ = self._fit_members(self._draw_members(template), X, y,
                                                 groups, "partial_fit")
            self.calibration_ = (self._fold_calibration(X, y, groups)
                                 if self.cv is not None and conformal.calibrating()
                                 else None)
        else:
            self.estimators_ = self._fit_members(members, X, y, groups, "partial_fit")
        self._set_fitted()
        return self

    def _fold_splits(self, X3, y3, groups):
        """``(train, test)`` index pairs of the calibration's folds, or None."""
        n = X3.shape[0]
        if not isinstance(self.cv, Integral):
            from sklearn.model_selection import check_cv

            return list(check_cv(self.cv).split(X3, y3, groups))
        folds = ridge.group_folds(groups, n, self.cv)
        if folds is not None:
            return ridge.fold_splits(folds)
        # contiguous blocks, each with the windows that overlap it left out of its fit
        width = ridge.window_overlap(X3, y3)
        out = []
        for block in ridge.contiguous_blocks(n, self.cv):
            test = np.arange(block.start, block.stop)
            keep = np.ones(n, dtype=bool)
            keep[max(0, block.start - width) : block.stop + width] = False
            if keep.any():
                out.append((np.flatnonzero(keep), test))
        return out if len(out) >= 2 else None

    def _fold_calibration(self, X, y, groups):
        """The ensemble's calibration from its held-out forecasts (an int or splitter
        ``cv``): each fold's windows forecast by the average of clones of the members
        (their seeds) fitted on the other folds, the members' own calibration skipped."""
        if y is None or np.ndim(X) != 3 or np.ndim(y) != 3:
            return None
        X3, y3 = np.asarray(X), np.asarray(y)
        if X3.shape[0] != y3.shape[0]:
            return None
        splits = self._fold_splits(X3, y3, groups)
        if not splits:
            return None
        g = None if groups is None else np.asarray(groups)
        jobs = [(clone(member), train) for train, _ in splits for member in self.estimators_]
        with conformal.calibration_skipped():
            fitted = Parallel(n_jobs=self.n_jobs)(
                delayed(_fit_member)(member, X3[train], y3[train],
                                     None if g is None else g[train], "fit")
                for member, train in jobs)
        k, n = len(self.estimators_), X3.shape[0]
        # the held-out windows kept (all, or evenly spaced beyond the calibrations' cap)
        kept = np.zeros(n, dtype=bool)
        kept[conformal.calibration_rows(n, y3.shape[1] * y3.shape[2])] = True
        residuals = []
        for j, (_, test) in enumerate(splits):
            test = np.asarray(test)[kept[test]]
            if not test.size:
                continue
            pred = _mean_of(member.predict(X3[test]) for member in fitted[j * k : (j + 1) * k])
            truth = y3[test][:, : pred.shape[1]]
            if truth.shape != pred.shape:
                return None  # futures shorter than the forecast: nothing to compare
            residuals.append(truth - pred)
        if not residuals:
            return None
        return conformal.ConformalCalibration.from_residuals(np.concatenate(residuals))

    # ------------------------------------------------------------------ forecast
    def predict(self, X):
        """Average of the members' forecasts (or predictions).

        Parameters
        ----------
        X : array-like
            The input of the members' ``predict`` (primers, for forecasters).

        Returns
        -------
        y_pred : ndarray
            The mean over the members of ``member.predict(X)``, shaped as each
            (``(n_sequences, horizon, n_outputs)`` for forecasters).
        """
        check_is_fitted(self)
        return _mean_of(member.predict(X) for member in self.estimators_)

    _calibration_requirement = (
        "with an int or splitter cv the ensemble calibrates itself on held-out forecasts "
        "of its training windows: fit it on 3-D primers X with their futures y, in at "
        "least two folds"
    )

    @available_if(_has_interval)
    @fill_doc
    def predict_interval(self, X, coverage=0.9):
        """Forecast intervals of the averaged forecast.

        ``cv=None``: the average of the members' intervals (their ``predict_interval``
        at ``coverage``), centred on :meth:`predict`'s forecast; conservative (see
        Notes of the class). An int or splitter ``cv``: the ensemble's own conformal
        calibration, ``forecast ± q * scale`` as for
        :class:`~sktactile.esn.ESNRegressor`.

        %(predict_interval_sections)s
        """
        coverages, scalar = conformal.check_coverage(coverage)
        check_is_fitted(self)
        if self.cv is None:
            return _mean_of(member.predict_interval(X, coverage=coverage)
                            for member in self.estimators_)
        cal = self.calibration_
        if cal is None:
            raise ValueError(
                f"{type(self).__name__} has no interval calibration: "
                f"{self._calibration_requirement}."
            )
        return cal.interval(self.predict(X), coverages, scalar)

    # ------------------------------------------------------------------ streaming
    @available_if(_members_have("stream"))
    def stream(self, horizon=None, *, coverage=0.9, adaptation_rate=0.0, n_warmup=0):
        """Return a real-time driver: ``update(frame)`` -> the average of the members'.

        Parameters
        ----------
        horizon : int, default=None
            Steps to forecast at each update, passed to every member's ``stream`` (as
            :meth:`sktactile.esn.ESNRegressor.stream` takes it); None: the members'
            fitted horizon.

        coverage : float, default=0.9
            Coverage of the intervals that ``update(frame, return_interval=True)``
            returns (those of :meth:`predict_interval` without adaptation).

        adaptation_rate : float, default=0.0
            Step of the adaptive conformal inference of the intervals, as in
            :meth:`sktactile.esn.ESNRegressor.stream`: with ``cv=None`` each member's
            stream adapts its own intervals; with an int ``cv`` the ensemble adapts its
            own. 0: no adaptation.

        n_warmup : int, default=0
            Frames after a reset whose forecasts do not adapt the intervals.

        Returns
        -------
        stream : EnsembleStream
            ``stream.update(frame)`` feeds the frame to every member's stream and
            returns the average of their forecasts ``(horizon, n_outputs)``; after the
            frames of a primer it equals :meth:`predict` on that primer.
        """
        check_is_fitted(self)
        steps = {} if horizon is None else {"horizon": horizon}
        if self.cv is None:
            streams = [member.stream(**steps, coverage=coverage,
                                     adaptation_rate=adaptation_rate, n_warmup=n_warmup)
                       for member in self.estimators_]
            return EnsembleStream(streams)
        cal = getattr(self, "calibration_", None)
        streams = [member.stream(**steps) for member in self.estimators_]
        horizon = getattr(streams[0], "horizon", None)
        intervals = conformal.check_stream_intervals(cal, horizon, coverage,
                                                     adaptation_rate, n_warmup)
        outputs = None
        if intervals is not None and adaptation_rate > 0:
            outputs = getattr(self.estimators_[0], "output_channels_", None)
            if outputs is None:
                if cal.shape[1] != self.n_features_in_:
                    raise ValueError(
                        "adaptation_rate > 0 compares each forecast with the frames that "
                        "follow, but the members forecast other channels than they read "
                        "and say not which (output_channels_)."
                    )
                outputs = np.arange(self.n_features_in_)
        return EnsembleStream(streams, intervals, outputs,
                              requirement=self._calibration_requirement)


class EnsembleStream:
    """Real-time driver of a fitted :class:`ReservoirEnsembleForecaster`.

    Made by :meth:`ReservoirEnsembleForecaster.stream`: each :meth:`update` feeds the
    frame to every member's stream and returns the average of their forecasts.

    Parameters
    ----------
    streams : list of streams
        The members' streams (e.g. :class:`~sktactile.esn.ESNStream`).
    intervals : object, default=None
        The ensemble's own stream intervals (an int ``cv``); None without (the members'
        streams give them with ``cv=None``, or none are calibrated).
    outputs : ndarray of int, default=None
        The channels of a frame that are forecast (read to adapt ``intervals``).
    requirement : str, default=None
        With the ensemble's own calibration (an int ``cv``): what the ensemble needs for
        intervals (the message when there are none). None: the members' streams give
        the intervals (``cv=None``).

    Attributes
    ----------
    streams : list of streams
        The members' streams.
    n_seen : int
        Frames received since creation or the last :meth:`reset`.
    horizon : int or None
        Steps of each forecast (the members' streams').
    """

    def __init__(self, streams, intervals=None, outputs=None, requirement=None):
        self.streams = list(streams)
        self._intervals = intervals
        self._outputs = outputs
        self._requirement = requirement
        self._own = requirement is not None  # the ensemble's calibration (int cv)
        self.horizon = getattr(self.streams[0], "horizon", None)
        self.reset()

    def reset(self):
        """Forget every frame (every member's stream starts over).

        Returns
        -------
        self : EnsembleStream
            This stream.
        """
        for stream in self.streams:
            stream.reset()
        if self._intervals is not None:
            self._intervals.reset()
        self.n_seen = 0
        return self

    @property
    def coverage(self):
        """The coverage of the intervals (None without)."""
        if self._own:
            return None if self._intervals is None else self._intervals.coverage
        return getattr(self.streams[0], "coverage", None)

    @property
    def miscoverage(self):
        """The miscoverage level of each lead time, shape (horizon,).

        The ensemble's own (int ``cv``), or the mean of the members' streams' levels
        (``cv=None``, each adapted on its own); None without intervals.
        """
        if self._own:
            return None if self._intervals is None else self._intervals.miscoverage.copy()
        levels = [getattr(stream, "miscoverage", None) for stream in self.streams]
        if any(level is None for level in levels):
            return None
        return _mean_of(levels)

    def _average(self, frame, args):
        """The members' forecasts after the frame, averaged as :meth:`predict` averages
        (summed in order, divided by their number), without a copy of the first."""
        streams = self.streams
        first = streams[0].update(frame, *args)
        if len(streams) == 1:
            return np.array(first, dtype=np.float64)
        total = np.add(first, streams[1].update(frame, *args), dtype=np.float64)
        for stream in streams[2:]:
            np.add(total, stream.update(frame, *args), out=total)
        total /= len(streams)
        return total

    @fill_doc
    def update(self, frame, plan=None, *, return_interval=False):
        """Advance every member by one frame; return the average forecast from there.

        Parameters
        ----------
        %(stream_frame_plan)s
        return_interval : bool, default=False
            Also return the interval of the average forecast at the stream's coverage.

        Returns
        -------
        forecast : ndarray of shape (horizon, n_outputs)
            The average of the members' forecasts, in the input's units.
        interval : ndarray of shape (horizon, n_outputs, 2)
            Lower and upper bounds (only with ``return_interval=True``).
        """
        args = () if plan is None else (plan,)
        if self._own:
            if return_interval and self._intervals is None:
                raise ValueError(
                    f"This stream has no interval calibration: {self._requirement}.")
            forecast = self._average(frame, args)
            self.n_seen += 1
            intervals = self._intervals
            if intervals is None:
                return forecast
            measured = (np.asarray(frame, dtype=np.float64)[self._outputs]
                        if intervals.adaptation_rate > 0 else None)
            interval = intervals.step(measured, forecast, self.n_seen > intervals.n_warmup,
                                      return_interval)
            return (forecast, interval) if return_interval else forecast
        if not return_interval:
            forecast = self._average(frame, args)
            self.n_seen += 1
            return forecast
        pairs = [stream.update(frame, *args, return_interval=True) for stream in self.streams]
        self.n_seen += 1
        return _mean_of(p[0] for p in pairs), _mean_of(p[1] for p in pairs)
