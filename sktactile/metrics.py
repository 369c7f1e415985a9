"""Forecast errors on section-major tactile channels, error-by-horizon curves and scorers.

Tactile channels are section-major: ``cop_x`` (mm), ``cop_y`` (mm), ``force`` (N) for each
section, so an array with ``C`` channels on its last axis holds ``C / 3`` sections (39
channels: the 13 sections of the Allegro layout; 3 channels: one section, e.g. the palm).
Arrays may be ``(n_windows, horizon, C)`` forecasts, ``(n_steps, C)`` sequences, or any
``(..., C)``.
"""

import numbers

import numpy as np
from sklearn.metrics import get_scorer as _sklearn_get_scorer
from sklearn.metrics import make_scorer
from sklearn.utils import Bunch

from sktactile.preprocessing._layout import check_layout

__all__ = [
    "cop_error",
    "error_by_horizon",
    "force_error",
    "forecast_mse",
    "get_scorer",
    "neg_cop_error_scorer",
    "neg_force_error_scorer",
    "neg_forecast_mse_scorer",
]

_REDUCE = ("mean", "section", "horizon", "none")


def _names_for(n_sections, layout):
    if layout is not None:
        names = tuple(layout.section_names)
        if len(names) != n_sections:
            raise ValueError(
                f"The arrays hold {n_sections} sections ({3 * n_sections} channels) but the "
                f"layout has {len(names)}."
            )
        return names
    default = check_layout(None)
    if default.n_sections == n_sections:
        return default.section_names
    return tuple(f"section{k}" for k in range(n_sections))


def _check_pair(y_true, y_pred, sections, layout):
    y_true = np.asarray(y_true, dtype=float)
    y_pred = np.asarray(y_pred, dtype=float)
    if y_true.shape != y_pred.shape:
        raise ValueError(
            f"y_true and y_pred must have the same shape, got {y_true.shape} and {y_pred.shape}."
        )
    if y_true.ndim < 1 or y_true.shape[-1] == 0 or y_true.shape[-1] % 3 != 0:
        raise ValueError(
            "The last axis must hold section-major channels (cop_x, cop_y, force per section): "
            f"a multiple of 3, got shape {y_true.shape}."
        )
    n_sections = y_true.shape[-1] // 3
    if sections is None:
        idx = np.arange(n_sections)
    else:
        if isinstance(sections, str | numbers.Integral):
            sections = [sections]
        names = _names_for(n_sections, layout)
        idx = []
        for s in sections:
            if isinstance(s, str):
                if s not in names:
                    hint = "" if layout is not None else (
                        " These are the default names (the Allegro layout's for 13 sections, "
                        "'section0', ... otherwise): to use your sections' names, pass the "
                        "layout that made the channels, e.g. layout=data.layout or "
                        "layout=sectioner.layout_.")
                    raise ValueError(
                        f"Unknown section {s!r}; the sections are {list(names)}.{hint}")
                idx.append(names.index(s))
            elif isinstance(s, numbers.Integral) and 0 <= s < n_sections:
                idx.append(int(s))
            else:
                raise ValueError(f"Section index {s!r} outside [0, {n_sections - 1}].")
        idx = np.asarray(idx, dtype=int)
        if idx.size == 0:
            raise ValueError("sections is empty: select at least one section.")
    shape = y_true.shape[:-1] + (n_sections, 3)
    return y_true.reshape(shape)[..., idx, :], y_pred.reshape(shape)[..., idx, :]


def _reduce(err, reduce):
    # err: (..., n_sections)
    if reduce == "none":
        return err
    if reduce == "mean":
        return float(np.mean(err))
    if reduce == "section":
        return err.reshape(-1, err.shape[-1]).mean(axis=0)
    if reduce == "horizon":
        if err.ndim < 2:
            raise ValueError('reduce="horizon" needs arrays with a time axis: (..., horizon, C).')
        moved = np.moveaxis(err, -2, 0)  # (horizon, ..., n_sections)
        return moved.reshape(moved.shape[0], -1).mean(axis=1)
    raise ValueError(f"reduce must be one of {_REDUCE}, got {reduce!r}.")


