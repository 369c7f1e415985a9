"""Forecast quality of the tuned ESN against the strongest simple baselines, in one run.

Run: ``pip install -e ".[benchmark]" && python benchmarks/bench_forecast_quality.py``
(``--quick``: a smaller tuning budget and fewer windows, a few minutes;
``--defaults-only``: the untuned ``ESNRegressor`` beside repeat-last and the lagged
ridge, no search; ``--direct-only``: the baselines and the tuned direct ESN, without the
MLP, the recursive ESNs and reservoirpy; ``--full-readout``: the tuned direct ESN with
the full readout, the control of the default factored one; ``--families``: the
reservoir variants of the library at their defaults (NVAR, the default ESN, a deep ESN
of four layers with a time constant each, an ensemble of five ESNs), each fit with the
training groups, and the model-family search (``PSOSearchCV`` over
``model_family_spaces``: the ESN, the deep ESN, NVAR and the lagged ridge, the same budget
per family) beside the baselines; ``--search-seed N``: the
PSO seed of the ESNs' searches, 0 by default: another seed measures how much a tuned
row owes to its search).

Tasks (every series is real, recorded data shipped inside a pip package, except the
first, simulated one):

1. ``water``: the simulated bottle set ``fetch_bottle_rotation("water", n_trials=4,
   n_rotations=3)``, 39 sectioner channels, trials 0-1 fit, 2-3 held out, 1.5 s primer,
   3 s forecast; the error is the palm's CoP error (mm). ``water+plan``: the same, with
   the commanded wrist angle known over the forecast (``known_future``).
2. ``watch``: seglearn's smartwatch IMU (6 channels, 50 Hz, 140 recordings of 10 subjects
   doing shoulder exercises); subjects 1-7 fit, 8-10 held out; 2 s primer, 1 s forecast.
3. ``seismogram``: ObsPy's example record (station BW.RJOB, 3 components, 100 Hz, 30 s);
   the first 60 % fit, the rest held out; 1 s primer, 0.5 s forecast.
4. ``weather``: pvlib's TMY3 year for Greensboro NC (8 channels: irradiances,
   temperatures, humidity, pressure, wind; hourly); the first 70 % fit, the rest held
   out; 3-day primer, 1-day forecast.

On the real series the error is the RMSE over all steps and channels, each channel in
units of its training standard deviation.

Models, each with the same windows: repeat-last; ``LaggedRidgeForecaster`` (lags and
alpha chosen by its own cross-validation, holding out whole groups, and again by purged
contiguous blocks without them: every ratio is to the better of the two, the strongest
simple baseline); ``MLPForecaster((30,))``; the ESN
(``ESNRegressor(100, horizon=H, alpha_per_step=True)``, default direct strategy with
``alpha="auto"``, one alpha per block of steps or the last frame itself, held out by
whole groups: each window's trial, recording or block of the series reaches its ``fit``
through scikit-learn's metadata routing) tuned by
``PSOSearchCV`` over ``tactile_esn_space(strategy="direct")`` without ``connectivity``
(spectral radius, input scaling, noise, leak rate, ``n_readout_frames``, the number of
``state_delays``, ``input_alpha_ratio``; 8 particles x 4
iterations = 32 candidates, 2-fold ``GroupKFold`` by trial or contiguous block of the
training series); the paper's recursive ESN tuned the same way over
``tactile_esn_space(strategy="recursive")`` (which searches ``alpha``); reservoirpy 0.4.2's ESN (100 units, standardised input, generative
one-step rollout) tuned by the same ``PSOSearchCV`` budget over its spectral radius,
input scaling, leak rate and ridge. Each row prints its error, its ratio to the lagged
ridge and its time (tuning included), and each search's chosen setting. After the
table: the first forecast step of the
tuned ESN against repeat-last; each random model (the MLP and the three ESNs) refit with
four other draws of its random weights (``random_state``, or reservoirpy's ``seed``, 1-4;
the searches and the table use 0) at the same setting, and the mean of the five; how far
forecasts of the default ``ESNRegressor`` (direct, and recursive) go from the training
mean (in training standard deviations), the direct one fitted with groups also at the
four other draws. The summary gives the table twice: at draw 0, and with each random
model's mean over its five draws.
"""

import argparse
import importlib.resources
import inspect
import time
import warnings

import numpy as np
import sklearn
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GroupKFold

