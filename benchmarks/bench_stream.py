"""Per-frame cost of the real-time path, raw taxels in, forecast (and slip decision) out.

Run: ``python benchmarks/bench_stream.py`` (about a minute on the 2-core machine;
``--frames N`` per measurement, 20,000 by default).

The model is the README's: ``make_pipeline(TekscanSectioner(), ESNRegressor(30,
horizon=300))`` fitted on the water quick set (``fetch_bottle_rotation("water",
n_trials=4, n_rotations=3)``, stride 10, groups by trial); the frames are the raw
counts (1050 taxels, uint16 as a sensor delivers them) of a held-out trial, replayed in
a loop. One thread for BLAS, as in a robot's loop. Printed per path: median, 90th and
99th percentile of one frame, in milliseconds:

1. the loop the real-time page showed before the pipeline streamed (the baseline):
   ``TekscanSectioner.transform(counts[None])`` then ``ESNStream.update``;
2. the sectioner's one-frame form alone (``TekscanSectioner.stream().update``) and
   the ESN update alone (one ``update`` with its 300-step forecast);
3. the pipeline's stream: ``model.stream().update(counts)`` (sectioner + ESN);
4. the same with the interval (``return_interval=True``);
5. the same with the slip rule on the forecast and its interval
   (:func:`sktactile.control.slip_rule` on the palm).

with the ratio of each to the baseline measured in the same run; then, in 5 fresh
processes, the load of the pipeline saved by joblib, its ``stream()`` and its first update
against the median of its later ones (the kernels are loaded from Numba's disk cache at
``stream()``, not at the first frame); last, the lagged ridge's one-window ``predict``
(one BLAS thread for a few windows) quiet and beside another job (a process busy on one
core), against the same product on every BLAS thread.
"""

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits


def _times(fn, frames, n):
    out = np.empty(n)
    m = len(frames)
    for i in range(n):
        frame = frames[i % m]
        t0 = time.perf_counter()
        fn(frame)
        out[i] = time.perf_counter() - t0
    return out * 1e3


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20000)
    args = parser.parse_args()

    from sktactile.control import slip_rule
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.esn import ESNRegressor
    from sktactile.pipeline import make_pipeline
    from sktactile.preprocessing import TekscanSectioner, make_windows

    data = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    w = make_windows(data.tactile, n_primer=150, horizon=300, stride=10)
    train = w.groups < 3
    sectioner = TekscanSectioner().fit(w.X[:1])
    model = make_pipeline(TekscanSectioner(), ESNRegressor(30, horizon=300, random_state=0))
    model.fit(w.X[train], sectioner.transform(w.y[train]),
              esnregressor__groups=w.groups[train])
    counts = np.asarray(data.tactile[3], dtype=np.uint16)  # the held-out trial's raw frames
    n = args.frames

    with threadpool_limits(1):
        esn_stream = model[-1].stream()

        def baseline(frame):
            esn_stream.update(sectioner.transform(frame[None])[0])

        one_frame = model[0].stream()
        channels = np.array([one_frame.update(f).copy() for f in counts[:500]])
        esn_only = model[-1].stream()
        pipe = model.stream()
        pipe_interval = model.stream(coverage=0.9)

        def with_slip(frame):
            forecast, interval = pipe_interval.update(frame, return_interval=True)
            return slip_rule(forecast[:, :3], interval=interval[:, :3])

        rows = [
            ("1. transform(counts[None]) + ESN update (baseline)", _times(baseline, counts, n)),
            ("2. sectioner one-frame form", _times(one_frame.update, counts, n)),
            ("   ESN update with its 300-step forecast", _times(esn_only.update, channels, n)),
            ("3. pipeline stream: sectioner + ESN", _times(pipe.update, counts, n)),
            ("4. pipeline stream + interval",
             _times(lambda f: pipe_interval.update(f, return_interval=True), counts, n)),
            ("5. pipeline stream + interval + slip rule", _times(with_slip, counts, n)),
        ]
    # the stream's forecast is predict's (checked here too)
    pipe.reset()
    for frame in counts[:150]:
        last = pipe.update(frame)
    gap = float(np.max(np.abs(last - model.predict(counts[None, :150])[0])))
    base = float(np.median(rows[0][1]))
    print(f"Per frame, {n} frames each, one BLAS thread (ms); README's model, 1050 raw taxels")
    print(f"{'path':52s} {'median':>8s} {'p90':>8s} {'p99':>8s} {'/ baseline':>10s}")
    for name, t in rows:
        med, p90, p99 = np.percentile(t, [50, 90, 99])
        print(f"{name:52s} {med:8.4f} {p90:8.4f} {p99:8.4f} {med / base:9.2f}x")
    print(f"stream after a 150-frame primer vs predict: largest difference {gap:.1e}")
    _first_update_after_load(model, counts[:300])
    _lagged_ridge_one_window(w, sectioner)


