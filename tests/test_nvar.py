"""NVARForecaster: its features against a brute-force construction, its linear case
against the lagged ridge, its nonlinear part where the dynamics are quadratic."""

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.nvar import NVARForecaster, nvar_features


def _windows(series, n_primer, horizon, stride):
    starts = range(0, len(series) - n_primer - horizon + 1, stride)
    X = np.stack([series[s : s + n_primer] for s in starts])
    y = np.stack([series[s + n_primer : s + n_primer + horizon] for s in starts])
    return X, y


@pytest.mark.parametrize("order", [1, 2, 3])
def test_features_are_the_constant_the_lags_and_every_unique_monomial(order, rng):
    lin = rng.normal(size=(5, 4))
    out = nvar_features(lin, order)
    expected = []
    for row in lin:
        feats = [1.0, *row]
        for d in range(2, order + 1):
            feats += [np.prod(row[list(c)])
                      for c in itertools.combinations_with_replacement(range(4), d)]
        expected.append(feats)
    assert_allclose(out, np.array(expected), rtol=1e-12)


def test_window_features_read_strided_frames_newest_first(rng):
    X = rng.normal(size=(6, 12, 2))
    y = rng.normal(size=(6, 3, 2))
    model = NVARForecaster(delay=3, strides=2, order=2, horizon=3, cv=2).fit(X, y)
    assert model.n_lags_ == 5 and model.n_nvar_features_ == 1 + 6 + 21
    U = (X - model.center_) / model.scale_
    feats = model._features(U, 12, model.n_lags_, None)
    lin = np.concatenate([U[:, 11], U[:, 9], U[:, 7]], axis=1)
    assert_allclose(feats, nvar_features(lin, 2), rtol=1e-12)


def test_order_one_is_the_lagged_ridge(rng):
    t = np.arange(2000) * 0.05
    series = np.c_[np.sin(t), np.cos(1.3 * t)] + 0.05 * rng.normal(size=(2000, 2))
    X, y = _windows(series, 30, 10, 25)
    nvar = NVARForecaster(delay=4, order=1, horizon=10).fit(X, y)
    ridge = LaggedRidgeForecaster(lags=4, horizon=10).fit(X, y)
    assert nvar.alpha_ == ridge.alpha_
    assert_allclose(nvar.predict(X[:7]), ridge.predict(X[:7]), rtol=1e-8, atol=1e-10)


def test_quadratic_dynamics_are_learnt_by_the_monomials():
    # the logistic map x' = 3.8 x (1 - x): chaotic, its next value a quadratic of this one
    x = np.empty(1600)
    x[0] = 0.4
    for k in range(1599):
        x[k + 1] = 3.8 * x[k] * (1 - x[k])
    series = x[:, None]
    X, y = _windows(series, 10, 1, 11)
    train, test = slice(0, 100), slice(100, None)
    nvar = NVARForecaster(delay=1, order=2, horizon=1).fit(X[train], y[train])
    ridge = LaggedRidgeForecaster(lags=(1, 2, 4), horizon=1).fit(X[train], y[train])
    err_nvar = np.sqrt(np.mean((nvar.predict(X[test]) - y[test]) ** 2))
    err_ridge = np.sqrt(np.mean((ridge.predict(X[test]) - y[test]) ** 2))
    assert err_nvar < 1e-3 * np.std(series)
    assert err_ridge > 100 * err_nvar
    # intervals and partial_fit come with the lagged ridge's machinery
    assert nvar.predict_interval(X[test][:3]).shape == (3, 1, 1, 2)
    more = NVARForecaster(delay=1, order=2, horizon=1).fit(X[train], y[train])
    more.partial_fit(X[test][:20], y[test][:20])
    assert np.sqrt(np.mean((more.predict(X[test]) - y[test]) ** 2)) < 1e-3 * np.std(series)


def test_refuses_primers_shorter_than_its_window(rng):
    X, y = rng.normal(size=(8, 4, 2)), rng.normal(size=(8, 3, 2))
    with pytest.raises(ValueError, match="NVARForecaster needs primers of at least 7 steps"):
        NVARForecaster(delay=4, strides=2, horizon=3).fit(X, y)


@pytest.mark.parametrize("make", [
    lambda: LaggedRidgeForecaster(horizon=10),
    lambda: NVARForecaster(delay=3, strides=2, order=2, horizon=10),
])
def test_lag_streams_give_what_predict_gives(make, rng):
    t = np.arange(2000) * 0.05
    series = np.c_[np.sin(t), np.cos(1.3 * t)] + 0.05 * rng.normal(size=(2000, 2))
    X, y = _windows(series, 30, 10, 25)
    model = make().fit(X, y)
    stream = model.stream(coverage=0.8)
    for i in (0, 5):
        stream.reset()
        for frame in X[i]:
            forecast, interval = stream.update(frame, return_interval=True)
        assert_allclose(forecast, model.predict(X[i : i + 1])[0], rtol=1e-10, atol=1e-12)
        assert_allclose(interval, model.predict_interval(X[i : i + 1], coverage=0.8)[0],
                        rtol=1e-10, atol=1e-12)
    assert stream.n_seen == 30
    with pytest.raises(ValueError, match=r"frame must be a finite array of shape \(2,\)"):
        stream.update(np.zeros(3))