def cop_error(y_true, y_pred, *, sections=None, layout=None, reduce="mean"):
    """Euclidean centre-of-pressure error (mm).

    Parameters
    ----------
    y_true, y_pred : array-like of shape (..., 3 * n_sections)
        Section-major tactile channels (``cop_x``, ``cop_y``, ``force`` per section), e.g.
        ``(n_windows, horizon, 39)``.
    sections : str, int or list of them, default=None
        Sections to score (names or indices); ``None``: all. Names resolve through
        ``layout``, or the Allegro names when there are 13 sections.
    layout : TekscanLayout, default=None
        Layout that names the sections.
    reduce : {"mean", "section", "horizon", "none"}, default="mean"
        ``"mean"``: one float over everything; ``"section"``: per section
        ``(n_selected,)``; ``"horizon"``: per step of the second-to-last axis
        ``(horizon,)`` averaged over windows and sections; ``"none"``: the distance of every
        step and section ``(..., n_selected)``.

    Returns
    -------
    error : float or ndarray
        ``sqrt((x_true - x_pred)**2 + (y_true - y_pred)**2)`` reduced as asked.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.metrics import cop_error
    >>> y_true = np.array([[0.0, 0.0, 1.0]])  # palm only: cop_x, cop_y, force
    >>> y_pred = np.array([[3.0, 4.0, 1.5]])
    >>> cop_error(y_true, y_pred)
    5.0
    """
    t, p = _check_pair(y_true, y_pred, sections, layout)
    err = np.hypot(t[..., 0] - p[..., 0], t[..., 1] - p[..., 1])
    return _reduce(err, reduce)


def force_error(y_true, y_pred, *, sections=None, layout=None, reduce="mean"):
    """Absolute total-force error (N).

    Parameters
    ----------
    y_true, y_pred : array-like of shape (..., 3 * n_sections)
        Section-major tactile channels.
    sections : str, int or list of them, default=None
        Sections to score; ``None``: all.
    layout : TekscanLayout, default=None
        Layout that names the sections.
    reduce : {"mean", "section", "horizon", "none"}, default="mean"
        As in :func:`cop_error`.

    Returns
    -------
    error : float or ndarray
        ``|force_true - force_pred|`` reduced as asked.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.metrics import force_error
    >>> force_error(np.array([[0.0, 0.0, 1.0]]), np.array([[3.0, 4.0, 1.5]]))
    0.5
    """
    t, p = _check_pair(y_true, y_pred, sections, layout)
    return _reduce(np.abs(t[..., 2] - p[..., 2]), reduce)


def forecast_mse(y_true, y_pred):
    """Mean squared error over all windows, steps and channels of any shape.

    scikit-learn's ``mean_squared_error`` accepts at most 2-D targets; forecasts are
    ``(n_windows, horizon, C)``.

    Parameters
    ----------
    y_true, y_pred : array-like of the same shape
        True values and forecasts, e.g. ``(n_windows, horizon, C)``.

    Returns
    -------
    mse : float
        Mean of the squared differences over every axis.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.metrics import forecast_mse
    >>> forecast_mse(np.zeros((2, 3, 1)), np.ones((2, 3, 1)))
    1.0
    """
    y_true = np.asarray(y_true, dtype=float)
    y_pred = np.asarray(y_pred, dtype=float)
    if y_true.shape != y_pred.shape:
        raise ValueError(
            f"y_true and y_pred must have the same shape, got {y_true.shape} and {y_pred.shape}."
        )
    return float(np.mean((y_true - y_pred) ** 2))


