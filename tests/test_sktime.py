"""TactileForecaster: sktime's forecasting interface over the library's window forecasters.

sktime's own conformance suite (``check_estimator``) runs on every adapted forecaster of
``TactileForecaster.get_test_params()``; the other tests check the numbers: the adapter's
forecasts and intervals are the wrapped estimator's on the windows and the primer that
the docs say, at the steps of ``fh``, and ``update`` moves (and, with ``update_params``,
teaches) the model as documented.
"""

import importlib.util
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone

pytest.importorskip("sktime")

from sktime.utils.estimator_checks import check_estimator  # noqa: E402

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster  # noqa: E402
from sktactile.datasets import make_quasi_periodic  # noqa: E402
from sktactile.esn import ESNRegressor  # noqa: E402
from sktactile.nvar import NVARForecaster  # noqa: E402
from sktactile.sktime import TactileForecaster  # noqa: E402

# sktime checks not run, each with its reason (none is skipped silently). sktime's tags
# skip some checks inside the suite itself, where they report PASSED: the in-sample ones
# (capability:insample False), global pretraining (capability:pretrain False), the n_jobs
# comparison (no n_jobs parameter) and the deep-learning constructor check.
SKIPPED = {}
if importlib.util.find_spec("skpro") is None:
    SKIPPED["test_predict_proba"] = (
        "sktime's predict_proba returns skpro distributions; without skpro (a soft "
        "dependency of sktime) sktime warns and raises NotImplementedError, so the check "
        "would test nothing (with skpro 2.16 installed it runs and passes); "
        "predict_interval and predict_quantiles are checked by the suite")

# Warnings that the suite meets and that are not the adapter's: the library's own
# OverlappingWindowsWarning (sktime's series are 10 to 50 observations long, too few windows
# to hold out blocks apart from their overlapping neighbours: true, and what the warning
# says), sktime's note that predict_proba needs skpro (its generic checks call every
# method), and pandas deprecations inside sktime's own code.
SUITE_WARNINGS = ("ignore::sktactile.exceptions.OverlappingWindowsWarning",
                  "ignore:Forecasters' predict_proba requires skpro",
                  "ignore:PeriodIndex.is_full is deprecated",
                  "ignore:Sorting by default when concatenating all DatetimeIndex")

N_PRIMER, STEPS = 30, [1, 5, 10]  # the forecasts of the behaviour tests: 3 steps of 10


def _estimators():
    return {
        "esn": ESNRegressor(20, random_state=0),
        "lagged_ridge": LaggedRidgeForecaster(lags=(1, 2, 4)),
        "nvar": NVARForecaster(delay=2, order=2),
        "repeat_last": RepeatLastForecaster(),
    }


def _series(n_steps=300, n_channels=3, index=None):
    values = make_quasi_periodic(1, n_steps, n_channels, period=1.0, noise=0.02,
                                 random_state=0)[0]
    return pd.DataFrame(values, columns=[f"palm_{c}" for c in "xyf"][:n_channels],
                        index=index)


def _windows(values, n_primer, horizon, stride, first=0):
    """Primers and futures at starts ``first, first + stride, ...``, sliced by hand."""
    length = n_primer + horizon
    starts = np.arange(first, values.shape[0] - length + 1, stride)
    cut = np.stack([values[s : s + length] for s in starts])
    return cut[:, :n_primer], cut[:, n_primer:], starts


def _reference(estimator, values, stride):
    """The estimator fitted on the windows the adapter documents: horizon max(fh), one
    every ``stride`` steps, the last one ending at the last observation."""
    horizon = max(STEPS)
    first = (values.shape[0] - N_PRIMER - horizon) % stride
    X, y, starts = _windows(values, N_PRIMER, horizon, stride, first)
    assert starts[-1] + N_PRIMER + horizon == values.shape[0]
    return clone(estimator).set_params(horizon=horizon).fit(X, y), X.shape[0]


# ---------------------------------------------------------------- sktime's own checks
@pytest.mark.parametrize("params", TactileForecaster.get_test_params(),
                         ids=lambda p: type(p["estimator"]).__name__)
@pytest.mark.filterwarnings(*SUITE_WARNINGS)
def test_sktime_check_estimator(params):
    results = check_estimator(TactileForecaster(**params), raise_exceptions=True,
                              tests_to_exclude=sorted(SKIPPED) or None, verbose=False)
    failed = {k: v for k, v in results.items() if v != "PASSED"}
    assert not failed, failed
    ran = {name.split("[")[0] for name in results}
    assert {"test_fit_predict", "test_predict_interval", "test_predict_quantiles",
            "test_update_predict_predicted_index", "test_persistence_via_pickle"} <= ran
    assert not ran & set(SKIPPED)


