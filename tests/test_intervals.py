"""Tests of the calibrated forecast intervals (``predict_interval``) of every forecaster."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import clone
from sklearn.model_selection import GroupKFold

from sktactile.baselines import (
    LaggedRidgeForecaster,
    LinearExtrapolationForecaster,
    MLPForecaster,
    RepeatLastForecaster,
)
from sktactile.esn import ESNRegressor
from sktactile.esn._base import _RidgeChoice
from sktactile.preprocessing import make_windows
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge

SIGMA = 0.1  # the noise of the synthetic series: what no forecaster can predict


@pytest.fixture
def noisy(rng, noisy_trials):
    train = make_windows(noisy_trials(6, rng, sigma=SIGMA), n_primer=100, horizon=30,
                         stride=10)
    test = make_windows(noisy_trials(6, rng, sigma=SIGMA), n_primer=100, horizon=30,
                        stride=10)
    return train, test


def coverage(y, intervals):
    """Fraction of the values inside their interval (a last axis of coverages allowed)."""
    if intervals.ndim == y.ndim + 2:
        y = y[..., None]
    return np.mean((y >= intervals[..., 0]) & (y <= intervals[..., 1]), axis=tuple(range(3)))


FORECASTERS = {
    "esn_direct": lambda: ESNRegressor(50, horizon=30, random_state=0),
    "esn_direct_per_step": lambda: ESNRegressor(50, horizon=30, alpha_per_step=True,
                                                random_state=0),
    "esn_recursive": lambda: ESNRegressor(50, horizon=30, strategy="recursive",
                                          random_state=0),
    "lagged_ridge": lambda: LaggedRidgeForecaster(horizon=30),
    "repeat_last": lambda: RepeatLastForecaster(horizon=30),
    "linear": lambda: LinearExtrapolationForecaster(4, horizon=30),
}


# ------------------------------------------------------------------ coverage
@pytest.mark.parametrize("name", sorted(FORECASTERS))
def test_coverage_near_nominal_with_known_noise(name, noisy):
    train, test = noisy
    est = FORECASTERS[name]().fit(train.X, train.y)
    intervals = est.predict_interval(test.X, coverage=[0.5, 0.8, 0.9])
    assert intervals.shape == test.y.shape + (3, 2)
    assert_allclose(coverage(test.y, intervals), [0.5, 0.8, 0.9], atol=0.035)


def test_width_near_the_noise_for_a_good_forecaster(noisy):
    # the smooth part is predictable: the best interval is about +-1.645 sigma at 0.9
    train, test = noisy
    est = ESNRegressor(50, horizon=30, random_state=0).fit(train.X, train.y)
    width = np.diff(est.predict_interval(test.X, 0.9), axis=-1).mean()
    # the held-out models of the purged folds fit on fewer windows than the model (the
    # neighbours of each held-out block are left out), hence a little wider
    assert 1.0 < width / (2 * 1.645 * SIGMA) < 1.3


def test_coverage_by_lead_time(noisy):
    train, test = noisy
    est = ESNRegressor(50, horizon=30, random_state=0).fit(train.X, train.y)
    iv = est.predict_interval(test.X, 0.9)
    per_step = np.mean((test.y >= iv[..., 0]) & (test.y <= iv[..., 1]), axis=(0, 2))
    assert np.all(np.abs(per_step.reshape(3, 10).mean(axis=1) - 0.9) < 0.035)


def test_known_future_and_recursive_intervals(rng, noisy_trials):
    trials = noisy_trials(6, rng, sigma=SIGMA)
    plan = np.linspace(0, 1, trials.shape[1])[None, :, None].repeat(6, axis=0)
    full = np.concatenate([trials, plan], axis=2)
    w = make_windows(full, n_primer=100, horizon=30, stride=10)
    X = np.concatenate([w.X, np.where(np.arange(3) == 2, w.y, np.nan)], axis=1)
    y = w.y[:, :, :2]
    for strategy in ("direct", "recursive"):
        est = ESNRegressor(40, horizon=30, strategy=strategy, known_future=[2],
                           random_state=0).fit(X, y, groups=w.groups)
        intervals = est.predict_interval(X)
        assert intervals.shape == y.shape + (2,)
        assert 0.8 < coverage(y, intervals) <= 1.0


# ------------------------------------------------------------------ shapes and errors
@pytest.mark.parametrize("name", sorted(FORECASTERS))
def test_shapes_bounds_and_order(name, noisy):
    train, test = noisy
    est = FORECASTERS[name]().fit(train.X, train.y)
    point = est.predict(test.X[:5])
    one = est.predict_interval(test.X[:5], 0.8)
    several = est.predict_interval(test.X[:5], (0.5, 0.8, 0.95))
    assert one.shape == point.shape + (2,)
    assert several.shape == point.shape + (3, 2)
    assert_allclose(several[..., 1, :], one)
    assert np.all(one[..., 0] <= point) and np.all(point <= one[..., 1])
    width = np.diff(several, axis=-1)[..., 0]
    assert np.all(np.diff(width, axis=-1) >= 0)  # wider for a higher coverage
    # symmetric around the point forecast
    assert_allclose(one.mean(axis=-1), point, atol=1e-12)
    # a 2-D X (one primer) drops the first axis
    assert_allclose(est.predict_interval(test.X[0], 0.8), one[0])
    assert est.predict_interval(test.X[0], [0.8, 0.9]).shape == point.shape[1:] + (2, 2)


@pytest.mark.parametrize("bad", [0, 1, 1.5, -0.1, [0.5, 1.2], np.nan, True, [], [[0.5]], "0.9"])
def test_coverage_outside_the_open_unit_interval_is_refused(bad, noisy):
    train, test = noisy
    est = LaggedRidgeForecaster(horizon=30).fit(train.X, train.y)
    with pytest.raises(ValueError, match="coverage"):
        est.predict_interval(test.X, coverage=bad)
    # checked before any work: an unfitted estimator reports the coverage first
    with pytest.raises(ValueError, match="coverage"):
        ESNRegressor(horizon=30).predict_interval(test.X, coverage=bad)


def test_error_names_the_value():
    with pytest.raises(ValueError, match=r"1\.2"):
        conformal.check_coverage([0.5, 1.2])
    with pytest.raises(ValueError, match=r"0\.0"):
        conformal.check_coverage(0)
    values, scalar = conformal.check_coverage(np.float32(0.9))
    assert scalar and values.dtype == np.float64 and values.shape == (1,)


def test_no_calibration_says_what_fit_needs(noisy):
    train, test = noisy
    with pytest.raises(ValueError, match="sequence regression"):
        ESNRegressor(20).fit(train.X, train.X[:, :, 0]).predict_interval(train.X)
    # primers without futures, shorter than the horizon: nothing to calibrate on
    est = RepeatLastForecaster(horizon=300).fit(train.X)
    assert est.calibration_ is None
    with pytest.raises(ValueError, match="futures"):
        est.predict_interval(test.X)
    with pytest.raises(ValueError, match="cv"):
        MLPForecaster(horizon=30, max_iter=5).fit(train.X, train.y).predict_interval(test.X)


def test_pickle_round_trip_and_determinism(noisy):
    train, test = noisy
    est = ESNRegressor(50, horizon=30, random_state=0).fit(train.X, train.y)
    again = pickle.loads(pickle.dumps(est))
    assert_array_equal(again.predict_interval(test.X, [0.8, 0.9]),
                       est.predict_interval(test.X, [0.8, 0.9]))
    refit = ESNRegressor(50, horizon=30, random_state=0).fit(train.X, train.y)
    assert_array_equal(refit.predict_interval(test.X), est.predict_interval(test.X))


def test_calibration_is_small(noisy):
    train, _ = noisy
    est = ESNRegressor(50, horizon=30, random_state=0).fit(train.X, train.y)
    cal = est.calibration_
    assert cal.scale.shape == (30, 2)
    assert cal.quantiles.shape == (conformal.lead_block_edges(30).size - 1,
                                   conformal.LEVELS.size)
    assert len(pickle.dumps(cal)) < 30_000


# ------------------------------------------------------------------ held-out folds
def brute_force_scale(est, X, y, folds):
    """Mean |error| per step and channel of clones fitted without each fold."""
    res = np.empty(y.shape)
    for train, test in folds:
        res[test] = y[test] - clone(est).fit(X[train], y[train]).predict(X[test])
    return np.abs(res).mean(axis=0)


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_held_out_forecasts_are_those_of_models_fitted_without_the_fold(strategy, noisy):
    # with a numeric alpha, no standardisation and the full readout, the model of a
    # fold is exactly a clone fitted on the other folds (the same reservoir)
    train, _ = noisy
    X, y, groups = train.X, train.y, train.groups
    full = {"readout_rank": None, "horizon_rank": None} if strategy == "direct" else {}
    est = ESNRegressor(30, horizon=30, strategy=strategy, alpha=1e-2, standardize=False,
                       cv=3, random_state=0, **full)
    by_groups = clone(est).fit(X, y, groups=groups).calibration_
    folds = list(GroupKFold(n_splits=3).split(X, y, groups))
    assert by_groups.n_windows == X.shape[0]
    assert_allclose(by_groups.scale, brute_force_scale(est, X, y, folds), rtol=1e-6)
    # without groups: cv contiguous blocks of windows, the direct strategy's purged of
    # the neighbours that share samples with the held-out block
    by_windows = clone(est).fit(X, y).calibration_
    width = ridge.purge_width(np.concatenate([X, y], axis=1)) if strategy == "direct" else 0
    n_blocks = min(3, X.shape[0] // (2 * width + 1)) if width else 3
    index = np.arange(X.shape[0])
    folds = [(np.setdiff1d(index, index[max(0, b.start - width) : b.stop + width]), index[b])
             for b in ridge.contiguous_blocks(X.shape[0], n_blocks)]
    assert_allclose(by_windows.scale, brute_force_scale(est, X, y, folds), rtol=1e-6)


def test_groups_keep_a_trial_out_of_its_own_calibration(rng):
    # random walks: a flexible readout learns the training futures, and a held-out
    # window whose neighbours (sharing most of its future) were fitted looks better
    # forecast than a window of a new trial; whole trials held out do not
    walks = np.cumsum(rng.randn(3, 700, 2), axis=1) * 0.1
    w = make_windows(walks, n_primer=60, horizon=30, stride=2)
    new = make_windows(np.cumsum(rng.randn(3, 700, 2), axis=1) * 0.1, n_primer=60,
                       horizon=30, stride=10)
    est = ESNRegressor(100, horizon=30, alpha=1e-6, state_delays=[0, 10, 20, 40],
                       random_state=0)
    by_windows = clone(est).set_params(cv=10).fit(w.X, w.y)
    by_groups = clone(est).fit(w.X, w.y, groups=w.groups)
    assert by_groups.calibration_.scale.mean() > by_windows.calibration_.scale.mean()
    cov_windows = coverage(new.y, by_windows.predict_interval(new.X, 0.9))
    cov_groups = coverage(new.y, by_groups.predict_interval(new.X, 0.9))
    assert abs(cov_groups - 0.9) < abs(cov_windows - 0.9)


def test_projected_solve_equals_the_factored_readout(rng):
    # the held-out readouts are solved in the coordinates of the fitted factors: with
    # nothing held out, that is the fitted readout's left factor itself
    D, H, C = 12, 10, 3
    Z = np.c_[np.ones(200), rng.randn(200, D - 1)]
    Y = Z @ rng.randn(D, H * C) + rng.randn(200, H * C)
    G, ZtY = Z.T @ Z, Z.T @ Y
    groups = [np.arange(0, 2 * C), np.arange(2 * C, 5 * C), np.arange(5 * C, H * C)]
    for choice in (_RidgeChoice([None], [0.5], [np.ones(D)]),
                   _RidgeChoice(groups, [0.1, np.inf, 3.0], [np.ones(D)] * 3)):
        W = choice.solve(G, ZtY)
        for k, rank in ((4, 5), (None, 5), (4, None), (None, None)):
            left, basis, phi = ridge.factored_readout(G, W, C, k, rank)
            got = choice.solve_projected(
                G, ZtY, lambda B, cols, p=phi, b=basis: ridge.project_columns(B, cols, p, b, C, H))
            assert_allclose(got, left, rtol=1e-8, atol=1e-10)
            assert_allclose(ridge.expand_columns(Z @ got, phi, basis, C),
                            ridge.expand_columns(Z @ left, phi, basis, C), atol=1e-8)


def test_conformal_level_and_quantile():
    # n held-out windows: the ceil((n + 1) c)-th smallest score, infinite past the last
    levels = conformal.conformal_levels([0.5, 0.9, 0.95, 0.99], 19)
    assert_allclose(levels[:3], [10 / 19, 18 / 19, 1.0])
    assert np.isinf(levels[3])
    residuals = np.arange(1.0, 20.0)[:, None, None] * np.ones((19, 1, 1))
    cal = conformal.ConformalCalibration.from_residuals(residuals)
    hw = cal.half_width([0.9, 0.99])[0, 0]
    assert_allclose(hw[0], 18.0, rtol=1e-6)  # the 18th of 1..19
    assert np.isinf(hw[1])


# ------------------------------------------------------------------ audio ESN and fusion
def test_audio_esn_intervals(rng):
    from sktactile.esn import AudioESNForecaster

    def data(n):
        loud = rng.uniform(-1, 1, size=n)
        frames = loud[:, None, None] + 0.05 * rng.randn(n, 15, 8)
        future = loud[:, None, None] * np.linspace(1, 2, 10)[None, :, None]
        return frames, np.repeat(future, 3, axis=2) + SIGMA * rng.randn(n, 10, 3)

    X, y = data(400)
    X_new, y_new = data(400)
    est = AudioESNForecaster(n_reservoir=30, horizon=10, random_state=0).fit(X, y)
    intervals = est.predict_interval(X_new, [0.8, 0.9])
    assert intervals.shape == (400, 10, 3, 2, 2)
    assert_allclose(coverage(y_new, intervals), [0.8, 0.9], atol=0.035)
    # per-window targets: shaped like predict, plus the bounds
    est2 = clone(est).fit(X, y[:, 0, 0])
    assert est2.predict_interval(X_new).shape == (400, 2)
    assert clone(est).fit(X, y[:, 0]).predict_interval(X_new, [0.5, 0.9]).shape == (400, 3, 2, 2)
    # by groups: one fold per group
    grouped = clone(est).fit(X, y, groups=np.arange(400) % 4)
    assert grouped.calibration_.n_windows == 400


def test_fusion_intervals(rng):
    from sklearn.pipeline import make_pipeline

    from sktactile.esn import AudioESNForecaster
    from sktactile.fusion import WeightedFusion, make_audio_tactile_windows
    from sktactile.preprocessing import MelSpectrogram

    t = np.arange(1200) / 100

    def data(n):
        trials = np.stack([np.c_[np.sin(2 * (t + p)), np.cos(2 * (t + p))]
                           + 0.05 * rng.randn(t.size, 2) for p in rng.uniform(0, 6, n)])
        audio = rng.randn(n, t.size * 20) * 0.1
        return make_audio_tactile_windows(trials, audio, audio_rate=2000, n_primer=100,
                                          horizon=50, stride=20)

    w, new = data(4), data(4)
    fusion = WeightedFusion(
        ESNRegressor(n_reservoir=40, horizon=50, strategy="recursive", random_state=0),
        make_pipeline(MelSpectrogram(sample_rate=2000, n_mels=8),
                      AudioESNForecaster(n_reservoir=20, horizon=5, random_state=0)),
        dims=[0, 1]).fit(w.X, w.y)
    intervals = fusion.predict_interval(new.X, [0.8, 0.9])
    assert intervals.shape == new.y.shape + (2, 2)
    assert_allclose(coverage(new.y, intervals), [0.8, 0.9], atol=0.05)
    point = fusion.predict(new.X)
    assert_allclose(intervals.mean(axis=-1)[..., 0], point, atol=1e-12)
    assert fusion.calibration_.n_windows == len(w.X)
    # the stream's intervals: predict_interval's without adaptation
    trials = np.stack([np.c_[np.sin(2 * (t + 1.0)), np.cos(2 * (t + 1.0))]])
    track = rng.randn(t.size * 20) * 0.1
    stream = fusion.stream(coverage=0.8)
    for i in range(100):
        forecast, interval = stream.update(trials[0, i], track[i * 20 : (i + 1) * 20],
                                           return_interval=True)
    X = make_audio_tactile_windows(trials[:, :150], track[None, :3000], audio_rate=2000,
                                   n_primer=100, horizon=50).X[:1]
    assert_allclose(interval, fusion.predict_interval(X, 0.8)[0], rtol=1e-6, atol=1e-6)
    assert_array_equal(stream.miscoverage, np.full(50, 1 - 0.8))
    adaptive = fusion.stream(coverage=0.8, adaptation_rate=0.05, n_warmup=100)
    for i in range(400):
        adaptive.update(trials[0, i] + 0.5, track[i * 20 : (i + 1) * 20])
    # a shifted series: the forecasts miss more, the levels fall and the intervals widen
    assert adaptive.miscoverage.mean() < 0.2


# ------------------------------------------------------------------ streams
@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_stream_intervals_equal_predict_interval_without_adaptation(strategy, noisy):
    train, test = noisy
    est = ESNRegressor(40, horizon=30, strategy=strategy, random_state=0).fit(
        train.X, train.y, groups=train.groups)
    for coverage_ in (0.9, 0.6):
        stream = est.stream(coverage=coverage_)
        assert stream.coverage == coverage_
        for frame in test.X[3]:
            forecast, interval = stream.update(frame, return_interval=True)
        assert_allclose(forecast, est.predict(test.X[3]), atol=1e-10)
        assert_allclose(interval, est.predict_interval(test.X[3], coverage_), atol=1e-10)
        assert_array_equal(stream.miscoverage, np.full(30, 1 - coverage_))
    # a shorter stream horizon: the first steps of the interval
    if strategy == "recursive":
        stream = est.stream(10)
        for frame in test.X[3]:
            _, interval = stream.update(frame, return_interval=True)
        assert_allclose(interval, est.predict_interval(test.X[3])[:10], atol=1e-10)
        with pytest.raises(ValueError, match="no interval calibration"):
            est.stream(40).update(test.X[3, 0], return_interval=True)


def test_stream_intervals_with_known_future(rng, noisy_trials):
    trials = noisy_trials(4, rng, sigma=SIGMA)
    plan = np.linspace(0, 1, trials.shape[1])[None, :, None].repeat(4, axis=0)
    w = make_windows(np.concatenate([trials, plan], axis=2), n_primer=100, horizon=30,
                     stride=10)
    X = np.concatenate([w.X, np.where(np.arange(3) == 2, w.y, np.nan)], axis=1)
    est = ESNRegressor(30, horizon=30, known_future=[2], random_state=0).fit(X, w.y[:, :, :2])
    stream = est.stream()
    for t, frame in enumerate(w.X[5]):
        p = w.X[5, t + 1 :, 2:].tolist() + w.y[5, : t + 1, 2:].tolist()
        _, interval = stream.update(frame, p[:30], return_interval=True)
    assert_allclose(interval, est.predict_interval(X[5]), atol=1e-10)


def test_adaptive_update_by_hand():
    # 19 held-out errors 1..19 (scale 10: scores 0.1 .. 1.9), one lead time, coverage
    # 0.8, gamma 0.1: the level ceil(20 (1 - alpha)) / 19 picks the score of that rank
    cal = conformal.ConformalCalibration.from_residuals(np.arange(1.0, 20.0)[:, None, None])
    aci = conformal.StreamIntervals(cal, 1, 0.8, 0.1, 0)
    measured = [None, 20.0, 17.0, 18.5, 0.0, 100.0, 0.0, 0.0, 0.0]
    # miss: alpha += 0.1 * (0.2 - 1); covered: alpha += 0.1 * 0.2
    want_alpha = [0.2, 0.12, 0.14, 0.06, 0.08, 0.0, 0.02, 0.04, 0.06]
    want_half = [16, 18, 18, 19, 19, np.inf, np.inf, np.inf, 19]
    for y, alpha, half in zip(measured, want_alpha, want_half, strict=True):
        interval = aci.step(None if y is None else np.array([y]), np.zeros((1, 1)), True,
                            True)
        assert aci.miscoverage[0] == pytest.approx(alpha, abs=1e-12)
        assert_allclose(interval[0, 0], [-half, half], rtol=1e-6)


def hand_aci(forecasts, frames, scale, table, n, coverage_, gamma, H):
    """Adaptive conformal inference written out: the intervals and levels it gives."""
    alpha = np.full(H, 1 - coverage_)
    levels, out = [], []
    for t, (forecast, frame) in enumerate(zip(forecasts, frames, strict=True)):
        for k in range(1, H + 1):
            if t - k >= 0:
                lo, hi = out[t - k][k - 1, :, 0], out[t - k][k - 1, :, 1]
                err = np.mean((frame < lo) | (frame > hi))
                alpha[k - 1] = alpha[k - 1] + gamma * (1 - coverage_ - err)
        j = np.ceil(np.round((n + 1) * (1 - alpha), 9)).astype(int)
        q = np.array([0.0 if jj <= 0 else np.inf if jj > n else table[h, jj]
                      for h, jj in enumerate(j)])
        half = q[:, None] * scale
        out.append(np.stack([forecast - half, forecast + half], axis=-1))
        levels.append(alpha.copy())
    return out, levels


def test_adaptive_update_against_a_hand_computed_sequence(noisy):
    train, test = noisy
    H = 5
    est = ESNRegressor(30, horizon=H, random_state=0).fit(train.X, train.y[:, :H])
    cal = est.calibration_
    n = cal.n_windows
    table = cal.block_quantiles(np.arange(n + 1) / n)[cal.step_blocks()]
    # the stream's frames: a test primer, then another with an added wave (a drift)
    frames = np.concatenate([test.X[0], test.X[1] + 3 * SIGMA * np.sin(np.arange(100))[:, None]])
    gamma = 0.05
    stream = est.stream(coverage=0.8, adaptation_rate=gamma)
    got, levels, forecasts = [], [], []
    for t, frame in enumerate(frames):
        forecast, interval = stream.update(frame, return_interval=True)
        forecasts.append(forecast)
        got.append(interval)
        levels.append(stream.miscoverage)
        if t == 57:  # a pickled stream goes on identically (its kept forecasts included)
            copy = pickle.loads(pickle.dumps(stream))
    for frame, interval in zip(frames[58:], got[58:], strict=True):
        assert_array_equal(copy.update(frame, return_interval=True)[1], interval)
    # the frames a forecast meets: its step k at the k-th next frame (outputs: all)
    want, want_levels = hand_aci(forecasts, frames, cal.scale.astype(float), table, n,
                                 0.8, gamma, H)
    assert_allclose(np.array(levels), np.array(want_levels), atol=1e-12)
    assert_allclose(np.array(got), np.array(want), atol=1e-10)
    # the levels moved (the drifting part widens the intervals) and the first equals
    # the static interval
    assert np.array(levels)[-1].max() != pytest.approx(0.2)
    assert_allclose(got[0], clone(est).fit(train.X, train.y[:, :H]).stream(
        coverage=0.8).update(frames[0], return_interval=True)[1], atol=1e-10)
    # reset starts the levels over; n_warmup keeps the first forecasts from adapting
    stream.reset()
    assert_array_equal(stream.miscoverage, np.full(H, 1 - 0.8))
    warm = est.stream(coverage=0.8, adaptation_rate=gamma, n_warmup=len(frames))
    for frame in frames:
        warm.update(frame)
    assert_array_equal(warm.miscoverage, np.full(H, 1 - 0.8))


def test_stream_interval_errors(noisy):
    train, test = noisy
    est = ESNRegressor(20, horizon=30, random_state=0).fit(train.X, train.y)
    for bad in (0, 1.5, [0.8, 0.9]):
        with pytest.raises(ValueError, match="coverage"):
            est.stream(coverage=bad)
    for bad in (-0.1, np.inf, True):
        with pytest.raises(ValueError, match="adaptation_rate"):
            est.stream(adaptation_rate=bad)
    with pytest.raises(ValueError, match="n_warmup"):
        est.stream(n_warmup=-1)
    regression = ESNRegressor(20).fit(train.X, train.X[:, :, 0])
    with pytest.raises(ValueError, match="no interval calibration"):
        regression.stream().update(test.X[0, 0], return_interval=True)
    with pytest.raises(ValueError, match="adaptation_rate"):
        regression.stream(adaptation_rate=0.1)
    # without return_interval the stream returns the forecast alone
    assert est.stream().update(test.X[0, 0]).shape == (30, 2)


# ------------------------------------------------------------------ slip rule on intervals
def test_slip_margins_on_the_side_closer_to_slipping():
    from sktactile.control import slip_margins, slip_rule

    point = np.array([55.2, 46.0, 3.0])  # the palm is 110.4 x 92 mm
    inner = np.array([[50.0, 60.0], [40.0, 50.0], [2.0, 4.0]])
    force, edge = slip_margins(point, interval=inner)
    assert force == 2.0
    assert edge == pytest.approx(40.0)  # the corner (50, 40) is 40 mm from y = 0
    # a box that reaches the edge: margin 0; the lower force bound under 1 N fires
    crossing = np.array([[100.0, 112.0], [40.0, 50.0], [2.0, 4.0]])
    assert slip_margins(point, interval=crossing)[1] == 0.0
    assert slip_rule(point, interval=crossing)
    assert slip_rule(point, interval=[[54, 56], [45, 47], [0.5, 4.0]])
    assert not slip_rule(point, interval=inner)
    # a batch, and the 39 section channels
    batch = np.stack([inner, crossing])
    assert slip_rule(np.stack([point, point]), interval=batch).tolist() == [False, True]
    sections = np.zeros((39, 2))
    sections[:, 1] = 1.0
    sections[:3] = inner
    assert slip_margins(np.r_[point, np.zeros(36)], interval=sections)[0] == 2.0
    # an infinite interval (too few held-out windows for its coverage) always fires
    unbounded = np.array([[-np.inf, np.inf], [-np.inf, np.inf], [-np.inf, np.inf]])
    assert slip_margins(point, interval=unbounded) == (-np.inf, 0.0)
    with pytest.raises(ValueError, match="lower bounds"):
        slip_margins(point, interval=inner[:, ::-1])
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 2\)"):
        slip_margins(point, interval=inner[:2])


def test_slip_controller_acts_on_the_interval(rng):
    from sktactile.control import SlipController

    # palm recordings: the CoP near the centre, a force that wanders around 3 N
    t = np.arange(2000)
    trials = [np.c_[55 + rng.randn(t.size), 46 + rng.randn(t.size),
                    3 + np.sin(t / 50 + p) + 0.2 * rng.randn(t.size)] for p in range(4)]
    w = make_windows(trials, n_primer=60, horizon=5, stride=5)
    est = ESNRegressor(30, horizon=5, random_state=0).fit(w.X, w.y, groups=w.groups)
    frames = trials[0][:400]
    fired = {}
    for risk in (None, 0.05):
        controller = SlipController(est, horizon=5, n_primer=60, risk=risk,
                                    force_threshold_n=2.2)
        fired[risk] = next((i for i, f in enumerate(frames) if controller.update(f)), None)
        if risk is not None:
            assert controller.last_interval.shape == (5, 3, 2)
            assert np.all(controller.last_interval[..., 0] <= controller.last_forecast)
    # the interval's lower force bound crosses 2.2 N before the forecast does
    assert fired[0.05] is not None and (fired[None] is None or fired[0.05] < fired[None])
    for bad in (0, 0.5, -1, True):
        with pytest.raises(ValueError, match="risk"):
            SlipController(est, horizon=5, risk=bad)
    with pytest.raises(ValueError, match="forecaster"):
        SlipController(risk=0.1)


# ------------------------------------------------------------------ the user guide
def test_user_guide_page_runs():
    import re
    from pathlib import Path

    page = Path(__file__).resolve().parents[1] / "docs" / "user_guide" / "intervals.rst"
    if not page.exists():
        pytest.skip("no docs/ in this checkout")
    text = page.read_text(encoding="utf-8")
    blocks = re.findall(r"^\.\. code-block:: python\n\n((?:   .*\n|\n)+)", text, flags=re.M)
    assert len(blocks) == 3
    namespace = {}
    for block in blocks:
        code = "\n".join(line[3:] for line in block.splitlines())
        exec(compile(code, str(page), "exec"), namespace)
    assert namespace["intervals"].shape == namespace["test"].y.shape + (2,)
    assert namespace["both"].shape == namespace["test"].y.shape + (2, 2)
    assert namespace["same"]  # the static stream interval is predict_interval's
    assert namespace["adaptive"].miscoverage.shape == (40,)
    assert namespace["controller"].risk == 0.05
    # the slip rule's two results the page states
    rule = namespace["slip_rule"]
    assert not rule([55.2, 46.0, 1.5])
    assert rule([55.2, 46.0, 1.5], interval=[[54, 56], [45, 47], [0.5, 2.5]])


def test_slip_study_checks_the_risk_before_any_simulation():
    from sktactile.experiments import slip_anticipation_study

    for bad in (0, 0.5, "0.1", True):
        with pytest.raises(ValueError, match="risk"):
            slip_anticipation_study(risk=bad)
