"""Differencer: changes along time, per sequence."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from sklearn.pipeline import make_pipeline

from sktactile.esn import ESNClassifier
from sktactile.preprocessing import Differencer


@pytest.mark.parametrize("lag", [1, 3])
def test_differences_against_numpy(rng, lag):
    X = rng.randn(4, 20, 3)
    out = Differencer(lag=lag).fit_transform(X)
    assert out.shape == X.shape
    assert_array_equal(out[:, :lag], 0.0)
    assert_array_equal(out[:, lag:], X[:, lag:] - X[:, :-lag])
    # a 2-D X is one sequence; each sequence of a batch is differenced on its own
    assert_array_equal(Differencer(lag=lag).fit(X[0]).transform(X[1]), out[1])


def test_lag_longer_than_the_sequence_gives_zeros(rng):
    assert_array_equal(Differencer(lag=5).fit_transform(rng.randn(2, 5, 2)), 0.0)


def test_feature_names_and_errors(rng):
    d = Differencer().fit(rng.randn(10, 2))
    assert d.get_feature_names_out().tolist() == ["diff_x0", "diff_x1"]
    with pytest.raises(ValueError, match="X has 3 features, but Differencer is expecting 2"):
        d.transform(rng.randn(10, 3))
    with pytest.raises(ValueError, match="got 4 dimensions"):
        d.transform(rng.randn(1, 2, 3, 2))


def _levels_and_rhythms(rng, n_per_class=30, n_steps=120):
    """Two rhythms of small amplitude, each sequence on a random, large level."""
    t = np.arange(n_steps)
    X, y = [], []
    for label, period in enumerate((9.0, 13.0)):
        for _ in range(n_per_class):
            phase = rng.uniform(0, 2 * np.pi)
            wave = 0.3 * np.sin(2 * np.pi * t / period + phase)
            level = rng.normal(0, 10, size=2)
            X.append(np.c_[wave, 0.5 * wave] + level + 0.02 * rng.randn(n_steps, 2))
            y.append(label)
    return np.asarray(X), np.asarray(y)


def test_differences_let_a_classifier_ignore_the_level(rng):
    Xtr, ytr = _levels_and_rhythms(rng)
    Xte, yte = _levels_and_rhythms(rng)
    raw = ESNClassifier(50, random_state=0).fit(Xtr, ytr).score(Xte, yte)
    diff = make_pipeline(Differencer(), ESNClassifier(50, random_state=0))
    score = diff.fit(Xtr, ytr).score(Xte, yte)
    assert score >= 0.95
    assert score > raw + 0.2
