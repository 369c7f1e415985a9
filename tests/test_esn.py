"""Tests of sktactile.esn.ESNRegressor and its reservoir core."""

import pickle

import joblib
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from sktactile.datasets._synthetic import make_mackey_glass, make_quasi_periodic
from sktactile.esn import ESNRegressor
from sktactile.esn import _reservoir as reservoir


def _windows(trials, n_primer=60, horizon=40, stride=20):
    X, y, g = [], [], []
    for i, tr in enumerate(trials):
        for s in range(0, tr.shape[0] - n_primer - horizon + 1, stride):
            X.append(tr[s : s + n_primer])
            y.append(tr[s + n_primer : s + n_primer + horizon])
            g.append(i)
    return np.asarray(X), np.asarray(y), np.asarray(g)


@pytest.fixture
def windows(seed):
    trials = make_quasi_periodic(4, 600, n_channels=6, rate=50, period=1.0, random_state=seed)
    return _windows(trials)


# ------------------------------------------------------------------ reservoir core
@pytest.mark.parametrize("n, connectivity, rho", [(30, 0.1, 0.9), (200, 0.05, 1.3), (5, 1.0, 0.5)])
def test_reservoir_spectral_radius_and_sparsity(n, connectivity, rho, seed):
    W = reservoir.init_reservoir(n, connectivity, rho, np.random.RandomState(seed))
    assert_allclose(np.max(np.abs(np.linalg.eigvals(W))), rho, rtol=1e-10)
    assert np.count_nonzero(W) == max(1, round(connectivity * n * n))


def test_fitted_weights_follow_parameters(windows, seed):
    X, y, _ = windows
    esn = ESNRegressor(
        40,
        spectral_radius=0.7,
        connectivity=0.2,
        input_scaling=[0.1, 2.0, 0.5],
        leak_rate=0.5,
        time_constants=[1.0, 0.5, 0.25, 0.1],
        horizon=5,
        strategy="recursive",
        random_state=seed,
    ).fit(X, y)
    assert_allclose(np.max(np.abs(np.linalg.eigvals(esn.W_))), 0.7, rtol=1e-10)
    # three groups of two channels: weights bounded by each group's scaling
    bounds = np.repeat([0.1, 2.0, 0.5], 2)
    assert np.all(np.abs(esn.W_in_) <= bounds)
    assert np.all(np.abs(esn.W_in_).max(axis=0) > 0.5 * bounds)
    # 40 units in 4 equal groups of leak 0.5 * tc
    assert_array_equal(esn.leak_rates_, np.repeat([0.5, 0.25, 0.125, 0.05], 10))
    assert esn.readout_.shape == (1 + 40 + 6, 6)


def test_input_scaling_vector_errors():
    assert_array_equal(reservoir.input_scaling_vector(0.5, 3), [0.5, 0.5, 0.5])
    assert_array_equal(reservoir.input_scaling_vector([1, 2], 4), [1, 1, 2, 2])
    with pytest.raises(ValueError, match="3 values for 4 input channels"):
        reservoir.input_scaling_vector([1, 2, 3], 4)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 60), g=st.integers(1, 8))
def test_unit_leak_rates_groups_are_equal_sized(n, g):
    g = min(g, n)
    tc = np.linspace(1.0, 0.1, g)
    leak = reservoir.unit_leak_rates(n, 0.8, tc)
    values, counts = np.unique(leak, return_counts=True)
    assert set(np.round(values, 12)) == set(np.round(0.8 * tc, 12))
    assert counts.max() - counts.min() <= 1






def test_numba_tanh_is_numpys_within_two_ulp():
    import numba

    from sktactile.esn import _kernels

    @numba.njit
    def apply(v, out):
        for i in range(v.size):
            out[i] = _kernels.tanh(v[i])

    v = np.concatenate([np.linspace(-25, 25, 100_001), np.logspace(-300, 1.5, 2000),
                        -np.logspace(-300, 1.5, 2000), [0.0, 20.0, -20.0, 1e300, -1e300]])
    out = np.empty_like(v)
    apply(v, out)
    ref = np.tanh(v)
    assert np.max(np.abs(out - ref) / np.maximum(np.abs(ref), np.finfo(float).tiny)) < 5e-16
    assert_array_equal(out[-5:], [0.0, 1.0, -1.0, 1.0, -1.0])


