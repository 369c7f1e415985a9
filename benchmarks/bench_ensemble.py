"""Ensembles of reservoirs: the average of five independent draws against one draw.

Run: ``python benchmarks/bench_ensemble.py`` (the water quick set and the three real
series of ``bench_forecast_quality.py`` with its ``--quick`` windows, 30-unit
reservoirs, five ensembles per task: about two minutes on the 2-core machine);
``--quick``: three ensembles and one timing repeat (about a minute); ``--full-windows``:
the real series' full windows (``bench_forecast_quality.py`` without ``--quick``: the
watch's joined readouts then take minutes); ``--n-reservoir 30 100`` for more sizes;
``--tasks``, ``--n-ensembles`` to choose.

Tasks (the windows and errors of ``bench_forecast_quality.py``):

1. ``water``: ``fetch_bottle_rotation("water", n_trials=4, n_rotations=3)`` sectioned by
   ``TekscanSectioner`` (39 channels), ``make_windows(n_primer=150, horizon=300,
   stride=10)`` (``water_windows`` of ``bench_fit.py``), trials 0-1 fit, 2-3 held out;
   the error is the palm's CoP error (mm, ``sktactile.metrics.cop_error``).
2. ``watch``, ``seismogram``, ``weather``: the real recorded series of
   ``bench_forecast_quality.py`` (its loaders, imported); the error is the RMSE over all
   steps and channels in training standard deviations.

Every fit gets the training windows' groups (trial, recording or block of the series).
Models, for each reservoir size ``N`` (30 by default, the ensemble's default member):

* ``single draw``: each of the ensemble's five members alone (``ESNRegressor(N,
  horizon=H)`` at the ensemble's five ``random_state`` draws): the mean error and the
  five errors; ``its 5 members in turn``: the cost of the five without the average
  (their fits and predicts summed, their streams updated one after the other);
* ``ensemble of 5``: ``ReservoirEnsembleForecaster(ESNRegressor(N, horizon=H),
  n_estimators=5, random_state=0)``, the average of those five forecasts;
* ``joined states``: one ESN whose reservoir is the five members' reservoirs side by
  side (block-diagonal recurrent matrix, stacked input weights, biases and leak rates)
  with one readout over the joined states (the states at the same delays, the last
  frames once). The ESN has no public way to take given reservoir weights, so this
  benchmark sets them through its private ``_draw_reservoir`` hook: benchmark code
  only, exactly the ensemble's reservoirs;
* ``proxy: ESN(5N)``: one ESN of ``5 N`` units drawn afresh (one dense random
  reservoir instead of five blocks), the nearest model the public API builds;

beside ``RepeatLastForecaster`` and ``LaggedRidgeForecaster`` (lags and alpha chosen by
its cross-validation). Printed per model: the held-out error and its ratio to the mean
single draw; the fit time, the predict time of the held-out windows and the median
stream update (ms per frame, the held-out primers' frames replayed, one BLAS thread),
each with its ratio to one draw's (the median over the five members) measured in the
same run; ``n_weights_`` and ``nbytes_``; the held-out coverage and mean width (in
training standard deviations) of the 0.9 intervals: the single draws' own (mean), the
ensemble's from its members' calibrations (``cv=None``, the default) and from its own
held-out forecasts (``cv=5``: folds of whole groups, its fit time beside). Then the
gain ``1 - error / mean single error`` of the ensemble, the joined readout and the
proxy for ensembles drawn with ``random_state`` 0, 1, ... (the gain depends on the five
draws), and the average of ``bench_forecast_quality.py``'s five draws
(``ESNRegressor(random_state=0..4)``, by hand). The summary gives the mean and range of
the gains per task, the cost ratios, and the goals of issue #36: at least 10 % on water,
2 % on the real series, at no more than 5 times the cost of one draw.
"""

import argparse
import inspect
import pathlib
import sys
import time
import warnings

import numpy as np
from scipy.linalg import block_diag
from sklearn.base import clone
from threadpoolctl import threadpool_limits

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.ensemble import ReservoirEnsembleForecaster
from sktactile.esn import ESNRegressor

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_fit import water_windows  # noqa: E402  (the water quick set, sectioned)
from bench_forecast_quality import (  # noqa: E402  (the real series and their errors)
    _error,
    load_seismogram,
    load_watch,
    load_weather,
    task_arrays,
)

