"""One text for each docstring passage that several estimators share.

A parameter, attribute or method that two estimators share has one meaning (the house
style); its description is written once, here, and filled into each docstring that names it
by a line ``%(name)s`` of its own: :func:`fill_doc` replaces the line by the entry,
indented as the line is (MNE's ``fill_doc``, matplotlib's ``_docstring.interpd``). Only such
whole lines are read, so a ``%`` elsewhere in a docstring stays as it is; a name that
:data:`docdict` does not hold is an error at import. The filled docstrings are the ones
that ``help()``, the API pages and numpydoc's validation read.

Entries are written without the indentation of their section: a ``name : type`` line at
the left, its description four spaces in.
"""

import re

__all__ = ["docdict", "fill_doc"]

_PLACEHOLDER = re.compile(r"^(?P<indent>[ \t]*)%\((?P<name>\w+)\)s[ \t]*$", re.MULTILINE)

docdict = {}

# ---------------------------------------------------------------- reservoir parameters
docdict["n_reservoir_spectral_radius"] = """\
n_reservoir : int, default=100
    Number of reservoir units.
spectral_radius : float, default=0.9
    Largest absolute eigenvalue the recurrent matrix is rescaled to."""

docdict["bias_scaling"] = """\
bias_scaling : float, default=1.0
    Scale of the uniform reservoir bias."""

docdict["connectivity"] = """\
connectivity : float, default=0.1
    Fraction of non-zero entries of the recurrent matrix, in ``(0, 1]``."""

# ------------------------------------------------------------------ readout parameters
docdict["alphas"] = """\
alphas : array-like, default=None
    Grid searched by ``alpha="auto"``; None: ``numpy.logspace(-4, 6, 21)``."""

docdict["readout_ranks"] = """\
readout_ranks : array-like of int, default=None
    Ranks searched by ``readout_rank="auto"``; None: ``(1, 2, 4, ..., 128)``."""

docdict["horizon_ranks"] = """\
horizon_ranks : array-like of int, default=None
    Horizon ranks searched by ``horizon_rank="auto"``; None: ``(2, 4, 8, 16,
    32)``, those below ``horizon``."""

docdict["standardize"] = """\
standardize : bool, default=True
    Centre and scale each input channel with the training statistics."""

docdict["bias_"] = """\
bias_ : ndarray of shape (n_reservoir,)
    Reservoir bias."""

docdict["leak_rates_"] = """\
leak_rates_ : ndarray of shape (n_reservoir,)
    Leaking rate of each unit."""

# ------------------------------------ the lagged ridge's and NVAR's (baselines.py, nvar.py)
docdict["ridge_alphas"] = """\
alphas : array-like, default=None
    Candidate ridge strengths; None: ``numpy.logspace(-4, 6, 21)``."""

docdict["horizon_target"] = """\
horizon : int, default=300
    Steps to forecast.
target : {"delta", "absolute"}, default="delta"
    Learn the change from the last frame, or the values."""

docdict["lagged_predict_sections"] = """\
Parameters
----------
X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
    Primers (with ``known_future``: followed by ``horizon`` steps of the plan).

Returns
-------
y_pred : ndarray of shape (n_windows, horizon, n_outputs) or (horizon, n_outputs)
    Forecasts of the ``output_channels_``."""

docdict["lagged_fitted_channels"] = """\
center_, scale_ : ndarray of shape (n_features_in_,)
    Channel means and standard deviations of the training data.
known_future_, output_channels_ : ndarray of int
    Channels read from the plan, and channels forecast.
n_features_in_ : int
    Number of channels."""

# ------------------------------------------- the neural baselines' (baselines.py)
docdict["clone_calibration_cv"] = """\
cv : int or None, default=None
    Contiguous blocks of training windows held out in turn to calibrate
    :meth:`predict_interval`: each block is forecast by a clone fitted on the others
    (``cv`` more fits; needs futures ``y`` of ``horizon`` steps). None (the default,
    unlike the ``cv=5`` of the estimators whose held-out forecasts come with their
    fit): no calibration, since it multiplies the fit time."""

