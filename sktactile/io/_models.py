"""Saving and loading fitted models: joblib, or skops with the library's types trusted."""

import os
import tempfile

__all__ = ["load_model", "save_model", "trusted_types"]


def trusted_types():
    """The sktactile types a saved model may hold, for ``skops.io.load(trusted=...)``.

    Every public estimator (:func:`~sktactile.utils.all_estimators`), the pipeline, and
    the helper types fitted models keep (the layout, the interval calibration, the
    readout's kept sums and ridge choice). skops trusts numpy's, scipy's and
    scikit-learn's own types already; a file with any other type is refused by
    ``skops.io.load`` with this list (``skops.io.get_untrusted_types`` names it).

    Returns
    -------
    types : list of str
        Fully qualified names, sorted.

    Examples
    --------
    >>> from sktactile.io import trusted_types
    >>> "sktactile.esn._regressor.ESNRegressor" in trusted_types()
    True
    """
    from sktactile.pipeline import Pipeline
    from sktactile.preprocessing import TekscanLayout
    from sktactile.utils import _conformal, _ridge
    from sktactile.utils.discovery import all_estimators

    types = [cls for _, cls in all_estimators()]
    types += [Pipeline, TekscanLayout, _conformal.ConformalCalibration, _ridge.OnlineSums,
              _ridge.KeptRows, _ridge.RidgeChoice, _ridge.RidgeUpdate, _ridge.BlockSums]
    return sorted(f"{t.__module__}.{t.__qualname__}" for t in types)


def _skops_io(purpose):
    import importlib

    from sktactile.utils import import_optional_dependency

    import_optional_dependency("skops", purpose=purpose)
    return importlib.import_module("skops.io")


def _is_skops(path):
    return os.fspath(path).endswith(".skops")


def save_model(model, path):
    """Save a fitted model: skops for a ``.skops`` path, joblib otherwise (atomically).

    The file is written beside ``path`` and renamed into place, so a failed or
    interrupted save leaves no partial file.

    Parameters
    ----------
    model : estimator or Pipeline
        The model (with the library's version in its state).
    path : str or os.PathLike
        Destination; ``.skops`` for skops' format (safe to load: no code runs), any other
        suffix (``.joblib``) for joblib's pickle.

    Returns
    -------
    path : str
        The file written.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        if _is_skops(path):
            _skops_io("saving in skops' format").dump(model, tmp)
        else:
            import joblib

            joblib.dump(model, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return path


def load_model(path, *, trusted=None):
    """Load a model saved by :func:`save_model` (or by joblib or skops directly).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.skops`` file (loaded by ``skops.io.load``, which runs no code and refuses
        a type it is not told to trust) or a joblib/pickle file (which can run code:
        load only files you trust).
    trusted : list of str, default=None
        For a ``.skops`` file, the types to trust besides skops' own; None:
        :func:`trusted_types` (the library's). A file holding any other type is refused
        with their names.

    Returns
    -------
    model : object
        The model. A model saved by another sktactile version warns
        (:class:`~sktactile.exceptions.InconsistentVersionWarning`).
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"No model file at {path!r}.")
    if _is_skops(path):
        sio = _skops_io("loading skops files")
        trusted = trusted_types() if trusted is None else list(trusted)
        unknown = sorted(set(sio.get_untrusted_types(file=path)) - set(trusted))
        if unknown:
            raise ValueError(
                f"{path} holds types that are not trusted: {unknown}. Pass them in "
                "trusted=... only if you trust where the file comes from."
            )
        return sio.load(path, trusted=trusted)
    import joblib

    return joblib.load(path)