def test_numba_and_numpy_kernels_agree(windows, seed):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=40, strategy="recursive", target="absolute",
                       random_state=seed).fit(X, y)
    U = (X - esn.center_) / esn.scale_
    W, W_in, b, leak = esn.W_, esn.W_in_, esn.bias_, esn.leak_rates_
    x = reservoir.run_states_numpy(U, W, W_in, b, leak, last_only=True)
    assert_array_equal(x, reservoir.run_states_numpy(U, W, W_in, b, leak)[:, -1])
    F, f = reservoir.closed_loop_matrix(W, W_in, b, esn.readout_)
    ref = reservoir.rollout_numpy(x, U[:, -1], F, f, leak, 40)
    out = np.empty_like(ref)
    reservoir.numba_kernels()["forecast_batch"](np.ascontiguousarray(U), W, W_in, b, leak, F, f, out)
    assert_allclose(out, ref, rtol=1e-9, atol=1e-9)
    # the folded closed-loop map equals reading out, then feeding back step by step
    y0 = esn.readout_[0] + x @ esn.readout_[1:31] + U[:, -1] @ esn.readout_[31:]
    x1 = (1 - leak) * x + leak * np.tanh(y0 @ W_in.T + x @ W.T + b)
    y1 = esn.readout_[0] + x1 @ esn.readout_[1:31] + y0 @ esn.readout_[31:]
    assert_allclose(ref[:, 0], y0, rtol=1e-10, atol=1e-10)
    assert_allclose(ref[:, 1], y1, rtol=1e-10, atol=1e-10)


# ------------------------------------------------------------------ behaviour
@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_forecast_shapes_2d_and_3d(windows, seed, strategy):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=25, strategy=strategy, random_state=seed).fit(X, y[:, :25])
    assert esn.predict(X).shape == (X.shape[0], 25, X.shape[2])
    assert esn.predict(X[0]).shape == (25, X.shape[2])
    assert_allclose(esn.predict(X[0]), esn.predict(X[:1])[0])
    # fit on one 2-D sequence learns one-step-ahead on it
    esn2 = ESNRegressor(30, horizon=10, strategy=strategy, alpha=1.0,
                        random_state=seed).fit(X[0])
    assert esn2.predict(X[0]).shape == (10, X.shape[2])


def test_regression_shapes_follow_y(seed, rng):
    X = rng.normal(size=(3, 50, 2))
    y1 = X[..., 0]
    esn = ESNRegressor(20, random_state=seed).fit(X, y1)
    assert esn.predict(X).shape == (3, 50)
    esn = ESNRegressor(20, random_state=seed).fit(X, X)
    assert esn.predict(X).shape == (3, 50, 2)
    esn = ESNRegressor(20, random_state=seed).fit(X[0], y1[0])
    assert esn.predict(X[0]).shape == (50,)


def test_regression_uses_memory(rng, seed):
    # target = input two steps ago: impossible without the reservoir's memory
    u = rng.uniform(-1, 1, size=(4000, 1))
    y = np.r_[np.zeros(2), u[:-2, 0]]
    esn = ESNRegressor(100, spectral_radius=0.5, input_scaling=0.5, n_warmup=20, random_state=seed)
    esn.fit(u[:3000], y[:3000])
    assert esn.score(u[3000:], y[3000:]) > 0.95
    no_reservoir = ESNRegressor(1, spectral_radius=0.0, n_warmup=20, random_state=seed)
    assert no_reservoir.fit(u[:3000], y[:3000]).score(u[3000:], y[3000:]) < 0.3


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_forecast_beats_repeat_last_on_held_out_trials(seed, strategy):
    trials = make_quasi_periodic(6, 900, n_channels=4, rate=50, period=1.0, random_state=seed)
    X_tr, y_tr, _ = _windows(trials[:4], 75, 100, 10)
    X_te, y_te, _ = _windows(trials[4:], 75, 100, 10)
    esn = ESNRegressor(
        200,
        leak_rate=0.5,
        input_scaling=0.3,
        n_warmup=20,
        alpha=1e-3,
        horizon=100,
        strategy=strategy,
        random_state=seed,
    ).fit(X_tr, y_tr)
    err = np.sqrt(np.mean((esn.predict(X_te) - y_te) ** 2))
    repeat = np.sqrt(np.mean((X_te[:, -1:] - y_te) ** 2))
    assert err < 0.5 * repeat
    assert esn.score(X_te, y_te) > 0.8


