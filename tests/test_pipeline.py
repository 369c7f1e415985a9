"""sktactile.pipeline: a fitted Pipeline streams (each frame through every step's one-frame
form) and gives the forecaster's intervals; the one-frame forms equal the batch transforms."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import clone
from sklearn.preprocessing import FunctionTransformer

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.esn import ESNRegressor
from sktactile.pipeline import Pipeline, make_pipeline
from sktactile.preprocessing import Differencer, TekscanSectioner


def _taxel_windows(n=24, n_primer=40, horizon=20, seed=0):
    """Raw counts of the 1050 Allegro taxels: a load that moves and breathes, in windows."""
    rng = np.random.RandomState(seed)
    T = n_primer + horizon
    t = np.arange(n * 30 + T)
    taxel = np.arange(1050)
    centre = 500 + 300 * np.sin(0.03 * t)
    load = 80 * np.exp(-((taxel[None] - centre[:, None]) / 60.0) ** 2)
    load *= 1 + 0.3 * np.sin(0.11 * t)[:, None]
    counts = np.floor(load + rng.uniform(0, 3, load.shape))
    counts[:, 700:760] = 0  # a section that stays empty
    starts = np.arange(n) * 30
    X = np.stack([counts[s : s + n_primer] for s in starts])
    future = np.stack([counts[s + n_primer : s + T] for s in starts])
    return X, future


@pytest.fixture(scope="module")
def fitted():
    X, future = _taxel_windows()
    y = TekscanSectioner().fit(X).transform(future)
    model = make_pipeline(TekscanSectioner(), ESNRegressor(30, horizon=20, random_state=0))
    return model.fit(X, y), X, y


def test_make_pipeline_is_sklearns_with_this_class(fitted):
    model, _, _ = fitted
    assert isinstance(model, Pipeline)
    assert [name for name, _ in model.steps] == ["tekscansectioner", "esnregressor"]
    copy = clone(model)
    assert isinstance(copy, Pipeline) and copy.get_params()["esnregressor__n_reservoir"] == 30


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_pipeline_stream_is_pipeline_predict(strategy):
    X, future = _taxel_windows()
    y = TekscanSectioner().fit(X).transform(future)
    model = make_pipeline(TekscanSectioner(),
                          ESNRegressor(30, horizon=20, strategy=strategy, random_state=0))
    model.fit(X, y)
    stream = model.stream()
    for i in (0, 7):
        stream.reset()
        for frame in X[i]:
            forecast = stream.update(frame)
        assert_allclose(forecast, model.predict(X[i : i + 1])[0], rtol=1e-9, atol=1e-9)
    assert stream.n_seen == X.shape[1] and stream.horizon == 20  # the forecaster's


def test_pipeline_intervals_are_the_forecasters(fitted):
    model, X, _ = fitted
    channels = model[0].transform(X)
    assert_array_equal(model.predict_interval(X, coverage=0.8),
                       model[-1].predict_interval(channels, coverage=0.8))
    stream = model.stream(coverage=0.8)
    for frame in X[3]:
        forecast, interval = stream.update(frame, return_interval=True)
    assert_allclose(interval, model.predict_interval(X[3:4], coverage=0.8)[0],
                    rtol=1e-9, atol=1e-9)
    assert_allclose(forecast, model.predict(X[3:4])[0], rtol=1e-9, atol=1e-9)


def test_differencer_in_a_streaming_pipeline():
    rng = np.random.RandomState(1)
    X, y = np.cumsum(rng.normal(size=(30, 40, 3)), axis=1), rng.normal(size=(30, 10, 3))
    model = make_pipeline(Differencer(lag=2), ESNRegressor(20, horizon=10, random_state=0))
    model.fit(X, y)
    stream = model.stream()
    for frame in X[4]:
        forecast = stream.update(frame)
    assert_allclose(forecast, model.predict(X[4:5])[0], rtol=1e-9, atol=1e-9)


def test_steps_without_a_one_frame_form_are_refused_by_name(fitted):
    model, X, y = fitted
    odd = Pipeline([("sections", TekscanSectioner()), ("log", FunctionTransformer(np.log1p)),
                    ("esn", ESNRegressor(20, horizon=20, random_state=0))]).fit(X, y)
    with pytest.raises(ValueError, match=r"Step 'log' \(FunctionTransformer\) has no one-frame"):
        odd.stream()
    from sktactile.baselines import RepeatLastForecaster

    persistence = make_pipeline(TekscanSectioner(), RepeatLastForecaster(horizon=20)).fit(X, y)
    assert not hasattr(persistence, "stream")  # as sklearn's Pipeline hides predict_proba
    assert hasattr(persistence, "predict_interval")
    # the lagged ridge streams: raw frames through the sectioner, then its lags
    ridge = make_pipeline(TekscanSectioner(), LaggedRidgeForecaster(lags=(1, 2), horizon=20))
    ridge.fit(X, y)
    stream = ridge.stream()
    for frame in X[0]:
        forecast = stream.update(frame)
    assert_allclose(forecast, ridge.predict(X[:1])[0], rtol=1e-9, atol=1e-9)


def test_pickled_pipeline_streams_the_same(fitted):
    model, X, _ = fitted
    loaded = pickle.loads(pickle.dumps(model))
    a, b = model.stream(), loaded.stream()
    for frame in X[2]:
        fa, fb = a.update(frame), b.update(frame)
    assert_array_equal(fa, fb)


def test_raw_frames_to_a_sectioned_model_get_the_hint(fitted):
    model, X, _ = fitted
    with pytest.raises(ValueError, match=r"make_pipeline\(TekscanSectioner\(\)"):
        model[-1].stream().update(X[0, 0])


# ------------------------------------------------------------------ one-frame forms
@pytest.mark.parametrize("empty", ["center", "nan", "hold"])
@pytest.mark.parametrize("dtype", [np.float64, np.uint16])
def test_sectioner_stream_is_transform(empty, dtype):
    X, _ = _taxel_windows(n=2)
    frames = X.reshape(-1, 1050)
    frames[10:20, :480] = 0  # the palm unloaded for a while
    sectioner = TekscanSectioner(empty=empty, noise_threshold=2).fit(frames)
    ref = sectioner.transform(frames)
    stream = sectioner.stream()
    out = np.array([stream.update(f.astype(dtype)).copy() for f in frames.astype(dtype)])
    assert_allclose(out, sectioner.transform(frames.astype(dtype)), rtol=1e-12, atol=1e-12)
    assert_allclose(out, ref, rtol=1e-12, atol=1e-12)
    assert stream.n_seen == len(frames)


def test_sectioner_stream_rejects_bad_frames():
    X, _ = _taxel_windows(n=1)
    stream = TekscanSectioner().fit(X[0]).stream()
    with pytest.raises(ValueError, match=r"frame must have shape \(1050,\)"):
        stream.update(X[0, 0, :1000])
    bad = X[0, 0].copy()
    bad[17] = -1
    with pytest.raises(ValueError, match="holds -1.0 at taxel 17"):
        stream.update(bad)
    bad[17] = np.nan
    with pytest.raises(ValueError, match="NaN at taxel 17.*nan_policy='zero'"):
        stream.update(bad)
    assert stream.n_seen == 0
    zero = TekscanSectioner(nan_policy="zero").fit(X[0]).stream()
    clean = X[0, 0].copy()
    clean[17] = 0
    assert_allclose(zero.update(bad), TekscanSectioner().fit(X[0]).transform(clean[None])[0],
                    rtol=1e-12)


def test_differencer_stream_is_transform():
    rng = np.random.RandomState(2)
    X = rng.normal(size=(25, 3))
    for lag in (1, 4):
        d = Differencer(lag=lag).fit(X)
        stream = d.stream()
        out = np.array([stream.update(f).copy() for f in X])
        assert_array_equal(out, d.transform(X))
        stream.reset()
        assert_array_equal(stream.update(X[5]), np.zeros(3))
    with pytest.raises(ValueError, match=r"frame must be a finite array of shape \(3,\)"):
        stream.update(np.zeros(4))


def test_audio_pipeline_streams_from_the_samples():
    pytest.importorskip("librosa")
    from sktactile.esn import AudioESNForecaster
    from sktactile.preprocessing import MelSpectrogram

    rng = np.random.RandomState(3)
    rate, clip, hop = 4000, 1200, 40  # 40 samples an update
    audio = rng.normal(size=(12, clip + 40 * 30))
    clips = np.stack([a[:clip] for a in audio])
    y = rng.normal(size=(12, 10, 3))
    model = make_pipeline(MelSpectrogram(sample_rate=rate, window_length=0.02, overlap=0.5,
                                         n_mels=8),
                          AudioESNForecaster(n_reservoir=20, horizon=10, alpha=1.0,
                                             random_state=0))
    model.fit(clips, y)
    stream = model.stream()
    for k in range(0, audio.shape[1] - hop + 1, hop):  # samples as they come
        forecast = stream.update(audio[4, k : k + hop])
    last = audio[4, audio.shape[1] - clip :]
    assert_allclose(forecast, model.predict(last[None])[0], rtol=1e-6, atol=1e-6)
    assert stream.horizon == 10
    # the Mel step alone: its frames are transform's on the clip that ends now
    mel = model[0].stream()
    for k in range(0, audio.shape[1] - hop + 1, hop):
        frames = mel.update(audio[4, k : k + hop])
    assert_allclose(frames, model[0].transform(last[None])[0], rtol=1e-5, atol=1e-4)
    with pytest.raises(ValueError, match="finite 1-D array of the new audio samples"):
        mel.update(np.zeros((2, 3)))
