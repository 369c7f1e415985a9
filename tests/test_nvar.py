"""NVARForecaster: its features against a brute-force construction, its linear case
against the lagged ridge, its nonlinear part where the dynamics are quadratic."""

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.nvar import NVARForecaster, nvar_features


def _windows(series, n_primer, horizon, stride):
    starts = range(0, len(series) - n_primer - horizon + 1, stride)
    X = np.stack([series[s : s + n_primer] for s in starts])
    y = np.stack([series[s + n_primer : s + n_primer + horizon] for s in starts])
    return X, y


@pytest.mark.parametrize("order", [1, 2, 3])
def test_features_are_the_constant_the_lags_and_every_unique_monomial(order, rng):
    lin = rng.normal(size=(5, 4))
    out = nvar_features(lin, order)
    expected = []
    for row in lin:
        feats = [1.0, *row]
        for d in range(2, order + 1):
            feats += [np.prod(row[list(c)])
                      for c in itertools.combinations_with_replacement(range(4), d)]
        expected.append(feats)
    assert_allclose(out, np.array(expected), rtol=1e-12)


def test_window_features_read_strided_frames_newest_first(rng):
    X = rng.normal(size=(6, 12, 2))
    y = rng.normal(size=(6, 3, 2))
    model = NVARForecaster(delay=3, strides=2, order=2, horizon=3, cv=2).fit(X, y)
    assert model.n_lags_ == 5 and model.n_nvar_features_ == 1 + 6 + 21
    U = (X - model.center_) / model.scale_
    feats = model._features(U, 12, model.n_lags_, None)
    lin = np.concatenate([U[:, 11], U[:, 9], U[:, 7]], axis=1)
    assert_allclose(feats, nvar_features(lin, 2), rtol=1e-12)


def test_order_one_is_the_lagged_ridge(rng):
    t = np.arange(2000) * 0.05
    series = np.c_[np.sin(t), np.cos(1.3 * t)] + 0.05 * rng.normal(size=(2000, 2))
    X, y = _windows(series, 30, 10, 25)
    nvar = NVARForecaster(delay=4, order=1, horizon=10).fit(X, y)
    ridge = LaggedRidgeForecaster(lags=4, horizon=10).fit(X, y)
    assert nvar.alpha_ == ridge.alpha_
    assert_allclose(nvar.predict(X[:7]), ridge.predict(X[:7]), rtol=1e-8, atol=1e-10)


def test_quadratic_dynamics_are_learnt_by_the_monomials():
    # the logistic map x' = 3.8 x (1 - x): chaotic, its next value a quadratic of this one
    x = np.empty(1600)
    x[0] = 0.4
    for k in range(1599):
        x[k + 1] = 3.8 * x[k] * (1 - x[k])
    series = x[:, None]
    X, y = _windows(series, 10, 1, 11)
    train, test = slice(0, 100), slice(100, None)
    nvar = NVARForecaster(delay=1, order=2, horizon=1).fit(X[train], y[train])
    ridge = LaggedRidgeForecaster(lags=(1, 2, 4), horizon=1).fit(X[train], y[train])
    err_nvar = np.sqrt(np.mean((nvar.predict(X[test]) - y[test]) ** 2))
    err_ridge = np.sqrt(np.mean((ridge.predict(X[test]) - y[test]) ** 2))
    assert err_nvar < 1e-3 * np.std(series)
    assert err_ridge > 100 * err_nvar
    # intervals and partial_fit come with the lagged ridge's machinery
    assert nvar.predict_interval(X[test][:3]).shape == (3, 1, 1, 2)
    more = NVARForecaster(delay=1, order=2, horizon=1).fit(X[train], y[train])
    more.partial_fit(X[test][:20], y[test][:20])
    assert np.sqrt(np.mean((more.predict(X[test]) - y[test]) ** 2)) < 1e-3 * np.std(series)


def test_refuses_primers_shorter_than_its_window(rng):
    X, y = rng.normal(size=(8, 4, 2)), rng.normal(size=(8, 3, 2))
    with pytest.raises(ValueError, match="NVARForecaster needs primers of at least 7 steps"):
        NVARForecaster(delay=4, strides=2, horizon=3).fit(X, y)


