"""
=====================================================
Slip anticipation in closed loop
=====================================================

The paper's second experiment (Section III-E, Table IV): a bottle lies on the open palm
while the wrist tilts it a little one way, then far the other way, until it slides off.
A controller reads each 10 ms tactile frame, forecasts the next few frames with a
streaming ESN (:meth:`~sktactile.esn.ESNRegressor.stream`) and closes the fingers as
soon as the measured frame or the forecast crosses the slip rule: the palm's force under
1 N, or its centre of pressure within 5 mm of the palm's edge
(:func:`~sktactile.control.slip_rule`). The fingers take 0.35 s to close, so the
earlier the rule fires, the better the chance to catch the bottle.

The scene is :class:`~sktactile.datasets.OpenPalmSlipSimulation`; the controller is
:class:`~sktactile.control.SlipController`.
"""

# %%
# Training recordings
# -------------------
# A few runs of the wrist program, alternating the side that goes down first. After
# each 10 ms step the simulation returns a raw frame; the sectioner turns it into the
# palm's CoP and force. A recording stops when the bottle has slipped off: the
# controller never needs to forecast an empty palm.
import os

import matplotlib.pyplot as plt
import numpy as np

from sktactile.control import SlipController
from sktactile.datasets import OpenPalmSlipSimulation
from sktactile.esn import ESNRegressor
from sktactile.experiments import run_slip_trial
from sktactile.plotting import plot_slip_trial
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
n_train = 4 if QUICK else 10
sectioner = TekscanSectioner().fit(np.zeros((1, 1050)))
recordings = []
for k in range(n_train):
    sim = OpenPalmSlipSimulation("water", first_direction=("thumb", "ring")[k % 2])
    frames = [sim.reset(seed=k)]
    while not sim.done:
        frame = sim.step()
        if sim.slipped:
            break
        frames.append(frame)
    recordings.append(sectioner.transform(np.asarray(frames))[:, :3])  # palm channels
print("training recordings (frames):", [len(r) for r in recordings])

# %%
# The forecaster
# --------------
# An ESN of the palm's 3 channels, fitted on windows of a 1 s primer followed by the
# next 5 frames (50 ms): the longest horizon the controllers below use. The controllers
# use its forecasts once the stream has seen a primer's 100 frames (``n_primer``).
n_primer = 100
windows = make_windows(recordings, n_primer=n_primer, horizon=5, stride=5)
forecaster = ESNRegressor(
    200, spectral_radius=0.9, input_scaling=0.5, leak_rate=0.3, alpha=10.0, noise=0.01,
    n_warmup=50, horizon=5, random_state=0,
).fit(windows.X, windows.y)

# %%
# One trial, with and without prediction
# --------------------------------------
# A test trial (a seed not used for training) under the controller without prediction
# (the rule on the measured frame only) and under one that also checks the 50 ms
# forecast. Black: measured; red: the lowest value of the forecast at each frame.
seed = 1000
fig, axes = plt.subplots(2, 2, figsize=(11, 5), sharex=True)
records = {}
for col, (name, controller) in enumerate([
    ("no prediction", SlipController()),
    ("50 ms forecast", SlipController(forecaster, horizon=5, n_primer=n_primer)),
]):
    records[name] = run_slip_trial(controller, seed=seed, return_trace=True)
    plot_slip_trial(records[name], axes=axes[:, col])
    axes[0, col].set_title(f"{name}: {records[name]['outcome'].replace('_', ' ')}")
fig.tight_layout()
for name, rec in records.items():
    close = "never" if rec["close_time_s"] is None else f"at {rec['close_time_s']:.2f} s"
    print(f"{name:<15} close command {close}: {rec['outcome']}")

# %%
# Forecast horizons
# -----------------
# The paper compares forecasts of 10, 30 and 50 ms (Table IV). Every controller runs the
# same test trials, starting on either side; each trial ends early (closed while the
# bottle was still stable), on time (closed while it moved, and caught) or late (it
# slipped).
controllers = {"no prediction": SlipController()}
controllers.update(
    {f"{10 * k} ms": SlipController(forecaster, horizon=k, n_primer=n_primer)
     for k in (1, 3, 5)})
seeds = [1001] if QUICK else [1001, 1002, 1003]
print(f"{'controller':<15}{'early':>7}{'on time':>9}{'late':>6}   mean close time (s)")
summary = {}
for name, controller in controllers.items():
    runs = [run_slip_trial(controller, first_direction=side, seed=s)
            for side in ("thumb", "ring") for s in seeds]
    count = {o: sum(r["outcome"] == o for r in runs) for o in ("early", "on_time", "late")}
    closes = [r["close_time_s"] for r in runs if r["close_time_s"] is not None]
    summary[name] = (count, np.mean(closes) if closes else np.nan)
    print(f"{name:<15}{count['early']:>7}{count['on_time']:>9}{count['late']:>6}"
          f"   {summary[name][1]:.3f}")
gain = summary["no prediction"][1] - summary["50 ms"][1]
print(f"the 50 ms forecast moves the close command {1000 * gain:.0f} ms earlier on average; "
      f"the fingers need {1000 * OpenPalmSlipSimulation().close_time_s:.0f} ms to close")

# %%
# Interpretation
# --------------
# The controller is a few lines around a stream: one ``update`` per frame, the rule on
# the measured frame and on the forecast. A forecast ``H`` steps ahead can fire the rule
# at most ``H`` frames earlier than the measured frame would, so what it buys is bounded
# by the horizon: compare the close times in the table with the time the fingers need.
# In the run shown here the palm's force and CoP crossed the rule only once the bottle
# was already sliding fast, a fraction of a second before it left the palm, and 10-50 ms
# of anticipation was too little to close the hand in time: read the printed outcomes
# before trusting any horizon. The paper's Table IV shows fewer late closings
# with longer horizons on the real robot. Here, longer horizons (the ESN can forecast
# much further), an earlier rule (a higher force threshold or a wider edge margin of
# :class:`~sktactile.control.SlipController`) or faster fingers
# (``close_time_s`` of the simulation) are the levers;
# :func:`~sktactile.experiments.slip_anticipation_study` runs the paper's full
# comparison over many trials.
