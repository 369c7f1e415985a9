"""Deep reservoirs against one reservoir of as many units, and the simple baselines.

Run: ``python benchmarks/bench_deep.py`` (``--quick``: three draws and shorter series,
about a minute).

``ESNRegressor(n_layers=L)`` splits its ``n_reservoir`` units into ``L`` stacked layers
(DeepESN, Gallicchio et al. 2017): the first driven by the input, each next by the new
state of the one before; the readout reads every layer. Each row below has the same
number of units as the one-layer row of its task, so the readout reads as many states:
what changes is how the units are wired. Every ESN row is the mean over five draws of its
random weights (``random_state`` 0-4), with the spread (min-max), as every benchmark of
the project reports a random model. On NARMA-10 and Mackey-Glass each draw first chooses
its input scaling and spectral radius (and, deep, the scale between layers) on a
held-out part of the training data (the last quarter of the NARMA training steps; the
third block of the Mackey-Glass training series), the same grid for every row; the water
rows are the shipped defaults.

Tasks:

1. NARMA-10 (sequence regression, ``horizon=None``): input ``u ~ U(0, 0.5)``, target
   ``y(t+1) = 0.3 y(t) + 0.05 y(t) sum_{i<10} y(t-i) + 1.5 u(t-9) u(t) + 0.1``;
   fit on 4000 steps (the first 100 washed out), NRMSE on the next 2000. 100 units.
   Baseline: ridge on the last 10 inputs and their pairwise products (the terms of the
   recursion's input part).
2. Mackey-Glass (tau=17, sampled every 1): direct forecast of 100 steps from 100-step
   primers (stride 5), fit on the first 60 % of 6000 steps, NRMSE on the rest. 100 units.
   Baselines: repeat-last and the lagged ridge.
3. The simulated water task (``fetch_bottle_rotation("water", n_trials=4,
   n_rotations=3)``, sectioned, 1.5 s primer, 3 s forecast, stride 10; trials 0-1 fit
   with their groups, 2-3 held out): palm CoP error in mm. 30 units (the default compact
   model). Baselines: repeat-last and the lagged ridge.

Beside each error: the mean fit time (s), the readout's weights ``n_weights_`` and, for
the water models, the median stream update (ms per frame, 300-step forecast). Ratios are
to the one-layer row of the same task, measured in the same run. The one-layer rows with
the deep rows' time constants (groups of units leaking at those rates, in one reservoir)
are the control of the multi-timescale deep rows: what the layers add beyond the rates.
"""

import argparse
import time
import warnings

import numpy as np
from sklearn.linear_model import RidgeCV

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.datasets import make_mackey_glass
from sktactile.esn import ESNRegressor
from sktactile.preprocessing import make_windows

# the ridge strengths every ESN row chooses among (held-out, alpha="auto")
_ALPHAS = np.logspace(-9, 3, 25)


def narma10(n_steps, rng):
    u = rng.uniform(0.0, 0.5, size=n_steps)
    y = np.zeros(n_steps)
    for t in range(9, n_steps - 1):
        y[t + 1] = (0.3 * y[t] + 0.05 * y[t] * y[t - 9 : t + 1].sum()
                    + 1.5 * u[t - 9] * u[t] + 0.1)
    return u, y


def nrmse(y, pred):
    return float(np.sqrt(np.mean((pred - y) ** 2)) / np.std(y))


def _draws(make, fit, score, n_draws, grid=None, validate=None):
    """Fit and score ``n_draws`` draws of ``make(seed, **setting)``; with ``grid``, each
    draw's setting is the grid's best by ``validate(make(seed, **setting))`` (a held-out
    part of the training data, never the test part), then refit by ``fit``."""
    errors, times, weights, models, chosen = [], [], [], [], []
    for seed in range(n_draws):
        setting = {}
        if grid:
            scores = [validate(make(seed, **g)) for g in grid]
            setting = grid[int(np.argmin(scores))]
        model = make(seed, **setting)
        t0 = time.perf_counter()
        fit(model)
        times.append(time.perf_counter() - t0)
        errors.append(score(model))
        weights.append(model.n_weights_)
        models.append(model)
        chosen.append(setting)
    return np.array(errors), float(np.mean(times)), int(weights[0]), models


