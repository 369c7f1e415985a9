"""Plot helpers: a pressure frame on the hand, a forecast against the truth, error curves.

matplotlib is imported inside each function (``pip install 'sktactile[plot]'``), so
``import sktactile.plotting`` stays light. Every function draws on ``ax`` when given (or on
a new figure) and returns the :class:`matplotlib.axes.Axes` it drew on, so that plots can be
combined and restyled.
"""

import numbers

import numpy as np

from sktactile.preprocessing._layout import check_layout
from sktactile.utils import import_optional_dependency

__all__ = [
    "plot_error_by_horizon",
    "plot_forecast",
    "plot_pressure_map",
    "plot_slip_trial",
    "section_to_sheet",
]

# Gap (in taxel pitches) between sections when a layout without a sensor sheet is drawn.
_GAP = 1.0


def _pyplot():
    import_optional_dependency("matplotlib", purpose="sktactile.plotting")
    return import_optional_dependency("matplotlib.pyplot", purpose="sktactile.plotting")


def _axes(ax, figsize):
    if ax is not None:
        return ax
    plt = _pyplot()
    _, ax = plt.subplots(figsize=figsize)
    return ax


def _sheet_cells(layout):
    """(row, col) sheet cell of every taxel: the layout's grid, or sections side by side."""
    if layout.grid_shape is not None:
        rows, cols = np.divmod(layout.grid_index, layout.grid_shape[1])
        return rows.astype(float), cols.astype(float), layout.grid_shape
    # No sheet: place each section's taxels at their own positions, sections in a row.
    pitch = layout.pitch_mm
    rows = np.empty(layout.n_taxels)
    cols = np.empty(layout.n_taxels)
    offset = 0.0
    height = 0.0
    for k in range(layout.n_sections):
        idx = np.flatnonzero(layout.section_index == k)
        p = layout.positions_mm[idx] / pitch
        c = np.rint(p[:, 0] - p[:, 0].min())
        r = np.rint(p[:, 1] - p[:, 1].min())
        cols[idx] = c + offset
        rows[idx] = r
        offset += c.max() + 1 + _GAP
        height = max(height, r.max() + 1)
    return rows, cols, (int(height), int(np.ceil(offset - _GAP)))


def section_to_sheet(layout, points, section):
    """Map points of a section's frame (mm) to sheet coordinates ``(col, row)``.

    The map is the affine transform that takes the section's taxel centres
    (``layout.positions_mm``) to the centres of their sheet cells (the layout's
    ``grid_index``, or the side-by-side drawing of :func:`plot_pressure_map` for a layout
    without a sheet), fitted by least squares; for rectangular sections it is exact. Use it
    to draw centres of pressure on a pressure map.

    Parameters
    ----------
    layout : TekscanLayout
        The layout.
    points : array-like of shape (..., 2)
        Points ``(x, y)`` in mm in the section's frame.
    section : int or str
        Section index or name.

    Returns
    -------
    sheet : ndarray of shape (..., 2)
        ``(col, row)`` in cell units; the cell ``(r, c)`` spans ``[c - 0.5, c + 0.5]`` x
        ``[r - 0.5, r + 0.5]``, as in :func:`matplotlib.pyplot.imshow`.

    Examples
    --------
    >>> from sktactile.plotting import section_to_sheet
    >>> from sktactile.preprocessing import TekscanLayout
    >>> # one 2 x 3 section (1 mm pitch) whose taxel (0, 0) sits on sheet cell (1, 1)
    >>> layout = TekscanLayout.from_grids([(2, 3)], ["pad"], pitch_mm=1.0,
    ...                                   grid_shape=(3, 4), grid_origins=[(1, 1)])
    >>> section_to_sheet(layout, [0.5, 0.5], "pad").round(6).tolist()  # taxel (0, 0)
    [1.0, 1.0]
    >>> section_to_sheet(layout, [2.0, 1.0], "pad").round(6).tolist()  # between taxels
    [2.5, 1.5]
    """
    k = layout.section_names.index(section) if isinstance(section, str) else int(section)
    if not 0 <= k < layout.n_sections:
        raise ValueError(f"section index {k} is outside [0, {layout.n_sections - 1}].")
    rows, cols, _ = _sheet_cells(layout)
    idx = layout.section_index == k
    A = np.column_stack([layout.positions_mm[idx], np.ones(idx.sum())])
    B = np.column_stack([cols[idx], rows[idx]])
    M = np.linalg.lstsq(A, B, rcond=None)[0]
    p = np.asarray(points, dtype=float)
    if p.shape[-1:] != (2,):
        raise ValueError(f"points must have shape (..., 2), got {p.shape}.")
    return p @ M[:2] + M[2]