# ------------------------------------------------- the sequence estimators' (esn/_sequence.py)
docdict["sequence_cv_warmup"] = """\
cv : int, default=5
    Random folds of the training sequences held out by ``alpha="auto"`` (with
    ``fit``'s ``groups``: the most folds of whole groups).
n_warmup : int, default=0
    First steps of each sequence left out of the mean state."""

docdict["sequence_random_state"] = """\
random_state : int, RandomState instance or None, default=None
    Seed of the reservoir and of the folds."""

docdict["sequence_X"] = """\
X : array-like of shape (n_sequences, n_steps, n_channels) or (n_sequences, n_channels)
    Sequences."""

# ------------------------------------------------------ fitted attributes
docdict["sequence_fitted_sizes"] = """\
center_, scale_ : ndarray of shape (n_features_in_,)
    Input standardisation.
n_weights_ : int
    Readout weights fitted to the data (``readout_.size``).

nbytes_ : int
    Bytes of the fitted arrays: about the size of the pickled model.

n_features_in_ : int
    Number of input channels.
feature_names_in_ : ndarray
    Channel names, when fitted on a 2-D DataFrame."""

# --------------------------------------------------------------------------- partial_fit
docdict["partial_fit_after_fit"] = """\
A model fitted by :meth:`fit` goes on the same way: ``fit`` keeps the same sums
(with fewer windows than readout features, the rows themselves, which are
smaller; ``online_nbytes_`` gives their size), as scikit-learn's incremental
estimators go on from ``fit``."""


def _partial_fit_groups(unit, block):
    """The ``groups`` of a ``partial_fit`` over ``unit`` rows held out by ``block``, and
    its Returns section."""
    return f"""\
groups : array-like of shape (n_{unit}s,), default=None
    Group of each {unit}: each group is held out as one {block} (a group of an
    earlier call goes back to its {block}).

Returns
-------
self : object
    Fitted estimator."""


docdict["partial_fit_groups"] = _partial_fit_groups("window", "block")
docdict["partial_fit_sequence_groups"] = _partial_fit_groups("sequence", "block")
docdict["partial_fit_sequence_folds"] = _partial_fit_groups("sequence", "fold")

docdict["partial_fit_primers"] = """\
X : array-like of shape (n_windows, n_primer, n_channels) or (n_primer, n_channels)
    Primers, as in :meth:`fit` (the fitted channels).
y : array-like of shape (n_windows, n_future, n_channels), default=None
    Futures, as in :meth:`fit`.
""" + docdict["partial_fit_groups"]

# ------------------------------------------------------------------ predict_interval
docdict["predict_interval_sections"] = """\
Parameters
----------
X : array-like
    The input of :meth:`predict`.

coverage : float or sequence of float, default=0.9
    Probability that the interval covers the measured value, each in (0, 1).

Returns
-------
intervals : ndarray of shape (n_windows, horizon, n_outputs, 2)
    Lower (``[..., 0]``) and upper (``[..., 1]``) bounds around ``predict(X)``
    (a 2-D ``X`` drops the first axis). For a sequence of coverages the shape
    is ``(..., n_coverages, 2)``."""

# ------------------------------------------------------------------------------ streams
docdict["stream_frame_plan"] = """\
frame : array-like of shape (n_features,)
    The newest measured frame.
plan : array-like of shape (horizon, n_known), default=None
    The known future of the ``known_future`` channels after this frame (for a
    model fitted with ``known_future`` only)."""


def fill_doc(obj):
    """Fill the ``%(name)s`` lines of ``obj``'s docstring from :data:`docdict`.

    Parameters
    ----------
    obj : class or function
        The object whose docstring is filled (in place).

    Returns
    -------
    obj : class or function
        The same object, so that this works as a decorator.
    """
    doc = obj.__doc__
    if not doc:
        return obj

    def _entry(match):
        name = match["name"]
        if name not in docdict:
            raise KeyError(f"The docstring of {obj.__qualname__} names %({name})s, which "
                           "sktactile.utils._docstrings.docdict does not hold.")
        indent = match["indent"]
        return "\n".join(indent + line if line else line
                         for line in docdict[name].splitlines())

    obj.__doc__ = _PLACEHOLDER.sub(_entry, doc)
    return obj
