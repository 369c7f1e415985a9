"""Calibrated forecast intervals: coverage by lead time, width, MAPIE, and the adaptive stream.

Run: ``pip install -e ".[benchmark]" && python benchmarks/bench_intervals.py``
(``--quick``: fewer windows and training sets, a few minutes; ``--skip-real``: the
simulated set and the drifting series only; ``--no-mapie``: without the comparison;
``--costs``: the times of fit, predict and a stream update with and without intervals;
``--slip``: the slip study with the interval rule beside the point rule, MuJoCo,
``--risk``: its risk, ``--slip-horizons``: its horizons in ms; ``--only
water,real,drift,costs,slip``: those sections only).

What it measures, for ``ESNRegressor(100, horizon=H, alpha_per_step=True)`` (the
default direct strategy with ``alpha="auto"``, as in ``bench_forecast_quality.py``)
fitted with the ``groups`` of its windows (each window's trial, recording or block of
the series: the calibration holds out whole groups):

1. ``water``: the simulated bottle set ``fetch_bottle_rotation("water", n_trials=8,
   n_rotations=3)``, 39 sectioner channels, 1.5 s primers, 3 s forecasts. The ESN is
   fitted on the first 2, 3 and 4 trials and tested on the same held-out trials 4-7;
   also the split of ``bench_forecast_quality.py`` (``n_trials=4``: trials 0-1 fit, 2-3
   held out), and the calibration by windows (no groups: ``cv`` contiguous blocks of
   windows) beside the one by trials. The channels that never vary (9 of the 39: the
   sections without contact, whose values move by rounding only) are left out of the
   coverage and the width.
2. The real series of ``bench_forecast_quality.py`` (``watch``, ``seismogram``,
   ``weather``), their windows and splits (its loaders).
3. A drifting series: a smooth two-channel signal whose noise doubles and whose level
   shifts in the test part, streamed frame by frame with the static interval
   (``stream(coverage=c)``) and the adapted one (``stream(coverage=c,
   adaptation_rate=0.02)``, adaptive conformal inference per lead time); the
   ``weather`` test year streamed the same way (autumn and winter after a fit on spring
   and summer); and the end of the ``seismogram`` record, calmer than its first 60 %.

4. (``--slip``) The slip study of the paper's Table IV
   (:func:`sktactile.experiments.slip_anticipation_study`): early, on-time and late
   closings of the controller on the point forecast and of the one on the interval
   (``SlipController(..., risk=0.05)``), at 10, 30 and 50 ms, on the same test trials.

For each, the coverage of the held-out values by their interval at 0.8 and 0.9 in each
decile of lead times (steps ``1 .. H/10``, ...), the largest deviation from the nominal
coverage over the deciles, and the mean width (in training standard deviations of each
channel). MAPIE (``SplitConformalRegressor(prefit=True)``, absolute conformity score,
one per forecast step and channel: MAPIE's regressors take one target) is given the
same point forecasts and the same calibration data: the held-out errors the ESN's
calibration was built from. Install MAPIE for the benchmark only (``pip install
mapie``, in the ``benchmark`` extra).
"""

import argparse
import contextlib
import os
import sys
import time
import warnings

import numpy as np

from sktactile.esn import ESNRegressor
from sktactile.preprocessing import make_windows
from sktactile.utils import _conformal as conformal

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

COVERAGES = (0.8, 0.9)


# ----------------------------------------------------------------------------- helpers
@contextlib.contextmanager
def captured_residuals():
    """The held-out errors a fit builds its calibration from (for MAPIE)."""
    seen = []
    original = conformal.ConformalCalibration.from_residuals.__func__

    def spy(cls, residuals):
        seen.append(np.array(residuals, dtype=float))
        return original(cls, residuals)

    conformal.ConformalCalibration.from_residuals = classmethod(spy)
    try:
        yield seen
    finally:
        conformal.ConformalCalibration.from_residuals = classmethod(original)


def by_decile(y, intervals, channels):
    """Coverage per decile of lead times: (10,) (the channels ``channels`` only)."""
    inside = (y >= intervals[..., 0]) & (y <= intervals[..., 1])
    inside = inside[:, :, channels]
    H = y.shape[1]
    edges = np.linspace(0, H, 11).round().astype(int)
    return np.array([inside[:, a:b].mean() for a, b in zip(edges[:-1], edges[1:], strict=True)])


