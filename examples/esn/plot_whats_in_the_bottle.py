"""
=========================
What is in the bottle?
=========================

The hand rotates a bottle, and what moves inside it (water, slurry, rice or gummies)
pushes on the skin and makes a sound. Here an :class:`~sktactile.esn.ESNClassifier`
tells the four contents apart from 3 s of touch, from 3 s of sound, and from both,
on trials it has not seen (see :ref:`sequence_estimators`).
"""

# %%
# Windows of touch and sound, one label each
# ------------------------------------------
# Every trial of the simulated set is cut into 3 s windows (300 tactile steps at
# 100 Hz) every 0.5 s; each window keeps the 39 sectioner channels and the audio
# recorded over the same 3 s. The first half of the trials of each content fits, the
# second half tests: no window of a test trial is seen in training.
import os

import matplotlib.pyplot as plt
import numpy as np
from sklearn.metrics import ConfusionMatrixDisplay, accuracy_score
from sklearn.pipeline import make_pipeline

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNClassifier
from sktactile.preprocessing import Differencer, MelSpectrogram, TekscanSectioner

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
CONTENTS = ("water", "slurry", "rice", "gummies")
LENGTH, STRIDE = 300, 50

split = {"train": ([], [], [], []), "test": ([], [], [], [])}
for material in CONTENTS:
    if QUICK:
        data = fetch_bottle_rotation(material, quick=True)  # 2 trials x 2 rotations
    else:
        data = fetch_bottle_rotation(material, n_trials=4, n_rotations=10)
    channels = TekscanSectioner(data.layout).fit_transform(data.tactile)
    per_step = int(data.audio_rate // data.tactile_rate)  # audio samples per tactile step
    n_trials = len(channels)
    for k in range(n_trials):
        touch, sound, labels, trial = split["train" if k < n_trials // 2 else "test"]
        for s in range(0, channels.shape[1] - LENGTH + 1, STRIDE):
            touch.append(channels[k, s : s + LENGTH])
            sound.append(data.audio[k][s * per_step : (s + LENGTH) * per_step])
            labels.append(material)
            trial.append(k)
(touch_tr, sound_tr, y_tr, trial_tr), (touch_te, sound_te, y_te, _) = (
    tuple(np.asarray(a) for a in split[name]) for name in ("train", "test")
)
print(f"touch {touch_tr.shape}, sound {sound_tr.shape}; {len(y_te)} test windows")

# %%
# Touch: what changes, not the level
# ----------------------------------
# Each trial grasps the bottle a little differently, so the level of the forces and
# centres of pressure differs from trial to trial more than from content to content.
# A :class:`~sktactile.preprocessing.Differencer` keeps how the channels move; the ESN
# summarises the changes (by default its reservoir model space: the coefficients of a
# small linear model of how each window's states evolve) and a ridge readout
# classifies. The settings are those the grid search of
# ``benchmarks/bench_classification.py`` chose on the training trials (folds by trial):
# three groups of units with their own time constant (leaking at 1, 1/3 and 1/10 of
# ``leak_rate``) and a stronger ridge on each window's state model. Given each window's
# trial, the readout's ``alpha`` is chosen holding out a whole trial, not windows that
# overlap the ones it fits.
settings = dict(leak_rate=0.3, input_scaling=0.1, time_constants=(1.0, 0.33, 0.1),
                model_space_alpha=30.0, random_state=0)
touch_model = make_pipeline(Differencer(), ESNClassifier(200, **settings))
touch_model.fit(touch_tr, y_tr, esnclassifier__groups=trial_tr)
p_touch = touch_model.predict_proba(touch_te)
print(f"touch: accuracy {accuracy_score(y_te, touch_model.predict(touch_te)):.3f}")

# the same ESN without the differencing step reads the levels of the training trials
raw = ESNClassifier(200, **settings).fit(touch_tr, y_tr, groups=trial_tr)
print(f"touch without the Differencer: accuracy {raw.score(touch_te, y_te):.3f}")

# %%
# Sound: Mel frames
# -----------------
# The audio pipeline turns each 3 s clip into 32 Mel bands of 0.1 s windows (50 %
# overlap: 59 frames) and classifies the sequence of frames.
sound_model = make_pipeline(
    MelSpectrogram(sample_rate=data.audio_rate, window_length=0.1, overlap=0.5, n_mels=32),
    ESNClassifier(200, random_state=0),
)
sound_model.fit(sound_tr, y_tr)
p_sound = sound_model.predict_proba(sound_te)
print(f"sound: accuracy {accuracy_score(y_te, sound_model.predict(sound_te)):.3f}")

# %%
# Both, and where the errors are
# ------------------------------
# The two classifiers' probabilities (each sums to one over the four contents) are
# averaged. The confusion matrices show which contents are mistaken for which.
classes = touch_model.classes_
assert np.array_equal(classes, sound_model.classes_)
both = classes[np.argmax(p_touch + p_sound, axis=1)]
print(f"touch + sound: accuracy {accuracy_score(y_te, both):.3f}")

fig, axes = plt.subplots(1, 3, figsize=(12, 4), constrained_layout=True)
for ax, (title, pred) in zip(axes, [
    ("touch", classes[p_touch.argmax(axis=1)]),
    ("sound", classes[p_sound.argmax(axis=1)]),
    ("touch + sound", both),
], strict=True):
    ConfusionMatrixDisplay.from_predictions(y_te, pred, labels=list(CONTENTS), ax=ax,
                                            colorbar=False)
    ax.set_title(f"{title}: {accuracy_score(y_te, pred):.2f}")
plt.show()

# %%
# Interpretation
# --------------
# On the full set (4 trials x 10 rotations per content, 440 test windows) the touch
# pipeline tells the contents apart on unseen trials with 1.000 accuracy; without the
# differencing step the same ESN reaches 0.76, because it learns the levels of the
# training trials' grasps. Sound alone is perfect here (1.000): the simulated contents
# sound very different (sloshing water and slurry, rattling rice, bumping gummies), and
# the combination is too (1.000). In the quick build of this page (2 trials per
# content: one to fit, one to test, 28 windows) touch with the differencing step still
# reaches 1.000 and the raw levels fall to 0.57: one training trial per content shows
# the classifier a single grasp (and with one trial, ``alpha`` is held out by windows).
# ``benchmarks/bench_classification.py`` compares these pipelines with MiniRocket and a
# logistic regression on the same windows.
