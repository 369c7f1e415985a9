"""Lazy imports of optional heavy dependencies with an actionable error."""

import importlib
import importlib.metadata
import re

# import name -> (pip distribution, sktactile extra that installs it). The version ranges live
# in pyproject.toml only (the extras); the hint reads them from the installed metadata.
_EXTRAS = {
    "librosa": ("librosa", "audio"),
    "mujoco": ("mujoco", "sim"),
    "optuna": ("optuna", "optuna"),
    "matplotlib": ("matplotlib", "plot"),
    "matplotlib.pyplot": ("matplotlib", "plot"),
    "torch": ("torch", "torch"),
    "dask": ("dask[distributed]", "distributed"),
    "distributed": ("dask[distributed]", "distributed"),
    "skops": ("skops", "skops"),
    "pylsl": ("pylsl", "lsl"),
    "sktime": ("sktime", "sktime"),
    "sktime.forecasting.base": ("sktime", "sktime"),
}


def _requirement(dist, extra):
    """``dist`` with the version range the ``extra`` of sktactile's metadata gives it."""
    try:
        requires = importlib.metadata.requires("sktactile") or []
    except importlib.metadata.PackageNotFoundError:  # running from a source tree
        return dist
    name = re.split(r"[\[<>=!~; ]", dist, maxsplit=1)[0]
    for req in requires:
        spec, _, marker = req.partition(";")
        if re.match(rf"{re.escape(name)}\b", spec.strip()) and f'extra == "{extra}"' in marker:
            return spec.strip()
    return dist


def import_optional_dependency(name, *, purpose=None):
    """Import an optional dependency, or raise an ImportError that says how to get it.

    Parameters
    ----------
    name : str
        Module to import, e.g. ``"librosa"``.
    purpose : str, default=None
        What the module is needed for, quoted in the error message.

    Returns
    -------
    module : module
        The imported module.

    Examples
    --------
    >>> from sktactile.utils import import_optional_dependency
    >>> np = import_optional_dependency("numpy")
    >>> np.__name__
    'numpy'
    """
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        dist, extra = _EXTRAS.get(name, (name.split(".")[0], None))
        what = f" for {purpose}" if purpose else ""
        hint = f"pip install {_requirement(dist, extra)!r}"
        if extra is not None:
            hint += f" (or pip install 'sktactile[{extra}]')"
        raise ImportError(f"{name!r} is required{what} but is not installed: {hint}.") from exc
