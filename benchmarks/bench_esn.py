"""ESNRegressor speed and accuracy, against reservoirpy 0.4.2 and a naive NumPy loop.

Run: ``python benchmarks/bench_esn.py`` (``--quick`` times reservoirpy on 400 windows and
extrapolates to 4000; ``--skip-reservoirpy`` if it is not installed:
``pip install -e ".[benchmark]"``).

Figures printed:

1. 4000 windows of 39 quasi-periodic channels at 100 Hz, ``n_reservoir=30``,
   ``connectivity=0.1``: 150-step primer + 300-step open-loop forecast by the recursive
   strategy (``strategy="recursive"``, the paper's rollout). Seconds for all
   windows with sktactile's ``predict``, a naive batched NumPy loop and reservoirpy
   (reset, run the primer, then ``step`` 299 times per window); ratios.
2. Size and latency of the defaults, fitted on the main job's split of the simulated
   water set (39 channels, 150-step primers, 300-step forecasts): the main job's 30-unit
   ``ESNRegressor(30, horizon=300)`` and ``ESNRegressor(horizon=300)`` (100 units), each
   beside the same model with the full (dense) readout, and the paper's recursive ESN:
   readout rank, readout weights, pickled bytes, ``predict`` on one window, one
   ``stream().update`` with its 300-step forecast (medians; 90th percentiles after),
   ``predict`` on 4000 windows; the ratios compact / dense against the goals, and
   reservoirpy's step loop (section 1) against the 30-unit direct default. 2c. When a
   stream is warm: a held-out trial fed frame by frame from a reset.
3. Mackey-Glass (tau=17, 500 units, leak 0.5, spectral radius 0.99, input scaling 0.5,
   connectivity 0.1, alpha 1e-8, warm-up 100, 10,000 training steps, 500 generated):
   NRMSE over the first 84 generated steps (RMSE / std of the series), mean of 5 reservoir
   draws (``random_state`` / ``seed`` 0-4) with their range,
   for the recursive strategy; the same reservoirs forecasting by the direct strategy
   (``alpha="auto"``, 500 steps, the default factored readout and the full one).
   sktactile standardises the input itself; reservoirpy gets the series rescaled to
   [-1, 1] as in its tutorials.
"""

import argparse
import pickle
import time

import numpy as np

from sktactile.datasets._synthetic import make_mackey_glass, make_quasi_periodic
from sktactile.esn import ESNRegressor
from sktactile.preprocessing import make_windows


def naive_numpy_forecast(esn, X, horizon):
    """The straightforward batched loop: one step at a time for all windows, no tricks."""
    U = (X - esn.center_) / esn.scale_
    W, W_in, b, a = esn.W_, esn.W_in_, esn.bias_, esn.leak_rates_
    Wout = esn.readout_
    x = np.zeros((U.shape[0], W.shape[0]))
    for t in range(U.shape[1]):
        x = (1 - a) * x + a * np.tanh(U[:, t] @ W_in.T + x @ W.T + b)
    u = U[:, -1]
    out = []
    for _ in range(horizon):
        y = np.hstack([np.ones((x.shape[0], 1)), x, u]) @ Wout
        out.append(y)
        x = (1 - a) * x + a * np.tanh(y @ W_in.T + x @ W.T + b)
        u = y
    return np.stack(out, axis=1) * esn.scale_ + esn.center_


def reservoirpy_forecast(model, X, horizon):
    out = np.empty((X.shape[0], horizon, X.shape[2]))
    for i in range(X.shape[0]):
        model.reset()
        y = model.run(X[i])[-1]
        out[i, 0] = y
        for h in range(1, horizon):
            y = model.step(y)
            out[i, h] = y
    return out


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def water_windows():
    """The main job's split: the simulated water set, trials 0-1 fit, 2-3 held out."""
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner

    b = fetch_bottle_rotation("water", n_trials=4, n_rotations=3, random_state=0)
    ch = TekscanSectioner().fit_transform(b.tactile)
    return (make_windows(ch[:2], n_primer=150, horizon=300, stride=5),
            make_windows(ch[2:], n_primer=150, horizon=300, stride=5))


