"""
=====================================================
Choosing a model: a search over model families
=====================================================

Which forecaster suits a data set best, the ESN, a deep ESN, an ensemble of ESNs, NVAR
or the lagged ridge, is a choice to make on held-out data like any hyper-parameter. As scikit-learn's
searches take a list of grids, :class:`~sktactile.model_selection.PSOSearchCV` takes a
list of spaces, one per family (:func:`~sktactile.model_selection.model_family_spaces`):
each family is searched by its own swarm, the ensemble of five default ESNs
(:class:`~sktactile.ensemble.ReservoirEnsembleForecaster`) and the lagged ridge (nothing
to search) are scored once, and ``best_params_["model"]`` is the family that held out
best. We run it on the simulated water trials, look at what each family scored, and
check the chosen model on held-out trials against the strongest simple baselines.
"""

# %%
# Data
# ----
# The 39 sectioner channels of the simulated water trials, windows of a 1.5 s primer and
# a 3 s future. Trials 0-1 train and 2-3 are held out, as in the forecast benchmark; the
# search holds out whole training trials (``GroupKFold``) where there are two or more,
# else time-ordered folds with a gap of the windows' overlap
# (``TimeSeriesSplit(gap=...)``: no held-out window shares a sample with a fitted one).
import os
import time
import warnings

import matplotlib.pyplot as plt
import numpy as np
import sklearn
from sklearn.model_selection import GroupKFold, TimeSeriesSplit

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.datasets import fetch_bottle_rotation, make_quasi_periodic
from sktactile.ensemble import ReservoirEnsembleForecaster
from sktactile.esn import ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning, OverlappingWindowsWarning
from sktactile.metrics import cop_error, get_scorer
from sktactile.model_selection import PSOSearchCV, model_family_spaces
from sktactile.pipeline import Pipeline
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
if QUICK:
    # the docs' quick build: four synthetic quasi-periodic trials of 39 channels (the
    # simulated quick set has too few windows to hold out a trial and search on others)
    channels = make_quasi_periodic(4, 700, 39, period=1.0, random_state=0)
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    channels = TekscanSectioner(data.layout).fit_transform(data.tactile)
train = make_windows(channels[:2], n_primer=150, horizon=300, stride=10)
test = make_windows(channels[2:], n_primer=150, horizon=300, stride=10)
n_train_trials = len(np.unique(train.trial))
cv = (GroupKFold(2) if n_train_trials >= 2
      else TimeSeriesSplit(2, gap=int(np.ceil(450 / 10)) - 1))
print(f"training windows {train.X.shape}, test windows {test.X.shape}, cv {cv}")

# %%
# One search over five families
# -----------------------------
# A Pipeline whose step ``model`` each space sets to its family's forecaster: a 30-unit
# ESN, the same 30 units in three layers with a time constant each, the average of five
# draws of the 30-unit ESN, NVAR and the lagged ridge. Each family's fit also holds out the training trials to choose its own ridge
# strength (``set_fit_request(groups=True)``: scikit-learn's metadata routing).
spaces = model_family_spaces(horizon=300, n_reservoir=30, random_state=0)
grouped = n_train_trials >= 2
with sklearn.config_context(enable_metadata_routing=True):
    for space in spaces:
        space["model"][0].set_fit_request(groups=grouped)
    search = PSOSearchCV(Pipeline([("model", ESNRegressor())]), spaces,
                         n_particles=3, n_iter=2, cv=cv,
                         scoring=get_scorer("neg_cop_error", sections="palm"),
                         error_score=-np.inf, random_state=0)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OverlappingWindowsWarning)
        warnings.simplefilter("ignore", ForecastDivergenceWarning)
        search.fit(train.X, train.y, groups=train.trial)
print(f"{len(search.cv_results_['params'])} candidates in {time.perf_counter() - t0:.0f} s;"
      f" chosen: {type(search.best_params_['model']).__name__}")

# %%
# What each family held out
# -------------------------
# ``cv_results_`` holds every candidate of every space, ranked together; its column
# ``space`` says which family a candidate came from. The best held-out palm CoP error of
# each family:
names = ["ESN", "deep ESN", "ensemble", "NVAR", "lagged ridge"]
results = search.cv_results_
best = [-np.max(results["mean_test_score"][results["space"] == k])
        for k in range(len(names))]
for name, err in zip(names, best, strict=True):
    print(f"  {name:<13} held-out palm CoP {err:6.2f} mm")

# %%
# On the held-out trials
# ----------------------
# The refitted best model (``best_estimator_``) against the strongest simple baselines
# and, outside the search, one draw of the default 30-unit ESN and the ensemble of five.
fit_kw = {"groups": train.trial} if grouped else {}
models = {
    "chosen family": search.best_estimator_,
    "one default ESN": ESNRegressor(30, horizon=300, random_state=0).fit(
        train.X, train.y, **fit_kw),
    "ensemble of 5 ESNs": ReservoirEnsembleForecaster(
        ESNRegressor(30, horizon=300), n_estimators=5, random_state=0).fit(
            train.X, train.y, **fit_kw),
    "lagged ridge": LaggedRidgeForecaster(horizon=300).fit(train.X, train.y, **fit_kw),
    "repeat-last": RepeatLastForecaster(horizon=300).fit(train.X),
}
errors = {name: float(cop_error(test.y, m.predict(test.X), sections="palm"))
          for name, m in models.items()}
for name, err in errors.items():
    print(f"  {name:<20} test palm CoP {err:6.2f} mm")

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained")
ax0.bar(names, best, color="tab:blue")
ax0.set_ylabel("held-out palm CoP error (mm)")
ax0.set_title("best candidate of each family (search)")
ax1.bar(list(errors), list(errors.values()), color="tab:orange")
ax1.set_ylabel("test palm CoP error (mm)")
ax1.set_title("on the held-out trials")
for ax in (ax0, ax1):
    ax.tick_params(axis="x", rotation=25)
plt.show()

# %%
# Interpretation
# --------------
# The search scores each family on the training trials only. With two training trials
# each held-out fold is one trial predicted from the other, so its scores are large and
# its choice noisy: here the held-out errors are several times the test errors, and on
# this task the benchmark (``benchmarks/bench_forecast_quality.py --families``) finds the
# ensemble of five ESNs the most accurate, ahead of one default ESN and, far behind, the
# lagged ridge and NVAR, whose monomials extrapolate badly on primers unlike the
# training ones. On mostly linear series the lagged ridge is hard to beat and the search
# keeps it. See the user guide's :ref:`choosing_a_model` page for the benchmark's table.
