"""Sequence-level ESNs: ESNClassifier and ESNSequenceRegressor."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.decomposition import PCA
from sklearn.linear_model import Ridge
from sklearn.model_selection import cross_val_score
from sklearn.pipeline import make_pipeline

from sktactile.esn import ESNClassifier, ESNSequenceRegressor
from sktactile.esn import _reservoir as reservoir
from sktactile.preprocessing import MelSpectrogram, TekscanLayout, TekscanSectioner
from sktactile.utils import _ridge as ridge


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
                                               ("last+mean", 0.85), ("model_space", 0.95)])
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


@pytest.mark.parametrize("time_constants", [None, (1.0, 0.33, 0.1)])
def test_model_space_equals_brute_force_reference(rng, time_constants):
    # the model space by hand: the training states' principal axes (scikit-learn's PCA),
    # then per sequence a ridge z[t+1] ~ z[t] with a free intercept (scikit-learn's Ridge)
    n, T, C, D = 12, 30, 2, 4
    X = np.cumsum(rng.randn(n, T, C), axis=1) * 0.3
    y = rng.randn(n)
    model = ESNSequenceRegressor(15, summary="model_space", n_components=D,
                                 model_space_alpha=0.5, n_warmup=3, alpha=0.01,
                                 leak_rate=0.6, time_constants=time_constants,
                                 random_state=0).fit(X, y)
    # three groups of units leak at 1, 1/3 and 1/10 of leak_rate (the benchmark's grid)
    expected = [0.6] if time_constants is None else [0.06, 0.198, 0.6]
    assert_allclose(np.unique(model.leak_rates_), expected)
    U = (X - model.center_) / model.scale_
    states = reservoir.run_states_numpy(U, model.W_, model.W_in_, model.bias_,
                                        model.leak_rates_)[:, 3:]
    pca = PCA(D, svd_solver="full").fit(states.reshape(-1, 15))
    assert_allclose(model.components_, pca.components_, rtol=1e-6, atol=1e-8)
    assert_allclose(model.explained_variance_, pca.explained_variance_, rtol=1e-8)
    assert_allclose(model.states_mean_, pca.mean_, rtol=1e-10)
    rows = []
    for i in range(n):
        z = pca.transform(states[i])
        r = Ridge(alpha=0.5).fit(z[:-1], z[1:])
        rows.append(np.concatenate([r.intercept_, r.coef_.T.ravel()]))
    F = np.c_[np.array(rows), U.mean(axis=1)]
    assert F.shape == (n, D * (D + 1) + C)
    ref = Ridge(alpha=0.01).fit(F, y)
    assert_allclose(model.predict(X), ref.predict(F), rtol=1e-6, atol=1e-8)


def test_model_space_tells_dynamics_the_mean_state_cannot(rng):
    # AR(1) sequences of coefficient +0.8 or -0.8, scaled to the same marginal variance:
    # equal means and spreads, opposite dynamics
    n, T = 120, 80
    phi = np.repeat([0.8, -0.8], n // 2)
    X = np.zeros((n, T, 1))
    e = rng.randn(n, T) * np.sqrt(1 - 0.64)
    for t in range(1, T):
        X[:, t, 0] = phi * X[:, t - 1, 0] + e[:, t]
    y = np.where(phi > 0, "smooth", "rough")
    kw = dict(n_reservoir=50, input_scaling=0.5, random_state=0)
    ms = ESNClassifier(**kw).fit(X[::2], y[::2])  # the default summary
    assert ms.summary == "model_space"
    assert ms.components_.shape == (20, 50)
    assert ms.score(X[1::2], y[1::2]) >= 0.95
    proba = ms.predict_proba(X[1::2])
    assert_allclose(proba.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    # deterministic for a random_state, and a pickle round trip predicts the same
    again = ESNClassifier(**kw).fit(X[::2], y[::2])
    assert_array_equal(again.decision_function(X[1::2]), ms.decision_function(X[1::2]))
    restored = pickle.loads(pickle.dumps(ms))
    assert_array_equal(restored.predict_proba(X[1::2]), proba)
    # a refit with another summary drops the axes
    assert not hasattr(ms.set_params(summary="mean").fit(X, y), "components_")


def test_model_space_errors_name_the_problem(rng):
    X, y = _oscillations(rng)
    with pytest.raises(ValueError, match=r"n_components=20 must be <= n_reservoir=10"):
        ESNClassifier(10, n_components=20).fit(X, y)
    # by default at most 20 axes, and never more than the units
    assert ESNClassifier(10, random_state=0).fit(X, y).components_.shape == (10, 10)
    assert ESNClassifier(30, random_state=0).fit(X, y).components_.shape == (20, 30)
    with pytest.raises(ValueError, match=r'one step \(2-D X\), use summary="mean"'):
        ESNClassifier(30).fit(X[:, 0], y)
    with pytest.raises(ValueError, match="at least 2 steps after n_warmup=59"):
        ESNClassifier(30, summary="model_space", n_warmup=59).fit(X, y)
    clf = ESNClassifier(30, summary="model_space", random_state=0).fit(X, y)
    with pytest.raises(ValueError, match="got 1 steps"):
        clf.predict(X[:, :1])
    with pytest.raises(ValueError, match="model_space_alpha"):
        ESNClassifier(30, summary="model_space", model_space_alpha=0.0).fit(X, y)


def test_auto_alpha_sequence_regressor_beats_the_mean(rng):
    n, T = 120, 50
    amp = rng.uniform(0.5, 2.0, size=n)
    X = amp[:, None, None] * np.sin(np.arange(T) * 0.3)[None, :, None] + 0.1 * rng.randn(n, T, 1)
    model = ESNSequenceRegressor(40, random_state=0).fit(X[:80], amp[:80])
    assert model.alpha_ in ridge.default_alphas()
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


@pytest.mark.parametrize("alpha", ["auto", 0.3])
def test_readout_in_the_row_space_equals_the_full_problem(rng, alpha):
    # more features than sequences: the readout is solved in the row space of the
    # features; it must equal the full ridge, with the same held-out errors
    X, y = _oscillations(rng, n_per_class=10, n_steps=30)
    clf = ESNClassifier(40, n_components=12, alpha=alpha, random_state=0).fit(X, y)
    Z = clf._features(X)
    assert Z.shape[1] > Z.shape[0]  # 1 + 12 * 13 + 3 features, 30 sequences
    Y = np.where(y[:, None] == clf.classes_[None, :], 1.0, -1.0)
    blocks = clf._fold_blocks(Z, Y, clf._fold_rows(Z.shape[0]))
    G, ZtY = sum(b[0] for b in blocks), sum(b[1] for b in blocks)
    full = ridge.ridge_solve(G, ZtY, clf.alpha_)
    assert_allclose(clf.readout_, full, rtol=1e-6, atol=1e-9)
    if alpha == "auto":
        errors = ridge.ridge_cv_errors(blocks, ridge.default_alphas())
        assert_allclose(clf.alpha_errors_, errors, rtol=1e-6)
    proba = clf.predict_proba(X)
    assert_allclose(proba.sum(axis=1), 1.0, rtol=0, atol=1e-12)
