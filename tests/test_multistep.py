"""MultiStepRidge: the public multi-step readout, against brute force and the ESN's own."""

import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sktactile.linear_model import MultiStepRidge
from sktactile.utils import _ridge_rows as ridge_rows


def _data(rng, n=60, F=30, H=12, C=3):
    X = rng.normal(size=(n, F))
    steps = np.arange(H)[:, None] / 4
    y = (np.sin(steps) * X[:, None, :C] + np.cos(steps) * X[:, None, C:2 * C]
         + 0.3 * rng.normal(size=(n, H, C)))
    return X, y


def _brute_force(X, Y, alpha, w=None):
    w = np.ones(X.shape[1]) if w is None else w
    m, ybar = X.mean(axis=0), Y.mean(axis=0)
    Xc, Yc = X - m, Y - ybar
    WF = np.linalg.solve(Xc.T @ Xc + alpha * np.diag(w), Xc.T @ Yc)
    return ybar - m @ WF, WF


@pytest.mark.parametrize("n", [40, 200])  # fewer rows than features, and more
def test_alpha_choice_and_readout_equal_brute_force_refits(rng, n):
    X, y = _data(rng, n=n, F=60)
    Y = y.reshape(n, -1)
    alphas = np.logspace(-2, 3, 6)
    model = MultiStepRidge(alphas=alphas, cv=4).fit(X, y)
    edges = np.linspace(0, n, 5).round().astype(int)
    brute = []
    for a in alphas:
        err = 0.0
        for k in range(4):
            test = np.zeros(n, bool)
            test[edges[k] : edges[k + 1]] = True
            b, W = _brute_force(X[~test], Y[~test], a)
            err += np.sum((Y[test] - b - X[test] @ W) ** 2)
        brute.append(err)
    assert_allclose(model.alpha_errors_, brute, rtol=1e-8)
    assert model.alpha_ == alphas[np.argmin(brute)]
    b, W = _brute_force(X, Y, model.alpha_)
    assert_allclose(model.predict(X[:5]).reshape(5, -1), b + X[:5] @ W, rtol=1e-8,
                    atol=1e-10)


@pytest.mark.parametrize("params", [
    {},
    {"horizon_rank": 4, "readout_rank": 5},
    {"alpha_per_step": True, "penalty_weights": np.vstack([np.ones(30), np.r_[np.ones(20),
                                                                              0.1 * np.ones(10)]])},
    {"horizon_rank": "auto", "readout_rank": "auto"},
])
def test_the_two_forms_give_the_same_model(rng, params):
    X, y = _data(rng, n=40)
    groups = np.repeat(np.arange(4), 10)
    fitted = {}
    for form in ("gram", "rows"):
        with ridge_rows.forced_form(form):
            fitted[form] = MultiStepRidge(**params).fit(X, y, groups=groups)
    gram, rows = fitted["gram"], fitted["rows"]
    assert_allclose(rows.predict(X), gram.predict(X), rtol=1e-8, atol=1e-10)
    assert_allclose(np.asarray(rows.alpha_), np.asarray(gram.alpha_))
    assert_allclose(rows.penalty_weights_, gram.penalty_weights_)
    assert_allclose(rows.predict_interval(X[:3]), gram.predict_interval(X[:3]), rtol=1e-5,
                    atol=1e-8)
    assert (rows.readout_rank_, rows.horizon_rank_) == (gram.readout_rank_, gram.horizon_rank_)


def test_penalty_candidates_are_chosen_by_held_out_error(rng):
    X, y = _data(rng, n=80)
    X[:, 10:] *= 50.0  # features on another scale: a penalty ratio helps
    cands = np.vstack([np.ones(30), np.r_[np.ones(10), 100.0 * np.ones(20)]])
    model = MultiStepRidge(penalty_weights=cands).fit(X, y)
    assert model.alpha_errors_.shape == (2, 21)
    best = np.unravel_index(np.argmin(model.alpha_errors_), model.alpha_errors_.shape)
    assert_allclose(model.penalty_weights_, cands[best[0]])
    with pytest.raises(ValueError, match="one weight per feature"):
        MultiStepRidge(penalty_weights=np.ones(29)).fit(X, y)
    with pytest.raises(ValueError, match='need alpha="auto"'):
        MultiStepRidge(1.0, penalty_weights=cands).fit(X, y)


