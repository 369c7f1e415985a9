"""Audio-tactile fusion: accuracy on the simulated dataset, and latency of the fused forecast.

Run: ``python benchmarks/bench_fusion.py`` (``--skip-evidence`` for the latency part only;
``--materials water rice`` to restrict the evidence).

Figures printed:

1. Evidence (the paper's Fig. 12), per content of the quick simulated dataset
   (``fetch_bottle_rotation(material, quick=True)``: 2 trials x 2 rotations, 16 kHz audio):
   trial 0 trains, trial 1 is held out. Windows: 150-step primer, 300-step future,
   stride 5; sectioner channels (39), plus a repeat-last-frame baseline. Tactile ESN
   ``n_reservoir=100, leak_rate=0.3, input_scaling=0.3, alpha=1e-2``, no skip
   connections (untuned); audio model
   ``MelSpectrogram(16000 Hz, 0.1 s, overlap 0.5, 32 bands) -> AudioESNForecaster(100
   units, 10 steps, palm channels 0-2)``; weights fitted (least squares). Palm CoP error
   (mm) and palm force error (N), mean over the 300 steps and over the first 10, for the
   tactile-only ESN and the fused model.
2. Latency (medians of repeated runs; the machine is shared, so single timings are noisy):
   one window through ``predict`` (fused vs tactile-only); one stream update (fused:
   tactile frame + 160 audio samples, incremental Mel of the newest frame, audio ESN over
   the clip's 29 frames, blended 300-step rollout; tactile-only: ``ESNStream.update``).
   Goal: <= 2 ms per fused 100 Hz update.
"""

import argparse
import time

import numpy as np
from sklearn.pipeline import Pipeline

from sktactile.esn import AudioESNForecaster, ESNRegressor
from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
from sktactile.metrics import cop_error, force_error
from sktactile.preprocessing import MelSpectrogram, TekscanSectioner

N_PRIMER, HORIZON = 150, 300


def make_model(audio_rate, n_tactile=100, n_audio=100):
    return WeightedFusion(
        # untuned settings that stay bounded on the quick set (skip connections and a small
        # alpha diverge there: see the closing note of issue 6); PSO would tune these
        ESNRegressor(n_reservoir=n_tactile, horizon=HORIZON, leak_rate=0.3, input_scaling=0.3,
                     alpha=1e-2, skip_connections=False, n_warmup=50, strategy="recursive",
                     target="absolute", random_state=0),
        Pipeline(
            [
                ("mel", MelSpectrogram(sample_rate=audio_rate, window_length=0.1, overlap=0.5)),
                (
                    "esn",
                    AudioESNForecaster(
                        n_reservoir=n_audio, horizon=10, channels=(0, 1, 2), alpha=1e-3,
                        random_state=0,
                    ),
                ),
            ]
        ),
        dims=(0, 1, 2),
    )


def load(material):
    from sktactile.datasets import fetch_bottle_rotation

    data = fetch_bottle_rotation(material, quick=True)
    channels = TekscanSectioner().fit_transform(data.tactile.astype(np.float64))
    return channels, data.audio, float(data.audio_rate), float(data.tactile_rate)


def evidence(materials, stride=5):
    print("1. Held-out palm errors, quick simulated dataset (train trial 0, test trial 1)")
    print(f"{'content':>8} {'model':>8} {'CoP mm':>8} {'CoP 1-10':>9} {'force N':>8} "
          f"{'force 1-10':>10}")
    rows = {}
    for material in materials:
        channels, audio, audio_rate, tactile_rate = load(material)
        kw = dict(audio_rate=audio_rate, tactile_rate=tactile_rate, n_primer=N_PRIMER,
                  horizon=HORIZON, stride=stride)
        train = make_audio_tactile_windows(channels[:1], audio[:1], **kw)
        test = make_audio_tactile_windows(channels[1:2], audio[1:2], **kw)
        model = make_model(audio_rate).fit(train.X, train.y)
        fused = model.predict(test.X)
        tactile = model.tactile_estimator_.predict(test.X.tactile)
        rows[material] = {}
        last = np.repeat(test.X.tactile[:, -1:], HORIZON, axis=1)
        for name, pred in (("last", last), ("tactile", tactile), ("fused", fused)):
            r = (
                cop_error(test.y, pred, sections="palm"),
                cop_error(test.y[:, :10], pred[:, :10], sections="palm"),
                force_error(test.y, pred, sections="palm"),
                force_error(test.y[:, :10], pred[:, :10], sections="palm"),
            )
            rows[material][name] = r
            print(f"{material:>8} {name:>8} {r[0]:8.3f} {r[1]:9.3f} {r[2]:8.4f} {r[3]:10.4f}")
        print(f"{'':>8} weights (mean per dim x, y, force): "
              f"{np.round(model.weights_.mean(axis=0), 2).tolist()}")
    return rows


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def latency(repeat=200):
    rng = np.random.RandomState(0)
    audio_rate, spt = 16000.0, 160
    n_steps = 700
    t = np.arange(n_steps) / 100
    trials = np.stack([np.c_[[np.sin(2 * t + k + p) for k in range(39)]].T for p in (0, 1)])
    audio = (0.1 * rng.randn(2, n_steps * spt)).astype(np.float32)
    w = make_audio_tactile_windows(trials, audio, audio_rate=audio_rate, n_primer=N_PRIMER,
                                   horizon=HORIZON, stride=10)
    model = make_model(audio_rate).fit(w.X, w.y)
    tactile = model.tactile_estimator_
    one = w.X[:1]
    model.predict(one), tactile.predict(one.tactile)  # compile
    t_fused = median_time(lambda: model.predict(one), repeat)
    t_tact = median_time(lambda: tactile.predict(one.tactile), repeat)
    print("\n2. Latency (medians; shared machine, noisy), 39 channels, tactile ESN 100 units,")
    print("   audio ESN 100 units over 29 Mel frames of 32 bands, 300-step forecast")
    print(f"   predict, one window : fused {1e3 * t_fused:7.3f} ms   tactile-only "
          f"{1e3 * t_tact:7.3f} ms   ratio {t_fused / t_tact:5.2f}")
    trial, track = trials[0], audio[0]
    fs, ts = model.stream(), tactile.stream()
    for k in range(N_PRIMER):  # fill the audio buffer
        fs.update(trial[k], track[k * spt : (k + 1) * spt])
        ts.update(trial[k])
    times_f, times_t = [], []
    for k in range(N_PRIMER, N_PRIMER + repeat):
        frame, chunk = trial[k % n_steps], track[(k % n_steps) * spt : (k % n_steps + 1) * spt]
        t0 = time.perf_counter()
        fs.update(frame, chunk)
        times_f.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ts.update(frame)
        times_t.append(time.perf_counter() - t0)
    mf, mt = np.median(times_f), np.median(times_t)
    print(f"   stream update       : fused {1e3 * mf:7.3f} ms   tactile-only {1e3 * mt:7.3f} ms"
          f"   ratio {mf / mt:5.2f}   (goal fused <= 2 ms: {'met' if mf <= 2e-3 else 'NOT met'})")
    print(f"   fused update p90    : {1e3 * np.percentile(times_f, 90):7.3f} ms")
    return t_fused, t_tact, mf, mt


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-evidence", action="store_true")
    parser.add_argument("--materials", nargs="+", default=["water", "slurry", "rice", "gummies"])
    parser.add_argument("--repeat", type=int, default=200)
    args = parser.parse_args()
    if not args.skip_evidence:
        evidence(args.materials)
    latency(args.repeat)


if __name__ == "__main__":
    main()
