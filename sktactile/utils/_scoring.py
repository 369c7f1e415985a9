"""R² over sequences: the ``score`` of every sequence estimator."""

import numpy as np
from sklearn.metrics import r2_score


def sequence_r2_score(y_true, y_pred, sample_weight=None):
    """R² of a prediction over all steps and channels.

    3-D arrays ``(n_sequences, n_steps, n_channels)`` are flattened to
    ``(n_sequences * n_steps, n_channels)`` and scored with
    :func:`sklearn.metrics.r2_score` (uniform average over channels); ``sample_weight``
    (one per sequence) is repeated over the steps. 1-D and 2-D arrays are scored as they
    are. A channel whose standard deviation is at rounding level (at most 1e-9 of the
    largest channel's) counts as constant, as scikit-learn's ``force_finite`` treats a
    constant target: 1 where the prediction is as exact, else 0.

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
    if y_true.ndim < 2 or y_true.shape[0] < 2:
        return r2_score(y_true, y_pred, sample_weight=sample_weight)
    # a channel whose spread is at rounding level against the largest (a hand section
    # that the content never touches) is constant: scikit-learn's force_finite rule for
    # a constant target (1 for a prediction as exact, else 0) instead of a ratio of
    # rounding noise, which would dominate the average (R² of -1e22 seen)
    w = None if sample_weight is None else np.asarray(sample_weight, dtype=float)
    mean = np.average(y_true, axis=0, weights=w)
    var = np.average((y_true - mean) ** 2, axis=0, weights=w)
    floor = (_ROUNDING_SPREAD**2) * float(var.max())
    constant = var <= floor
    if not constant.any():
        return r2_score(y_true, y_pred, sample_weight=sample_weight)
    scores = np.empty(y_true.shape[1])
    if (~constant).any():
        scores[~constant] = r2_score(y_true[:, ~constant], y_pred[:, ~constant],
                                     sample_weight=sample_weight, multioutput="raw_values")
    mse = np.average((y_true[:, constant] - y_pred[:, constant]) ** 2, axis=0, weights=w)
    scores[constant] = np.where(mse <= floor, 1.0, 0.0)
    return float(scores.mean())


# A channel whose standard deviation is this small against the largest counts as constant.
_ROUNDING_SPREAD = 1e-9