def mean_width(intervals, scale, channels):
    w = (intervals[..., 1] - intervals[..., 0]) / scale
    return float(w[:, :, channels].mean())


def mapie_intervals(residuals, point, coverages):
    """MAPIE's split conformal intervals around ``point`` (n, H, C) from the held-out
    errors ``residuals`` (m, H, C), one regressor per step and channel."""
    from mapie.regression import SplitConformalRegressor
    from sklearn.base import BaseEstimator, RegressorMixin

    class PassThrough(RegressorMixin, BaseEstimator):
        """The point forecast is the feature: MAPIE sees our forecasts as its own."""

        def fit(self, X, y):
            self.n_features_in_ = 1
            return self

        def predict(self, X):
            return np.asarray(X)[:, 0]

    est = PassThrough().fit(np.zeros((2, 1)), np.zeros(2))
    n, H, C = point.shape
    out = np.empty((n, H, C, len(coverages), 2))
    zeros = np.zeros((residuals.shape[0], 1))
    for h in range(H):
        for c in range(C):
            m = SplitConformalRegressor(est, confidence_level=list(coverages), prefit=True)
            # the held-out forecast is 0 + error: the absolute score |y - 0| is |error|
            m.conformalize(zeros, residuals[:, h, c])
            _, pis = m.predict_interval(point[:, h, c : c + 1], allow_infinite_bounds=True)
            out[:, h, c, :, 0] = pis[:, 0, :]
            out[:, h, c, :, 1] = pis[:, 1, :]
    return out


def report(name, y, ours, theirs, scale, channels):
    """Print the rows of one task; return them."""
    rows = []
    for j, c in enumerate(COVERAGES):
        for method, iv in (("sktactile", ours), ("mapie", theirs)):
            if iv is None:
                continue
            cov = by_decile(y, iv[..., j, :], channels)
            rows.append({"task": name, "method": method, "coverage": c,
                         "by_decile": cov.round(3).tolist(),
                         "worst_gap": float(np.max(np.abs(cov - c))),
                         "mean": float(cov.mean()),
                         "width": mean_width(iv[..., j, :], scale, channels)})
    for r in rows:
        print(f"  {r['task']:<26} {r['method']:<9} {r['coverage']:.1f}  "
              + " ".join(f"{v:.3f}" for v in r["by_decile"])
              + f"  | worst {r['worst_gap']:.3f}  mean {r['mean']:.3f}  width {r['width']:.3f}")
    return rows


def header():
    print(f"  {'task':<26} {'method':<9} cov  coverage by lead-time decile (1st .. 10th)"
          "                      | worst gap, mean coverage, mean width (train std)")


def esn(H):
    return ESNRegressor(100, horizon=H, alpha_per_step=True, random_state=0)


def evaluate(name, est, Xtr, ytr, groups, Xte, yte, scale, channels, use_mapie):
    with captured_residuals() as seen:
        est.fit(Xtr, ytr, groups=groups)
    ours = est.predict_interval(Xte, COVERAGES)
    theirs = None
    if use_mapie:
        theirs = mapie_intervals(seen[-1], est.predict(Xte), COVERAGES)
    return report(name, yte, ours, theirs, scale, channels)


# ----------------------------------------------------------------------------- tasks
def water(quick, use_mapie):
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner

    print("\n1. water (simulated), 39 sectioner channels, 3 s forecasts, held-out trials")
    header()
    rows = []
    b = fetch_bottle_rotation("water", n_trials=8, n_rotations=3)
    ch = TekscanSectioner().fit_transform(b.tactile)
    stride = 10 if quick else 5
    test = make_windows(ch[4:], n_primer=150, horizon=300, stride=10)
    sd = ch[:2].reshape(-1, 39).std(axis=0)
    varying = np.flatnonzero(sd > 1e-9 * sd.max())
    for k in ((2, 4) if quick else (2, 3, 4)):
        train = make_windows(ch[:k], n_primer=150, horizon=300, stride=stride)
        scale = np.concatenate([train.X, train.y], 1).reshape(-1, 39).std(0) + 1e-12
        rows += evaluate(f"water {k} trials (4-7 test)", esn(300), train.X, train.y,
                         train.groups, test.X, test.y, scale, varying, use_mapie)
        if k == 4 and not quick:
            rows += evaluate("water 4 trials, by windows", esn(300), train.X, train.y,
                             None, test.X, test.y, scale, varying, use_mapie)
    from bench_forecast_quality import load_water

    train, test = load_water(quick)
    Xtr, ytr, Xte, yte = (a[..., :39] for a in (train.X, train.y, test.X, test.y))
    scale = np.concatenate([Xtr, ytr], 1).reshape(-1, 39).std(0) + 1e-12
    rows += evaluate("water (forecast_quality)", esn(300), Xtr, ytr, train.groups, Xte, yte,
                     scale, varying, use_mapie)
    return rows


