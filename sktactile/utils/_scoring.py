"""R² over sequences: the ``score`` of every sequence estimator."""

import numpy as np
from sklearn.metrics import r2_score


def sequence_r2_score(y_true, y_pred, sample_weight=None):
    """R² of a prediction over all steps and channels.

    3-D arrays ``(n_sequences, n_steps, n_channels)`` are flattened to
    ``(n_sequences * n_steps, n_channels)`` and scored with
    :func:`sklearn.metrics.r2_score` (uniform average over channels); ``sample_weight``
    (one per sequence) is repeated over the steps. 1-D and 2-D arrays are scored as they
    are.

    Parameters
    ----------
    y_true, y_pred : ndarray of the same shape
        Truth and prediction.
    sample_weight : array-like of shape (n_sequences,), default=None
        Weight of each sequence.

    Returns
    -------
    score : float
    """
    y_true = np.asarray(y_true, dtype=np.float64)
    y_pred = np.asarray(y_pred, dtype=np.float64)
    if y_true.shape != y_pred.shape:
        raise ValueError(
            f"y has shape {y_true.shape} but the prediction has shape {y_pred.shape}."
        )
    if y_true.ndim == 3:
        n, T, C = y_true.shape
        if sample_weight is not None:
            sample_weight = np.repeat(np.asarray(sample_weight, dtype=float), T)
        y_true, y_pred = y_true.reshape(n * T, C), y_pred.reshape(n * T, C)
    return r2_score(y_true, y_pred, sample_weight=sample_weight)
