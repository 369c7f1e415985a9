"""Estimator tags shared by the sequence estimators."""


def set_sequence_tags(tags, *, target_required):
    """Declare 3-D sequence input and multi-output targets in scikit-learn ``tags``.

    The tags of an estimator whose ``X`` is a batch ``(n_sequences, n_steps,
    n_channels)`` and whose ``y`` (or prediction) holds several outputs per sample.

    Parameters
    ----------
    tags : sklearn.utils.Tags
        The tags of the estimator's bases (``super().__sklearn_tags__()``), modified.
    target_required : bool
        Whether ``fit`` needs ``y``.

    Returns
    -------
    tags : sklearn.utils.Tags
        ``tags``.
    """
    tags.input_tags.three_d_array = True
    tags.target_tags.required = target_required
    tags.target_tags.multi_output = True
    return tags
