"""Differences of sequences along time: what changes, without the level."""

import numbers

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from sktactile.utils._sklearn_compat import Interval, _check_feature_names_in, _fit_context
from sktactile.utils._validation import check_3d_input


class Differencer(TransformerMixin, BaseEstimator):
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