@pytest.mark.parametrize("make", [
    lambda: LaggedRidgeForecaster(horizon=10),
    lambda: NVARForecaster(delay=3, strides=2, order=2, horizon=10),
])
def test_lag_streams_give_what_predict_gives(make, rng):
    t = np.arange(2000) * 0.05
    series = np.c_[np.sin(t), np.cos(1.3 * t)] + 0.05 * rng.normal(size=(2000, 2))
    X, y = _windows(series, 30, 10, 25)
    model = make().fit(X, y)
    stream = model.stream(coverage=0.8)
    for i in (0, 5):
        stream.reset()
        for frame in X[i]:
            forecast, interval = stream.update(frame, return_interval=True)
        assert_allclose(forecast, model.predict(X[i : i + 1])[0], rtol=1e-10, atol=1e-12)
        assert_allclose(interval, model.predict_interval(X[i : i + 1], coverage=0.8)[0],
                        rtol=1e-10, atol=1e-12)
    assert stream.n_seen == 30
    with pytest.raises(ValueError, match=r"frame must be a finite array of shape \(2,\)"):
        stream.update(np.zeros(3))



# ------------------------------------------------------------- monomials="highest"
def _brute_force_features(linear, order, monomials="all"):
    """[1, linear, monomials]: every index tuple of each degree, sorted and deduplicated
    (itertools.product, independently of the library's combinations)."""
    lowest = order if monomials == "highest" else 2
    out = []
    for row in linear:
        feats = [1.0, *row]
        for degree in range(max(2, lowest), order + 1):
            combos = sorted({tuple(sorted(c))
                             for c in itertools.product(range(row.size), repeat=degree)})
            feats += [np.prod(row[list(c)]) for c in combos]
        out.append(feats)
    return np.array(out)


@pytest.mark.parametrize("monomials", ["all", "highest"])
@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_features_against_a_brute_force_construction(order, monomials, rng):
    lin = rng.normal(size=(4, 3))
    out = nvar_features(lin, order, monomials=monomials)
    assert_allclose(out, _brute_force_features(lin, order, monomials), rtol=1e-12)
    if order == 3:
        assert out.shape[1] == 1 + 3 + (10 if monomials == "highest" else 6 + 10)
    with pytest.raises(ValueError, match='monomials must be "all" or "highest"'):
        nvar_features(lin, order, monomials="every")


def test_highest_is_reservoirpys_nvar_and_ridge(rng):
    # reservoirpy's NVAR: the linear part (newest first) and the monomials of order
    # `order` only, no constant; its Ridge fits an unpenalised bias. On a series
    # standardised beforehand (ours then standardises by the identity), the features
    # and the one-step readout are the same
    nodes = pytest.importorskip("reservoirpy.nodes")
    delay, strides, order, alpha = 3, 2, 3, 1e-3
    series = np.cumsum(rng.normal(size=(300, 2)), axis=0)
    series = (series - series.mean(axis=0)) / series.std(axis=0)
    k = (delay - 1) * strides + 1
    states = nodes.NVAR(delay=delay, order=order, strides=strides).run(series)
    lin = np.concatenate([series[k - 1 - strides * j : 300 - strides * j]
                          for j in range(delay)], axis=1)
    assert_allclose(_brute_force_features(lin, order, "highest")[:, 1:], states[k - 1 :],
                    rtol=1e-12)
    theirs = nodes.NVAR(delay=delay, order=order, strides=strides) >> nodes.Ridge(ridge=alpha)
    theirs.fit(series[:-1], series[1:] - series[:-1], warmup=k - 1)
    ridge_node = theirs.nodes[-1]
    model = NVARForecaster(delay, strides, order, monomials="highest", strategy="recursive",
                           alphas=[alpha], horizon=5).fit(series)
    assert model.n_nvar_features_ == 1 + 6 + 56
    assert_allclose(model.coef_, np.vstack([ridge_node.bias.reshape(1, -1), ridge_node.Wout]),
                    rtol=1e-6, atol=1e-8)


# ------------------------------------------------------------- strategy="recursive"
def _henon(n, noise, rng):
    """The Hénon map (quadratic: NVAR of delay 1, order 2 holds it), observed with noise."""
    x = np.empty((n, 2))
    x[0] = (0.1, 0.1)
    for t in range(n - 1):
        x[t + 1] = (1 - 1.4 * x[t, 0] ** 2 + x[t, 1], 0.3 * x[t, 0])
    return x + noise * rng.normal(size=x.shape)


