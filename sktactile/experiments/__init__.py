"""The paper's studies (orchestration only); the CLI calls these.

Library code lives elsewhere: the baselines in :mod:`sktactile.baselines`, the slip rule and
controller in :mod:`sktactile.control`, the trial plot in :mod:`sktactile.plotting`. Their old
names (``LinearExtrapolationForecaster``, ``MLPForecaster``, ``LSTMForecaster``,
``SlipController``, ``slip_rule``, ``plot_slip_trial``) are still importable from here.
"""

# moved out of experiments/; their old names keep working here
from sktactile.baselines import (  # noqa: F401
    LinearExtrapolationForecaster,
    LSTMForecaster,
    MLPForecaster,
)
from sktactile.control import SlipController, slip_rule  # noqa: F401
from sktactile.experiments._reproduce import reproduce
from sktactile.experiments._slip import run_slip_trial, slip_anticipation_study
from sktactile.plotting import plot_slip_trial  # noqa: F401

__all__ = [
    "reproduce",
    "run_slip_trial",
    "slip_anticipation_study",
]
