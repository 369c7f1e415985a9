"""The main job: fit a tactile ESN, forecast held-out windows 3 s ahead, report errors."""

import os
import time

import numpy as np


def _log(msg, t0):
    print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)


def _windows(trials, n_primer, horizon, stride):
    X, y, g = [], [], []
    for i, trial in enumerate(trials):
        for s in range(0, trial.shape[0] - n_primer - horizon + 1, stride):
            X.append(trial[s : s + n_primer])
            y.append(trial[s + n_primer : s + n_primer + horizon])
            g.append(i)
    return np.asarray(X), np.asarray(y), np.asarray(g)


def run_demo(output="sktactile-demo", random_state=0, plot=True):
    """Run the forecasting demo and return its errors as a dict."""
    from sktactile.datasets._synthetic import make_quasi_periodic
    from sktactile.esn import ESNRegressor

    t0 = time.perf_counter()
    n_primer, horizon = 150, 300
    _log("making 8 trials of 39 quasi-periodic tactile-like channels (100 Hz, 3 s period)", t0)
    trials = make_quasi_periodic(8, 3000, random_state=random_state)
    X_tr, y_tr, _ = _windows(trials[:4], n_primer, horizon, stride=10)
    X_te, y_te, _ = _windows(trials[4:], n_primer, horizon, stride=10)
    _log(f"{len(X_tr)} training and {len(X_te)} test windows of {n_primer} + {horizon} steps", t0)

    esn = ESNRegressor(
        n_reservoir=300, spectral_radius=0.9, leak_rate=0.3, input_scaling=0.3,
        alpha=1e-4, n_warmup=50, horizon=horizon, random_state=random_state,
    )
    esn.fit(X_tr, y_tr)
    _log("fitted the ESN (300 units)", t0)
    t1 = time.perf_counter()
    pred = esn.predict(X_te)
    per_window = (time.perf_counter() - t1) / len(X_te)
    _log(f"forecast {len(X_te)} test windows 3 s ahead ({per_window * 1e3:.2f} ms per window)", t0)

    # Baseline: extrapolate the slope of the last 10 steps of each primer.
    slope = (X_te[:, -1] - X_te[:, -11]) / 10.0
    steps = np.arange(1, horizon + 1)[None, :, None]
    linear = X_te[:, -1:, :] + slope[:, None, :] * steps
    last = np.repeat(X_te[:, -1:, :], horizon, axis=1)

    def rmse(p):
        return float(np.sqrt(np.mean((p - y_te) ** 2)))

    results = {"esn": rmse(pred), "linear_10_steps": rmse(linear), "repeat_last": rmse(last)}
    print("\nRMSE over 300 forecast steps (signal std %.2f):" % float(y_te.std()))
    for name, value in results.items():
        print(f"  {name:<16} {value:8.4f}")
    if plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no figure (pip install 'sktactile[plot]').")
        else:
            os.makedirs(output, exist_ok=True)
            fig, ax = plt.subplots(figsize=(8, 3))
            t = np.arange(-n_primer, horizon) / 100.0
            ax.plot(t, np.r_[X_te[0, :, 0], y_te[0, :, 0]], "k", label="truth")
            ax.plot(t[n_primer:], pred[0, :, 0], "C3", label="ESN forecast")
            ax.plot(t[n_primer:], linear[0, :, 0], "C0--", label="linear (10 steps)")
            ax.axvline(0, color="0.5", lw=0.8)
            ax.set(xlabel="time from end of primer (s)", ylabel="channel 0", ylim=(
                y_te[0, :, 0].min() - 1, y_te[0, :, 0].max() + 1))
            ax.legend(loc="upper right")
            fig.tight_layout()
            path = os.path.join(output, "forecast.png")
            fig.savefig(path, dpi=100)
            plt.close(fig)
            _log(f"saved {path}", t0)
    return results
