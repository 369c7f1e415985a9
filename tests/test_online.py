"""partial_fit, forgetting and the learning stream (issue #27)."""

import pickle

import numpy as np
import pytest

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.esn import AudioESNForecaster, ESNRegressor, ESNSequenceRegressor
from sktactile.nvar import NVARForecaster
from sktactile.utils import _ridge as ridge

H = 12


def _series(n=2400, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.05
    return (np.c_[np.sin(t), np.cos(0.7 * t), 0.5 * np.sin(1.3 * t + 0.4)]
            + 0.02 * rng.normal(size=(n, 3)))


def _windows(S, n_primer=40, stride=9):
    W = np.stack([S[i : i + n_primer + H] for i in range(0, len(S) - n_primer - H, stride)])
    return W[:, :n_primer], W[:, n_primer:]


X, Y = _windows(_series())
PARTS = [slice(0, 70), slice(70, 160), slice(160, None)]


def _in_parts(est, X, Y, parts=PARTS, groups=None):
    for p in parts:
        est.partial_fit(X[p], Y[p], None if groups is None else groups[p])
    return est


def _rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b))


ESN = dict(n_reservoir=15, horizon=H, alpha=1e-2, standardize=False, random_state=0)


@pytest.mark.parametrize("params", [
    dict(strategy="direct", horizon_rank=None, readout_rank=None),
    dict(strategy="direct", horizon_rank=None, readout_rank=None, known_future=[2]),
    dict(strategy="recursive"),
    dict(strategy="recursive", known_future=[2]),
])
def test_partial_fit_equals_fit_on_all_parts(params):
    p = {**ESN, **params}
    y = Y[:, :, :2] if params.get("known_future") else Y
    Xk = X
    if params.get("known_future"):  # primer then the plan of channel 2
        Xk = np.concatenate([X, Y], axis=1)
    full = ESNRegressor(**p).fit(Xk, y)
    part = _in_parts(ESNRegressor(**p), Xk, y)
    assert _rel(part.readout_, full.readout_) < 1e-8
    if full.__dict__.get("readout_basis_") is not None:
        assert _rel(part.readout_basis_, full.readout_basis_) < 1e-8
    assert _rel(part.predict(Xk[:7]), full.predict(Xk[:7])) < 1e-8
    # fit keeps what a later partial_fit needs too
    assert part.online_nbytes_ > 0 and full.online_nbytes_ > 0


def test_partial_fit_sequence_regression_equals_fit():
    S = _series(900)
    Xs = np.stack([S[i : i + 60, :2] for i in range(0, 800, 20)])
    ys = np.stack([S[i : i + 60, 2] for i in range(0, 800, 20)])
    p = dict(n_reservoir=15, alpha=1e-3, standardize=False, random_state=1)
    full = ESNRegressor(**p).fit(Xs, ys)
    part = _in_parts(ESNRegressor(**p), Xs, ys, [slice(0, 10), slice(10, 25), slice(25, None)])
    assert part.readout_.ndim == 1
    assert _rel(part.readout_, full.readout_) < 1e-8


def test_partial_fit_audio_equals_fit():
    rng = np.random.default_rng(3)
    Xa = rng.normal(size=(240, 6, 5))
    Ya = Xa[:, -2:, :2].sum(1)[:, None, :] + np.cumsum(rng.normal(size=(240, 12, 2)), 1)
    p = dict(n_reservoir=15, alpha=0.1, standardize=False, random_state=0)
    full = AudioESNForecaster(**p).fit(Xa, Ya)
    part = _in_parts(AudioESNForecaster(**p), Xa, Ya, [slice(0, 80), slice(80, 150),
                                                        slice(150, None)])
    assert _rel(part.readout_, full.readout_) < 1e-8
    assert _rel(part.predict(Xa[:5]), full.predict(Xa[:5])) < 1e-8
    # per-window targets (1-D and 2-D y): each target a channel of its own
    for y in (Ya[:, 3, 0], Ya[:, 3]):
        full = AudioESNForecaster(**p).fit(Xa, y)
        part = _in_parts(AudioESNForecaster(**p), Xa, y, [slice(0, 80), slice(80, None)])
        assert _rel(part.predict(Xa[:5]), full.predict(Xa[:5])) < 1e-8