def _teacher_forced(U, delay, strides, order, target="delta", monomials="all"):
    """Brute-force rows of the recursive readout: the features before every step t >= k
    of each standardised sequence, and the frame at t (or its change)."""
    k = (delay - 1) * strides + 1
    Z, Y = [], []
    for seq in U:
        for t in range(k, seq.shape[0]):
            lin = np.concatenate([seq[t - 1 - strides * j] for j in range(delay)])
            Z.append(_brute_force_features(lin[None], order, monomials)[0])
            Y.append(seq[t] - seq[t - 1] if target == "delta" else seq[t])
    return np.array(Z), np.array(Y)


def _ridge(Z, Y, alpha, weights=None):
    """Ridge with an unpenalised constant (the first column), by the normal equations."""
    w = np.ones(len(Z)) if weights is None else weights
    P = alpha * np.eye(Z.shape[1])
    P[0, 0] = 0.0
    return np.linalg.solve(Z.T @ (w[:, None] * Z) + P, Z.T @ (w[:, None] * Y))


def _hand_rollout(model, primer_std, horizon, coef=None):
    """The one-step readout fed back ``horizon`` times, one frame at a time."""
    coef = model.coef_ if coef is None else coef
    frames = list(primer_std)
    for _ in range(horizon):
        lin = np.concatenate([frames[-1 - model.strides * j] for j in range(model.delay)])
        step = nvar_features(lin[None], model.order, monomials=model.monomials)[0] @ coef
        frames.append(step + frames[-1] if model.target == "delta" else step)
    return np.array(frames[len(primer_std) :])


@pytest.mark.parametrize("target", ["delta", "absolute"])
def test_recursive_readout_is_the_ridge_on_teacher_forced_features(target, rng):
    s = _henon(400, 0.01, rng)
    X = np.stack([s[i : i + 40] for i in range(0, 360, 40)])  # 9 sequences, no futures
    model = NVARForecaster(delay=2, strides=3, order=2, strategy="recursive", target=target,
                           alphas=[0.01], horizon=5).fit(X)
    U = (X - model.center_) / model.scale_
    Z, Y = _teacher_forced(U, 2, 3, 2, target)
    assert model.coef_.shape == (1 + 4 + 10, 2) == (model.n_nvar_features_, 2)
    assert_allclose(model.coef_, _ridge(Z, Y, 0.01), rtol=1e-8, atol=1e-10)
    assert model.n_weights_ == model.coef_.size == 30
    assert np.isnan(model.cv_errors_).all() and model.alpha_ == 0.01
    # the map is quadratic: its one-step readout learns it to the noise
    noise_free = _henon(60, 0.0, rng)
    one_step = model.predict(noise_free[None, :4])[0, 0]
    assert np.max(np.abs(one_step - noise_free[4])) < 0.05


def test_recursive_predict_is_the_rollout_of_the_one_step_readout(rng):
    s = _henon(800, 0.0, rng)
    model = NVARForecaster(delay=2, strides=1, order=2, strategy="recursive",
                           alphas=[1e-8], horizon=12).fit(s[:600])
    primers = np.stack([s[600 + 30 * i : 610 + 30 * i] for i in range(4)])
    pred = model.predict(primers)
    for i, primer in enumerate(primers):
        hand = _hand_rollout(model, (primer - model.center_) / model.scale_, 12)
        assert_allclose(pred[i], hand * model.scale_ + model.center_, rtol=1e-12, atol=1e-12)
    # noise-free quadratic dynamics: the generated trajectory follows the true one
    truth = np.stack([s[610 + 30 * i : 622 + 30 * i] for i in range(4)])
    assert np.max(np.abs(pred[:, :8] - truth[:, :8])) < 1e-4
    assert pred.shape == (4, 12, 2) and model.predict(primers[0]).shape == (12, 2)


def _non_overlapping_windows(rng, n=40):
    s = _henon(n * 25, 0.02, rng)
    W = s.reshape(n, 25, 2)
    return W[:, :18], W[:, 18:]


def _held_out_rollouts(model, X, y, alpha, cv=5):
    """Brute force: each contiguous block of windows forecast by the ridge of the others'
    teacher-forced rows (the fitted standardisation), rolled out from each primer."""
    S = np.concatenate([X, y], axis=1)
    U = (S - model.center_) / model.scale_
    edges = np.linspace(0, len(X), cv + 1).round().astype(int)
    pred = np.empty(y.shape)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        others = np.r_[0:a, b : len(X)]
        coef = _ridge(*_teacher_forced(U[others], model.delay, model.strides, model.order),
                      alpha)
        for i in range(a, b):
            pred[i] = _hand_rollout(model, U[i, : X.shape[1]], y.shape[1], coef)
    return pred, U[:, X.shape[1] :]


