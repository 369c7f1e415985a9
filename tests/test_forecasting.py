"""Forecasting quality machinery: strategies, alpha choice, divergence guard, known futures."""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from sktactile.baselines import LaggedRidgeForecaster, RepeatLastForecaster
from sktactile.datasets._synthetic import make_quasi_periodic
from sktactile.esn import ESNRegressor
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.model_selection import PSOSearchCV
from sktactile.utils._ridge import BlockSums, default_alphas, purge_width, ridge_solve


def _cut(trials, n_primer, horizon, stride):
    X, y, g = [], [], []
    for i, tr in enumerate(trials):
        for s in range(0, tr.shape[0] - n_primer - horizon + 1, stride):
            X.append(tr[s : s + n_primer])
            y.append(tr[s + n_primer : s + n_primer + horizon])
            g.append(i)
    return np.asarray(X), np.asarray(y), np.asarray(g)


def _smooth_series(n_trials, n_steps, rng):
    """A slow random process, half of it plus an oscillation, and a force-like square."""
    kernel = np.hanning(41)
    kernel /= kernel.sum()
    out = []
    for _ in range(n_trials):
        s = 6 * np.convolve(rng.randn(n_steps + 200), kernel, mode="same")[100 : 100 + n_steps]
        k = np.arange(n_steps)
        out.append(np.c_[s, 0.5 * s + np.sin(0.05 * k), 1 + 0.3 * s**2])
    return np.stack(out)


@pytest.fixture(scope="module")
def smooth():
    trials = _smooth_series(6, 500, np.random.RandomState(0))
    return _cut(trials, 100, 40, 10)


@pytest.fixture(scope="module")
def periodic():
    trials = make_quasi_periodic(4, 600, n_channels=4, rate=50, period=1.0, random_state=0)
    return _cut(trials, 60, 30, 10)


# ------------------------------------------------------------------ alpha choice


# the full readout: the direct strategy's factors off (the recursive one has none)
_FULL_READOUT = {"direct": {"readout_rank": None, "horizon_rank": None}, "recursive": {}}