def test_mackey_glass_generation_is_accurate(seed):
    x = make_mackey_glass(3200, n_discard=100)
    esn = ESNRegressor(
        200,
        leak_rate=0.5,
        spectral_radius=0.99,
        input_scaling=0.5,
        alpha=1e-8,
        n_warmup=100,
        horizon=50,
        strategy="recursive",
        target="absolute",
        random_state=seed,
    )
    pred = esn.fit(x[:3000]).predict(x[:3000])
    nrmse = np.sqrt(np.mean((pred - x[3000:3050]) ** 2)) / np.std(x)
    assert nrmse < 1e-2


def test_deterministic_for_random_state(windows):
    X, y, _ = windows
    p1 = ESNRegressor(30, noise=0.05, horizon=10, random_state=3).fit(X, y).predict(X)
    p2 = ESNRegressor(30, noise=0.05, horizon=10, random_state=3).fit(X, y).predict(X)
    p3 = ESNRegressor(30, noise=0.05, horizon=10, random_state=4).fit(X, y).predict(X)
    assert_array_equal(p1, p2)
    assert not np.allclose(p1, p3)


def test_training_noise_changes_readout_only_at_training(windows, seed):
    X, y, _ = windows
    dense = dict(readout_rank=None, horizon_rank=None)
    clean = ESNRegressor(30, horizon=10, random_state=seed, **dense).fit(X, y)
    noisy = ESNRegressor(30, noise=0.1, horizon=10, random_state=seed, **dense).fit(X, y)
    assert_array_equal(clean.W_, noisy.W_)  # same reservoir
    assert not np.allclose(clean.readout_, noisy.readout_)
    assert_array_equal(noisy.predict(X), noisy.predict(X))  # no noise at prediction


@pytest.mark.parametrize("dump", ["pickle", "joblib"])
def test_round_trip_predicts_identically(windows, seed, dump, tmp_path):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=10, random_state=seed).fit(X, y)
    if dump == "pickle":
        clone = pickle.loads(pickle.dumps(esn))
    else:
        joblib.dump(esn, tmp_path / "esn.joblib")
        clone = joblib.load(tmp_path / "esn.joblib")
    assert_array_equal(clone.predict(X), esn.predict(X))
    assert_array_equal(
        clone.predict(np.repeat(X, 20, axis=0)), esn.predict(np.repeat(X, 20, axis=0))
    )


