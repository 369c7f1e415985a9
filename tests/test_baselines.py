"""Tests of the Table III baseline forecasters (sktactile.experiments)."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.utils.estimator_checks import (
    check_get_params_invariance,
    check_no_attributes_set_in_init,
    check_parameters_default_constructible,
    check_set_params,
)

from sktactile.datasets import make_quasi_periodic
from sktactile.experiments import LinearExtrapolationForecaster, LSTMForecaster, MLPForecaster

BASELINES = [LinearExtrapolationForecaster(), MLPForecaster(), LSTMForecaster()]


def _windows(seed, n_primer=40, horizon=30, stride=15, n_trials=4):
    trials = make_quasi_periodic(n_trials, 400, n_channels=3, rate=50, period=1.0,
                                 random_state=seed)
    X, y, g = [], [], []
    for i, tr in enumerate(trials):
        for s in range(0, tr.shape[0] - n_primer - horizon + 1, stride):
            X.append(tr[s : s + n_primer])
            y.append(tr[s + n_primer : s + n_primer + horizon])
            g.append(i)
    return np.asarray(X), np.asarray(y), np.asarray(g)


@pytest.mark.parametrize("est", BASELINES, ids=lambda e: type(e).__name__)
def test_sklearn_api_checks_that_apply(est):
    name = type(est).__name__
    check_parameters_default_constructible(name, est)
    check_no_attributes_set_in_init(name, est)
    check_get_params_invariance(name, est)
    check_set_params(name, est)


def test_linear_extrapolation_is_exact_on_lines():
    t = np.arange(50.0)
    X = np.stack([np.c_[2 * t + 1, -t], np.c_[0 * t, 3 * t]])  # (2, 50, 2)
    for k in (1, 10, 49):
        pred = LinearExtrapolationForecaster(k, horizon=5).fit(X).predict(X)
        expected_t = np.arange(50.0, 55.0)
        assert_allclose(pred[0], np.c_[2 * expected_t + 1, -expected_t])
        assert_allclose(pred[1], np.c_[0 * expected_t, 3 * expected_t])


def test_linear_extrapolation_uses_only_its_window():
    # a kink 5 steps before the end: a 1-step line follows the new slope, a 20-step one does not
    x = np.r_[np.zeros(45), np.arange(1.0, 6.0)].reshape(1, 50, 1)
    short = LinearExtrapolationForecaster(1, horizon=2).fit(x).predict(x).ravel()
    assert_allclose(short, [6.0, 7.0])
    long = LinearExtrapolationForecaster(20, horizon=1).fit(x).predict(x).ravel()
    assert long[0] < 6.0
    with pytest.raises(ValueError, match="needs primers of at least 51 steps"):
        LinearExtrapolationForecaster(50, horizon=1).fit(x).predict(x)


def test_mlp_forecaster_learns_and_counts_weights(seed):
    X, y, g = _windows(seed)
    small = MLPForecaster((1,), horizon=30, max_iter=300, random_state=seed).fit(X, y)
    big = MLPForecaster((30,), horizon=30, max_iter=300, random_state=seed).fit(X, y)
    n_in, n_out = 40 * 3, 30 * 3
    assert small.n_weights_ == (n_in + 1) * 1 + (1 + 1) * n_out
    assert big.n_weights_ == (n_in + 1) * 30 + (30 + 1) * n_out
    assert big.predict(X).shape == y.shape
    assert big.score(X, y) > small.score(X, y)
    assert big.score(X, y) > 0.8
    with pytest.raises(ValueError, match="fitted on primers of 40 steps"):
        big.predict(X[:, :30])
    with pytest.raises(ValueError, match="horizon=30"):
        MLPForecaster(horizon=30).fit(X, y[:, :10])


def test_forecasters_work_in_cross_validation(seed):
    X, y, g = _windows(seed)
    for est in (LinearExtrapolationForecaster(horizon=30),
                MLPForecaster((5,), horizon=30, max_iter=50, random_state=seed)):
        scores = cross_val_score(est, X, y, groups=g, cv=GroupKFold(n_splits=2))
        assert scores.shape == (2,) and np.all(np.isfinite(scores))


def test_errors_before_fit_and_on_bad_shapes(seed):
    X, y, _ = _windows(seed)
    with pytest.raises(NotFittedError):
        MLPForecaster().predict(X)
    with pytest.raises(ValueError, match="requires y"):
        MLPForecaster(horizon=30).fit(X)
    with pytest.raises(ValueError, match="do not match the primers"):
        MLPForecaster(horizon=30).fit(X, y[:-1])
    lin = LinearExtrapolationForecaster(horizon=30).fit(X)
    with pytest.raises(ValueError, match="X has 2 features, but LinearExtrapolationForecaster"):
        lin.predict(X[..., :2])
    with pytest.raises(ValueError, match="2-D .* or 3-D"):
        lin.predict(X[..., None])


def test_lstm_forecaster(seed):
    pytest.importorskip("torch")
    X, y, _ = _windows(seed, n_primer=40, horizon=30, stride=20, n_trials=3)
    est = LSTMForecaster(8, horizon=30, n_epochs=15, batch_size=16, random_state=seed)
    est.fit(X, y)
    U, C = 8, 3
    assert est.n_weights_ == 4 * U * (C + U) + 2 * 4 * U + C * U + C
    assert est.loss_curve_[-1] < 0.5 * est.loss_curve_[0]
    pred = est.predict(X)
    assert pred.shape == y.shape
    # deterministic, and torch's global generator is left as it was
    import torch

    state = torch.random.get_rng_state()
    again = clone(est).fit(X, y)
    assert torch.equal(state, torch.random.get_rng_state())
    assert_array_equal(again.predict(X), pred)
    assert_array_equal(pickle.loads(pickle.dumps(est)).predict(X), pred)
    # the NumPy cell reproduces PyTorch's LSTM on the primer
    lstm = torch.nn.LSTM(C, U, batch_first=True).double()
    with torch.no_grad():
        lstm.weight_ih_l0.copy_(torch.from_numpy(est.weights_["W_ih"]))
        lstm.weight_hh_l0.copy_(torch.from_numpy(est.weights_["W_hh"]))
        lstm.bias_ih_l0.copy_(torch.from_numpy(est.weights_["b"]))
        lstm.bias_hh_l0.zero_()
        Z = torch.from_numpy((X[:2] - est.center_) / est.scale_)
        h_torch = lstm(Z)[0][:, -1].numpy()
    h = np.zeros((2, U))
    c = np.zeros((2, U))
    for t in range(X.shape[1]):
        h, c = est._cell(((X[:2] - est.center_) / est.scale_)[:, t], h, c)
    assert_allclose(h, h_torch, rtol=1e-10, atol=1e-10)


def test_lagged_ridge_reports_its_size():
    rng = np.random.default_rng(0)
    t = np.arange(2000) * 0.1
    s = np.c_[np.sin(t), np.cos(0.3 * t)] + 0.01 * rng.normal(size=(2000, 2))
    W = np.stack([s[i : i + 60] for i in range(0, 1900, 13)])
    from sktactile.baselines import LaggedRidgeForecaster

    model = LaggedRidgeForecaster(horizon=20).fit(W[:, :40], W[:, 40:])
    cal = model.calibration_
    arrays = (model.coef_, model.center_, model.scale_, model.cv_errors_,
              model.known_future_, model.output_channels_, cal.scale, cal.quantiles)
    assert model.nbytes_ == sum(a.nbytes for a in arrays)
    assert model.online_nbytes_ > 0  # the sums kept for partial_fit, counted apart
