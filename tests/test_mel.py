import numpy as np
import pytest
from sklearn.base import clone
from sklearn.pipeline import make_pipeline

pytest.importorskip("librosa")

from sktactile.preprocessing import MelSpectrogram  # noqa: E402

SR = 16000


def tone(freq, seconds=1.5, sr=SR, amplitude=0.5):
    t = np.arange(int(round(seconds * sr))) / sr
    return amplitude * np.sin(2 * np.pi * freq * t)


@pytest.mark.parametrize("freq", [300.0, 1000.0, 2500.0, 6000.0])
def test_pure_tone_lands_in_its_band(freq):
    mel = MelSpectrogram(sample_rate=SR, window_length=0.1, overlap=0.5, n_mels=32)
    frames = mel.fit_transform(tone(freq)[None, :])
    assert frames.shape == (1, 29, 32)  # 1 + (24000 - 1600) // 800
    band = frames[0].argmax(axis=1)
    assert np.all(band == band[0])  # stationary tone: same band in every frame
    edges = mel.band_edges_hz_
    assert edges.shape == (34,)
    k = band[0]
    assert edges[k] < freq < edges[k + 2]
    # the winning band is the one whose peak is nearest the tone (in Hz, near enough)
    assert abs(edges[k + 1] - freq) <= np.max(np.diff(edges[k : k + 3]))


def test_frames_hops_and_fixed_n_frames():
    X = np.vstack([tone(500.0), tone(3000.0)])
    mel = MelSpectrogram(sample_rate=SR, window_length=0.2, overlap=0.75).fit(X)
    assert (mel.n_fft_, mel.hop_length_) == (3200, 800)
    assert mel.n_frames_out_ == 1 + (24000 - 3200) // 800 == 27
    full = mel.transform(X)
    last = MelSpectrogram(sample_rate=SR, window_length=0.2, overlap=0.75, n_frames=5)
    tail = last.fit_transform(X)
    assert tail.shape == (2, 5, 32)
    np.testing.assert_allclose(tail, full[:, -5:], rtol=1e-6, atol=1e-6)
    # overlap 0: hop = window
    mel0 = MelSpectrogram(sample_rate=SR, window_length=0.1, overlap=0.0).fit(X)
    assert mel0.hop_length_ == 1600 and mel0.transform(X).shape == (2, 15, 32)


def test_scales_and_dtype():
    X = tone(1000.0)[None, :].astype(np.float32)
    p = MelSpectrogram(sample_rate=SR, scale="power").fit_transform(X)
    d = MelSpectrogram(sample_rate=SR, scale="db").fit_transform(X)
    lg = MelSpectrogram(sample_rate=SR, scale="log").fit_transform(X)
    assert p.dtype == d.dtype == np.float32
    np.testing.assert_allclose(d, 10 * np.log10(np.maximum(p, 1e-10)), rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(lg, d * np.log(10) / 10, rtol=1e-4, atol=1e-3)
    assert np.all(p >= 0)
    # silence gives the dB floor, not -inf
    silent = MelSpectrogram(sample_rate=SR).fit_transform(np.zeros((1, 2000)))
    np.testing.assert_allclose(silent, -100.0)
    # the power doubles (+3 dB) when the amplitude grows by sqrt(2)
    louder = MelSpectrogram(sample_rate=SR).fit_transform(np.sqrt(2) * X.astype(float))
    k = int(d[0, 0].argmax())
    np.testing.assert_allclose(louder[0, :, k] - d[0, :, k], 10 * np.log10(2), atol=1e-3)


def test_flatten_and_names():
    X = np.vstack([tone(440.0, seconds=0.5)] * 3)
    mel = MelSpectrogram(sample_rate=SR, n_mels=8, flatten=True).fit(X)
    out = mel.transform(X)
    assert out.shape == (3, mel.n_frames_out_ * 8)
    names = mel.get_feature_names_out()
    assert names[:2].tolist() == ["frame0_mel0", "frame0_mel1"] and len(names) == out.shape[1]
    seq = MelSpectrogram(sample_rate=SR, n_mels=8).fit(X)
    np.testing.assert_allclose(seq.transform(X).reshape(3, -1), out)
    assert seq.get_feature_names_out().tolist() == [f"mel{k}" for k in range(8)]


def test_errors():
    X = tone(1000.0)[None, :]
    with pytest.raises(ValueError, match="needs the audio sample rate"):
        MelSpectrogram().fit(X)
    with pytest.raises(ValueError, match=r"1000 samples .* shorter than one window of 1600"):
        MelSpectrogram(sample_rate=SR).fit(np.zeros((2, 1000)))
    with pytest.raises(ValueError, match="Expected 2-D audio"):
        MelSpectrogram(sample_rate=SR).fit(X[0])
    with pytest.raises(ValueError, match="fewer than n_frames=40"):
        MelSpectrogram(sample_rate=SR, n_frames=40).fit(X)
    with pytest.raises(ValueError, match="Nyquist"):
        MelSpectrogram(sample_rate=SR, fmax=9000.0).fit(X)
    with pytest.raises(ValueError, match="overlap"):
        MelSpectrogram(sample_rate=SR, overlap=1.0).fit(X)
    mel = MelSpectrogram(sample_rate=SR).fit(X)
    with pytest.raises(ValueError, match="24000 features"):
        mel.transform(np.zeros((1, 20000)))


def test_searchable_and_pipeline():
    mel = MelSpectrogram(sample_rate=SR)
    searched = clone(mel).set_params(window_length=0.45, overlap=0.3)
    X = np.vstack([tone(700.0), tone(1400.0)])
    out = searched.fit_transform(X)
    assert searched.n_fft_ == 7200 and searched.hop_length_ == 5040
    assert out.shape == (2, 1 + (24000 - 7200) // 5040, 32)
    assert mel.get_params()["window_length"] == 0.1  # clone left the original alone
    import sktactile.esn as esn
    if not hasattr(esn, "AudioESNForecaster"):
        pytest.skip("AudioESNForecaster not available yet")
    y = np.random.default_rng(0).normal(size=(2, 10, 3))
    pipe = make_pipeline(MelSpectrogram(sample_rate=SR), esn.AudioESNForecaster())
    pipe.fit(X, y)
    assert pipe.predict(X).shape[0] == 2


def test_matches_librosa_clip_by_clip():
    import librosa

    rng = np.random.default_rng(0)
    X = rng.normal(size=(3, 8000))
    mel = MelSpectrogram(sample_rate=SR, window_length=0.05, overlap=0.25, n_mels=20, fmin=50.0)
    out = mel.fit_transform(X)
    for k in range(3):
        S = librosa.feature.melspectrogram(
            y=X[k], sr=SR, n_fft=800, hop_length=600, center=False, n_mels=20, fmin=50.0
        )
        np.testing.assert_allclose(out[k], librosa.power_to_db(S, top_db=None).T, rtol=1e-6)
