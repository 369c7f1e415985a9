"""Differences of sequences along time: what changes, without the level."""

import numbers

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._sklearn_compat import Interval, _check_feature_names_in, _fit_context
from sktactile.utils._validation import check_3d_input


class Differencer(VersionedStateMixin, TransformerMixin, BaseEstimator):
    """Change of each channel over ``lag`` steps, along the time axis of each sequence.

    ``out[t] = x[t] - x[t - lag]`` for ``t >= lag``, and 0 for the first ``lag`` steps
    (whose change is not observed), so that the sequences keep their length and stay
    aligned with per-step targets. The level of each channel (a grasp that holds the
    object a little higher, a sensor offset, a heavier load) drops out; what remains is
    how the signal moves. A sequence-level estimator behind it then recognises a
    pattern of change across trials that differ in level, e.g. the contents of a bottle
    from its touch signals (see the example "What is in the bottle?").

    Read more in the :ref:`User Guide <sequence_estimators>`.

    Parameters
    ----------
    lag : int, default=1
        Steps between the frames that are subtracted.

    Attributes
    ----------
    n_features_in_ : int
        Number of channels.

    feature_names_in_ : ndarray of shape (n_features_in_,)
        Names of the channels, when fitted on a DataFrame.

    See Also
    --------
    sktactile.esn.ESNClassifier : One label per sequence, often behind this step.
    sktactile.preprocessing.TekscanSectioner : The channels usually differenced.

    Notes
    -----
    Data conventions: a 2-D ``X`` of shape ``(n_steps, n_channels)`` is one sequence; a
    3-D ``X`` of shape ``(n_sequences, n_steps, n_channels)`` a batch of sequences, each
    differenced on its own (no difference is taken across sequences).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.preprocessing import Differencer
    >>> X = np.array([[[1.0], [3.0], [6.0]], [[10.0], [10.0], [9.0]]])
    >>> Differencer().fit_transform(X)[..., 0]
    array([[ 0.,  2.,  3.],
           [ 0.,  0., -1.]])
    """

    _parameter_constraints: dict = {
        "lag": [Interval(numbers.Integral, 1, None, closed="left")],
    }

    def __init__(self, lag=1):
        self.lag = lag

    def _validate(self, X, *, reset):
        ndim = getattr(X if hasattr(X, "ndim") else np.asarray(X), "ndim", 2)
        if ndim == 3:
            return check_3d_input(self, X, reset=reset,
                                  empty_message="sequences need at least one step and one channel")
        if ndim > 3:
            raise ValueError(
                f"X must be 2-D (n_steps, n_channels) or 3-D (n_sequences, n_steps, "
                f"n_channels); got {ndim} dimensions."
            )
        return validate_data(self, X, reset=reset, dtype=np.float64)[None]

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Check ``X`` and record its number of channels.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_channels) or (n_sequences, n_steps, n_channels)
            Sequences.
        y : None
            Ignored.

        Returns
        -------
        self : Differencer
            The fitted transformer.
        """
        self._validate(X, reset=True)
        return self

    def transform(self, X):
        """Difference each sequence over ``lag`` steps.

        Parameters
        ----------
        X : array-like of shape (n_steps, n_channels) or (n_sequences, n_steps, n_channels)
            Sequences with the channels seen in fit.

        Returns
        -------
        X_diff : ndarray of float64, shaped like X
            The changes, 0 for the first ``lag`` steps of each sequence.
        """
        check_is_fitted(self)
        was_2d = getattr(X if hasattr(X, "ndim") else np.asarray(X), "ndim", 2) == 2
        X3 = self._validate(X, reset=False)
        out = np.zeros_like(X3)
        k = self.lag
        if k < X3.shape[1]:
            np.subtract(X3[:, k:], X3[:, :-k], out=out[:, k:])
        return out[0] if was_2d else out

    def stream(self):
        """Return the one-frame form of :meth:`transform`, for real-time use.

        ``update(frame)`` returns the frame's change over ``lag`` frames (0 for the
        first ``lag`` frames after a ``reset()``), as :meth:`transform` differences a
        sequence; it keeps the last ``lag`` frames in a ring buffer. What a fitted
        :class:`sktactile.pipeline.Pipeline` runs for this step in its ``stream()``.

        Returns
        -------
        stream : DifferencerStream
            ``update(frame) -> (n_channels,)``, ``reset()``.
        """
        check_is_fitted(self)
        return DifferencerStream(self.lag, self.n_features_in_)

    def get_feature_names_out(self, input_features=None):
        """Get the output channel names: ``diff_<channel>``.

        Parameters
        ----------
        input_features : array-like of str, default=None
            Input channel names; default the names seen in fit, or ``x0``, ``x1``, ...

        Returns
        -------
        feature_names_out : ndarray of str
            ``diff_`` followed by each input name.
        """
        check_is_fitted(self)
        names = _check_feature_names_in(self, input_features)
        return np.asarray([f"diff_{name}" for name in names], dtype=object)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        return tags


class DifferencerStream:
    """One frame at a time through a fitted :class:`Differencer` (its ``stream()``).

    Parameters
    ----------
    lag : int
        The differencer's ``lag``.
    n_features : int
        Channels of a frame.

    Attributes
    ----------
    n_seen : int
        Frames seen since the last :meth:`reset`.
    """

    def __init__(self, lag, n_features):
        self._lag = int(lag)
        self._n_features = int(n_features)
        self._past = np.zeros((self._lag, self._n_features))
        self._out = np.empty(self._n_features)
        self.reset()

    def reset(self):
        """Forget the frames seen: the next ``lag`` changes are 0 again."""
        self._past[:] = 0.0
        self.n_seen = 0

    def update(self, frame):
        """The change of ``frame`` from the frame ``lag`` updates before.

        Parameters
        ----------
        frame : array-like of shape (n_channels,)
            The newest frame.

        Returns
        -------
        change : ndarray of shape (n_channels,)
            This stream's buffer (the next update overwrites it).
        """
        u = np.asarray(frame, dtype=np.float64)
        if u.shape != (self._n_features,) or not np.all(np.isfinite(u)):
            raise ValueError(
                f"frame must be a finite array of shape ({self._n_features},); got shape "
                f"{u.shape}."
            )
        slot = self.n_seen % self._lag
        if self.n_seen < self._lag:
            self._out[:] = 0.0
        else:
            np.subtract(u, self._past[slot], out=self._out)
        self._past[slot] = u
        self.n_seen += 1
        return self._out
