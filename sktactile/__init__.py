"""sktactile: long-horizon tactile force prediction with echo state networks.

The top-level package is deliberately light: it imports no submodule eagerly.
Use the subpackages directly::

    from sktactile.esn import ESNRegressor
    from sktactile.preprocessing import TekscanSectioner
"""

import importlib

__version__ = "0.1.0.dev0"

_submodules = [
    "baselines",
    "control",
    "datasets",
    "ensemble",
    "esn",
    "exceptions",
    "experiments",
    "fusion",
    "io",
    "linear_model",
    "lsl",
    "metrics",
    "model_selection",
    "nvar",
    "pipeline",
    "plotting",
    "preprocessing",
    "sktime",
    "utils",
]

__all__ = _submodules + ["__version__"]


def __dir__():
    return __all__


def __getattr__(name):
    if name in _submodules:
        return importlib.import_module(f"sktactile.{name}")
    raise AttributeError(f"module 'sktactile' has no attribute {name!r}")
