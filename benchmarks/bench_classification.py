"""What is in the bottle, and three real multivariate sets: ESNClassifier against MiniRocket.

Run: ``pip install -e ".[benchmark]" && python benchmarks/bench_classification.py``
(``--quick``: the simulated set only at 4 x 4, fewer windows; ``--choose-defaults``: the
training-split study behind ``ESNClassifier``'s defaults, 12 settings on the five sets;
``--seed-spread``: the training-split study behind the grid's time constants and
model-space ridge, the touch set's accuracy over reservoir seeds).

Tasks, each with a train and a test split that share no trial or subject:

1. ``contents``: the four simulated contents (water, slurry, rice, gummies;
   ``fetch_bottle_rotation(material, n_trials=4, n_rotations=10)``), 3 s windows (one
   rotation) every 0.5 s; trials 0-1 fit, 2-3 test. From touch (the 39 sectioner
   channels at 100 Hz), from sound (32 Mel bands of 0.1 s windows, 50 % overlap) and from
   both (the mean of the two classifiers' probabilities).
2. ``basic_motions``: BasicMotions (accelerometer and gyroscope of a watch, 6 channels,
   100 steps, 4 activities), the archive's train/test split (shipped with sktime).
3. ``japanese_vowels``: JapaneseVowels (12 cepstral coefficients, 9 speakers), the
   archive's split; utterances of 7-29 frames are padded to 29 by repeating their last
   frame, the same arrays for every model (shipped with sktime).
4. ``watch``: seglearn's smartwatch IMU (6 channels, 50 Hz, 7 shoulder exercises, 10
   subjects): the first 18 s of each recording at 1/3 of the rate (300 steps); subjects
   1-7 fit, 8-10 test.

Models on the same arrays: ``ESNClassifier`` tuned (200 units, ``alpha="auto"``, behind an
optional ``Differencer``: the differencing step on or off, the ``summary`` (mean state or
reservoir model space), ``leak_rate``, ``input_scaling``, ``time_constants`` (one leak
rate, or three groups leaking at 1, 1/3 and 1/10 of it) and, for the model space, its
ridge ``model_space_alpha`` (1 or 30), picked from the 108 settings of that grid
by ``GridSearchCV`` on the training split,
folds by trial or subject where the set has them, else 3 stratified folds; the ESN's
own held-out choice of ``alpha`` then also holds out whole trials or subjects: the groups
reach its ``fit`` through scikit-learn's metadata routing);
``ESNClassifier(200)`` with its defaults (the model space), one fit; MiniRocket (sktime's ``MiniRocketMultivariate`` + scikit-learn's
``RidgeClassifierCV``, the reference setting of the MiniRocket paper); a logistic
regression on per-channel summary features (mean, std, min, max, first and last value,
slope). Printed: accuracy, fit and predict seconds, and the ESNs' accuracy minus
MiniRocket's and fit time over MiniRocket's.
"""

import argparse
import importlib.resources
import time
import warnings

import numpy as np
import sklearn
from sklearn.linear_model import LogisticRegression, RidgeClassifierCV
from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_score
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from sktactile.esn import ESNClassifier
from sktactile.preprocessing import Differencer

MATERIALS = ("water", "slurry", "rice", "gummies")
# three time-constant groups: units leaking at leak_rate, leak_rate / 3 and leak_rate / 10
TIME_CONSTANTS = (1.0, 0.33, 0.1)


# ----------------------------------------------------------------------------- data
def _cut(trials, length, stride):
    out = []
    for tr in trials:
        for s in range(0, tr.shape[0] - length + 1, stride):
            out.append(tr[s : s + length])
    return out