@pytest.mark.parametrize(("strategy", "ranks"), [
    ("direct", {}), ("direct", {"readout_rank": 3, "horizon_rank": 5}),
    ("direct", {"readout_rank": 3, "horizon_rank": None}),
    ("direct", {"readout_rank": None, "horizon_rank": None}),
    ("direct", {"readout_rank": "auto", "horizon_rank": "auto"}), ("recursive", {}),
])
def test_stream_gives_what_predict_gives(windows, seed, strategy, ranks):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=40, strategy=strategy, random_state=seed, **ranks).fit(X, y)
    stream = esn.stream()
    for frame in X[0]:
        forecast = stream.update(frame)
    assert stream.n_seen == X.shape[1]
    assert_allclose(forecast, esn.predict(X[:1])[0], rtol=1e-12, atol=1e-12)
    # large batches take the BLAS path: equal to rounding
    big = np.repeat(X, 40 // X.shape[0] + 2, axis=0)
    assert_allclose(esn.predict(big)[0], forecast, rtol=1e-9, atol=1e-9)
    # reset starts over
    stream.reset()
    for frame in X[1]:
        forecast = stream.update(frame)
    assert_allclose(forecast, esn.predict(X[1:2])[0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("strategy", "ranks"), [
    ("direct", {}), ("direct", {"readout_rank": 3, "horizon_rank": 5}),
    ("direct", {"readout_rank": None, "horizon_rank": None}), ("recursive", {}),
])
def test_stream_other_horizon_and_regression(windows, seed, rng, strategy, ranks):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=40, strategy=strategy, random_state=seed, **ranks).fit(X, y)
    s = esn.stream(horizon=5)
    for frame in X[0]:
        f5 = s.update(frame)
    assert f5.shape == (5, X.shape[2])
    assert_allclose(f5, esn.predict(X[:1])[0, :5], rtol=1e-12, atol=1e-12)
    U = rng.normal(size=(80, 2))
    reg = ESNRegressor(20, random_state=seed).fit(U, U[:, 0])
    s = reg.stream()
    out = np.array([s.update(u) for u in U])
    assert_array_equal(out, reg.predict(U))


def test_stream_rejects_bad_frames(windows, seed):
    X, y, _ = windows
    s = ESNRegressor(30, horizon=4, random_state=seed).fit(X, y).stream()
    with pytest.raises(ValueError, match=r"frame must have shape \(6,\)"):
        s.update(np.zeros(5))
    with pytest.raises(ValueError, match="NaN"):
        s.update(np.full(6, np.nan))
    assert s.n_seen == 0
    with pytest.raises(ValueError, match="horizon must be a positive integer"):
        ESNRegressor(30, horizon=4, random_state=seed).fit(X, y).stream(horizon=0)


def _hand_blended_rollout(esn, primer, n_steps, blend, weights):
    """The recursive rollout unfolded by hand: readout, blend, feed back, one step a time."""
    u = (primer - esn.center_) / esn.scale_
    x = np.zeros(esn.n_reservoir)
    for frame in u:
        x = (1 - esn.leak_rates_) * x + esn.leak_rates_ * np.tanh(
            esn.W_ @ x + esn.W_in_ @ frame + esn.bias_)
    b = (blend - esn.center_) / esn.scale_
    readout = esn.readout_.reshape(esn.readout_.shape[0], -1)
    last, out = u[-1], []
    for h in range(n_steps):
        z = np.concatenate([[1.0], x, last] if esn.skip_connections else [[1.0], x])
        y = z @ readout  # a delta readout holds the identity of the last frame
        if h < len(b):
            y = y + weights[h] * (b[h] - y)
        out.append(y)
        x = (1 - esn.leak_rates_) * x + esn.leak_rates_ * np.tanh(
            esn.W_ @ x + esn.W_in_ @ y + esn.bias_)
        last = y
    return np.array(out) * esn.scale_ + esn.center_


def test_rollout_is_predict_and_blends_as_the_hand_loop(windows, seed, rng):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=40, strategy="recursive", random_state=seed).fit(X, y)
    assert_allclose(esn.rollout(X), esn.predict(X), rtol=1e-10, atol=1e-10)
    assert_allclose(esn.rollout(X[0], 7), esn.predict(X[:1])[0, :7], rtol=1e-10, atol=1e-10)
    blend = rng.normal(size=(X.shape[0], 5, X.shape[2]))
    weights = rng.uniform(size=(5, X.shape[2]))
    weights[2] = 0.0  # an untouched step
    weights[4, :3] = 1.0  # replaced channels
    out = esn.rollout(X, 12, blend=blend, blend_weights=weights)
    assert out.shape == (X.shape[0], 12, X.shape[2])
    for i in (0, 3):
        assert_allclose(out[i], _hand_blended_rollout(esn, X[i], 12, blend[i], weights),
                        rtol=1e-9, atol=1e-9)
    assert_allclose(out[:, 4, :3], blend[:, 4, :3], rtol=1e-12, atol=1e-12)
    # from the states of final_states: the same rollout, priming skipped
    states = esn.final_states(X)
    assert states.shape == (X.shape[0], 30)
    assert_array_equal(esn.rollout(X, 12, blend=blend, blend_weights=weights,
                                   initial_states=states), out)
    # the stream takes the same blend after the same frames
    stream = esn.stream()
    for frame in X[3][:-1]:
        stream.update(frame)
    assert_allclose(stream.state, esn.final_states(X[3][:-1]), rtol=1e-12, atol=1e-12)
    last = stream.update(X[3][-1], blend=blend[3], blend_weights=weights)
    assert_allclose(last, esn.rollout(X[3], 40, blend=blend[3], blend_weights=weights),
                    rtol=1e-10, atol=1e-10)


