"""Deep reservoirs (ESNRegressor(n_layers=...)): the states of stacked layers, their
stream, and the refusals."""

import pickle
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from sktactile.esn import ESNRegressor
from sktactile.esn import _reservoir as reservoir


def _windows(rng, n=160, L=60, C=2):
    t = np.arange(n * 5 + L) * 0.05
    s = np.c_[np.sin(t), np.cos(0.7 * t) ** 3][:, :C] + 0.02 * rng.normal(size=(t.size, C))
    W = np.stack([s[i : i + L] for i in range(0, 5 * n, 5)])
    return W[:, :40], W[:, 40:]


def _hand_states(model, U):
    """Gallicchio et al.'s deep reservoir, one layer after the other at each step: layer 0
    reads the input, layer l the new state of layer l - 1, each its own previous state."""
    N, L = model.n_reservoir, model.n_layers
    size = N // L
    x = np.zeros((U.shape[0], N))
    for t in range(U.shape[1]):
        for layer in range(L):
            a, c = layer * size, (layer + 1) * size
            drive = (U[:, t] @ model.W_in_[:a + size].T[:, a:c] if layer == 0
                     else x[:, a - size : a] @ model.W_[a:c, a - size : a].T)
            pre = drive + x[:, a:c] @ model.W_[a:c, a:c].T + model.bias_[a:c]
            x[:, a:c] = ((1 - model.leak_rates_[a:c]) * x[:, a:c]
                         + model.leak_rates_[a:c] * np.tanh(pre))
    return x


