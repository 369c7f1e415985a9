"""
====================================================
Forecasting tactile signals 3 s ahead in a Pipeline
====================================================

The paper's central task: prime an ESN on 1.5 s (150 frames) of tactile signals and
forecast the next 3 s (300 frames) in open loop. Here the whole chain is one
scikit-learn :class:`~sklearn.pipeline.Pipeline`: raw Tekscan counts go in,
:class:`~sktactile.preprocessing.TekscanSectioner` turns them into the 39 CoP and force
channels, and :class:`~sktactile.esn.ESNRegressor` forecasts those channels. We compare it
with two baselines that need no training and plot the error as a function of the lead
time, as the paper's Figs. 6-8 do.
"""

# %%
# Data and windows
# ----------------
# Simulated water trials (:func:`~sktactile.datasets.fetch_bottle_rotation`: generated
# once, then cached). Half of the trials train, the other half test: windows cut from one
# trial overlap, so the split is by trial. For every window, the primer holds raw counts
# (the pipeline's input) and the future holds the 39 channels (the forecast's target).
import os

import matplotlib.pyplot as plt
import numpy as np
from sklearn.pipeline import Pipeline

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.experiments import LinearExtrapolationForecaster
from sktactile.metrics import cop_error, error_by_horizon, force_error
from sktactile.plotting import plot_error_by_horizon, plot_forecast
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
if QUICK:
    data = fetch_bottle_rotation("water", quick=True)  # 2 trials x 2 rotations
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)

channels = TekscanSectioner(data.layout).fit_transform(data.tactile)
raw = make_windows(data.tactile, n_primer=150, horizon=300, stride=10)
sec = make_windows(channels, n_primer=150, horizon=300, stride=10)
train = raw.trial < len(data.tactile) // 2
test = ~train
X_train, y_train = raw.X[train], sec.y[train]
X_test, y_test = raw.X[test], sec.y[test]
print(f"raw primers {X_train.shape} -> futures {y_train.shape}; {test.sum()} test windows")

# %%
# The pipeline
# ------------
# ``fit`` sections the primers, then the ESN's direct readout (the default strategy)
# learns to map the reservoir state at the end of each primer, and its last frames, to the
# change over all 300 future steps at once; the ridge strength is chosen by held-out error
# (``alpha="auto"``, see ``esn.alpha_``). ``predict`` sections new primers and reads the
# 300 steps out. The reservoir settings are hand-picked (a slow reservoir, leak rate 0.1,
# and small inputs); the PSO example shows how to search them.
pipe = Pipeline([
    ("sectioner", TekscanSectioner(data.layout)),
    ("esn", ESNRegressor(200, spectral_radius=0.9, leak_rate=0.1, input_scaling=0.05,
                         horizon=300, random_state=0)),
])
pipe.fit(X_train, y_train)
forecast = pipe.predict(X_test)
print("forecast:", forecast.shape)

# %%
# Baselines
# ---------
# Holding the last measured frame, and the paper's "linear predictor (10 ms)": the line
# through the last two frames of the primer, extrapolated
# (:class:`~sktactile.experiments.LinearExtrapolationForecaster`). Both see the same
# sectioned primers.
primers = sec.X[test]
baselines = {
    "hold last frame": np.repeat(primers[:, -1:], 300, axis=1),
    "linear (10 ms)": LinearExtrapolationForecaster(1, horizon=300).fit(primers).predict(
        primers),
}
rows = {"ESN": forecast, **baselines}
print(f"{'palm, mean over 3 s':<22}{'CoP error (mm)':>16}{'force error (N)':>17}")
for name, pred in rows.items():
    print(f"{name:<22}{cop_error(y_test, pred, sections='palm'):>16.2f}"
          f"{force_error(y_test, pred, sections='palm'):>17.2f}")

# %%
# One forecast
# ------------
# The palm's CoP across the palm and its force for one test window: grey the primer,
# black what really followed, red the ESN's 3 s forecast made at time 0.
names = pipe.named_steps["sectioner"].get_feature_names_out()
i = len(primers) // 2
fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
for ax, channel in zip(axes, ["palm_cop_x", "palm_force"], strict=True):
    plot_forecast(primers[i], y_test[i], forecast[i], channel=channel, feature_names=names,
                  baselines={"hold last frame": baselines["hold last frame"][i]}, ax=ax)
axes[0].set_xlabel("")
fig.tight_layout()

# %%
# Error by horizon
# ----------------
# :func:`~sktactile.metrics.error_by_horizon` gives, for every lead time, the mean and
# standard deviation over the test windows of the palm's CoP error (mm) and force error
# (N); :func:`~sktactile.plotting.plot_error_by_horizon` draws them as a line and a band.
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for ax, kind, unit in zip(axes, ["cop", "force"], ["CoP error (mm)", "force error (N)"],
                          strict=True):
    curves = {
        name: error_by_horizon(y_test, pred, kind=kind, sections="palm", rate=100)
        for name, pred in rows.items()
    }
    plot_error_by_horizon(curves, ax=ax, ylabel=f"palm {unit}")
    # the linear extrapolation runs away: keep the scale of the other two
    top = max((c.mean + c.std).max() for name, c in curves.items() if "linear" not in name)
    ax.set_ylim(0, 1.5 * top)
axes[0].set_title("the linear extrapolation leaves the plot", fontsize="small")
fig.tight_layout()

esn_cop = cop_error(y_test, forecast, sections="palm")
hold_cop = cop_error(y_test, baselines["hold last frame"], sections="palm")
print(f"over 3 s the ESN's palm CoP error is {hold_cop / esn_cop:.1f} times lower than "
      "holding the last frame")

# %%
# Interpretation
# --------------
# Extrapolating a line is good for a few frames and then runs away: after 3 s it is far
# off, the paper's Table III makes the same point. Holding the last frame stays bounded
# but cannot follow the rotation: its error grows as the content slides to the other end
# of the bottle. The ESN, which has learnt the rotation's dynamics, follows the shape of
# the CoP's swing over the whole horizon from the primer alone, if not always its full
# amplitude, and its mean CoP error over the 3 s is the lowest of the three. The force on
# the palm changes less and is harder to beat: with the quick set (one training trial of
# two rotations, the CI setting) the ESN's force forecast is no better than holding the
# last frame; with two training trials of three rotations (run the example without
# ``SKTACTILE_QUICK``) it beats it too. Everything, sectioning included, is one
# estimator, so the same pipeline goes into ``cross_val_score`` or
# :class:`~sktactile.model_selection.PSOSearchCV`.