def _lagged_rows(U, k, n_primer):
    """Hand-made rows of the lagged ridge (delta target) of standardised windows."""
    Z = np.c_[np.ones(len(U)), U[:, n_primer - k : n_primer].reshape(len(U), -1)]
    Yd = (U[:, n_primer:] - U[:, n_primer - 1 : n_primer]).reshape(len(U), -1)
    return Z, Yd


def _weighted_ridge(Z, Yd, w, alpha):
    Zw = Z * np.sqrt(w)[:, None]
    A = Zw.T @ Zw + alpha * np.diag(np.r_[0.0, np.ones(Z.shape[1] - 1)])
    return np.linalg.solve(A, Zw.T @ (Yd * np.sqrt(w)[:, None]))


@pytest.mark.parametrize("factor", [1.0, 0.5])
def test_lagged_ridge_partial_fit_against_weighted_batch_ridge(factor):
    est = _in_parts(LaggedRidgeForecaster(lags=3, alphas=[0.1], horizon=H,
                                          forgetting_factor=factor), X, Y)
    S = np.concatenate([X, Y], axis=1)
    U = (S - est.center_) / est.scale_  # the first call's scaling
    Z, Yd = _lagged_rows(U, 3, X.shape[1])
    ages = np.empty(len(X))
    for age, p in zip((2, 1, 0), PARTS, strict=True):
        ages[p] = age
    expected = _weighted_ridge(Z, Yd, factor ** ages, 0.1)
    assert _rel(est.coef_, expected) < 1e-8


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_forgetting_is_a_weighted_batch_ridge(strategy):
    # with forgetting 1/2, parts (A, B) weigh (1/2, 1): the ridge of the sums
    # (A + 2 B) / 2 with alpha / 2, i.e. the parts (A, B, B) without forgetting and
    # twice the alpha
    p = {**ESN, "strategy": strategy}
    if strategy == "direct":  # the factors are the direct readout's only
        p.update(horizon_rank=None, readout_rank=None)
    A, B = slice(0, 90), slice(90, None)
    forget = _in_parts(ESNRegressor(**p, forgetting_factor=0.5), X, Y, [A, B])
    p["alpha"] = 2 * ESN["alpha"]
    repeat = _in_parts(ESNRegressor(**p), X, Y, [A, B, B])
    assert _rel(forget.readout_, repeat.readout_) < 1e-8


def test_alpha_auto_chosen_again_from_the_accumulated_held_out_sums():
    # parts by group: the held-out blocks are the groups, as fit(all, groups) makes them
    groups = np.repeat(["a", "b", "c", "d"], [50, 40, 60, len(X) - 150])
    parts = [slice(0, 90), slice(90, 150), slice(150, None)]
    p = {**ESN, "alpha": "auto", "horizon_rank": None, "readout_rank": None}
    full = ESNRegressor(**p).fit(X, Y, groups=groups)
    part = _in_parts(ESNRegressor(**p), X, Y, parts, groups)
    first = ESNRegressor(**p).partial_fit(X[:90], Y[:90], groups[:90])
    assert part.alpha_ == full.alpha_
    assert _rel(part.alpha_errors_, full.alpha_errors_) < 1e-8
    assert _rel(part.readout_, full.readout_) < 1e-8
    # and it moved with the data: the errors are not the first call's
    assert part.alpha_errors_.shape == first.alpha_errors_.shape
    assert not np.allclose(part.alpha_errors_, first.alpha_errors_)


def test_horizon_basis_is_the_first_calls():
    # with the default horizon basis, the later calls solve the ridge on the targets'
    # coordinates on the first call's basis: the full ridge projected on it
    p = {**ESN, "horizon_rank": 4, "readout_rank": None}
    part = _in_parts(ESNRegressor(**p), X, Y)
    full = ESNRegressor(**{**p, "horizon_rank": None}).fit(X, Y)
    phi = part.horizon_basis_
    first = ESNRegressor(**p).partial_fit(X[PARTS[0]], Y[PARTS[0]])
    np.testing.assert_array_equal(phi, first.horizon_basis_)
    expected = ridge.to_horizon_basis(full.readout_, phi, 3)
    assert _rel(part.readout_, expected) < 1e-8


