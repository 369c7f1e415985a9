"""Tests of sktactile.model_selection.backtest: rolling-origin backtests of a forecaster."""

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import BaseEstimator, clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.datasets import make_quasi_periodic
from sktactile.model_selection import _backtest, backtest

# a backtest refits on the windows of one recording, which all overlap: the lagged ridge
# says its held-out choice cannot keep them apart (what the user sees too)
pytestmark = pytest.mark.filterwarnings("ignore::sktactile.exceptions.OverlappingWindowsWarning")


class MeanFuture(BaseEstimator):
    """Test double: forecasts the mean future it has learnt and logs every call.

    ``partial_fit`` is exact (parts learnt one after another give the mean of all of
    them); the log holds each call with the window origins it received, decoded from
    channel 0 of the recordings below, which holds the step.
    """

    def __init__(self, horizon=2):
        self.horizon = horizon

    def _log(self, kind, X):
        self.log_.append((kind, (np.asarray(X)[:, -1, 0] + 1).astype(int).tolist()))

    def fit(self, X, y):
        X, y = np.asarray(X), np.asarray(y)
        self.n_features_in_ = X.shape[2]
        self.sum_, self.count_ = y.sum(axis=0), len(y)
        self.log_ = []
        self._log("fit", X)
        return self

    def partial_fit(self, X, y):
        if not hasattr(self, "sum_"):  # the first call fits (logged as the fit)
            return self.fit(X, y)
        X, y = np.asarray(X), np.asarray(y)
        self.sum_, self.count_ = self.sum_ + y.sum(axis=0), self.count_ + len(y)
        self._log("partial_fit", X)
        return self

    def predict(self, X):
        check_is_fitted(self)
        self._log("predict", X)
        return np.broadcast_to(self.sum_ / self.count_, (len(X), *self.sum_.shape)).copy()


def _clock(n_steps, recording=0):
    """A recording whose channel 0 is the step and channel 1 the recording's number."""
    return np.c_[np.arange(n_steps, dtype=float), np.full(n_steps, float(recording))]


def _signal(n_steps=160, seed=0, n_channels=3):
    return make_quasi_periodic(1, n_steps, n_channels, rate=20, period=1.0,
                               random_state=seed)[0]


def _cut(R, t, n_primer, horizon):
    return R[t - n_primer : t], R[t : t + horizon]


def _training(R, end, n_primer, horizon, w):
    """The training windows of R (origins n_primer, n_primer + w, ...) ending by ``end``."""
    o = [o for o in range(n_primer, len(R) - horizon + 1, w) if o + horizon <= end]
    return (np.stack([R[t - n_primer : t] for t in o]),
            np.stack([R[t : t + horizon] for t in o]))


def _scores(forecasts, truth):
    err = np.asarray(forecasts) - np.asarray(truth)
    return np.abs(err).mean(axis=0), np.sqrt((err**2).mean(axis=0))


# ------------------------------------------------------------------ against a hand loop
@pytest.mark.parametrize("make", [
    lambda: LaggedRidgeForecaster(lags=(1, 2, 4), cv=3, horizon=5),
    lambda: RepeatLastForecaster(horizon=5),
], ids=["lagged_ridge", "repeat_last"])
def test_none_matches_a_hand_written_loop(make):
    R, P, H, w, start, stride = _signal(), 12, 5, 3, 80, 4
    result = backtest(make(), R, n_primer=P, start=start, stride=stride,
                      train_windows_stride=w, return_forecasts=True)
    model = make().fit(*_training(R, start, P, H, w))
    origins = list(range(start, len(R) - H + 1, stride))
    forecasts, truth = [], []
    for t in origins:
        primer, future = _cut(R, t, P, H)
        forecasts.append(model.predict(primer[None])[0])
        truth.append(future)
    mae, rmse = _scores(forecasts, truth)
    assert_array_equal(result.origins, np.c_[np.zeros(len(origins), int), origins])
    assert_allclose(result.forecasts, forecasts, rtol=1e-10, atol=1e-12)
    assert_array_equal(result.truth, truth)
    assert result.error_by_lead.shape == (H, 3)
    assert_allclose(result.error_by_lead, mae, rtol=1e-10)
    assert_allclose(result.rmse_by_lead, rmse, rtol=1e-10)
    assert result.mae == pytest.approx(mae.mean())
    assert_array_equal(result.output_channels, [0, 1, 2])
    assert result.n_updates == 1


