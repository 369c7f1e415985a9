"""``fit(..., groups=...)`` across the library: whatever a fit chooses by held-out error
(the ESNs' alpha="auto", the lagged ridge's lags and alpha, the fusion's out-of-fold audio
forecasts) it chooses holding out whole groups, by one rule."""

import warnings

import numpy as np
import pytest
import sklearn
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.pipeline import Pipeline

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.datasets._synthetic import make_quasi_periodic
from sktactile.esn import AudioESNForecaster, ESNClassifier, ESNRegressor, ESNSequenceRegressor
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.model_selection import PSOSearchCV


@pytest.fixture(scope="module")
def windows():
    trials = make_quasi_periodic(4, 400, n_channels=3, rate=50, period=1.0, random_state=0)
    X, y = [], []
    for tr in trials:
        for s in range(0, 400 - 60, 12):
            X.append(tr[s : s + 40])
            y.append(tr[s + 40 : s + 60])
    return np.asarray(X), np.asarray(y)


def _group_brute_force(make, X, y, groups, alphas, n_splits, *, score=None):
    """Held-out squared error of each alpha over GroupKFold's folds, by refitting."""
    score = score or (lambda est, Xh, yh: np.sum((est.predict(Xh) - yh) ** 2))
    folds = list(GroupKFold(n_splits=n_splits).split(X, groups=groups))
    errors = np.zeros(len(alphas))
    for i, a in enumerate(alphas):
        for train, held_out in folds:
            est = make(a).fit(X[train], y[train])
            errors[i] += score(est, X[held_out], y[held_out])
    return errors


@pytest.mark.parametrize("strategy", ["direct", "recursive", None])
def test_regressor_groups_hold_out_whole_groups_like_brute_force(windows, strategy):
    X, y = windows
    groups = np.arange(X.shape[0]) % 3  # interleaved: no contiguous block is one group
    alphas = np.logspace(-3, 4, 8)
    if strategy is None:  # sequence regression: one target per step
        y = X[:, :, :1] ** 2
        common = dict(n_reservoir=25, horizon=None, standardize=False, random_state=0)
    else:
        common = dict(n_reservoir=25, horizon=20, strategy=strategy, standardize=False,
                      random_state=0)
        if strategy == "direct":  # the full readout (the recursive one has no factors)
            common.update(readout_rank=None, horizon_rank=None)
    auto = ESNRegressor(alpha="auto", alphas=alphas, cv=5, **common).fit(X, y, groups=groups)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ForecastDivergenceWarning)
        brute = _group_brute_force(lambda a: ESNRegressor(alpha=a, **common), X, y, groups,
                                   alphas, 3)
    assert_allclose(auto.alpha_errors_, brute, rtol=1e-6)
    assert auto.alpha_ == alphas[np.argmin(brute)]
    # the contiguous blocks of the same data score the alphas otherwise
    plain = ESNRegressor(alpha="auto", alphas=alphas, cv=3, **common).fit(X, y)
    assert not np.allclose(plain.alpha_errors_, auto.alpha_errors_)