def _splits(X, y, n_blocks, purge=True):
    """``(train mask, held-out slice)`` of the contiguous blocks of ``fit`` without groups:
    with ``purge`` (the direct strategy), the windows that share samples with a held-out
    block are left out of its training windows, in as many of the blocks as can keep
    them apart."""
    n = X.shape[0]
    width = purge_width(np.concatenate([X, y], axis=1)) if purge else 0
    if width:
        n_blocks = min(n_blocks, n // (2 * width + 1))
    edges = BlockSums(n, n_blocks).edges
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        keep = np.ones(n, bool)
        keep[max(0, lo - width) : hi + width] = False
        out.append((keep, slice(lo, hi)))
    return out


def _brute_force_alpha_errors(make, X, y, alphas, n_blocks, purge=True):
    errors = []
    for a in alphas:
        total = 0.0
        for keep, held in _splits(X, y, n_blocks, purge):
            est = make(a).fit(X[keep], y[keep])
            total += np.sum((est.predict(X[held]) - y[held]) ** 2)
        errors.append(total)
    return np.array(errors)


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_auto_alpha_matches_brute_force_search(periodic, strategy):
    X, y, _ = periodic
    alphas = np.logspace(-4, 4, 9)
    # the full-rank readout: alpha is chosen for it (the rank after it)
    common = dict(n_reservoir=30, horizon=30, strategy=strategy, standardize=False,
                  random_state=0, **_FULL_READOUT[strategy])
    auto = ESNRegressor(alpha="auto", alphas=alphas, cv=4, **common).fit(X, y)
    with warnings.catch_warnings():
        # some small alphas diverge in the brute-force refits; that is what they are scored on
        warnings.simplefilter("ignore", ForecastDivergenceWarning)
        brute = _brute_force_alpha_errors(
            lambda a: ESNRegressor(alpha=a, **common), X, y, alphas, 4,
            purge=True,  # both strategies purge the overlapping neighbours
        )
    assert_allclose(auto.alpha_errors_, brute, rtol=1e-6)
    assert auto.alpha_ == alphas[np.argmin(brute)]
    fixed = ESNRegressor(alpha=auto.alpha_, **common).fit(X, y)
    assert_allclose(auto.predict(X), fixed.predict(X), rtol=1e-10, atol=1e-10)


def test_auto_alpha_needs_two_blocks():
    X = np.random.RandomState(0).randn(1, 40, 2)
    with pytest.raises(ValueError, match='alpha="auto" holds out blocks'):
        ESNRegressor(10, horizon=5, n_readout_frames=0).fit(X[:, :35], X[:, 35:])


# ------------------------------------------------------------------ readout rank
def _naive_direct_rows(est, X, y):
    """The direct readout's rows by hand: [1, states at the delays, last frames] -> deltas."""
    n, P, C = X.shape
    a, W, W_in, b = est.leak_rates_, est.W_, est.W_in_, est.bias_
    x, states = np.zeros((n, est.n_reservoir)), []
    for t in range(P):
        x = (1 - a) * x + a * np.tanh(X[:, t] @ W_in.T + x @ W.T + b)
        states.append(x)
    k = est.n_readout_frames_
    Z = np.hstack([np.ones((n, 1))] + [states[P - 1 - d] for d in est.state_delays_]
                  + [X[:, P - k :].reshape(n, -1)])
    return Z, (y - X[:, -1:]).reshape(n, -1)


def test_reduced_rank_readout_equals_the_brute_force_reduced_rank_fit(periodic):
    X, y, _ = periodic
    common = dict(n_reservoir=15, horizon=30, state_delays=[0, 7], n_readout_frames=2,
                  alpha=3.0, standardize=False, random_state=0)
    full = ESNRegressor(readout_rank=None, horizon_rank=None, **common).fit(X, y)
    Z, Y = _naive_direct_rows(full, X, y)
    W = np.linalg.solve(Z.T @ Z + 3.0 * np.diag(np.r_[0.0, np.ones(Z.shape[1] - 1)]), Z.T @ Y)
    assert full.readout_basis_ is None and full.horizon_basis_ is None
    assert (full.readout_rank_, full.horizon_rank_) == (Z.shape[1], 30)
    assert_allclose(full.readout_, W, rtol=1e-7, atol=1e-9)
    _, _, vt = np.linalg.svd(Z @ W, full_matrices=False)
    for r in (1, 4):
        low = ESNRegressor(readout_rank=r, horizon_rank=None, **common).fit(X, y)
        assert low.readout_.shape == (Z.shape[1], r) and low.readout_basis_.shape == (r, 120)
        assert_allclose(low.readout_ @ low.readout_basis_, W @ vt[:r].T @ vt[:r],
                        rtol=1e-7, atol=1e-9)
        assert_allclose(low.predict(X), X[:, -1:] + (Z @ W @ vt[:r].T @ vt[:r]).reshape(y.shape),
                        rtol=1e-7, atol=1e-9)
    # a rank at least the readout's own gives the full readout
    same = ESNRegressor(readout_rank=Z.shape[1], horizon_rank=None, **common).fit(X, y)
    assert same.readout_basis_ is None
    assert_array_equal(same.predict(X), full.predict(X))
    # the shapes over the steps: the first step, then the leading directions of the
    # later steps' fitted values of every channel at once; then the coordinates on
    # them reduced to 6 components
    F = (Z @ W).reshape(-1, 30, 4)[:, 1:]
    _, _, shapes = np.linalg.svd(F.transpose(0, 2, 1).reshape(-1, 29), full_matrices=False)
    phi = np.zeros((30, 5))
    phi[0, 0] = 1.0
    phi[1:, 1:] = shapes[:4].T
    coords = np.einsum("dhc,hk->dkc", W.reshape(-1, 30, 4), phi).reshape(Z.shape[1], -1)
    _, _, vt = np.linalg.svd(Z @ coords, full_matrices=False)
    expected = np.einsum("dkc,hk->dhc", (coords @ vt[:6].T @ vt[:6]).reshape(-1, 5, 4), phi)
    both = ESNRegressor(readout_rank=6, horizon_rank=5, **common).fit(X, y)
    assert both.horizon_basis_.shape == (30, 5) and both.readout_basis_.shape == (6, 20)
    assert (both.readout_rank_, both.horizon_rank_) == (6, 5)
    # the shapes and components are those of the SVD up to sign: compare their products
    assert_allclose(both.horizon_basis_ @ both.horizon_basis_.T, phi @ phi.T, atol=1e-8)
    assert_allclose(both.predict(X), X[:, -1:] + (Z @ expected.reshape(Z.shape[1], -1)).reshape(
        y.shape), rtol=1e-7, atol=1e-8)
    assert both.n_weights_ == Z.shape[1] * 6 + 6 * 20 + 30 * 5
    # the first step is a shape of its own: projected on the shapes alone, it is the
    # full readout's
    shapes_only = ESNRegressor(readout_rank=None, horizon_rank=5, **common).fit(X, y)
    assert_allclose(shapes_only.predict(X)[:, 0], full.predict(X)[:, 0], rtol=1e-9, atol=1e-9)
    # a rank that would not save weights is not applied: the coordinates are kept whole
    wide = ESNRegressor(readout_rank=19, horizon_rank=5, **common).fit(X, y)
    assert wide.readout_basis_ is None and wide.readout_.shape == (Z.shape[1], 20)
    assert wide.readout_rank_ == 20


@pytest.mark.parametrize("by_groups", [False, True])
def test_auto_rank_matches_brute_force_search(periodic, by_groups):
    X, y, g = periodic
    ranks, horizon_ranks = np.array([2, 8, 500]), np.array([3, 10])
    common = dict(n_reservoir=20, horizon=30, standardize=False, random_state=0)
    groups = g if by_groups else None
    auto = ESNRegressor(readout_rank="auto", readout_ranks=ranks, horizon_rank="auto",
                        horizon_ranks=horizon_ranks, cv=4, **common).fit(X, y, groups=groups)
    if by_groups:
        folds = [(np.setdiff1d(np.arange(X.shape[0]), held), held)
                 for _, held in GroupKFold(n_splits=4).split(X, groups=g)]
    else:
        folds = [(np.flatnonzero(keep), np.arange(X.shape[0])[held])
                 for keep, held in _splits(X, y, 4)]
    brute = np.zeros((horizon_ranks.size, ranks.size))
    weights = np.zeros_like(brute)
    for i, k in enumerate(horizon_ranks):
        for j, r in enumerate(ranks):
            # the alpha is chosen first (for the full readout), then the factors at it
            make = lambda k=k, r=r: ESNRegressor(alpha=auto.alpha_, readout_rank=int(r),  # noqa: E731
                                                 horizon_rank=int(k), **common)
            weights[i, j] = make().fit(X, y).n_weights_
            for keep, held in folds:
                est = make().fit(X[keep], y[keep])
                brute[i, j] += np.sum((est.predict(X[held]) - y[held]) ** 2)
    assert_allclose(auto.readout_rank_errors_, brute, rtol=1e-6)
    # the fewest weights among the pairs within 0.1 % of the least error
    near = brute <= brute.min() * (1 + 1e-3)
    i, j = np.unravel_index(np.argmin(np.where(near, weights, np.inf)), brute.shape)
    assert (auto.horizon_rank_, auto.readout_rank_) == (horizon_ranks[i], min(ranks[j], 40))
    fixed = ESNRegressor(alpha=auto.alpha_, readout_rank=int(ranks[j]),
                         horizon_rank=int(horizon_ranks[i]), **common)
    assert_allclose(auto.predict(X), fixed.fit(X, y).predict(X), rtol=1e-9, atol=1e-9)
    # a factored readout forecasts better held out than the full one
    full = ESNRegressor(alpha=auto.alpha_, readout_rank=None, horizon_rank=None, **common)
    full_error = 0.0
    for keep, held in folds:
        full_error += np.sum((full.fit(X[keep], y[keep]).predict(X[held]) - y[held]) ** 2)
    assert_allclose(full_error, np.min(auto.alpha_errors_), rtol=1e-6)
    assert brute.min() < full_error


def test_size_attributes_count_the_fitted_arrays(periodic):
    import pickle

    X, y, _ = periodic
    sizes = {}
    for ranks in ((None, None), (4, None), (4, 5)):
        est = ESNRegressor(40, horizon=30, readout_rank=ranks[0], horizon_rank=ranks[1],
                           random_state=0).fit(X, y)
        factors = [a for a in (est.readout_, est.readout_basis_, est.horizon_basis_)
                   if a is not None]
        assert est.n_weights_ == sum(a.size for a in factors)
        arrays = [v for k, v in vars(est).items()
                  if k.endswith("_") and not k.startswith("_") and isinstance(v, np.ndarray)]
        calibration = est.calibration_.scale.nbytes + est.calibration_.quantiles.nbytes
        assert est.nbytes_ == sum(a.nbytes for a in arrays) + calibration
        # the pickle is the arrays, what a later partial_fit needs, and a little more
        kept = est.nbytes_ + est.online_nbytes_
        assert kept < len(pickle.dumps(est)) < kept + 20_000
        sizes[ranks] = est.n_weights_
    D = 1 + 8 * 40 + 4 * 4
    assert sizes[None, None] == D * 120 and sizes[4, None] == 4 * (D + 120)
    assert sizes[4, 5] == 4 * (D + 5 * 4) + 30 * 5


def test_float32_readout_forecasts_as_float64_within_1e5_of_the_scale(periodic):
    import pickle

    X, y, _ = periodic
    double = ESNRegressor(40, horizon=30, random_state=0).fit(X, y)
    single = ESNRegressor(40, horizon=30, readout_dtype=np.float32, random_state=0).fit(X, y)
    factors = [a for a in (single.readout_, single.readout_basis_, single.horizon_basis_)
               if a is not None]
    assert all(a.dtype == np.float32 for a in factors)
    assert single.readout_rank_ == double.readout_rank_
    pred = single.predict(X)
    assert pred.dtype == np.float64
    assert np.max(np.abs(pred - double.predict(X)) / double.scale_) < 1e-5
    # the model (what partial_fit keeps stays float64: it is summed again)
    assert (len(pickle.dumps(single)) - single.online_nbytes_
            < 0.6 * (len(pickle.dumps(double)) - double.online_nbytes_))
    stream = single.stream()
    for frame in X[2]:
        out = stream.update(frame)
    # single precision: equal to predict up to its rounding (BLAS sums a batch otherwise)
    assert_allclose(out, single.predict(X[2:3])[0], rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="readout_dtype must be 'float64' or 'float32'"):
        ESNRegressor(10, horizon=5, readout_dtype=int).fit(X, y[:, :5])


def test_readout_rank_errors(periodic):
    X, y, _ = periodic
    auto = dict(readout_rank="auto", horizon_rank="auto")
    with pytest.raises(ValueError, match="readout_ranks must be a non-empty array of integers"):
        ESNRegressor(10, horizon=5, readout_ranks=[2.5], **auto).fit(X, y[:, :5])
    with pytest.raises(ValueError, match="horizon_ranks must be a non-empty array of integers"):
        ESNRegressor(10, horizon=5, horizon_ranks=[0, 2], **auto).fit(X, y[:, :5])
    with pytest.raises(ValueError, match='horizon_rank="auto" and readout_rank="auto" holds out'):
        ESNRegressor(10, horizon=5, alpha=1.0, n_readout_frames=0, **auto).fit(X[:1], y[:1, :5])
    # the defaults choose nothing: a numeric alpha is fitted on one window (and a rank of
    # 128 saves nothing on 20 coordinates)
    one = ESNRegressor(10, horizon=5, alpha=1.0, n_readout_frames=0).fit(X[:1], y[:1, :5])
    assert one.readout_basis_ is None and one.readout_rank_ == 20
    with pytest.raises(ValueError, match="readout_rank"):
        ESNRegressor(10, horizon=5, readout_rank=0).fit(X, y[:, :5])
    # with a number (or None) nothing is held out: a few windows are enough
    few = ESNRegressor(10, horizon=5, alpha=1.0, readout_rank=2, horizon_rank=None).fit(
        X[:3], y[:3, :5])
    assert few.readout_rank_ == 2 and not hasattr(few, "readout_rank_errors_")


def _per_step_brute_force(make, X, y, alphas, n_blocks):
    """Held-out squared error of each alpha and forecast step, by refitting."""
    errors = np.zeros((len(alphas), y.shape[1]))
    for i, a in enumerate(alphas):
        for keep, held in _splits(X, y, n_blocks):
            est = make(a).fit(X[keep], y[keep])
            errors[i] += np.sum((est.predict(X[held]) - y[held]) ** 2, axis=(0, 2))
    return errors


def test_input_alpha_ratio_auto_matches_brute_force_and_penalises_the_frames(periodic):
    X, y, _ = periodic
    alphas = np.logspace(-2, 4, 7)
    common = dict(n_reservoir=20, horizon=12, state_delays=2, n_readout_frames=3,
                  standardize=False, readout_rank=None, horizon_rank=None,
                  random_state=0)
    auto = ESNRegressor(alpha="auto", alphas=alphas, cv=3, input_alpha_ratio="auto",
                        **common).fit(X, y[:, :12])
    ratios = (1.0, 0.1, 0.01)
    assert auto.alpha_errors_.shape == (3, alphas.size)
    brute = np.stack([
        _per_step_brute_force(
            lambda a, r=r: ESNRegressor(alpha=a, input_alpha_ratio=r, **common),
            X, y[:, :12], alphas, 3,
        ).sum(axis=1)
        for r in ratios
    ])
    assert_allclose(auto.alpha_errors_, brute, rtol=1e-6)
    r, a = np.unravel_index(np.argmin(brute), brute.shape)
    assert (auto.input_alpha_ratio_, auto.alpha_) == (ratios[r], alphas[a])
    fixed = ESNRegressor(alpha=alphas[a], input_alpha_ratio=ratios[r], **common).fit(X, y[:, :12])
    assert_allclose(auto.predict(X), fixed.predict(X), rtol=1e-10, atol=1e-10)
    # the ratio is the penalty of the frame rows of the readout (after the bias and states)
    n_states = 1 + fixed.state_delays_.size * fixed.n_reservoir

    def frame_norm(ratio):
        est = ESNRegressor(alpha=10.0, input_alpha_ratio=ratio, **common).fit(X, y[:, :12])
        return np.linalg.norm(est.readout_[n_states:])

    assert frame_norm(1e8) < 1e-3 * frame_norm(1.0) < frame_norm(0.01)
    # a numeric alpha with "auto" uses the states' penalty for the frames too
    assert ESNRegressor(alpha=1.0, input_alpha_ratio="auto", **common).fit(
        X, y[:, :12]).input_alpha_ratio_ == 1.0


def test_alpha_per_step_chooses_each_block_of_steps_by_its_own_error(periodic):
    X, y, _ = periodic
    alphas = np.logspace(-2, 5, 8)
    common = dict(n_reservoir=20, horizon=12, state_delays=2, input_alpha_ratio=1.0,
                  standardize=False, readout_rank=None, horizon_rank=None,
                  random_state=0)
    est = ESNRegressor(alpha="auto", alphas=alphas, cv=3, alpha_per_step=True,
                       **common).fit(X, y[:, :12])
    edges = [0, 1, 2, 4, 8, 12]  # steps 1, 2, 3-4, 5-8, 9-12
    per_step = _per_step_brute_force(lambda a: ESNRegressor(alpha=a, **common),
                                     X, y[:, :12], alphas, 3)
    blocks = list(zip(edges[:-1], edges[1:], strict=True))
    brute = np.stack([per_step[:, a:b].sum(axis=1) for a, b in blocks], axis=1)
    assert est.alpha_errors_.shape == (alphas.size, 5)
    assert_allclose(est.alpha_errors_, brute, rtol=1e-6)
    assert est.alpha_.shape == (12,)
    chosen = alphas[np.argmin(brute, axis=0)]
    assert_array_equal(est.alpha_, np.repeat(chosen, np.diff(edges)))
    # each block's forecast is that of the readout fitted with its alpha
    pred = est.predict(X)
    for (a, b), alpha in zip(blocks, chosen, strict=True):
        fixed = ESNRegressor(alpha=alpha, **common).fit(X, y[:, :12])
        assert_allclose(pred[:, a:b], fixed.predict(X)[:, a:b], rtol=1e-9, atol=1e-9)
    assert len(np.unique(est.alpha_)) > 1  # the early steps take another penalty here
    stream = est.stream()
    for frame in X[3]:
        out = stream.update(frame)
    assert_allclose(out, pred[3], rtol=1e-10, atol=1e-10)


def test_alpha_per_step_repeats_the_last_frame_where_that_is_better_held_out():
    # AR(1) of coefficient 0.9: over a step or two the last value is hard to beat (a
    # readout fitted on few windows adds more variance than the decay it learns), further
    # ahead the decay towards 0 wins; each block of steps may repeat the last frame
    # (alpha_ = inf), chosen by the same held-out error as the alphas
    rng = np.random.RandomState(0)
    ar = np.zeros((60, 40, 2))
    ar[:, 0] = 3 * rng.randn(60, 2)
    for t in range(1, 40):
        ar[:, t] = 0.9 * ar[:, t - 1] + rng.randn(60, 2)
    X, y = ar[:, :32], ar[:, 32:]
    alphas = np.logspace(-2, 3, 6)
    common = dict(n_reservoir=30, horizon=8, standardize=False, readout_rank=None,
                  horizon_rank=None, random_state=0)
    est = ESNRegressor(alpha="auto", alphas=alphas, cv=3, alpha_per_step=True,
                       **common).fit(X, y)
    edges = [0, 1, 2, 4, 8]
    blocks = list(zip(edges[:-1], edges[1:], strict=True))
    per_step = _per_step_brute_force(lambda a: ESNRegressor(alpha=a, **common), X, y, alphas, 3)
    ridge = np.stack([per_step[:, a:b].sum(axis=1) for a, b in blocks], axis=1).min(axis=0)
    # held-out error of repeating the last frame: every held-out window, steps of the block
    repeat = np.array([np.sum((y[:, a:b] - X[:, -1:]) ** 2) for a, b in blocks])
    expected = np.where(repeat < ridge, np.inf, 0.0)
    assert np.isinf(expected).any() and np.isfinite(expected).any()  # both kinds here
    assert_array_equal(np.isinf(est.alpha_), np.repeat(np.isinf(expected), np.diff(edges)))
    pred = est.predict(X)
    steps = np.isinf(est.alpha_)
    assert_array_equal(pred[:, steps], np.repeat(X[:, -1:], steps.sum(), axis=1))
    # a repeated step has no readout, hence no penalty ratio; the others keep theirs
    assert_array_equal(np.isnan(est.input_alpha_ratio_), steps)
    assert np.all(est.input_alpha_ratio_[~steps] > 0)
    stream = est.stream()
    for frame in X[5]:
        out = stream.update(frame)
    assert_allclose(out, pred[5], rtol=1e-10, atol=1e-10)
    # the absolute target has no such candidate: every step keeps a finite alpha
    absolute = ESNRegressor(alpha="auto", alphas=alphas, cv=3, alpha_per_step=True,
                            target="absolute", **common).fit(X, y)
    assert np.all(np.isfinite(absolute.alpha_))


@pytest.mark.parametrize("params", [
    {"strategy": "recursive"}, {"alpha": 1.0}, {"horizon": None},
])
def test_alpha_per_step_needs_the_direct_strategy_and_auto_alpha(periodic, params):
    X, y, _ = periodic
    kw = {"horizon": 12, **params}
    with pytest.raises(ValueError, match="alpha_per_step=True chooses one alpha per block"):
        ESNRegressor(10, alpha_per_step=True, **kw).fit(X, y[:, :12] if kw["horizon"] else y)


# ------------------------------------------------------------------ divergence guard
def test_recursive_rollout_that_diverges_warns_and_defaults_stay_bounded(smooth):
    X, y, _ = smooth
    diverging = ESNRegressor(40, alpha=1e-4, horizon=40, strategy="recursive",
                             target="absolute", random_state=0)
    with pytest.warns(ForecastDivergenceWarning, match="training primers.*alpha='auto'"):
        diverging.fit(X, y)
    with pytest.warns(ForecastDivergenceWarning, match="in predict"):
        pred = diverging.predict(X)
    assert np.abs((pred - diverging.center_) / diverging.scale_).max() > 10
    # the defaults (direct; and recursive with alpha="auto") stay in the training range
    both = np.concatenate([X, y], axis=1)
    lo, hi = both.min(axis=(0, 1)), both.max(axis=(0, 1))
    span = hi - lo
    for params in ({}, {"strategy": "recursive"}):
        with warnings.catch_warnings():
            warnings.simplefilter("error", ForecastDivergenceWarning)
            est = ESNRegressor(horizon=40, random_state=0, **params).fit(X, y)
            pred = est.predict(X)
        assert np.all(pred >= lo - 0.5 * span) and np.all(pred <= hi + 0.5 * span)
        assert np.abs((pred - est.center_) / est.scale_).max() < 10


def test_primer_far_from_the_training_data_is_not_divergence(smooth):
    X, y, _ = smooth
    est = ESNRegressor(40, horizon=40, strategy="recursive", random_state=0).fit(X, y)
    # a level shift of 15 training std on the first channel (a re-grasp): the forecast
    # stays by the shifted primer, more than 10 std from the training mean
    shifted = X.copy()
    shifted[..., 0] += 15 * est.scale_[0]
    for batch in (shifted[:5], np.concatenate([shifted] * 2)):  # Numba and BLAS paths
        with warnings.catch_warnings():
            warnings.simplefilter("error", ForecastDivergenceWarning)
            pred = est.predict(batch)
        assert np.abs((pred[..., 0] - est.center_[0]) / est.scale_[0]).max() > 10
    # the diverging model still warns on in-range primers, through both paths
    with pytest.warns(ForecastDivergenceWarning):
        diverging = ESNRegressor(40, alpha=1e-4, horizon=40, strategy="recursive",
                                 target="absolute", random_state=0).fit(X, y)
    with pytest.warns(ForecastDivergenceWarning, match="twice as far as its primer"):
        pred = diverging.predict(X)  # BLAS path
    worst = np.argsort(np.abs((pred - diverging.center_) / diverging.scale_).max(axis=(1, 2)))
    with pytest.warns(ForecastDivergenceWarning, match="twice as far as its primer"):
        diverging.predict(X[worst[-5:]])  # Numba path


def test_stream_warns_on_divergence(smooth):
    X, y, _ = smooth
    with pytest.warns(ForecastDivergenceWarning):
        est = ESNRegressor(40, alpha=1e-4, horizon=40, strategy="recursive",
                           target="absolute", random_state=0).fit(X, y)
    stream = est.stream()
    with pytest.warns(ForecastDivergenceWarning, match="in stream"):
        for frame in X[0]:
            stream.update(frame)


# ------------------------------------------------------------------ no jump at the start
@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_first_step_no_worse_than_repeating_the_last_frame(periodic, strategy):
    X, y, g = periodic
    train, test = g < 3, g == 3
    est = ESNRegressor(50, horizon=30, strategy=strategy, random_state=0)
    # alpha held out by trial (the windows of one trial overlap)
    pred = est.fit(X[train], y[train], groups=g[train]).predict(X[test])
    first = np.abs(pred[:, 0] - y[test][:, 0]).mean()
    repeat = np.abs(X[test][:, -1] - y[test][:, 0]).mean()
    assert first <= repeat
    # the whole forecast beats repeating the last frame by far on this periodic signal
    rmse = np.sqrt(np.mean((pred - y[test]) ** 2))
    assert rmse < 0.5 * np.sqrt(np.mean((X[test][:, -1:] - y[test]) ** 2))


def test_delta_target_shrinks_to_repeat_last(periodic):
    X, y, _ = periodic
    for strategy in ("direct", "recursive"):
        est = ESNRegressor(20, alpha=1e12, horizon=30, strategy=strategy, random_state=0)
        pred = est.fit(X, y).predict(X)
        # an infinitely regularised delta readout predicts the mean change, ~0 here
        assert np.abs(pred - X[:, -1:]).max() < 0.05 * np.ptp(X)


# ------------------------------------------------------------------ known future inputs
def _planned(n_trials, n_steps, rng):
    """A planned angle (known) and a response to its sine, with a lag, plus noise."""
    out = []
    for _ in range(n_trials):
        t = np.arange(n_steps) / 50.0
        phase = rng.uniform(0, 2 * np.pi)
        angle = 1.0 * np.sin(2 * np.pi * t / 3.0 + phase) * (1 + 0.3 * np.sin(0.7 * t))
        resp = np.sin(np.r_[np.zeros(5), angle[:-5]]) * 3 + 0.05 * rng.randn(n_steps)
        out.append(np.c_[resp, 0.5 * resp**2, angle])
    return np.stack(out)


def _with_plan(X, y, known):
    """X followed by the plan of the known channels (NaN elsewhere), y of the others."""
    future = np.full_like(y, np.nan)
    future[:, :, known] = y[:, :, known]
    others = np.setdiff1d(np.arange(X.shape[2]), known)
    return np.concatenate([X, future], axis=1), y[:, :, others]


@pytest.fixture(scope="module")
def planned():
    trials = _planned(6, 700, np.random.RandomState(0))
    X, y, g = _cut(trials, 50, 100, 10)
    return X, y, g


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_known_future_improves_the_forecast(planned, strategy):
    X, y, g = planned
    train, test = g < 4, g >= 4
    Xp, yp = _with_plan(X, y, [2])
    blind = ESNRegressor(60, horizon=100, strategy=strategy, random_state=0)
    blind.fit(X[train], y[train])
    err_blind = np.sqrt(np.mean((blind.predict(X[test])[:, :, :2] - y[test][:, :, :2]) ** 2))
    seeing = ESNRegressor(60, horizon=100, strategy=strategy, known_future=[2], random_state=0)
    seeing.fit(Xp[train], yp[train])
    pred = seeing.predict(Xp[test])
    assert pred.shape == (test.sum(), 100, 2)
    assert_array_equal(seeing.output_channels_, [0, 1])
    err_seeing = np.sqrt(np.mean((pred - yp[test]) ** 2))
    assert err_seeing < 0.5 * err_blind
    # the plan is read, the unknown future is not: NaN or the truth give the same forecast
    truth = np.concatenate([X[test], y[test]], axis=1)
    assert_allclose(seeing.predict(truth), pred, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("strategy", ["direct", "recursive"])
def test_known_future_stream_equals_predict(planned, strategy):
    X, y, _ = planned
    Xp, yp = _with_plan(X, y, [2])
    est = ESNRegressor(30, horizon=100, strategy=strategy, known_future=[2],
                       random_state=0).fit(Xp, yp)
    stream = est.stream()
    for t, frame in enumerate(X[3]):
        plan = np.r_[X[3, t + 1 :, 2], y[3, :, 2]][:100]
        out = stream.update(frame, plan[:, None])
    assert_allclose(out, est.predict(Xp[3:4])[0], rtol=1e-10, atol=1e-10)
    with pytest.raises(ValueError, match=r"update\(frame, plan\)"):
        est.stream().update(X[0, 0])


def test_known_future_errors(planned):
    X, y, _ = planned
    Xp, yp = _with_plan(X, y, [2])
    with pytest.raises(ValueError, match="needs horizon"):
        ESNRegressor(10, known_future=[0]).fit(X, y[:, :50])
    with pytest.raises(ValueError, match="at least one channel must be left"):
        ESNRegressor(10, horizon=100, known_future=[0, 1, 2]).fit(Xp, yp)
    with pytest.raises(ValueError, match=r"distinct channel indices in \[0, 3\)"):
        ESNRegressor(10, horizon=100, known_future=[5]).fit(Xp, yp)
    with pytest.raises(ValueError, match="futures of the 2 forecast channels"):
        ESNRegressor(10, horizon=100, known_future=[2]).fit(Xp, y)
    bad = Xp.copy()
    bad[0, -1, 2] = np.nan
    with pytest.raises(ValueError, match=r"plan of the known_future channels \[2\]"):
        ESNRegressor(10, horizon=100, known_future=[2]).fit(bad, yp)
    est = ESNRegressor(10, horizon=100, known_future=[2]).fit(Xp, yp)
    with pytest.raises(ValueError, match="no primer is left"):
        est.predict(Xp[:, -100:])


def test_known_future_in_pipeline_cross_validation_and_pso(planned):
    X, y, g = planned
    Xp, yp = _with_plan(X, y, [2])
    est = ESNRegressor(30, horizon=100, known_future=[2], random_state=0)
    scores = cross_val_score(make_pipeline(FunctionTransformer(), est), Xp, yp, groups=g,
                             cv=GroupKFold(n_splits=3))
    assert np.all(scores > 0.8)
    search = PSOSearchCV(est, {"leak_rate": (0.1, 1.0), "alpha": (1e-2, 1e3, "log")},
                         n_particles=3, n_iter=2, cv=GroupKFold(n_splits=2), random_state=0)
    search.fit(Xp, yp, groups=g)
    assert search.best_estimator_.predict(Xp[:2]).shape == (2, 100, 2)


# ------------------------------------------------------------------ baselines
def test_repeat_last_and_lagged_ridge(periodic):
    X, y, g = periodic
    train, test = g < 3, g == 3
    rep = RepeatLastForecaster(horizon=30).fit(X[train])
    assert_array_equal(rep.predict(X[test]), np.repeat(X[test][:, -1:], 30, axis=1))
    ridge = LaggedRidgeForecaster(horizon=30, lags=(1, 2, 8), cv=4).fit(X[train], y[train])
    assert ridge.cv_errors_.shape == (3, 21)
    i, j = np.unravel_index(np.argmin(ridge.cv_errors_), ridge.cv_errors_.shape)
    assert ridge.n_lags_ == (1, 2, 8)[i] and ridge.alpha_ == default_alphas()[j]
    # a periodic signal needs more than one frame to tell its phase
    assert ridge.n_lags_ > 1
    assert ridge.score(X[test], y[test]) > rep.score(X[test], y[test]) + 0.5


def test_lagged_ridge_choice_against_brute_force(periodic):
    X, y, _ = periodic
    alphas = np.logspace(-2, 2, 5)
    ridge = LaggedRidgeForecaster(horizon=30, lags=(2, 4), alphas=alphas, cv=3).fit(X, y)
    for i, k in enumerate((2, 4)):
        brute = []
        for a in alphas:
            total = 0.0
            # the contiguous blocks, each purged of its overlapping neighbours (as the ESN's)
            for keep, held in _splits(X, y, 3):
                lo, hi = held.start, held.stop
                # refit by hand in the standardised units of the full fit, which is what
                # the closed form scores
                Zk = np.c_[np.ones(keep.sum()),
                           ((X[keep][:, -k:] - ridge.center_) / ridge.scale_).reshape(keep.sum(), -1)]
                Yk = ((y[keep] - X[keep][:, -1:]) / ridge.scale_).reshape(keep.sum(), -1)
                W = ridge_solve(Zk.T @ Zk, Zk.T @ Yk, a)
                Zh = np.c_[np.ones(hi - lo),
                           ((X[lo:hi, -k:] - ridge.center_) / ridge.scale_).reshape(hi - lo, -1)]
                Yh = ((y[lo:hi] - X[lo:hi, -1:]) / ridge.scale_).reshape(hi - lo, -1)
                total += np.sum((Yh - Zh @ W) ** 2)
            brute.append(total)
        assert_allclose(ridge.cv_errors_[i], brute, rtol=1e-8)


def test_lagged_ridge_known_future(planned):
    X, y, g = planned
    train, test = g < 4, g >= 4
    Xp, yp = _with_plan(X, y, [2])
    blind = LaggedRidgeForecaster(horizon=100).fit(X[train], y[train])
    seeing = LaggedRidgeForecaster(horizon=100, known_future=[2]).fit(Xp[train], yp[train])
    err_b = np.sqrt(np.mean((blind.predict(X[test])[:, :, :2] - y[test][:, :, :2]) ** 2))
    err_s = np.sqrt(np.mean((seeing.predict(Xp[test]) - yp[test]) ** 2))
    assert err_s < 0.5 * err_b


# ------------------------------------------------------------------ state delays
def _echo_windows(rng, n=120, period=60, n_primer=120, horizon=30):
    """Each window repeats a random smooth segment of ``period`` steps: the future is
    the primer ``period`` steps back, beyond a short reservoir memory."""
    kernel = np.hanning(9) / np.hanning(9).sum()
    X, y = [], []
    for _ in range(n):
        seg = np.convolve(rng.randn(period + 16), kernel, mode="same")[8 : 8 + period]
        series = np.tile(seg, (n_primer + horizon) // period + 1)[: n_primer + horizon]
        X.append(series[:n_primer, None])
        y.append(series[n_primer:, None])
    return np.asarray(X), np.asarray(y)


def test_state_delays_read_the_past_of_the_primer():
    X, y = _echo_windows(np.random.RandomState(0))
    short = dict(n_reservoir=20, spectral_radius=0.1, input_scaling=0.5, horizon=30,
                 n_readout_frames=0, random_state=0)
    final = ESNRegressor(state_delays=(0,), **short).fit(X[:80], y[:80])
    # future step h is the frame 59 - h steps before the primer's end
    delays = ESNRegressor(state_delays=list(range(30, 60)), **short).fit(X[:80], y[:80])
    assert_array_equal(delays.state_delays_, np.arange(59, 29, -1))
    assert delays.readout_.shape[0] == 1 + 30 * 20

    def err(est):
        return np.sqrt(np.mean((est.predict(X[80:]) - y[80:]) ** 2))

    assert err(delays) < 0.2 * err(final)


def test_state_delays_int_spreads_over_the_primer(periodic):
    X, y, _ = periodic  # 60-step primers
    est = ESNRegressor(10, horizon=30, state_delays=8, random_state=0).fit(X, y)
    assert_array_equal(est.state_delays_, [52, 45, 37, 30, 22, 15, 7, 0])
    # more delays than steps before the first forecast: one per step
    est = ESNRegressor(10, horizon=30, n_readout_frames=0, n_warmup=3, state_delays=8,
                       random_state=0).fit(X)
    assert_array_equal(est.state_delays_, [2, 1, 0])


@pytest.mark.parametrize("delays", [8, (0, 7, 30)])
def test_state_delays_stream_and_batches_equal_predict(periodic, delays):
    X, y, _ = periodic
    est = ESNRegressor(20, horizon=30, state_delays=delays, random_state=0).fit(X, y)
    few = est.predict(X[:5])  # Numba path
    many = est.predict(np.concatenate([X] * 2))[:5]  # batched NumPy path
    assert_allclose(many, few, rtol=1e-10, atol=1e-10)
    stream = est.stream()
    for frame in X[3]:
        out = stream.update(frame)
    assert_allclose(out, few[3], rtol=1e-10, atol=1e-10)


def test_state_delays_errors(periodic):
    X, y, _ = periodic
    for bad in ([0, 0], [-1], [0.5], [], ["a"]):
        with pytest.raises(ValueError, match="state_delays must be distinct integers"):
            ESNRegressor(10, horizon=30, state_delays=bad).fit(X, y)
        with pytest.raises(ValueError, match="state_delays must be distinct integers"):
            ESNRegressor(10, horizon=30, state_delays=bad).fit(X)  # no futures y
    with pytest.raises(ValueError, match="state 60 steps before the end"):
        ESNRegressor(10, horizon=30, state_delays=[60]).fit(X, y)
    est = ESNRegressor(10, horizon=30, state_delays=[0, 40], random_state=0).fit(X, y)
    with pytest.raises(ValueError, match="got primers of 30 steps in predict"):
        est.predict(X[:, :30])