def real(quick, use_mapie):
    import bench_forecast_quality as bfq

    print("\n2. real series of bench_forecast_quality.py (held-out recordings / later part)")
    header()
    rows = []
    for name, load in (("watch", bfq.load_watch), ("seismogram", bfq.load_seismogram),
                       ("weather", bfq.load_weather)):
        train, test = load(quick)
        C = train.X.shape[2]
        scale = np.concatenate([train.X, train.y], 1).reshape(-1, C).std(0) + 1e-12
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            rows += evaluate(name, esn(train.y.shape[1]), train.X, train.y, train.groups,
                             test.X, test.y, scale, np.arange(C), use_mapie)
    return rows


def stream_coverage(est, series, coverage, rate, n_primer):
    """Stream ``series`` frame by frame; coverage per lead-time decile and mean width of
    the forecasts made after ``n_primer`` frames, against the frames that followed."""
    H = est.horizon
    stream = est.stream(coverage=coverage, adaptation_rate=rate, n_warmup=n_primer)
    hits, widths = [], []
    T = series.shape[0]
    for t in range(T - H):
        forecast, interval = stream.update(series[t], return_interval=True)
        if t + 1 >= n_primer:
            future = series[t + 1 : t + 1 + H]
            hits.append((future >= interval[..., 0]) & (future <= interval[..., 1]))
            widths.append(interval[..., 1] - interval[..., 0])
    hits = np.array(hits)
    edges = np.linspace(0, H, 11).round().astype(int)
    cov = np.array([hits[:, a:b].mean() for a, b in zip(edges[:-1], edges[1:], strict=True)])
    width = np.array(widths)
    width = width[np.all(np.isfinite(width), axis=(1, 2))]
    return cov, width


def drifting(quick):
    print("\n3. the adaptive stream on drifting series (coverage of the frames that follow"
          " each forecast)")
    print(f"  {'series':<26} {'interval':<9} cov  coverage by lead-time decile"
          "                                         | worst gap, mean, mean width (train std)")
    rows = []
    rng = np.random.RandomState(0)
    n_train = 4000 if quick else 8000
    t = np.arange(n_train + 4000) * 0.05
    clean = np.c_[np.sin(t), np.cos(t) * np.sin(0.3 * t)]
    noise = 0.1 * rng.randn(*clean.shape)
    series = clean + noise
    # the test part: twice the noise, and a slow drift of the level
    drift = np.linspace(0, 0.6, 4000)[:, None]
    series[n_train:] = clean[n_train:] + 2 * noise[n_train:] + drift
    blocks = np.array_split(series[:n_train], 3)
    H = 30
    train = make_windows(blocks, n_primer=100, horizon=H, stride=5)
    cases = [("synthetic (noise x2, drift)", train, series[n_train:], 100)]
    if not quick:
        import bench_forecast_quality as bfq

        wtrain, _ = bfq.load_weather(quick)
        import importlib.resources

        import pvlib

        path = importlib.resources.files("pvlib") / "data/723170TYA.CSV"
        tmy, _ = pvlib.iotools.read_tmy3(str(path), map_variables=True)
        cols = ["ghi", "dni", "dhi", "temp_air", "temp_dew", "relative_humidity",
                "pressure", "wind_speed"]
        full = tmy[cols].to_numpy(float)
        cases.append(("weather (autumn, winter)", wtrain, full[int(0.7 * full.shape[0]):], 72))
        import obspy

        strain, _ = bfq.load_seismogram(quick)
        record = np.stack([tr.data for tr in obspy.read()], axis=1).astype(float)
        cases.append(("seismogram (calmer end)", strain, record[int(0.6 * record.shape[0]):],
                      100))
    for name, tr, test_series, n_primer in cases:
        est = esn(tr.y.shape[1]).fit(tr.X, tr.y, groups=tr.groups)
        C = tr.X.shape[2]
        scale = np.concatenate([tr.X, tr.y], 1).reshape(-1, C).std(0) + 1e-12
        for c in COVERAGES:
            for label, rate in (("static", 0.0), ("adaptive", 0.02)):
                cov, width = stream_coverage(est, test_series, c, rate, n_primer)
                row = {"task": name, "method": label, "coverage": c,
                       "by_decile": cov.round(3).tolist(),
                       "worst_gap": float(np.max(np.abs(cov - c))), "mean": float(cov.mean()),
                       "width": float((width / scale).mean())}
                rows.append(row)
                print(f"  {name:<26} {label:<9} {c:.1f}  "
                      + " ".join(f"{v:.3f}" for v in cov)
                      + f"  | worst {row['worst_gap']:.3f}  mean {row['mean']:.3f}  "
                        f"width {row['width']:.3f}")
    return rows