def test_get_test_params_cover_every_window_forecaster():
    kinds = {type(p["estimator"]) for p in TactileForecaster.get_test_params()}
    assert kinds == {type(e) for e in _estimators().values()}


# ---------------------------------------------------------------- the numbers
@pytest.mark.parametrize("name", list(_estimators()))
def test_forecast_and_intervals_are_the_estimators_on_the_last_primer(name):
    estimator = _estimators()[name]
    y = _series()
    forecaster = TactileForecaster(estimator, n_primer=N_PRIMER, stride=3).fit(y, fh=STEPS)
    reference, n_windows = _reference(estimator, y.to_numpy(), stride=3)
    rows = np.array(STEPS) - 1
    last = y.to_numpy()[-N_PRIMER:]

    assert forecaster.horizon_ == 10 and forecaster.estimator_.horizon == 10
    assert forecaster.n_windows_ == n_windows
    assert estimator.get_params()["horizon"] != 10  # cloned, not set in place
    np.testing.assert_array_equal(forecaster.primer_, last)

    pred = forecaster.predict()
    assert list(pred.index) == [299 + s for s in STEPS] and list(pred.columns) == list(y.columns)
    np.testing.assert_allclose(pred.to_numpy(), reference.predict(last)[rows], rtol=1e-10,
                               atol=1e-12)

    bounds = forecaster.predict_interval(coverage=[0.5, 0.9])
    expected = reference.predict_interval(last, coverage=[0.5, 0.9])[rows]  # (3, C, 2, 2)
    assert list(bounds.columns) == [(c, cov, side) for c in y.columns for cov in (0.5, 0.9)
                                    for side in ("lower", "upper")]
    np.testing.assert_allclose(bounds.to_numpy().reshape(expected.shape), expected,
                               rtol=1e-10, atol=1e-12)
    width = bounds.xs("upper", axis=1, level=2) - bounds.xs("lower", axis=1, level=2)
    assert (width.xs(0.9, axis=1, level=1) >= width.xs(0.5, axis=1, level=1)).all().all()

    # the median of predict_quantiles is the forecast; the 5 % quantile the 90 % lower bound
    quantiles = forecaster.predict_quantiles(alpha=[0.05, 0.5])
    np.testing.assert_allclose(quantiles.xs(0.5, axis=1, level=1).to_numpy(), pred.to_numpy())
    np.testing.assert_allclose(quantiles.xs(0.05, axis=1, level=1).to_numpy(),
                               bounds.xs((0.9, "lower"), axis=1, level=(1, 2)).to_numpy())


def test_fh_selects_its_steps_of_the_fitted_horizon():
    y = _series(index=pd.date_range("2024-01-01", periods=300, freq="10ms"))  # 100 Hz
    every = TactileForecaster(n_primer=N_PRIMER).fit(y, fh=np.arange(1, 11)).predict()
    some = TactileForecaster(n_primer=N_PRIMER).fit(y, fh=STEPS).predict()
    np.testing.assert_allclose(some.to_numpy(), every.to_numpy()[np.array(STEPS) - 1])
    step = pd.Timedelta("10ms")
    assert list(some.index) == [y.index[-1] + s * step for s in STEPS]
    assert not np.allclose(some.to_numpy()[0], some.to_numpy()[-1])  # distinct steps


def test_univariate_series_is_one_channel():
    y = _series(n_channels=1)
    series = y["palm_x"]
    from_series = TactileForecaster(n_primer=N_PRIMER).fit(series, fh=STEPS)
    pred = from_series.predict()
    assert isinstance(pred, pd.Series) and pred.name == "palm_x"
    assert from_series.estimator_.n_features_in_ == 1
    frame = TactileForecaster(n_primer=N_PRIMER).fit(y, fh=STEPS).predict()
    np.testing.assert_allclose(pred.to_numpy(), frame["palm_x"].to_numpy())
    bounds = from_series.predict_interval(coverage=0.9)
    assert list(bounds.columns) == [("palm_x", 0.9, "lower"), ("palm_x", 0.9, "upper")]


