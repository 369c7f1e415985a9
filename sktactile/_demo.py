"""The main job: forecast the palm's touch signals 3 s ahead on the simulated bottle data.

On a small built-in dataset (the MuJoCo bottle-rotation scene, water, 4 trials x 3
rotations; simulated once, in seconds, then cached under ``get_data_home()``), fit the
tactile ESN on two trials, forecast every held-out window of the other two 300 steps ahead, print the
palm's CoP and force errors against the strongest simple baselines (repeat-last, the
lagged ridge) and the paper's linear predictor, and save a figure.
"""

import os
import time

import numpy as np


def _log(msg, t0):
    print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", flush=True)


def _one_window_ms(model, X1, repeats=50):
    """Median time of ``model.predict`` on one window, in ms."""
    model.predict(X1)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        model.predict(X1)
        times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e3


def run_demo(output="sktactile-demo", random_state=0, plot=True, material="water"):
    """Run the forecasting demo and return its errors as a dict."""
    from sktactile.baselines import (
        LaggedRidgeForecaster,
        LinearExtrapolationForecaster,
        RepeatLastForecaster,
    )
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.experiments._studies import make_esn, palm_errors
    from sktactile.preprocessing import TekscanSectioner, make_windows

    t0 = time.perf_counter()
    _log(f"loading the simulated dataset ({material}, 4 trials x 3 rotations; simulated "
         "with MuJoCo on first use)", t0)
    bunch = fetch_bottle_rotation(material, n_trials=4, n_rotations=3,
                                  random_state=random_state, verbose=True)
    channels = TekscanSectioner().fit_transform(bunch.tactile)  # (trials, frames, 39)
    _log(f"{bunch.tactile.shape[0]} trials of {bunch.tactile.shape[1]} frames x 1050 taxels "
         "-> 39 channels (CoP x/y in mm and force in N of 13 hand sections)", t0)
    train = make_windows(channels[:2], n_primer=150, horizon=300, stride=5)
    test = make_windows(channels[2:], n_primer=150, horizon=300, stride=5)
    _log(f"{len(train.X)} training and {len(test.X)} held-out windows: 1.5 s primer, "
         "3 s forecast", t0)

    # the library's default forecaster: direct strategy, ridge alpha chosen from the data
    # alpha held out by trial: the windows of one trial overlap, holding them out against
    # each other would leak
    esn = make_esn({}, random_state, strategy="direct").fit(train.X, train.y,
                                                            groups=train.groups)
    _log(f"fitted the 30-unit ESN (direct strategy, alpha {esn.alpha_:g} chosen by "
         f"cross-validation; readout factored into {esn.horizon_rank_} shapes over the "
         f"horizon and rank {esn.readout_rank_}: {esn.n_weights_:,} weights)", t0)
    esn.predict(test.X[:1])  # compiles the Numba kernels on first use (cached on disk)
    t1 = time.perf_counter()
    pred = esn.predict(test.X)
    per_window = (time.perf_counter() - t1) / len(test.X)
    _log(f"forecast {len(test.X)} windows 300 steps ahead ({per_window * 1e3:.2f} ms each)", t0)

    models = {
        "esn_30": esn,
        "lagged_ridge": LaggedRidgeForecaster(horizon=300).fit(train.X, train.y,
                                                              groups=train.groups),
        "repeat_last": RepeatLastForecaster(horizon=300).fit(train.X),
        "linear_10ms": LinearExtrapolationForecaster(1, horizon=300).fit(train.X),
    }
    preds = {name: pred if name == "esn_30" else m.predict(test.X) for name, m in models.items()}
    results = {name: {**palm_errors(test.y, p), "weights": int(models[name].n_weights_),
                      "one_window_ms": _one_window_ms(models[name], test.X[:1])}
               for name, p in preds.items()}
    last, ridge = preds["repeat_last"], preds["lagged_ridge"]
    first = {name: palm_errors(test.y[:, :1], p[:, :1])["cop_error_mm"]
             for name, p in (("esn_30", pred), ("repeat_last", last))}
    print("\nPalm errors over the 300 forecast steps (mean +- std over windows and steps), "
          "readout weights and the time of predict on one window:")
    print(f"  {'model':<12} {'CoP (mm)':>16} {'force (N)':>16} {'weights':>10} {'1 window':>10}")
    for name, r in results.items():
        print(f"  {name:<12} {r['cop_error_mm']:8.2f} +- {r['cop_error_std']:5.2f} "
              f"{r['force_error_n']:8.2f} +- {r['force_error_std']:5.2f} "
              f"{r['weights']:>10,} {r['one_window_ms']:>7.3f} ms")
    print(f"ESN / repeat-last on the palm CoP: "
          f"{results['esn_30']['cop_error_mm'] / results['repeat_last']['cop_error_mm']:.2f}; "
          f"first step: ESN {first['esn_30']:.2f} mm, repeat-last {first['repeat_last']:.2f} mm")
    if plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no figure (pip install 'sktactile[plot]').")
        else:
            os.makedirs(output, exist_ok=True)
            k = len(test.X) // 2
            t = np.arange(-150, 300) / 100.0
            fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
            labels = ("palm CoP x (mm)", "palm CoP y (mm)", "palm force (N)")
            for c, ax in enumerate(axes):
                ax.plot(t, np.r_[test.X[k, :, c], test.y[k, :, c]], "k", label="simulated")
                ax.plot(t[150:], pred[k, :, c], "C3", label="ESN forecast")
                ax.plot(t[150:], ridge[k, :, c], "C0--", lw=0.8, label="lagged ridge")
                ax.axvline(0, color="0.5", lw=0.8)
                lo, hi = np.percentile(np.r_[test.X[k, :, c], test.y[k, :, c]], [0, 100])
                pad = 0.3 * (hi - lo + 1e-9)
                ax.set(ylabel=labels[c], ylim=(lo - pad, hi + pad))
            axes[0].legend(loc="upper left", ncol=3, fontsize=8)
            axes[-1].set_xlabel("time from the end of the primer (s)")
            fig.suptitle(f"{material}: 3 s open-loop forecast of a held-out window")
            fig.tight_layout()
            path = os.path.join(output, "forecast.png")
            fig.savefig(path, dpi=100)
            plt.close(fig)
            _log(f"saved {path}", t0)
    return results