def load_contents(quick):
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import MelSpectrogram, TekscanSectioner

    n_rot = 4 if quick else 10
    stride = 100 if quick else 50
    touch = {"train": [], "test": []}
    sound = {"train": [], "test": []}
    labels = {"train": [], "test": []}
    trial = {"train": [], "test": []}
    mel = None
    for m in MATERIALS:
        b = fetch_bottle_rotation(m, n_trials=4, n_rotations=n_rot)
        ch = TekscanSectioner().fit_transform(b.tactile)
        spt = int(b.audio_rate // b.tactile_rate)
        mel = mel or MelSpectrogram(sample_rate=b.audio_rate, window_length=0.1, overlap=0.5,
                                    n_mels=32)
        for split, trials in (("train", (0, 1)), ("test", (2, 3))):
            for k in trials:
                t_windows = _cut([ch[k]], 300, stride)
                a_windows = [b.audio[k][i * spt : (i + 300) * spt]
                             for i in range(0, ch.shape[1] - 300 + 1, stride)]
                touch[split] += t_windows
                sound[split] += a_windows
                labels[split] += [m] * len(t_windows)
                trial[split] += [k] * len(t_windows)
    out = {}
    for split in ("train", "test"):
        out[split] = (np.stack(touch[split]), mel.fit_transform(np.stack(sound[split])),
                      np.array(labels[split]), np.array(trial[split]))
    return out


def _to_steps_last(X):
    """sktime's (n, C, T) -> sktactile's (n, T, C)."""
    return np.ascontiguousarray(np.transpose(X, (0, 2, 1)))


def load_basic_motions():
    from sktime.datasets import load_basic_motions

    Xtr, ytr = load_basic_motions(split="train", return_type="numpy3D")
    Xte, yte = load_basic_motions(split="test", return_type="numpy3D")
    return _to_steps_last(Xtr), np.asarray(ytr), _to_steps_last(Xte), np.asarray(yte), None


def load_japanese_vowels():
    from sktime.datasets import load_japanese_vowels

    def padded(split):
        X, y = load_japanese_vowels(split=split, return_type="nested_univ")
        seqs = [np.stack([np.asarray(X.iloc[i, c]) for c in range(X.shape[1])], axis=1)
                for i in range(X.shape[0])]
        return seqs, np.asarray(y)

    tr, ytr = padded("train")
    te, yte = padded("test")
    T = max(s.shape[0] for s in tr + te)

    def pad(seqs):
        return np.stack([np.concatenate([s, np.repeat(s[-1:], T - s.shape[0], axis=0)])
                         for s in seqs])

    return pad(tr), ytr, pad(te), yte, None


def load_watch():
    path = importlib.resources.files("seglearn") / "data/watch_dataset.npy"
    d = np.load(path, allow_pickle=True).item()
    X = np.stack([np.asarray(x, dtype=float)[:900:3] for x in d["X"]])
    y, subject = np.asarray(d["y"]), np.asarray(d["subject"])
    train = subject <= 7
    return X[train], y[train], X[~train], y[~train], subject[train]


# ----------------------------------------------------------------------------- models
def summary_features(X):
    t = np.arange(X.shape[1]) - (X.shape[1] - 1) / 2
    slope = np.einsum("t,ntc->nc", t, X) / np.sum(t**2)
    return np.concatenate([X.mean(1), X.std(1), X.min(1), X.max(1), X[:, 0], X[:, -1], slope],
                          axis=1)


def _folds(groups):
    """The tuned ESN's folds: by trial or subject where the set has them, else 3 stratified."""
    return 3 if groups is None else GroupKFold(n_splits=min(3, np.unique(groups).size))


def esn_model(groups):
    model = Pipeline([("diff", "passthrough"), ("esn", ESNClassifier(200, random_state=0))])
    common = {"diff": ["passthrough", Differencer()], "esn__leak_rate": [0.1, 0.3, 1.0],
              "esn__input_scaling": [0.1, 0.5, 2.0], "esn__time_constants": [None, TIME_CONSTANTS]}
    # the model space's own ridge strength is a grid option of that summary only
    grid = [{**common, "esn__summary": ["mean"]},
            {**common, "esn__summary": ["model_space"], "esn__model_space_alpha": [1.0, 30.0]}]
    return GridSearchCV(model, grid, cv=_folds(groups))


def run_esn(Xtr, ytr, Xte, groups):
    t0 = time.perf_counter()
    with sklearn.config_context(enable_metadata_routing=True):
        # the groups reach the splitter and the ESN's own held-out choice of alpha
        model = esn_model(groups)
        model.estimator.named_steps["esn"].set_fit_request(groups=groups is not None)
        model.fit(Xtr, ytr, **({} if groups is None else {"groups": groups}))
    t1 = time.perf_counter()
    proba = model.predict_proba(Xte)
    pred = model.classes_[proba.argmax(axis=1)]
    best = {k.split("__")[-1]: (type(v).__name__ if hasattr(v, "fit") else v)
            for k, v in model.best_params_.items()}
    return pred, proba, model.classes_, t1 - t0, time.perf_counter() - t1, best


def run_esn_default(Xtr, ytr, Xte):
    t0 = time.perf_counter()
    model = ESNClassifier(200, random_state=0).fit(Xtr, ytr)
    t1 = time.perf_counter()
    pred = model.predict(Xte)
    return pred, t1 - t0, time.perf_counter() - t1


def run_minirocket(Xtr, ytr, Xte):
    from sktime.transformations.panel.rocket import MiniRocketMultivariate

    t0 = time.perf_counter()
    rocket = MiniRocketMultivariate(random_state=0)
    # called step by step: sktime's transformer inside a scikit-learn 1.9 Pipeline fails
    Ftr = rocket.fit_transform(np.transpose(Xtr, (0, 2, 1)))
    scaler = StandardScaler(with_mean=False).fit(Ftr)
    clf = RidgeClassifierCV(alphas=np.logspace(-3, 3, 10)).fit(scaler.transform(Ftr), ytr)
    t1 = time.perf_counter()
    pred = clf.predict(scaler.transform(rocket.transform(np.transpose(Xte, (0, 2, 1)))))
    return pred, t1 - t0, time.perf_counter() - t1


def run_logistic(Xtr, ytr, Xte):
    t0 = time.perf_counter()
    model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000))
    model.fit(summary_features(Xtr), ytr)
    t1 = time.perf_counter()
    pred = model.predict(summary_features(Xte))
    return pred, t1 - t0, time.perf_counter() - t1


