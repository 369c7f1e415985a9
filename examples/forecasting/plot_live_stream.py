"""
=====================================================
From a saved model to a live stream, frame by frame
=====================================================

The way from a fitted model to the loop beside a robot: fit the README's pipeline
(raw taxels -> :class:`~sktactile.preprocessing.TekscanSectioner` ->
:class:`~sktactile.esn.ESNRegressor`), save it with skops
(:func:`~sktactile.io.save_model`: a file that runs no code when loaded), load it as a
fresh process would, and stream a held-out trial's raw frames one at a time through
its ``stream()``: each frame goes through the sectioner's one-frame form, then the ESN's
update, which returns the 3 s forecast and its interval. We check the stream against
``predict``, time each frame, and plot the forecasts made at a few instants against
what the palm then measured. The same stream runs on a Lab Streaming Layer input with
``python -m sktactile serve model.skops --input NAME`` (see the real-time page).
"""

# %%
# Fit and save
# ------------
import os
import tempfile
import time

import matplotlib.pyplot as plt
import numpy as np

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.io import load_model, save_model
from sktactile.pipeline import make_pipeline
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
if QUICK:
    data = fetch_bottle_rotation("water", quick=True)  # 2 trials x 2 rotations
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
n_train = len(data.tactile) - 1  # the last trial is held out
w = make_windows(data.tactile[:n_train], n_primer=150, horizon=300, stride=10)
futures = TekscanSectioner().fit_transform(w.y)
# (the docs' quick build has one training trial, whose overlapping windows cannot hold
# out blocks apart from each other: there a fixed ridge strength instead of "auto")
alpha = 1.0 if QUICK else "auto"
model = make_pipeline(TekscanSectioner(),
                      ESNRegressor(30, horizon=300, alpha=alpha, random_state=0))
model.fit(w.X, futures, esnregressor__groups=w.groups)

folder = tempfile.mkdtemp()
path = save_model(model, os.path.join(folder, "model.skops"))
print(f"saved {os.path.getsize(path) / 1e6:.2f} MB to {os.path.basename(path)}")

# %%
# Load and stream
# ---------------
# ``load_model`` trusts the library's own types (``sktactile.io.trusted_types()``) and
# refuses any other; a model saved by another sktactile version would warn. The
# stream's kernels are loaded at ``stream()``, so the first frame costs what the others
# do.
loaded = load_model(path)
stream = loaded.stream(coverage=0.9)
frames = data.tactile[n_train]  # raw counts, (n_frames, 1050) uint8
palm = TekscanSectioner().fit_transform(frames)[:, :3]  # what the palm measures
instants = [200, 400, 600] if not QUICK else [160, 250, 340]
snapshots, seconds = {}, []
for t, frame in enumerate(frames[: max(instants) + 1]):
    start = time.perf_counter()
    forecast, interval = stream.update(frame, return_interval=True)
    seconds.append(time.perf_counter() - start)
    if t in instants:
        snapshots[t] = forecast[:, :3].copy(), interval[:, :3].copy()
ms = 1e3 * np.array(seconds[10:])
print(f"per frame, raw taxels to the 300-step forecast and its interval: median "
      f"{np.median(ms):.3f} ms, 99th percentile {np.percentile(ms, 99):.3f} ms")

# the stream after 150 frames forecasts what predict does on those 150 frames
last = instants[-1]
check = loaded.predict(frames[None, last - 149 : last + 1])[0, :, :3]
print(f"stream vs predict after frame {last}: largest difference "
      f"{np.abs(snapshots[last][0] - check).max():.1e}")

# %%
# What the stream said, and what came
# -----------------------------------
fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
time_s = np.arange(len(frames)) / data.tactile_rate
for ax, k, label in zip(axes, (0, 2), ("palm CoP x (mm)", "palm force (N)"), strict=True):
    ax.plot(time_s, palm[:, k], color="0.3", lw=1, label="measured")
    for t, (fc, iv) in snapshots.items():
        steps = time_s[t + 1 : t + 301][: len(fc)]
        ax.plot(steps, fc[: len(steps), k], lw=1.5, label=f"forecast at {time_s[t]:.1f} s")
        ax.fill_between(steps, iv[: len(steps), k, 0], iv[: len(steps), k, 1], alpha=0.2)
    ax.set_ylabel(label)
axes[0].legend(loc="upper right", fontsize=7)
axes[1].set_xlabel("time (s)")
fig.suptitle("The stream of a loaded model: 3 s forecasts with 90 % intervals")
fig.tight_layout()

# %%
# Interpretation
# --------------
# The loaded model streams what the fitted one predicts (to round-off), from the raw
# taxels, at a few hundredths of a millisecond a frame: the sectioner's one-frame form
# costs about a tenth of the ESN's update (``benchmarks/bench_stream.py`` prints the
# whole path's percentiles, the first update after loading included). Each forecast
# starts where the measurement is and carries its interval, which widens with the lead
# time as the held-out errors do; the forecasts made after a primer's worth of frames
# follow the palm's next 3 s, those made earlier (before frame 150) come from a reservoir
# that has not seen a primer yet.
plt.show()