K = 5  # members


# ----------------------------------------------------------------------------- data
def load_task(task, few_windows):
    """(Xtr, ytr, groups, Xte, yte, scale) of a task (``few_windows``: the real series'
    windows of ``bench_forecast_quality.py --quick``)."""
    if task == "water":
        X, y, g = water_windows()
        fit, held = g < 2, g >= 2
        Xtr, ytr = X[fit], y[fit]
        scale = np.concatenate([Xtr, ytr], axis=1).reshape(-1, X.shape[2]).std(0) + 1e-12
        return Xtr, ytr, g[fit], X[held], y[held], scale
    loader = {"watch": load_watch, "seismogram": load_seismogram, "weather": load_weather}
    train, test = loader[task](few_windows)
    Xtr, ytr, Xte, yte, scale = task_arrays(task, train, test)
    return Xtr, ytr, np.asarray(train.groups), Xte, yte, scale


# ----------------------------------------------------------------------------- models
def joined_reservoirs(members, **params):
    """An unfitted ESN over the members' reservoirs side by side (block-diagonal ``W_``),
    one readout over the joined states. Benchmark only: the reservoir is set through
    ``ESNRegressor``'s private ``_draw_reservoir`` hook, which ``fit`` calls."""
    W = block_diag(*[m.W_ for m in members])
    W_in = np.vstack([m.W_in_ for m in members])
    bias = np.concatenate([m.bias_ for m in members])
    leak = np.concatenate([m.leak_rates_ for m in members])
    model = ESNRegressor(W.shape[0], **params)
    own_draw = model._draw_reservoir

    def draw(n_features, rng, *args, **kwargs):
        own_draw(n_features, rng, *args, **kwargs)  # whatever else a draw sets
        model.W_, model.W_in_, model.bias_, model.leak_rates_ = (
            W.copy(), W_in.copy(), bias.copy(), leak.copy())

    model._draw_reservoir = draw
    return model


def coverage_width(model, Xte, yte, scale, coverage=0.9):
    """Held-out coverage of the intervals, and their mean width in training std."""
    iv = model.predict_interval(Xte, coverage)
    inside = (yte >= iv[..., 0]) & (yte <= iv[..., 1])
    return float(inside.mean()), float(np.mean((iv[..., 1] - iv[..., 0]) / scale))


def interleaved_costs(models, singles, Xtr, ytr, g, Xte, frames, repeats, n_frames):
    """Fit, predict and stream times of ``models`` (name -> unfitted estimator; fitted
    here), measured in turns (each round, or each frame, times every model once) so that
    a load that comes and goes on a shared machine weighs on all alike.

    Returns name -> {"fit" (s), "predict" (s), "stream" (ms per frame): the medians over
    the rounds; "fit_x", "predict_x", "stream_x": the medians of the per-round ratios to
    the median of the ``singles`` (the names of the single draws) in that round;
    "n_weights", "nbytes"}, and the same for ``"in turn"``: the singles one after the
    other (their sum) without the average.
    """
    names = list(models)

    def fit(name):
        model = models[name]
        kw = {"groups": g} if "groups" in inspect.signature(model.fit).parameters else {}
        t0 = time.perf_counter()
        model.fit(Xtr, ytr, **kw)
        return time.perf_counter() - t0

    def rounds(timings, n):
        """Medians of the times and of the per-round ratios; adds "in turn"."""
        out = {}
        table = {name: np.asarray(t) for name, t in timings.items()}
        base = np.median(np.stack([table[s] for s in singles]), axis=0)
        table["in turn"] = np.sum([table[s] for s in singles], axis=0)
        for name, t in table.items():
            out[name] = (float(np.median(t)), float(np.median(t / base)))
        return out

    fits = {name: [fit(name)] for name in names}
    n_fit = repeats if min(fits[s][0] for s in singles) >= 0.1 else 3 * repeats + 1
    for _ in range(n_fit - 1):
        for name in names:
            fits[name].append(fit(name))
    predicts = {name: [] for name in names}
    for name in names:
        models[name].predict(Xte[:2])  # compiled kernels loaded
    for _ in range(3 * repeats + 2):
        for name in names:
            t0 = time.perf_counter()
            models[name].predict(Xte)
            predicts[name].append(time.perf_counter() - t0)
    streams = {name: models[name].stream() for name in names
               if hasattr(models[name], "stream")}
    updates = {name: np.empty(n_frames) for name in streams}
    with threadpool_limits(1):
        for i in range(50):
            for stream in streams.values():
                stream.update(frames[i % len(frames)])
        for i in range(n_frames):
            frame = frames[i % len(frames)]
            for name, stream in streams.items():
                t0 = time.perf_counter()
                stream.update(frame)
                updates[name][i] = time.perf_counter() - t0
    fit_r, predict_r, stream_r = rounds(fits, n_fit), rounds(predicts, 0), rounds(updates, 0)
    out = {}
    for name in names + ["in turn"]:
        parts = [singles] if name == "in turn" else [[name]]
        members = [models[n] for n in parts[0]]
        cost = {"fit": fit_r[name][0], "fit_x": fit_r[name][1],
                "predict": predict_r[name][0], "predict_x": predict_r[name][1],
                "stream": float("nan"), "stream_x": float("nan"),
                "n_weights": sum(getattr(m, "n_weights_", 0) for m in members),
                "nbytes": sum(getattr(m, "nbytes_", float("nan")) for m in members)}
        if name in stream_r:
            cost["stream"], cost["stream_x"] = 1e3 * stream_r[name][0], stream_r[name][1]
        out[name] = cost
    return out


