"""The paper's studies, their baselines and the slip controller; the CLI calls these."""

from sktactile.experiments._baselines import (
    LinearExtrapolationForecaster,
    LSTMForecaster,
    MLPForecaster,
)
from sktactile.experiments._reproduce import reproduce
from sktactile.experiments._slip import (
    SlipController,
    plot_slip_trial,
    run_slip_trial,
    slip_anticipation_study,
    slip_rule,
)

__all__ = [
    "LSTMForecaster",
    "LinearExtrapolationForecaster",
    "MLPForecaster",
    "SlipController",
    "plot_slip_trial",
    "reproduce",
    "run_slip_trial",
    "slip_anticipation_study",
    "slip_rule",
]