_BUSY = """
import numpy as np
a = np.random.rand(600, 600)
while True:
    a = a @ a
    a /= np.abs(a).max()
"""


def _lagged_ridge_one_window(w, sectioner):
    """The lagged ridge's one-window predict, quiet and beside another job (a process
    multiplying matrices on one core), against its product on every BLAS thread."""
    import os
    import subprocess
    import sys

    from sktactile.baselines import LaggedRidgeForecaster

    train = w.groups < 3
    X, y = sectioner.transform(w.X[train]), sectioner.transform(w.y[train])
    ridge = LaggedRidgeForecaster(horizon=300).fit(X, y, groups=w.groups[train])
    one = X[:1]
    U = (one - ridge.center_) / ridge.scale_
    Z = ridge._features(U, U.shape[1], ridge.n_lags_, None)

    def all_threads(_):
        return Z @ ridge.coef_

    def rows(label, t):
        med, p99 = np.percentile(t, [50, 99])
        print(f"  {label:56s} {med:8.3f} {p99:8.3f}")

    print("Lagged ridge, one window (ms, median and p99 of 500)")
    for load in (False, True):
        # another job: a process multiplying matrices on one core of the two (as a
        # simulation or a search beside the robot's loop)
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
                   MKL_NUM_THREADS="1")
        busy = (subprocess.Popen([sys.executable, "-c", _BUSY], env=env) if load else None)
        try:
            if busy is not None:
                time.sleep(1.0)
            tag = "beside another job" if load else "quiet"
            rows(f"predict ({tag})", _times(ridge.predict, [one], 500))
            rows(f"its product on every BLAS thread ({tag})", _times(all_threads, [one], 500))
        finally:
            if busy is not None:
                busy.kill()


_FRESH = """
import sys, time
t0 = time.perf_counter()
import joblib, numpy as np
model = joblib.load(sys.argv[1])
t1 = time.perf_counter()
stream = model.stream()
t2 = time.perf_counter()
times = []
for frame in np.load(sys.argv[2]):
    a = time.perf_counter()
    stream.update(frame)
    times.append(time.perf_counter() - a)
print(t1 - t0, t2 - t1, times[0], float(np.median(times[10:])))
"""


def _first_update_after_load(model, frames):
    import os
    import subprocess
    import sys
    import tempfile

    import joblib

    with tempfile.TemporaryDirectory() as tmp:
        path, data = os.path.join(tmp, "model.joblib"), os.path.join(tmp, "frames.npy")
        joblib.dump(model, path)
        np.save(data, frames)
        rows = []
        for _ in range(5):
            out = subprocess.run([sys.executable, "-c", _FRESH, path, data], check=True,
                                 capture_output=True, text=True).stdout.split()
            rows.append([float(v) * 1e3 for v in out])
    load, make, first, later = np.median(np.array(rows), axis=0)
    print(f"fresh process (median of 5): load {load:.0f} ms, stream() {make:.0f} ms, first "
          f"update {first:.3f} ms, later updates {later:.3f} ms: first / later "
          f"{first / later:.1f}x")


if __name__ == "__main__":
    main()
