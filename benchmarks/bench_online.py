"""Learning online: partial_fit, forgetting and the learning stream, in one run.

Run: ``pip install -e ".[benchmark]" && python benchmarks/bench_online.py``
(``--quick``: fewer draws and windows; ``--sections 1,3``: some sections only).

1. Exactness. ``partial_fit`` over 3 parts against ``fit`` on all of them at once
   (numeric alpha, ``standardize=False``, no training noise): the largest relative
   difference of the readout, for each estimator with ``partial_fit``; with the default
   horizon basis against the full ridge projected on the first call's basis; the
   lagged ridge (which always standardises) against the batch ridge of its rows with
   the first call's scaling, with and without forgetting (a weighted batch ridge).
2. Adaptation on the simulated contents. The main job's model
   (``ESNRegressor(30, horizon=300)``, 39 sectioner channels, 1.5 s primer, 3 s forecast)
   fitted on water (``fetch_bottle_rotation("water", n_trials=4, n_rotations=3)``, trials
   0-1) by ``partial_fit``, then given rice trial 0 (``fetch_bottle_rotation("rice",
   n_trials=4, n_rotations=3)``) by ``partial_fit`` (as a group of its own, so that the
   alpha is chosen again); against the water model and a model
   fitted on that rice trial alone; the palm's CoP error (mm) on rice trials 1-3; and
   the water model given the rice trial's windows one ``partial_fit`` call each, without
   groups (the fitted alpha stays: with ``readout_rank=None`` the Woodbury update;
   ``--readout-rank none`` runs the section with that readout). The
   same with the stream learning as it goes: the water model's
   ``stream(learning_period=50)`` fed rice trial 0 frame by frame, its
   ``estimator_`` then scored on trials 1-3. The lagged ridge the same way. ESNs: the
   mean of five draws (``random_state`` 0-4) with their range.
3. Drift on real series (the series of ``bench_forecast_quality.py``): a model fitted on
   the training part (watch: subjects 1-7; seismogram and weather: the first part of the
   record) forecasts the held-out part origin by origin; online, every ``period`` origins
   it is given by ``partial_fit`` the windows whose future has been measured by then
   (no window whose future reaches past the current origin), with ``forgetting_factor``
   1 and 0.95 per call, without groups (the fitted alpha stays) and with each held-out
   recording a group of its own (its windows held out together: the alpha is chosen
   again; ``--drift-variants grouped``: that variant only); the error (RMSE in training
   standard deviations) against the static model's on the same origins. Default ``ESNRegressor(horizon=H)`` (five draws)
   and the lagged ridge.
4. Cost (2-core machine): ``partial_fit`` of one window for the 30-unit model (39
   channels, 150-step primer, H=300), 200 successive windows one call each: the default
   (``readout_rank=128``: the Woodbury update, then the reduction to rank 128 made
   again), ``readout_rank=None`` with alpha="auto" and numeric without forgetting (the
   Woodbury update) and with forgetting 0.95 (a solve per call), beside the time of a
   solve from the sums; one stream update
   without learning (the baseline), with learning (the window added, no solve), the
   solve, and the amortised cost per frame at ``learning_period`` 100 and 1000; the
   paper's recursive ESN's stream, learning each frame's row and solving every 1 and 100
   rows.
"""

import argparse
import pathlib
import sys
import time
import warnings

import numpy as np

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.esn import AudioESNForecaster, ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.metrics import cop_error
from sktactile.preprocessing import TekscanSectioner, make_windows
from sktactile.utils import _ridge as ridge

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import bench_forecast_quality as bfq  # noqa: E402  (the real series' readers)
from bench_esn import median_time  # noqa: E402  (the timing helper of the ESN benchmark)

SEEDS = (0, 1, 2, 3, 4)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def five(values):
    v = np.asarray(values, dtype=float)
    return f"{v.mean():.3f} ({v.min():.3f}-{v.max():.3f})"