@pytest.mark.parametrize("make", [
    lambda: LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=4),
    lambda: RepeatLastForecaster(horizon=4),
], ids=["lagged_ridge", "repeat_last"])
@pytest.mark.parametrize("refit_every", [1, 3])
def test_refit_matches_a_hand_written_loop(make, refit_every):
    R, P, H, w, start, stride = _signal(120, seed=1), 8, 4, 2, 50, 3
    result = backtest(make(), R, n_primer=P, start=start, stride=stride, update="refit",
                      refit_every=refit_every, train_windows_stride=w, return_forecasts=True)
    origins = list(range(start, len(R) - H + 1, stride))
    forecasts, n_fits = [], 0
    for j, t in enumerate(origins):
        if j % refit_every == 0:  # every refit point has new windows here (stride >= w)
            model = make().fit(*_training(R, t, P, H, w))
            n_fits += 1
        forecasts.append(model.predict(_cut(R, t, P, H)[0][None])[0])
    assert_allclose(result.forecasts, forecasts, rtol=1e-10, atol=1e-12)
    assert result.n_updates == n_fits
    assert_allclose(result.error_by_lead, _scores(forecasts, result.truth)[0], rtol=1e-10)


def test_refit_on_a_fitted_estimator_ignores_its_fit():
    R = _signal(120, seed=2)
    kw = {"n_primer": 8, "start": 60, "stride": 5, "update": "refit",
          "train_windows_stride": 2}
    fitted = LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=4).fit(_signal(120, seed=3))
    a = backtest(fitted, R, **kw)
    b = backtest(clone(fitted), R, **kw)
    assert_array_equal(a.error_by_lead, b.error_by_lead)


def test_refit_is_skipped_when_no_window_has_ended():
    # training windows every 10 steps (their futures end at 5, 15, ..., 55), origins at
    # every step from 30: fits at 30, then only where a window has ended (35, 45, 55)
    result = backtest(MeanFuture(horizon=2), _clock(60), n_primer=3, start=30,
                      update="refit", train_windows_stride=10)
    assert result.n_updates == 4
    assert [o for kind, o in result.estimator.log_] == [[3, 13, 23, 33, 43, 53],
                                                        list(range(55, 59))]


def test_refit_without_a_training_window_raises():
    with pytest.raises(ValueError, match=r"No training window ends by the first origin "
                                         r"\(step 6\).*3 \+ 4 steps"):
        backtest(RepeatLastForecaster(horizon=4), _clock(40), n_primer=3, start=6,
                 update="refit")


def test_none_on_a_fitted_estimator_starts_at_the_first_full_primer():
    R, P, H = _signal(), 12, 5
    fitted = LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=H).fit(_signal(seed=4))
    result = backtest(fitted, R, n_primer=P, stride=10, return_forecasts=True)
    assert result.origins[0].tolist() == [0, P]
    assert result.n_updates == 0
    primers = np.stack([R[t - P : t] for t in result.origins[:, 1]])
    assert_allclose(result.forecasts, fitted.predict(primers), rtol=1e-12)


def test_default_start_of_an_unfitted_estimator_is_the_middle():
    result = backtest(RepeatLastForecaster(horizon=3), _clock(41), n_primer=4, stride=5)
    assert result.origins[:, 1].tolist() == [20, 25, 30, 35]


def test_a_fractional_start_is_a_fraction_of_each_recording():
    result = backtest(RepeatLastForecaster(horizon=2), [_clock(40), _clock(21, 1)],
                      n_primer=3, start=0.5, stride=6)
    assert result.origins.tolist() == [[0, 20], [0, 26], [0, 32], [0, 38], [1, 10], [1, 16]]


def test_origins_before_the_first_full_primer_are_dropped_on_the_grid():
    result = backtest(RepeatLastForecaster(horizon=2).fit(_clock(10)), _clock(20),
                      n_primer=5, start=1, stride=3)
    assert result.origins[:, 1].tolist() == [7, 10, 13, 16]


def test_known_future_forecasts_the_other_channels_from_the_plan():
    R, P, H, w, start, stride = _signal(n_channels=3), 10, 4, 3, 80, 7
    make = lambda: LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=H,  # noqa: E731
                                         known_future=[2])
    result = backtest(make(), R, n_primer=P, start=start, stride=stride,
                      train_windows_stride=w, return_forecasts=True)
    assert_array_equal(result.output_channels, [0, 1])

    def inputs(t):  # the primer, then the plan of channel 2 (the others unknown)
        x = R[t - P : t + H].copy()
        x[P:, :2] = np.nan
        return x

    train = range(P, len(R) - H + 1, w)
    train = [t for t in train if t + H <= start]
    model = make().fit(np.stack([inputs(t) for t in train]),
                       np.stack([R[t : t + H, :2] for t in train]))
    origins = range(start, len(R) - H + 1, stride)
    assert_allclose(result.forecasts, model.predict(np.stack([inputs(t) for t in origins])),
                    rtol=1e-10)
    assert_array_equal(result.truth, np.stack([R[t : t + H, :2] for t in origins]))