def costs():
    """Fit, predict and stream-update times with and without intervals (water, 39 ch)."""
    from sktactile.datasets import fetch_bottle_rotation
    from sktactile.preprocessing import TekscanSectioner

    b = fetch_bottle_rotation("water", n_trials=4, n_rotations=3)
    ch = TekscanSectioner().fit_transform(b.tactile)
    train = make_windows(ch[:2], n_primer=150, horizon=300, stride=5)
    test = make_windows(ch[2:], n_primer=150, horizon=300, stride=5)
    print("\n4. costs: ESNRegressor(30, horizon=300), 39 channels, 2 training trials "
          f"({train.X.shape[0]} windows); medians of repeats")
    est = ESNRegressor(30, horizon=300, random_state=0)
    est.fit(train.X, train.y, groups=train.groups)

    from sktactile.esn._direct import DirectStrategy

    def fit_time(calibrate):
        original = DirectStrategy._direct_calibration
        if not calibrate:  # the fit without its calibration, for the comparison only
            DirectStrategy._direct_calibration = lambda self, *a: None
        try:
            t0 = time.perf_counter()
            ESNRegressor(30, horizon=300, random_state=0).fit(train.X, train.y,
                                                             groups=train.groups)
            return time.perf_counter() - t0
        finally:
            DirectStrategy._direct_calibration = original

    fits = np.array([(fit_time(False), fit_time(True)) for _ in range(5)])
    f0, f1 = np.median(fits, axis=0)
    w = test.X[0]
    pairs = []
    for _ in range(400):  # interleaved, so that the load of the machine hits both alike
        t0 = time.perf_counter()
        est.predict(w)
        t1 = time.perf_counter()
        est.predict_interval(w)
        pairs.append((t1 - t0, time.perf_counter() - t1))
    p, i = np.median(np.array(pairs), axis=0)

    kinds = ("plain", "interval", "adaptive")

    def updates(model, frames, n_primer=150, repeats=9):
        """Median time of one update of each kind: three streams fed the same frames in
        lockstep, each update timed alone, the order turned every frame (so that the load
        of the machine hits the three alike)."""
        times = {k: [] for k in kinds}
        for _ in range(repeats):
            streams = {k: model.stream(adaptation_rate=0.02 if k == "adaptive" else 0.0)
                       for k in kinds}
            for i, x in enumerate(frames):
                for k in kinds[i % 3:] + kinds[: i % 3]:
                    t0 = time.perf_counter()
                    streams[k].update(x, return_interval=k != "plain")
                    if i >= n_primer:
                        times[k].append(time.perf_counter() - t0)
        return {k: float(np.median(v)) for k, v in times.items()}

    from sktactile.experiments._slip import fit_slip_forecaster

    upd = updates(est, ch[2, :450])
    # the slip study's forecaster (200 units, 5 steps) on three palm-like channels
    slip = fit_slip_forecaster([c[:, :3] for c in ch[:2]], horizon=5, random_state=0)
    upd_slip = updates(slip, ch[2, :450, :3])
    print(f"  fit {f0:.2f} s without the calibration, {f1:.2f} s with it "
          f"({(f1 / f0 - 1) * 100:+.0f} %)")
    print(f"  one window: predict {p * 1e3:.3f} ms, predict_interval {i * 1e3:.3f} ms "
          f"({(i / p - 1) * 100:+.0f} %)")
    print(f"  stream update: {upd['plain'] * 1e6:.0f} us, with the interval "
          f"{upd['interval'] * 1e6:.0f} us ({(upd['interval'] / upd['plain'] - 1) * 100:+.0f} %),"
          f" adapted (adaptation_rate=0.02) {upd['adaptive'] * 1e6:.0f} us "
          f"({(upd['adaptive'] / upd['plain'] - 1) * 100:+.0f} %)")
    print(f"  the slip study's stream (200 units, 5 steps of 3 channels): "
          f"{upd_slip['plain'] * 1e6:.0f} us, with the interval {upd_slip['interval'] * 1e6:.0f}"
          f" us ({(upd_slip['interval'] / upd_slip['plain'] - 1) * 100:+.0f} %), adapted "
          f"{upd_slip['adaptive'] * 1e6:.0f} us "
          f"({(upd_slip['adaptive'] / upd_slip['plain'] - 1) * 100:+.0f} %)")


