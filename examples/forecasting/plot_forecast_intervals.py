"""
====================================================
Forecast intervals, and a slip rule that uses them
====================================================

A robot acts on a forecast only as far as it can trust it. Every forecaster of the
library returns, beside its point forecast, an interval per forecast step and channel
(:meth:`~sktactile.esn.ESNRegressor.predict_interval`), calibrated by conformal
prediction on held-out forecasts made during ``fit``: with ``groups``, by models fitted
without each trial. Here we look at the band of a 3 s tactile forecast, check its
coverage on held-out trials, and give the slip rule the side of the interval that is
closer to slipping (:class:`~sktactile.control.SlipController` with ``risk``).
"""

# %%
# A forecast and its band
# -----------------------
# Simulated water trials (cached after the first run): the first trials train the
# ESN, the last one is held out. ``groups`` (the trial of each window) makes the
# calibration hold out whole trials, as the new trial will be.
import os

import matplotlib.pyplot as plt
import numpy as np

from sktactile.control import SlipController
from sktactile.datasets import OpenPalmSlipSimulation, fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.experiments import run_slip_trial
from sktactile.plotting import plot_slip_trial
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
if QUICK:
    data = fetch_bottle_rotation("water", quick=True)  # 2 trials x 2 rotations
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
channels = TekscanSectioner(data.layout).fit_transform(data.tactile)
n_train = len(channels) - 1
train = make_windows(channels[:n_train], n_primer=150, horizon=300, stride=10)
test = make_windows(channels[n_train:], n_primer=150, horizon=300, stride=10)
esn = ESNRegressor(50, horizon=300, leak_rate=0.3, random_state=0)
esn.fit(train.X, train.y, groups=train.groups)

intervals = esn.predict_interval(test.X, coverage=[0.8, 0.9])  # (n, 300, 39, 2, 2)
forecast = esn.predict(test.X)
i = len(test.X) // 2
t_primer = np.arange(-150, 0) / 100
t_future = np.arange(1, 301) / 100
fig, axes = plt.subplots(1, 2, figsize=(11, 3.5))
for ax, c, label in ((axes[0], 2, "palm force (N)"), (axes[1], 0, "palm CoP x (mm)")):
    ax.plot(t_primer, test.X[i, :, c], "k", lw=1, label="primer")
    ax.plot(t_future, test.y[i, :, c], "k--", lw=1, label="measured")
    ax.plot(t_future, forecast[i, :, c], "C0", label="forecast")
    for j, (cov, alpha) in enumerate(((0.8, 0.35), (0.9, 0.2))):
        ax.fill_between(t_future, intervals[i, :, c, j, 0], intervals[i, :, c, j, 1],
                        color="C0", alpha=alpha, lw=0, label=f"{cov:.0%} interval")
    ax.set_xlabel("time from the prediction origin (s)")
    ax.set_ylabel(label)
axes[0].legend(fontsize=8)
fig.tight_layout()

# %%
# Coverage on the held-out trial
# ------------------------------
# The fraction of measured values inside their interval, by lead time, over the
# channels that move (sections without contact stay at 0 and have no width). With
# only a few training trials the held-out forecasts come from models fitted on fewer
# trials than the final one, so the bands tend to be a little wide (see the user guide).
moving = np.flatnonzero(channels[:n_train].reshape(-1, 39).std(axis=0) > 1e-9)
inside = ((test.y[..., None] >= intervals[..., 0])
          & (test.y[..., None] <= intervals[..., 1]))[:, :, moving]
deciles = np.array_split(np.arange(300), 10)
for j, cov in enumerate((0.8, 0.9)):
    by_decile = [inside[:, d, :, j].mean() for d in deciles]
    print(f"nominal {cov:.1f}: coverage by lead-time decile",
          " ".join(f"{v:.2f}" for v in by_decile))

# %%
# The slip rule on the interval
# -----------------------------
# :func:`~sktactile.control.slip_rule` fires when the palm force falls under 1 N or its
# CoP comes within 5 mm of the palm's edge. Given an interval it reads the side closer
# to slipping: the lower force bound, and the point of the CoP box nearest the edge.
# With ``risk=0.05`` the controller uses the 90 % interval, each of whose bounds is
# crossed about 5 % of the time: it closes when slipping within the horizon is at least
# that likely, not only when the forecast itself slips. An open-palm trial in MuJoCo
# (:class:`~sktactile.datasets.OpenPalmSlipSimulation`), with a forecaster of the palm's
# 3 channels fitted on a few recordings.
sectioner = TekscanSectioner().fit(np.zeros((1, 1050)))
recordings = []
for k in range(4 if QUICK else 10):
    sim = OpenPalmSlipSimulation("water", first_direction=("thumb", "ring")[k % 2])
    frames = [sim.reset(seed=k)]
    while not sim.done:
        frame = sim.step()
        if sim.slipped:
            break
        frames.append(frame)
    recordings.append(sectioner.transform(np.asarray(frames))[:, :3])
windows = make_windows(recordings, n_primer=100, horizon=5, stride=5)
palm_esn = ESNRegressor(200, spectral_radius=0.9, input_scaling=0.5, leak_rate=0.3,
                        alpha=10.0, noise=0.01, n_warmup=50, horizon=5, random_state=0)
palm_esn.fit(windows.X, windows.y, groups=windows.groups)

fig, axes = plt.subplots(2, 2, figsize=(11, 5), sharex=True)
for col, (name, controller) in enumerate([
    ("50 ms forecast", SlipController(palm_esn, horizon=5)),
    ("50 ms interval, risk 0.05", SlipController(palm_esn, horizon=5, risk=0.05)),
]):
    record = run_slip_trial(controller, seed=1000, return_trace=True)
    plot_slip_trial(record, axes=axes[:, col])
    close = "never" if record["close_time_s"] is None else f"{record['close_time_s']:.2f} s"
    axes[0, col].set_title(f"{name}: close {close}, {record['outcome'].replace('_', ' ')}")
    print(f"{name:<27} close command {close}: {record['outcome']}")
fig.tight_layout()

# %%
# Interpretation
# --------------
# The band widens with the lead time, as the held-out errors do, and holds about its
# nominal share of the measured values on a trial the model never saw. The interval
# rule closes no later than the point rule (the lower bound is below the forecast), and
# earlier wherever the forecast is uncertain near a threshold: the price is early
# closings when it was not needed. ``benchmarks/bench_intervals.py --slip`` counts late,
# on-time and early closings of both rules on the same trials at 10, 30 and 50 ms.
plt.show()
