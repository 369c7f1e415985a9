"""Conformal forecast intervals from held-out forecast errors, shared by every forecaster.

At ``fit`` a forecaster collects the errors of held-out forecasts: forecasts of training
windows by models fitted without them, over the same folds the estimator already holds
out (whole groups, e.g. trials, when ``groups`` is given; contiguous blocks of windows
otherwise). :class:`ConformalCalibration` keeps a small summary of them:

* ``scale`` (per forecast step and channel): the mean absolute held-out error;
* per block of lead times (:func:`lead_block_edges`), the quantile function of the
  normalised scores ``|error| / scale``, pooled over the channels and the steps of the
  block, at the fixed levels ``LEVELS``;
* ``n_windows``: the number of held-out windows the scores come from.

The interval of coverage ``c`` is ``forecast ± q * scale`` with ``q`` the quantile of
the scores at the finite-sample conformal level ``ceil((n + 1) c) / n`` (``n`` the
held-out windows; infinite when that level exceeds 1), as in split conformal
regression. :class:`IntervalForecasterMixin` gives an estimator ``predict_interval``
from its ``predict`` and its ``calibration_``.

:class:`StreamIntervals` gives the streams their intervals, static or adapted by
adaptive conformal inference (Gibbs and Candès, 2021): the miscoverage level of each
lead time moves by ``gamma * (target - err)`` after each measured frame.
"""

import contextlib
import math

import numpy as np

from sktactile.utils._docstrings import fill_doc

# The levels at which the quantile function of the normalised scores is kept: every 2 %
# up to 80 %, every 0.25 % up to 95 %, every 0.05 % above (200 numbers per block of
# lead times).
LEVELS = np.unique(np.r_[np.linspace(0.0, 0.8, 41), np.linspace(0.8, 0.95, 61),
                         np.linspace(0.95, 1.0, 101)])
# Held-out forecast values (windows x steps x channels) kept by a fit for calibration,
# and held-out windows: the windows are subsampled evenly beyond either.
# A column of held-out errors this small against the largest counts as constant.
_ROUNDING_SCALE = 1e-9
MAX_CALIBRATION_VALUES = 8_000_000
MAX_CALIBRATION_WINDOWS = 4096
# Normalised scores sorted per block of lead times, at most (an even subsample beyond).
MAX_BLOCK_SCORES = 20_000
# Blocks of lead times: 1, 2, 3-4, 5-8, ... (each twice the last), at most this fraction
# of the horizon long.
_BLOCK_FRACTION = 1 / 20


def check_coverage(coverage):
    """Coverages as a 1-D float array, and whether a single number was given.

    Raises a ValueError naming the value for a coverage outside (0, 1) (0 and 1
    included), NaN, a boolean, an empty or nested sequence, or something not numeric.
    Called before any work.
    """
    if type(coverage) is float and 0.0 < coverage < 1.0:  # the common case, fast
        return np.array([coverage]), True
    scalar = np.ndim(coverage) == 0
    values = [coverage] if scalar else list(np.asarray(coverage, dtype=object).ravel())
    if np.ndim(coverage) > 1 or not values:
        raise ValueError(
            f"coverage must be a number in (0, 1) or a 1-D sequence of them; got "
            f"{coverage!r}."
        )
    out = []
    for c in values:
        if isinstance(c, (bool, np.bool_)) or not isinstance(c, (int, float, np.number)):
            raise ValueError(
                f"coverage must be a number in (0, 1) or a sequence of them; got {c!r}"
                + ("" if scalar else f" in {coverage!r}") + "."
            )
        c = float(c)
        if not 0.0 < c < 1.0:
            raise ValueError(
                f"coverage must lie in (0, 1), 0 and 1 excluded; got {c!r}"
                + ("" if scalar else f" in {coverage!r}") + "."
            )
        out.append(c)
    return np.array(out), scalar


def lead_block_edges(n_steps):
    """Edges of the blocks of lead times 1, 2, 3-4, 5-8, ..., none longer than 1/20 of
    ``n_steps`` (at least 1): block ``i`` is steps ``edges[i] .. edges[i + 1] - 1``."""
    width = max(1, math.ceil(n_steps * _BLOCK_FRACTION))
    edges = [0]
    while edges[-1] < n_steps:
        e = edges[-1]
        edges.append(min(n_steps, e + max(1, min(e, width))))
    return np.array(edges, dtype=np.intp)