def compare(name, Xtr, ytr, Xte, yte, groups, rows):
    esn = run_esn(Xtr, ytr, Xte, groups)
    default = run_esn_default(Xtr, ytr, Xte)
    rocket = run_minirocket(Xtr, ytr, Xte)
    logistic = run_logistic(Xtr, ytr, Xte)
    fits = {"esn": esn[3], "esn_default": default[1], "minirocket": rocket[1],
            "logistic": logistic[1]}
    preds = {"esn": esn[0], "esn_default": default[0], "minirocket": rocket[0],
             "logistic": logistic[0]}
    predict_s = {"esn": esn[4], "esn_default": default[2], "minirocket": rocket[2],
                 "logistic": logistic[2]}
    acc = {k: float(np.mean(p == yte)) for k, p in preds.items()}
    print(f"\n== {name}: {len(Xtr)} train / {len(Xte)} test sequences of {Xtr.shape[1]} steps x "
          f"{Xtr.shape[2]} channels ==")
    labels = {"esn": "ESN tuned", "esn_default": "ESN default", "minirocket": "MiniRocket",
              "logistic": "logistic (sum.)"}
    for k, label in labels.items():
        extra = f"  {esn[5]}" if k == "esn" else ""
        print(f"  {label:<16} acc {acc[k]:.3f}  fit {fits[k]:7.2f} s  predict "
              f"{predict_s[k]:6.2f} s{extra}")
    for k in ("esn", "esn_default"):
        print(f"  {labels[k]} - MiniRocket: {100 * (acc[k] - acc['minirocket']):+.1f} points; "
              f"fit time / MiniRocket's {fits[k] / fits['minirocket']:.2f}")
    rows.append((name, acc, fits))
    return esn


def _training_sets():
    """The training split of each set, ``{name: (X, y, groups)}`` (touch differenced)."""
    data = load_contents(False)
    Ttr, Mtr, ytr, gtr = data["train"]
    sets = {"touch (diff.)": (np.diff(Ttr, axis=1), ytr, gtr), "sound": (Mtr, ytr, gtr)}
    for name, loader in (("basic_motions", load_basic_motions),
                         ("japanese_vowels", load_japanese_vowels), ("watch", load_watch)):
        Xtr, y, _, _, groups = loader()
        sets[name] = (Xtr, y, groups)
    return sets


def _cv_accuracy(model, X, y, groups):
    """Accuracy over the tuned ESN's folds."""
    return cross_val_score(model, X, y, groups=groups, cv=_folds(groups)).mean()


