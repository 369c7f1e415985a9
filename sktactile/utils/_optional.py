"""Lazy imports of optional heavy dependencies with an actionable error."""

import importlib

# import name -> (pip distribution, sktactile extra that installs it)
_EXTRAS = {
    "librosa": ("librosa", "audio"),
    "mujoco": ("mujoco", "sim"),
    "optuna": ("optuna", "optuna"),
    "matplotlib": ("matplotlib", "plot"),
    "matplotlib.pyplot": ("matplotlib", "plot"),
    "torch": ("torch==2.13.0", "torch"),
    "dask": ("dask[distributed]", "distributed"),
    "distributed": ("dask[distributed]", "distributed"),
}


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
        hint = f"pip install {dist!r}"
        if extra is not None:
            hint += f" (or pip install 'sktactile[{extra}]')"
        raise ImportError(f"{name!r} is required{what} but is not installed: {hint}.") from exc
