"""The one place where sktactile imports scikit-learn's private API.

scikit-learn's parameter validation (``Interval``, ``StrOptions``, ``HasMethods``,
``validate_params``), the ``_fit_context`` decorator, ``_check_feature_names_in``, ``BaseSearchCV``, the splitter a search
checked in ``fit`` and the wording of its "fits failed" error are private API; like
imbalanced-learn's ``utils/_sklearn_compat.py``, every module uses them from here, so a
change in scikit-learn is mended in one file. The supported range is the one in
``pyproject.toml``; ``.ci/run`` tests its lowest and its highest scikit-learn.
"""

import contextlib
import re

from sklearn.base import _fit_context
from sklearn.model_selection._search import BaseSearchCV
from sklearn.utils._indexing import _safe_indexing
from sklearn.utils._param_validation import (
    HasMethods,
    Interval,
    StrOptions,
    validate_params,
)
from sklearn.utils.validation import _check_feature_names_in

__all__ = [
    "BaseSearchCV",
    "HasMethods",
    "Interval",
    "StrOptions",
    "_check_feature_names_in",
    "_fit_context",
    "_safe_indexing",
    "all_fits_failed",
    "checked_search_cv",
    "deferred_fit_failure_check",
    "validate_params",
]



# sklearn.model_selection._validation._warn_or_raise_about_fit_failures raises
# ValueError("\nAll the {n} fits failed.\n...") when error_score is not "raise"
# (wording unchanged from 1.0 to 1.9).
_ALL_FITS_FAILED = re.compile(r"All the \d+ fits failed")


def all_fits_failed(exc):
    """Whether ``exc`` is the error a search raises when every fit of a call failed.

    Parameters
    ----------
    exc : BaseException
        The exception raised by ``evaluate_candidates``.

    Returns
    -------
    failed : bool
        True for scikit-learn's "All the N fits failed" ``ValueError``.

    Examples
    --------
    >>> from sktactile.utils._sklearn_compat import all_fits_failed
    >>> all_fits_failed(ValueError("\\nAll the 9 fits failed.\\n"))
    True
    >>> all_fits_failed(ValueError("Input contains NaN."))
    False
    """
    return isinstance(exc, ValueError) and _ALL_FITS_FAILED.search(str(exc)) is not None


class _FitFailures:
    """The fit results of the ``evaluate_candidates`` calls in a
    :func:`deferred_fit_failure_check` block, checked at once by :meth:`check`."""

    def __init__(self, original):
        self._original = original
        self.results = []

    def record(self, results, error_score):
        self.results.extend(results)

    def check(self, error_score):
        if self.results:
            self._original(self.results, error_score)


@contextlib.contextmanager
def deferred_fit_failure_check():
    """Let a search call ``evaluate_candidates`` in parts yet check its failed fits once.

    Inside the block, scikit-learn's check of each call's fits (which raises "All the N
    fits failed" when every fit of that call failed, and otherwise warns of the failed
    ones) only records them; the yielded object's ``check(error_score)`` makes the check
    on all of them, as one call of all the candidates would. For a search that scores
    one iteration's candidates in batches to report its progress: the same errors and
    warnings as one batch. (``sklearn.model_selection._search`` imports the check by
    name, from 1.0 to 1.9: it is replaced there for the block.)
    """
    from sklearn.model_selection import _search

    original = _search._warn_or_raise_about_fit_failures
    failures = _FitFailures(original)
    _search._warn_or_raise_about_fit_failures = failures.record
    try:
        yield failures
    finally:
        _search._warn_or_raise_about_fit_failures = original


def checked_search_cv(search, fallback):
    """The splitter ``BaseSearchCV.fit`` checked, for use inside ``_run_search``.

    scikit-learn >= 1.7 keeps it as the private ``_checked_cv_orig`` attribute (documented
    in ``BaseSearchCV._run_search``); 1.6 keeps it in a local variable only, so the caller
    passes the same ``check_cv(search.cv, y, classifier=...)`` it computed itself.

    Parameters
    ----------
    search : BaseSearchCV
        The search being fitted.
    fallback : cross-validation splitter
        ``check_cv(search.cv, y, classifier=is_classifier(search.estimator))``.

    Returns
    -------
    cv : cross-validation splitter
    """
    cv = getattr(search, "_checked_cv_orig", None)
    return fallback if cv is None else cv