def plot_pressure_map(
    frame,
    layout=None,
    *,
    ax=None,
    show_cop=True,
    newtons_per_count=0.007,
    outlines=True,
    labels=False,
    cmap="viridis",
    vmax=None,
    colorbar=True,
):
    """Draw one Tekscan frame on the hand layout, with the centre of pressure per section.

    Each taxel is one cell of the layout's sensor sheet (``grid_shape`` / ``grid_index``,
    e.g. the 48 x 26 flattened drawing of :meth:`TekscanLayout.allegro`); a layout without
    a sheet is drawn section by section, side by side. Cells outside every section are
    blank. With ``show_cop`` a marker sits at the centre of pressure of every loaded
    section, computed by :class:`~sktactile.preprocessing.TekscanSectioner` and mapped onto
    the sheet with :func:`section_to_sheet`; its size grows with the section's force.

    Parameters
    ----------
    frame : array-like of shape (n_taxels,)
        Raw counts of one frame (e.g. ``data.tactile[trial, step]``).
    layout : TekscanLayout, default=None
        ``None``: :meth:`TekscanLayout.allegro`.
    ax : matplotlib Axes, default=None
        Axes to draw on; ``None``: a new figure.
    show_cop : bool, default=True
        Mark the centre of pressure of each section with a load.
    newtons_per_count : float, default=0.007
        Force of one count, for the colour bar (N per taxel).
    outlines : bool, default=True
        Draw the outline of every section.
    labels : bool, default=False
        Write each section's name at its centre.
    cmap : str, default="viridis"
        Colour map of the taxel forces.
    vmax : float, default=None
        Top of the colour scale in N; ``None``: the frame's largest taxel force.
    colorbar : bool, default=True
        Add a colour bar (taxel force in N).

    Returns
    -------
    ax : matplotlib Axes
        ``ax.images[0]`` holds the sheet image (N, NaN outside the sections); the CoP
        markers, if any, are the collection labelled ``"centre of pressure"``.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.plotting import plot_pressure_map
    >>> from sktactile.preprocessing import TekscanLayout
    >>> layout = TekscanLayout.from_grids([(2, 3)], ["pad"], pitch_mm=1.0,
    ...                                   grid_shape=(3, 4), grid_origins=[(1, 1)])
    >>> frame = np.array([100, 0, 100, 0, 0, 0])  # taxels (0, 0) and (0, 2)
    >>> ax = plot_pressure_map(frame, layout, colorbar=False)
    >>> ax.images[0].get_array().filled(np.nan)[1].round(3).tolist()  # sheet row 1 (N)
    [nan, 0.7, 0.0, 0.7]
    >>> ax.collections[0].get_offsets().round(6).tolist()  # CoP between them: cell (1, 2)
    [[2.0, 1.0]]
    """
    from sktactile.preprocessing import TekscanSectioner

    layout = check_layout(layout)
    counts = np.asarray(frame, dtype=float)
    if counts.shape != (layout.n_taxels,):
        raise ValueError(
            f"frame must be one frame of shape (n_taxels,) = ({layout.n_taxels},) for this "
            f"layout; got shape {counts.shape}."
        )
    if not np.all(np.isfinite(counts)) or np.any(counts < 0):
        raise ValueError("frame must hold finite counts >= 0.")
    if not isinstance(newtons_per_count, numbers.Real) or not newtons_per_count > 0:
        raise ValueError(f"newtons_per_count must be > 0, got {newtons_per_count!r}.")
    ax = _axes(ax, (4, 6))

    rows, cols, shape = _sheet_cells(layout)
    image = np.full(shape, np.nan)
    image[rows.astype(int), cols.astype(int)] = counts * newtons_per_count
    top = float(np.nanmax(image)) if vmax is None else float(vmax)
    im = ax.imshow(
        image, origin="lower", cmap=cmap, vmin=0.0, vmax=top if top > 0 else 1.0,
        interpolation="nearest",
    )
    if show_cop:
        sectioner = TekscanSectioner(layout, newtons_per_count=newtons_per_count, empty="nan")
        channels = sectioner.fit_transform(counts[None])[0]
        force = channels[2::3]
        loaded = np.flatnonzero(force > 0)
        if loaded.size:
            pts = np.array(
                [section_to_sheet(layout, channels[3 * k : 3 * k + 2], k) for k in loaded]
            )
            size = 30 + 120 * force[loaded] / force[loaded].max()
            ax.scatter(
                pts[:, 0], pts[:, 1], s=size, marker="X", c="red", edgecolors="white",
                linewidths=0.8, zorder=3, label="centre of pressure",
            )
    if outlines or labels:
        from sktactile.preprocessing._layout import cell_outline

        for k, name in enumerate(layout.section_names):
            idx = layout.section_index == k
            rr, cc = rows[idx].astype(int), cols[idx].astype(int)
            if outlines:
                poly = cell_outline(rr, cc) - 0.5
                poly = np.vstack([poly, poly[:1]])
                ax.plot(poly[:, 0], poly[:, 1], color="0.3", lw=0.8)
            if labels:
                ax.text(
                    cc.mean(), rr.mean(), name.replace("_", "\n"), ha="center", va="center",
                    fontsize=6, color="0.2",
                )
    ax.set_xlabel("sheet column")
    ax.set_ylabel("sheet row")
    ax.set_aspect("equal")
    if colorbar:
        ax.figure.colorbar(im, ax=ax, label="taxel force (N)", shrink=0.8)
    return ax