@settings(max_examples=40, deadline=None)
@given(lengths=st.lists(st.integers(8, 40), min_size=1, max_size=3),
       n_primer=st.integers(1, 6), horizon=st.integers(1, 4), start=st.integers(0, 20),
       stride=st.integers(1, 5), w=st.integers(1, 4),
       update=st.sampled_from(["none", "refit", "partial_fit"]))
def test_origins_and_learnt_windows_follow_the_rules(lengths, n_primer, horizon, start,
                                                     stride, w, update):
    """Every origin on the grid with a full primer and future is forecast, by a model that
    has learnt exactly the windows ending by its step (by ``start`` for "none")."""
    R = [_clock(n, r) + 1000 * r for r, n in enumerate(lengths)]
    expected = [(r, t) for r, n in enumerate(lengths) for t in range(start, n - horizon + 1,
                                                                    stride) if t >= n_primer]
    grid = {r: [o for o in range(n_primer, n - horizon + 1, w)] for r, n in enumerate(lengths)}
    kw = {"n_primer": n_primer, "start": start, "stride": stride, "update": update,
          "train_windows_stride": w, "return_forecasts": True}
    bound = lambda t: start if update == "none" else max(t, start)  # noqa: E731
    if not all(any(r == e[0] for e in expected) for r in range(len(lengths))):
        with pytest.raises(ValueError, match="too short for one origin"):
            backtest(MeanFuture(horizon=horizon), R, **kw)
        return
    first = min(t for _, t in expected)
    if not any(o + horizon <= (first if update == "refit" else start)
               for r in grid for o in grid[r]):
        with pytest.raises(ValueError, match="No training window ends by"):
            backtest(MeanFuture(horizon=horizon), R, **kw)
        return
    result = backtest(MeanFuture(horizon=horizon), R, **kw)
    assert result.origins.tolist() == [list(e) for e in expected]
    for (r, t), forecast, truth in zip(result.origins, result.forecasts, result.truth,
                                       strict=True):
        assert_array_equal(truth[:, 0], R[r][t : t + horizon, 0])
        learnt = [R[q][o : o + horizon] for q in grid for o in grid[q]
                  if o + horizon <= bound(t)]
        assert_allclose(forecast, np.mean(learnt, axis=0))


# ------------------------------------------------------------------ partial_fit
def test_partial_fit_receives_each_window_once_when_its_future_has_ended():
    # training windows at origins 3, 5, ..., 17 (n_primer 3 + horizon 2 steps each),
    # forecast origins 9, 13, 17: the windows ending by an origin arrive before it
    result = backtest(MeanFuture(horizon=2), _clock(20), n_primer=3, start=9, stride=4,
                      update="partial_fit", train_windows_stride=2, return_forecasts=True)
    assert result.estimator.log_ == [
        ("fit", [3, 5, 7]),  # their futures end at 5, 7, 9 <= start
        ("predict", [9]),
        ("partial_fit", [9, 11]),  # ended at 11 and 13, after 9 and by 13
        ("predict", [13]),
        ("partial_fit", [13, 15]),
        ("predict", [17]),
    ]
    assert result.n_updates == 3
    learnt = {9: [3, 5, 7], 13: [3, 5, 7, 9, 11], 17: [3, 5, 7, 9, 11, 13, 15]}
    for forecast, t in zip(result.forecasts, result.origins[:, 1], strict=True):
        steps = np.mean([[o, o + 1] for o in learnt[t]], axis=0)
        assert_allclose(forecast[:, 0], steps)


def test_partial_fit_batches_the_origins_between_updates():
    result = backtest(MeanFuture(horizon=2), _clock(30), n_primer=3, start=13, stride=1,
                      update="partial_fit", train_windows_stride=5)
    # windows at origins 3, 8, ..., 28: their futures end at 5, 10, ..., 30
    assert result.estimator.log_ == [
        ("fit", [3, 8]), ("predict", [13, 14]),
        ("partial_fit", [13]), ("predict", [15, 16, 17, 18, 19]),
        ("partial_fit", [18]), ("predict", [20, 21, 22, 23, 24]),
        ("partial_fit", [23]), ("predict", [25, 26, 27, 28]),
    ]


