"""The paper's studies, their baselines and the slip controller; the CLI calls these."""

from sktactile.experiments._baselines import (
    LinearExtrapolationForecaster,
    LSTMForecaster,
    MLPForecaster,
)
from sktactile.experiments._reproduce import reproduce

__all__ = ["LSTMForecaster", "LinearExtrapolationForecaster", "MLPForecaster", "reproduce"]