def test_rollout_refuses_what_it_cannot_do(windows, seed):
    X, y, _ = windows
    esn = ESNRegressor(30, horizon=10, strategy="recursive", random_state=seed).fit(X, y)
    C = X.shape[2]
    with pytest.raises(ValueError, match="blend and blend_weights go together"):
        esn.rollout(X, blend=np.zeros((len(X), 2, C)))
    with pytest.raises(ValueError, match=rf"blend must have shape \({len(X)}, n_blend, {C}\)"):
        esn.rollout(X, blend=np.zeros((len(X), 2, C + 1)), blend_weights=np.zeros((2, C + 1)))
    with pytest.raises(ValueError, match=rf"blend_weights must have shape \(2, {C}\)"):
        esn.rollout(X, blend=np.zeros((len(X), 2, C)), blend_weights=np.zeros((3, C)))
    with pytest.raises(ValueError, match=r"lie in \[0, 1\]"):
        esn.rollout(X, blend=np.zeros((len(X), 2, C)), blend_weights=np.full((2, C), 1.5))
    with pytest.raises(ValueError, match="n_steps must be a positive integer"):
        esn.rollout(X, 0)
    with pytest.raises(ValueError, match="initial_states must be finite, of shape"):
        esn.rollout(X, initial_states=np.zeros((len(X), 29)))
    direct = ESNRegressor(30, horizon=10, random_state=seed).fit(X, y)
    with pytest.raises(ValueError, match="strategy='recursive'"):
        direct.rollout(X)
    s = direct.stream()
    with pytest.raises(ValueError, match="recursive strategy only"):
        s.update(X[0, 0], blend=np.zeros((2, C)), blend_weights=np.zeros((2, C)))
    s = esn.stream()
    with pytest.raises(ValueError, match="more than the stream's horizon=10"):
        s.update(X[0, 0], blend=np.zeros((11, C)), blend_weights=np.zeros((11, C)))
    assert s.n_seen == 0  # refused before the frame was fed


# ------------------------------------------------------------------ sklearn integration
def test_pipeline_cross_val_and_grid_search_with_group_kfold(windows, seed):
    X, y, groups = windows
    esn = ESNRegressor(100, leak_rate=0.5, alpha=1e-3, horizon=40, n_warmup=10, random_state=seed)
    pipe = make_pipeline(FunctionTransformer(), esn)
    scores = cross_val_score(pipe, X, y, groups=groups, cv=GroupKFold(n_splits=2))
    assert scores.shape == (2,)
    assert np.all(scores > 0.5)
    search = GridSearchCV(
        esn, {"leak_rate": [0.2, 0.5], "spectral_radius": [0.5, 0.9]}, cv=GroupKFold(n_splits=2)
    )
    search.fit(X, y, groups=groups)
    assert search.best_estimator_.predict(X).shape == y.shape
    assert len(search.cv_results_["params"]) == 4


def test_score_is_r2_over_steps_and_channels(windows, seed):
    from sklearn.metrics import r2_score

    X, y, _ = windows
    esn = ESNRegressor(30, horizon=40, random_state=seed).fit(X, y)
    pred = esn.predict(X)
    expected = r2_score(y.reshape(-1, y.shape[2]), pred.reshape(-1, y.shape[2]))
    assert esn.score(X, y) == pytest.approx(expected)
    with pytest.raises(ValueError, match="exactly horizon=40 steps"):
        esn.score(X, y[:, :10])


