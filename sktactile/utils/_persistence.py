"""The library's version in every estimator's saved state (as scikit-learn keeps its own).

:class:`VersionedStateMixin` is a base of every sktactile estimator: its pickled state
(pickle, joblib, skops) carries ``_sktactile_version``, and loading it with another
version warns (:class:`~sktactile.exceptions.InconsistentVersionWarning`), as
scikit-learn's ``BaseEstimator`` does for its version. Saving and loading files:
:mod:`sktactile.io` (``save_model``, ``load_model``, ``trusted_types``).
"""

import warnings

__all__ = ["VersionedStateMixin"]

_KEY = "_sktactile_version"


def _version():
    from sktactile import __version__

    return __version__


class VersionedStateMixin:
    """Keep the library's version in the pickled state; warn when another loads it."""

    def __getstate__(self):
        from sktactile.utils._conformal import calibrating

        state = dict(super().__getstate__(), **{_KEY: _version()})
        if not calibrating():
            # pickled by a search that skips the candidates' interval calibration (to
            # a worker process): the next fit there skips it too
            state["_calibration_skipped"] = True
        return state

    def __setstate__(self, state):
        skipped = state.pop("_calibration_skipped", False)
        original = state.pop(_KEY, "unknown")
        if original != _version():
            from sktactile.exceptions import InconsistentVersionWarning

            warnings.warn(InconsistentVersionWarning(
                estimator_name=type(self).__name__, current_version=_version(),
                original_version=original), stacklevel=2)
        super().__setstate__(state)
        if skipped:
            from sktactile.utils._conformal import skip_next_calibration

            skip_next_calibration(self)