def conformal_levels(coverages, n_windows):
    """Finite-sample conformal levels ``ceil((n + 1) c) / n`` (``inf`` above 1).

    A coverage of 0 or less gives level 0 (an empty interval), as adaptive conformal
    inference requires for a miscoverage level of 1 or more.
    """
    c = np.asarray(coverages, dtype=float)
    n = int(n_windows)
    with np.errstate(invalid="ignore"):
        level = np.ceil(np.round((n + 1) * c, 9)) / n
    level = np.where(c <= 0, 0.0, level)
    return np.where(level > 1.0, np.inf, level)


# Whether fits compute their interval calibration: a search turns it off while it scores
# its candidates by their forecasts (calibration_skipped), so that only the refit pays
_CALIBRATE = {"on": True}


@contextlib.contextmanager
def calibration_skipped():
    """Within the block, forecasters fit without their interval calibration
    (``calibration_`` None): what a search does while it scores its candidates by
    ``predict`` or ``score``. In this process and its threads; an estimator pickled
    within it (to a worker process) skips it at its next fit where it is loaded
    (:func:`skip_next_calibration`)."""
    before = _CALIBRATE["on"]
    _CALIBRATE["on"] = False
    try:
        yield
    finally:
        _CALIBRATE["on"] = before


def skip_next_calibration(estimator):
    """Make the next ``fit`` of ``estimator`` (only that one) run without the interval
    calibration, as within :func:`calibration_skipped`.

    What an estimator pickled within that block (a search's candidate sent to a joblib
    worker process, where the block does not hold) does when it is loaded: its fit
    there is the candidate's. The instance's ``fit`` is shadowed once, so that a fit
    outside a search keeps its frames (and its warnings their caller's line).
    """
    fit = estimator.fit

    def fit_without_calibration(*args, **kwargs):
        del estimator.__dict__["fit"]
        with calibration_skipped():
            return fit(*args, **kwargs)

    estimator.__dict__["fit"] = fit_without_calibration


def calibrating():
    """Whether a fit computes its interval calibration now (see
    :func:`calibration_skipped`)."""
    return _CALIBRATE["on"]


