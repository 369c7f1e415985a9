"""Echo state networks: the reservoir core and the estimators built on it."""

from sktactile.esn._audio import AudioESNForecaster
from sktactile.esn._regressor import ESNRegressor, ESNStream

__all__ = ["AudioESNForecaster", "ESNRegressor", "ESNStream"]