def run_task(task, few_windows, sizes, repeats, n_frames, n_ensembles):
    Xtr, ytr, g, Xte, yte, scale = load_task(task, few_windows)
    H = ytr.shape[1]
    frames = Xte[: max(1, 600 // Xte.shape[1] + 1)].reshape(-1, Xte.shape[2])

    def err(pred):
        return _error(task, yte, pred, scale)

    unit = "palm CoP mm" if task == "water" else "RMSE (train std)"
    print(f"\n== {task}: {len(Xtr)} training / {len(Xte)} test windows, {Xtr.shape[1]}-step "
          f"primer, {H}-step forecast, {np.unique(g).size} training groups; error in "
          f"{unit} ==")
    repeat_err = err(RepeatLastForecaster(H).fit(Xtr).predict(Xte))
    ridge = LaggedRidgeForecaster(horizon=H).fit(Xtr, ytr, groups=g)
    ridge_err, ridge_cov = err(ridge.predict(Xte)), coverage_width(ridge, Xte, yte, scale)
    result = {"task": task, "sizes": {}}
    for N in sizes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # overlapping-window warnings of the members
            ESNRegressor(N, horizon=H).fit(Xtr, ytr).predict(Xte)  # warm: loads, caches
            # the errors of n_ensembles ensembles (random_state 0, 1, ...): the gain
            # depends on the draws
            gains = []
            for r in range(n_ensembles):
                ens = ReservoirEnsembleForecaster(ESNRegressor(N, horizon=H),
                                                  n_estimators=K, random_state=r)
                ens.fit(Xtr, ytr, groups=g)
                draws = np.array([err(m.predict(Xte)) for m in ens.estimators_])
                joined = joined_reservoirs(ens.estimators_, horizon=H).fit(Xtr, ytr,
                                                                           groups=g)
                proxy = ESNRegressor(K * N, horizon=H, random_state=r).fit(Xtr, ytr,
                                                                          groups=g)
                gains.append((draws, err(ens.predict(Xte)), err(joined.predict(Xte)),
                              err(proxy.predict(Xte))))
            # the costs and intervals of the first (random_state=0), timed in turns
            ens = ReservoirEnsembleForecaster(ESNRegressor(N, horizon=H), n_estimators=K,
                                              random_state=0).fit(Xtr, ytr, groups=g)
            members = ens.estimators_
            models = {f"draw {i}": clone(m) for i, m in enumerate(members)}
            singles = list(models)
            models.update({
                "ensemble": clone(ens),
                "joined": joined_reservoirs(members, horizon=H),
                "proxy": ESNRegressor(K * N, horizon=H, random_state=0),
                "repeat_last": RepeatLastForecaster(H),
                "lagged_ridge": LaggedRidgeForecaster(horizon=H),
            })
            costs = interleaved_costs(models, singles, Xtr, ytr, g, Xte, frames, repeats,
                                      n_frames)
            single = {k: float(np.median([costs[s][k] for s in singles]))
                      for k in costs[singles[0]]}
            single_cov = tuple(np.mean([coverage_width(m, Xte, yte, scale)
                                        for m in members], axis=0))
            own = clone(ens).set_params(cv=5)
            t0 = time.perf_counter()
            own.fit(Xtr, ytr, groups=g)
            own_fit = time.perf_counter() - t0
            joined, proxy = models["joined"], models["proxy"]
            # the protocol of bench_forecast_quality.py: the draws random_state=0..4
            protocol = [ESNRegressor(N, horizon=H, random_state=r).fit(Xtr, ytr, groups=g)
                        for r in range(K)]
            protocol_draws = np.array([err(m.predict(Xte)) for m in protocol])
            protocol_err = err(np.mean([m.predict(Xte) for m in protocol], axis=0))
        draws, ens_err, joined_err, proxy_err = gains[0]
        mean = float(draws.mean())
        label = f"ESN({N})"
        ens_cov = coverage_width(ens, Xte, yte, scale)
        rows = [
            ("repeat_last", repeat_err, None, costs["repeat_last"], None),
            ("lagged_ridge", ridge_err, None, costs["lagged_ridge"], ridge_cov),
            (f"{label} single draw", mean, draws, single, single_cov),
            (f"  its {K} members in turn, no average", mean, None, costs["in turn"], None),
            (f"{label} ensemble of {K}", ens_err, None, costs["ensemble"], ens_cov),
            (f"  its intervals, cv=5 (fit {own_fit:.2f} s)", ens_err, None, None,
             coverage_width(own, Xte, yte, scale)),
            (f"{label} joined states", joined_err, None, costs["joined"],
             coverage_width(joined, Xte, yte, scale)),
            (f"proxy: ESN({K * N}) one draw", proxy_err, None, costs["proxy"],
             coverage_width(proxy, Xte, yte, scale)),
        ]
        print(f"\n  reservoirs of {N} units; the ensemble of random_state=0 (ratios: to the "
              "mean single draw's error, to one draw's cost)")
        _print_rows(rows, mean)
        print(f"  gain over the mean of its single draws, {n_ensembles} ensembles "
              "(random_state 0, 1, ...): ensemble / joined states / proxy")
        for r, (d, e, j, x) in enumerate(gains):
            print(f"    random_state={r}: single {d.mean():.4f} (draws {d.min():.4f}-"
                  f"{d.max():.4f}); ensemble {e:.4f} ({1 - e / d.mean():+.1%}), joined "
                  f"{j:.4f} ({1 - j / d.mean():+.1%}), proxy {x:.4f} ({1 - x / d.mean():+.1%})")
        print(f"    the benchmarks' five draws (ESNRegressor(random_state=0..4), averaged "
              f"by hand): single {protocol_draws.mean():.4f} (draws "
              + " ".join(f"{d:.4f}" for d in protocol_draws) + f"); their average "
              f"{protocol_err:.4f} ({1 - protocol_err / protocol_draws.mean():+.1%})")
        result["sizes"][N] = {
            "gain": [1 - e / d.mean() for d, e, _, _ in gains],
            "joined_gain": [1 - j / d.mean() for d, _, j, _ in gains],
            "proxy_gain": [1 - x / d.mean() for d, _, _, x in gains],
            "cost": {k: costs["ensemble"][f"{k}_x"] for k in ("fit", "predict", "stream")},
            "in_turn": {k: costs["in turn"][f"{k}_x"] for k in ("fit", "predict", "stream")},
            "joined_cost": {k: costs["joined"][f"{k}_x"] for k in ("fit", "predict",
                                                                   "stream")},
            "coverage": (single_cov[0], ens_cov[0], coverage_width(own, Xte, yte, scale)[0]),
        }
    return result


def _print_rows(rows, mean):
    print(f"  {'model':<34}{'error':>8}{'/single':>8}{'fit s':>8}{'x':>6}{'predict ms':>11}"
          f"{'x':>6}{'stream ms':>10}{'x':>6}{'n_weights':>10}{'MB':>7}{'cov 0.9':>8}"
          f"{'width/std':>10}")
    for name, error, draws, cost, cov in rows:
        line = f"  {name:<34}{error:>8.4f}{error / mean:>8.3f}"
        if cost is None:
            line += " " * 62
        else:
            line += (f"{cost['fit']:>8.3f}{cost['fit_x']:>6.2f}"
                     f"{1e3 * cost['predict']:>11.2f}{cost['predict_x']:>6.2f}"
                     f"{cost['stream']:>10.4f}{cost['stream_x']:>6.2f}"
                     f"{int(cost['n_weights']):>10}{cost['nbytes'] / 1e6:>7.2f}")
        if cov is not None:
            line += f"{cov[0]:>8.3f}{cov[1]:>10.3f}"
        print(line)
        if draws is not None:
            print(f"  {'  (the five draws)':<34}" + " ".join(f"{d:.4f}" for d in draws)
                  + f"; std {draws.std():.4f}, min-max {draws.min():.4f}-{draws.max():.4f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--tasks", nargs="+", default=["water", "watch", "seismogram",
                                                       "weather"])
    parser.add_argument("--n-reservoir", type=int, nargs="+", default=None,
                        help="reservoir sizes (default 30: the ensemble's default member)")
    parser.add_argument("--full-windows", action="store_true",
                        help="the real series' full windows (bench_forecast_quality.py "
                             "without --quick)")
    parser.add_argument("--n-ensembles", type=int, default=None,
                        help="ensembles (random_state 0, 1, ...) whose gains are averaged "
                             "(default 5; --quick: 3)")
    args = parser.parse_args()
    sizes = args.n_reservoir or [30]
    n_ensembles = args.n_ensembles or (3 if args.quick else 5)
    repeats, n_frames = (1, 500) if args.quick else (3, 2000)
    results = []
    for task in args.tasks:
        t0 = time.perf_counter()
        results.append(run_task(task, not args.full_windows, sizes, repeats, n_frames,
                                n_ensembles))
        print(f"  ({time.perf_counter() - t0:.0f} s)")
    print(f"\n== summary: gain over the mean single draw (1 - error / mean single error), "
          f"mean [min, max] over {n_ensembles} ensembles; the cost of the ensemble "
          "(random_state=0) and of the joined readout / one draw's ==")
    print(f"  {'task':<11}{'N':>4}{'ensemble':>22}{'joined states':>22}{'proxy':>9}"
          f"{'ens. fit/pred/stream x':>24}{'joined x':>17}{'cov one/avg/own':>19}")
    for r in results:
        for N, s in r["sizes"].items():
            def span(v):
                return f"{np.mean(v):+.1%} [{min(v):+.1%}, {max(v):+.1%}]"

            c, j = s["cost"], s["joined_cost"]
            print(f"  {r['task']:<11}{N:>4}{span(s['gain']):>22}{span(s['joined_gain']):>22}"
                  f"{np.mean(s['proxy_gain']):>+9.1%}"
                  f"{c['fit']:>10.2f}/{c['predict']:.2f}/{c['stream']:.2f}"
                  f"{j['fit']:>7.2f}/{j['predict']:.2f}/{j['stream']:.2f}"
                  + "{:>9.3f}/{:.3f}/{:.3f}".format(*s["coverage"]))
    print("\n== goals of issue #36 (ensemble of 5; mean gain over the ensembles) ==")
    for N in sizes:
        here = [r for r in results if N in r["sizes"]]
        water = [np.mean(r["sizes"][N]["gain"]) for r in here if r["task"] == "water"]
        real = [np.mean(r["sizes"][N]["gain"]) for r in here if r["task"] != "water"]
        if water:
            print(f"  N={N}: water gain {water[0]:.1%} (goal >= 10 %): "
                  f"{'met' if water[0] >= 0.10 else 'NOT met'}")
        if real:
            print(f"  N={N}: real series gains " + ", ".join(f"{x:.1%}" for x in real)
                  + f", mean {np.mean(real):.1%} (goal >= 2 %): "
                  + ("met on each" if min(real) >= 0.02 else
                     "met on average only" if np.mean(real) >= 0.02 else "NOT met"))
        for kind in ("fit", "predict", "stream"):
            worst = max(r["sizes"][N]["cost"][kind] for r in here)
            floor = max(r["sizes"][N]["in_turn"][kind] for r in here)
            print(f"  N={N}: {kind} cost, largest ratio to one draw {worst:.2f} (goal <= 5): "
                  f"{'met' if worst <= 5 else 'NOT met'} (the five members alone, without "
                  f"the average: up to {floor:.2f})")


if __name__ == "__main__":
    main()