def test_update_without_params_moves_cutoff_and_primer_only():
    y = _series(340)
    forecaster = TactileForecaster(LaggedRidgeForecaster(lags=(1, 2, 4)), n_primer=N_PRIMER)
    forecaster.fit(y.iloc[:300], fh=STEPS)
    coef, n_windows = forecaster.estimator_.coef_.copy(), forecaster.n_windows_
    # the new rows come with two already seen: those are not taken twice
    forecaster.update(y.iloc[298:317], update_params=False)
    assert forecaster.cutoff[0] == 316
    np.testing.assert_array_equal(forecaster.estimator_.coef_, coef)
    assert forecaster.n_windows_ == n_windows
    np.testing.assert_array_equal(forecaster.primer_, y.to_numpy()[317 - N_PRIMER : 317])
    pred = forecaster.predict()
    assert list(pred.index) == [316 + s for s in STEPS]
    np.testing.assert_allclose(
        pred.to_numpy(),
        forecaster.estimator_.predict(y.to_numpy()[317 - N_PRIMER : 317])[np.array(STEPS) - 1])


@pytest.mark.parametrize("name", ["lagged_ridge", "esn"])
def test_update_with_params_gives_the_new_windows_to_partial_fit(name):
    estimator, stride = _estimators()[name], 3
    values = _series(320).to_numpy()
    y = pd.DataFrame(values)
    forecaster = TactileForecaster(estimator, n_primer=N_PRIMER, stride=stride)
    forecaster.fit(y.iloc[:300], fh=STEPS)
    reference, n_fit = _reference(estimator, values[:300], stride)
    assert n_fit == 87  # starts 2, 5, ..., 260: the last window ends at step 300
    before = forecaster.predict()
    first, seen = 2, 300
    # windows on fit's grid that end in the new steps: starts 263 .. 275 (5 windows),
    # then 278 (1), then none (the next start, 281, needs step 321)
    for end, n_new in ((317, 5), (318, 1), (319, 0)):
        forecaster.update(y.iloc[seen:end])
        X, Y, starts = _windows(values[:end], N_PRIMER, 10, stride, first)
        new = starts + N_PRIMER + 10 > seen
        assert new.sum() == n_new
        if n_new:
            reference.partial_fit(X[new], Y[new])
        n_fit, seen = n_fit + n_new, end
        assert forecaster.n_windows_ == n_fit and forecaster.cutoff[0] == end - 1
    np.testing.assert_allclose(forecaster.predict().to_numpy(),
                               reference.predict(values[319 - N_PRIMER : 319])[np.array(STEPS) - 1],
                               rtol=1e-8, atol=1e-10)
    assert not np.allclose(before.to_numpy(), forecaster.predict().to_numpy())


def test_update_without_partial_fit_keeps_the_fit():
    y = _series(320)
    forecaster = TactileForecaster(RepeatLastForecaster(), n_primer=N_PRIMER)
    forecaster.fit(y.iloc[:300], fh=STEPS)
    forecaster.update(y.iloc[300:], update_params=True)
    assert forecaster.n_windows_ == 261  # fit's windows only: starts 0 .. 260
    np.testing.assert_allclose(forecaster.predict().to_numpy(),
                               np.repeat(y.to_numpy()[-1:], 3, axis=0))


# ---------------------------------------------------------------- errors and tags
def test_too_short_a_series_names_n_primer_and_horizon():
    with pytest.raises(ValueError, match=r"n_primer \+ horizon = 30 \+ 10 = 40 .*got 35"):
        TactileForecaster(n_primer=N_PRIMER).fit(_series(35), fh=STEPS)


def test_in_sample_fh_is_refused():
    # capability:insample is False: sktime refuses the steps at or before the cutoff
    with pytest.raises(NotImplementedError, match="can not perform in-sample prediction"):
        TactileForecaster(n_primer=N_PRIMER).fit(_series(), fh=[-1, 0, 1])


def test_estimator_without_horizon_is_refused():
    from sklearn.linear_model import Ridge

    with pytest.raises(TypeError, match="window forecaster with a horizon parameter"):
        TactileForecaster(Ridge(), n_primer=N_PRIMER).fit(_series(), fh=STEPS)


def test_estimator_with_known_future_is_refused():
    estimator = LaggedRidgeForecaster(known_future=[2])
    with pytest.raises(ValueError, match=r"ignores X.*known_future=\[2\]"):
        TactileForecaster(estimator, n_primer=N_PRIMER).fit(_series(), fh=STEPS)


def test_randomness_tag_follows_the_estimator_seed():
    assert TactileForecaster().get_tag("property:randomness") == "deterministic"
    assert TactileForecaster(ESNRegressor(random_state=0)).get_tag(
        "property:randomness") == "deterministic"
    assert TactileForecaster(ESNRegressor()).get_tag("property:randomness") == "stochastic"


def test_import_sktactile_does_not_import_sktime():
    code = ("import sys, sktactile, sktactile.esn, sktactile.baselines, sktactile.nvar; "
            "assert 'sktime' not in sys.modules, 'sktime imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