# ----------------------------------------------------------------------------- 1
def exactness():
    print("\n== 1. partial_fit over 3 parts against fit on all of them (readout, relative)")
    rng = np.random.default_rng(0)
    t = np.arange(2400) * 0.05
    S = np.c_[np.sin(t), np.cos(0.7 * t), 0.5 * np.sin(1.3 * t)] + 0.02 * rng.normal(
        size=(2400, 3))
    W = np.stack([S[i : i + 52] for i in range(0, 2340, 9)])
    X, Y = W[:, :40], W[:, 40:]
    parts = [slice(0, 70), slice(70, 160), slice(160, None)]

    def in_parts(est, X, Y):
        for p in parts:
            est.partial_fit(X[p], Y[p])
        return est

    base = dict(n_reservoir=30, horizon=12, alpha=1e-2, standardize=False, random_state=0)
    rows = []
    for name, kw in [("ESNRegressor direct, horizon_rank=None", dict(horizon_rank=None)),
                     ("ESNRegressor direct, horizon_rank=None, readout_rank=8",
                      dict(horizon_rank=None, readout_rank=8)),
                     ("ESNRegressor recursive", dict(strategy="recursive"))]:
        full = ESNRegressor(**base, **kw).fit(X, Y)
        part = in_parts(ESNRegressor(**base, **kw), X, Y)
        rows.append((name, rel(part.readout_, full.readout_)))
    p = dict(base, horizon_rank=4, readout_rank=None)
    part = in_parts(ESNRegressor(**p), X, Y)
    full = ESNRegressor(**dict(p, horizon_rank=None)).fit(X, Y)
    rows.append(("ESNRegressor direct, horizon_rank=4 (vs the full ridge on the first "
                 "call's basis)",
                 rel(part.readout_, ridge.to_horizon_basis(full.readout_,
                                                           part.horizon_basis_, 3))))
    # one window per later call: the Woodbury update of the kept inverse
    p = dict(base, horizon_rank=None, readout_rank=None)
    part = ESNRegressor(**p).partial_fit(X[:160], Y[:160])
    for i in range(160, len(X)):
        part.partial_fit(X[i : i + 1], Y[i : i + 1])
    rows.append(("ESNRegressor direct, no factors, one window per later call (Woodbury)",
                 rel(part.readout_, ESNRegressor(**p).fit(X, Y).readout_)))
    # the same with a reduced rank, reduced again after each update (the readout as a
    # whole: the factors are defined up to their signs)
    p = dict(base, horizon_rank=None, readout_rank=8)
    part = ESNRegressor(**p).partial_fit(X[:160], Y[:160])
    for i in range(160, len(X)):
        part.partial_fit(X[i : i + 1], Y[i : i + 1])
    eye = np.eye(part.readout_.shape[0])
    rows.append(("ESNRegressor direct, readout_rank=8, one window per later call "
                 "(Woodbury)", rel(part._apply_readout(eye),
                                   ESNRegressor(**p).fit(X, Y)._apply_readout(eye))))
    Xa = rng.normal(size=(240, 6, 5))
    Ya = Xa[:, -2:, :2].sum(1)[:, None, :] + np.cumsum(rng.normal(size=(240, 10, 2)), 1)
    pa = dict(n_reservoir=30, alpha=0.1, standardize=False, random_state=0)
    full = AudioESNForecaster(**pa).fit(Xa, Ya)
    part = AudioESNForecaster(**pa)
    for p_ in (slice(0, 80), slice(80, 150), slice(150, None)):
        part.partial_fit(Xa[p_], Ya[p_])
    rows.append(("AudioESNForecaster", rel(part.readout_, full.readout_)))
    for factor in (1.0, 0.5):
        lag = in_parts(LaggedRidgeForecaster(lags=3, alphas=[0.1], horizon=12,
                                             forgetting_factor=factor), X, Y)
        U = (np.concatenate([X, Y], 1) - lag.center_) / lag.scale_
        Z = np.c_[np.ones(len(U)), U[:, 37:40].reshape(len(U), -1)]
        D = (U[:, 40:] - U[:, 39:40]).reshape(len(U), -1)
        age = np.r_[np.full(70, 2), np.full(90, 1), np.zeros(len(U) - 160)]
        w = np.sqrt(factor ** age)[:, None]
        A = (Z * w).T @ (Z * w) + 0.1 * np.diag(np.r_[0.0, np.ones(Z.shape[1] - 1)])
        rows.append((f"LaggedRidgeForecaster, forgetting {factor} (vs weighted batch ridge)",
                     rel(lag.coef_, np.linalg.solve(A, (Z * w).T @ (D * w)))))
    for name, r in rows:
        print(f"  {name:<78} {r:.1e}  {'ok' if r < 1e-8 else 'MISSED (1e-8)'}")