from sktactile.baselines import LaggedRidgeForecaster, MLPForecaster, RepeatLastForecaster
from sktactile.esn import ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning, OverlappingWindowsWarning
from sktactile.metrics import get_scorer
from sktactile.model_selection import PSOSearchCV, tactile_esn_space
from sktactile.preprocessing import make_windows


# ----------------------------------------------------------------------------- data
def _split_series(series, frac, n_primer, horizon, stride, n_blocks=3):
    """Windows of one long series: the first ``frac`` fits (in ``n_blocks`` groups)."""
    n_fit = int(frac * series.shape[0])
    blocks = np.array_split(series[:n_fit], n_blocks)
    train = make_windows(blocks, n_primer=n_primer, horizon=horizon, stride=stride)
    test = make_windows(series[None, n_fit:], n_primer=n_primer, horizon=horizon, stride=stride)
    return train, test


def load_water(quick):
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner

    b = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    ch = TekscanSectioner().fit_transform(b.tactile)
    full = np.concatenate([ch, np.asarray(b.wrist_angle)[..., None]], axis=-1)
    stride = 10 if quick else 5
    train = make_windows(full[:2], n_primer=150, horizon=300, stride=stride)
    test = make_windows(full[2:], n_primer=150, horizon=300, stride=stride)
    return train, test


def watch_recordings():
    """seglearn's smartwatch IMU recordings (6 channels) and the subject of each."""
    path = importlib.resources.files("seglearn") / "data/watch_dataset.npy"
    d = np.load(path, allow_pickle=True).item()
    return [np.asarray(x, dtype=float) for x in d["X"]], np.asarray(d["subject"])


def seismogram_series():
    """ObsPy's example record (3 components), one series (n_steps, 3)."""
    import obspy

    st = obspy.read()  # the example record shipped with ObsPy
    return np.stack([tr.data for tr in st], axis=1).astype(float)


def weather_series():
    """pvlib's TMY3 year for Greensboro NC, 8 channels, hourly: (8760, 8)."""
    import pvlib

    path = importlib.resources.files("pvlib") / "data/723170TYA.CSV"
    tmy, _ = pvlib.iotools.read_tmy3(str(path), map_variables=True)
    cols = ["ghi", "dni", "dhi", "temp_air", "temp_dew", "relative_humidity", "pressure",
            "wind_speed"]
    return tmy[cols].to_numpy(float)


def load_watch(quick):
    recordings, subject = watch_recordings()
    keep = np.arange(len(recordings))[:: 2 if quick else 1]
    rec = [recordings[i] for i in keep]
    subj = subject[keep]
    stride = 50 if quick else 25
    train = make_windows([r for r, s in zip(rec, subj, strict=True) if s <= 7], n_primer=100,
                         horizon=50, stride=stride)
    test = make_windows([r for r, s in zip(rec, subj, strict=True) if s > 7], n_primer=100,
                        horizon=50, stride=stride)
    return train, test


def load_seismogram(quick):
    return _split_series(seismogram_series(), 0.6, 100, 50, 10 if quick else 5)


def load_weather(quick):
    return _split_series(weather_series(), 0.7, 72, 24, 12 if quick else 6)


# ----------------------------------------------------------------------------- models
class ReservoirpyForecaster(RegressorMixin, BaseEstimator):
    """reservoirpy's ESN as a window forecaster (standardised input, generative rollout)."""

    def __init__(self, units=100, *, sr=0.9, lr=1.0, input_scaling=1.0, ridge=1e-6,
                 horizon=300, seed=0):
        self.units = units
        self.sr = sr
        self.lr = lr
        self.input_scaling = input_scaling
        self.ridge = ridge
        self.horizon = horizon
        self.seed = seed

    def fit(self, X, y):
        from reservoirpy.nodes import Reservoir, Ridge

        S = np.concatenate([X, y], axis=1)
        self.center_ = S.reshape(-1, S.shape[2]).mean(0)
        self.scale_ = S.reshape(-1, S.shape[2]).std(0) + 1e-12
        U = (S - self.center_) / self.scale_
        self.model_ = Reservoir(self.units, lr=self.lr, sr=self.sr,
                                input_scaling=self.input_scaling, rc_connectivity=0.1,
                                seed=self.seed) >> Ridge(ridge=self.ridge)
        self.model_.fit(U[:, :-1], U[:, 1:], warmup=min(50, X.shape[1] - 1))
        return self

    def predict(self, X):
        U = (X - self.center_) / self.scale_
        out = np.empty((X.shape[0], self.horizon, X.shape[2]))
        with np.errstate(all="ignore"):
            for i in range(X.shape[0]):
                self.model_.reset()
                y = self.model_.run(U[i])[-1]
                out[i, 0] = y
                for h in range(1, self.horizon):
                    y = self.model_.step(y)
                    out[i, h] = np.clip(y, -1e6, 1e6)
        return out * self.scale_ + self.center_

    def score(self, X, y):
        p = self.predict(X)
        if not np.all(np.isfinite(p)):
            return -np.inf
        return -float(np.sqrt(np.mean(((p - y) / self.scale_) ** 2)))


