"""AudioESNForecaster: shapes, per-group input scaling, reference recursion, learning."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.base import clone
from sklearn.pipeline import Pipeline

from sktactile.esn import AudioESNForecaster
from sktactile.preprocessing import MelSpectrogram
from sktactile.utils._ridge_rows import forced_form


def heard_future(rng, n=240, n_frames=12, n_bands=8, horizon=10):
    """Mel-like frames whose band energy carries a hidden cause of the tactile future."""
    cause = rng.uniform(-1, 1, size=n)
    drift = rng.uniform(-1, 1, size=n)
    frames = 0.05 * rng.randn(n, n_frames, n_bands)
    frames[:, :, : n_bands // 2] += cause[:, None, None]  # low bands hear the cause
    frames[:, -3:, n_bands // 2 :] += drift[:, None, None]  # high bands, last frames only
    steps = np.linspace(1.0, 2.0, horizon)
    future = np.stack(
        [cause[:, None] * steps, drift[:, None] * steps, cause[:, None] * drift[:, None] + 0 * steps],
        axis=2,
    )  # (n, horizon, 3)
    return frames, future


def naive_forecast(model, X3):
    """Straightforward reference: leaky ESN over the frames, readout on [1, x_T, last frames]."""
    U = (X3 - model.center_) / model.scale_
    x = np.zeros((U.shape[0], model.n_reservoir))
    a = model.leak_rates_
    for t in range(U.shape[1]):
        x = (1 - a) * x + a * np.tanh(U[:, t] @ model.W_in_.T + x @ model.W_.T + model.bias_)
    k = model.n_readout_frames_
    Z = np.hstack([np.ones((U.shape[0], 1)), x, U[:, U.shape[1] - k :].reshape(U.shape[0], -1)])
    W = model.readout_ if model.readout_basis_ is None else model.readout_ @ model.readout_basis_
    phi = model.horizon_basis_
    if phi is None:
        return Z @ W
    return np.einsum("hk,nkc->nhc", phi, (Z @ W).reshape(len(Z), phi.shape[1], -1)).reshape(
        len(Z), -1)


def test_shapes_follow_y(rng):
    X, y = heard_future(rng)
    model = AudioESNForecaster(n_reservoir=30, horizon=4, random_state=0)
    assert model.fit(X, y).predict(X).shape == (240, 4, 3)  # first 4 of the 10 steps
    model.set_params(channels=[2, 0])
    assert model.fit(X, y).predict(X[:5]).shape == (5, 4, 2)
    assert model.channels_.tolist() == [2, 0]
    model.set_params(channels=None)
    assert model.fit(X, y[:, 0, 0]).predict(X[:7]).shape == (7,)  # per-window scalar target
    assert model.fit(X, y[:, 0]).predict(X[:7]).shape == (7, 3)
    # 2-D X: windows of one frame
    flat = AudioESNForecaster(n_reservoir=20, random_state=0).fit(X[:, -1], y)
    assert flat.n_frames_in_ == 1 and flat.predict(X[:3, -1]).shape == (3, 10, 3)


def test_channels_select_and_score_slice(rng):
    X, y = heard_future(rng)
    full = AudioESNForecaster(n_reservoir=30, alpha=1e-6, random_state=0).fit(X, y)
    sub = AudioESNForecaster(n_reservoir=30, alpha=1e-6, channels=[1], random_state=0).fit(X, y)
    # with one alpha the readout of each output column is an independent ridge problem
    np.testing.assert_allclose(sub.predict(X)[..., 0], full.predict(X)[..., 1], atol=1e-8)
    # score takes y as fit does and slices a longer 3-D y to (horizon, channels)
    longer = np.concatenate([y, y], axis=1)
    truth, pred = y[..., 1].ravel(), sub.predict(X)[..., 0].ravel()
    r2 = 1 - np.sum((truth - pred) ** 2) / np.sum((truth - truth.mean()) ** 2)
    assert sub.score(X, longer) == pytest.approx(r2, rel=1e-10)


def test_group_input_scaling_scales_weight_columns(rng):
    X = rng.randn(20, 5, 32)
    y = rng.randn(20, 10, 3)
    base = AudioESNForecaster(n_reservoir=16, input_scaling=1.0, random_state=3).fit(X, y)
    scal = (0.1, 0.2, 0.5, 1.0)
    grouped = AudioESNForecaster(n_reservoir=16, input_scaling=scal, random_state=3).fit(X, y)
    ratio = grouped.W_in_ / base.W_in_
    for k, s in enumerate(scal):  # bands 8k .. 8k+7 scaled by s, as the paper's 4 groups
        np.testing.assert_allclose(ratio[:, 8 * k : 8 * k + 8], s, rtol=1e-12)
    with pytest.raises(ValueError, match="input_scaling has 3 values for 32 input channels"):
        AudioESNForecaster(input_scaling=(1, 2, 3)).fit(X, y)


@pytest.mark.parametrize("n", [5, 40])  # Numba per-window kernel and batched NumPy
def test_predict_matches_reference_recursion(rng, n):
    X, y = heard_future(rng, n=n)
    model = AudioESNForecaster(
        n_reservoir=25, leak_rate=0.6, spectral_radius=0.8, n_readout_frames=3, random_state=1
    ).fit(X, y)
    ref = naive_forecast(model, X).reshape(n, 10, 3)
    np.testing.assert_allclose(model.predict(X), ref, rtol=1e-9, atol=1e-9)


def test_readout_is_ridge_on_final_state(rng):
    X, y = heard_future(rng, n=60)
    model = AudioESNForecaster(n_reservoir=10, alpha=0.5, n_readout_frames=0, readout_rank=None,
                               horizon_rank=None, random_state=0)
    model.fit(X, y)
    U = (X - model.center_) / model.scale_
    x = np.zeros((60, 10))
    for t in range(U.shape[1]):
        x = np.tanh(U[:, t] @ model.W_in_.T + x @ model.W_.T + model.bias_)
    Z = np.hstack([np.ones((60, 1)), x])
    P = np.eye(11) * 0.5
    P[0, 0] = 0.0  # unpenalised bias
    expected = np.linalg.solve(Z.T @ Z + P, Z.T @ y.reshape(60, -1))
    np.testing.assert_allclose(model.readout_, expected, rtol=1e-6, atol=1e-8)
    assert model.readout_basis_ is None and model.readout_rank_ == 11
    # rank 2: the ridge readout projected on the two leading directions of its fitted values
    low = AudioESNForecaster(n_reservoir=10, alpha=0.5, n_readout_frames=0, readout_rank=2,
                             horizon_rank=None, random_state=0).fit(X, y)
    _, _, vt = np.linalg.svd(Z @ expected, full_matrices=False)
    assert low.readout_.shape == (11, 2) and low.readout_basis_.shape == (2, 30)
    np.testing.assert_allclose(low.readout_ @ low.readout_basis_, expected @ vt[:2].T @ vt[:2],
                               rtol=1e-6, atol=1e-8)
    assert low.n_weights_ == 11 * 2 + 2 * 30 and model.n_weights_ == 11 * 30


def test_learns_audible_cause_and_uses_last_frames(rng):
    X, y = heard_future(rng, n=400)
    train, test = slice(0, 300), slice(300, 400)
    with_frames = AudioESNForecaster(n_reservoir=60, n_readout_frames=3, random_state=0)
    r2 = with_frames.fit(X[train], y[train]).score(X[test], y[test])
    assert r2 > 0.9
    # on the first two channels (linear in the band energy) the forecast is near exact
    pred = with_frames.predict(X[test])
    assert np.abs(pred[..., :2] - y[test][..., :2]).mean() < 0.05


def test_deterministic_and_pickle(rng):
    X, y = heard_future(rng, n=50)
    a = AudioESNForecaster(n_reservoir=20, random_state=7).fit(X, y).predict(X)
    b = AudioESNForecaster(n_reservoir=20, random_state=7).fit(X, y).predict(X)
    c = AudioESNForecaster(n_reservoir=20, random_state=8).fit(X, y).predict(X)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    model = AudioESNForecaster(n_reservoir=20, random_state=7).fit(X, y)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(model)).predict(X), a)


def test_errors(rng):
    X, y = heard_future(rng, n=30)
    with pytest.raises(ValueError, match="fewer than horizon=12"):
        AudioESNForecaster(horizon=12).fit(X, y)
    with pytest.raises(ValueError, match=r"channels must be distinct integer indices in \[0, 3\)"):
        AudioESNForecaster(channels=[0, 3]).fit(X, y)
    with pytest.raises(ValueError, match="channels selects tactile channels of a 3-D y"):
        AudioESNForecaster(channels=[0]).fit(X, y[:, 0])
    with pytest.raises(ValueError, match="one entry per window of X"):
        AudioESNForecaster().fit(X, y[:10])
    with pytest.raises(ValueError, match="requires y to be passed"):
        AudioESNForecaster().fit(X, None)
    with pytest.raises(ValueError, match="got 4 dimensions"):
        AudioESNForecaster().fit(X[..., None], y)
    model = AudioESNForecaster(n_reservoir=10).fit(X, y)
    with pytest.raises(ValueError, match="has 11 Mel frames per window, but .* fitted on 12"):
        model.predict(X[:, :11])
    with pytest.raises(ValueError, match="X has 7 features, but AudioESNForecaster is expecting 8"):
        model.predict(X[:, :, :7])


def test_in_pipeline_with_mel_and_indexed_scalings(rng):
    """Raw audio -> Mel -> audio ESN, with the 4 group scalings set as a tuple (PSO's way)."""
    rate = 2000
    n, n_samples = 40, 2000
    level = rng.uniform(0.2, 1.0, size=n)
    t = np.arange(n_samples) / rate
    audio = level[:, None] * np.sin(2 * np.pi * 300 * t)[None] + 0.01 * rng.randn(n, n_samples)
    y = np.repeat(level[:, None, None], 10, axis=1) * np.ones((1, 1, 3))
    pipe = Pipeline(
        [
            ("mel", MelSpectrogram(sample_rate=rate, n_mels=8)),
            ("esn", AudioESNForecaster(n_reservoir=30, random_state=0)),
        ]
    )
    pipe.set_params(esn__input_scaling=(0.5, 0.5, 0.1, 0.1))
    pred = pipe.fit(audio, y).predict(audio)
    assert pred.shape == (n, 10, 3)
    assert pipe[-1].n_frames_in_ == 19  # 1 + (2000 - 200) // 100
    np.testing.assert_allclose(np.abs(pipe[-1].W_in_[:, 4:]).max(), 0.1, rtol=0.5)
    assert np.abs(pred - y).mean() < 0.05


def test_overlapping_futures_are_purged_from_each_held_out_block(rng, purged_block_errors):
    """Windows cut from one recording at a stride shorter than the horizon: without
    groups, each block's alpha is fitted without the neighbours whose futures overlap its
    windows' (brute force on the model's own feature rows), in either form."""
    from sktactile.utils import _ridge as ridge

    T, stride, H = 1400, 2, 10
    t = np.arange(T) * 0.05
    tactile = np.c_[np.sin(t), np.cos(0.6 * t)] + 0.05 * rng.randn(T, 2)
    sound = np.c_[np.sin(t + 0.4), np.cos(0.6 * t + 0.4), rng.randn(T)]
    starts = np.arange(12, T - H, stride)
    X = np.stack([sound[s - 12 : s] for s in starts])
    y = np.stack([tactile[s : s + H] for s in starts])
    width = ridge.purge_width(y)
    assert width == H // stride - 1
    alphas = np.logspace(-3, 3, 5)
    model = AudioESNForecaster(n_reservoir=15, horizon=H, readout_rank=None,
                               horizon_rank=None, alphas=alphas, random_state=0).fit(X, y)
    brute = purged_block_errors(model._features(X), y.reshape(len(y), -1), alphas, 5, width)
    assert_allclose(model.alpha_errors_, brute, rtol=1e-7)
    # a few windows (the rows' form) purge alike; the calibration's held-out forecasts
    # come from the same folds
    few = AudioESNForecaster(n_reservoir=40, horizon=H, readout_rank=None,
                             horizon_rank=None, alphas=alphas, random_state=0)
    with forced_form("rows"):
        rows = clone(few).fit(X[:120], y[:120])
    with forced_form("gram"):
        gram = clone(few).fit(X[:120], y[:120])
    assert_allclose(rows.alpha_errors_, gram.alpha_errors_, rtol=1e-8)
    assert_allclose(rows.predict_interval(X[:3]), gram.predict_interval(X[:3]), rtol=1e-6,
                    atol=1e-9)
