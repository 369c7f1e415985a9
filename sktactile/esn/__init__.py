"""Echo state networks: the reservoir core and the estimators built on it."""

from sktactile.esn._audio import AudioESNForecaster, AudioStream
from sktactile.esn._regressor import ESNRegressor, ESNStream
from sktactile.esn._sequence import ESNClassifier, ESNSequenceRegressor

__all__ = [
    "AudioESNForecaster",
    "AudioStream",
    "ESNClassifier",
    "ESNRegressor",
    "ESNSequenceRegressor",
    "ESNStream",
]