def _scorer(task, scale):
    if task.startswith("water"):
        return get_scorer("neg_cop_error", sections="palm")

    def neg_rmse(estimator, X, y):
        p = estimator.predict(X)
        if not np.all(np.isfinite(p)):
            return -np.inf
        return -float(np.sqrt(np.mean(((p - y) / scale) ** 2)))

    return neg_rmse


def _error(task, y, pred, scale):
    if task.startswith("water"):
        from sktactile.metrics import cop_error

        return float(cop_error(y, pred, sections="palm"))
    return float(np.sqrt(np.mean(((pred - y) / scale) ** 2)))


def _tune(estimator, space, train, X, y, scoring, budget, seed=0):
    """PSOSearchCV by group; the groups also reach estimators whose ``fit`` takes them."""
    search = PSOSearchCV(estimator, space, n_particles=budget[0], n_iter=budget[1],
                         scoring=scoring, cv=GroupKFold(n_splits=2), error_score=-np.inf,
                         random_state=seed)
    with sklearn.config_context(enable_metadata_routing=True), warnings.catch_warnings():
        if "groups" in inspect.signature(estimator.fit).parameters:
            estimator.set_fit_request(groups=True)
        # candidates whose recursive rollouts diverge are scored as they are
        warnings.simplefilter("ignore", ForecastDivergenceWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        search.fit(X, y, groups=train.groups)
    return search.best_estimator_, search.best_params_


def task_arrays(task, train, test):
    """(Xtr, ytr, Xte, yte, scale) of a task; ``scale``: the training std of each output."""
    if task.startswith("water"):
        C = 39
        Xtr, ytr, Xte, yte = train.X[..., :C], train.y[..., :C], test.X[..., :C], test.y[..., :C]
        if task == "water+plan":
            def with_plan(w):
                future = np.full(w.y.shape, np.nan)
                future[..., C] = w.y[..., C]
                return np.concatenate([w.X, future], axis=1)
            Xtr, Xte = with_plan(train), with_plan(test)
    else:
        Xtr, ytr, Xte, yte = train.X, train.y, test.X, test.y
    scale = np.concatenate([train.X, train.y], axis=1).reshape(-1, train.X.shape[2]).std(0)
    scale = scale[: ytr.shape[2]] + 1e-12
    return Xtr, ytr, Xte, yte, scale


def run_task(task, train, test, budget, skip_rpy, *, models="all", full_readout=False,
             search_seed=0):
    """Fit and score the models of one task.

    ``models="baselines"``: the cheap ones only; ``"direct"``: those and the tuned direct ESN.
    ``full_readout``: the tuned direct ESN keeps the full (dense) readout, the control of
    the factored one. ``search_seed``: the PSO's seed of the ESNs' searches (the spread of
    a tuned row between searches).
    """
    H = train.y.shape[1]
    plan = task == "water+plan"
    Xtr, ytr, Xte, yte, scale = task_arrays(task, train, test)
    scoring = _scorer(task, scale)
    known = {"known_future": [39]} if plan else {}
    rows = {}

    def record(name, fit_predict):
        t0 = time.perf_counter()
        model, pred = fit_predict()
        rows[name] = (_error(task, yte, pred, scale), time.perf_counter() - t0, model, pred)

    if not plan:
        record("repeat_last", lambda: (None, RepeatLastForecaster(H).fit(Xtr).predict(Xte)))
    # the strongest simple baseline chooses its lags and alpha holding out whole groups,
    # as the ESNs' searches and fits do
    ridge = LaggedRidgeForecaster(horizon=H, **known)
    record("lagged_ridge",
           lambda: (ridge, ridge.fit(Xtr, ytr, groups=train.groups).predict(Xte)))
    # and without the groups (purged contiguous blocks): the stronger of the two is the
    # reference of every ratio, the strongest simple baseline
    purged = LaggedRidgeForecaster(horizon=H, **known)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OverlappingWindowsWarning)
        record("lagged_ridge_purged", lambda: (purged, purged.fit(Xtr, ytr).predict(Xte)))
    if models == "baselines":
        return rows, (Xtr, ytr, Xte, yte, scale)
    if models == "families":
        run_families(task, train, Xtr, ytr, Xte, scoring, budget, known, record,
                     search_seed)
        return rows, (Xtr, ytr, Xte, yte, scale)
    if not plan and models == "all":
        mlp = MLPForecaster((30,), horizon=H, max_iter=200, random_state=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the Adam solver's convergence warning
            record("mlp_30", lambda: (mlp, mlp.fit(Xtr, ytr).predict(Xte)))
    space = tactile_esn_space(strategy="recursive")
    space.pop("connectivity")
    direct_space = tactile_esn_space(strategy="direct")
    direct_space.pop("connectivity")

    def tuned(strategy, sp):
        # the direct ESN chooses an alpha per block of steps (or the last frame itself)
        per_step = {"alpha_per_step": True} if strategy == "direct" else {}
        if strategy == "direct" and full_readout:
            per_step.update(readout_rank=None, horizon_rank=None)
        est, params = _tune(ESNRegressor(100, horizon=H, strategy=strategy, random_state=0,
                                         **known, **per_step), sp, train, Xtr, ytr, scoring,
                            budget, seed=search_seed)
        print(f"  ({task}: the search chose {strategy} "
              + ", ".join(f"{k}={np.round(v, 4)}" for k, v in sorted(params.items())) + ")")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ForecastDivergenceWarning)
            return est, est.predict(Xte)

    record("esn_direct_tuned", lambda: tuned("direct", direct_space))
    if not plan and models == "all":
        record("esn_recursive_tuned", lambda: tuned("recursive", space))
        if not skip_rpy:
            rpy_space = {"sr": (0.01, 1.0), "input_scaling": (1e-4, 10.0, "log"),
                         "lr": (0.01, 1.0), "ridge": (1e-4, 1e4, "log")}

            def rpy():
                est, _ = _tune(ReservoirpyForecaster(100, horizon=H), rpy_space, train, Xtr,
                               ytr, scoring, budget)
                return est, est.predict(Xte)

            record("reservoirpy_tuned", rpy)
    return rows, (Xtr, ytr, Xte, yte, scale)


