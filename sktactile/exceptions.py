"""Warnings and errors of sktactile (as :mod:`sklearn.exceptions`)."""

__all__ = ["ForecastDivergenceWarning"]


class ForecastDivergenceWarning(UserWarning):
    """An open-loop forecast left the range of the training data by far.

    Raised by the recursive strategy of :class:`~sktactile.esn.ESNRegressor` when its
    closed loop (the readout fed back as the next input) is unstable: a forecast more
    than 10 training standard deviations from the training mean on some channel. The
    message says what to change (a larger ``alpha`` or ``alpha="auto"``, a smaller
    ``spectral_radius``, or ``strategy="direct"``, which has no feedback loop).
    """