def test_exact_partial_fit_equals_refit():
    R = [_clock(50), _clock(37, 1)]
    kw = {"n_primer": 4, "start": 20, "stride": 3, "train_windows_stride": 2,
          "return_forecasts": True}
    refit = backtest(MeanFuture(horizon=3), R, update="refit", **kw)
    partial = backtest(MeanFuture(horizon=3), R, update="partial_fit", **kw)
    assert_allclose(partial.forecasts, refit.forecasts)
    assert partial.n_updates == refit.n_updates  # a window ends between any two origins


def test_partial_fit_of_a_fitted_estimator_learns_the_windows_after_start():
    fitted = MeanFuture(horizon=2).fit(np.zeros((1, 3, 2)), np.zeros((1, 2, 2)))
    before = copy.deepcopy(fitted.__dict__)
    result = backtest(fitted, _clock(20), n_primer=3, start=9, stride=4,
                      update="partial_fit", train_windows_stride=2)
    assert [e for e in result.estimator.log_ if e[0] == "partial_fit"] == [
        ("partial_fit", [9, 11]), ("partial_fit", [13, 15])]
    assert fitted.log_ == before["log_"] and fitted.count_ == 1  # the user's is untouched


def test_partial_fit_needs_the_method():
    with pytest.raises(TypeError, match="RepeatLastForecaster has no partial_fit"):
        backtest(RepeatLastForecaster(horizon=2), _clock(30), n_primer=3,
                 update="partial_fit")


# ------------------------------------------------------------------ several recordings
def test_origins_never_cross_recordings():
    R = [_clock(30), _clock(24, 1)]
    result = backtest(RepeatLastForecaster(horizon=2), R, n_primer=3, start=12, stride=5,
                      return_forecasts=True)
    assert result.origins.tolist() == [[0, 12], [0, 17], [0, 22], [0, 27],
                                       [1, 12], [1, 17], [1, 22]]
    for (r, t), forecast, truth in zip(result.origins, result.forecasts, result.truth,
                                       strict=True):
        assert_array_equal(forecast, [[t - 1, r]] * 2)  # the last frame of its own primer
        assert_array_equal(truth, [[t, r], [t + 1, r]])


def test_recordings_share_one_clock():
    # a window of either recording is learnt once its future ends by the origin's step
    R = [_clock(30), 100 + _clock(24, 1)]
    result = backtest(MeanFuture(horizon=2), R, n_primer=3, start=12, stride=5,
                      update="partial_fit", train_windows_stride=4)
    log = result.estimator.log_
    # (recording 1's windows decode to origins 100 steps later)
    assert log[0] == ("fit", [3, 7, 103, 107])  # ends 5, 9 <= 12
    assert log[1] == ("predict", [12, 112])
    assert log[2] == ("partial_fit", [11, 15, 111, 115])  # ends 13, 17 <= 17
    assert log[3] == ("predict", [17, 117])
    assert result.origins[:, 0].tolist() == [0, 0, 0, 0, 1, 1, 1]


def test_a_3d_batch_is_a_list_of_recordings():
    R = make_quasi_periodic(2, 60, 2, rate=20, period=1.0, random_state=0)
    kw = {"n_primer": 5, "start": 30, "stride": 4, "return_forecasts": True}
    a = backtest(RepeatLastForecaster(horizon=3), R, **kw)
    b = backtest(RepeatLastForecaster(horizon=3), list(R), **kw)
    assert_array_equal(a.origins, b.origins)
    assert_array_equal(a.forecasts, b.forecasts)


# ------------------------------------------------------------------ invariants
def test_the_users_estimator_is_not_modified():
    R = _signal()
    unfitted = LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=5)
    for update in ("none", "refit"):
        backtest(unfitted, R, n_primer=10, stride=20, update=update)
    with pytest.raises(NotFittedError):
        check_is_fitted(unfitted)
    fitted = LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=5).fit(_signal(seed=5))
    before = pickle.dumps(fitted)
    result = backtest(fitted, R, n_primer=10, stride=20)
    assert result.estimator is not fitted
    assert pickle.dumps(fitted) == before


def test_the_result_does_not_depend_on_the_batches(monkeypatch):
    R = [_signal(seed=6), _signal(130, seed=7)]
    kw = {"n_primer": 10, "start": 60, "stride": 3, "train_windows_stride": 5,
          "return_forecasts": True}
    make = lambda: LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=5)  # noqa: E731
    whole = backtest(make(), R, **kw)
    monkeypatch.setattr(_backtest, "_BATCH_VALUES", 2 * 5 * 3)  # 2 origins a batch
    batched = backtest(make(), R, **kw)
    assert_allclose(batched.forecasts, whole.forecasts, rtol=1e-12)
    assert_allclose(batched.error_by_lead, whole.error_by_lead, rtol=1e-12)