def _grid(deep):
    """The settings each ESN row chooses among on its validation part: input scaling
    and spectral radius, and the scale between layers for a deep reservoir."""
    out = [{"input_scaling": a, "spectral_radius": r}
           for a in (0.05, 0.1, 0.3, 1.0) for r in (0.9, 0.99)]
    if deep:
        out = [dict(g, layer_scaling=c) for g in out for c in (0.1, 0.3, 1.0)]
    return out


def _stream_ms(model, frames):
    stream = model.stream()
    for f in frames[:50]:
        stream.update(f)
    out = []
    for f in frames[50:]:
        t0 = time.perf_counter()
        stream.update(f)
        out.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(out))


def _baseline_rows(train, horizon, score):
    """The rows of the strongest simple baselines on the same windows: the lagged ridge
    (fitted with the training groups) and repeat-last."""
    rows = []
    for name, est in [("lagged ridge", LaggedRidgeForecaster(horizon=horizon)),
                      ("repeat-last", RepeatLastForecaster(horizon=horizon))]:
        t0 = time.perf_counter()
        est.fit(train.X, train.y, **({"groups": train.groups}
                                     if name == "lagged ridge" else {}))
        rows.append((name, np.array([score(est)]), time.perf_counter() - t0,
                     getattr(est, "n_weights_", 0), None))
    return rows


def _print(task, rows, unit):
    print(f"\n{task} ({unit})")
    print(f"{'model':<36}{'error':>9}{'spread':>19}{'/ 1 layer':>11}{'fit s':>8}"
          f"{'weights':>9}{'stream ms':>11}")
    base = next(r[1].mean() for r in rows if r[0].startswith("ESN, 1 layer"))
    for name, err, fit_s, weights, stream_ms in rows:
        spread = f"{err.min():.4f}-{err.max():.4f}" if err.size > 1 else ""
        print(f"{name:<36}{err.mean():>9.4f}{spread:>19}{err.mean() / base:>11.3f}"
              f"{'' if fit_s is None else f'{fit_s:.3f}':>8}"
              f"{'' if weights is None else weights:>9}"
              f"{'' if stream_ms is None else f'{stream_ms:.3f}':>11}")


def bench_narma(n_draws, quick):
    rng = np.random.default_rng(0)
    n_fit, n_test = (2000, 1000) if quick else (4000, 2000)
    u, y = narma10(n_fit + n_test + 200, rng)
    u, y = u[200:], y[200:]  # past the recursion's transient
    U_fit, Y_fit = u[None, :n_fit, None], y[None, :n_fit, None]
    U_all = u[None, :, None]

    def score(model):
        return nrmse(y[n_fit:], model.predict(U_all)[0, n_fit:, 0])

    n_val = n_fit * 3 // 4

    def validate(model):
        model.fit(U_fit[:, :n_val], Y_fit[:, :n_val])
        return nrmse(y[n_val:n_fit], model.predict(U_fit)[0, n_val:, 0])

    rows = []
    configs = [("ESN, 1 layer", {}),
               ("ESN, 1 layer, 4 time consts", {"time_constants": (1.0, 0.5, 0.25, 0.125)}),
               ("deep ESN, 2 layers", {"n_layers": 2}),
               ("deep ESN, 4 layers", {"n_layers": 4}),
               ("deep ESN, 4 layers, 4 time consts",
                {"n_layers": 4, "time_constants": (1.0, 0.5, 0.25, 0.125)})]
    for name, kw in configs:
        err, fit_s, w, _ = _draws(
            lambda seed, kw=kw, **g: ESNRegressor(100, n_warmup=100, alphas=_ALPHAS,
                                                  random_state=seed, **kw, **g),
            lambda m: m.fit(U_fit, Y_fit), score, n_draws, _grid("n_layers" in kw),
            validate)
        rows.append((name, err, fit_s, w, None))
    # the strongest simple baseline: ridge on the last 10 inputs and their products
    lags = np.stack([np.roll(u, k) for k in range(10)], axis=1)
    i, j = np.triu_indices(10)
    F = np.c_[lags, lags[:, i] * lags[:, j]]
    t0 = time.perf_counter()
    ridge = RidgeCV(alphas=np.logspace(-8, 2, 11)).fit(F[100:n_fit], y[100:n_fit])
    fit_s = time.perf_counter() - t0
    rows.append(("ridge on 10 lags + products", np.array([nrmse(
        y[n_fit:], ridge.predict(F[n_fit:]))]), fit_s, F.shape[1] + 1, None))
    _print("NARMA-10, 100 units", rows, "test NRMSE")