@pytest.mark.parametrize("params", [
    dict(alpha=1e-2, horizon_rank=None, readout_rank=None),
    dict(alpha="auto", horizon_rank=4, readout_rank=None),  # a horizon basis, alpha kept
    dict(alpha="auto", horizon_rank=4, readout_rank=None, readout_dtype="float32"),
    # a reduced rank: reduced again from the updated readout
    dict(alpha=1e-2, horizon_rank=None, readout_rank=5),
    dict(alpha="auto", horizon_rank=4, readout_rank=5),
])
def test_one_window_calls_update_the_kept_inverse_exactly(params):
    # a call of one window without groups and without forgetting updates the readout
    # by the Woodbury identity from the kept inverse: the same readout as the solve on
    # the kept sums, and (no horizon basis, a numeric alpha) as fit on all the windows
    p = {**ESN, **params}
    est = ESNRegressor(**p).partial_fit(X[:120], Y[:120])
    assert est._online.update is None
    for i in range(120, 150):
        est.partial_fit(X[i : i + 1], Y[i : i + 1])
        if i == 120:  # the first one-window call solves and keeps the inverse
            assert est._online.update is not None
        if i == 135:  # a pickled model goes on identically
            copy = pickle.loads(pickle.dumps(est))
    for i in range(136, 150):
        copy.partial_fit(X[i : i + 1], Y[i : i + 1])
    np.testing.assert_array_equal(copy.readout_, est.readout_)
    assert est.readout_.dtype == np.dtype(est.readout_dtype)
    assert est.online_nbytes_ > est._online.update.nbytes > 0
    solved = pickle.loads(pickle.dumps(est))
    exact, _ = solved._solve_direct_online()
    assert _rel(est._online.update.W, exact) < 1e-9
    tol = 1e-8 if est.readout_dtype == "float64" else 1e-6
    # the readout as a whole (a reduced rank's factors are defined up to their signs)
    eye = np.eye(est.readout_.shape[0])
    assert _rel(est._apply_readout(eye), solved._apply_readout(eye)) < tol
    assert (est.readout_basis_ is None) == (params["readout_rank"] is None)
    if params["alpha"] != "auto":
        full = ESNRegressor(**p).fit(X[:150], Y[:150])
        assert _rel(est._apply_readout(eye), full._apply_readout(eye)) < 1e-8


def test_the_kept_inverse_is_dropped_by_other_calls():
    # ranks chosen from the held-out sums ("auto") at each solve: no kept inverse
    reduced = ESNRegressor(**{**ESN, "alpha": "auto", "readout_rank": "auto"}).partial_fit(
        X[:120], Y[:120])
    reduced.partial_fit(X[120:121], Y[120:121])
    assert reduced._online.update is None
    est = ESNRegressor(**{**ESN, "alpha": "auto", "readout_rank": None}).partial_fit(
        X[:120], Y[:120])
    est.partial_fit(X[120:121], Y[120:121])
    assert est._online.update is not None
    est.partial_fit(X[121:123], Y[121:123], groups=[7, 7])  # alpha chosen again
    assert est._online.update is None
    est.partial_fit(X[123:124], Y[123:124])
    assert est._online.update is not None
    est.partial_fit(X[124:170], Y[124:170])  # many rows: a solve
    assert est._online.update is None
    forgets = ESNRegressor(**{**ESN, "forgetting_factor": 0.99, "readout_rank": None}
                           ).partial_fit(X[:120], Y[:120])
    for i in range(120, 123):
        forgets.partial_fit(X[i : i + 1], Y[i : i + 1])
    assert forgets._online.update is None
    # and the readout after them is the solve on the kept sums
    solved = pickle.loads(pickle.dumps(est))
    solved._solve_direct_online()
    assert _rel(est.readout_, solved.readout_) < 1e-8


def test_pickle_mid_way_goes_on_identically():
    p = {**ESN, "alpha": "auto", "forgetting_factor": 0.9}
    a = ESNRegressor(**p).partial_fit(X[:90], Y[:90])
    b = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(a.predict(X[:4]), b.predict(X[:4]))
    a.partial_fit(X[90:], Y[90:])
    b.partial_fit(X[90:], Y[90:])
    np.testing.assert_array_equal(a.predict(X[:4]), b.predict(X[:4]))


def test_noise_goes_on_from_the_first_calls_generator():
    p = {**ESN, "noise": 0.05}
    a = _in_parts(ESNRegressor(**p), X, Y)
    b = _in_parts(ESNRegressor(**p), X, Y)
    np.testing.assert_array_equal(a.readout_, b.readout_)


