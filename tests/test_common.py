"""scikit-learn's common estimator checks on every public sktactile estimator."""

from sklearn.utils import get_tags
from sklearn.utils.estimator_checks import parametrize_with_checks

from sktactile.utils import all_estimators
from sktactile.utils._testing import _expected_failed_checks, _instances

INSTANCES = [est for name, cls in all_estimators() for est in _instances(name, cls)]
# an estimator that takes no 2-D array (two_d_array=False) gets no common check from
# scikit-learn; its own test module runs the API checks and the equivalents
ESTIMATORS = [est for est in INSTANCES if get_tags(est).input_tags.two_d_array]


def test_estimators_are_discovered():
    names = {type(est).__name__ for est in ESTIMATORS}
    assert {"ESNRegressor", "TekscanSectioner", "PSOSearchCV", "RepeatLastForecaster",
            "LaggedRidgeForecaster", "LinearExtrapolationForecaster", "MLPForecaster",
            "LSTMForecaster", "NVARForecaster", "ReservoirEnsembleForecaster"} <= names


def test_only_the_fusion_takes_no_arrays():
    skipped = {type(est).__name__ for est in INSTANCES if est not in ESTIMATORS}
    assert skipped == {"WeightedFusion"}  # checked in tests/test_fusion.py


def test_expected_failures_are_strict(pytestconfig):
    # a declared expected failure that passes fails the run (pyproject: xfail_strict)
    assert pytestconfig.getini("xfail_strict") is True


@parametrize_with_checks(ESTIMATORS, expected_failed_checks=_expected_failed_checks)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)


def test_import_stays_light():
    # importing every subpackage loads none of the optional heavy dependencies
    import subprocess
    import sys

    code = (
        "import sys, sktactile\n"
        "for m in ('esn', 'fusion', 'preprocessing', 'model_selection', 'metrics', 'datasets',"
        " 'io', 'experiments', 'utils', 'control', 'baselines', 'plotting', 'linear_model',"
        " 'ensemble', 'nvar', 'pipeline'):\n"
        "    __import__('sktactile.' + m)\n"
        "from sktactile.utils import all_estimators; all_estimators()\n"
        "heavy = ['mujoco', 'librosa', 'optuna', 'matplotlib', 'numba', 'torch']\n"
        "print(','.join(h for h in heavy if h in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