def run_families(task, train, Xtr, ytr, Xte, scoring, budget, known, record, search_seed):
    """The reservoir variants at their defaults (fit with the groups) and the model-family
    search (``PSOSearchCV`` over ``model_family_spaces``, the same budget per family)."""
    from sktactile.ensemble import ReservoirEnsembleForecaster
    from sktactile.model_selection import model_family_spaces
    from sktactile.nvar import NVARForecaster
    from sktactile.pipeline import Pipeline

    H = ytr.shape[1]
    g = train.groups

    def fitted(est):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ForecastDivergenceWarning)
            return est, est.fit(Xtr, ytr, groups=g).predict(Xte)

    record("nvar", lambda: fitted(NVARForecaster(horizon=H, **known)))
    record("esn_default", lambda: fitted(ESNRegressor(100, horizon=H, random_state=0,
                                                      **known)))
    record("deep_esn_default", lambda: fitted(ESNRegressor(
        100, n_layers=4, time_constants=(1.0, 0.5, 0.25, 0.125), horizon=H,
        random_state=0, **known)))
    record("esn_ensemble_5", lambda: fitted(ReservoirEnsembleForecaster(
        ESNRegressor(100, horizon=H, **known), n_estimators=5, random_state=0)))

    def family_search():
        spaces = model_family_spaces(horizon=H, n_reservoir=100, random_state=0,
                                     known_future=known.get("known_future"))
        with sklearn.config_context(enable_metadata_routing=True):
            for space in spaces:  # each family's fit holds out the groups too
                space["model"][0].set_fit_request(groups=True)
                space.pop("model__connectivity", None)  # as the ESN's own search
        est, params = _tune(Pipeline([("model", ESNRegressor(horizon=H))]), spaces, train,
                            Xtr, ytr, scoring, budget, seed=search_seed)
        model = params["model"]
        print(f"  ({task}: the family search chose {type(model).__name__}"
              + (f"(n_layers={model.n_layers})" if hasattr(model, "n_layers") else "")
              + ", " + ", ".join(f"{k[7:]}={np.round(v, 4)}" for k, v in sorted(params.items())
                                 if k != "model") + ")")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ForecastDivergenceWarning)
            return est, est.predict(Xte)

    record("family_search", family_search)


