"""The one place where sktactile imports scikit-learn's private API.

scikit-learn's parameter validation (``Interval``, ``StrOptions``, ``HasMethods``,
``validate_params``) and the ``_fit_context`` decorator are private API; like
imbalanced-learn's ``utils/_sklearn_compat.py``, every module imports them from here, so a
change in scikit-learn is mended in one file and the supported range (``pyproject.toml``)
is the one tested by CI.
"""

from sklearn.base import _fit_context
from sklearn.utils._param_validation import (
    HasMethods,
    Interval,
    StrOptions,
    validate_params,
)

__all__ = ["HasMethods", "Interval", "StrOptions", "_fit_context", "validate_params"]