# ------------------------------------------------------------------ errors
def test_not_fitted():
    with pytest.raises(NotFittedError):
        ESNRegressor().predict(np.zeros((5, 2)))
    with pytest.raises(NotFittedError):
        ESNRegressor().stream()


@pytest.mark.parametrize(
    "make_X, match",
    [
        (lambda X: np.where(np.arange(X.size).reshape(X.shape) == 7, np.nan, X), "NaN"),
        (lambda X: np.where(np.arange(X.size).reshape(X.shape) == 7, np.inf, X), "infinity"),
        (lambda X: X[..., None], "4 dimensions"),
    ],
)
def test_bad_X_is_rejected_before_fit(windows, make_X, match):
    X, y, _ = windows
    esn = ESNRegressor(10, horizon=5)
    with pytest.raises(ValueError, match=match):
        esn.fit(make_X(X), y)
    assert not hasattr(esn, "W_")


def test_channel_count_and_futures_must_match(windows, seed):
    X, y, _ = windows
    esn = ESNRegressor(10, horizon=5, random_state=seed).fit(X, y)
    with pytest.raises(ValueError, match="X has 5 features, but ESNRegressor is expecting 6"):
        esn.predict(X[..., :5])
    with pytest.raises(ValueError, match="do not match the primers"):
        ESNRegressor(10, horizon=5).fit(X, y[:-1])
    with pytest.raises(ValueError, match="do not match the primers"):
        ESNRegressor(10, horizon=5).fit(X, y[..., :3])
    with pytest.raises(ValueError, match=r"a target per step of X.*set horizon=40"):
        ESNRegressor(10).fit(X, y)


def test_warmup_longer_than_data(windows):
    X, y, _ = windows
    with pytest.raises(ValueError, match="n_warmup=500 must be smaller .* 99"):
        ESNRegressor(10, n_warmup=500, horizon=5, strategy="recursive").fit(X, y)


@pytest.mark.parametrize(
    "params, match",
    [
        ({"leak_rate": 0.0}, "leak_rate"),
        ({"connectivity": 1.5}, "connectivity"),
        ({"n_reservoir": 0}, "n_reservoir"),
        ({"alpha": -1.0}, "alpha"),
        ({"horizon": 0}, "horizon"),
        ({"time_constants": [0.5, 1.5]}, r"time_constants must lie in \(0, 1\]"),
        ({"input_scaling": [1.0, 2.0, 3.0, 4.0]}, "4 values for 6 input channels"),
        ({"input_scaling": [1.0, -2.0]}, "input_scaling must be finite and >= 0"),
    ],
)
def test_bad_parameters(windows, params, match):
    X, y, _ = windows
    esn = ESNRegressor(**{"n_reservoir": 10, "horizon": 5, **params})
    with pytest.raises(ValueError, match=match):
        esn.fit(X, y)
    assert not hasattr(esn, "readout_")