def slip(quick, risk, horizons_ms=(10, 30, 50)):
    """The slip study (MuJoCo): late / on-time / early closings, point and interval rule."""
    from sktactile.experiments import slip_anticipation_study

    print(f"\n5. slip study (open palm, MuJoCo): the point rule and the interval rule "
          f"(risk {risk:g}: the lower force bound and the CoP bound nearer the edge of "
          f"the {1 - 2 * risk:g} interval), same test trials")
    t0 = time.perf_counter()
    res = slip_anticipation_study(quick=quick, risk=risk, horizons_ms=horizons_ms)
    print(f"  {'rule':<10} {'horizon':>7}  early  on time  late  no close  mean lead (s)")
    ref = res["no_prediction"]
    print(f"  {'measured':<10} {'-':>7}  {ref['early']:>5}  {ref['on_time']:>7}  "
          f"{ref['late']:>4}  {ref['no_close']:>8}  {ref['lead_s']['mean']}")
    for point, interval in zip(res["slip"], res["slip_interval"], strict=True):
        for name, row in (("point", point), ("interval", interval)):
            print(f"  {name:<10} {row['horizon_ms']:>4} ms  {row['early']:>5}  "
                  f"{row['on_time']:>7}  {row['late']:>4}  {row['no_close']:>8}  "
                  f"{row['lead_s']['mean']}")
    cfg = res["config"]
    print(f"  ({cfg['n_train']} training trials, {2 * cfg['n_test_per_side']} test trials, "
          f"{time.perf_counter() - t0:.0f} s)")
    return res


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--skip-real", action="store_true")
    parser.add_argument("--no-mapie", action="store_true")
    parser.add_argument("--costs", action="store_true", help="also time fit/predict/stream")
    parser.add_argument("--slip", action="store_true",
                        help="also run the slip study (MuJoCo) with the interval rule")
    parser.add_argument("--risk", type=float, default=0.05,
                        help="the interval rule's risk in the slip study (default 0.05)")
    parser.add_argument("--slip-horizons", type=int, nargs="+", default=[10, 30, 50],
                        metavar="MS", help="the slip study's forecast horizons in ms "
                        "(default 10 30 50, the issue's; the palm needs about 0.5 s to "
                        "close, so also try 100 200 300 500)")
    parser.add_argument("--only", default=None,
                        help="comma-separated sections to run: water, real, drift, costs, "
                             "slip")
    args = parser.parse_args()
    if args.only is not None:
        only = set(args.only.split(","))
        unknown = only - {"water", "real", "drift", "costs", "slip"}
        if unknown:
            parser.error(f"unknown sections {sorted(unknown)}")
    else:
        only = {"water", "drift"} | ({"real"} if not args.skip_real else set())
        only |= ({"costs"} if args.costs else set()) | ({"slip"} if args.slip else set())
    use_mapie = not args.no_mapie and bool(only & {"water", "real"})
    if use_mapie:
        try:
            import mapie

            print(f"MAPIE {mapie.__version__}")
        except ImportError:
            print("MAPIE is not installed (pip install mapie): no comparison")
            use_mapie = False
    if "water" in only:
        water(args.quick, use_mapie)
    if "real" in only:
        real(args.quick, use_mapie)
    if "drift" in only:
        drifting(args.quick)
    if "costs" in only:
        costs()
    if "slip" in only:
        slip(args.quick, args.risk, tuple(args.slip_horizons))


if __name__ == "__main__":
    main()
