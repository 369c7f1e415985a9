"""Rolling-origin backtests of a forecaster on continuous recordings."""

import copy
from numbers import Integral, Real

import numpy as np
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils import Bunch, check_array
from sklearn.utils.validation import check_is_fitted

from sktactile.utils._sklearn_compat import HasMethods, Interval, StrOptions, validate_params

__all__ = ["backtest"]

# the most forecast values one predict call returns: the origins a model forecasts are cut
# and forecast in batches of at most this size (memory stays bounded on long recordings)
_BATCH_VALUES = 2**22


def _check_recordings(X):
    """The recordings of ``X``, each a finite float array (n_steps, n_channels)."""
    if isinstance(X, list | tuple) and len(X) == 0:
        raise ValueError("X is an empty list: give at least one recording (n_steps, n_channels).")
    if isinstance(X, list | tuple) and any(np.ndim(x) >= 2 for x in X):
        for i, x in enumerate(X):
            if np.ndim(x) != 2:
                raise ValueError(
                    f"X is a list of recordings, each of shape (n_steps, n_channels); X[{i}] "
                    f"has shape {np.shape(x)}."
                )
        series = [check_array(x, dtype=np.float64, input_name=f"X[{i}]")
                  for i, x in enumerate(X)]
    else:
        arr = check_array(X, dtype=np.float64, allow_nd=True, ensure_2d=False, input_name="X")
        if arr.ndim not in (2, 3) or arr.shape[-1] == 0:
            raise ValueError(
                "X must be one recording of shape (n_steps, n_channels), a list of them, or "
                f"a 3-D batch (n_recordings, n_steps, n_channels); got shape {arr.shape}."
            )
        series = [arr] if arr.ndim == 2 else list(arr)
    channels = {s.shape[1] for s in series}
    if len(channels) > 1:
        raise ValueError(
            "The recordings of X must have the same channels; got "
            f"{[s.shape[1] for s in series]} channels."
        )
    return series


def _check_forecaster(estimator, n_channels, update):
    """(horizon, fitted?, known channels, output channels) of ``estimator``."""
    name = type(estimator).__name__
    H = getattr(estimator, "horizon", None)
    if isinstance(H, bool) or not isinstance(H, Integral) or H < 1:
        raise ValueError(
            f"backtest needs a forecaster with an int horizon >= 1 (the steps forecast "
            f"after each primer); {name} has horizon={H!r}."
        )
    if update == "partial_fit" and not callable(getattr(estimator, "partial_fit", None)):
        raise TypeError(
            f'update="partial_fit" updates the model with each completed window, but {name} '
            'has no partial_fit method; use update="refit" (refits a clone) or "none".'
        )
    try:
        check_is_fitted(estimator)
        fitted = True
    except NotFittedError:
        fitted = False
    if fitted and getattr(estimator, "n_features_in_", n_channels) != n_channels:
        raise ValueError(
            f"X has {n_channels} channels, but the fitted {name} is expecting "
            f"{estimator.n_features_in_}."
        )
    if fitted and hasattr(estimator, "known_future_"):
        known = np.asarray(estimator.known_future_, dtype=np.intp)
    else:
        param = getattr(estimator, "known_future", None)
        known = np.empty(0, dtype=np.intp) if param is None else np.atleast_1d(np.asarray(param))
        if known.size and (
            known.ndim != 1 or not np.issubdtype(known.dtype, np.integer)
            or known.min() < 0 or known.max() >= n_channels
            or np.unique(known).size != known.size or known.size == n_channels
        ):
            raise ValueError(
                f"{name}'s known_future={param!r} must be distinct channel indices in "
                f"[0, {n_channels}) that leave at least one channel to forecast."
            )
        known = np.sort(known).astype(np.intp)
    if fitted and hasattr(estimator, "output_channels_"):
        outputs = np.asarray(estimator.output_channels_, dtype=np.intp)
    else:
        outputs = np.setdiff1d(np.arange(n_channels), known).astype(np.intp)
    return int(H), fitted, known, outputs


