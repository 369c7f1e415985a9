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


def slip_margins(channels, *, layout=None):
    """Palm force (N) and palm CoP distance to the palm's edge (mm) of tactile channels.

    Parameters
    ----------
    channels : array-like of shape (..., 3) or (..., 3 * n_sections)
        Palm ``(cop_x, cop_y, force)`` in mm, mm, N, or all section channels of the
        layout (as :class:`~sktactile.preprocessing.TekscanSectioner` returns them).
    layout : TekscanLayout, default=None
        Layout giving the palm's outline; ``None``: the Allegro layout.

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
    """
    layout = _palm_layout(layout)
    palm = _palm_channels(channels, layout)
    return palm[..., 2], layout.edge_distance_mm(palm[..., :2], "palm")


def slip_rule(channels, *, layout=None, force_threshold_n=SLIP_FORCE_N,
              edge_threshold_mm=SLIP_EDGE_MM):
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

    Returns
    -------
    slip : ndarray of bool, shape (...)
        Where the rule fires (a NaN CoP never fires the edge part).

    Examples
    --------
    >>> from sktactile.control import slip_rule
    >>> slip_rule([[55.2, 46.0, 8.0], [55.2, 46.0, 0.9], [107.0, 46.0, 8.0]]).tolist()
    [False, True, True]
    """
    force_threshold_n = _check_positive("force_threshold_n", force_threshold_n)
    edge_threshold_mm = _check_positive("edge_threshold_mm", edge_threshold_mm)
    force, edge = slip_margins(channels, layout=layout)
    return (force < force_threshold_n) | (edge < edge_threshold_mm)


# ---------------------------------------------------------------------------- controller
class SlipController:
    """Close the hand when the measured frame or its forecast crosses the slip rule.

    At each frame the controller evaluates :func:`slip_rule` on the measured palm channels
    and, once the forecaster's reservoir has seen ``n_primer`` frames, on each of the
    ``horizon`` forecast steps that the stream returns from there. It asks to close as soon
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

    Attributes
    ----------
    n_seen : int
        Frames received since :meth:`reset`.
    last_forecast : ndarray of shape (horizon, 3) or None
        The latest forecast used (``None`` while not forecasting).

    Examples
    --------
    >>> from sktactile.control import SlipController
    >>> controller = SlipController()  # no prediction: the rule on the measured frame
    >>> controller.update([55.2, 46.0, 8.0]), controller.update([55.2, 46.0, 0.5])
    (False, True)
    """

    def __init__(self, forecaster=None, *, horizon=None, n_primer=150, layout=None,
                 force_threshold_n=SLIP_FORCE_N, edge_threshold_mm=SLIP_EDGE_MM):
        self.layout = _palm_layout(layout)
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
        self._stream = None if self.forecaster is None else self.forecaster.stream(self.horizon)
        self.n_seen = 0
        self.last_forecast = None
        return self

    def _fires(self, palm):
        return slip_rule(palm, layout=self.layout, force_threshold_n=self.force_threshold_n,
                         edge_threshold_mm=self.edge_threshold_mm)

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
            forecast = self._stream.update(palm)
            if self.n_seen >= self.n_primer:
                self.last_forecast = forecast
                fire = fire or bool(self._fires(forecast).any())
        return fire
