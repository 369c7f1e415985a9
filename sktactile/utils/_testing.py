"""Instances and declared expected failures for scikit-learn's common estimator checks.

Like ``sklearn/utils/_test_common/instance_generator.py``: one place that says how to build a
small instance of each public estimator and which common checks cannot hold for it, each with
a written reason.  ``tests/test_common.py`` reads these tables.
"""



def _pso_search_cv():
    # A search needs an estimator and a space; a tiny Ridge search keeps the checks fast.
    from sklearn.linear_model import Ridge

    from sktactile.model_selection import PSOSearchCV

    space = {"alpha": (1e-3, 1e3, "log")}
    return [PSOSearchCV(Ridge(), space, n_particles=3, n_iter=2, cv=2, error_score="raise",
                        random_state=0)]


def _mel_spectrogram():
    # sample_rate is required (no default); 30 Hz with 0.1 s windows gives 3-sample windows
    # that fit the checks' tiny "clips"; flatten=True gives the 2-D output the checks expect.
    from sktactile.preprocessing import MelSpectrogram

    return [MelSpectrogram(sample_rate=30, window_length=0.1, n_mels=1, flatten=True)]


def _tekscan_sectioner():
    # The default layout fixes the input width at 1050 taxels; the checks feed 1-10 features,
    # so the sectioner builds a one-section strip layout of whatever width it is fitted on.
    from sktactile.preprocessing import TekscanLayout, TekscanSectioner

    return [TekscanSectioner(layout=TekscanLayout.strip)]


def _esn_classifier():
    # The checks pass 2-D arrays, read as sequences of one step; the default summary (the
    # reservoir model space) needs two steps or more, so the checks run the mean summary
    # (tests/test_sequence.py checks the model space on 3-D sequences).
    from sktactile.esn import ESNClassifier

    return [ESNClassifier(summary="mean")]


def _baselines():
    # Small instances: 2-step horizons, a tiny network, two LSTM epochs (the checks fit often).
    from sktactile.baselines import (
        LaggedRidgeForecaster,
        LinearExtrapolationForecaster,
        LSTMForecaster,
        MLPForecaster,
        RepeatLastForecaster,
    )
    from sktactile.nvar import NVARForecaster

    return {
        "RepeatLastForecaster": [RepeatLastForecaster(horizon=2)],
        "LaggedRidgeForecaster": [LaggedRidgeForecaster(lags=(1, 2), cv=2, horizon=2)],
        "LinearExtrapolationForecaster": [LinearExtrapolationForecaster(horizon=2)],
        "MLPForecaster": [MLPForecaster((4,), horizon=2, max_iter=20, random_state=0)],
        "LSTMForecaster": [LSTMForecaster(4, horizon=2, n_epochs=2, n_warmup=1, random_state=0)],
        "NVARForecaster": [NVARForecaster(delay=2, order=2, cv=2, horizon=2),
                           NVARForecaster(delay=2, order=2, cv=2, horizon=2,
                                          strategy="recursive")],
    }


def _reservoir_ensemble():
    # Sequence-regression members (horizon=None): the checks fit 2-D X with a per-sample
    # y, which forecasting members reject (as the baselines); tests/test_ensemble.py
    # checks the forecasts, streams and intervals.
    from sktactile.ensemble import ReservoirEnsembleForecaster
    from sktactile.esn import ESNRegressor

    return [ReservoirEnsembleForecaster(ESNRegressor(20), n_estimators=2, random_state=0)]


_BASELINE_NAMES = ("RepeatLastForecaster", "LaggedRidgeForecaster",
                   "LinearExtrapolationForecaster", "MLPForecaster", "LSTMForecaster",
                   "NVARForecaster")

# Estimator name -> callable returning a list of instances to check.
# Estimators absent from this table are checked with their default parameters.
INIT_PARAMS = {
    "PSOSearchCV": _pso_search_cv,
    "MelSpectrogram": _mel_spectrogram,
    "TekscanSectioner": _tekscan_sectioner,
    "ESNClassifier": _esn_classifier,
    "ReservoirEnsembleForecaster": _reservoir_ensemble,
    **{name: (lambda name=name: _baselines()[name]) for name in _BASELINE_NAMES},
}

_ORDER_DEPENDENT = (
    "a sequence model's prediction for a step depends on the steps before it, so predicting "
    "on a subset (or a reordering) of the steps of one 2-D sequence cannot equal the "
    "corresponding rows of the prediction on the whole sequence"
)