# the random models, and the parameter that draws their random weights
_SEED_PARAMS = {"mlp_30": "random_state", "esn_direct_tuned": "random_state",
                "esn_recursive_tuned": "random_state", "reservoirpy_tuned": "seed",
                "esn_default": "random_state", "deep_esn_default": "random_state",
                "esn_ensemble_5": "random_state", "family_search": "model__random_state"}


def _other_draws(task, model, Xtr, ytr, Xte, yte, scale, groups, seed_param="random_state"):
    """Test errors of ``model``'s setting refit with the random draws 1-4.

    The groups reach ``fit`` where it takes them, as in the search's refit.
    """
    fit_kw = {"groups": groups} if "groups" in inspect.signature(model.fit).parameters else {}
    if hasattr(model, "steps"):  # the family search's Pipeline: its forecaster takes them
        fit_kw = {f"{model.steps[-1][0]}__groups": groups}
    errors = []
    for seed in (1, 2, 3, 4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ForecastDivergenceWarning)
            warnings.simplefilter("ignore", ConvergenceWarning)  # the MLP's Adam solver
            warnings.simplefilter("ignore", RuntimeWarning)
            refit = clone(model).set_params(**{seed_param: seed}).fit(Xtr, ytr, **fit_kw)
            errors.append(_error(task, yte, refit.predict(Xte), scale))
    return errors


