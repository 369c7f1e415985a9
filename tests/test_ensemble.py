"""Tests of ReservoirEnsembleForecaster: the average of independently drawn forecasters."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.ensemble import BaggingRegressor
from sklearn.model_selection import GroupKFold
from sklearn.tree import ExtraTreeRegressor
from sklearn.utils._param_validation import InvalidParameterError

from sktactile.baselines import LaggedRidgeForecaster, MLPForecaster
from sktactile.ensemble import EnsembleStream, ReservoirEnsembleForecaster
from sktactile.esn import ESNClassifier, ESNRegressor
from sktactile.pipeline import make_pipeline
from sktactile.preprocessing import Differencer, TekscanSectioner, make_windows
from sktactile.utils._conformal import ConformalCalibration
from sktactile.utils._scoring import sequence_r2_score

H = 30


@pytest.fixture
def data(rng, noisy_trials):
    train = make_windows(noisy_trials(6, rng, sigma=0.02), n_primer=100, horizon=H,
                         stride=10)
    test = make_windows(noisy_trials(6, rng, sigma=0.02), n_primer=100, horizon=H,
                        stride=10)
    return train, test


@pytest.fixture
def small(data):
    """A few training windows (fast fits)."""
    train, test = data
    keep = np.arange(0, train.X.shape[0], 4)
    return train.X[keep], train.y[keep], train.groups[keep], test


def ensemble(n_reservoir=10, **kw):
    kw.setdefault("n_estimators", 3)
    kw.setdefault("random_state", 0)
    return ReservoirEnsembleForecaster(ESNRegressor(n_reservoir, horizon=H), **kw)


def coverage(y, intervals):
    return float(np.mean((y >= intervals[..., 0]) & (y <= intervals[..., 1])))


# ------------------------------------------------------------------ the average
def test_forecast_is_the_average_of_the_members(small):
    X, y, _, test = small
    model = ensemble().fit(X, y)
    assert len(model.estimators_) == 3
    by_hand = np.mean([member.predict(test.X) for member in model.estimators_], axis=0)
    assert_allclose(model.predict(test.X), by_hand, rtol=1e-12, atol=1e-12)
    # one 2-D primer: the members' own shape
    assert_allclose(model.predict(test.X[0]), by_hand[0], rtol=1e-12, atol=1e-12)
    # the members are fitted models: refitting a clone of one gives its forecast
    member = model.estimators_[1]
    assert_allclose(clone(member).fit(X, y).predict(test.X), member.predict(test.X))
    assert model.n_features_in_ == 2


def test_members_are_independent_reproducible_draws(small):
    X, y, _, test = small
    model = ensemble(n_estimators=4).fit(X, y)
    seeds = [member.random_state for member in model.estimators_]
    assert len(set(seeds)) == 4
    W = [member.W_ for member in model.estimators_]
    assert not any(np.allclose(W[i], W[j]) for i in range(4) for j in range(i))
    preds = [member.predict(test.X) for member in model.estimators_]
    assert not np.allclose(preds[0], preds[1])
    # the same random_state gives the same members, another gives others
    again = ensemble(n_estimators=4).fit(X, y)
    assert [m.random_state for m in again.estimators_] == seeds
    assert_array_equal(again.predict(test.X), model.predict(test.X))
    other = ensemble(n_estimators=4, random_state=1).fit(X, y)
    assert not set(m.random_state for m in other.estimators_) & set(seeds)
    # the estimator's own random_state is replaced by the draws
    seeded = ReservoirEnsembleForecaster(ESNRegressor(10, horizon=H, random_state=0),
                                         n_estimators=4, random_state=0).fit(X, y)
    assert [m.random_state for m in seeded.estimators_] == seeds


def test_seeds_follow_scikit_learns_ensembles():
    # the members' random_state values are those BaggingRegressor gives its estimators
    rng = np.random.RandomState(0)
    X, y = rng.rand(30, 3), rng.rand(30)
    bagging = BaggingRegressor(ExtraTreeRegressor(), n_estimators=4, random_state=7).fit(X, y)
    ours = ReservoirEnsembleForecaster(ExtraTreeRegressor(), n_estimators=4,
                                       random_state=7).fit(X, y)
    assert ([m.random_state for m in ours.estimators_]
            == [m.random_state for m in bagging.estimators_])


def test_every_random_state_of_a_pipeline_is_drawn(small):
    X, y, _, test = small
    pipe = make_pipeline(Differencer(), ESNRegressor(10, horizon=H))
    model = ReservoirEnsembleForecaster(pipe, n_estimators=2, random_state=0).fit(X, y)
    states = [m.get_params()["esnregressor__random_state"] for m in model.estimators_]
    assert states[0] != states[1] and None not in states
    by_hand = np.mean([m.predict(test.X) for m in model.estimators_], axis=0)
    assert_allclose(model.predict(test.X), by_hand, rtol=1e-12)


def test_default_estimator(small):
    X, y, _, _ = small
    model = ReservoirEnsembleForecaster(n_estimators=2, random_state=0)
    long = np.concatenate([X, y, y[:, ::-1]] * 5, axis=1)  # futures of 300 steps
    model.fit(long[:, :100], long[:, 100:400])
    expected = ESNRegressor(30, horizon=300).get_params()
    for member in model.estimators_:
        params = member.get_params()
        assert params.pop("random_state") is not None
        assert params == {k: v for k, v in expected.items() if k != "random_state"}
    assert model.predict(long[:2, :100]).shape == (2, 300, 2)


@pytest.mark.parametrize("cv", [None, 2])
def test_n_jobs_gives_the_same_model(small, cv):
    # members (and, with cv, the folds' members) fitted in worker processes
    X, y, g, test = small
    one = ensemble(n_estimators=2, n_jobs=1, cv=cv).fit(X, y, groups=g)
    two = ensemble(n_estimators=2, n_jobs=2, cv=cv).fit(X, y, groups=g)
    assert_array_equal(one.predict(test.X), two.predict(test.X))
    assert_array_equal(one.predict_interval(test.X), two.predict_interval(test.X))


def test_groups_reach_the_members(small):
    X, y, g, test = small
    model = ensemble(n_estimators=2).fit(X, y, groups=g)
    for member in model.estimators_:
        alone = ESNRegressor(10, horizon=H, random_state=member.random_state)
        grouped = clone(alone).fit(X, y, groups=g)
        assert_allclose(member.predict_interval(test.X), grouped.predict_interval(test.X))
        # without the groups the calibration's folds are others: the test can fail
        ungrouped = clone(alone).fit(X, y)
        assert not np.allclose(member.predict_interval(test.X),
                               ungrouped.predict_interval(test.X))


def test_score_is_the_r2_of_the_average(small):
    X, y, _, test = small
    model = ensemble().fit(X, y)
    expected = sequence_r2_score(test.y, model.predict(test.X))
    assert model.score(test.X, test.y) == pytest.approx(expected, rel=1e-12)
    assert 0.9 < expected < 1.0
    with pytest.raises(ValueError, match="shape"):
        model.score(test.X, test.y[:, :5])


def test_sizes_are_the_members_sums(small):
    X, y, g, _ = small
    model = ensemble().fit(X, y)
    assert model.n_weights_ == sum(m.n_weights_ for m in model.estimators_) > 0
    assert model.nbytes_ == sum(m.nbytes_ for m in model.estimators_)
    calibrated = ensemble(cv=2).fit(X, y, groups=g)
    cal = calibrated.calibration_
    assert calibrated.nbytes_ == (sum(m.nbytes_ for m in calibrated.estimators_)
                                  + cal.scale.nbytes + cal.quantiles.nbytes)
    # members without nbytes_ (the MLP) leave the ensemble without one
    mlps = ReservoirEnsembleForecaster(MLPForecaster((3,), horizon=H, max_iter=5),
                                       n_estimators=2, random_state=0)
    mlps.fit(X, y)
    assert mlps.n_weights_ == sum(m.n_weights_ for m in mlps.estimators_) > 0
    assert not hasattr(mlps, "nbytes_")


def test_pickle_round_trip(small):
    X, y, g, test = small
    for model in (ensemble().fit(X, y), ensemble(cv=2).fit(X, y, groups=g)):
        loaded = pickle.loads(pickle.dumps(model))
        assert_array_equal(loaded.predict(test.X), model.predict(test.X))
        assert_array_equal(loaded.predict_interval(test.X, [0.5, 0.9]),
                           model.predict_interval(test.X, [0.5, 0.9]))


# ------------------------------------------------------------------ partial_fit
def test_partial_fit_passes_through(small):
    X, y, _, test = small
    # a numeric alpha: ten overlapping windows are too few to choose one by held-out error
    model = ReservoirEnsembleForecaster(ESNRegressor(10, horizon=H, alpha=1e-2),
                                        n_estimators=2, random_state=0)
    model.partial_fit(X[:10], y[:10]).partial_fit(X[10:], y[10:])
    by_hand = []
    for member in model.estimators_:
        alone = ESNRegressor(10, horizon=H, alpha=1e-2, random_state=member.random_state)
        alone.partial_fit(X[:10], y[:10]).partial_fit(X[10:], y[10:])
        by_hand.append(alone.predict(test.X))
    assert_allclose(model.predict(test.X), np.mean(by_hand, axis=0), rtol=1e-12)
    # after fit, partial_fit goes on from the fitted members
    fitted = clone(model).fit(X[:10], y[:10]).partial_fit(X[10:], y[10:])
    assert_allclose(fitted.predict(test.X), model.predict(test.X), rtol=1e-10)


def test_partial_fit_only_when_the_members_have_it():
    assert hasattr(ensemble(), "partial_fit")
    assert not hasattr(ReservoirEnsembleForecaster(MLPForecaster(horizon=H)), "partial_fit")


# ------------------------------------------------------------------ stream
def test_stream_equals_predict_after_the_primer(small):
    X, y, g, test = small
    for model in (ensemble().fit(X, y), ensemble(cv=2).fit(X, y, groups=g)):
        stream = model.stream(coverage=0.8)
        assert isinstance(stream, EnsembleStream) and stream.horizon == H
        for primer in test.X[:2]:
            stream.reset()
            for frame in primer:
                forecast, interval = stream.update(frame, return_interval=True)
            assert forecast.shape == (H, 2) and interval.shape == (H, 2, 2)
            assert_allclose(forecast, model.predict(primer), atol=1e-10)
            assert_allclose(interval, model.predict_interval(primer, 0.8), atol=1e-10)
            assert stream.n_seen == primer.shape[0]
        # without the interval, the forecast alone
        stream.reset()
        for frame in test.X[0]:
            forecast = stream.update(frame)
        assert_allclose(forecast, model.predict(test.X[0]), atol=1e-10)
        assert stream.coverage == 0.8
        assert_allclose(stream.miscoverage, np.full(H, 0.2))
        # fewer steps than fitted: the first steps of the forecast
        short = model.stream(10)
        for frame in test.X[0]:
            forecast = short.update(frame)
        assert short.horizon == 10
        assert_allclose(forecast, model.predict(test.X[0])[:10], atol=1e-10)


def test_stream_of_pipeline_members(small):
    # each member's stream is its Pipeline's: every frame through the Differencer first
    X, y, _, test = small
    pipe = make_pipeline(Differencer(), ESNRegressor(10, horizon=H))
    model = ReservoirEnsembleForecaster(pipe, n_estimators=2, random_state=0).fit(X, y)
    stream = model.stream()
    for frame in test.X[0]:
        forecast = stream.update(frame)
    assert_allclose(forecast, model.predict(test.X[0]), atol=1e-10)


@pytest.mark.parametrize("cv", [None, 2])
def test_stream_adapts_the_intervals_to_a_drift(data, rng, cv, noisy_trials):
    # a trial five times noisier than the training ones: the static intervals miss, the
    # adaptive levels (the ensemble's with cv, each member's without) fall to widen them
    train, _ = data
    model = ensemble(cv=cv).fit(train.X, train.y, groups=train.groups)
    static = model.stream(coverage=0.8)
    adaptive = model.stream(coverage=0.8, adaptation_rate=0.05, n_warmup=100)
    frames = noisy_trials(1, rng, sigma=0.1)[0]
    for frame in frames:
        static.update(frame)
        adaptive.update(frame)
    assert_allclose(static.miscoverage, np.full(H, 0.2))
    assert adaptive.miscoverage.mean() < 0.1
    wide = np.diff(adaptive.update(frames[-1], return_interval=True)[1], axis=-1)
    narrow = np.diff(static.update(frames[-1], return_interval=True)[1], axis=-1)
    assert np.median(wide) > 1.5 * np.median(narrow)


# ------------------------------------------------------------------ intervals
def test_interval_coverage_on_held_out_trials(data):
    # held-out trials of the synthetic series; the members' calibrations describe one
    # member's error, larger than the average's: conservative; the ensemble's own
    # calibration (cv) is near the nominal coverage and narrower
    train, test = data
    members = ensemble(n_estimators=5).fit(train.X, train.y, groups=train.groups)
    own = ensemble(n_estimators=5, cv=5).fit(train.X, train.y, groups=train.groups)
    for_members = members.predict_interval(test.X, 0.9)
    for_own = own.predict_interval(test.X, 0.9)
    assert for_members.shape == test.y.shape + (2,)
    assert_allclose(for_members.mean(axis=-1), members.predict(test.X), atol=1e-12)
    assert_allclose(for_own.mean(axis=-1), own.predict(test.X), atol=1e-12)
    single = np.mean([coverage(test.y, m.predict_interval(test.X, 0.9))
                      for m in members.estimators_])
    cov_members, cov_own = coverage(test.y, for_members), coverage(test.y, for_own)
    assert abs(single - 0.9) < 0.02  # each member is calibrated for itself
    assert 0.9 < cov_members < 0.96  # conservative
    assert abs(cov_own - 0.9) < 0.03  # calibrated
    assert cov_own < cov_members
    assert np.diff(for_own, axis=-1).mean() < np.diff(for_members, axis=-1).mean()
    # several coverages at once
    several = own.predict_interval(test.X, [0.5, 0.8])
    assert several.shape == test.y.shape + (2, 2)
    assert_allclose([coverage(test.y, several[..., j, :]) for j in range(2)], [0.5, 0.8],
                    atol=0.04)


def test_cv_calibration_is_the_ensembles_held_out_error(small):
    X, y, g, _ = small
    model = ensemble(n_estimators=2, cv=5).fit(X, y, groups=g)
    # by hand: each of GroupKFold(5)'s folds (6 trials) forecast by the average of the
    # members refitted without it
    residuals = np.empty_like(y)
    for train, out in GroupKFold(n_splits=5).split(X, y, g):
        parts = [clone(m).fit(X[train], y[train], groups=g[train]) for m in model.estimators_]
        residuals[out] = y[out] - np.mean([p.predict(X[out]) for p in parts], axis=0)
    expected = ConformalCalibration.from_residuals(residuals)
    assert_allclose(model.calibration_.scale, expected.scale, rtol=1e-5)
    assert_allclose(model.calibration_.quantiles, expected.quantiles, rtol=1e-5)


def test_cv_calibration_purges_the_overlapping_windows(small):
    # without groups: 3 contiguous blocks, each forecast by members fitted without it and
    # without the windows that share steps with it (130-step windows 40 steps apart: 3
    # neighbours on each side)
    X, y, _, _ = small
    model = ensemble(n_estimators=2, cv=3).fit(X, y)
    n, width = X.shape[0], 3
    residuals = np.empty_like(y)
    for block in np.array_split(np.arange(n), 3):
        train = np.ones(n, dtype=bool)
        train[max(0, block[0] - width) : block[-1] + 1 + width] = False
        parts = [clone(m).fit(X[train], y[train]) for m in model.estimators_]
        residuals[block] = y[block] - np.mean([p.predict(X[block]) for p in parts], axis=0)
    expected = ConformalCalibration.from_residuals(residuals)
    assert model.calibration_.n_windows == n
    assert_allclose(model.calibration_.scale, expected.scale, rtol=1e-5)


def test_interval_errors(small):
    X, y, _, test = small
    with pytest.raises(ValueError, match="coverage"):
        ensemble().predict_interval(test.X, coverage=1.5)  # checked before fitted
    model = ensemble(cv=2).fit(X)  # no futures: no held-out forecast to calibrate on
    assert model.calibration_ is None
    with pytest.raises(ValueError, match="no interval calibration"):
        model.predict_interval(test.X)
    with pytest.raises(ValueError, match="no interval calibration"):
        model.stream().update(test.X[0, 0], return_interval=True)
    # members without predict_interval: the average of theirs is not available
    trees = ReservoirEnsembleForecaster(ExtraTreeRegressor(), n_estimators=2)
    assert not hasattr(trees, "predict_interval")
    assert hasattr(clone(trees).set_params(cv=3), "predict_interval")


# ------------------------------------------------------------------ bad estimators
class _NoSeed(RegressorMixin, BaseEstimator):
    """A regressor without random_state whose fit must never run here."""

    def fit(self, X, y=None):
        raise AssertionError("fitted before the estimator was checked")

    def predict(self, X):
        return X


def test_bad_estimators_are_refused_before_fitting(small):
    X, y, g, _ = small
    with pytest.raises(ValueError, match="no random_state parameter"):
        ReservoirEnsembleForecaster(_NoSeed()).fit(X, y)
    # the lagged ridge is deterministic: its copies would be one model
    with pytest.raises(ValueError, match="LaggedRidgeForecaster has no random_state"):
        ReservoirEnsembleForecaster(LaggedRidgeForecaster(horizon=H)).fit(X, y)
    with pytest.raises(ValueError, match="classifier"):
        ReservoirEnsembleForecaster(ESNClassifier(random_state=0)).fit(X, np.arange(len(X)) % 2)
    # a transformer is no forecaster: the parameter check names it
    with pytest.raises(InvalidParameterError, match="estimator"):
        ReservoirEnsembleForecaster(TekscanSectioner()).fit(X, y)
    with pytest.raises(InvalidParameterError, match="n_estimators"):
        ensemble(n_estimators=0).fit(X, y)
    # groups that the members' fit would ignore
    with pytest.raises(ValueError, match="takes no groups"):
        ReservoirEnsembleForecaster(MLPForecaster(horizon=H)).fit(X, y, groups=g)
