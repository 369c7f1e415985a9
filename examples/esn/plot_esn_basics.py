"""
=======================================================
ESN basics: forecasting the Mackey-Glass series
=======================================================

An echo state network (ESN) is a fixed random recurrent network, the *reservoir*, driven
by the input, and a linear *readout* fitted by ridge regression on the reservoir states.
:class:`~sktactile.esn.ESNRegressor` with ``horizon=H`` and ``strategy="recursive"``
learns one-step-ahead prediction and forecasts ``H`` steps in open loop, feeding each
prediction back as its next input (the library's default, ``strategy="direct"``, reads
all ``H`` steps out at once instead; see :ref:`esn`).

Here it forecasts the Mackey-Glass delay equation, the classic ESN benchmark, and we look
at the two hyper-parameters that set the reservoir's memory and time scale: the spectral
radius and the leak rate (see :ref:`esn`).
"""

# %%
# The data
# --------
# :func:`~sktactile.datasets.make_mackey_glass` integrates the equation (delay 17, mildly
# chaotic) and returns one sequence of shape ``(n_steps, 1)``. The first 3000 steps are
# for training, the rest for testing. :func:`~sktactile.preprocessing.make_windows` cuts
# each part into windows: a primer of 200 steps, on which the reservoir is driven, and
# the 100 steps that follow, which the model must forecast.
import os

import matplotlib.pyplot as plt
import numpy as np

from sktactile.datasets import make_mackey_glass
from sktactile.esn import ESNRegressor
from sktactile.plotting import plot_forecast
from sktactile.preprocessing import make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
stride = 40 if QUICK else 20
n_reservoir = 100 if QUICK else 200

series = make_mackey_glass(4000, n_discard=500)
train = make_windows(series[None, :3000], n_primer=200, horizon=100, stride=stride)
test = make_windows(series[None, 3000:], n_primer=200, horizon=100, stride=stride)
print(f"training windows {train.X.shape}, test windows {test.X.shape}")

# %%
# Fit and forecast
# ----------------
# ``fit(X, y)`` learns one-step-ahead prediction on each primer followed by its future;
# the first ``n_warmup`` states of each window are discarded, while the reservoir forgets
# its zero initial state. ``predict`` primes on each test primer and rolls out 100 steps.
esn = ESNRegressor(
    n_reservoir, spectral_radius=0.9, leak_rate=0.3, input_scaling=0.5, alpha=1e-7,
    n_warmup=100, horizon=100, strategy="recursive", target="absolute", random_state=0,
)
esn.fit(train.X, train.y)
forecast = esn.predict(test.X)
print(f"R² of the 100-step forecasts on the test windows: {esn.score(test.X, test.y):.4f}")

fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
for ax, i in zip(axes, [0, len(test.X) // 2], strict=True):
    plot_forecast(test.X[i], test.y[i], forecast[i], rate=1.0, ax=ax)
    ax.set_ylabel("x(t)")
axes[-1].set_xlabel("time steps from the end of the primer")
fig.tight_layout()

# %%
# Spectral radius and leak rate
# -----------------------------
# The spectral radius :math:`\rho` scales the recurrent weights: close to 1 the
# reservoir remembers its inputs long, far below 1 it forgets them fast. The leak rate
# :math:`a` sets how far the state moves towards its new value at each step, i.e. the
# reservoir's time scale. We refit the ESN on a grid of both and measure the normalised
# RMSE of the test forecasts (RMSE divided by the signal's standard deviation: 1 is no
# better than predicting the mean). A closed loop can also diverge: errors above 1 are
# drawn at the top of the colour scale.
radii = [0.1, 0.5, 0.9, 1.2]
leaks = [0.1, 0.3, 1.0]
nrmse = np.empty((len(radii), len(leaks)))
for i, rho in enumerate(radii):
    for j, a in enumerate(leaks):
        model = ESNRegressor(
            n_reservoir, spectral_radius=rho, leak_rate=a, input_scaling=0.5, alpha=1e-7,
            n_warmup=100, horizon=100, strategy="recursive", target="absolute",
            random_state=0,
        ).fit(train.X, train.y)
        err = model.predict(test.X) - test.y
        nrmse[i, j] = np.sqrt(np.mean(err**2)) / test.y.std()

fig, ax = plt.subplots(figsize=(5, 4))
shown = np.log10(np.clip(nrmse, 1e-3, 1.0))
im = ax.imshow(shown, cmap="viridis_r", vmin=-3, vmax=0, origin="lower")
ax.set_xticks(range(len(leaks)), [str(a) for a in leaks])
ax.set_yticks(range(len(radii)), [str(r) for r in radii])
ax.set_xlabel("leak rate")
ax.set_ylabel("spectral radius")
for i in range(len(radii)):
    for j in range(len(leaks)):
        text = f"{nrmse[i, j]:.3f}" if nrmse[i, j] < 1 else "> 1"
        ax.text(j, i, text, ha="center", va="center", color="w" if shown[i, j] > -1.5 else "k")
fig.colorbar(im, ax=ax, label="log10 NRMSE of the 100-step forecast")
ax.set_title("Forecast error on the test windows")
fig.tight_layout()
print(np.array2string(nrmse, precision=3))

# %%
# Interpretation
# --------------
# The ESN follows the Mackey-Glass series for the whole 100-step horizon from a primer
# alone: nothing measured enters after the primer. The grid shows the usual picture for
# this benchmark. Without leaky integration (``leak_rate=1``) the reservoir works at the
# time scale of a single step and the closed loop is fragile: with the smaller spectral
# radii the rollout drifts away or diverges. Leaky integration slows the reservoir down to the time
# scale of the signal (its quasi-period is about 50 steps) and a spectral radius near 1
# gives it the memory it needs; the best forecasts are found there. The same two knobs,
# with the input scaling, the ridge penalty and the training noise, are what the paper
# tunes by particle swarm optimisation for tactile signals (see the PSO example).
