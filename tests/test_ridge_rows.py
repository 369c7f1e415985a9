"""The row form of the ridge readout (n x n arrays) against the Gram form and brute force."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows
from sktactile.utils._ridge import RidgeChoice as _RidgeChoice


def _problem(rng, n=40, D=70, K=36, n_blocks=4):
    """Fewer rows than features: the row form's case; targets with some structure."""
    F = rng.normal(size=(n, D - 1)) * rng.uniform(0.2, 3.0, size=D - 1)
    Z = np.hstack([np.ones((n, 1)), F + rng.normal(size=D - 1)])
    W = rng.normal(size=(D, K)) / np.sqrt(D)
    Y = Z @ W + 0.3 * rng.normal(size=(n, K)) + 2.0
    fold = np.repeat(np.arange(n_blocks), n // n_blocks)
    return Z, Y, fold


def _brute_force_readout(Z, Y, alpha, w):
    """The ridge readout by its normal equations on the explicitly centred data."""
    F = Z[:, 1:]
    m, ybar = F.mean(axis=0), Y.mean(axis=0)
    Fc, Yc = F - m, Y - ybar
    WF = np.linalg.solve(Fc.T @ Fc + alpha * np.diag(w[1:]), Fc.T @ Yc)
    return np.vstack([ybar - m @ WF, WF])


@pytest.mark.parametrize("weighted", [False, True])
def test_cv_errors_equal_the_gram_form_and_brute_force_refits(rng, weighted):
    Z, Y, fold = _problem(rng)
    form = ridge_rows.RowForm(Z, Y, fold)
    alphas = np.logspace(-3, 3, 7)
    w = np.ones(Z.shape[1])
    if weighted:
        w[40:] = 0.1
    errors = form.cv_errors(alphas, weights=w if weighted else None)
    # the Gram form, on the sums of the features scaled by 1 / sqrt(w)
    d = 1.0 / np.sqrt(w)
    d[0] = 1.0
    blocks = [(G * d[:, None] * d[None, :], ZtY * d[:, None], yty)
              for G, ZtY, yty in form.block_sums()]
    assert_allclose(errors, ridge.ridge_cv_errors(blocks, alphas), rtol=1e-9)
    for a, e in zip(alphas, errors, strict=True):
        brute = 0.0
        for k in range(4):
            tr, te = fold != k, fold == k
            W = _brute_force_readout(Z[tr], Y[tr], a, w)
            brute += np.sum((Y[te] - Z[te] @ W) ** 2)
        assert_allclose(e, brute, rtol=1e-9)


def test_cv_errors_per_group_of_columns_equal_the_gram_form(rng):
    Z, Y, fold = _problem(rng)
    form = ridge_rows.RowForm(Z, Y, fold)
    groups = [np.arange(0, 6), np.arange(6, 20), np.arange(20, 36)]
    alphas = np.logspace(-2, 2, 5)
    errors = form.cv_errors(alphas, groups=groups)
    assert errors.shape == (5, 3)
    assert_allclose(errors, ridge.ridge_cv_errors(form.block_sums(), alphas, groups),
                    rtol=1e-9)
    assert_allclose(errors.sum(axis=1), form.cv_errors(alphas), rtol=1e-10)


def test_cv_errors_at_alpha_zero_take_the_pseudo_inverse_as_the_gram_form_does(rng):
    # more rows than features here, so that the least-squares readout is unique
    Z, Y, fold = _problem(rng, n=80, D=12)
    form = ridge_rows.RowForm(Z, Y, fold)
    assert_allclose(form.cv_errors([0.0, 1e-6]),
                    ridge.ridge_cv_errors(form.block_sums(), [0.0, 1e-6]), rtol=1e-7)


def test_block_sums_equal_block_sums_of_the_rows(rng):
    Z, Y, fold = _problem(rng)
    sums = ridge.BlockSums(Z.shape[0], 4, fold)
    sums.add(Z, Y)
    for a, b in zip(ridge_rows.RowForm(Z, Y, fold).block_sums(), sums.sums(), strict=True):
        for x, y in zip(a, b, strict=True):
            assert_allclose(x, y, rtol=1e-12, atol=1e-10)


def test_readout_equals_the_gram_solve_and_brute_force(rng):
    Z, Y, fold = _problem(rng)
    w = np.ones(Z.shape[1])
    w[50:] = 0.01
    choice = _RidgeChoice([None], [3.0], [w])
    form = ridge_rows.RowForm(Z, Y, fold)
    W = form.full_readout(choice)
    assert_allclose(W, _brute_force_readout(Z, Y, 3.0, w), rtol=1e-8, atol=1e-10)
    assert_allclose(W, choice.solve(Z.T @ Z, Z.T @ Y), rtol=1e-8, atol=1e-10)
    assert_allclose(form.fitted(choice), Z @ W, rtol=1e-9, atol=1e-9)


def test_readout_per_group_with_a_zero_group_equals_the_gram_solve(rng):
    Z, Y, fold = _problem(rng)
    groups = [np.arange(0, 6), np.arange(6, 36)]
    choice = _RidgeChoice(groups, [np.inf, 2.0], [np.ones(Z.shape[1])] * 2)
    W = ridge_rows.RowForm(Z, Y, fold).full_readout(choice)
    assert np.all(W[:, :6] == 0)
    assert_allclose(W, choice.solve(Z.T @ Z, Z.T @ Y), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("horizon_rank, rank", [(4, 5), (4, None), (None, 5), (None, None)])
def test_factored_readout_forecasts_as_the_gram_form(rng, horizon_rank, rank):
    Z, Y, fold = _problem(rng, K=12 * 3)  # 12 steps of 3 channels
    choice = _RidgeChoice([None], [1.0], [np.ones(Z.shape[1])])
    form = ridge_rows.RowForm(Z, Y, fold)
    G = Z.T @ Z
    gram = ridge.factored_readout(G, choice.solve(G, Z.T @ Y), 3, horizon_rank, rank)
    rows = ridge_rows.factored_readout(form, choice, 3, horizon_rank, rank)
    for a, b in zip(gram, rows, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            assert a.shape == b.shape

    def forecast(left, basis, phi, Zq):
        return ridge.expand_columns(Zq @ left, phi, basis, 3)

    Zq = Z[:5] + rng.normal(size=(5, Z.shape[1]))
    assert_allclose(forecast(*rows, Zq), forecast(*gram, Zq), rtol=1e-8, atol=1e-9)


def test_held_out_forecasts_equal_the_readouts_of_the_other_blocks(rng):
    Z, Y, fold = _problem(rng)
    groups = [np.arange(0, 6), np.arange(6, 36)]
    w = np.ones(Z.shape[1])
    choice = _RidgeChoice(groups, [0.5, 20.0], [w, w])
    form = ridge_rows.RowForm(Z, Y, fold)
    rows = np.array([0, 3, 11, 25, 39])
    out = form.held_out(choice, rows, lambda B, cols: ridge_rows._scatter(B, cols, 36))
    for i, r in enumerate(rows):
        tr = fold != fold[r]
        W = choice.solve(Z[tr].T @ Z[tr], Z[tr].T @ Y[tr])
        assert_allclose(out[i], Z[r] @ W, rtol=1e-8, atol=1e-9)


def test_use_rows_by_shape_and_forced():
    assert ridge_rows.use_rows(100, 400)
    assert not ridge_rows.use_rows(400, 100)
    with ridge_rows.forced_form("gram"):
        assert not ridge_rows.use_rows(100, 400)
    with ridge_rows.forced_form("rows"):
        assert ridge_rows.use_rows(400, 100)
    assert ridge_rows.use_rows(100, 400)
    with pytest.raises(ValueError, match="form must be"):
        with ridge_rows.forced_form("dual"):
            pass


def _fit_both_forms(make, X, y, groups=None):
    out = {}
    for form in ("gram", "rows"):
        with ridge_rows.forced_form(form):
            out[form] = make().fit(X, y, groups=groups)
    return out["gram"], out["rows"]


@pytest.mark.parametrize("params", [
    {},  # the default: alpha="auto", horizon basis, reduced rank
    {"alpha_per_step": True, "input_alpha_ratio": "auto"},
    {"readout_rank": None, "horizon_rank": None, "alpha": 2.0},
    {"readout_rank": "auto", "horizon_rank": None},
])
def test_esn_forecasts_and_intervals_are_the_same_in_either_form(rng, params):
    from sktactile.esn import ESNRegressor

    t = np.arange(40 * 60).reshape(40, 60) * 0.07 + rng.uniform(0, 6, size=(40, 1))
    series = np.stack([np.sin(t), np.cos(1.3 * t), np.sin(0.5 * t) ** 2], axis=2)
    X, y = series[:, :40], series[:, 40:]
    groups = np.repeat(np.arange(4), 10)

    def make():
        return ESNRegressor(20, horizon=20, random_state=0, **params)

    gram, rows = _fit_both_forms(make, X, y, groups)
    assert_allclose(rows.predict(X[:5]), gram.predict(X[:5]), rtol=1e-8, atol=1e-10)
    # the calibration keeps its scales and quantiles in float32
    assert_allclose(rows.predict_interval(X[:5]), gram.predict_interval(X[:5]),
                    rtol=1e-5, atol=1e-8)
    assert_allclose(np.asarray(rows.alpha_), np.asarray(gram.alpha_))
    assert rows.readout_rank_ == gram.readout_rank_
    assert rows.horizon_rank_ == gram.horizon_rank_


def test_audio_esn_forecasts_and_intervals_are_the_same_in_either_form(rng):
    from sktactile.esn import AudioESNForecaster

    X = rng.normal(size=(30, 6, 10))
    y = np.cumsum(rng.normal(size=(30, 8, 2)), axis=1) + X[:, -1, :2][:, None, :]

    def make():
        return AudioESNForecaster(n_reservoir=40, horizon=8, random_state=0)

    gram, rows = _fit_both_forms(make, X, y)
    assert_allclose(rows.predict(X[:4]), gram.predict(X[:4]), rtol=1e-8, atol=1e-10)
    assert_allclose(rows.predict_interval(X[:4]), gram.predict_interval(X[:4]),
                    rtol=1e-5, atol=1e-8)
    assert rows.alpha_ == gram.alpha_



def test_lagged_ridge_forecasts_and_intervals_are_the_same_in_either_form(rng):
    from sktactile.baselines import LaggedRidgeForecaster

    t = np.arange(30 * 50).reshape(30, 50) * 0.05 + rng.uniform(0, 6, size=(30, 1))
    series = np.stack([np.sin(t), np.cos(1.7 * t)], axis=2) + 0.01 * rng.normal(
        size=(30, 50, 2))
    X, y = series[:, :30], series[:, 30:]

    def make():
        return LaggedRidgeForecaster(horizon=20, lags=(2, 8, 16))

    gram, rows = _fit_both_forms(make, X, y, np.repeat(np.arange(3), 10))
    assert rows.n_lags_ == gram.n_lags_ and rows.alpha_ == gram.alpha_
    assert_allclose(rows.cv_errors_, gram.cv_errors_, rtol=1e-9)
    assert_allclose(rows.predict(X[:4]), gram.predict(X[:4]), rtol=1e-8, atol=1e-10)
    assert_allclose(rows.predict_interval(X[:4]), gram.predict_interval(X[:4]),
                    rtol=1e-5, atol=1e-8)


def test_purge_width_counts_the_neighbours_that_share_samples(rng):
    series = rng.normal(size=(300, 2))
    for L, s in [(40, 10), (40, 7), (40, 40), (40, 50)]:
        S = np.stack([series[i : i + L] for i in range(0, 300 - L, s)])
        assert ridge.purge_width(S) == (max(0, -(-L // s) - 1))
    assert ridge.purge_width(rng.normal(size=(5, 30, 2))) == 0


def _overlapping_windows(rng, n_series=2, L=60, stride=6):
    t = np.arange(400) * 0.07
    windows = []
    for k in range(n_series):
        s = np.stack([np.sin(t + k), np.cos(1.3 * t + k), np.sin(0.5 * t) ** 2], axis=1)
        s += 0.05 * rng.normal(size=s.shape)
        windows += [s[i : i + L] for i in range(0, 400 - L, stride)]
    return np.stack(windows)


def test_esn_without_groups_purges_the_overlapping_neighbours_of_each_block(rng, purged_block_errors):
    from sktactile.esn import ESNRegressor

    W = _overlapping_windows(rng)  # 2 x 57 windows of 60 steps, stride 6: 9 neighbours
    X, y = W[:, :40], W[:, 40:]
    width = ridge.purge_width(np.concatenate([X, y], axis=1))
    assert width == 9
    gram, rows = _fit_both_forms(lambda: ESNRegressor(20, horizon=20, random_state=0), X, y)
    assert_allclose(rows.alpha_errors_, gram.alpha_errors_, rtol=1e-8)
    assert_allclose(rows.predict(X[:5]), gram.predict(X[:5]), rtol=1e-8, atol=1e-10)
    assert_allclose(rows.predict_interval(X[:5]), gram.predict_interval(X[:5]), rtol=1e-5,
                    atol=1e-8)
    # against a hand-made purged split of the ESN's own rows, brute force
    U = rows._standardize(np.concatenate([X, y], axis=1))
    _, Z, Y = next(rows._direct_rows(U, 40, 40, np.random.default_rng(0)))
    brute = purged_block_errors(Z, Y, ridge.default_alphas()[::5], 5, width)
    assert_allclose(rows.alpha_errors_[::5], brute, rtol=1e-7)


def test_windows_too_few_to_purge_are_warned_of(rng):
    from sktactile.esn import ESNRegressor

    W = _overlapping_windows(rng, n_series=1, stride=20)[:8]  # 2 neighbours, 8 windows
    with pytest.warns(UserWarning, match="too many to hold out two blocks"):
        ESNRegressor(10, horizon=20, random_state=0).fit(W[:, :40], W[:, 40:])


def test_lagged_ridge_without_groups_purges_in_either_form(rng):
    from sktactile.baselines import LaggedRidgeForecaster

    W = _overlapping_windows(rng)  # 9 overlapping neighbours on each side
    X, y = W[:, :40], W[:, 40:]
    gram, rows = _fit_both_forms(lambda: LaggedRidgeForecaster(horizon=20, lags=(2, 8)), X, y)
    assert_allclose(rows.cv_errors_, gram.cv_errors_, rtol=1e-8)
    assert rows.alpha_ == gram.alpha_ and rows.n_lags_ == gram.n_lags_
    assert_allclose(rows.predict(X[:4]), gram.predict(X[:4]), rtol=1e-8, atol=1e-10)
    assert_allclose(rows.predict_interval(X[:4]), gram.predict_interval(X[:4]), rtol=1e-5,
                    atol=1e-8)


def test_purged_labels_purge_only_the_neighbours_of_one_sequence():
    # 3 sequences of 10 rows, 2 blocks of 15: the edge at row 15 falls inside sequence 1
    seq = np.arange(30) // 10
    labels = ridge.purged_labels(30, 2, 3, seq)
    plain = ridge.purged_labels(30, 2, 3)
    assert_array_equal(plain[12:18], [2, 2, 2, 3, 3, 3])
    # rows 12-17 all of sequence 1: purged as without sequences (the outer edges have
    # no neighbour to purge either way)
    assert_array_equal(labels[3:27], plain[3:27])
    # an edge between two sequences purges nothing
    labels = ridge.purged_labels(20, 2, 3, np.arange(20) // 10)
    assert_array_equal(labels, np.repeat([1, 4], 10))


def test_lagged_ridge_on_sequences_purges_the_rows_of_one_sequence(rng, purged_block_errors):
    """Without y, the windows cut at every step of one sequence overlap their next
    ``horizon`` neighbours: each held-out block's fit leaves them out (brute force)."""
    from sktactile.baselines import LaggedRidgeForecaster

    t = np.arange(300) * 0.1
    s = np.c_[np.sin(t), np.cos(0.7 * t)] + 0.05 * rng.normal(size=(300, 2))
    H, k, alphas = 10, 4, np.array([1e-2, 1.0, 1e2])
    model = LaggedRidgeForecaster(k, alphas=alphas, cv=3, horizon=H).fit(s)
    U = (s - model.center_) / model.scale_
    starts = np.arange(k, 300 - H + 1)  # the first forecast step of each row
    Z = np.stack([np.r_[1.0, U[t0 - k : t0].ravel()] for t0 in starts])
    Y = np.stack([(U[t0 : t0 + H] - U[t0 - 1]).ravel() for t0 in starts])
    assert_allclose(model.cv_errors_[0], purged_block_errors(Z, Y, alphas, 3, H), rtol=1e-8)


@pytest.mark.parametrize("make", ["lagged", "nvar"])
def test_factored_lagged_readouts_in_either_form_stream_and_refuse_partial_fit(rng, make):
    """The lagged ridge's (and NVAR's) readout factored as the direct ESN's: the same in
    either form, a projection of the full readout's fitted values, streamed as
    predicted; partial_fit refuses it, and the recursive NVAR refuses the ranks."""
    from sktactile.baselines import LaggedRidgeForecaster
    from sktactile.nvar import NVARForecaster

    W = _overlapping_windows(rng)
    X, y = W[:, :40], W[:, 40:]
    groups = np.repeat(np.arange(4), len(X) // 4 + 1)[: len(X)]

    def model(**kw):
        if make == "lagged":
            return LaggedRidgeForecaster(horizon=20, lags=(2, 8), **kw)
        return NVARForecaster(delay=2, strides=3, order=2, horizon=20, **kw)

    full = model(horizon_rank=None, readout_rank=None).fit(X, y, groups=groups)
    same = model(horizon_rank=20, readout_rank=10_000).fit(X, y, groups=groups)
    assert same.horizon_basis_ is None and same.readout_basis_ is None  # nothing to save
    assert_array_equal(same.predict(X[:3]), full.predict(X[:3]))
    gram, rows = _fit_both_forms(lambda: model(horizon_rank=4, readout_rank=3), X, y, groups)
    assert rows.horizon_basis_.shape == (20, 4) and rows.readout_basis_.shape[0] == 3
    assert_allclose(rows.predict(X[:4]), gram.predict(X[:4]), rtol=1e-7, atol=1e-9)
    assert_allclose(rows.predict_interval(X[:4]), gram.predict_interval(X[:4]), rtol=1e-5,
                    atol=1e-8)
    D = full.coef_.shape[0]
    assert rows.n_weights_ == D * 3 + 3 * 4 * 3 + 20 * 4
    assert rows.n_weights_ < full.n_weights_ / 5
    # a projection of the full readout: the forecasts stay close to the full ridge's
    err_full = np.sqrt(np.mean((full.predict(X) - y) ** 2))
    err_rows = np.sqrt(np.mean((rows.predict(X) - y) ** 2))
    assert err_rows < 1.5 * err_full
    stream = rows.stream()
    for frame in X[5]:
        out = stream.update(frame)
    assert_allclose(out, rows.predict(X[5]), rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="factored readout .* set both to None"):
        rows.partial_fit(X[:10], y[:10])
    if make == "nvar":
        with pytest.warns(UserWarning, match="horizon_rank=4 is only read by the direct"):
            NVARForecaster(strategy="recursive", horizon_rank=4, horizon=5).fit(W[:, :30])
