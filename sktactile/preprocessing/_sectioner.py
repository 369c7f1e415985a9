"""Raw Tekscan counts to per-section centre of pressure and total force."""

import numbers

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_array, check_is_fitted, validate_data

from sktactile.preprocessing._layout import TekscanLayout, check_layout
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import Interval, StrOptions, _fit_context


class TekscanSectioner(VersionedStateMixin, TransformerMixin, BaseEstimator):
    """Raw Tekscan counts to per-section centre of pressure and total force.

    For each section of the layout, the transformer computes the force-weighted centre of
    pressure ``cop_x``, ``cop_y`` (mm, in the section's frame) and the total force (N):
    ``(..., n_taxels)`` counts become ``(..., 3 * n_sections)`` channels, section-major
    (``palm_cop_x, palm_cop_y, palm_force, index_proximal_cop_x, ...``): 39 channels for the
    default 13-section Allegro layout.

    Parameters
    ----------
    layout : TekscanLayout, callable or None, default=None
        Taxel layout; ``None``: :meth:`TekscanLayout.allegro` (1050 taxels). A callable is
        called in ``fit`` with the number of taxels of ``X`` and must return a layout of that
        size (e.g. :meth:`TekscanLayout.strip` for a single strip of taxels).
    newtons_per_count : float, default=0.007
        Force (N) of one unit of ``X`` on one taxel: 0.007 for the paper's raw counts
        (0-255, the simulated dataset's); your sensor's calibration for counts read from
        its exports; ``1.0`` when ``X`` already holds newtons per taxel, as
        :func:`sktactile.io.load_recording` returns and
        ``tekscan_to_taxels(rec, layout, units="newtons")`` gives. A read recording
        never meets this default silently: :func:`sktactile.io.tekscan_to_taxels` asks
        for its ``units`` (:ref:`raw_counts`).
    noise_threshold : float, default=0
        Counts below this value are treated as zero (Tekscan's noise threshold).
    empty : {"center", "nan", "hold"}, default="center"
        Centre of pressure of a section without load (total force 0 after thresholding):

        - ``"center"``: the section's mean taxel centre (finite, constant: safe input for an
          ESN, and the force channel still says 0 N);
        - ``"nan"``: NaN (mathematically honest, but an ESN cannot consume it);
        - ``"hold"``: the last centre of pressure of that section in the same sequence
          (along the time axis; the section centre before any load).
    nan_policy : {"raise", "zero"}, default="raise"
        What to do with NaN counts (e.g. cells outside a sensor outline): raise a
        ``ValueError`` or count them as 0.

    Attributes
    ----------
    layout_ : TekscanLayout
        The layout used.
    n_features_in_ : int
        Number of taxels (``layout_.n_taxels``).
    feature_names_in_ : ndarray of str
        Input names, when fitted on a DataFrame with string column names.

    See Also
    --------
    TekscanLayout : taxel geometry.
    sktactile.io.read_tekscan : read Tekscan ASCII exports.

    Notes
    -----
    Input may be 2-D ``(n_frames, n_taxels)`` (frames in time order, which matters only for
    ``empty="hold"``) or 3-D ``(n_sequences, n_steps, n_taxels)``; the output keeps the
    leading axes. The computation is a single matrix product per block of frames with a
    ``(n_taxels, 3 * n_sections)`` weight matrix, so throughput does not depend on the
    number of sections (see ``benchmarks/bench_sectioner.py``).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.preprocessing import TekscanSectioner
    >>> counts = np.zeros((1, 1050))
    >>> counts[0, 25] = 100  # palm taxel at row 1, column 1 (24 columns a row)
    >>> out = TekscanSectioner().fit_transform(counts)
    >>> out.shape
    (1, 39)
    >>> out[0, :3].round(3).tolist()  # palm cop_x, cop_y (mm), force (N)
    [6.9, 6.9, 0.7]
    """

    _parameter_constraints = {
        "layout": [TekscanLayout, callable, None],
        "newtons_per_count": [Interval(numbers.Real, 0, None, closed="neither")],
        "noise_threshold": [Interval(numbers.Real, 0, None, closed="left")],
        "empty": [StrOptions({"center", "nan", "hold"})],
        "nan_policy": [StrOptions({"raise", "zero"})],
    }

    _BLOCK = 1024  # frames per matrix product: cache-sized blocks, bounded memory

    def __init__(
        self,
        layout=None,
        *,
        newtons_per_count=0.007,
        noise_threshold=0,
        empty="center",
        nan_policy="raise",
    ):
        self.layout = layout
        self.newtons_per_count = newtons_per_count
        self.noise_threshold = noise_threshold
        self.empty = empty
        self.nan_policy = nan_policy

    def _check_counts(self, X, reset):
        finite = True if self.nan_policy == "raise" else "allow-nan"
        X = check_array(X, allow_nd=True, dtype=None, ensure_all_finite=False, input_name="X")
        if X.ndim > 3:
            raise ValueError(
                f"X must be 2-D (n_frames, n_taxels) or 3-D (n_sequences, n_steps, n_taxels), "
                f"got {X.ndim}-D."
            )
        if reset:
            self.layout_ = check_layout(self.layout, X.shape[-1])
        lead = X.shape[:-1]
        X2 = X.reshape(-1, X.shape[-1])
        X2 = validate_data(
            self,
            X2,
            reset=reset,
            dtype=[np.float64, np.float32, np.uint8, np.uint16, np.int16, np.int32, np.int64],
            ensure_all_finite=finite,
            ensure_min_samples=1,
        )
        if X2.dtype.kind == "f":
            if self.nan_policy == "zero" and np.isnan(X2).any():
                X2 = np.where(np.isnan(X2), 0, X2)
        if X2.dtype.kind in "fi" and X2.size and X2.min() < 0:
            bad = np.argwhere(X2 < 0)[0]
            raise ValueError(
                f"Negative values in data passed to {type(self).__name__}: Tekscan counts are "
                f">= 0 (found {X2[tuple(bad)]} at frame {bad[0]}, taxel {bad[1]})."
            )
        return X2, lead

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check the layout and the width of ``X``.

        Parameters
        ----------
        X : array-like, shape (n_frames, n_taxels) or (n_sequences, n_steps, n_taxels)
            Raw counts (>= 0).
        y : None
            Ignored.

        Returns
        -------
        self : TekscanSectioner
            The fitted transformer (``layout_``).
        """
        self._check_counts(X, reset=True)
        layout = self.layout_
        n_sec = layout.n_sections
        W = np.zeros((layout.n_taxels, 3 * n_sec))
        cols = 3 * layout.section_index
        rows = np.arange(layout.n_taxels)
        W[rows, cols] = layout.positions_mm[:, 0]
        W[rows, cols + 1] = layout.positions_mm[:, 1]
        W[rows, cols + 2] = 1.0
        self._weights = W
        self._centers = layout.section_centers_mm()
        return self

    def transform(self, X):
        """Centre of pressure and force of each section.

        Parameters
        ----------
        X : array-like, shape (n_frames, n_taxels) or (n_sequences, n_steps, n_taxels)
            Raw counts (>= 0).

        Returns
        -------
        channels : ndarray of float64, shape (n_frames, 3 * n_sections) or \
