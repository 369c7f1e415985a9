"""
==========================================
A water model learns rice, trial by trial
==========================================

A model that has learnt to forecast the touch of a bottle of water meets a bottle of
rice. Rather than being refitted from scratch, it goes on learning:
:meth:`~sktactile.esn.ESNRegressor.partial_fit` adds each new trial to the readout's
sums and solves the readout again, and a learning stream
(``stream(learning_period=...)``) does the same frame by frame, as a robot would (see
:ref:`online`). Each rice trial is forecast before the model learns it, so every error
below is on data the model has not seen.
"""

# %%
# Water to fit, rice to meet
# --------------------------
# The main job's model (30 units, 1.5 s primer, 3 s forecast of the 39 sectioner
# channels), fitted on water by ``partial_fit``: its first call fits as ``fit`` does and
# keeps the readout's sums for the calls to come.
import os

import matplotlib.pyplot as plt
import numpy as np

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.metrics import cop_error
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
size = dict(quick=True) if QUICK else dict(n_trials=4, n_rotations=3)
sectioner = TekscanSectioner()
water = sectioner.fit_transform(fetch_bottle_rotation("water", **size).tactile)
rice = sectioner.fit_transform(fetch_bottle_rotation("rice", **size).tactile)


def windows(trials):
    return make_windows(trials, n_primer=150, horizon=300, stride=10)


def palm_error(model, trial):
    w = windows(rice[trial : trial + 1])
    return float(cop_error(w.y, model.predict(w.X), sections="palm"))


train = windows(water)
static = ESNRegressor(30, horizon=300, random_state=0).partial_fit(train.X, train.y,
                                                                   train.groups)
learning = ESNRegressor(30, horizon=300, random_state=0).partial_fit(train.X, train.y,
                                                                     train.groups)
print(f"readout sums kept for the next calls: {learning.online_nbytes_ / 1e6:.1f} MB "
      f"(the model itself: {learning.nbytes_ / 1e6:.2f} MB)")

# %%
# Trial by trial
# --------------
# Each rice trial is first forecast (its palm centre-of-pressure error, mm), then
# learnt. Beside it: the water model that never learns, and a model fitted from scratch
# on the rice trials seen so far.
errors = {"water model, static": [], "water model + partial_fit": [],
          "rice trials seen so far, from scratch": []}
for k in range(len(rice)):
    errors["water model, static"].append(palm_error(static, k))
    errors["water model + partial_fit"].append(palm_error(learning, k))
    if k:
        seen = windows(rice[:k])
        scratch = ESNRegressor(30, horizon=300, random_state=0).fit(seen.X, seen.y)
        errors["rice trials seen so far, from scratch"].append(palm_error(scratch, k))
    else:
        errors["rice trials seen so far, from scratch"].append(np.nan)
    w = windows(rice[k : k + 1])
    # the trial is a group of its own: with it, the held-out sums choose alpha again
    learning.partial_fit(w.X, w.y, groups=np.full(len(w.X), f"rice {k}"))
for name, e in errors.items():
    print(f"{name:<40}", "  ".join(f"{v:5.2f}" for v in e))

fig, ax = plt.subplots(figsize=(6, 3.5))
for name, e in errors.items():
    ax.plot(np.arange(len(e)), e, "o-", label=name)
ax.set_xlabel("rice trial (forecast before it is learnt)")
ax.set_ylabel("palm CoP error (mm)")
ax.set_xticks(np.arange(len(rice)))
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# Learning in the stream
# ----------------------
# On the robot the frames come one at a time. A learning stream adds each window whose
# 3 s future has now been measured to the readout's sums (a tenth of a millisecond)
# and solves the readout every ``learning_period`` windows (tens of milliseconds:
# choose the period so that the cost per frame stays within the budget). It learns on
# its own copy of the estimator, ``stream.estimator_``. (Outside a stream,
# ``partial_fit`` of one window is a Woodbury update: under a millisecond for this model
# fitted with ``readout_rank=None``.)
stream = static.stream(learning_period=50, n_warmup=150)
for frame in rice[0]:
    stream.update(frame)
print(f"windows learnt from rice trial 0: {stream.n_learnt}")
for k in range(1, len(rice)):
    print(f"rice trial {k}: static {palm_error(static, k):.2f} mm, after the stream "
          f"learnt trial 0: {palm_error(stream.estimator_, k):.2f} mm")

# %%
# Interpretation
# --------------
# The water model's error on rice stays where it started; given the rice trials one by
# one it falls well below it, and below a model fitted on the same rice trials alone:
# the water trials teach what a rotating bottle does, the rice trials what rice does to
# it. The learning stream gets there from the frames of one trial, without a refit.
# ``benchmarks/bench_online.py`` measures the same over five draws of the reservoir, and
# the cost of each step.
plt.show()