# The defaults (the main job's 30-unit ESN and ESNRegressor(horizon=300)), each beside the
# same model with the dense readout that was the default before the compact one, and the
# paper's recursive ESN.
DEFAULTS = {
    "ESNRegressor(30), direct": lambda: ESNRegressor(30, horizon=300, random_state=0),
    "  the same, dense readout (30)": lambda: ESNRegressor(30, horizon=300, readout_rank=None,
                                                           horizon_rank=None, random_state=0),
    "ESNRegressor(100), direct": lambda: ESNRegressor(horizon=300, random_state=0),
    "  the same, dense readout (100)": lambda: ESNRegressor(horizon=300, readout_rank=None,
                                                            horizon_rank=None, random_state=0),
    "ESNRegressor(30), recursive (paper's)": lambda: ESNRegressor(
        30, horizon=300, strategy="recursive", target="absolute", n_warmup=50, random_state=0),
}


def warm_up(train, n_primer):
    """When a stream is warm: a held-out water trial fed frame by frame from a reset.

    At frame t the stream's forecast is ``predict`` on all the frames since the reset;
    the model was fitted on primers of ``n_primer`` frames from a zero state. Printed: the
    stream's palm CoP error over the 300 steps against the truth, and (from t =
    n_primer) how far it is from ``predict`` on the last ``n_primer`` frames, the
    training condition.
    """
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.metrics import cop_error
    from sktactile.preprocessing import TekscanSectioner

    b = fetch_bottle_rotation("water", n_trials=4, n_rotations=3, random_state=0)
    trial = TekscanSectioner().fit_transform(b.tactile)[2]  # a held-out trial
    print("\n== 2c. when a stream is warm: a held-out trial from a reset, 30-unit default ==")
    for name, est in (("direct", ESNRegressor(30, horizon=300, random_state=0)),
                      ("recursive", ESNRegressor(30, horizon=300, strategy="recursive",
                                                 random_state=0))):
        est.fit(train.X, train.y)
        stream = est.stream()
        rows = []
        for t, frame in enumerate(trial[:-300], start=1):
            forecast = stream.update(frame)
            if t in (1, 5, 10, 25, 50, 100, 150, 200, 300, 450, 600):
                truth = trial[t : t + 300]
                err = float(cop_error(truth[None], forecast[None], sections="palm"))
                gap = "-"
                if t >= n_primer:
                    ref = est.predict(trial[t - n_primer : t][None])[0]
                    gap = f"{np.max(np.abs(forecast - ref) / est.scale_):.2e}"
                rows.append(f"{t}: {err:.2f} mm ({gap})")
        print(f"  {name}: frames since reset: palm CoP error (largest gap to predict on the "
              f"last {n_primer} frames, in training std)")
        print("    " + ", ".join(rows))