def test_groups_as_the_contiguous_blocks_give_the_same_fit(windows):
    # windows that share no sample (overlapping ones are purged without groups:
    # tests/test_ridge_rows.py)
    X, y = windows[0][::5], windows[1][::5]
    n = 3 * (X.shape[0] // 3)
    X, y = X[:n], y[:n]
    blocks = np.repeat(np.arange(3), n // 3)
    for make in (lambda **kw: ESNRegressor(20, horizon=20, alpha_per_step=True,
                                           random_state=0, cv=3, **kw),
                 lambda **kw: AudioESNForecaster(20, horizon=5, random_state=0, cv=3, **kw)):
        target = y if isinstance(make(), ESNRegressor) else y[:, :5]
        plain = make(readout_rank=None, horizon_rank=None).fit(X, target)
        grouped = make(readout_rank=None, horizon_rank=None).fit(X, target, groups=100 + blocks)
        assert_array_equal(np.asarray(plain.alpha_), np.asarray(grouped.alpha_))
        assert_allclose(plain.predict(X), grouped.predict(X), rtol=1e-12, atol=1e-12)
        # the rank chosen over the same folds: the same rank, forecasts equal to rounding
        # (the sums of the rows are added in another order, and the reduction amplifies it)
        auto = dict(readout_rank="auto", horizon_rank="auto")
        plain = make(**auto).fit(X, target)
        grouped = make(**auto).fit(X, target, groups=100 + blocks)
        assert plain.readout_rank_ == grouped.readout_rank_ < min(plain.readout_.shape[0], 20)
        assert_allclose(plain.readout_rank_errors_, grouped.readout_rank_errors_, rtol=1e-9)
        assert_allclose(plain.predict(X), grouped.predict(X), rtol=1e-8, atol=1e-8)


def test_groups_ignored_with_one_group_or_nothing_held_out(windows):
    X, y = windows
    g = np.arange(X.shape[0]) % 4
    for est in (ESNRegressor(20, horizon=20, random_state=0),
                ESNClassifier(20, summary="mean", random_state=0)):
        target = y if isinstance(est, ESNRegressor) else g % 2
        plain = sklearn.clone(est).fit(X, target).predict(X)
        one = sklearn.clone(est).fit(X, target, groups=np.zeros(X.shape[0])).predict(X)
        assert_array_equal(plain, one)
        # nothing chosen by held-out error: a numeric alpha (and rank)
        numeric = ({"readout_rank": 6, "horizon_rank": 4} if isinstance(est, ESNRegressor)
                   else {})
        fixed = sklearn.clone(est).set_params(alpha=1.0, **numeric)
        if isinstance(est, ESNRegressor):
            # a forecaster holds out the groups for its interval calibration: the same
            # readout, from the fold sums added in another order
            assert_allclose(sklearn.clone(fixed).fit(X, target).predict(X),
                            sklearn.clone(fixed).fit(X, target, groups=g).predict(X),
                            rtol=1e-10, atol=1e-10)
        else:
            assert_array_equal(sklearn.clone(fixed).fit(X, target).predict(X),
                               sklearn.clone(fixed).fit(X, target, groups=g).predict(X))
    # a numeric alpha with readout_rank="auto": the rank is held out by whole groups
    rank_only = ESNRegressor(20, horizon=20, alpha=1.0, readout_rank="auto", random_state=0)
    by_blocks = sklearn.clone(rank_only).fit(X, y)
    by_groups = sklearn.clone(rank_only).fit(X, y, groups=g)
    assert not np.allclose(by_blocks.readout_rank_errors_, by_groups.readout_rank_errors_)


@pytest.mark.parametrize("make", [
    lambda: ESNRegressor(10, horizon=20),
    lambda: AudioESNForecaster(10, horizon=5),
    lambda: ESNClassifier(10),
    lambda: ESNSequenceRegressor(10),
])
def test_groups_of_the_wrong_length_raise_before_any_work(windows, make):
    X, y = windows
    est = make()
    target = {ESNRegressor: y, AudioESNForecaster: y[:, :5]}.get(
        type(est), np.arange(X.shape[0]) % 2)
    with pytest.raises(ValueError, match=rf"groups must hold one label per training "
                                         rf"sequence of X: shape \({X.shape[0]},\); got \(3,\)"):
        est.fit(X, target, groups=[0, 1, 2])
    assert not hasattr(est, "W_")


def test_sequence_estimators_hold_out_whole_groups_like_brute_force(windows):
    X, _ = windows
    n = X.shape[0]
    groups = np.arange(n) % 4
    alphas = np.logspace(-3, 3, 7)
    common = dict(n_reservoir=30, summary="mean", standardize=False, random_state=0)
    # sequence-to-value: the mean square of the first channel
    y = np.mean(X[:, :, 0] ** 2, axis=1)
    auto = ESNSequenceRegressor(alpha="auto", alphas=alphas, **common).fit(X, y, groups=groups)
    brute = _group_brute_force(lambda a: ESNSequenceRegressor(alpha=a, **common), X, y,
                               groups, alphas, 4)
    assert_allclose(auto.alpha_errors_, brute, rtol=1e-6)
    assert auto.alpha_ == alphas[np.argmin(brute)]
    # classification: the +-1 coding of three classes, scored on the decision function
    labels = np.digitize(y, np.quantile(y, [1 / 3, 2 / 3]))
    clf = ESNClassifier(alpha="auto", alphas=alphas, **common).fit(X, labels, groups=groups)

    def coded_error(est, Xh, yh):
        code = -np.ones((yh.size, 3))
        code[np.arange(yh.size), yh] = 1.0
        return np.sum((est.decision_function(Xh) - code) ** 2)

    brute = _group_brute_force(lambda a: ESNClassifier(alpha=a, **common), X, labels, groups,
                               alphas, 4, score=coded_error)
    assert_allclose(clf.alpha_errors_, brute, rtol=1e-6)
    assert clf.alpha_ == alphas[np.argmin(brute)]
    assert_allclose(clf.predict_proba(X).sum(axis=1), 1.0, rtol=1e-12)


def test_groups_reach_the_estimator_through_metadata_routing(windows):
    X, y = windows
    groups = np.arange(X.shape[0]) % 4
    with sklearn.config_context(enable_metadata_routing=True):
        est = ESNRegressor(20, horizon=20, alpha_per_step=True, random_state=0)
        search = PSOSearchCV(est.set_fit_request(groups=True), {"leak_rate": (0.2, 1.0)},
                             n_particles=2, n_iter=1, cv=GroupKFold(2), random_state=0)
        search.fit(X, y, groups=groups)
        labels = (np.arange(X.shape[0]) // 4) % 2  # both classes in every group
        pipe = Pipeline([("esn", ESNClassifier(20, random_state=0).set_fit_request(groups=True))])
        grid = GridSearchCV(pipe, {"esn__leak_rate": [0.3, 1.0]}, cv=GroupKFold(2))
        grid.fit(X, labels, groups=groups)
    # the refits saw the groups: equal to a grouped fit, not to an ungrouped one
    best = ESNRegressor(20, horizon=20, alpha_per_step=True, random_state=0,
                        **search.best_params_)
    assert_array_equal(search.best_estimator_.alpha_, best.fit(X, y, groups=groups).alpha_)
    assert not np.array_equal(search.best_estimator_.alpha_,
                              sklearn.clone(best).fit(X, y).alpha_)
    clf = ESNClassifier(20, random_state=0, **{"leak_rate": grid.best_params_["esn__leak_rate"]})
    assert_allclose(grid.best_estimator_.predict_proba(X),
                    clf.fit(X, labels, groups=groups).predict_proba(X), rtol=1e-12)


def _rotations(n_windows, n_steps, n_channels, seed=0):
    """Windows that are cyclic rotations of one random sequence: every subset of them has
    the same channel means and deviations, so that a fit on any fold standardises as the
    fit on all of them does (the brute force then measures the same errors)."""
    base = np.random.default_rng(seed).standard_normal((n_steps, n_channels)).cumsum(axis=0)
    shifts = np.random.default_rng(seed + 1).permutation(n_steps)[:n_windows]
    return np.stack([np.roll(base, -k, axis=0) for k in shifts])


def test_lagged_ridge_groups_hold_out_whole_groups_like_brute_force():
    W = _rotations(18, 30, 2)
    X, y = W[:, :20], W[:, 20:]
    groups = np.arange(len(W)) % 3  # interleaved: no contiguous block is one group
    lags, alphas = (1, 2, 4), np.logspace(-2, 3, 6)
    auto = LaggedRidgeForecaster(lags, alphas=alphas, horizon=10).fit(X, y, groups=groups)
    brute = np.zeros((len(lags), len(alphas)))
    for train, held_out in GroupKFold(n_splits=3).split(X, groups=groups):  # min(cv=5, 3)
        for i, k in enumerate(lags):
            for j, a in enumerate(alphas):
                est = LaggedRidgeForecaster(k, alphas=[a], cv=2, horizon=10).fit(X[train],
                                                                                 y[train])
                assert_allclose(est.scale_, auto.scale_, rtol=1e-10)
                brute[i, j] += np.sum(((est.predict(X[held_out]) - y[held_out])
                                       / auto.scale_) ** 2)
    assert_allclose(auto.cv_errors_, brute, rtol=1e-6)
    i, j = np.unravel_index(np.argmin(brute), brute.shape)
    assert (auto.n_lags_, auto.alpha_) == (lags[i], alphas[j])
    # contiguous blocks score the candidates otherwise; one group changes nothing
    plain = LaggedRidgeForecaster(lags, alphas=alphas, cv=3, horizon=10).fit(X, y)
    assert not np.allclose(plain.cv_errors_, auto.cv_errors_)
    one = LaggedRidgeForecaster(lags, alphas=alphas, cv=3, horizon=10).fit(
        X, y, groups=np.zeros(len(X)))
    assert_array_equal(one.cv_errors_, plain.cv_errors_)
    with pytest.raises(ValueError, match=r"groups must hold one label per training sequence"):
        LaggedRidgeForecaster(horizon=10).fit(X, y, groups=[0, 1])


def test_lagged_ridge_groups_of_sequences_without_futures(windows):
    """Without y, windows are cut inside each sequence of X: a group labels a sequence."""
    X, _ = windows
    seqs = X[:12]  # (12, 40, 3) sequences, windows of 8 + 10 cut inside each
    groups = np.repeat([0, 1, 2], 4)
    grouped = LaggedRidgeForecaster((1, 4, 8), horizon=10, cv=3).fit(seqs, groups=groups)
    # three groups of four consecutive sequences are the three contiguous blocks
    plain = LaggedRidgeForecaster((1, 4, 8), horizon=10, cv=3).fit(seqs)
    assert_allclose(grouped.cv_errors_, plain.cv_errors_, rtol=1e-9)
    other = LaggedRidgeForecaster((1, 4, 8), horizon=10, cv=3).fit(
        seqs, groups=np.arange(12) % 3)
    assert not np.allclose(other.cv_errors_, plain.cv_errors_)


@pytest.fixture(scope="module")
def audio_tactile():
    from sktactile.fusion import make_audio_tactile_windows

    rng = np.random.RandomState(0)
    t = np.arange(600) / 100
    trials = np.stack([np.c_[np.sin(2 * t + p), np.cos(3 * t + p)] for p in (0, 1, 2)])
    audio = rng.randn(3, 600 * 20) * 0.1 + np.repeat(trials[:, :, :1], 20, axis=1)[..., 0]
    w = make_audio_tactile_windows(trials, audio, audio_rate=2000, n_primer=60, horizon=30,
                                   stride=15)
    return w.X, w.y, w.trial


def _fusion(**kw):
    from sktactile.fusion import WeightedFusion
    from sktactile.preprocessing import MelSpectrogram

    return WeightedFusion(
        ESNRegressor(20, horizon=30, strategy="recursive", random_state=0),
        Pipeline([("mel", MelSpectrogram(sample_rate=2000, n_mels=8)),
                  ("esn", AudioESNForecaster(15, horizon=5, random_state=0))]),
        dims=[0, 1], **kw)


def test_fusion_groups_reach_the_sub_estimators_and_the_folds(audio_tactile):
    X, y, _ = audio_tactile
    groups = 10 * (np.arange(len(y)) % 3)  # interleaved: no contiguous block is one group
    fusion = _fusion(cv=5).fit(X, y, groups=groups)
    # the tactile ESN and the audio Pipeline's ESN were fitted with the groups
    tactile = sklearn.clone(fusion.tactile_estimator).fit(X.tactile, y, groups=groups)
    assert_array_equal(fusion.tactile_estimator_.alpha_errors_, tactile.alpha_errors_)
    audio = sklearn.clone(fusion.audio_estimator).fit(X.clips(0), y, esn__groups=groups)
    assert_array_equal(fusion.audio_estimator_[-1].alpha_errors_, audio[-1].alpha_errors_)
    assert not np.array_equal(fusion.audio_estimator_[-1].alpha_errors_,
                              sklearn.clone(fusion.audio_estimator).fit(
                                  X.clips(0), y)[-1].alpha_errors_)
    # an int cv holds out whole groups, GroupKFold with min(cv, n_groups) splits: the same
    # out-of-fold forecasts, hence weights, as the splitter itself given the groups
    by_splitter = _fusion(cv=GroupKFold(3)).fit(X, y, groups=groups)
    assert_allclose(fusion.weights_, by_splitter.weights_, rtol=1e-12)
    assert not np.allclose(fusion.weights_, _fusion(cv=3).fit(X, y).weights_)
    with pytest.raises(ValueError, match="groups must hold one label per training sequence"):
        _fusion().fit(X, y, groups=groups[:3])


def test_fusion_groups_through_metadata_routing(audio_tactile):
    X, y, trial = audio_tactile
    with sklearn.config_context(enable_metadata_routing=True):
        search = GridSearchCV(_fusion(cv=2).set_fit_request(groups=True),
                              {"audio_target": ["absolute", "delta"]}, cv=GroupKFold(3))
        search.fit(X, y, groups=trial)
    best = _fusion(cv=2, **search.best_params_).fit(X, y, groups=trial)
    assert_allclose(search.best_estimator_.weights_, best.weights_, rtol=1e-12)
    ungrouped = _fusion(cv=2, **search.best_params_).fit(X, y)
    assert not np.allclose(search.best_estimator_.weights_, ungrouped.weights_)
