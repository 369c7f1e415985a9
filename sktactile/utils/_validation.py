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
    X3 = check_nd_array(X, input_name="X", ensure_all_finite=ensure_all_finite)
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


def check_nd_array(a, *, input_name, ensure_all_finite=True):
    """:func:`~sklearn.utils.check_array` with ``allow_nd=True, dtype=np.float64``.

    A C-contiguous float64 :class:`numpy.ndarray` of 3 or more dimensions (what the
    sequence estimators are mostly given, and all a real-time ``partial_fit`` call of
    one window is given) needs nothing of that function but its checks of the samples
    and of finiteness: those are made here, without its dispatch on dataframes and
    dtypes (a tenth of a millisecond per array: a quarter of such a call). Anything
    else, and any array that fails the checks (so that the error is scikit-learn's),
    goes to ``check_array``.
    """
    if (type(a) is np.ndarray and a.dtype == np.float64 and a.ndim >= 3
            and a.shape[0] >= 1 and a.flags.c_contiguous
            and (not ensure_all_finite or np.isfinite(a).all())):
        return a
    return check_array(a, allow_nd=True, dtype=np.float64, input_name=input_name,
                       ensure_all_finite=ensure_all_finite)
