"""Discovery of the public estimators of sktactile (like ``sklearn.utils.all_estimators``)."""

import importlib
import inspect

from sklearn.base import BaseEstimator

# Public subpackages that may define estimators.  Kept explicit so that discovery does not
# import optional heavy modules (mujoco, matplotlib) as a side effect.
_ESTIMATOR_MODULES = [
    "sktactile.esn",
    "sktactile.linear_model",
    "sktactile.fusion",
    "sktactile.preprocessing",
    "sktactile.model_selection",
    # The baselines are forecasters only (``y`` = futures, never per-step targets): the
    # common checks that fit 1-D per-sample targets are declared as expected failures, each
    # with its reason, in ``sktactile/utils/_testing.py``; the others run.
    "sktactile.baselines",
    # NVAR is the lagged ridge's feature map with monomials: the same forecaster
    # conventions and the same declared failures
    "sktactile.nvar",
    # the average of independently drawn forecasters (a meta-estimator over the above)
    "sktactile.ensemble",
]


def all_estimators():
    """List the public estimators defined in sktactile.

    Returns
    -------
    estimators : list of (str, type)
        ``(name, class)`` pairs, sorted by name, of every public class deriving from
        :class:`sklearn.base.BaseEstimator` exported in a subpackage's ``__all__``.

    Examples
    --------
    >>> from sktactile.utils import all_estimators
    >>> "ESNRegressor" in dict(all_estimators())
    True
    """
    found = {}
    for modname in _ESTIMATOR_MODULES:
        module = importlib.import_module(modname)  # a broken subpackage is an error
        lazy = getattr(module, "_LAZY", ())  # names whose access imports optuna & co.
        for name in getattr(module, "__all__", []):
            if name in lazy:
                continue
            obj = getattr(module, name)
            if (
                inspect.isclass(obj)
                and issubclass(obj, BaseEstimator)
                and not inspect.isabstract(obj)
                and not name.startswith("_")
            ):
                found[name] = obj
    return sorted(found.items())