def test_fit_starts_over():
    est = _in_parts(ESNRegressor(**ESN), X, Y)
    est.fit(X[:50], Y[:50])
    assert est._online.n_calls == 1  # the kept sums are the new fit's only
    np.testing.assert_allclose(est.predict(X[:3]),
                               ESNRegressor(**ESN).fit(X[:50], Y[:50]).predict(X[:3]))


def test_bad_later_call_changes_nothing():
    est = ESNRegressor(**ESN).partial_fit(X[:90], Y[:90])
    before = est.predict(X[:3])
    calls = est._online.n_calls
    with pytest.raises(ValueError, match="features"):
        est.partial_fit(X[90:, :, :2], Y[90:, :, :2])
    with pytest.raises(ValueError, match="primers of 3 steps in partial_fit"):
        est.partial_fit(X[90:, -3:], Y[90:])
    with pytest.raises(ValueError, match="horizon=12"):
        est.partial_fit(X[90:], Y[90:, :5])
    assert est._online.n_calls == calls
    np.testing.assert_array_equal(est.predict(X[:3]), before)
    lagged = LaggedRidgeForecaster(lags=2, horizon=H).partial_fit(X[:90], Y[:90])
    with pytest.raises(ValueError, match="expecting 3 features"):
        lagged.partial_fit(X[90:, :, :2], Y[90:, :, :2])


@pytest.mark.parametrize("factor", [0.0, 1.5, -1])
def test_forgetting_factor_out_of_range(factor):
    with pytest.raises(ValueError, match="forgetting_factor"):
        ESNRegressor(**ESN, forgetting_factor=factor).partial_fit(X, Y)


def test_alpha_per_step_on_a_horizon_basis_cannot_be_learnt_in_parts():
    p = {**ESN, "alpha": "auto", "alpha_per_step": True, "horizon_rank": 4}
    est = ESNRegressor(**p).partial_fit(X[:90], Y[:90])
    with pytest.raises(ValueError, match="horizon_rank=None"):
        est.partial_fit(X[90:], Y[90:])
    ok = _in_parts(ESNRegressor(**{**p, "horizon_rank": None}), X, Y)
    assert ok.alpha_.shape == (H,)


# ----------------------------------------------------------------------------- stream
@pytest.mark.parametrize("horizon_rank", [None, 4])
def test_learning_stream_equals_partial_fit_on_the_same_windows(horizon_rank):
    p = dict(n_reservoir=15, horizon=H, random_state=0, horizon_rank=horizon_rank,
             forgetting_factor=0.98, state_delays=[0, 5])
    S = _series(3000, seed=4)
    est = ESNRegressor(**p).partial_fit(X, Y)
    ref = ESNRegressor(**p).partial_fit(X, Y)
    period = 5
    stream = est.stream(learning_period=period, n_warmup=20)
    s2 = S[2000:2200] * 1.2 + 0.1  # a drift
    for f in s2:
        stream.update(f)
    n_solved = stream.n_learnt - stream.n_learnt % period
    assert n_solved > 100
    origins = range(21, len(s2) - H + 1)
    for o in list(origins)[:n_solved]:
        ref.partial_fit(s2[:o], s2[o : o + H])
    learnt = stream.estimator_
    assert learnt is not est
    assert _rel(learnt.readout_, ref.readout_) < 1e-8
    # the user's estimator is not changed, and the stream forecasts with what it learnt
    np.testing.assert_array_equal(est.readout_, ESNRegressor(**p).partial_fit(X, Y).readout_)
    again = learnt.stream()
    for f in s2[:80]:
        out = again.update(f)
    np.testing.assert_allclose(out, learnt.predict(s2[:80]), rtol=1e-9, atol=1e-12)


def test_learning_stream_follows_a_drift():
    p = dict(n_reservoir=20, horizon=H, random_state=0, forgetting_factor=0.995)
    est = ESNRegressor(**p).partial_fit(X, Y)
    S = _series(4000, seed=5)
    drifted = S[:, [1, 0, 2]] * np.array([1.5, 0.7, 1.0])  # the channels changed roles
    learn = est.stream(learning_period=20, n_warmup=20)
    static = est.stream()
    err_learn, err_static = [], []
    for i in range(1500):
        f_l, f_s = learn.update(drifted[i]), static.update(drifted[i])
        if i >= 1000 and i + H < 1500:
            truth = drifted[i + 1 : i + 1 + H]
            err_learn.append(np.mean(np.abs(f_l - truth)))
            err_static.append(np.mean(np.abs(f_s - truth)))
    assert np.mean(err_learn) < 0.7 * np.mean(err_static)


