"""Real-time slip anticipation: the slip rule and a controller for a robot loop.

The paper's slip rule (Section III-E) fires when the palm force falls under 1 N or the palm's
centre of pressure comes within 5 mm of the palm's edge. :class:`SlipController` takes the
palm's tactile channels one frame at a time (e.g. ``TekscanSectioner`` output of each 10 ms
Tekscan frame), feeds them to a fitted streaming forecaster, and answers after every frame
whether to close the hand: as soon as the rule fires on the measured frame or on any step of
the forecast of the next ``horizon`` frames.

Nothing here needs a simulator: this module imports numpy and the layout only (no mujoco,
no matplotlib). The open-palm study that runs the controller in MuJoCo is
:func:`sktactile.experiments.slip_anticipation_study`.
"""

import numbers

import numpy as np

from sktactile.preprocessing._layout import check_layout

__all__ = ["SlipController", "slip_margins", "slip_rule"]

SLIP_FORCE_N = 1.0  # slip rule: palm force under this ...
SLIP_EDGE_MM = 5.0  # ... or palm CoP closer than this to the palm's edge


# ---------------------------------------------------------------------------- the rule
def _palm_layout(layout):
    return check_layout(layout, sections=("palm",))


def _check_positive(name, value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value > 0:
        raise ValueError(f"{name} must be a positive number, got {value!r}.")
    return float(value)


def _palm_channels(channels, layout):
    """(..., 3) palm channels or (..., 3 * n_sections) section channels -> (..., 3) palm."""
    x = np.asarray(channels, dtype=float)
    n_all = 3 * layout.n_sections
    if x.ndim < 1 or x.shape[-1] not in (3, n_all):
        raise ValueError(
            f"channels must end with the palm's 3 channels (cop_x, cop_y, force) or the "
            f"layout's {n_all} section channels; got shape {x.shape}."
        )
    if x.shape[-1] == n_all:
        p = 3 * layout.section_names.index("palm")
        x = x[..., p : p + 3]
    return x


def _box_edge_distance(layout, lo, hi):
    """Least distance (mm) to the palm's edge over the CoP boxes ``[lo, hi]`` (..., 2).

    0 where the box reaches the outline (a corner outside it, a vertex of the outline
    inside the box, or an infinite bound); otherwise the least distance of the box's corners, which
    is the least over the box for a convex outline such as the Allegro palm's.
    """
    k = layout.section_names.index("palm")
    poly = layout.outlines_mm[k]
    # an unbounded box (an infinite interval) reaches the edge
    unbounded = ~(np.isfinite(lo).all(axis=-1) & np.isfinite(hi).all(axis=-1))
    lo, hi = np.where(unbounded[..., None], 0.0, lo), np.where(unbounded[..., None], 0.0, hi)
    corners = np.stack([np.stack([lo[..., 0], lo[..., 1]], -1),
                        np.stack([lo[..., 0], hi[..., 1]], -1),
                        np.stack([hi[..., 0], lo[..., 1]], -1),
                        np.stack([hi[..., 0], hi[..., 1]], -1)], axis=-2)
    dist, inside = layout._edge_distance_inside(corners, k)
    dist = dist.min(axis=-1)
    out = unbounded | ~inside.all(axis=-1)
    vertex_in = np.any((poly[:, 0] >= lo[..., 0, None]) & (poly[:, 0] <= hi[..., 0, None])
                       & (poly[:, 1] >= lo[..., 1, None]) & (poly[:, 1] <= hi[..., 1, None]),
                       axis=-1)
    return np.where(out | vertex_in, 0.0, dist)


def _palm_interval(interval, layout):
    """(..., 3, 2) palm bounds of an interval of palm or section channels (lower, upper)."""
    iv = np.asarray(interval, dtype=float)
    n_all = 3 * layout.n_sections
    if iv.ndim < 2 or iv.shape[-1] != 2 or iv.shape[-2] not in (3, n_all):
        raise ValueError(
            f"interval must end with the palm's 3 channels (or the layout's {n_all} "
            f"section channels) and their lower and upper bounds, shape (..., 3, 2); got "
            f"shape {iv.shape}."
        )
    if iv.shape[-2] == n_all:
        p = 3 * layout.section_names.index("palm")
        iv = iv[..., p : p + 3, :]
    if np.any(iv[..., 0] > iv[..., 1]):
        raise ValueError("interval must hold lower bounds no greater than the upper ones.")
    return iv


def slip_margins(channels, *, layout=None, interval=None):
    """Palm force (N) and palm CoP distance to the palm's edge (mm) of tactile channels.

    Parameters
    ----------
    channels : array-like of shape (..., 3) or (..., 3 * n_sections)
        Palm ``(cop_x, cop_y, force)`` in mm, mm, N, or all section channels of the
        layout (as :class:`~sktactile.preprocessing.TekscanSectioner` returns them).
    layout : TekscanLayout, default=None
        Layout giving the palm's outline; ``None``: the Allegro layout.
    interval : array-like of shape (..., 3, 2) or (..., 3 * n_sections, 2), default=None
        Lower and upper bounds of the channels (a forecast's ``predict_interval``, or
        the interval a stream returns). The margins are then those of the side of the
        interval closer to slipping: the lower force bound, and the least edge
        distance of the CoP over the box the bounds span (0 where the box reaches the
        edge), each no larger than the margin of ``channels`` itself.

    Returns
    -------
    force_n : ndarray of shape (...)
        Palm force.
    edge_mm : ndarray of shape (...)
        Distance of the palm CoP to the nearest edge of the palm outline.

    Examples
    --------
    >>> from sktactile.control import slip_margins
    >>> force, edge = slip_margins([[10.0, 50.0, 6.0], [108.4, 46.0, 0.5]])
    >>> force.tolist(), edge.round(1).tolist()
    ([6.0, 0.5], [10.0, 2.0])
    >>> force, edge = slip_margins([10.0, 50.0, 6.0],
    ...                            interval=[[8.0, 12.0], [49.0, 51.0], [4.5, 7.5]])
    >>> float(force), float(edge)
    (4.5, 8.0)
    """
    layout = _palm_layout(layout)
    palm = _palm_channels(channels, layout)
    iv = None
    if interval is not None:
        iv = _palm_interval(interval, layout)
        if iv.shape[:-2] != palm.shape[:-1]:
            raise ValueError(
                f"interval of shape {iv.shape} does not match channels of shape "
                f"{np.shape(channels)}: expected the bounds of each channel, (..., 3, 2)."
            )
    k = layout.section_names.index("palm")
    planes = layout._convex_planes(k)
    if planes is not None and palm.size >= 3 * _KERNEL_MIN_STEPS:
        return _convex_margins(palm, iv, planes, layout.outlines_mm[k])
    force, edge = palm[..., 2], layout.edge_distance_mm(palm[..., :2], "palm")
    if iv is None:
        return force, edge
    box = _box_edge_distance(layout, iv[..., :2, 0], iv[..., :2, 1])
    return np.minimum(force, iv[..., 2, 0]), np.where(np.isnan(edge), box,
                                                       np.minimum(edge, box))


# From this many steps (a forecast) on, the margins of a convex palm come from one Numba
# pass (a few microseconds) instead of some thirty NumPy passes (about 60 us for 300).
_KERNEL_MIN_STEPS = 16


def _convex_margins(palm, iv, planes, poly):
    """:func:`slip_margins` on a convex outline by the kernel (the same numbers)."""
    from sktactile.preprocessing import _frame_kernels

    flat = np.ascontiguousarray(palm.reshape(-1, 3), dtype=np.float64)
    m = flat.shape[0]
    if iv is None:
        lo = hi = np.empty((0, 3))
    else:
        bounds = iv.reshape(m, 3, 2)
        lo = np.ascontiguousarray(bounds[..., 0])
        hi = np.ascontiguousarray(bounds[..., 1])
    force, edge = np.empty(m), np.empty(m)
    normals, offsets = planes
    _frame_kernels.slip_margins_convex(flat, lo, hi, iv is not None, normals, offsets,
                                       np.ascontiguousarray(poly, dtype=np.float64),
                                       force, edge)
    return force.reshape(palm.shape[:-1]), edge.reshape(palm.shape[:-1])


def slip_rule(channels, *, layout=None, force_threshold_n=SLIP_FORCE_N,
              edge_threshold_mm=SLIP_EDGE_MM, interval=None):
    """The paper's slip rule: palm force under 1 N or palm CoP within 5 mm of the edge.

    Parameters
    ----------
    channels : array-like of shape (..., 3) or (..., 3 * n_sections)
        Palm ``(cop_x, cop_y, force)`` or all section channels (see :func:`slip_margins`).
    layout : TekscanLayout, default=None
        ``None``: the Allegro layout.
    force_threshold_n : float, default=1.0
        The rule fires when the palm force is below this (N).
    edge_threshold_mm : float, default=5.0
        The rule fires when the palm CoP is closer than this to the palm's edge (mm).
    interval : array-like of shape (..., 3, 2) or (..., 3 * n_sections, 2), default=None
        Lower and upper bounds of the forecast ``channels`` (see
        :func:`slip_margins`): the rule then fires where the side of the interval
        closer to slipping crosses it (the lower force bound under the threshold, or
        the CoP box within the edge threshold). With an interval of coverage ``1 - 2
        * risk``, each bound is exceeded with probability about ``risk``: the rule
        fires where slipping is at least that likely.

    Returns
    -------
    slip : ndarray of bool, shape (...)
        Where the rule fires (a NaN CoP never fires the edge part).

    Examples
    --------
    >>> from sktactile.control import slip_rule
    >>> slip_rule([[55.2, 46.0, 8.0], [55.2, 46.0, 0.9], [107.0, 46.0, 8.0]]).tolist()
    [False, True, True]
    >>> slip_rule([55.2, 46.0, 1.5], interval=[[54, 56], [45, 47], [0.5, 2.5]]).tolist()
    True
    """
    force_threshold_n = _check_positive("force_threshold_n", force_threshold_n)
    edge_threshold_mm = _check_positive("edge_threshold_mm", edge_threshold_mm)
    force, edge = slip_margins(channels, layout=layout, interval=interval)
    return (force < force_threshold_n) | (edge < edge_threshold_mm)


# ---------------------------------------------------------------------------- controller
class SlipController:
    """Close the hand when the measured frame or its forecast crosses the slip rule.

    At each frame the controller evaluates :func:`slip_rule` on the measured palm channels
    and, once the forecaster's reservoir has seen ``n_primer`` frames, on each of the
    ``horizon`` forecast steps that the stream returns from there (with ``risk``: on the
    side of each step's interval closer to slipping). It asks to close as soon
    as any of them fires. Before ``n_primer`` frames (the reservoir's washout) and without a
    forecaster (the "no prediction" reference) only the measured frame counts.

    This is a plain object, not an estimator: it holds a fitted forecaster and a state.

    Parameters
    ----------
    forecaster : fitted ESNRegressor or None, default=None
        A forecaster of the palm's 3 channels (``cop_x, cop_y, force``) with a ``stream``
        method; ``None``: no prediction.
    horizon : int, default=None
        Forecast steps (10 ms frames) checked by the rule; required with a forecaster.
    n_primer : int, default=150
        Frames the stream must have seen before its forecasts are used: the primer
        length the forecaster was fitted on. The default is the library's primer (150
        frames, 1.5 s at 100 Hz, as :func:`~sktactile.preprocessing.make_windows`); the
        slip study fits its forecaster on 1 s primers and passes ``n_primer=100``.
    layout : TekscanLayout, default=None
        ``None``: the Allegro layout.
    force_threshold_n, edge_threshold_mm : float, default=1.0, 5.0
        The slip rule (see :func:`slip_rule`).
    risk : float, default=None
        Act on the forecast's interval instead of the forecast alone: the rule fires
        where the side of the interval closer to slipping crosses it (the lower force
        bound, the CoP bound nearer the edge), with the stream's interval of coverage
        ``1 - 2 * risk`` (each bound exceeded with probability about ``risk``). In
        ``(0, 0.5)``; the forecaster needs an interval calibration. None: the point
        forecast (the paper's rule).
    adaptation_rate : float, default=0.0
        With ``risk``: the step of the stream's adaptive conformal inference (see
        :meth:`sktactile.esn.ESNRegressor.stream`); 0: the calibrated interval.

    Attributes
    ----------
    n_seen : int
        Frames received since :meth:`reset`.
    last_forecast : ndarray of shape (horizon, 3) or None
        The latest forecast used (``None`` while not forecasting).
    last_interval : ndarray of shape (horizon, 3, 2) or None
        The latest forecast interval used (``None`` without ``risk`` or while not
        forecasting).

    Examples
    --------
    >>> from sktactile.control import SlipController
    >>> controller = SlipController()  # no prediction: the rule on the measured frame
    >>> controller.update([55.2, 46.0, 8.0]), controller.update([55.2, 46.0, 0.5])
    (False, True)
    """

    def __init__(self, forecaster=None, *, horizon=None, n_primer=150, layout=None,
                 force_threshold_n=SLIP_FORCE_N, edge_threshold_mm=SLIP_EDGE_MM,
                 risk=None, adaptation_rate=0.0):
        self.layout = _palm_layout(layout)
        if risk is not None:
            if isinstance(risk, bool) or not isinstance(risk, numbers.Real) \
                    or not 0 < risk < 0.5:
                raise ValueError(f"risk must be a number in (0, 0.5) or None, got {risk!r}.")
            if forecaster is None:
                raise ValueError("risk acts on the forecast's interval: give a forecaster.")
            risk = float(risk)
        self.risk = risk
        self.adaptation_rate = adaptation_rate
        self.force_threshold_n = _check_positive("force_threshold_n", force_threshold_n)
        self.edge_threshold_mm = _check_positive("edge_threshold_mm", edge_threshold_mm)
        if not isinstance(n_primer, numbers.Integral) or isinstance(n_primer, bool) \
                or n_primer < 0:
            raise ValueError(f"n_primer must be a non-negative integer, got {n_primer!r}.")
        self.n_primer = int(n_primer)
        self.forecaster = forecaster
        if forecaster is not None:
            if not hasattr(forecaster, "stream"):
                raise TypeError(
                    f"forecaster must be a fitted forecaster with a stream() method (an "
                    f"ESNRegressor), got {type(forecaster).__name__}."
                )
            if not isinstance(horizon, numbers.Integral) or isinstance(horizon, bool) \
                    or horizon < 1:
                raise ValueError(
                    f"horizon must be a positive number of frames with a forecaster, got "
                    f"{horizon!r}."
                )
            n_in = getattr(forecaster, "n_features_in_", None)
            if n_in != 3:
                raise ValueError(
                    f"the forecaster must be fitted on the palm's 3 channels (cop_x, cop_y, "
                    f"force); it has n_features_in_={n_in}."
                )
            self.horizon = int(horizon)
        else:
            self.horizon = None
        self.reset()

    def reset(self):
        """Start a new trial (empties the forecaster's stream)."""
        if self.forecaster is None:
            self._stream = None
        elif self.risk is None:
            self._stream = self.forecaster.stream(self.horizon)
        else:
            self._stream = self.forecaster.stream(
                self.horizon, coverage=1.0 - 2.0 * self.risk,
                adaptation_rate=self.adaptation_rate, n_warmup=self.n_primer)
        self.n_seen = 0
        self.last_forecast = None
        self.last_interval = None
        return self

    def _fires(self, palm, interval=None):
        return slip_rule(palm, layout=self.layout, force_threshold_n=self.force_threshold_n,
                         edge_threshold_mm=self.edge_threshold_mm, interval=interval)

    def update(self, palm):
        """Take one measured frame; return whether to close the hand now.

        Parameters
        ----------
        palm : array-like of shape (3,)
            Palm ``cop_x`` (mm), ``cop_y`` (mm), ``force`` (N) of this frame.

        Returns
        -------
        close : bool
            Whether the rule fires on this frame or, once the primer is complete, on any step
            of the forecast that follows it.
        """
        palm = np.asarray(palm, dtype=float)
        if palm.shape != (3,):
            raise ValueError(
                f"palm must be one frame of the palm's 3 channels, shape (3,); got {palm.shape}."
            )
        self.n_seen += 1
        fire = bool(self._fires(palm))
        if self._stream is not None:
            if self.risk is None:
                forecast, interval = self._stream.update(palm), None
            else:
                forecast, interval = self._stream.update(palm, return_interval=True)
            if self.n_seen >= self.n_primer:
                self.last_forecast, self.last_interval = forecast, interval
                fire = fire or bool(self._fires(forecast, interval).any())
        return fire