def _channel_index(channel, feature_names, n_channels):
    if isinstance(channel, str):
        if feature_names is None:
            raise ValueError(
                f"channel={channel!r} is a name: pass feature_names (e.g. "
                "sectioner.get_feature_names_out()) or an integer index."
            )
        names = list(feature_names)
        if channel not in names:
            raise ValueError(f"channel {channel!r} is not one of the feature names.")
        return names.index(channel), channel
    if not isinstance(channel, numbers.Integral) or not -n_channels <= channel < n_channels:
        raise ValueError(f"channel must be an index in [0, {n_channels - 1}], got {channel!r}.")
    index = int(channel) % n_channels
    name = None if feature_names is None else str(list(feature_names)[index])
    return index, name


def plot_forecast(
    primer,
    future,
    forecast,
    *,
    channel=0,
    rate=100.0,
    feature_names=None,
    baselines=None,
    ax=None,
):
    """Draw one window: the primer, the true future and the forecast of one channel.

    Time runs from ``-n_primer / rate`` to ``horizon / rate`` seconds, 0 being the end of
    the primer (where the open-loop forecast starts).

    Parameters
    ----------
    primer : array-like of shape (n_primer, n_channels)
        The steps the model was primed on.
    future : array-like of shape (horizon, n_channels)
        What really followed.
    forecast : array-like of shape (horizon, n_channels)
        The model's forecast (e.g. ``esn.predict(primers)[i]``).
    channel : int or str, default=0
        Channel to draw: an index, or a name from ``feature_names`` (``"palm_force"``).
    rate : float, default=100.0
        Frame rate in Hz.
    feature_names : array-like of str, default=None
        Channel names (e.g. ``TekscanSectioner.get_feature_names_out()``), for ``channel``
        by name and the axis label.
    baselines : dict of str to array-like of shape (horizon, n_channels), default=None
        Further forecasts to draw dashed (e.g. a linear extrapolation).
    ax : matplotlib Axes, default=None
        Axes to draw on; ``None``: a new figure.

    Returns
    -------
    ax : matplotlib Axes
        The lines, in order: primer, future, forecast, then the baselines.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.plotting import plot_forecast
    >>> primer, future = np.zeros((3, 1)), np.ones((2, 1))
    >>> ax = plot_forecast(primer, future, 0.9 * future, rate=10)
    >>> [line.get_xdata().tolist() for line in ax.lines[:2]]
    [[-0.2, -0.1, 0.0], [0.1, 0.2]]
    """
    primer = np.asarray(primer, dtype=float)
    future = np.asarray(future, dtype=float)
    forecast = np.asarray(forecast, dtype=float)
    if primer.ndim != 2 or future.ndim != 2:
        raise ValueError(
            "primer and future must be 2-D (n_steps, n_channels): one window, not a batch; "
            f"got shapes {primer.shape} and {future.shape}."
        )
    if forecast.shape != future.shape or primer.shape[1] != future.shape[1]:
        raise ValueError(
            f"forecast {forecast.shape} must match future {future.shape}, with as many "
            f"channels as primer {primer.shape}."
        )
    if not isinstance(rate, numbers.Real) or not rate > 0:
        raise ValueError(f"rate must be a positive number (Hz), got {rate!r}.")
    c, name = _channel_index(channel, feature_names, primer.shape[1])
    ax = _axes(ax, (7, 3))
    t_primer = (np.arange(primer.shape[0]) - primer.shape[0] + 1) / rate
    t_future = np.arange(1, future.shape[0] + 1) / rate
    ax.plot(t_primer, primer[:, c], color="0.4", label="primer")
    ax.plot(t_future, future[:, c], color="k", label="truth")
    ax.plot(t_future, forecast[:, c], color="C3", label="forecast")
    for k, (label, values) in enumerate((baselines or {}).items()):
        values = np.asarray(values, dtype=float)
        if values.shape != future.shape:
            raise ValueError(
                f"baseline {label!r} has shape {values.shape}, expected {future.shape}."
            )
        ax.plot(t_future, values[:, c], ls="--", color=f"C{k}", label=label)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("time from the end of the primer (s)")
    ax.set_ylabel(name if name is not None else f"channel {c}")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_error_by_horizon(curves, *, ax=None, band=True, ylabel=None):
    """Draw error-by-horizon curves: the mean over windows and a +-1 std band.

    Parameters
    ----------
    curves : Bunch or dict of str to Bunch
        One curve or several by label, each as returned by
        :func:`sktactile.metrics.error_by_horizon` (``mean``, ``std``, ``step``,
        ``time_s``).
    ax : matplotlib Axes, default=None
        Axes to draw on; ``None``: a new figure.
    band : bool, default=True
        Shade ``mean +- std``.
    ylabel : str, default=None
        Axis label, e.g. ``"CoP error (mm)"``.

    Returns
    -------
    ax : matplotlib Axes
        One line per curve, in the order given.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.metrics import error_by_horizon
    >>> from sktactile.plotting import plot_error_by_horizon
    >>> y_true, y_pred = np.zeros((2, 3, 3)), np.ones((2, 3, 3))
    >>> curve = error_by_horizon(y_true, y_pred, kind="force", rate=100)
    >>> ax = plot_error_by_horizon({"ones": curve})
    >>> ax.lines[0].get_xdata().tolist(), ax.lines[0].get_ydata().tolist()
    ([0.01, 0.02, 0.03], [1.0, 1.0, 1.0])
    """
    if hasattr(curves, "mean") and hasattr(curves, "step"):
        curves = {None: curves}
    if not isinstance(curves, dict) or not curves:
        raise TypeError(
            "curves must be a Bunch from sktactile.metrics.error_by_horizon or a non-empty "
            "dict of them."
        )
    ax = _axes(ax, (6, 3))
    timed = None
    for k, (label, curve) in enumerate(curves.items()):
        if not all(hasattr(curve, a) for a in ("mean", "std", "step")):
            raise TypeError(f"curve {label!r} is not a result of error_by_horizon.")
        has_time = getattr(curve, "time_s", None) is not None
        if timed is None:
            timed = has_time
        elif timed != has_time:
            raise ValueError("Mix of curves with and without time_s: give rate to all or none.")
        x = np.asarray(curve.time_s if has_time else curve.step, dtype=float)
        mean = np.asarray(curve.mean, dtype=float)
        std = np.asarray(curve.std, dtype=float)
        ax.plot(x, mean, color=f"C{k}", label=label)
        if band:
            ax.fill_between(x, mean - std, mean + std, color=f"C{k}", alpha=0.2, lw=0)
    ax.set_xlabel("lead time (s)" if timed else "forecast step")
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if any(label is not None for label in curves):
        ax.legend(loc="best", fontsize="small")
    return ax


