"""Model selection: particle swarm optimisation and rolling-origin backtests.

The PSO ask/tell core, ``PSOSearchCV`` and ``PSOSampler``; the ready search spaces (the
paper's ESNs, NVAR, the lagged ridge, and ``model_family_spaces``, the list of them for a
search that chooses the model family); ``backtest`` scores a forecaster from rolling
origins over continuous recordings.

``PSOSampler`` subclasses ``optuna.samplers.BaseSampler``, so its module imports optuna.
To keep ``import sktactile.model_selection`` free of optuna, that module is imported on
first access of the name ``PSOSampler`` (a module-level ``__getattr__``, PEP 562).
"""

import importlib

from sktactile.model_selection._backtest import backtest
from sktactile.model_selection._dimensions import Categorical, Integer, Real, check_search_space
from sktactile.model_selection._pso import ParticleSwarm
from sktactile.model_selection._search import PSOSearchCV
from sktactile.model_selection._search_spaces import (
    audio_esn_space,
    lagged_ridge_space,
    model_family_spaces,
    nvar_space,
    tactile_esn_space,
)

_LAZY = {"PSOSampler": "sktactile.model_selection._sampler"}

__all__ = [
    "Categorical",
    "Integer",
    "PSOSampler",
    "PSOSearchCV",
    "ParticleSwarm",
    "Real",
    "audio_esn_space",
    "backtest",
    "check_search_space",
    "lagged_ridge_space",
    "model_family_spaces",
    "nvar_space",
    "tactile_esn_space",
]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