def _recording_name(r, n_recordings):
    return "X" if n_recordings == 1 else f"X[{r}] (recording {r})"


class _Windows:
    """The windows of every recording (primer, then ``horizon`` steps) and their inputs.

    A forecast from origin ``t`` of recording ``r`` reads the primer ``X[r][t - n_primer:
    t]`` (followed, for the ``known`` channels, by their ``horizon`` future steps: the
    other channels are NaN there, so that no forecast can read them) and is scored on
    ``X[r][t : t + horizon]`` of the ``outputs`` channels. The training windows of
    recording ``r`` are those of the origins ``n_primer + k * train_stride``; ``count``
    says how many of them end by a step.
    """

    def __init__(self, series, n_primer, horizon, known, outputs, train_stride):
        self.series, self.P, self.H = series, n_primer, horizon
        self.known, self.outputs, self.w = known, outputs, train_stride
        self.n_train = np.array([max(0, (len(s) - horizon - n_primer) // train_stride + 1)
                                 for s in series])

    def cut(self, r, t):
        """Estimator inputs and truth of the origins ``t`` (int array) of recording ``r``."""
        R, P, H = self.series[r], self.P, self.H
        t = np.asarray(t, dtype=np.intp)
        if self.known.size:
            inputs = R[t[:, None] + np.arange(-P, H)]
            inputs[:, P:, self.outputs] = np.nan
        else:
            inputs = R[t[:, None] + np.arange(-P, 0)]
        truth = R[t[:, None] + np.arange(H)][:, :, self.outputs]
        return inputs, truth

    def count(self, end):
        """Training windows of each recording whose futures end by step ``end`` (array)."""
        end = np.broadcast_to(np.asarray(end), self.n_train.shape)
        done = (end - self.P - self.H) // self.w + 1
        return np.clip(done, 0, self.n_train)

    def training(self, lo, hi):
        """Inputs and futures of the training windows ``lo[r] <= k < hi[r]`` of every ``r``."""
        parts = [self.cut(r, self.P + self.w * np.arange(a, b))
                 for r, (a, b) in enumerate(zip(lo, hi, strict=True)) if b > a]
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))