def plot_slip_trial(record, *, axes=None):
    """Palm force and CoP edge distance of one trial, their forecast minimum, the closing.

    Parameters
    ----------
    record : dict
        A :func:`sktactile.experiments.run_slip_trial` record made with ``return_trace=True``.
    axes : sequence of 2 matplotlib Axes, default=None
        Where to draw force (top) and edge distance (bottom); ``None``: a new figure.

    Returns
    -------
    axes : ndarray of 2 matplotlib Axes
        Each holds, in order, the measured line and the forecast-minimum line; the
        thresholds and event markers follow.

    Examples
    --------
    A trial simulated in MuJoCo (``tests/test_slip_study.py`` runs it in the slow tier):

    >>> from sktactile.control import SlipController
    >>> from sktactile.experiments import run_slip_trial
    >>> rec = run_slip_trial(SlipController(), seed=0, return_trace=True)  # doctest: +SKIP

    or a record written by hand, with the same keys:

    >>> import numpy as np
    >>> from sktactile.plotting import plot_slip_trial
    >>> t = np.arange(5) * 0.01
    >>> trace = {"time_s": t, "palm": np.tile([55.2, 46.0, 8.0], (5, 1)),
    ...          "edge_mm": np.full(5, 46.0), "forecast_min_force_n": np.full(5, np.nan),
    ...          "forecast_min_edge_mm": np.full(5, np.nan), "force_threshold_n": 1.0,
    ...          "edge_threshold_mm": 5.0}
    >>> rec = {"trace": trace, "horizon_ms": 0, "close_time_s": None, "moving_time_s": None,
    ...        "slip_time_s": None, "first_direction": "thumb", "seed": 0,
    ...        "outcome": "no_close"}
    >>> axes = plot_slip_trial(rec)
    >>> [ax.get_ylabel() for ax in axes]
    ['palm force (N)', 'CoP to palm edge (mm)']
    """
    trace = record.get("trace") if isinstance(record, dict) else None
    if trace is None:
        raise ValueError("record has no trace: run run_slip_trial(..., return_trace=True).")
    if axes is None:
        _, axes = _pyplot().subplots(2, 1, sharex=True, figsize=(7, 4.5))
    axes = np.asarray(axes, dtype=object).ravel()
    if axes.size != 2:
        raise ValueError(f"axes must hold 2 Axes (force, edge distance), got {axes.size}.")
    t = trace["time_s"]
    panels = (
        (trace["palm"][:, 2], trace["forecast_min_force_n"], trace["force_threshold_n"],
         "palm force (N)"),
        (trace["edge_mm"], trace["forecast_min_edge_mm"], trace["edge_threshold_mm"],
         "CoP to palm edge (mm)"),
    )
    h = record["horizon_ms"]
    for ax, (measured, fmin, thr, label) in zip(axes, panels, strict=True):
        ax.plot(t, measured, color="k", label="measured")
        ax.plot(t, fmin, color="C3", label=f"forecast min ({h} ms)" if h else "forecast min")
        ax.axhline(thr, color="0.5", ls=":", label="slip rule")
        if record["close_time_s"] is not None:
            ax.axvline(record["close_time_s"], color="C2", label="close command")
        if record["moving_time_s"] is not None:
            ax.axvline(record["moving_time_s"], color="C1", ls="--", label="bottle moving")
        if record["slip_time_s"] is not None:
            ax.axvline(record["slip_time_s"], color="C0", ls="--", label="slipped")
        ax.set_ylabel(label)
    axes[0].set_title(f"{record['first_direction']} first, seed {record['seed']}: "
                      f"{record['outcome'].replace('_', ' ')}")
    axes[0].legend(loc="best", fontsize="small")
    axes[1].set_xlabel("time (s)")
    return axes
