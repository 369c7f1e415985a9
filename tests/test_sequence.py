"""Sequence-level ESNs: ESNClassifier and ESNSequenceRegressor."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.linear_model import Ridge
from sklearn.model_selection import cross_val_score
from sklearn.pipeline import make_pipeline

from sktactile.esn import ESNClassifier, ESNSequenceRegressor
from sktactile.esn import _reservoir as reservoir
from sktactile.preprocessing import MelSpectrogram, TekscanLayout, TekscanSectioner


def _oscillations(rng, n_per_class=30, n_steps=60, n_channels=3, freqs=(1.0, 2.0, 3.0)):
    t = np.arange(n_steps) * 0.1
    X, y = [], []
    for k, f in enumerate(freqs):
        phase = rng.uniform(0, 2 * np.pi, size=(n_per_class, 1, 1))
        X.append(np.sin(f * t[None, :, None] + phase) + 0.3 * rng.randn(n_per_class, n_steps,
                                                                         n_channels))
        y += [f"f{k}"] * n_per_class
    return np.concatenate(X), np.array(y)


@pytest.mark.parametrize("summary, accuracy", [("mean", 0.95), ("last", 0.8),
                                               ("last+mean", 0.85)])
def test_classifier_learns_and_probabilities_are_exact(rng, summary, accuracy):
    X, y = _oscillations(rng)
    # steps of 0.1 s, oscillations of 1-3 rad/s: a slow leak and small inputs
    clf = ESNClassifier(100, leak_rate=0.2, input_scaling=0.3, summary=summary,
                        random_state=0)
    clf.fit(X[::2], y[::2])
    assert_array_equal(clf.classes_, ["f0", "f1", "f2"])
    proba = clf.predict_proba(X[1::2])
    assert proba.shape == (45, 3)
    assert_allclose(proba.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.all(proba >= 0)
    assert_array_equal(clf.classes_[proba.argmax(axis=1)], clf.predict(X[1::2]))
    assert_array_equal(np.argmax(clf.decision_function(X[1::2]), axis=1), proba.argmax(axis=1))
    assert_allclose(np.exp(clf.predict_log_proba(X[1::2])), proba)
    assert clf.score(X[1::2], y[1::2]) >= accuracy


def test_binary_decision_is_one_column(rng):
    X, y = _oscillations(rng, freqs=(1.0, 3.0))
    clf = ESNClassifier(40, random_state=0).fit(X, y)
    d = clf.decision_function(X)
    assert d.shape == (60,)
    assert_array_equal(clf.predict(X), np.where(d > 0, clf.classes_[1], clf.classes_[0]))
    proba = clf.predict_proba(X)
    assert_allclose(proba.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert_array_equal(proba[:, 1] > 0.5, d > 0)


def test_probabilities_are_calibrated_on_overlapping_classes(rng):
    # much noise: the classes overlap, so confidence must match the held-out accuracy
    t = np.arange(60) * 0.1
    X, y = [], []
    for k, f in enumerate((1.0, 1.5)):
        phase = rng.uniform(0, 2 * np.pi, size=(200, 1, 1))
        X.append(np.sin(f * t[None, :, None] + phase) + 1.5 * rng.randn(200, 60, 2))
        y += [k] * 200
    X, y = np.concatenate(X), np.array(y)
    clf = ESNClassifier(60, leak_rate=0.2, input_scaling=0.3, random_state=0)
    clf.fit(X[::2], y[::2])
    accuracy = clf.score(X[1::2], y[1::2])
    confidence = clf.predict_proba(X[1::2]).max(axis=1).mean()
    assert 0.6 < accuracy < 0.98  # overlapping indeed
    assert abs(confidence - accuracy) < 0.1
    assert 0.01 < clf.temperature_ < 1000  # inside the searched range


def test_sequence_regressor_equals_brute_force_reference(rng):
    n, T, C = 50, 40, 2
    amp = rng.uniform(0.5, 2.0, size=n)
    X = amp[:, None, None] * np.sin(np.arange(T) * 0.3)[None, :, None] + 0.05 * rng.randn(n, T, C)
    targets = np.c_[amp, amp**2]
    model = ESNSequenceRegressor(30, alpha=0.1, n_warmup=5, random_state=0).fit(X, targets)
    # by hand: mean state after the warm-up and mean input, then a ridge with a free bias
    U = (X - model.center_) / model.scale_
    states = reservoir.run_states_numpy(U, model.W_, model.W_in_, model.bias_, model.leak_rates_)
    F = np.c_[states[:, 5:].mean(axis=1), U.mean(axis=1)]
    ref = Ridge(alpha=0.1).fit(F, targets)
    assert_allclose(model.predict(X), ref.predict(F), rtol=1e-7, atol=1e-8)
    one = ESNSequenceRegressor(30, alpha=0.1, n_warmup=5, random_state=0).fit(X, amp)
    assert one.predict(X).shape == (n,)
    assert_allclose(one.predict(X), model.predict(X)[:, 0], rtol=1e-8, atol=1e-9)


def test_auto_alpha_sequence_regressor_beats_the_mean(rng):
    n, T = 120, 50
    amp = rng.uniform(0.5, 2.0, size=n)
    X = amp[:, None, None] * np.sin(np.arange(T) * 0.3)[None, :, None] + 0.1 * rng.randn(n, T, 1)
    model = ESNSequenceRegressor(40, random_state=0).fit(X[:80], amp[:80])
    assert model.alpha_ in reservoir.default_alphas()
    assert model.score(X[80:], amp[80:]) > 0.9


def test_transposed_layout_warns(rng):
    X, y = _oscillations(rng, n_steps=6, n_channels=40)
    with pytest.warns(UserWarning, match=r"X.transpose\(0, 2, 1\)"):
        ESNClassifier(10, random_state=0).fit(X, y)


def test_errors_name_the_problem(rng):
    X, y = _oscillations(rng)
    with pytest.raises(ValueError, match="one label per sequence"):
        ESNClassifier(10).fit(X, y[:-1])
    with pytest.raises(ValueError, match="at least 2 classes"):
        ESNClassifier(10).fit(X, np.zeros(len(X)))
    with pytest.raises(ValueError, match="one value or vector per sequence"):
        ESNSequenceRegressor(10).fit(X, np.zeros((len(X), 60, 1)))


def test_pipelines_with_the_sectioner_and_mel(rng):
    # touch: two 'contents' pressing a 4-taxel strip with different rhythms
    n, T = 40, 50
    t = np.arange(T) * 0.1
    slow = 100 + 50 * np.sin(t)[None, :, None] * np.array([1.0, 0.5, 0.2, 0.1])
    fast = 100 + 50 * np.sin(3 * t)[None, :, None] * np.array([0.1, 0.2, 0.5, 1.0])
    taxels = np.concatenate([np.repeat(slow, n // 2, 0), np.repeat(fast, n // 2, 0)])
    taxels = np.clip(taxels + 5 * rng.randn(*taxels.shape), 0, 255)
    labels = np.repeat(["slow", "fast"], n // 2)
    touch = make_pipeline(TekscanSectioner(layout=TekscanLayout.strip(4)),
                          ESNClassifier(30, random_state=0))
    assert cross_val_score(touch, taxels, labels, cv=4).mean() > 0.9
    # sound: two tones, through Mel frames
    rate = 4000
    s = np.arange(int(0.5 * rate)) / rate
    clips = np.concatenate([np.sin(2 * np.pi * 300 * s)[None].repeat(n // 2, 0),
                            np.sin(2 * np.pi * 1200 * s)[None].repeat(n // 2, 0)])
    clips = clips + 0.3 * rng.randn(*clips.shape)
    sound = make_pipeline(MelSpectrogram(sample_rate=rate, window_length=0.05, n_mels=16),
                          ESNClassifier(30, random_state=0))
    assert cross_val_score(sound, clips, labels, cv=4).mean() > 0.9
