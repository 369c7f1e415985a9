"""Instances and declared expected failures for scikit-learn's common estimator checks.

Like ``sklearn/utils/_test_common/instance_generator.py``: one place that says how to build a
small instance of each public estimator and which common checks cannot hold for it, each with
a written reason.  ``tests/test_common.py`` reads these tables.
"""

# Estimator name -> callable returning a list of instances to check.
# Estimators absent from this table are checked with their default parameters.
INIT_PARAMS = {
    # The default layout fixes the input width at 1050 taxels; the checks feed 1-10 features,
    # so the sectioner builds a one-section strip layout of whatever width it is fitted on.
    "TekscanSectioner": lambda: [
        __import__("sktactile.preprocessing", fromlist=["TekscanSectioner"]).TekscanSectioner(
            layout=__import__("sktactile.preprocessing", fromlist=["TekscanLayout"]).TekscanLayout.strip
        )
    ],
}

_ORDER_DEPENDENT = (
    "a sequence model's prediction for a step depends on the steps before it, so predicting "
    "on a subset (or a reordering) of the steps of one 2-D sequence cannot equal the "
    "corresponding rows of the prediction on the whole sequence"
)

# Estimator name -> {check name: reason}
EXPECTED_FAILED_CHECKS = {
    "ESNRegressor": {
        "check_methods_subset_invariance": _ORDER_DEPENDENT,
        "check_methods_sample_order_invariance": _ORDER_DEPENDENT,
    },
}


def _instances(name, cls):
    factory = INIT_PARAMS.get(name)
    return factory() if factory is not None else [cls()]


def _expected_failed_checks(estimator):
    return EXPECTED_FAILED_CHECKS.get(type(estimator).__name__, {})