# ----------------------------------------------------------------------------- 2
def contents(quick, readout_rank=128):
    from sktactile.datasets import fetch_bottle_rotation

    print("\n== 2. water -> rice: the palm's CoP error (mm) on rice trials 1-3")
    sect = TekscanSectioner()
    water = sect.fit_transform(fetch_bottle_rotation("water", n_trials=4, n_rotations=3,
                                                     random_state=0).tactile)
    rice = sect.fit_transform(fetch_bottle_rotation("rice", n_trials=4, n_rotations=3,
                                                    random_state=0).tactile)
    stride = 10 if quick else 5
    w_tr = make_windows(water[:2], n_primer=150, horizon=300, stride=stride)
    r_one = make_windows(rice[:1], n_primer=150, horizon=300, stride=stride)
    r_test = make_windows(rice[1:], n_primer=150, horizon=300, stride=stride)

    def err(est):
        return float(cop_error(r_test.y, est.predict(r_test.X), sections="palm"))

    results = {k: [] for k in ("water", "water + rice trial (partial_fit)",
                               "water + rice trial, window by window",
                               "rice trial alone", "water + rice trial (learning stream)")}
    seeds = SEEDS[:2] if quick else SEEDS
    t0 = time.perf_counter()
    for seed in seeds:
        def make(seed=seed):
            return ESNRegressor(30, horizon=300, readout_rank=readout_rank,
                                random_state=seed)
        water_model = make().partial_fit(w_tr.X, w_tr.y, w_tr.groups)
        results["water"].append(err(water_model))
        stream = water_model.stream(learning_period=50, n_warmup=150)
        for frame in rice[0]:
            stream.update(frame)
        # the rice trial is a trial of its own: its group (a new label) lets the held-out
        # sums choose the alpha again
        adapted = make().partial_fit(w_tr.X, w_tr.y, w_tr.groups).partial_fit(
            r_one.X, r_one.y, r_one.groups + 2)
        results["water + rice trial (partial_fit)"].append(err(adapted))
        # the rice trial's windows one call each, no groups (the fitted alpha stays; with
        # readout_rank=None the Woodbury update of a millisecond, else a solve per call)
        by_window = make().partial_fit(w_tr.X, w_tr.y, w_tr.groups)
        for i in range(len(r_one.X)):
            by_window.partial_fit(r_one.X[i : i + 1], r_one.y[i : i + 1])
        results["water + rice trial, window by window"].append(err(by_window))
        results["rice trial alone"].append(err(make().fit(r_one.X, r_one.y)))
        results["water + rice trial (learning stream)"].append(err(stream.estimator_))
    print(f"  ESNRegressor(30, horizon=300, readout_rank={readout_rank}), mean of "
          f"{len(seeds)} draws (range), {len(r_one.X)} windows in the rice trial; "
          f"{time.perf_counter() - t0:.0f} s")
    for k, v in results.items():
        print(f"    {k:<42} {five(v)}")
    lag_w = LaggedRidgeForecaster(horizon=300).partial_fit(w_tr.X, w_tr.y, w_tr.groups)
    print("  LaggedRidgeForecaster(horizon=300)")
    print(f"    {'water':<42} {err(lag_w):.3f}")
    lag_w.partial_fit(r_one.X, r_one.y, r_one.groups + 2)
    print(f"    {'water + rice trial (partial_fit)':<42} {err(lag_w):.3f}")
    print(f"    {'rice trial alone':<42} "
          f"{err(LaggedRidgeForecaster(horizon=300).fit(r_one.X, r_one.y)):.3f}")
    print(f"  RepeatLastForecaster: {err(RepeatLastForecaster(horizon=300).fit(r_test.X)):.3f}")
    esn = {k: np.mean(v) for k, v in results.items()}
    ok = (esn["water + rice trial (partial_fit)"] < min(esn["water"], esn["rice trial alone"]))
    ok_stream = (esn["water + rice trial (learning stream)"]
                 < min(esn["water"], esn["rice trial alone"]))
    print(f"  goal (the adapted model better than both, five-draw means): partial_fit "
          f"{'met' if ok else 'MISSED'}, learning stream {'met' if ok_stream else 'MISSED'}")


# ----------------------------------------------------------------------------- 3
def drift_windows(series_list, n_primer, horizon, stride):
    """Origins of each held-out series in time order: (series, origin)."""
    out = []
    for i, s in enumerate(series_list):
        out += [(i, t) for t in range(n_primer, len(s) - horizon + 1, stride)]
    return out