def size_and_latency(est, X, X4000):
    """Rank, readout weights, pickled bytes and latencies of a fitted forecaster."""
    est.predict(X[:2])  # compile the kernels once
    one = median_time(lambda: est.predict(X[:1]), 300)
    stream = est.stream()
    for frame in X[0]:
        stream.update(frame)
    times = []
    for frame in np.concatenate([X[1], X[2]]):
        t0 = time.perf_counter()
        stream.update(frame)
        times.append(time.perf_counter() - t0)
    return {
        "rank": getattr(est, "readout_rank_", "-"),
        "weights": est.n_weights_,
        "bytes": len(pickle.dumps(est)),
        "one": one,
        "stream": float(np.median(times)),
        "stream_p90": float(np.percentile(times, 90)),
        "batch": median_time(lambda: est.predict(X4000), 3),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--skip-reservoirpy", action="store_true")
    args = parser.parse_args()
    rpy = None
    if not args.skip_reservoirpy:
        from reservoirpy.nodes import Reservoir, Ridge

        rpy = (Reservoir, Ridge)

    # ---------------------------------------------------------------- 1. throughput
    n_primer, horizon, n_windows = 150, 300, 4000
    trials = make_quasi_periodic(10, 6200, random_state=0)
    w = make_windows(trials, n_primer=n_primer, horizon=horizon, stride=14)
    X_all, y_all = w.X, w.y
    X, y = X_all[:n_windows], y_all[:n_windows]
    assert X.shape == (n_windows, n_primer, 39), X.shape
    esn = ESNRegressor(
        30,
        connectivity=0.1,
        spectral_radius=0.9,
        leak_rate=0.5,
        input_scaling=0.3,
        alpha=1e-4,
        n_warmup=20,
        horizon=horizon,
        strategy="recursive",  # the paper's rollout, the one reservoirpy and the loop run
        target="absolute",
        random_state=0,
    ).fit(X[:2000], y[:2000])
    esn.predict(X[:2])  # compile the kernels once
    esn.predict(X[:64])
    t_sk = median_time(lambda: esn.predict(X), 3)
    t_naive = median_time(lambda: naive_numpy_forecast(esn, X, horizon), 3)
    np.testing.assert_allclose(
        esn.predict(X[:100]), naive_numpy_forecast(esn, X[:100], horizon), rtol=1e-7, atol=1e-7
    )
    flops = 2 * n_windows * (n_primer * 30 * 69 + horizon * (30 * 69 + 70 * 39))
    print(
        "== 1. 4000 windows, 150-step primer + 300-step open-loop forecast, 39 channels, "
        "30 units =="
    )
    print(f"sktactile ESNRegressor.predict : {t_sk:8.3f} s  ({flops / t_sk / 1e9:.1f} GFLOP/s)")
    print(f"naive batched numpy loop       : {t_naive:8.3f} s  (ratio {t_naive / t_sk:.1f}x)")
    if rpy is not None:
        Reservoir, Ridge = rpy
        model = Reservoir(
            30, lr=0.5, sr=0.9, input_scaling=0.3, rc_connectivity=0.1, seed=0
        ) >> Ridge(ridge=1e-4)
        model.fit(X[:200, :-1], X[:200, 1:], warmup=20)
        n_rpy = 400 if args.quick else n_windows
        t0 = time.perf_counter()
        reservoirpy_forecast(model, X[:n_rpy], horizon)
        t_rpy = (time.perf_counter() - t0) * n_windows / n_rpy
        note = f" (timed on {n_rpy}, scaled)" if n_rpy != n_windows else ""
        print(
            f"reservoirpy 0.4.2 step loop    : {t_rpy:8.3f} s{note}  "
            f"(ratio {t_rpy / t_sk:.1f}x, goal >= 30x)"
        )
        print(f"reservoirpy per window         : {t_rpy / n_windows * 1e3:8.3f} ms")

    # ---------------------------------------------------------------- 2. size and latency
    print("\n== 2. size and latency of the defaults: 39 channels, 150-step primer, 300-step "
          "forecast, fitted on the main job's water windows ==")
    train, test = water_windows()
    X4000 = np.resize(test.X, (n_windows,) + test.X.shape[1:])
    rows = {}
    for name, make in DEFAULTS.items():
        est = make().fit(train.X, train.y)
        rows[name] = size_and_latency(est, test.X, X4000)
    print(f"  {'model':<40} {'rank':>5} {'weights':>10} {'pickled':>9} {'1 window':>9} "
          f"{'stream':>9} {'4000 windows':>12}")
    for name, r in rows.items():
        print(f"  {name:<40} {r['rank']:>5} {r['weights']:>10,} {r['bytes'] / 1e6:>6.2f} MB "
              f"{r['one'] * 1e3:>6.3f} ms {r['stream'] * 1e3:>6.3f} ms {r['batch']:>10.3f} s")
    print("  (medians: predict on one window, one stream update with its 300-step forecast; "
          "stream 90th percentiles: "
          + ", ".join(f"{r['stream_p90'] * 1e3:.3f}" for r in rows.values()) + " ms)")
    for units, goals in ((30, (0.3, 0.5, None)), (100, (0.5, 1.0, 5.0))):
        compact, dense = rows[f"ESNRegressor({units}), direct"], rows[f"  the same, dense readout"
                                                                       f" ({units})"]
        print(f"  {units} units, compact / dense readout: weights "
              f"{compact['weights'] / dense['weights']:.3f} (goal <= 0.1), pickled "
              f"{compact['bytes'] / dense['bytes']:.3f}, one window "
              f"{compact['one'] / dense['one']:.2f}, stream {compact['stream'] / dense['stream']:.2f}"
              f"; goals: stream <= {goals[0]} ms, one window <= {goals[1]} ms"
              + (f", pickled <= {goals[2]} MB" if goals[2] else ""))
    if rpy is not None:
        t_main = rows["ESNRegressor(30), direct"]["batch"]
        print(f"  reservoirpy's step loop (section 1) / the 30-unit direct default, 4000 windows: "
              f"{t_rpy / t_main:.1f}x (goal >= 30x)")

    # ---------------------------------------------------------------- 2c. warm-up
    warm_up(train, test.X.shape[1])

    # ---------------------------------------------------------------- 3. Mackey-Glass
    series = make_mackey_glass(10_500, n_discard=200)
    train, test = series[:10_000], series[10_000:10_500]
    std = float(series.std())
    ours, theirs = [], []
    for seed in range(5):
        mg = ESNRegressor(
            500,
            leak_rate=0.5,
            spectral_radius=0.99,
            input_scaling=0.5,
            connectivity=0.1,
            alpha=1e-8,
            n_warmup=100,
            horizon=500,
            strategy="recursive",
            target="absolute",
            random_state=seed,
        ).fit(train)
        pred = mg.predict(train)
        ours.append(np.sqrt(np.mean((pred[:84] - test[:84]) ** 2)) / std)
        if rpy is not None:
            # reservoirpy's own Mackey-Glass tutorials rescale the series to [-1, 1] (it has
            # no input standardisation; on the raw series its generation diverges)
            Reservoir, Ridge = rpy
            lo, hi = float(series.min()), float(series.max())
            norm = 2 * (train - lo) / (hi - lo) - 1
            model = Reservoir(
                500, lr=0.5, sr=0.99, input_scaling=0.5, rc_connectivity=0.1, seed=seed
            ) >> Ridge(ridge=1e-8)
            model.fit(norm[:-1], norm[1:], warmup=100)
            gen = (reservoirpy_forecast(model, norm[None], 500)[0] + 1) / 2 * (hi - lo) + lo
            theirs.append(np.sqrt(np.mean((gen[:84] - test[:84]) ** 2)) / std)
    # the direct strategy on the same task: the same reservoirs, alpha="auto", every step
    # of the series with 500 after it is a training window
    direct = {"direct, default readout": {}, "direct, full readout":
              {"readout_rank": None, "horizon_rank": None}}
    direct_errors = {name: [] for name in direct}
    for seed in range(5):
        for name, extra in direct.items():
            mg = ESNRegressor(500, leak_rate=0.5, spectral_radius=0.99, input_scaling=0.5,
                              connectivity=0.1, n_warmup=100, horizon=500, random_state=seed,
                              **extra).fit(train)
            pred = mg.predict(train)
            direct_errors[name].append(np.sqrt(np.mean((pred[:84] - test[:84]) ** 2)) / std)
    def five(errors):
        return (f"{np.mean(errors):.3e} (the draws {np.min(errors):.2e}-{np.max(errors):.2e}; "
                f"per seed {np.round(errors, 6).tolist()})")

    print("\n== 3. Mackey-Glass, NRMSE over 84 generated steps, mean of 5 reservoir draws ==")
    print(f"sktactile recursive  : {five(ours)} (goal <= 7e-4)")
    for name, errors in direct_errors.items():
        print(f"sktactile {name:<11}: {five(errors)} (ratio to recursive "
              f"{np.mean(errors) / np.mean(ours):.2f}x)")
    if theirs:
        print(f"reservoirpy          : {five(theirs)} (ratio "
              f"{np.mean(theirs) / np.mean(ours):.2f}x)")

if __name__ == "__main__":
    main()
