"""Warnings and errors of sktactile (as :mod:`sklearn.exceptions`)."""

__all__ = ["ForecastDivergenceWarning", "OverlappingWindowsWarning"]


class ForecastDivergenceWarning(UserWarning):
    """An open-loop forecast left the range of the training data by far.

    Raised by the recursive strategy of :class:`~sktactile.esn.ESNRegressor` when its
    closed loop (the readout fed back as the next input) is unstable: a forecast more
    than 10 training standard deviations from the training mean on some channel. The
    message says what to change (a larger ``alpha`` or ``alpha="auto"``, a smaller
    ``spectral_radius``, or ``strategy="direct"``, which has no feedback loop).
    """


class OverlappingWindowsWarning(UserWarning):
    """A held-out choice scores windows against fitted neighbours sharing their samples.

    Raised by the direct :class:`~sktactile.esn.ESNRegressor` when it chooses something
    by held-out error (``alpha="auto"``, ``"auto"`` ranks) without ``groups`` on
    training windows that overlap (cut from one recording every few frames) and are too
    few to hold out blocks with their overlapping neighbours purged. Give ``groups``
    (the trial or recording of each window), more windows, or a numeric ``alpha``.
    :class:`~sktactile.model_selection.PSOSearchCV` silences it in its candidates, whose
    scores are its own splitter's held-out errors.
    """
