"""
=====================================================
Tuning an ESN with particle swarm optimisation
=====================================================

The paper tunes its ESNs by particle swarm optimisation (PSO) within the ranges of its
Table I. :class:`~sktactile.model_selection.PSOSearchCV` does this the scikit-learn way
(a drop-in alternative to ``RandomizedSearchCV``), and
:class:`~sktactile.model_selection.PSOSampler` runs the same swarm inside an optuna
study. We tune a small ESN of the paper's kind (the recursive strategy: a one-step
readout rolled out in closed loop) that forecasts the palm's CoP and force 3 s ahead
with both, on the same search space, and compare their convergence.
"""

# %%
# Data
# ----
# The palm's three channels (CoP x, CoP y, force) of the simulated water trials, cut into
# windows of a 1.5 s primer and a 3 s future. Cross-validation keeps the windows of each
# trial together: ``GroupKFold`` with the trial as the group.
import os
import warnings

import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import GroupKFold, cross_val_score

from sktactile.datasets import fetch_bottle_rotation
from sktactile.esn import ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.metrics import get_scorer
from sktactile.model_selection import PSOSearchCV, tactile_esn_space
from sktactile.preprocessing import TekscanSectioner, make_windows

QUICK = os.environ.get("SKTACTILE_QUICK") == "1"
n_particles, n_iter = (6, 5) if QUICK else (8, 8)
if QUICK:
    data = fetch_bottle_rotation("water", quick=True)
else:
    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
palm = TekscanSectioner(data.layout).fit_transform(data.tactile)[..., :3]
w = make_windows(palm, n_primer=150, horizon=300, stride=10)
print(f"windows: X {w.X.shape}, y {w.y.shape}, trials {np.unique(w.trial).tolist()}")

# %%
# The search space
# ----------------
# A search space follows the estimator it tunes.
# ``tactile_esn_space(strategy="recursive")`` holds the ranges of the paper's Table I and
# the ridge penalty ``alpha``, which the stability of the recursive closed loop depends
# on. (The default ``tactile_esn_space()`` is that of ``ESNRegressor``'s default, direct
# strategy: it has no ``alpha``, which that estimator chooses from the data itself.)
# Tuples ``(low, high)`` are searched on a linear scale, ``(low, high, "log")`` on a log
# scale. The score is the mean CoP error of the forecasts, negated so that greater is
# better (:func:`~sktactile.metrics.get_scorer`).
space = tactile_esn_space(strategy="recursive")
for name, bounds in space.items():
    print(f"  {name:<16} {bounds}")
esn = ESNRegressor(50, n_warmup=50, horizon=300, strategy="recursive", random_state=0)
scoring = get_scorer("neg_cop_error")
cv = GroupKFold(n_splits=2)
# Candidates whose closed loop diverges are scored as they are (and lose); the warning
# each of them raises is not needed here.
warnings.simplefilter("ignore", ForecastDivergenceWarning)

# %%
# PSOSearchCV
# -----------
# Each iteration scores the ``n_particles`` positions by cross-validation, then every
# particle moves towards its own best position and the swarm's best. ``cv_results_`` is
# that of any scikit-learn search, with the ``iteration`` of each candidate added.
search = PSOSearchCV(
    esn, space, n_particles=n_particles, n_iter=n_iter, scoring=scoring, cv=cv,
    random_state=0,
)
search.fit(w.X, w.y, groups=w.trial)
print(f"best CoP error {-search.best_score_:.2f} mm with")
for name, value in search.best_params_.items():
    print(f"  {name:<16} {value:.4g}")

# %%
# The same swarm in optuna
# ------------------------
# :class:`~sktactile.model_selection.PSOSampler` keeps the swarm in the study's storage
# (trial ``t`` is particle ``t % n_particles``), so a study shared by several processes
# through an RDB or journal storage runs one swarm. The objective cross-validates the
# same estimator with the parameters the trial suggests.
import optuna  # noqa: E402

from sktactile.model_selection import PSOSampler  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)


def objective(trial):
    params = {
        name: trial.suggest_float(name, bounds[0], bounds[1], log=len(bounds) == 3)
        for name, bounds in space.items()
    }
    scores = cross_val_score(esn.set_params(**params), w.X, w.y, groups=w.trial,
                             scoring=scoring, cv=cv)
    return -float(np.mean(scores))  # CoP error (mm), minimised


study = optuna.create_study(sampler=PSOSampler(n_particles=n_particles, seed=0))
study.optimize(objective, n_trials=n_particles * n_iter)
print(f"optuna + PSOSampler: best CoP error {study.best_value:.2f} mm with")
for name, value in study.best_params.items():
    print(f"  {name:<16} {value:.4g}")

# %%
# Convergence
# -----------
# The best error found so far against the number of candidates evaluated, and every
# candidate's error (a closed loop can diverge, hence the log scale).
pso_errors = -np.asarray(search.cv_results_["mean_test_score"])
optuna_errors = np.array([t.value for t in study.trials])
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for errors, label, color in [(pso_errors, "PSOSearchCV", "C0"),
                             (optuna_errors, "optuna + PSOSampler", "C1")]:
    finite = np.where(np.isfinite(errors), errors, np.inf)
    axes[0].plot(np.arange(1, len(errors) + 1), np.minimum.accumulate(finite), color=color,
                 label=label)
    axes[1].scatter(np.arange(1, len(errors) + 1), errors, s=12, color=color, label=label)
axes[0].set(xlabel="candidates evaluated", ylabel="best CoP error so far (mm)")
axes[1].set(xlabel="candidate", ylabel="CoP error (mm)", yscale="log")
for ax in axes:
    ax.legend()
fig.tight_layout()

# %%
# Interpretation
# --------------
# Both runs start from a Latin hypercube of ``n_particles`` points, so their first
# generation already covers every range; after that the swarm concentrates around the
# best region and the best error drops in steps. The two curves are not identical:
# ``PSOSearchCV`` moves the whole swarm once per iteration, while the sampler moves each
# particle as soon as its previous trial is done and skips no duplicates, with its own
# random coefficients. Compare the two best parameter sets printed above: where they
# agree, the error is sensitive to that parameter on these data. In our runs this was
# a large ridge penalty (``alpha`` in the upper part of its log range), which keeps a
# 300-step closed loop stable, while the other parameters differed from run to run: on
# this small budget many reservoirs forecast about equally well. For a real search raise
# ``n_particles`` and ``n_iter`` (the paper's ranges have six dimensions), use
# ``n_jobs`` for parallel fits, or share an optuna storage between machines
# (:ref:`model_selection`). The library's default forecaster, the direct strategy, has
# no closed loop to keep stable: tune ``ESNRegressor(horizon=300)`` with the default
# ``tactile_esn_space()``, which leaves its ``alpha="auto"`` to choose the penalty.