def report_defaults(task, Xtr, ytr, Xte, yte, scale, groups):
    """Error, first step and peak (training std) of the default ``ESNRegressor``.

    Both strategies, and the direct one with ``alpha_per_step=True`` (without and with
    the training windows' ``groups``).
    """
    last = Xte[:, -ytr.shape[1] - 1] if task == "water+plan" else Xte[:, -1]
    repeat_first = _error(task, yte[:, :1], last[:, None, : yte.shape[2]], scale)
    for strategy, extra, grouped in (("direct", {}, False),
                                     ("direct", {"alpha_per_step": True}, False),
                                     ("direct", {"alpha_per_step": True}, True),
                                     ("recursive", {}, False)):
        known = {"known_future": [39]} if task == "water+plan" else {}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ForecastDivergenceWarning)
            default = ESNRegressor(horizon=ytr.shape[1], strategy=strategy, random_state=0,
                                   **known, **extra).fit(
                Xtr, ytr, groups=groups if grouped else None)
            p = default.predict(Xte)
        out = default.output_channels_

        def peak(a, out=out, default=default):
            return np.nanmax(np.abs((a - default.center_[out]) / default.scale_[out]),
                             axis=(0, 1))

        # the test data themselves may lie far from the training mean (a re-grasp):
        # the forecast's peak beside the peak of what it is given and asked for
        data_peak = np.maximum(peak(Xte[..., out]), peak(yte))
        label = ", ".join([f"strategy={strategy!r}"] + [f"{k}={v}" for k, v in extra.items()])
        label += "; fit with groups" if grouped else ""
        print(f"  default ESNRegressor({label}): error "
              f"{_error(task, yte, p, scale):.4f}, first step "
              f"{_error(task, yte[:, :1], p[:, :1], scale):.4f} (repeat-last "
              f"{repeat_first:.4f}), peak {peak(p).max():.2f} training std "
              f"(test primers and futures: {data_peak.max():.2f}; forecast beyond them by "
              f"at most {np.max(peak(p) - data_peak):.2f}), {len(caught)} divergence "
              "warnings")
        if grouped:
            draws = [_error(task, yte, p, scale),
                     *_other_draws(task, default, Xtr, ytr, Xte, yte, scale, groups)]
            print("    the same with random_state 1-4: "
                  + " ".join(f"{e:.4f}" for e in draws[1:])
                  + f"; mean of the five draws {np.mean(draws):.4f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--skip-reservoirpy", action="store_true")
    parser.add_argument("--defaults-only", action="store_true",
                        help="the untuned ESNRegressor beside repeat-last and the lagged "
                             "ridge (minutes; no search)")
    parser.add_argument("--direct-only", action="store_true",
                        help="the baselines and the tuned direct ESN alone")
    parser.add_argument("--families", action="store_true",
                        help="the baselines, NVAR, the default ESN, the deep ESN, the "
                             "ensemble of five ESNs and the model-family search")
    parser.add_argument("--full-readout", action="store_true",
                        help="the tuned direct ESN with the full (dense) readout "
                             "(readout_rank=None, horizon_rank=None): the control of the "
                             "factored readout")
    parser.add_argument("--search-seed", type=int, default=0,
                        help="the PSO seed of the ESNs' searches (default 0): another seed "
                             "measures how much a tuned row owes to the search")
    parser.add_argument("--tasks", nargs="+",
                        default=["water", "water+plan", "watch", "seismogram", "weather"])
    args = parser.parse_args()
    budget = (4, 3) if args.quick else (8, 4)
    loaders = {"water": load_water, "water+plan": load_water, "watch": load_watch,
               "seismogram": load_seismogram, "weather": load_weather}
    summary = []
    for task in args.tasks:
        t0 = time.perf_counter()
        train, test = loaders[task](args.quick)
        rows, (Xtr, ytr, Xte, yte, scale) = run_task(
            task, train, test, budget, args.skip_reservoirpy,
            models=("baselines" if args.defaults_only
                    else "direct" if args.direct_only
                    else "families" if args.families else "all"),
            full_readout=args.full_readout, search_seed=args.search_seed,
        )
        unit = "palm CoP mm" if task.startswith("water") else "RMSE (train std)"
        ref = min(rows["lagged_ridge"][0], rows["lagged_ridge_purged"][0])
        print(f"\n== {task}: {len(Xtr)} training / {len(Xte)} test windows, "
              f"{Xtr.shape[1]}-step primer, {ytr.shape[1]}-step forecast; {unit} ==")
        for name, (err, secs, _, _) in rows.items():
            print(f"  {name:<22} {err:9.4f}   ratio to the lagged ridge {err / ref:5.2f}   "
                  f"{secs:7.1f} s")
        if "esn_direct_tuned" in rows:
            pred = rows["esn_direct_tuned"][3]
            last = Xte[:, -yte.shape[1] - 1] if task == "water+plan" else Xte[:, -1]
            last = last[:, : yte.shape[2]]
            first = _error(task, yte[:, :1], pred[:, :1], scale)
            rep = _error(task, yte[:, :1], last[:, None], scale)
            print(f"  first step: tuned direct ESN {first:.4f} vs repeat-last {rep:.4f} "
                  f"(ratio {first / rep:.2f})")
        means = {}
        for name, (err, _, model, _) in rows.items():
            if name not in _SEED_PARAMS:
                means[name] = err  # deterministic
                continue
            param = _SEED_PARAMS[name]
            if param not in model.get_params():  # the family search chose a model that
                means[name] = err                # draws no random weights
                continue
            draws = [err, *_other_draws(task, model, Xtr, ytr, Xte, yte, scale, train.groups,
                                        param)]
            means[name] = float(np.mean(draws))
            print(f"  {name} refit with {param} 1-4: "
                  + " ".join(f"{e:.4f}" for e in draws[1:])
                  + f"; mean of the five draws {means[name]:.4f} (ratio to lagged ridge "
                  f"{means[name] / ref:.3f}; the draws {min(draws) / ref:.3f}-"
                  f"{max(draws) / ref:.3f})")
        if not args.families:
            report_defaults(task, Xtr, ytr, Xte, yte, scale, train.groups)
        summary.append((task, {k: v[0] for k, v in rows.items()}, means, ref))
        print(f"  ({time.perf_counter() - t0:.0f} s)")
    for title, which in (("error (ratio to the lagged ridge)", 1),
                         ("the random models' mean over their five draws (ratio)", 2)):
        print(f"\n== summary: {title} ==")
        names = sorted({k for entry in summary for k in entry[which]})
        print("  " + "task".ljust(12) + "".join(n[:20].rjust(22) for n in names))
        for entry in summary:
            task, r, ref = entry[0], entry[which], entry[3]
            cells = "".join((f"{r[n]:.3f} ({r[n] / ref:.2f})" if n in r else "-").rjust(22)
                            for n in names)
            print("  " + task.ljust(12) + cells)


if __name__ == "__main__":
    main()