def test_forecasts_are_kept_only_on_request():
    result = backtest(RepeatLastForecaster(horizon=2), _clock(20), n_primer=3)
    assert "forecasts" not in result and "truth" not in result
    assert isinstance(result.mae, float)


def test_the_backtest_is_deterministic():
    R = _signal(seed=8)
    kw = {"n_primer": 10, "start": 60, "stride": 9, "update": "refit", "refit_every": 2}
    a = backtest(LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=5), R, **kw)
    b = backtest(LaggedRidgeForecaster(lags=(1, 2), cv=3, horizon=5), R, **kw)
    assert_array_equal(a.error_by_lead, b.error_by_lead)


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("X, message", [
    (np.arange(10.0), r"one recording of shape \(n_steps, n_channels\).*got shape \(10,\)"),
    (np.zeros((2, 3, 4, 5)), r"got shape \(2, 3, 4, 5\)"),
    ([], "empty list"),
    ([np.zeros((20, 2)), np.zeros((20, 3))], r"same channels; got \[2, 3\]"),
    ([np.zeros((20, 2)), np.zeros(20)], r"X\[1\] has shape \(20,\)"),
    (np.r_[np.zeros((19, 2)), [[np.nan, 0.0]]], "NaN"),
    ([np.zeros((20, 2)), np.r_[np.zeros((19, 2)), [[np.inf, 0]]]], r"X\[1\].*infinity"),
])
def test_bad_recordings_raise(X, message):
    with pytest.raises(ValueError, match=message):
        backtest(RepeatLastForecaster(horizon=2), X, n_primer=3)


@pytest.mark.parametrize("kw, message", [
    ({"n_primer": 0}, "'n_primer' parameter"),
    ({"stride": 0}, "'stride' parameter"),
    ({"update": "online"}, "'update' parameter"),
    ({"start": 1.5}, "'start' parameter"),
    ({"start": -1}, "'start' parameter"),
    ({"refit_every": 0, "update": "refit"}, "'refit_every' parameter"),
    ({"train_windows_stride": 0}, "'train_windows_stride' parameter"),
    ({"refit_every": 2}, r"refit_every=2 .* got update='none'"),
])
def test_bad_parameters_raise(kw, message):
    with pytest.raises(ValueError, match=message):
        backtest(RepeatLastForecaster(horizon=2), _clock(30), **{"n_primer": 3, **kw})


def test_a_recording_too_short_for_one_origin_is_named():
    R = [_clock(40), _clock(15, 1)]
    with pytest.raises(ValueError, match=r"X\[1\] \(recording 1\) has 15 steps, too short "
                                         r"for one origin.*needs at least 17 steps"):
        backtest(RepeatLastForecaster(horizon=2), R, n_primer=3, start=15)
    with pytest.raises(ValueError, match=r"^X has 4 steps.*needs at least 5 steps"):
        backtest(RepeatLastForecaster(horizon=2).fit(_clock(9)), _clock(4), n_primer=3)


def test_no_training_window_before_start_raises():
    with pytest.raises(ValueError, match=r"No training window ends by start \(steps \[6\]\)"):
        backtest(RepeatLastForecaster(horizon=4), _clock(40), n_primer=3, start=6)


def test_an_estimator_without_a_horizon_raises():
    from sktactile.esn import ESNRegressor

    with pytest.raises(ValueError, match="ESNRegressor has horizon=None"):
        backtest(ESNRegressor(10, horizon=None), _clock(30), n_primer=3)
    with pytest.raises(ValueError, match="'estimator' parameter"):
        backtest(object(), _clock(30), n_primer=3)


def test_a_fitted_estimator_of_other_channels_raises():
    fitted = RepeatLastForecaster(horizon=2).fit(np.zeros((1, 5, 3)))
    with pytest.raises(ValueError, match="X has 2 channels, but the fitted "
                                         "RepeatLastForecaster is expecting 3"):
        backtest(fitted, _clock(30), n_primer=3)


def test_bad_known_future_raises_before_any_fit():
    est = LaggedRidgeForecaster(horizon=2, known_future=[0, 1])
    with pytest.raises(ValueError, match=r"known_future=\[0, 1\] must be distinct channel"):
        backtest(est, _clock(30), n_primer=3)


def test_predictions_of_the_wrong_shape_raise():
    class Flat(MeanFuture):
        def predict(self, X):
            return super().predict(X)[:, :1]

    with pytest.raises(ValueError, match=r"Flat.predict returned forecasts of shape "
                                         r"\(3, 1, 2\) for 3 primers; expected \(3, 2, 2\)"):
        backtest(Flat(horizon=2), _clock(30), n_primer=3, start=20, stride=3)