@pytest.mark.parametrize("alpha", [1e-2, "auto"])
def test_recursive_learning_stream_equals_partial_fit_on_the_sequence(alpha):
    p = dict(n_reservoir=15, horizon=H, strategy="recursive", n_warmup=10, alpha=alpha,
             random_state=0)
    est = ESNRegressor(**p).partial_fit(X, Y)
    ref = ESNRegressor(**p).partial_fit(X, Y)
    stream = est.stream(learning_period=7)
    s2 = _series(3000, seed=8)[2000:2300] * 1.1
    for f in s2:
        stream.update(f)
    T = len(s2)
    assert stream.n_learnt == T - 1 - 10
    n_solved = stream.n_learnt - stream.n_learnt % 7
    ref.partial_fit(s2[None, : n_solved + 10 + 1])  # the same teacher-forced rows
    assert _rel(stream.estimator_.readout_, ref.readout_) < 1e-8
    assert not np.allclose(stream.estimator_.readout_, est.readout_)  # it learnt
    assert stream.estimator_.alpha_ == est.alpha_


def test_learning_stream_errors():
    est = ESNRegressor(**ESN).partial_fit(X, Y)
    for bad in (0, 2.5, -3):
        with pytest.raises(ValueError, match="learning_period"):
            est.stream(learning_period=bad)
    seq = ESNRegressor(n_reservoir=10, alpha=1.0).partial_fit(X[:, :, :2], X[:, :, 2])
    with pytest.raises(ValueError, match="sequence regression"):
        seq.stream(learning_period=10)


@pytest.mark.parametrize("summary", ["mean", "model_space"])
def test_sequence_regressor_partial_fit_equals_fit(summary):
    from sktactile.esn import ESNSequenceRegressor

    rng = np.random.default_rng(6)
    Xs = rng.normal(size=(90, 30, 3))
    ys = np.c_[Xs[:, :, 0].mean(1), Xs[:, -5:, 1].sum(1)]
    p = dict(n_reservoir=12, alpha=1e-2, standardize=False, summary=summary,
             n_components=4, random_state=0)
    full = ESNSequenceRegressor(**p).fit(Xs, ys)
    part = _in_parts(ESNSequenceRegressor(**p), Xs, ys,
                     [slice(0, 30), slice(30, 55), slice(55, None)])
    if summary == "mean":  # the model space's axes are the first call's
        assert _rel(part.readout_, full.readout_) < 1e-8
    else:
        first = ESNSequenceRegressor(**p).fit(Xs[:30], ys[:30])
        np.testing.assert_array_equal(part.components_, first.components_)
    with pytest.raises(ValueError, match="2 outputs"):
        part.partial_fit(Xs[:5], ys[:5, 0])
    auto = _in_parts(ESNSequenceRegressor(**{**p, "alpha": "auto"}), Xs, ys,
                     [slice(0, 30), slice(30, 55), slice(55, None)])
    assert np.isfinite(auto.alpha_) and auto.predict(Xs[:3]).shape == (3, 2)


def test_backtest_with_partial_fit_equals_refit_where_partial_fit_is_exact():
    from sktactile.model_selection import backtest

    S = _series(900, seed=7)
    p = dict(n_reservoir=15, horizon=H, alpha=1e-2, standardize=False, horizon_rank=None,
             readout_rank=None, random_state=0)
    kw = dict(n_primer=40, start=500, stride=15, train_windows_stride=9,
              return_forecasts=True)
    online = backtest(ESNRegressor(**p), S, update="partial_fit", **kw)
    refit = backtest(ESNRegressor(**p), S, update="refit", **kw)
    assert online.n_updates > 5
    np.testing.assert_allclose(online.forecasts, refit.forecasts, rtol=1e-7, atol=1e-9)
    static = backtest(ESNRegressor(**p), S, update="none", **kw)
    assert not np.allclose(static.forecasts, online.forecasts)