def bench_mackey_glass(n_draws, quick):
    n = 3000 if quick else 6000
    s = make_mackey_glass(n + 500)[500:].reshape(-1, 1)
    n_fit = int(0.6 * n)
    train = make_windows(np.array_split(s[:n_fit], 3), n_primer=100, horizon=100, stride=5)
    test = make_windows(s[None, n_fit:], n_primer=100, horizon=100, stride=5)
    sd = float(np.std(s[:n_fit]))

    def score(model):
        return float(np.sqrt(np.mean((model.predict(test.X) - test.y) ** 2)) / sd)

    part = train.groups < 2  # the first two blocks fit, the third validates

    def validate(model):
        model.fit(train.X[part], train.y[part], groups=train.groups[part])
        p = model.predict(train.X[~part])
        return float(np.sqrt(np.mean((p - train.y[~part]) ** 2)))

    rows = []
    for name, kw in [("ESN, 1 layer", {}),
                     ("ESN, 1 layer, 4 time consts",
                      {"time_constants": (1.0, 0.5, 0.25, 0.125)}),
                     ("deep ESN, 2 layers", {"n_layers": 2}),
                     ("deep ESN, 4 layers", {"n_layers": 4}),
                     ("deep ESN, 4 layers, 4 time consts",
                      {"n_layers": 4, "time_constants": (1.0, 0.5, 0.25, 0.125)})]:
        err, fit_s, w, _ = _draws(
            lambda seed, kw=kw, **g: ESNRegressor(100, horizon=100, alphas=_ALPHAS,
                                                  random_state=seed, **kw, **g),
            lambda m: m.fit(train.X, train.y, groups=train.groups), score, n_draws,
            _grid("n_layers" in kw), validate)
        rows.append((name, err, fit_s, w, None))
    rows += _baseline_rows(train, 100, score)
    _print("Mackey-Glass, 100-step forecast, 100 units", rows, "test NRMSE")


def bench_water(n_draws):
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.metrics import cop_error
    from sktactile.preprocessing import TekscanSectioner

    b = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    ch = TekscanSectioner().fit_transform(b.tactile)
    train = make_windows(ch[:2], n_primer=150, horizon=300, stride=10)
    test = make_windows(ch[2:], n_primer=150, horizon=300, stride=10)
    frames = ch[2][:400]

    def score(model):
        return float(cop_error(test.y, model.predict(test.X), sections="palm"))

    rows = []
    for name, kw in [("ESN, 1 layer", {}),
                     ("ESN, 1 layer, 3 time consts", {"time_constants": (1.0, 0.5, 0.25)}),
                     ("deep ESN, 2 layers", {"n_layers": 2}),
                     ("deep ESN, 3 layers", {"n_layers": 3}),
                     ("deep ESN, 3 layers, 3 time consts",
                      {"n_layers": 3, "time_constants": (1.0, 0.5, 0.25)})]:
        err, fit_s, w, models = _draws(
            lambda seed, kw=kw: ESNRegressor(30, horizon=300, random_state=seed, **kw),
            lambda m: m.fit(train.X, train.y, groups=train.groups), score, n_draws)
        rows.append((name, err, fit_s, w, _stream_ms(models[0], frames)))
    rows += _baseline_rows(train, 300, score)
    _print("water, palm CoP, 30 units", rows, "mm")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--tasks", nargs="+", default=["narma", "mackey-glass", "water"])
    args = parser.parse_args()
    n_draws = 3 if args.quick else 5
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    if "narma" in args.tasks:
        bench_narma(n_draws, args.quick)
    if "mackey-glass" in args.tasks:
        bench_mackey_glass(n_draws, args.quick)
    if "water" in args.tasks:
        bench_water(n_draws)
    print(f"\n{n_draws} draws per ESN row; {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