_MEL_TWO_SAMPLES = (
    "the check fits on 'clips' of 2 samples; a Mel band needs a window of at least 3 samples "
    "to hold a spectral bin inside it (librosa warns on empty filters), and a clip shorter "
    "than one window is rejected by design"
)

_FORECASTS_FUTURES = (
    "a forecaster fits primers X (n_windows, n_primer, C) and the futures y (n_windows, "
    "n_future, C) that follow them, and reads a 2-D X as one primer (n_primer, C); the check "
    "fits a 2-D X with a 1-D per-sample y (or a y whose columns are not X's channels), which "
    "a forecaster rejects with a ValueError on y's shape. tests/test_baselines.py runs the "
    "equivalent checks on windows"
)

# Fail for every baseline (sklearn 1.9): every check that fits with a per-sample y.
_FUTURES_Y_CHECKS = (
    "check_dict_unchanged", "check_dont_overwrite_parameters", "check_dtype_object",
    "check_estimators_dtypes", "check_estimators_fit_returns_self", "check_estimators_nan_inf",
    "check_estimators_overwrite_params", "check_estimators_pickle",
    "check_f_contiguous_array_estimator", "check_fit2d_1feature", "check_fit2d_1sample",
    "check_fit2d_predict1d", "check_fit_check_is_fitted", "check_fit_idempotent",
    "check_fit_score_takes_y", "check_methods_sample_order_invariance",
    "check_methods_subset_invariance", "check_n_features_in",
    "check_n_features_in_after_fitting", "check_pipeline_consistency",
    "check_positive_only_tag_during_fit", "check_readonly_memmap_input",
    "check_regressor_data_not_an_array", "check_regressor_multioutput", "check_regressors_int",
    "check_regressors_no_decision_function", "check_regressors_train", "check_supervised_y_2d",
)

_BASELINE_FAILED_CHECKS = {name: dict.fromkeys(_FUTURES_Y_CHECKS, _FORECASTS_FUTURES)
                           for name in _BASELINE_NAMES}
# LaggedRidgeForecaster also has partial_fit, whose check fits a per-sample y as well
# (tests/test_online.py checks that a change of channels between calls is an error).
for _name in ("LaggedRidgeForecaster", "NVARForecaster"):
    _BASELINE_FAILED_CHECKS[_name]["check_estimators_partial_fit_n_features"] = (
        _FORECASTS_FUTURES
    )
# MLPForecaster also has n_iter_, so this check runs for it, and fits a 1-D y as well.
_BASELINE_FAILED_CHECKS["MLPForecaster"]["check_non_transformer_estimators_n_iter"] = (
    _FORECASTS_FUTURES
)

# Estimator name -> {check name: reason}
EXPECTED_FAILED_CHECKS = {
    "PSOSearchCV": {
        # as declared for GridSearchCV / RandomizedSearchCV in scikit-learn itself
        "check_supervised_y_2d": (
            "the DataConversionWarning is raised by the sub-estimator's fit inside the "
            "cross-validation loop and not re-emitted by the search (as in GridSearchCV)"
        ),
    },
    "MelSpectrogram": {
        name: _MEL_TWO_SAMPLES
        for name in (
            "check_estimators_overwrite_params",
            "check_estimators_fit_returns_self",
            "check_readonly_memmap_input",
            "check_fit_idempotent",
            "check_fit_check_is_fitted",
            "check_n_features_in",
        )
    },
    **_BASELINE_FAILED_CHECKS,
    "ESNRegressor": {
        "check_methods_subset_invariance": _ORDER_DEPENDENT,
        "check_methods_sample_order_invariance": _ORDER_DEPENDENT,
    },
    "Differencer": {
        "check_methods_subset_invariance": _ORDER_DEPENDENT,
        "check_methods_sample_order_invariance": _ORDER_DEPENDENT,
    },
    "ReservoirEnsembleForecaster": {
        "check_methods_subset_invariance": _ORDER_DEPENDENT,
        "check_methods_sample_order_invariance": _ORDER_DEPENDENT,
    },
}


def _instances(name, cls):
    factory = INIT_PARAMS.get(name)
    return factory() if factory is not None else [cls()]


def _expected_failed_checks(estimator):
    return EXPECTED_FAILED_CHECKS.get(type(estimator).__name__, {})