def test_recursive_alpha_is_chosen_by_held_out_rollouts(rng):
    X, y = _non_overlapping_windows(rng)
    alphas = [1e-6, 1e-2, 10.0]
    model = NVARForecaster(delay=1, order=2, strategy="recursive", alphas=alphas,
                           horizon=7).fit(X, y)
    errors = []
    for a in alphas:
        pred, truth = _held_out_rollouts(model, X, y, a)
        errors.append(np.mean(np.minimum((pred - truth) ** 2, 100.0)))
    assert_allclose(model.cv_errors_, [errors], rtol=1e-8)
    assert model.alpha_ == alphas[int(np.argmin(errors))] != 10.0


def test_recursive_intervals_are_calibrated_on_held_out_rollouts(rng):
    from sktactile.utils._conformal import ConformalCalibration

    X, y = _non_overlapping_windows(rng)
    model = NVARForecaster(delay=1, order=2, strategy="recursive", alphas=[1e-3],
                           horizon=7).fit(X, y)
    pred, truth = _held_out_rollouts(model, X, y, 1e-3)
    expected = ConformalCalibration.from_residuals((truth - pred) * model.scale_)
    assert_allclose(model.calibration_.scale, expected.scale, rtol=1e-6)
    assert_allclose(model.calibration_.quantiles, expected.quantiles, rtol=1e-6)
    # and they cover held-out windows about as often as asked
    s = _henon(6000, 0.01, rng)
    W = np.stack([s[i : i + 20] for i in range(0, 5980, 20)])
    fitted = NVARForecaster(delay=1, order=2, strategy="recursive", horizon=5).fit(
        W[:150, :15], W[:150, 15:])
    iv = fitted.predict_interval(W[150:, :15], coverage=0.9)
    future = W[150:, 15:]
    assert iv.shape == (149, 5, 2, 2)
    assert 0.84 <= np.mean((future >= iv[..., 0]) & (future <= iv[..., 1])) <= 0.95


def test_recursive_stream_gives_what_predict_gives(rng):
    s = _henon(3000, 0.01, rng)
    model = NVARForecaster(delay=3, strides=2, order=2, strategy="recursive",
                           horizon=10).fit(s[:2000])
    stream = model.stream(coverage=0.8)
    for start in (2000, 2500):
        stream.reset()
        for frame in s[start : start + 30]:
            forecast, interval = stream.update(frame, return_interval=True)
        primer = s[start : start + 30]
        assert_allclose(forecast, model.predict(primer), rtol=1e-12, atol=1e-14)
        assert_allclose(interval, model.predict_interval(primer, coverage=0.8), rtol=1e-12,
                        atol=1e-14)
    assert stream.n_seen == 30 and stream.horizon == 10
    with pytest.raises(ValueError, match=r"frame must be a finite array of shape \(2,\)"):
        stream.update(np.zeros(3))


def test_recursive_partial_fit_adds_the_rows_of_each_call(rng):
    X, y = _non_overlapping_windows(rng)
    model = NVARForecaster(delay=1, order=2, strategy="recursive", horizon=7,
                           forgetting_factor=0.5).partial_fit(X[:20], y[:20])
    alpha, center, scale = model.alpha_, model.center_, model.scale_
    model.partial_fit(X[20:], y[20:])
    U = (np.concatenate([X, y], axis=1) - center) / scale
    Z1, Y1 = _teacher_forced(U[:20], 1, 1, 2)
    Z2, Y2 = _teacher_forced(U[20:], 1, 1, 2)
    w = np.r_[np.full(len(Z1), 0.5), np.ones(len(Z2))]  # the first call's rows forgotten
    assert_allclose(model.coef_, _ridge(np.vstack([Z1, Z2]), np.vstack([Y1, Y2]), alpha, w),
                    rtol=1e-8, atol=1e-10)
    assert model.alpha_ == alpha and np.array_equal(model.center_, center)