@pytest.mark.parametrize("make", [
    lambda: ESNRegressor(**ESN),                                     # rows kept (n < D)
    lambda: ESNRegressor(**{**ESN, "horizon_rank": None}),
    lambda: ESNRegressor(**{**ESN, "strategy": "recursive"}),
    lambda: LaggedRidgeForecaster(lags=2, horizon=H),                # sums kept (n > D)
    lambda: LaggedRidgeForecaster(lags=(2, 16), horizon=H, cv=3),
])
def test_partial_fit_after_fit_continues_from_the_fitted_model(make):
    # as scikit-learn's incremental estimators: a model fitted by fit (a search's
    # best_estimator_) is adapted by partial_fit, as if its fit had been a first call
    fitted = make().fit(X[:90], Y[:90])
    assert fitted.online_nbytes_ == fitted._online.nbytes > 0
    started = make().partial_fit(X[:90], Y[:90])
    np.testing.assert_array_equal(fitted.predict(X[:3]), started.predict(X[:3]))
    fitted.partial_fit(X[90:], Y[90:])
    started.partial_fit(X[90:], Y[90:])
    np.testing.assert_allclose(fitted.predict(X[:5]), started.predict(X[:5]), rtol=1e-10,
                               atol=1e-12)
    again = pickle.loads(pickle.dumps(make().fit(X[:90], Y[:90]))).partial_fit(X[90:], Y[90:])
    np.testing.assert_allclose(again.predict(X[:5]), started.predict(X[:5]), rtol=1e-10,
                               atol=1e-12)


def test_partial_fit_after_fit_of_a_model_pickled_without_sums_is_refused():
    est = ESNRegressor(**ESN).fit(X[:90], Y[:90])
    del est._online  # what a model fitted before fit kept its sums looks like
    before = est.predict(X[:3])
    with pytest.raises(ValueError, match="keeps no readout sums"):
        est.partial_fit(X[90:], Y[90:])
    np.testing.assert_array_equal(est.predict(X[:3]), before)


def test_a_later_call_chooses_alpha_again_only_with_groups():
    p = {**ESN, "alpha": "auto"}
    first = ESNRegressor(**p).partial_fit(X[:60], Y[:60])
    alpha0 = first.alpha_
    # a later call of overlapping windows without groups keeps the fitted alpha
    kept = ESNRegressor(**p).partial_fit(X[:60], Y[:60]).partial_fit(X[60:], Y[60:])
    assert kept.alpha_ == alpha0
    manual = ESNRegressor(**{**p, "alpha": alpha0})
    manual.partial_fit(X[:60], Y[:60]).partial_fit(X[60:], Y[60:])
    assert _rel(kept.readout_, manual.readout_) < 1e-10
    # with groups, the accumulated held-out sums choose again
    g = np.repeat(["b", "c"], [60, len(X) - 120])
    again = ESNRegressor(**p).partial_fit(X[:60], Y[:60]).partial_fit(X[60:], Y[60:], g)
    assert again.alpha_errors_.shape == first.alpha_errors_.shape
    assert not np.allclose(again.alpha_errors_, first.alpha_errors_)
    lagged = LaggedRidgeForecaster(lags=2, horizon=H).partial_fit(X[:60], Y[:60])
    a0 = lagged.alpha_
    assert lagged.partial_fit(X[60:], Y[60:]).alpha_ == a0


@pytest.mark.parametrize("make, data", [
    (lambda: ESNRegressor(**ESN), "windows"),
    (lambda: ESNRegressor(**{**ESN, "strategy": "recursive"}), "windows"),
    (lambda: LaggedRidgeForecaster(lags=2, horizon=H), "windows"),
    (lambda: NVARForecaster(delay=1, horizon=H), "windows"),
    (lambda: NVARForecaster(delay=1, horizon=H, strategy="recursive"), "windows"),
    (lambda: ESNSequenceRegressor(15, random_state=0), "sequences"),
])
def test_online_nbytes_is_the_size_of_what_a_later_partial_fit_adds_to(make, data):
    # every estimator that keeps sums states their size after fit, after a first
    # partial_fit and after each later one (the sums grow with the calls' blocks)
    if data == "windows":
        first, later = (X[:90], Y[:90]), (X[90:], Y[90:])
    else:
        rng = np.random.default_rng(0)
        S, v = rng.normal(size=(40, 20, 2)), rng.normal(size=40)
        first, later = (S[:30], v[:30]), (S[30:], v[30:])
    for model in (make().fit(*first), make().partial_fit(*first)):
        assert model.online_nbytes_ == model._online.nbytes > 0
        model.partial_fit(*later)
        assert model.online_nbytes_ == model._online.nbytes > 0