def _origins(series, start_steps, n_primer, horizon, stride):
    """(n_origins, 2) array of (recording, step), sorted, after checking every recording."""
    rows = []
    for r, (R, s) in enumerate(zip(series, start_steps, strict=True)):
        first = s if s >= n_primer else s + -(-(n_primer - s) // stride) * stride
        t = np.arange(first, len(R) - horizon + 1, stride)
        if t.size == 0:
            raise ValueError(
                f"{_recording_name(r, len(series))} has {len(R)} steps, too short for one "
                f"origin: an origin t needs t >= n_primer={n_primer}, t >= start "
                f"({s}) on the grid of stride={stride}, and horizon={horizon} steps after "
                f"it, so this recording needs at least {first + horizon} steps."
            )
        rows.append(np.column_stack([np.full(t.size, r), t]))
    return np.concatenate(rows).astype(np.intp)


def _no_training_window(where, n_primer, horizon):
    return ValueError(
        f"No training window ends by {where}: a window is n_primer + horizon = {n_primer} "
        f"+ {horizon} steps, so the part of a recording before the first origin must hold "
        f"at least {n_primer + horizon} steps; give a later start, or a fitted estimator "
        '(with update="none" or "partial_fit").'
    )


class _Scores:
    """Running sums of the absolute and squared errors (and the forecasts, if kept)."""

    def __init__(self, n_origins, horizon, n_outputs, keep):
        self.abs = np.zeros((horizon, n_outputs))
        self.sq = np.zeros((horizon, n_outputs))
        self.n = 0
        self.forecasts = np.empty((n_origins, horizon, n_outputs)) if keep else None
        self.truth = np.empty((n_origins, horizon, n_outputs)) if keep else None

    def add(self, rows, forecasts, truth):
        err = forecasts - truth
        self.abs += np.abs(err).sum(axis=0)
        self.sq += (err**2).sum(axis=0)
        self.n += len(rows)
        if self.forecasts is not None:
            self.forecasts[rows], self.truth[rows] = forecasts, truth


def _forecast(model, windows, origins, rows, scores):
    """Forecast the origins ``rows`` (sorted) with ``model``, in batches; score them."""
    H, n_out = windows.H, windows.outputs.size
    batch = max(1, _BATCH_VALUES // (H * n_out))
    for lo in range(0, rows.size, batch):
        chunk = rows[lo : lo + batch]
        rec = origins[chunk, 0]
        parts = [windows.cut(r, origins[chunk[rec == r], 1]) for r in np.unique(rec)]
        inputs = np.concatenate([p[0] for p in parts])
        truth = np.concatenate([p[1] for p in parts])
        pred = np.asarray(model.predict(inputs), dtype=np.float64)
        if pred.shape != truth.shape:
            raise ValueError(
                f"{type(model).__name__}.predict returned forecasts of shape {pred.shape} for "
                f"{len(chunk)} primers; expected {truth.shape} (n_primers, horizon, "
                f"{n_out} output channels)."
            )
        scores.add(chunk, pred, truth)


@validate_params(
    {
        "estimator": [HasMethods(["fit", "predict"])],
        "X": ["array-like"],
        "n_primer": [Interval(Integral, 1, None, closed="left")],
        "start": [None, Interval(Integral, 0, None, closed="left"),
                  Interval(Real, 0, 1, closed="neither")],
        "stride": [Interval(Integral, 1, None, closed="left")],
        "update": [StrOptions({"none", "refit", "partial_fit"})],
        "refit_every": [Interval(Integral, 1, None, closed="left")],
        "train_windows_stride": [None, Interval(Integral, 1, None, closed="left")],
        "return_forecasts": ["boolean"],
    },
    prefer_skip_nested_validation=False,
)
def backtest(estimator, X, *, n_primer, start=None, stride=1, update="none", refit_every=1,
             train_windows_stride=None, return_forecasts=False):
    """Rolling-origin backtest of a forecaster on continuous recordings.

    The forecaster forecasts from origins ``t = start, start + stride, ...`` of each
    recording, each time from the primer ``X[t - n_primer : t]``, and is scored on the
    ``horizon`` steps that follow, ``X[t : t + horizon]`` (an expanding-window backtest,
    as darts' ``historical_forecasts`` or sktime's ``evaluate``). Between origins the
    model is kept, refitted, or updated with the windows the recording has completed,
    and never learns from a step at or after the origin it forecasts from.

    Parameters
    ----------
    estimator : estimator object
        A forecaster with an int ``horizon`` (:class:`~sktactile.esn.ESNRegressor`, the
        :mod:`~sktactile.baselines`, ...): ``fit(X, y)`` on primers ``(n_windows,
        n_primer, n_channels)`` and their futures ``(n_windows, horizon, n_outputs)``,
        ``predict(X)`` returns ``(n_windows, horizon, n_outputs)``. With
        ``known_future`` channels the inputs hold each primer followed by ``horizon``
        steps of those channels (the others are NaN there) and the outputs are the other
        channels (``output_channels_``). Fitted or not; it is never modified (a fitted
        one is copied with :func:`copy.deepcopy`, an unfitted one cloned).
    X : array-like of shape (n_steps, n_channels), or list of such arrays
        One continuous recording, a list of recordings (of any lengths, the same
        channels) or a 3-D batch ``(n_recordings, n_steps, n_channels)``. An origin's
        primer and future come from one recording: origins never cross recordings.
    n_primer : int
        Steps of each primer.
    start : int, float or None, default=None
        The first origin: a step (int, the same in every recording) or a fraction of
        each recording's length (float in (0, 1), rounded down). Origins are ``start +
        k * stride``, kept where ``t >= n_primer`` and ``t + horizon <= n_steps``. None:
        0.5 when the backtest fits the estimator (unfitted, or ``update="refit"``),
        ``n_primer`` for a fitted one.
    stride : int, default=1
        Steps between origins.
    update : {"none", "refit", "partial_fit"}, default="none"
        What happens to the model between origins.

        - ``"none"``: a fitted estimator forecasts every origin as it is; an unfitted one
          is cloned and fitted once on the training windows (see
          ``train_windows_stride``) that end by ``start`` in each recording, then frozen.
          Every origin is forecast in batches (one ``predict`` call per batch).
        - ``"refit"``: before an origin at step ``t``, a clone is fitted on every
          training window whose future ends by ``t`` (an expanding window; the fitted
          state of ``estimator``, if any, is not used). A refit is skipped where no
          window has ended since the last one.
        - ``"partial_fit"``: a copy of the fitted estimator (or a clone fitted as for
          ``"none"``) is updated, before the origins at step ``t``, by
          ``partial_fit(X_new, y_new)`` with the training windows whose futures ended
          since its last update (by ``t``), those before ``start`` counting as learnt.
          With an exact ``partial_fit`` (parts fitted one after another give the model
          fitted on all of them), this is ``"refit"`` at the cost of the new windows.

        Several recordings share one clock, the step: the model that forecasts from step
        ``t`` of any recording has learnt from the windows of every recording that end by
        ``t``.
    refit_every : int, default=1
        With ``update="refit"``: distinct origin steps between refits (1: before every
        origin; the origins in between are forecast by the last refit model). Only
        ``update="refit"`` takes another value.
    train_windows_stride : int, default=None
        Steps between the training windows cut from each recording (``n_primer +
        horizon`` steps each, at origins ``n_primer``, ``n_primer +
        train_windows_stride``, ...). None: ``max(1, horizon // 10)``, ten windows per
        horizon: neighbours closer than that overlap by more than 90 % and add
        ``horizon`` times the data for little information.
    return_forecasts : bool, default=False
        Also return every forecast and its truth (``n_origins * horizon * n_outputs``
        values each); without, only running sums are kept.

    Returns
    -------
    result : Bunch
        - ``origins``: ndarray of int of shape (n_origins, 2), the recording and step of
          each origin, sorted.
        - ``error_by_lead``: ndarray of shape (horizon, n_outputs), the mean absolute
          error of each lead time (row ``k``: ``k + 1`` steps ahead) and output channel
          over the origins.
        - ``rmse_by_lead``: ndarray of shape (horizon, n_outputs), the root mean squared
          error, likewise.
        - ``mae``: float, the mean absolute error over origins, lead times and outputs.
        - ``output_channels``: ndarray of int, the channels of ``X`` forecast.
        - ``n_updates``: int, the ``fit`` and ``partial_fit`` calls made.
        - ``estimator``: the model of the last origin (a copy of ``estimator`` when it
          was fitted and ``update="none"``).
        - ``forecasts``, ``truth``: ndarray of shape (n_origins, horizon, n_outputs),
          with ``return_forecasts=True``, in the order of ``origins``.

    Raises
    ------
    ValueError
        Before any fit or forecast: ``X`` not 2-D or 3-D, not finite, or recordings of
        different channels; an estimator without an int ``horizon``; a recording too
        short for one origin (the message says how many steps it needs); no training
        window before the first origin where the backtest fits; ``refit_every`` with
        another update.
    TypeError
        ``update="partial_fit"`` for an estimator without ``partial_fit``.

    See Also
    --------
    sktactile.metrics.error_by_horizon : Error curves over the horizon of
        ``(forecasts, truth)``, e.g. ``return_forecasts=True``'s.
    sklearn.model_selection.TimeSeriesSplit : Expanding-window splits of windows.

    Notes
    -----
    An origin at step ``t`` is "before" a training window's end ``e`` when ``e <= t``:
    the window then lies in ``X[: t]``, the data a forecaster running in real time
    has at ``t``. The result does not depend on how the origins are batched.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.baselines import RepeatLastForecaster
    >>> from sktactile.model_selection import backtest
    >>> ramp = np.arange(20.0).reshape(-1, 1)  # one recording, one channel
    >>> result = backtest(RepeatLastForecaster(horizon=2), ramp, n_primer=3, start=10,
    ...                   stride=5)
    >>> result.origins.tolist()
    [[0, 10], [0, 15]]
    >>> result.error_by_lead.ravel().tolist()  # persistence misses a ramp by its lead
    [1.0, 2.0]
    """
    series = _check_recordings(X)
    H, fitted, known, outputs = _check_forecaster(estimator, series[0].shape[1], update)
    if update != "refit" and refit_every != 1:
        raise ValueError(
            f'refit_every={refit_every} sets the origins between refits of update="refit"; '
            f"got update={update!r}."
        )
    P = n_primer
    fits_first = not fitted or update == "refit"
    lengths = [len(s) for s in series]
    if start is None:
        start_steps = [T // 2 for T in lengths] if fits_first else [P] * len(series)
    elif isinstance(start, Integral):
        start_steps = [int(start)] * len(series)
    else:
        start_steps = [int(np.floor(start * T)) for T in lengths]
    origins = _origins(series, start_steps, P, H, stride)
    w = max(1, H // 10) if train_windows_stride is None else int(train_windows_stride)
    windows = _Windows(series, P, H, known, outputs, w)

    # the training windows each model has learnt (counts per recording), by origin step
    steps = np.unique(origins[:, 1])
    by_step = np.lexsort((origins[:, 0], origins[:, 1]))  # step-major
    first_row = np.searchsorted(origins[by_step, 1], steps)
    initial = windows.count(np.array(start_steps))
    if update == "none":
        learnt = [initial] * steps.size
    elif update == "refit":
        learnt = [windows.count(steps[(j // refit_every) * refit_every])
                  for j in range(steps.size)]
    else:
        learnt = [np.maximum(windows.count(u), initial) for u in steps]
    if update == "refit" and not learnt[0].sum():
        raise _no_training_window(f"the first origin (step {steps[0]})", P, H)
    if update != "refit" and not fitted and not initial.sum():
        raise _no_training_window(f"start (steps {sorted(set(start_steps))})", P, H)

    scores = _Scores(len(origins), H, outputs.size, return_forecasts)
    n_updates = 0
    model, have = None, None
    if fitted and update != "refit":
        model, have = copy.deepcopy(estimator), initial
    if model is None and update != "refit":
        # partial_fit's first call fits as fit does and keeps what the later calls add to
        start_fit = "partial_fit" if update == "partial_fit" else "fit"
        model = getattr(clone(estimator), start_fit)(
            *windows.training(np.zeros_like(initial), initial))
        have, n_updates = initial, 1
    j = 0
    while j < steps.size:
        # the run of origin steps forecast by one model
        k = j + 1
        while k < steps.size and np.array_equal(learnt[k], learnt[j]):
            k += 1
        if update == "refit" and (have is None or not np.array_equal(learnt[j], have)):
            model = clone(estimator).fit(*windows.training(np.zeros_like(learnt[j]), learnt[j]))
            have, n_updates = learnt[j], n_updates + 1
        elif update == "partial_fit" and not np.array_equal(learnt[j], have):
            model.partial_fit(*windows.training(have, learnt[j]))
            have, n_updates = learnt[j], n_updates + 1
        end = first_row[k] if k < steps.size else len(origins)
        _forecast(model, windows, origins, np.sort(by_step[first_row[j] : end]), scores)
        j = k

    error = scores.abs / scores.n
    result = Bunch(origins=origins, error_by_lead=error,
                   rmse_by_lead=np.sqrt(scores.sq / scores.n), mae=float(error.mean()),
                   output_channels=outputs, n_updates=n_updates, estimator=model)
    if return_forecasts:
        result.forecasts, result.truth = scores.forecasts, scores.truth
    return result