def test_recursive_is_deterministic_and_survives_pickling(rng):
    import pickle

    X, y = _non_overlapping_windows(rng)
    a = NVARForecaster(delay=2, order=2, strategy="recursive", horizon=7).fit(X, y)
    b = NVARForecaster(delay=2, order=2, strategy="recursive", horizon=7).fit(X, y)
    c = pickle.loads(pickle.dumps(a))
    for other in (b, c):
        assert np.array_equal(a.coef_, other.coef_) and a.alpha_ == other.alpha_
        assert np.array_equal(a.predict(X[:5]), other.predict(X[:5]))
        assert np.array_equal(a.predict_interval(X[:5]), other.predict_interval(X[:5]))
    # the fitted arrays and the calibration's: less than the pickle, which also holds
    # the partial_fit sums
    arrays = [a.coef_, a.center_, a.scale_, a.cv_errors_, a.known_future_,
              a.output_channels_, a.calibration_.scale, a.calibration_.quantiles]
    assert a.nbytes_ == sum(v.nbytes for v in arrays)
    assert a.nbytes_ < len(pickle.dumps(a)) < a.nbytes_ + a._online.nbytes + 4000


def test_recursive_warns_when_its_rollout_diverges():
    from sktactile.exceptions import ForecastDivergenceWarning

    x = np.empty(400)
    x[0] = 0.4
    for t in range(399):
        x[t + 1] = 3.8 * x[t] * (1 - x[t])
    model = NVARForecaster(delay=1, order=2, strategy="recursive", target="absolute",
                           alphas=[1e-8], horizon=20).fit(x[:, None])
    assert np.all(np.isfinite(model.predict(x[None, 300:, None])))  # on the attractor
    with pytest.warns(ForecastDivergenceWarning, match="rollout is unstable"):
        model.predict(np.array([[5.0]]))  # far outside [0, 1]: x -> 3.8 x (1 - x) escapes


def test_recursive_clear_errors(rng):
    s = _henon(200, 0.01, rng)
    # known_future is for the direct strategy
    X = np.concatenate([s[None, :20], np.full((1, 3, 2), np.nan)], axis=1)
    X[0, 20:, 1] = s[20:23, 1]
    with pytest.raises(ValueError, match="strategy='recursive' does not take known_future"):
        NVARForecaster(strategy="recursive", known_future=[1], horizon=3).fit(
            X, s[None, 20:23, :1])
    with pytest.raises(ValueError, match="needs primers of at least 7 steps and sequences"):
        NVARForecaster(delay=4, strides=2, strategy="recursive", horizon=3).fit(s[:5])
    # one step to learn from: a single alpha fits, a choice among several cannot
    NVARForecaster(delay=1, strategy="recursive", alphas=[1.0], horizon=3).fit(s[:2])
    with pytest.raises(ValueError, match="chooses alpha among 21 candidates by rollouts"):
        NVARForecaster(delay=1, strategy="recursive", horizon=3).fit(s[:2])
    # blocks shorter than the horizon: no calibration, and predict_interval says why
    model = NVARForecaster(strategy="recursive", alphas=[1.0], horizon=50).fit(s[:60])
    assert model.calibration_ is None
    with pytest.raises(ValueError, match="calibrates from rollouts of horizon steps inside"):
        model.predict_interval(s[:10])
    with pytest.raises(ValueError, match="This stream has no interval calibration"):
        model.stream().update(s[0], return_interval=True)
    with pytest.raises(ValueError, match="reads the last 2 frames; got primers of 1"):
        model.predict(s[:1])
    # a direct fit goes on only as direct
    direct = NVARForecaster(horizon=3).fit(s[None, :150])
    with pytest.raises(ValueError, match="fitted with strategy='direct': refit it"):
        direct.set_params(strategy="recursive").partial_fit(s[None, 150:])


def test_recursive_fit_without_anything_held_out_keeps_one_block_and_goes_on():
    """One alpha and the calibration skipped (a search's candidate): the readout is the
    ridge of all the rows at once, the same as with the blocks, and partial_fit goes on
    from its one kept block."""
    from sktactile.utils._conformal import calibration_skipped

    rng = np.random.default_rng(0)
    s = np.cumsum(rng.normal(size=(700, 2)), axis=0) * 0.05
    s[:, 1] = np.sin(np.arange(700) * 0.1)
    make = lambda: NVARForecaster(delay=2, strides=2, strategy="recursive", alphas=[1e-3],  # noqa: E731
                                  horizon=5)
    blocked = make().fit(s[:500])
    with calibration_skipped():
        bare = make().fit(s[:500])
    assert bare.calibration_ is None and blocked.calibration_ is not None
    assert_allclose(bare.coef_, blocked.coef_, rtol=1e-8, atol=1e-9)
    bare.partial_fit(s[500:])
    blocked.partial_fit(s[500:])
    assert_allclose(bare.coef_, blocked.coef_, rtol=1e-8, atol=1e-9)
