"""Utilities: validation helpers, optional-dependency checks, estimator discovery."""

from sktactile.utils._optional import import_optional_dependency
from sktactile.utils._threads import limit_blas_threads
from sktactile.utils.discovery import all_estimators

__all__ = ["all_estimators", "import_optional_dependency", "limit_blas_threads"]
