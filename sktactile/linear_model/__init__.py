"""Linear readouts: the multi-step ridge that every direct forecaster fits."""

from sktactile.linear_model._multistep import MultiStepRidge

__all__ = ["MultiStepRidge"]
