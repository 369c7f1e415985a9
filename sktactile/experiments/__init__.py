"""The paper's studies and the slip controller; the CLI calls these.

The baselines live in :mod:`sktactile.baselines`; ``LinearExtrapolationForecaster``,
``MLPForecaster`` and ``LSTMForecaster`` are still importable from here.
"""

# the baselines moved to sktactile.baselines; their old names keep working here
from sktactile.baselines import (  # noqa: F401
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
    "SlipController",
    "plot_slip_trial",
    "reproduce",
    "run_slip_trial",
    "slip_anticipation_study",
    "slip_rule",
]
