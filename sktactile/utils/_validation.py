"""Validation shared by the sequence estimators."""

import numpy as np
from sklearn.utils import check_array


def check_3d_input(estimator, X, *, reset, empty_message, features_note="",
                   ensure_all_finite=True):
    """Validate a 3-D batch ``(n_sequences, n_steps, n_features)`` for ``estimator``.

    Like :func:`sklearn.utils.validation.validate_data` for 2-D input: converts to
    float64, rejects NaN/inf, sets ``n_features_in_`` (and drops a stale
    ``feature_names_in_``) when ``reset``, else checks the feature count against it.

    Parameters
    ----------
    estimator : estimator
        The estimator whose fitted state is set or checked.
    X : array-like of 3 dimensions
    reset : bool
        True in ``fit``.
    empty_message : str
        Says what an empty step or feature axis lacks (the error names the shape).
    features_note : str, default=""
        Appended to the feature-count error, e.g. ``" (Mel bands)"``.
    ensure_all_finite : bool, default=True
        Reject NaN and infinity (False: the caller checks the parts it reads).

    Returns
    -------
    X3 : ndarray of float64, shape (n_sequences, n_steps, n_features)
    """
    X3 = check_array(X, allow_nd=True, dtype=np.float64, input_name="X",
                     ensure_all_finite=ensure_all_finite)
    if X3.shape[1] < 1 or X3.shape[2] < 1:
        raise ValueError(f"X has shape {X3.shape}: {empty_message}.")
    if reset:
        estimator.n_features_in_ = X3.shape[2]
        if hasattr(estimator, "feature_names_in_"):
            del estimator.feature_names_in_
    elif X3.shape[2] != estimator.n_features_in_:
        raise ValueError(
            f"X has {X3.shape[2]} features, but {type(estimator).__name__} is expecting "
            f"{estimator.n_features_in_} features as input{features_note}."
        )
    return X3
