"""Warnings and errors of sktactile (as :mod:`sklearn.exceptions`)."""

__all__ = ["ForecastDivergenceWarning", "InconsistentVersionWarning", "OverlappingWindowsWarning"]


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


class InconsistentVersionWarning(UserWarning):
    """A model saved by another version of sktactile was loaded.

    As scikit-learn's :class:`~sklearn.exceptions.InconsistentVersionWarning` for its
    own estimators: every sktactile estimator keeps the library's version in its
    pickled (joblib, skops) state, and warns when it is loaded by another version, whose
    fitted attributes may differ. Refit the model with this version, or load it with the
    version that saved it.

    Parameters
    ----------
    estimator_name : str
        The estimator's class.
    current_version : str
        This sktactile's version.
    original_version : str
        The version that saved the model (``"unknown"`` for a model saved before the
        version was kept).
    """

    def __init__(self, *, estimator_name, current_version, original_version):
        self.estimator_name = estimator_name
        self.current_version = current_version
        self.original_version = original_version

    def __str__(self):
        return (
            f"Trying to load {self.estimator_name} from sktactile version "
            f"{self.original_version} when using version {self.current_version}: its "
            "fitted attributes may differ, and it may break or give other results. Refit "
            "it with this version, or load it with the one that saved it."
        )