def choose_defaults():
    """The measurement behind ESNClassifier's defaults: training splits only.

    Cross-validated accuracy (the folds of the tuned ESN) of 12 settings (summary x
    input_scaling x leak_rate, 200 units) on the training split of each set (touch
    behind the Differencer); no test data is read.
    """
    sets = _training_sets()
    print(f"  {'summary':<12} {'scaling':>7} {'leak':>5} " + " ".join(f"{n:>15}" for n in sets)
          + f" {'mean':>6}")
    for summary in ("mean", "model_space"):
        for scaling in (1.0, 0.5, 0.1):
            for leak in (1.0, 0.3):
                model = ESNClassifier(200, summary=summary, input_scaling=scaling,
                                      leak_rate=leak, random_state=0)
                accs = [_cv_accuracy(model, *data) for data in sets.values()]
                print(f"  {summary:<12} {scaling:>7} {leak:>5} "
                      + " ".join(f"{a:>15.3f}" for a in accs) + f" {np.mean(accs):>6.3f}",
                      flush=True)


def seed_spread():
    """Training splits only: the touch set's accuracy over reservoir seeds, per setting.

    Cross-validated (folds by trial) accuracy of ``ESNClassifier(200)`` behind the
    differencing step for seeds 0-3: the defaults, with ``leak_rate=0.1`` (the former
    grid's choice), with three time-constant groups, with
    the model space's ridge at 30, and with both; then the mean over seeds 0-2 of the
    defaults and of both on each of the five training splits (is it a better default?).
    No test data is read.
    """
    sets = _training_sets()

    def accuracy(params, X, y, groups, seed):
        return _cv_accuracy(ESNClassifier(200, random_state=seed, **params), X, y, groups)

    settings = {"defaults": {}, "leak_rate 0.1": {"leak_rate": 0.1},
                "time constants": {"time_constants": TIME_CONSTANTS},
                "model-space ridge 30": {"model_space_alpha": 30.0},
                "both": {"time_constants": TIME_CONSTANTS, "model_space_alpha": 30.0}}
    print("  touch (diff.), training split, by seed:")
    for label, params in settings.items():
        accs = [accuracy(params, *sets["touch (diff.)"], seed) for seed in range(4)]
        print(f"  {label:<22} " + " ".join(f"{a:.3f}" for a in accs)
              + f"  mean {np.mean(accs):.3f}", flush=True)
    print("  the five training splits, mean over seeds 0-2:")
    print(f"  {'setting':<22} " + " ".join(f"{n:>15}" for n in sets) + f" {'mean':>6}")
    for label in ("defaults", "both"):
        accs = [np.mean([accuracy(settings[label], *data, seed) for seed in range(3)])
                for data in sets.values()]
        print(f"  {label:<22} " + " ".join(f"{a:>15.3f}" for a in accs)
              + f" {np.mean(accs):>6.3f}", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--choose-defaults", action="store_true",
                        help="only the training-split study behind ESNClassifier's defaults")
    parser.add_argument("--seed-spread", action="store_true",
                        help="only the training-split study of the touch set's spread over "
                             "reservoir seeds (behind the grid's time constants and "
                             "model-space ridge)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=FutureWarning)
    if args.choose_defaults:
        choose_defaults()
        return
    if args.seed_spread:
        seed_spread()
        return
    rows = []
    data = load_contents(args.quick)
    (Ttr, Mtr, ytr, gtr), (Tte, Mte, yte, _) = data["train"], data["test"]
    touch = compare("contents, touch", Ttr, ytr, Tte, yte, gtr, rows)
    sound = compare("contents, sound", Mtr, ytr, Mte, yte, gtr, rows)
    assert np.array_equal(touch[2], sound[2])
    both = touch[2][(touch[1] + sound[1]).argmax(axis=1)]
    print(f"\n== contents, touch + sound (mean of the ESNs' probabilities): acc "
          f"{np.mean(both == yte):.3f} ==")
    if not args.quick:
        for name, loader in (("basic_motions", load_basic_motions),
                             ("japanese_vowels", load_japanese_vowels), ("watch", load_watch)):
            compare(name, *loader(), rows)
    print("\n== summary: accuracy (fit time / MiniRocket's) ==")
    print(f"  {'task':<18} {'ESN tuned':>16} {'ESN default':>16} {'MiniRocket':>11} "
          f"{'logistic':>9}")
    for name, acc, fits in rows:
        cells = [f"{acc[k]:.3f} ({fits[k] / fits['minirocket']:.2f}x)"
                 for k in ("esn", "esn_default")]
        print(f"  {name:<18} {cells[0]:>16} {cells[1]:>16} {acc['minirocket']:>11.3f} "
              f"{acc['logistic']:>9.3f}")


if __name__ == "__main__":
    main()