def online_errors(est_factory, train, test_series, n_primer, H, stride, period, factor,
                  scale, grouped=False):
    """RMSE (training std) of the origins of the held-out series: static and online."""
    static = est_factory().partial_fit(train.X, train.y, train.groups)
    online = est_factory().set_params(forgetting_factor=factor).partial_fit(
        train.X, train.y, train.groups) if factor is not None else None
    sq_static, sq_online, n = 0.0, 0.0, 0
    for i, s in enumerate(test_series):
        origins = list(range(n_primer, len(s) - H + 1, stride))
        learnt = 0  # origins of this series already given to partial_fit
        for j in range(0, len(origins), period):
            batch = origins[j : j + period]
            primers = np.stack([s[t - n_primer : t] for t in batch])
            truth = np.stack([s[t : t + H] for t in batch])
            sq_static += float(np.sum(((static.predict(primers) - truth) / scale) ** 2))
            if online is not None:
                sq_online += float(np.sum(((online.predict(primers) - truth) / scale) ** 2))
            n += truth.size
            if online is None:
                continue
            # the windows whose future has been measured before the next batch's origin
            nxt = origins[j + period] if j + period < len(origins) else len(s)
            done = [t for t in origins[learnt:] if t + H <= nxt]
            if done:
                # grouped: each held-out recording is a group of its own, so that its
                # windows are held out together and the alpha is chosen again
                online.partial_fit(np.stack([s[t - n_primer : t] for t in done]),
                                   np.stack([s[t : t + H] for t in done]),
                                   np.full(len(done), f"held-out {i}") if grouped else None)
                learnt += len(done)
    return np.sqrt(sq_static / n), (np.sqrt(sq_online / n) if online is not None else None)


def drift(quick, variants=((1.0, False), (0.95, False), (0.95, True))):
    print("\n== 3. drift on real series: RMSE (training std) of the held-out part, static "
          "vs online partial_fit")
    tasks = {}
    # watch: the held-out subjects' recordings, whole
    rec, subject = bfq.watch_recordings()
    train = make_windows([r for r, s in zip(rec, subject, strict=True) if s <= 7],
                         n_primer=100, horizon=50, stride=25)
    tasks["watch"] = (train, [r for r, s in zip(rec, subject, strict=True) if s > 7], 100,
                      50, 25, 10)
    # the seismogram and the weather year: the first part fits, the rest is held out
    for name, series, frac, P, H, stride, period in [
            ("seismogram", bfq.seismogram_series(), 0.6, 100, 50, 5, 10),
            ("weather", bfq.weather_series(), 0.7, 72, 24, 6, 8)]:
        n_fit = int(frac * len(series))
        train = make_windows(np.array_split(series[:n_fit], 3), n_primer=P, horizon=H,
                             stride=stride)
        tasks[name] = (train, [series[n_fit:]], P, H, stride, period)
    seeds = SEEDS[:2] if quick else SEEDS
    for name, (train, test, P, H, stride, period) in tasks.items():
        scale = np.concatenate([train.X, train.y], 1).reshape(-1, train.X.shape[2]).std(0)
        n_origins = len(drift_windows(test, P, H, stride))
        print(f"  {name}: {n_origins} held-out origins (stride {stride}), partial_fit every "
              f"{period} origins")
        t0 = time.perf_counter()
        for label, factory, draws in [
            (f"ESNRegressor(horizon={H})",
             lambda seed, H=H: ESNRegressor(horizon=H, random_state=seed), seeds),
            ("LaggedRidgeForecaster", lambda seed, H=H: LaggedRidgeForecaster(horizon=H),
             (0,)),
        ]:
            for factor, grouped in variants:
                st_err, on_err = [], []
                for seed in draws:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", ForecastDivergenceWarning)
                        a, b = online_errors(lambda seed=seed, f=factory: f(seed), train, test, P,
                                             H, stride, period, factor, scale, grouped)
                    st_err.append(a)
                    on_err.append(b)
                gain = 1 - np.mean(on_err) / np.mean(st_err)
                how = f"forgetting {factor:<5}" + (", by recording" if grouped else "")
                print(f"    {label:<26} {how:<31} static {five(st_err)}  "
                      f"online {five(on_err)}  change {-100 * gain:+.1f} %"
                      f"{'  (goal -10 % met)' if gain >= 0.1 else ''}")
        print(f"    ({time.perf_counter() - t0:.0f} s)")


