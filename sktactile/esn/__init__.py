"""Echo state networks: the reservoir core and the estimators built on it."""

from sktactile.esn._regressor import ESNRegressor, ESNStream

__all__ = ["ESNRegressor", "ESNStream"]