def error_by_horizon(y_true, y_pred, *, kind="cop", sections=None, layout=None, rate=None):
    """Error curve over the forecast horizon: mean and spread over windows per step.

    The error of each window and step is averaged over the selected sections, then the
    mean and standard deviation over windows are taken at each step (the paper's
    Figs. 6-8 plot these as a line and a band).

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_windows, horizon, 3 * n_sections)
        Forecast targets and predictions.
    kind : {"cop", "force"}, default="cop"
        CoP error (mm) or force error (N).
    sections : str, int or list of them, default=None
        Sections to include; ``None``: all.
    layout : TekscanLayout, default=None
        Layout that names the sections.
    rate : float, default=None
        Frame rate in Hz; when given, ``time_s`` holds the lead time of each step.

    Returns
    -------
    curve : Bunch
        ``mean`` and ``std`` (horizon,), ``errors`` (n_windows, horizon), ``step``
        (1 .. horizon) and ``time_s`` (``step / rate``, or None).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.metrics import error_by_horizon
    >>> y_true = np.zeros((2, 3, 3))
    >>> y_pred = np.zeros((2, 3, 3))
    >>> y_pred[:, :, 2] = [[0.0, 1.0, 2.0], [0.0, 3.0, 2.0]]
    >>> curve = error_by_horizon(y_true, y_pred, kind="force", rate=100)
    >>> curve.mean.tolist(), curve.std.tolist(), curve.time_s.tolist()
    ([0.0, 2.0, 2.0], [0.0, 1.0, 0.0], [0.01, 0.02, 0.03])
    """
    if kind not in ("cop", "force"):
        raise ValueError(f'kind must be "cop" or "force", got {kind!r}.')
    if np.ndim(y_true) != 3:
        raise ValueError(
            "error_by_horizon needs 3-D arrays (n_windows, horizon, n_channels), got shape "
            f"{np.shape(y_true)}."
        )
    func = cop_error if kind == "cop" else force_error
    errors = func(y_true, y_pred, sections=sections, layout=layout, reduce="none").mean(axis=-1)
    step = np.arange(1, errors.shape[1] + 1)
    time_s = None
    if rate is not None:
        if not isinstance(rate, numbers.Real) or not rate > 0:
            raise ValueError(f"rate must be a positive number (Hz), got {rate!r}.")
        time_s = step / float(rate)
    return Bunch(
        mean=errors.mean(axis=0), std=errors.std(axis=0), errors=errors, step=step, time_s=time_s
    )


neg_cop_error_scorer = make_scorer(cop_error, greater_is_better=False)
neg_force_error_scorer = make_scorer(force_error, greater_is_better=False)
neg_forecast_mse_scorer = make_scorer(forecast_mse, greater_is_better=False)

_SCORERS = {
    "neg_cop_error": cop_error,
    "neg_force_error": force_error,
    "neg_forecast_mse": forecast_mse,
}


def get_scorer(scoring, **kwargs):
    """A scorer by name, for ``scoring=`` in search-CV on 3-D targets.

    Parameters
    ----------
    scoring : str or callable
        ``"neg_cop_error"``, ``"neg_force_error"``, ``"neg_forecast_mse"`` (sktactile's,
        accepting ``(n_windows, horizon, C)`` targets), any name that
        :func:`sklearn.metrics.get_scorer` knows, or a callable (returned as is).
    **kwargs : dict
        Passed to the metric (e.g. ``sections=["palm"]``); sktactile names only.

    Returns
    -------
    scorer : callable
        ``scorer(estimator, X, y)``; greater is better (errors are negated).

    Examples
    --------
    >>> from sktactile.metrics import get_scorer
    >>> scorer = get_scorer("neg_cop_error", sections=["palm"])
    >>> scorer._score_func.__name__, scorer._sign
    ('cop_error', -1)
    """
    if callable(scoring):
        return scoring
    if scoring in _SCORERS:
        return make_scorer(_SCORERS[scoring], greater_is_better=False, **kwargs)
    if kwargs:
        raise ValueError(
            f"Keyword arguments are only accepted with {sorted(_SCORERS)}, not {scoring!r}."
        )
    return _sklearn_get_scorer(scoring)