# ----------------------------------------------------------------------------- 4
def cost():
    print("\n== 4. cost: 30-unit model, 39 channels, 150-step primer, H=300 (2-core machine)")
    rng = np.random.default_rng(0)
    t = np.arange(20000) / 100
    freq = rng.uniform(0.2, 2.0, 39)
    S = np.sin(2 * np.pi * freq * t[:, None] + rng.uniform(0, 6, 39)) + 0.05 * rng.normal(
        size=(20000, 39))
    W = make_windows(S[None, :12000], n_primer=150, horizon=300, stride=20)
    # one window each: 200 successive windows of the held-out part
    ones = [(S[None, o - 150 : o], S[None, o : o + 300]) for o in range(12150, 16150, 20)]

    def one_window_calls(est):
        times = []
        for x, y in ones:
            t0 = time.perf_counter()
            est.partial_fit(x, y)
            times.append(time.perf_counter() - t0)
        return np.array(times)

    for rank, alpha, factor in ((128, "auto", 1.0), (None, "auto", 1.0), (None, 1.0, 1.0),
                                (None, "auto", 0.95)):
        est = ESNRegressor(30, horizon=300, alpha=alpha, forgetting_factor=factor,
                           readout_rank=rank, random_state=0).partial_fit(W.X, W.y)
        times = one_window_calls(est)
        solve = 1e3 * median_time(est._solve_direct_online, 15)
        woodbury = est._online.update is not None
        how = ("the Woodbury update of the kept inverse after the first call, which "
               f"solves: {1e3 * times[0]:.0f} ms" if woodbury else "each call solves")
        print(f"  partial_fit of one window, readout_rank={rank}, alpha={alpha!r}, "
              f"forgetting_factor={factor}: median {1e3 * np.median(times):.2f} ms, mean "
              f"{1e3 * times.mean():.2f} ms over {len(times)} calls, "
              f"{1e3 * times[1:].mean():.2f} ms after the first ({how}); a solve "
              f"from the sums {solve:.1f} ms (kept {est.online_nbytes_ / 1e6:.1f} MB, "
              f"model {est.nbytes_ / 1e6:.2f} MB)")
    est = ESNRegressor(30, horizon=300, random_state=0).partial_fit(W.X, W.y)
    frames = S[12000:16000]

    def per_frame(stream, n):
        t0 = time.perf_counter()
        for f in frames[:n]:
            stream.update(f)
        return (time.perf_counter() - t0) / n

    plain = est.stream()
    per_frame(plain, 300)  # warm-up (compiled kernels)
    base = per_frame(plain.reset(), 3000)
    learn_only = per_frame(est.stream(learning_period=10**9), 3000)
    stream = est.stream(learning_period=10**9)
    per_frame(stream, 1000)
    solve = median_time(lambda: stream.estimator_._solve_direct_online(), 5)
    print(f"  stream update, no learning (baseline): {1e3 * base:.3f} ms per frame")
    print(f"  stream update + window learnt (no solve): {1e3 * learn_only:.3f} ms "
          f"({learn_only / base:.1f}x)")
    print(f"  one solve of the readout from the sums: {1e3 * solve:.1f} ms")
    for period in (100, 1000):
        amort = learn_only + solve / period
        print(f"  learning_period={period}: {1e3 * amort:.3f} ms per frame on average "
              f"({amort / base:.1f}x the baseline)")
    for period in (100,):
        measured = per_frame(est.stream(learning_period=period), 3000)
        print(f"  measured, learning_period={period}: {1e3 * measured:.3f} ms per frame")
    rec = ESNRegressor(30, horizon=300, strategy="recursive", target="absolute",
                       n_warmup=50, random_state=0).partial_fit(W.X, W.y)
    plain = rec.stream()
    per_frame(plain, 300)
    base = per_frame(plain.reset(), 2000)
    print(f"  the paper's recursive ESN (30 units): stream update, no learning: "
          f"{1e3 * base:.3f} ms per frame")
    for period in (1, 100):
        measured = per_frame(rec.stream(learning_period=period), 2000)
        print(f"    learning, learning_period={period}: {1e3 * measured:.3f} ms per frame "
              f"({measured / base:.2f}x)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--sections", default="1,2,3,4")
    parser.add_argument("--readout-rank", default="128",
                        help="section 2: the ESNs' readout_rank (an integer, or none: the "
                             "setting of the one-window Woodbury update)")
    parser.add_argument("--drift-variants", choices=("all", "grouped"), default="all",
                        help="section 3: every variant, or only forgetting 0.95 with each "
                             "held-out recording a group")
    args = parser.parse_args()
    sections = {int(s) for s in args.sections.split(",")}
    t0 = time.perf_counter()
    if 1 in sections:
        exactness()
    if 2 in sections:
        contents(args.quick, None if args.readout_rank.lower() == "none"
                 else int(args.readout_rank))
    if 3 in sections:
        drift(args.quick, **({} if args.drift_variants == "all"
                             else {"variants": ((0.95, True),)}))
    if 4 in sections:
        cost()
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