def test_partial_fit_after_fit_equals_fit_on_all_rows(rng):
    X, y = _data(rng, n=90)
    whole = MultiStepRidge(alpha=2.0).fit(X, y)
    parts = MultiStepRidge(alpha=2.0).fit(X[:50], y[:50]).partial_fit(X[50:], y[50:])
    assert_allclose(parts.predict(X), whole.predict(X), rtol=1e-9, atol=1e-10)
    # with forgetting: the weighted batch ridge (earlier rows weigh the factor)
    f = 0.5
    forget = MultiStepRidge(alpha=2.0, forgetting_factor=f).fit(X[:50], y[:50])
    forget.partial_fit(X[50:], y[50:])
    w = np.r_[np.full(50, np.sqrt(f)), np.ones(40)]
    Z = np.hstack([np.ones((90, 1)), X]) * w[:, None]
    Y = y.reshape(90, -1) * w[:, None]
    P = np.eye(31) * 2.0
    P[0, 0] = 0.0
    W = np.linalg.solve(Z.T @ Z + P, Z.T @ Y)
    assert_allclose(forget.predict(X).reshape(90, -1), np.hstack([np.ones((90, 1)), X]) @ W,
                    rtol=1e-8, atol=1e-10)
    assert forget.online_nbytes_ > 0


def test_partial_fit_with_groups_chooses_alpha_again(rng):
    X, y = _data(rng, n=80)
    g = np.repeat(np.arange(4), 20)
    model = MultiStepRidge().fit(X[:60], y[:60], groups=g[:60])
    model.partial_fit(X[60:], 5.0 * y[60:], groups=g[60:])
    fresh = MultiStepRidge()
    sums_alpha = fresh.fit(X, np.concatenate([y[:60], 5.0 * y[60:]]), groups=g).alpha_
    assert model.alpha_ == sums_alpha


def test_the_esn_direct_readout_is_this_readout_on_its_feature_rows(rng):
    from sktactile.esn import ESNRegressor

    t = np.arange(40 * 60).reshape(40, 60) * 0.07 + rng.uniform(0, 6, size=(40, 1))
    series = np.stack([np.sin(t), np.cos(1.3 * t), np.sin(0.5 * t) ** 2], axis=2)
    X, y = series[:, :40], series[:, 40:]
    groups = np.repeat(np.arange(4), 10)
    esn = ESNRegressor(20, horizon=20, random_state=0, input_alpha_ratio="auto").fit(
        X, y, groups=groups)
    U = esn._standardize(series)
    _, Z, Y = next(esn._direct_rows(U, 40, 40, np.random.default_rng(0)))
    n_inputs = esn.n_readout_frames_ * 3
    cands = np.ones((3, Z.shape[1] - 1))
    cands[:, -n_inputs:] = np.array([1.0, 0.1, 0.01])[:, None]
    readout = MultiStepRidge(penalty_weights=cands, readout_rank=128, horizon_rank=16).fit(
        Z[:, 1:], Y.reshape(40, 20, 3), groups=groups)
    assert readout.alpha_ == esn.alpha_
    assert_allclose(readout.penalty_weights_[-1], esn.input_alpha_ratio_)
    assert_allclose(readout.predict(Z[:, 1:]).reshape(40, -1), esn._apply_readout(Z),
                    rtol=1e-8, atol=1e-10)


def test_shapes_pickle_and_errors(rng):
    X, y = _data(rng, n=50)
    for target in (y[:, 0, 0], y[:, 0], y):
        model = MultiStepRidge().fit(X, target)
        pred = model.predict(X[:4])
        assert pred.shape == (4,) + target.shape[1:]
        again = pickle.loads(pickle.dumps(model))
        assert np.array_equal(again.predict(X[:4]), pred)
        assert model.predict_interval(X[:4]).shape == pred.shape + (2,)
    small = MultiStepRidge(readout_dtype="float32", horizon_rank=4).fit(X, y)
    assert small.readout_.dtype == np.float32 and small.nbytes_ > 0
    assert small.n_weights_ == small.readout_.size + small.horizon_basis_.size
    with pytest.raises(ValueError, match="one target row per row of X"):
        MultiStepRidge().fit(X, y[:10])
    with pytest.raises(ValueError, match="needs a 3-D y"):
        MultiStepRidge(alpha_per_step=True).fit(X, y[:, 0])
    with pytest.raises(ValueError, match="target shape of the first fit"):
        MultiStepRidge().fit(X, y).partial_fit(X, y[:, :5])


def test_raw_taxel_windows_are_refused_before_any_work_with_the_size(monkeypatch):
    from sktactile.esn import ESNRegressor, _direct

    X = np.zeros((3, 20, 1050))
    y = np.zeros((3, 10, 1050))
    monkeypatch.setattr(_direct, "_memory_budget", lambda: 2**20)  # 1 MiB here
    rows = []
    monkeypatch.setattr(_direct.DirectStrategy, "_direct_rows",
                        lambda *a, **k: rows.append(1) or iter(()))
    with pytest.raises(ValueError, match=r"GiB.*TekscanSectioner"):
        ESNRegressor(10, horizon=10).fit(X, y)
    assert not rows  # refused before the first row was computed