def calibration_rows(n_rows, values_per_row):
    """Indices of the rows (windows) kept for calibration: all, or evenly spaced."""
    cap = min(MAX_CALIBRATION_WINDOWS,
              max(64, MAX_CALIBRATION_VALUES // max(1, values_per_row)))
    if n_rows <= cap:
        return np.arange(n_rows)
    return np.unique(np.linspace(0, n_rows - 1, cap).round().astype(np.intp))


class ConformalCalibration:
    """The interval calibration of a forecaster, from its held-out forecast errors.

    Built by :meth:`from_residuals`; small (a scale per step and channel, a few hundred
    numbers per block of lead times) and picklable.

    Attributes
    ----------
    scale : ndarray of shape (n_steps, n_channels)
        Mean absolute held-out error of each forecast step and channel (in the
        forecast's units), float32.
    edges : ndarray of int
        Edges of the blocks of lead times (see :func:`lead_block_edges`).
    quantiles : ndarray of shape (n_blocks, len(LEVELS))
        The normalised scores of each block at ``LEVELS``: the order statistic of rank
        ``ceil(level * n_scores)`` (float32).
    n_scores : ndarray of shape (n_blocks,)
        The scores pooled in each block (windows x steps x channels).
    n_windows : int
        Held-out windows the errors come from (the ``n`` of the conformal level).
    shape : tuple
        The shape of one window's forecast (``(n_steps, n_channels)``, or ``(n_targets,)``
        for per-window targets).
    """

    def __init__(self, scale, edges, quantiles, n_scores, n_windows, shape):
        self.scale = scale
        self.edges = edges
        self.quantiles = quantiles
        self.n_scores = n_scores
        self.n_windows = int(n_windows)
        self.shape = tuple(shape)
        self._cache = {}

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    @classmethod
    def from_residuals(cls, residuals):
        """Calibration from held-out errors ``(n_windows, n_steps, n_channels)``.

        A 2-D array ``(n_windows, n_targets)`` or a 1-D one ``(n_windows,)`` holds
        per-window targets (one block).
        """
        r = np.abs(np.asarray(residuals, dtype=np.float64))  # a copy: modified below
        shape = r.shape[1:]
        if r.ndim == 1:
            r = r[:, None]
        if r.ndim == 2:
            r = r[:, None, :]
        if r.ndim != 3 or r.shape[0] < 1:
            raise ValueError(f"residuals must be (n_windows, n_steps, n_channels); got {r.shape}")
        m, H, _ = r.shape
        scale = r.mean(axis=0)
        # a column whose held-out error is at rounding level against the largest (a
        # section that the content never touches) is constant: its scores would be
        # rounding noise over rounding noise, so it is left out of the pool as a zero
        # error is (its width stays its rounding-level scale)
        top = float(scale.max()) if scale.size else 0.0
        varies = scale > _ROUNDING_SCALE * top
        scores = np.divide(r, np.where(varies, scale, 1.0), out=r)
        edges = lead_block_edges(H)
        quantiles = np.empty((edges.size - 1, LEVELS.size))
        counts = np.empty(edges.size - 1, dtype=np.int64)
        for b in range(edges.size - 1):
            # the columns without held-out error (a channel that never moves) have a
            # zero width whatever the score: they are left out of the pool
            cols = varies[edges[b] : edges[b + 1]]
            block = scores[:, edges[b] : edges[b + 1]]
            block = block.reshape(m, -1) if cols.all() else block[:, cols]
            if not block.size:
                block = np.zeros((1, 1))
            # beyond MAX_BLOCK_SCORES, every k-th (the order statistics of a subsample),
            # k prime to the row's length so that every step and channel is sampled alike
            k, width = -(-block.size // MAX_BLOCK_SCORES), block.shape[1]
            while math.gcd(k, width) != 1:
                k += 1
            block = np.sort(block.ravel()[::k].astype(np.float32))
            counts[b] = block.size
            quantiles[b] = block[_ranks(LEVELS, block.size) - 1]
        # float32: a relative rounding of 6e-8, half the bytes of the fitted model's share
        return cls(scale.astype(np.float32), edges, quantiles.astype(np.float32), counts,
                   m, shape)

    def step_blocks(self):
        """The block of lead times of each step, shape (n_steps,)."""
        return np.repeat(np.arange(self.edges.size - 1), np.diff(self.edges))

    def block_quantiles(self, levels):
        """Scores at ``levels`` (n_levels,) in every block: (n_blocks, n_levels).

        The order statistic of rank ``ceil(level * n_scores)``, exact where a stored
        level has that rank (every rank, for fewer scores than the spacing of
        ``LEVELS`` resolves), linear in the rank between the stored ones; ``inf`` for a
        level above 1, 0 for a level of 0.
        """
        levels = np.asarray(levels, dtype=float)
        out = np.empty((self.quantiles.shape[0], levels.size))
        finite = np.isfinite(levels)
        for b, n in enumerate(self.n_scores):
            node = _ranks(LEVELS, n)
            want = _ranks(np.where(finite, levels, 1.0), n)
            out[b] = np.interp(want, node, self.quantiles[b].astype(np.float64))
        out[:, ~finite] = np.inf
        out[:, levels <= 0] = 0.0
        return out

    def step_quantiles(self, levels):
        """Scores at one level per step ``levels`` (n_steps,): (n_steps,).

        As :meth:`block_quantiles`, each step in its block of lead times.
        """
        levels = np.asarray(levels, dtype=float)
        out = np.empty(levels.size)
        for b in range(self.edges.size - 1):
            sl = slice(self.edges[b], self.edges[b + 1])
            out[sl] = self.block_quantiles(levels[sl])[b]
        return out

    def half_width(self, coverages):
        """Half widths ``(*shape, n_coverages)`` of the given coverages (read-only)."""
        coverages = np.asarray(coverages, dtype=np.float64).ravel()
        key = coverages.tobytes()
        hw = self._cache.get(key)
        if hw is None:
            q = self.block_quantiles(conformal_levels(coverages, self.n_windows))
            q_steps = q[self.step_blocks()]  # (n_steps, n_coverages)
            with np.errstate(invalid="ignore"):  # inf * 0 (a column without error)
                hw = self.scale.astype(np.float64)[:, :, None] * q_steps[:, None, :]
            hw = np.where(np.isnan(hw), 0.0, hw).reshape(self.shape + (coverages.size,))
            hw.setflags(write=False)
            if len(self._cache) > 16:
                self._cache.clear()
            self._cache[key] = hw
        return hw

    def interval(self, point, coverages, scalar):
        """Intervals around ``point`` (..., *shape): (..., *shape[, n_coverages], 2)."""
        hw = self.half_width(coverages)
        if scalar:
            hw, shape = hw[..., 0], point.shape
        else:
            point = point[..., None]
            shape = point.shape[:-1] + hw.shape[-1:]
        # the bounds written contiguously, then viewed with the bound on the last axis
        out = np.empty((2,) + shape)
        np.subtract(point, hw, out=out[0])
        np.add(point, hw, out=out[1])
        return out.transpose(tuple(range(1, out.ndim)) + (0,))


def _ranks(levels, n):
    """Ranks ``ceil(level * n)`` in ``1 .. n`` (to rounding: ``0.9 * 20`` is 18)."""
    return np.clip(np.ceil(np.round(np.asarray(levels) * n, 9)), 1, n).astype(np.int64)


def _kernels():
    """The streams' Numba kernels (:mod:`sktactile.utils._conformal_kernels`), imported
    on a stream's first use so that ``import sktactile`` stays without Numba."""
    from sktactile.utils import _conformal_kernels

    return _conformal_kernels


def check_stream_intervals(calibration, horizon, coverage, adaptation_rate, n_warmup):
    """The :class:`StreamIntervals` of a stream (checked), or None without calibration.

    Raises for a coverage outside (0, 1) or a sequence of them, a negative or infinite
    ``adaptation_rate``, a negative ``n_warmup``, and for an adaptation without a
    calibration or beyond the calibrated steps.
    """
    import numbers

    coverages, scalar = check_coverage(coverage)
    if not scalar:
        raise ValueError(f"a stream keeps one coverage; got {coverage!r}.")
    rate = adaptation_rate
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not (
            0 <= rate < np.inf):
        raise ValueError(f"adaptation_rate must be a finite number >= 0; got {rate!r}.")
    if isinstance(n_warmup, bool) or not isinstance(n_warmup, numbers.Integral) \
            or n_warmup < 0:
        raise ValueError(f"n_warmup must be an integer >= 0 (frames); got {n_warmup!r}.")
    usable = (calibration is not None and horizon is not None
              and len(calibration.shape) == 2 and horizon <= calibration.shape[0])
    if rate > 0 and not usable:
        raise ValueError(
            "adaptation_rate > 0 adapts the forecast intervals, but the forecaster has no "
            "interval calibration for these steps (see predict_interval)."
        )
    if not usable:
        return None
    return StreamIntervals(calibration, int(horizon), float(coverages[0]), float(rate),
                           int(n_warmup))


class StreamIntervals:
    """The intervals of a real-time stream, static or adapted online.

    Static (``adaptation_rate=0``): each forecast's interval is the one
    ``predict_interval`` gives at ``coverage`` (the same half widths). Adapted: per lead
    time ``k`` a miscoverage level ``alpha_k`` (``1 - coverage`` at first) follows
    adaptive conformal inference (Gibbs and Candès, 2021): when frame ``t`` arrives it
    meets the forecast made ``k`` frames before (its step ``k``), ``err`` is the fraction
    of channels outside that forecast's interval, and
    ``alpha_k += adaptation_rate * (1 - coverage - err)``; the interval of lead ``k`` is
    then ``± q(alpha_k) * scale`` with ``q`` the conformal quantile of level
    ``ceil((n + 1) (1 - alpha_k)) / n`` (infinite above 1, zero for ``alpha_k >= 1``).
    Forecasts made in the first ``n_warmup`` frames (the reservoir's washout) do not
    adapt the levels. Adapting keeps, per lead ``k``, the step ``k`` of the last ``k``
    forecasts (``horizon * (horizon + 1) / 2 * n_channels`` numbers): a ring per lead,
    in which the slot a frame reads is the one the new forecast then writes, so a frame
    touches one slot per lead (:func:`_conformal_kernels.aci_step`).
    """

    def __init__(self, calibration, horizon, coverage, adaptation_rate, n_warmup):
        self._kernels = _kernels()
        self.calibration = calibration
        self.horizon = horizon
        self.coverage = coverage
        self.adaptation_rate = adaptation_rate
        self.n_warmup = n_warmup
        self._scale = np.ascontiguousarray(calibration.scale[:horizon], dtype=np.float64)
        self._static = np.ascontiguousarray(
            calibration.half_width(np.array([coverage]))[:horizon, :, 0])
        if adaptation_rate > 0:
            n = calibration.n_windows
            # the score of every rank j a conformal quantile can take (level j / n), per
            # lead time, then inf (a level above 1)
            table = calibration.block_quantiles(np.arange(n + 1) / n)
            table = table[calibration.step_blocks()[:horizon]]
            self._table = np.ascontiguousarray(np.c_[table, np.full(horizon, np.inf)].ravel())
            # lead k's ring (k + 1 slots) starts at slot k (k + 1) / 2
            lead = np.arange(horizon, dtype=np.int64)
            self._offsets = lead * (lead + 1) // 2
            self._no_frame = np.empty(self._scale.shape[1])
        self.reset()

    def __getstate__(self):
        state = dict(self.__dict__)
        del state["_kernels"]  # a module: imported again on load
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._kernels = _kernels()

    def reset(self):
        H, C = self._scale.shape
        self.miscoverage = np.full(H, 1.0 - self.coverage)
        if self.adaptation_rate > 0:
            slots = H * (H + 1) // 2
            self._points = np.zeros((slots, C))  # each slot's forecast value
            self._q = np.zeros(slots)  # the score its interval had
            self._valid = np.zeros(slots, dtype=np.bool_)  # whether it adapts the level
            self._n_made = 0
            self._current_q = np.empty(H)  # the score of each lead's next interval
        return self

    def step(self, measured, forecast, adapting, want_interval):
        """One frame: the measured output channels ``measured`` (n_channels,) meet the
        earlier forecasts and adapt the levels (None: no frame to meet), then the new
        ``forecast`` (horizon, n_channels) is kept (``adapting``: whether it may adapt
        the levels, i.e. it was made after the washout). Returns the forecast's interval
        (horizon, n_channels, 2) if ``want_interval``, else None."""
        if self.adaptation_rate <= 0 and not want_interval:
            return None  # static and no interval asked: nothing to keep or compute
        forecast = np.ascontiguousarray(forecast, dtype=np.float64)
        kernels = self._kernels
        if self.adaptation_rate > 0:
            observe = measured is not None
            measured = (np.ascontiguousarray(measured, dtype=np.float64) if observe
                        else self._no_frame)
            kernels.aci_step(
                measured, observe, forecast, bool(adapting), self._n_made, self._points,
                self._q, self._valid, self._offsets, self._scale, self.miscoverage,
                self.adaptation_rate, 1.0 - self.coverage, self._table,
                self.calibration.n_windows, self._current_q)
            self._n_made += 1
        if not want_interval:
            return None
        out = np.empty((2,) + forecast.shape)  # the bounds contiguous, viewed as (.., 2)
        if self.adaptation_rate > 0:
            kernels.bounds_scaled(forecast, self._current_q, self._scale, out)
        else:
            kernels.bounds(forecast, self._static, out)
        return out.transpose(1, 2, 0)


class IntervalForecasterMixin:
    """``predict_interval`` from ``predict`` and the fitted ``calibration_``.

    A forecaster sets ``calibration_`` in ``fit``: a :class:`ConformalCalibration`, or
    None where the training data hold no held-out forecast (``predict_interval`` then
    says what ``fit`` needs: ``_calibration_requirement``).
    """

    # why a fitted estimator may have no calibration (subclasses say what fit needs)
    _calibration_requirement = "fit it on windows with their futures y"

    def _checked_calibration(self):
        from sklearn.utils.validation import check_is_fitted

        check_is_fitted(self)
        cal = getattr(self, "calibration_", None)
        if cal is None:
            raise ValueError(
                f"{type(self).__name__} has no interval calibration: "
                f"{self._calibration_requirement}."
            )
        return cal

    @fill_doc
    def predict_interval(self, X, coverage=0.9):
        """Forecast intervals calibrated by conformal prediction on held-out forecasts.

        The interval of each forecast step and channel is ``forecast ± q * scale``:
        ``scale`` the mean absolute error of held-out forecasts of that step and channel
        at ``fit``, ``q`` the finite-sample conformal quantile of the normalised held-out
        errors of its block of lead times (see the :ref:`User Guide <intervals>` for the
        guarantee and what it assumes).

        %(predict_interval_sections)s
        """
        coverages, scalar = check_coverage(coverage)
        cal = getattr(self, "calibration_", None)
        if cal is None:
            cal = self._checked_calibration()  # not fitted, or what fit needs: raises
        return cal.interval(np.asarray(self.predict(X), dtype=np.float64), coverages, scalar)