@pytest.mark.parametrize("n_layers", [2, 3])
def test_deep_states_equal_a_hand_loop_of_the_layers(n_layers):
    rng = np.random.default_rng(0)
    X, y = _windows(rng)
    model = ESNRegressor(24, n_layers=n_layers, layer_scaling=0.7, horizon=20,
                         time_constants=np.linspace(1.0, 0.3, n_layers), leak_rate=0.8,
                         random_state=0).fit(X, y)
    size = 24 // n_layers
    assert_array_equal(model.layer_bounds_, np.arange(n_layers + 1) * size)
    # the weights: each layer's recurrent block at the spectral radius, the input into the
    # first layer only, nothing from a later layer to an earlier one
    for a in range(0, 24, size):
        block = model.W_[a : a + size, a : a + size]
        assert_allclose(np.abs(np.linalg.eigvals(block)).max(), model.spectral_radius)
        assert not model.W_[a : a + size, a + size :].any()
        assert_allclose(model.leak_rates_[a : a + size],
                        0.8 * np.linspace(1.0, 0.3, n_layers)[a // size])
    assert not model.W_in_[size:].any()
    assert np.abs(model.W_[size : 2 * size, :size]).max() <= 0.7
    U = model._standardize(X[:5])
    assert_allclose(model.final_states(X[:5]), _hand_states(model, U), rtol=0, atol=1e-12)
    # the batched NumPy path (long batches) equals the per-sequence Numba kernel
    batch = reservoir.run_states_numpy(U, model.W_, model.W_in_, model.bias_,
                                       model.leak_rates_, last_only=True,
                                       layers=model.layer_bounds_)
    assert_allclose(batch, _hand_states(model, U), rtol=0, atol=1e-12)


def test_deep_stream_equals_predict_and_pickles():
    rng = np.random.default_rng(1)
    X, y = _windows(rng)
    model = ESNRegressor(30, n_layers=3, horizon=20, noise=1e-3, random_state=0).fit(X, y)
    again = ESNRegressor(30, n_layers=3, horizon=20, noise=1e-3, random_state=0).fit(X, y)
    assert_array_equal(model.predict(X[:4]), again.predict(X[:4]))  # deterministic
    loaded = pickle.loads(pickle.dumps(model))
    assert_array_equal(loaded.predict(X[:4]), model.predict(X[:4]))
    stream = loaded.stream()
    for frame in X[3]:
        forecast = stream.update(frame)
    assert_allclose(forecast, model.predict(X[3]), rtol=1e-10, atol=1e-12)
    # a deep reservoir is not the shallow one of as many units
    shallow = ESNRegressor(30, horizon=20, noise=1e-3, random_state=0).fit(X, y)
    assert not np.allclose(shallow.predict(X[:4]), model.predict(X[:4]))
    assert model.n_weights_ == shallow.n_weights_  # the readout reads as many units


def test_deep_reservoir_refusals_and_warning():
    rng = np.random.default_rng(2)
    X, y = _windows(rng, n=30)
    groups = np.arange(30) // 10  # three recordings: whole ones held out
    with pytest.raises(ValueError, match="n_layers=2 .*direct strategy.*strategy='recursive'"):
        ESNRegressor(20, n_layers=2, horizon=20, strategy="recursive").fit(X, y)
    with pytest.raises(ValueError, match="n_layers must divide n_reservoir"):
        ESNRegressor(20, n_layers=3, horizon=20).fit(X, y)
    with pytest.warns(UserWarning, match=r"layer_scaling=0\.5 is only read by a deep"):
        ESNRegressor(20, layer_scaling=0.5, horizon=20, random_state=0).fit(X, y, groups=groups)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ESNRegressor(20, n_layers=2, layer_scaling=0.5, horizon=20,
                     random_state=0).fit(X, y, groups=groups)


def test_a_model_saved_before_deep_reservoirs_loads_as_one_layer():
    rng = np.random.default_rng(3)
    X, y = _windows(rng, n=30)
    groups = np.arange(30) // 10  # three recordings: whole ones held out
    model = ESNRegressor(20, horizon=20, random_state=0).fit(X, y, groups=groups)
    state = model.__getstate__()
    del state["layer_bounds_"]
    old = ESNRegressor.__new__(ESNRegressor)
    old.__setstate__(state)
    assert_array_equal(old.layer_bounds_, [0, 20])
    assert_array_equal(old.predict(X[:2]), model.predict(X[:2]))


def test_deep_sequence_regression_reads_every_layer():
    """horizon=None: one target per step, read from the states of every layer (the
    readout against a brute-force ridge on the hand loop's states)."""
    rng = np.random.default_rng(4)
    u = rng.uniform(0, 0.5, size=(3, 200, 1))
    y = np.cumsum(u, axis=1) * 0.05 + np.roll(u, 2, axis=1)
    model = ESNRegressor(24, n_layers=3, alpha=1e-3, skip_connections=False,
                         random_state=0).fit(u, y)
    U = model._standardize(u)
    states = np.stack([_hand_states(model, U[:, : t + 1]) for t in range(200)], axis=1)
    Z = np.c_[np.ones(600), states.reshape(600, -1)]
    P = 1e-3 * np.eye(Z.shape[1])
    P[0, 0] = 0.0
    W = np.linalg.solve(Z.T @ Z + P, Z.T @ y.reshape(600, 1))
    assert_allclose(model.predict(u).reshape(600, 1), Z @ W, rtol=1e-6, atol=1e-8)
    stream = model.stream()
    out = [stream.update(frame) for frame in u[1]]
    assert_allclose(np.ravel(out), model.predict(u[1]).ravel(), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("params", [
    dict(horizon=20, strategy="recursive"),
    dict(horizon=None),
])
def test_the_readout_factors_are_none_outside_the_direct_strategy(params):
    # documented as None in the other modes: set, not missing, and set again (to None)
    # when a direct model is refitted in another mode
    rng = np.random.default_rng(5)
    X, y = _windows(rng, n=30)
    groups = np.arange(30) // 10  # three recordings: whole ones held out
    direct = ESNRegressor(20, horizon=20, random_state=0).fit(X, y, groups=groups)
    assert direct.horizon_basis_ is not None
    fit_y = y if params["horizon"] else np.cumsum(X, axis=1)  # sequence regression
    refit = direct.set_params(**params).fit(X, fit_y, groups=groups)
    assert refit.readout_basis_ is None and refit.horizon_basis_ is None
    # a model saved before the factors were stated in every mode loads and learns on
    state = refit.__getstate__()
    del state["readout_basis_"], state["horizon_basis_"]
    old = ESNRegressor.__new__(ESNRegressor)
    old.__setstate__(state)
    assert old.readout_basis_ is None and old.horizon_basis_ is None
    assert_array_equal(old.predict(X[:2]), refit.predict(X[:2]))
    assert old.n_weights_ == refit.n_weights_
