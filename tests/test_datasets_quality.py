"""Quality of the simulated data: contents told apart by touch, by sound, by dynamics alone;
the forecasting task learnable but not trivial.

Research evidence on simulated data, so the whole module is in the slow tier (``-m slow``):
short sets (4 trials x 1 rotation per material for the classifiers, 5 water trials x 2
rotations for the ESN) and the paper-sized 4 trials x 4 rotations.
"""

import numpy as np
import pytest

import sktactile.esn as esn

pytest.importorskip("mujoco")
pytestmark = pytest.mark.slow

from scipy.signal import welch  # noqa: E402
from sklearn.linear_model import LogisticRegression  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402
from sklearn.preprocessing import StandardScaler  # noqa: E402

from sktactile.datasets import MATERIALS, make_bottle_rotation  # noqa: E402
from sktactile.metrics import cop_error, force_error  # noqa: E402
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
    print(f"{kind}: leave-one-trial-out accuracy {acc:.2f}")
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


def _skill(estimator, X, y):
    """Scorer: minus the mean of the CoP and force error ratios to repeat-last (1: no skill)."""
    pred = estimator.predict(X)
    last = np.repeat(X[:, -1:], y.shape[1], axis=1)
    return -0.5 * (cop_error(y, pred) / cop_error(y, last)
                   + force_error(y, pred) / force_error(y, last))


@pytest.fixture(scope="module")
def esn_data():
    # water, 5 re-grasps x 2 rotations: trials 0-3 train (and select), trial 4 tests
    data = make_bottle_rotation("water", n_trials=5, n_rotations=2, random_state=7, n_jobs=2)
    ch = TekscanSectioner().fit_transform(data.tactile)[..., :3]  # palm cop_x, cop_y, force
    train = [_windows(ch[i]) for i in range(4)]
    return {"X": np.concatenate([w[0] for w in train]),
            "y": np.concatenate([w[1] for w in train]),
            "groups": np.repeat(np.arange(4), [len(w[0]) for w in train]),
            "test": _windows(ch[4])}


# The fixed default below was chosen by GroupKFold cross-validation over the training trials
# of two *other* data sets (random_state 3 and 11, grid leak_rate 0.02/0.05, input_scaling
# 0.1/0.3, alpha 1/10/100): both chose it. A slow leak (0.02: a memory of ~0.5 s) lets the
# 30 units hold the phase of the 3 s rotation; a small input scaling and a firm ridge keep
# the 300-step open-loop rollout stable. The test trials of this data set play no part.
ESN_DEFAULT = {"n_reservoir": 30, "spectral_radius": 0.9, "leak_rate": 0.02,
               "input_scaling": 0.1, "alpha": 1.0, "noise": 1e-2}


def _check_esn_beats_repeat_last(model, esn_data):
    X_test, y_test = esn_data["test"]
    pred = model.predict(X_test)
    last = np.repeat(X_test[:, -1:], y_test.shape[1], axis=1)
    ratios = (cop_error(y_test, pred) / cop_error(y_test, last),
              force_error(y_test, pred) / force_error(y_test, last))
    print(f"ESN / repeat-last on the held-out trial: CoP {ratios[0]:.2f}, force {ratios[1]:.2f}")
    # learnable: clearly better than holding the last value over the 3 s horizon, in the
    # palm's CoP (mm) and in its force (N), on a trial seen neither in training nor selection
    assert max(ratios) < 0.85, ratios
    return ratios


def test_esn_beats_repeat_last(esn_data):
    model = esn.ESNRegressor(**ESN_DEFAULT, horizon=300, random_state=0)
    _check_esn_beats_repeat_last(model.fit(esn_data["X"], esn_data["y"]), esn_data)


@pytest.mark.slow
def test_esn_selected_on_training_trials_beats_repeat_last(esn_data):
    from sklearn.model_selection import GridSearchCV, GroupKFold

    # the selection itself, on this data set's training trials only (leave one trial out)
    search = GridSearchCV(
        esn.ESNRegressor(n_reservoir=30, spectral_radius=0.9, noise=1e-2, horizon=300,
                         random_state=0),
        {"leak_rate": [0.02, 0.05], "input_scaling": [0.1, 0.3], "alpha": [1.0, 10.0, 100.0]},
        scoring=_skill, cv=GroupKFold(n_splits=4),
    ).fit(esn_data["X"], esn_data["y"], groups=esn_data["groups"])
    print("selected:", search.best_params_, f"cv skill {-search.best_score_:.2f}")
    _check_esn_beats_repeat_last(search.best_estimator_, esn_data)


@pytest.mark.slow
def test_contents_told_apart_paper_trials():
    feats = {m: _features(d) for m, d in _generate(4, 4).items()}
    acc = {kind: _accuracy(feats, kind) for kind in ("touch", "sound", "shape")}
    print("4 trials x 4 rotations:", acc)
    assert acc["touch"] >= 0.9 and acc["sound"] >= 0.9 and acc["shape"] >= 0.8, acc
