"""Quality of the simulated data: contents told apart by touch, by sound, by dynamics alone;
the forecasting task learnable but not trivial.

The unmarked tests use short sets (4 trials x 1 rotation per material for the classifiers,
the quick water set of 2 trials x 2 rotations for the ESN); the slow one 4 trials x 4
rotations (``-m slow``).
"""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from scipy.signal import welch  # noqa: E402
from sklearn.linear_model import LogisticRegression  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402
from sklearn.preprocessing import StandardScaler  # noqa: E402

from sktactile.datasets import MATERIALS, make_bottle_rotation  # noqa: E402
from sktactile.preprocessing import TekscanSectioner  # noqa: E402

ROT = 300  # frames per rotation (3 s at 100 Hz)


def _features(data):
    """Per-rotation touch summary, sound band energies, standardised palm shapes."""
    ch = TekscanSectioner().fit_transform(data.tactile)
    spr = data.audio_rate * ROT // data.tactile_rate
    touch, sound, shape, trial = [], [], [], []
    edges = np.geomspace(50, 8000, 13)
    for i in range(ch.shape[0]):
        for r in range(ch.shape[1] // ROT):
            w = ch[i, r * ROT:(r + 1) * ROT]
            palm = w[:, :3]
            fingers = w[:, 5::3].sum(1, keepdims=True)
            sig = np.hstack([palm, fingers])
            spectrum = np.abs(np.fft.rfft(sig - sig.mean(0), axis=0))[1:5]  # harmonics 1-4
            touch.append(np.concatenate([sig.mean(0), sig.std(0), sig.min(0), sig.max(0),
                                         np.log(spectrum.ravel() + 1e-9)]))
            z = (palm - palm.mean(0)) / (palm.std(0) + 1e-9)  # only the shape is left
            shape.append(z[::10].ravel())
            f, p = welch(data.audio[i, r * spr:(r + 1) * spr], fs=data.audio_rate,
                         nperseg=1024)
            sound.append(np.log([p[(f >= lo) & (f < hi)].mean() + 1e-20
                                 for lo, hi in zip(edges[:-1], edges[1:], strict=True)]))
            trial.append(i)
    return {"touch": np.array(touch), "sound": np.array(sound), "shape": np.array(shape),
            "trial": np.array(trial)}


def _accuracy(feats, kind):
    """Leave-one-trial-out accuracy of a logistic regression (train and test trials differ)."""
    X = np.vstack([feats[m][kind] for m in MATERIALS])
    y = np.concatenate([[j] * len(feats[m]["trial"]) for j, m in enumerate(MATERIALS)])
    groups = np.concatenate([feats[m]["trial"] for m in MATERIALS])
    correct = 0
    for g in np.unique(groups):
        clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
        clf.fit(X[groups != g], y[groups != g])
        correct += (clf.predict(X[groups == g]) == y[groups == g]).sum()
    return correct / len(y)


def _generate(n_trials, n_rotations):
    return {m: make_bottle_rotation(m, n_trials=n_trials, n_rotations=n_rotations,
                                    random_state=7, n_jobs=2) for m in MATERIALS}


@pytest.fixture(scope="module")
def quick_features():
    # 4 re-grasps x 1 rotation: each test trial is classified by a model trained on 3 others
    return {m: _features(d) for m, d in _generate(4, 1).items()}


@pytest.mark.parametrize("kind, threshold", [("touch", 0.9), ("sound", 0.9), ("shape", 0.8)])
def test_contents_told_apart(quick_features, kind, threshold):
    acc = _accuracy(quick_features, kind)
    assert acc >= threshold, f"{kind}: {acc:.2f}"


def test_heavier_content_more_palm_force(quick_features):
    mean_force = {m: f["touch"][:, 2].mean() for m, f in quick_features.items()}
    # slurry 750 g and water 700 g press the palm more than rice 500 g and gummies 450 g
    assert min(mean_force["water"], mean_force["slurry"]) > max(mean_force["rice"],
                                                                mean_force["gummies"]) - 0.5


def _windows(ch, n_primer=150, horizon=300, stride=10):
    starts = range(0, ch.shape[0] - n_primer - horizon + 1, stride)
    w = np.stack([ch[s:s + n_primer + horizon] for s in starts])
    return w[:, :n_primer], w[:, n_primer:]


def test_esn_beats_repeat_last():
    esn = pytest.importorskip("sktactile.esn", reason="sktactile.esn is not available yet")
    # the quick set's water: train on trial 0, test on trial 1
    data = make_bottle_rotation("water", n_trials=2, n_rotations=2, random_state=7, n_jobs=2)
    ch = TekscanSectioner().fit_transform(data.tactile)[..., :3]  # palm cop_x, cop_y, force
    X_train, y_train = _windows(ch[0])
    X_test, y_test = _windows(ch[1])
    model = esn.ESNRegressor(n_reservoir=30, spectral_radius=0.5, leak_rate=1.0, alpha=1.0,
                             horizon=300, random_state=0).fit(X_train, y_train)
    pred = model.predict(X_test)
    scale = ch[0].std(0)
    err_esn = np.mean(((pred - y_test) / scale) ** 2)
    err_last = np.mean(((X_test[:, -1:, :] - y_test) / scale) ** 2)
    # learnable: clearly better than holding the last value over the 3 s horizon
    assert err_esn < 0.85 * err_last, (err_esn, err_last)


@pytest.mark.slow
def test_contents_told_apart_paper_trials():
    feats = {m: _features(d) for m, d in _generate(4, 4).items()}
    assert _accuracy(feats, "touch") >= 0.9
    assert _accuracy(feats, "sound") >= 0.9
    assert _accuracy(feats, "shape") >= 0.8
