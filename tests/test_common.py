"""scikit-learn's common estimator checks on every public sktactile estimator."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from sktactile.utils import all_estimators
from sktactile.utils._testing import _expected_failed_checks, _instances

ESTIMATORS = [est for name, cls in all_estimators() for est in _instances(name, cls)]


def test_estimators_are_discovered():
    names = {type(est).__name__ for est in ESTIMATORS}
    assert "ESNRegressor" in names


@parametrize_with_checks(ESTIMATORS, expected_failed_checks=_expected_failed_checks)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)