def test_blas_threads_limited_in_hot_loop(monkeypatch, windows, seed):
    from threadpoolctl import threadpool_info

    seen = []
    real_tanh = np.tanh

    def spy_tanh(*args, **kwargs):
        seen.append([d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"])
        return real_tanh(*args, **kwargs)

    X, y, _ = windows
    esn = ESNRegressor(10, horizon=3, strategy="recursive", random_state=seed).fit(X, y)
    monkeypatch.setattr(reservoir.np, "tanh", spy_tanh)
    esn.predict(np.repeat(X, 10, axis=0))  # large batch: numpy path
    assert seen and all(n == 1 for threads in seen for n in threads)


@pytest.mark.parametrize("params, named", [
    ({"strategy": "recursive", "readout_rank": 4}, "readout_rank=4"),
    ({"strategy": "recursive", "n_readout_frames": 2}, "n_readout_frames=2"),
    ({"skip_connections": False}, "skip_connections=False"),
    ({"horizon": None, "target": "absolute"}, "target='absolute'"),
    ({"horizon": None, "state_delays": 2}, "state_delays=2"),
    ({"known_future_degree": 2}, "known_future_degree=2"),
])
def test_a_parameter_the_mode_ignores_is_named_in_a_warning(params, named):
    # as scikit-learn's LogisticRegression warns of an l1_ratio its penalty ignores
    import re
    import warnings

    rng = np.random.default_rng(0)
    X = rng.normal(size=(30, 20, 2))
    horizon = params.pop("horizon", 5)
    y = rng.normal(size=(30, 5, 2)) if horizon else X[:, :, 0]
    with pytest.warns(UserWarning, match=re.escape(named) + " is only read by"):
        ESNRegressor(10, horizon=horizon, random_state=0, **params).fit(X, y)
    with warnings.catch_warnings():  # the defaults, and a parameter the mode reads: silent
        warnings.simplefilter("error")
        ESNRegressor(10, horizon=5, random_state=0, readout_rank=4).fit(X, y if horizon
                                                                        else X[:, :5])


def test_messages_name_what_fixes_them(rng):
    X, y = rng.normal(size=(20, 30, 3)), rng.normal(size=(20, 8, 3))
    with pytest.raises(ValueError, match=r"horizon=None \(sequence regression\).* These look "
                                         r"like the futures of the primers: set horizon=8"):
        ESNRegressor(10).fit(X, y)
    esn = ESNRegressor(10, horizon=8, random_state=0).fit(X, y)
    with pytest.raises(ValueError, match=r"got a 1-D array of shape \(3,\)\. Reshape your "
                                         r"data: .* the stream's: stream\(\)\.update\(frame\)"):
        esn.predict(np.zeros(3))


def test_recursive_alpha_holds_out_purged_blocks_of_overlapping_windows(seed):
    """Windows cut every 10 steps from one series overlap 4 neighbours on each side: each
    held-out block's open-loop error comes from a readout fitted without the block and
    without the 4 windows on either side of it (a hand-made split)."""
    from sktactile.utils import _ridge as ridge

    series = make_quasi_periodic(1, 1200, n_channels=3, rate=50, period=1.0,
                                 random_state=seed)[0]
    starts = np.arange(0, 1200 - 50, 10)
    X = np.stack([series[s : s + 30] for s in starts])
    y = np.stack([series[s + 30 : s + 50] for s in starts])
    esn = ESNRegressor(20, horizon=20, strategy="recursive", n_warmup=5, random_state=seed)
    esn.fit(X, y)
    n, width = len(X), 4
    labels = ridge.purged_labels(n, 5, width)
    U = esn._standardize(np.concatenate([X, y], axis=1))
    inputs, nxt = U[:, :-1], U[:, 1:]
    targets = nxt - inputs  # target="delta"
    rows = U.shape[1] - 1 - esn.n_warmup
    rng = np.random.RandomState(0)

    def sums(idx):
        part = ridge.BlockSums(idx.size * rows, 1)
        esn._teacher_forced_rows(inputs[idx], targets[idx], rng, part)
        return part.sums()[0]

    errors = np.zeros(esn.alpha_errors_.size)
    grid = esn._alpha_grid()
    for k in range(5):
        held = np.flatnonzero(labels // 3 == k)
        lo, hi = held.min() - width, held.max() + width
        train = np.flatnonzero((np.arange(n) < lo) | (np.arange(n) > hi))
        G, Z, _ = sums(train)
        for i, a in enumerate(grid):
            readout = esn._with_identity(ridge.ridge_solve(G, Z, a))
            pred = esn._rollout(U[held, :30], 20, readout)
            errors[i] += np.sum((pred - U[held, 30:]) ** 2)
    assert esn.noise == 0.0  # no training noise: the sums do not depend on its draws
    np.testing.assert_allclose(esn.alpha_errors_, errors, rtol=1e-6)
    # windows that do not overlap are not purged (contiguous blocks, as before)
    apart = np.stack([series[s : s + 30] for s in range(0, 1150, 50)])
    after = np.stack([series[s + 30 : s + 50] for s in range(0, 1150, 50)])
    assert ridge.purge_width(np.concatenate([apart, after], axis=1)) == 0