(n_sequences, n_steps, 3 * n_sections)
            ``cop_x`` (mm), ``cop_y`` (mm), ``force`` (N) of each section, section-major.
        """
        check_is_fitted(self)
        X2, lead = self._check_counts(X, reset=False)
        n = X2.shape[0]
        out = np.empty((n, self._weights.shape[1]))
        thr = self.noise_threshold
        buf = np.empty((min(n, self._BLOCK), X2.shape[1]))
        for start in range(0, n, self._BLOCK):
            stop = min(start + self._BLOCK, n)
            block = buf[: stop - start]
            np.copyto(block, X2[start:stop], casting="unsafe")
            if thr > 0:
                block[block < thr] = 0.0
            np.matmul(block, self._weights, out=out[start:stop])
        sums = out[:, 2::3]
        empty = sums <= 0
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, 0::3] /= sums
            out[:, 1::3] /= sums
        out[:, 2::3] *= self.newtons_per_count
        out = out.reshape(lead + (out.shape[1],))
        empty = empty.reshape(lead + (empty.shape[1],))
        if empty.any():
            self._fill_empty(out, empty)
        return out

    def stream(self):
        """Return the one-frame form of :meth:`transform`, for real-time use.

        ``update(frame)`` sections one frame of counts, as :meth:`transform` sections
        each frame of a sequence (``empty="hold"`` holds the last loaded centre of
        pressure since the last ``reset()``, as it holds along a sequence), in one pass
        over the taxels with the section of each precomputed and no allocation: about
        2 microseconds for the 1050 taxels of the Allegro layout, a small part of an ESN
        update. It is what a fitted :class:`sktactile.pipeline.Pipeline` runs for this
        step in its ``stream()``.

        Returns
        -------
        stream : SectionerStream
            ``update(frame) -> (3 * n_sections,)``, ``reset()``.
        """
        check_is_fitted(self)
        return SectionerStream(self)

    def _fill_empty(self, out, empty):
        centers = self._centers
        cop = (out[..., 0::3], out[..., 1::3])
        if self.empty == "nan":
            for c in cop:
                c[empty] = np.nan
            return
        if self.empty == "center":
            for axis, c in enumerate(cop):
                c[empty] = np.broadcast_to(centers[:, axis], empty.shape)[empty]
            return
        # hold: forward fill along the time axis (axis -2), the centre before any load
        shape = empty.shape
        t_axis = empty.ndim - 2
        steps = np.arange(shape[t_axis]).reshape((-1, 1))
        last = np.where(empty, -1, steps)
        np.maximum.accumulate(last, axis=t_axis, out=last)
        never = last < 0
        safe = np.where(never, 0, last)
        for axis, c in enumerate(cop):
            held = np.take_along_axis(c, safe, axis=t_axis)
            held[never] = np.broadcast_to(centers[:, axis], shape)[never]
            c[...] = held

    def get_feature_names_out(self, input_features=None):
        """Get the output channel names, e.g. ``palm_cop_x``.

        Parameters
        ----------
        input_features : array-like of str, default=None
            Ignored except for a length check against ``n_features_in_``.

        Returns
        -------
        feature_names_out : ndarray of str
            ``<section>_cop_x``, ``<section>_cop_y``, ``<section>_force`` per section.
        """
        check_is_fitted(self)
        if input_features is not None and len(input_features) != self.n_features_in_:
            raise ValueError(
                f"input_features should have length {self.n_features_in_}, "
                f"got {len(input_features)}."
            )
        return self.layout_.feature_names()

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        tags.input_tags.allow_nan = self.nan_policy == "zero"
        tags.input_tags.three_d_array = True
        return tags


class SectionerStream:
    """One frame at a time through a fitted :class:`TekscanSectioner` (its ``stream()``).

    The section of each taxel, its position and the centres of the sections are taken
    from the sectioner once; each :meth:`update` writes the frame's channels into a
    buffer of this stream's and returns it (a view, overwritten by the next update: copy
    it to keep it).

    Parameters
    ----------
    sectioner : TekscanSectioner
        A fitted sectioner.

    Attributes
    ----------
    n_seen : int
        Frames sectioned since the last :meth:`reset`.
    """

    def __init__(self, sectioner):
        from sktactile.preprocessing import _frame_kernels

        layout = sectioner.layout_
        self._kernel = _frame_kernels.section_frame
        self._n_taxels = int(layout.n_taxels)
        self._section = np.ascontiguousarray(layout.section_index, dtype=np.int64)
        pos = np.asarray(layout.positions_mm, dtype=np.float64)
        self._px = np.ascontiguousarray(pos[:, 0])
        self._py = np.ascontiguousarray(pos[:, 1])
        self._threshold = float(sectioner.noise_threshold)
        self._npc = float(sectioner.newtons_per_count)
        self._nan_zero = sectioner.nan_policy == "zero"
        self._empty = sectioner.empty
        self._centers = np.asarray(sectioner._centers, dtype=np.float64)
        self._frame = np.zeros(self._n_taxels)
        self._out = np.empty(3 * layout.n_sections)
        # the kernel loaded (from Numba's disk cache, or compiled) here, not at the first frame
        self._kernel(self._frame, self._section, self._px, self._py, self._threshold,
                     self._npc, self._nan_zero, self._out)
        self.reset()

    def reset(self):
        """Forget the frames seen (``empty="hold"`` starts again from the centres)."""
        self._held = self._centers.copy()
        self.n_seen = 0

    def update(self, frame):
        """Section one frame of counts.

        Parameters
        ----------
        frame : array-like of shape (n_taxels,)
            Counts (>= 0) of every taxel of the layout.

        Returns
        -------
        channels : ndarray of shape (3 * n_sections,)
            ``cop_x`` (mm), ``cop_y`` (mm), ``force`` (N) of each section, section-major
            (this stream's buffer: the next update overwrites it).
        """
        frame = np.asarray(frame)
        if frame.shape != (self._n_taxels,):
            raise ValueError(
                f"frame must have shape ({self._n_taxels},) (the taxels of the sectioner's "
                f"layout); got {frame.shape}."
            )
        np.copyto(self._frame, frame, casting="unsafe")
        out = self._out
        status = self._kernel(self._frame, self._section, self._px, self._py,
                              self._threshold, self._npc, self._nan_zero, out)
        if status < 0:
            i = -1 - status
            v = self._frame[i]
            if np.isnan(v):
                raise ValueError(
                    f"frame holds NaN at taxel {i}; TekscanSectioner(nan_policy='zero') "
                    "counts NaN as 0."
                )
            raise ValueError(
                f"Tekscan counts are finite and >= 0; the frame holds {v} at taxel {i}."
            )
        cop = out.reshape(-1, 3)
        if status:
            empty = np.isnan(cop[:, 0])
            if self._empty == "hold":
                cop[empty, :2] = self._held[empty]
            elif self._empty == "center":
                cop[empty, :2] = self._centers[empty]
        if self._empty == "hold":
            np.copyto(self._held, cop[:, :2])
        self.n_seen += 1
        return out
