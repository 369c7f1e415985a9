"""Tests of PSOSearchCV."""

import re

import joblib
import numpy as np
import pytest
from scipy.stats import loguniform, randint, uniform
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.datasets import load_diabetes, make_regression
from sklearn.decomposition import PCA
from sklearn.dummy import DummyRegressor
from sklearn.exceptions import FitFailedWarning
from sklearn.linear_model import Ridge
from sklearn.model_selection import GroupKFold, KFold, RandomizedSearchCV
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR

from sktactile.model_selection import PSOSearchCV, tactile_esn_space


@pytest.fixture(scope="module")
def data():
    return make_regression(n_samples=80, n_features=6, noise=10.0, random_state=0)


class _NeverFit(RegressorMixin, BaseEstimator):
    """Fails the test if any fit happens (to prove checks run before fitting)."""

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        raise AssertionError("fit was called")


class _FailAbove(RegressorMixin, BaseEstimator):
    """Ridge that raises for alpha above a threshold."""

    def __init__(self, alpha=1.0, threshold=np.inf):
        self.alpha = alpha
        self.threshold = threshold

    def fit(self, X, y):
        if self.alpha > self.threshold:
            raise ValueError("alpha too large")
        self.model_ = Ridge(alpha=self.alpha).fit(X, y)
        return self

    def predict(self, X):
        return self.model_.predict(X)


class _FailAfter(RegressorMixin, BaseEstimator):
    """Ridge whose fits fail once a class-level budget of fits is used up."""

    budget = 0

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        if type(self).budget <= 0:
            raise ValueError("budget exhausted")
        type(self).budget -= 1
        self.model_ = Ridge(alpha=self.alpha).fit(X, y)
        return self

    def predict(self, X):
        return self.model_.predict(X)


class _RecordFolds(RegressorMixin, BaseEstimator):
    """Ridge that records which training folds it saw."""

    seen = set()

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        type(self).seen.add(tuple(np.round(y, 6)))
        self.model_ = Ridge(alpha=self.alpha).fit(X, y)
        return self

    def predict(self, X):
        return self.model_.predict(X)


class _VectorParam(RegressorMixin, BaseEstimator):
    """Predicts w[0] + w[1] * x0: a tuple-valued parameter."""

    def __init__(self, w=(0.0, 0.0)):
        self.w = w

    def fit(self, X, y):
        assert isinstance(self.w, tuple) and len(self.w) == 2
        self.n_features_in_ = X.shape[1]
        return self

    def predict(self, X):
        return self.w[0] + self.w[1] * X[:, 0]


class _DampedLast(RegressorMixin, BaseEstimator):
    """A 3-D forecaster: repeats the last primer frame times damping ** k."""

    def __init__(self, damping=1.0):
        self.damping = damping

    def fit(self, X, y):
        assert X.ndim == 3 and y.ndim == 3
        self.horizon_ = y.shape[1]
        return self

    def predict(self, X):
        k = np.arange(1, self.horizon_ + 1)[None, :, None]
        return X[:, -1:, :] * self.damping**k

    def score(self, X, y):
        return -float(np.mean((self.predict(X) - y) ** 2))


def test_basic_search_and_cv_results(data, seed):
    X, y = data
    search = PSOSearchCV(
        Ridge(), {"alpha": (1e-3, 1e3, "log")}, n_particles=5, n_iter=4, cv=3, random_state=seed
    ).fit(X, y)
    res = search.cv_results_
    n = len(res["params"])
    assert 1 <= n <= 20
    for key in ("iteration", "particle", "mean_test_score", "rank_test_score", "param_alpha"):
        assert len(res[key]) == n
    assert res["iteration"].dtype == np.int64 and set(res["iteration"]) <= set(range(4))
    assert set(res["particle"]) <= set(range(5))
    assert np.all(np.diff(res["iteration"]) >= 0)
    assert search.best_score_ == pytest.approx(np.max(res["mean_test_score"]))
    assert search.best_params_ == res["params"][int(np.argmax(res["mean_test_score"]))]
    assert 1e-3 <= search.best_params_["alpha"] <= 1e3
    assert search.best_estimator_.alpha == search.best_params_["alpha"]
    assert search.n_iterations_ == 4 and search.swarm_.n_iter_ == 4
    assert "mean_train_score" not in res
    np.testing.assert_allclose(search.predict(X[:3]), search.best_estimator_.predict(X[:3]))


def test_accepts_what_randomized_search_accepts(data, seed):
    X, y = data
    space = {"n_neighbors": randint(1, 20), "p": uniform(1.0, 1.0)}
    for cls, kwargs in ((PSOSearchCV, {"n_particles": 4, "n_iter": 3}), (RandomizedSearchCV, {})):
        search = cls(KNeighborsRegressor(), space, cv=3, random_state=seed, **kwargs).fit(X, y)
        assert 1 <= search.best_params_["n_neighbors"] <= 19
        assert 1.0 <= search.best_params_["p"] <= 2.0


def test_same_random_state_same_search(data, seed):
    X, y = data
    kw = dict(n_particles=4, n_iter=3, cv=KFold(3), random_state=seed)
    a = PSOSearchCV(Ridge(), {"alpha": loguniform(1e-3, 1e2)}, **kw).fit(X, y)
    b = PSOSearchCV(Ridge(), {"alpha": loguniform(1e-3, 1e2)}, **kw).fit(X, y)
    assert a.cv_results_["params"] == b.cv_results_["params"]
    np.testing.assert_array_equal(
        a.cv_results_["mean_test_score"], b.cv_results_["mean_test_score"]
    )
    c = PSOSearchCV(Ridge(), {"alpha": loguniform(1e-3, 1e2)}, **{**kw, "random_state": 1}).fit(
        X, y
    )
    assert c.cv_results_["params"] != a.cv_results_["params"]


def test_integer_duplicates_are_scored_once(data, seed):
    X, y = data
    search = PSOSearchCV(
        KNeighborsRegressor(),
        {"n_neighbors": (1, 3)},
        n_particles=8,
        n_iter=4,
        cv=3,
        random_state=seed,
    ).fit(X, y)
    values = [p["n_neighbors"] for p in search.cv_results_["params"]]
    assert sorted(values) == sorted(set(values)) and set(values) <= {1, 2, 3}
    assert len(values) <= 3  # 32 particle positions, at most 3 distinct candidates


@pytest.mark.parametrize(
    "space, kwargs, message",
    [
        ({"alpha": (2.0, 1.0)}, {}, "inverted bounds"),
        ({"alhpa": (0.1, 1.0)}, {}, "Invalid parameter 'alhpa'"),
        ({"alpha": (0.1, 1.0)}, {"n_particles": 0}, "n_particles"),
        ({"alpha": (0.1, 1.0)}, {"n_iter": 0}, "n_iter"),
        ({"alpha": (0.0, 1.0, "log")}, {}, "log-scale dimension needs low > 0"),
        ({"alpha": (0.1, 1.0)}, {"scoring": ["r2", "max_error"], "refit": False}, "set objective"),
        (
            {"alpha": (0.1, 1.0)},
            {"scoring": ["r2", "max_error"], "refit": "r2", "objective": "mae"},
            "not one of the metrics",
        ),
        ({"alpha": (0.1, 1.0)}, {"objective": "r2"}, "only meaningful with several metrics"),
    ],
)
def test_bad_spaces_fail_before_any_fit(data, space, kwargs, message):
    X, y = data
    with pytest.raises(ValueError, match=message):
        PSOSearchCV(_NeverFit(), space, **kwargs).fit(X, y)


def test_multimetric_scoring(data, seed):
    X, y = data
    scoring = {"r2": "r2", "mae": "neg_mean_absolute_error"}
    search = PSOSearchCV(
        Ridge(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=4,
        n_iter=3,
        scoring=scoring,
        refit="mae",
        cv=3,
        random_state=seed,
        return_train_score=True,
    ).fit(X, y)
    res = search.cv_results_
    for key in ("mean_test_r2", "mean_test_mae", "mean_train_r2", "mean_train_mae"):
        assert len(res[key]) == len(res["params"])
    assert search.best_score_ == pytest.approx(np.max(res["mean_test_mae"]))
    no_refit = PSOSearchCV(
        Ridge(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=4,
        n_iter=3,
        scoring=scoring,
        refit=False,
        objective="r2",
        cv=3,
        random_state=seed,
    ).fit(X, y)
    assert not hasattr(no_refit, "best_estimator_")
    assert not hasattr(no_refit, "best_params_")


def test_callable_refit(data, seed):
    X, y = data
    search = PSOSearchCV(
        Ridge(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=3,
        n_iter=2,
        cv=3,
        refit=lambda res: int(np.argmin(res["mean_test_score"])),
        random_state=seed,
    ).fit(X, y)
    assert search.best_index_ == int(np.argmin(search.cv_results_["mean_test_score"]))


@pytest.mark.filterwarnings("ignore:One or more of the test scores are non-finite")
@pytest.mark.parametrize("verbose", [0, 1])
def test_error_score_and_partial_failures(data, seed, verbose, capsys):
    X, y = data
    est = _FailAbove(threshold=1.0)
    with pytest.warns(FitFailedWarning) as record:
        search = PSOSearchCV(
            est, {"alpha": (1e-3, 1e3, "log")}, n_particles=6, n_iter=3, cv=3,
            random_state=seed, verbose=verbose,
        ).fit(X, y)
    # scored in batches to report progress (verbose=1), the failed fits are still
    # checked once per iteration: a warning per iteration with failures, as one batch
    failed_iterations = {it for it, p in zip(search.cv_results_["iteration"],
                                             search.cv_results_["params"], strict=True)
                         if p["alpha"] > 1.0}
    assert len([w for w in record if "fits failed" in str(w.message)]) == \
        len(failed_iterations)
    res = search.cv_results_
    alphas = np.array([p["alpha"] for p in res["params"]])
    assert np.all(np.isnan(res["mean_test_score"][alphas > 1.0]))
    assert np.all(np.isfinite(res["mean_test_score"][alphas <= 1.0]))
    assert search.best_params_["alpha"] <= 1.0
    with pytest.raises(ValueError, match="alpha too large"):
        PSOSearchCV(
            _FailAbove(threshold=0.0),
            {"alpha": (1e-3, 1e3, "log")},
            n_particles=3,
            n_iter=2,
            cv=3,
            error_score="raise",
            random_state=seed,
        ).fit(X, y)


@pytest.mark.parametrize("verbose", [0, 1])
def test_all_fits_failing_first_iteration_raises(data, seed, verbose, capsys):
    X, y = data
    with pytest.raises(ValueError, match="All the 9 fits failed"):
        PSOSearchCV(
            _FailAbove(threshold=0.0),
            {"alpha": (1e-3, 1e3, "log")},
            n_particles=3,
            n_iter=2,
            cv=3,
            random_state=seed,
            verbose=verbose,
        ).fit(X, y)


def test_all_fits_failing_later_iteration_warns_and_continues(data, seed):
    X, y = data
    _FailAfter.budget = 9  # the 3 particles x 3 folds of the first iteration
    search = PSOSearchCV(
        _FailAfter(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=3,
        n_iter=3,
        cv=3,
        random_state=seed,
        refit=False,
    )
    with pytest.warns(FitFailedWarning) as record:
        search.fit(X, y)
    messages = [str(w.message) for w in record]
    assert any("all fits of iteration 1 failed" in m for m in messages)
    assert any("all fits of iteration 2 failed" in m for m in messages)
    assert search.n_iterations_ == 3
    assert len(search.cv_results_["params"]) == 3  # only the first iteration's candidates
    assert set(search.cv_results_["iteration"]) == {0}
    assert np.all(np.isfinite(search.cv_results_["mean_test_score"]))


def test_splits_are_the_same_at_every_iteration(data, seed):
    X, y = data
    _RecordFolds.seen = set()
    PSOSearchCV(
        _RecordFolds(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=3,
        n_iter=4,
        cv=KFold(3, shuffle=True),
        refit=False,
        random_state=seed,
    ).fit(X, y)
    # KFold(shuffle=True) without a seed gives new folds at every split() call; the
    # search replays the first iteration's folds, so only 3 distinct training sets occur.
    assert len(_RecordFolds.seen) == 3


def test_verbose_prints_one_line_per_iteration(data, seed, capsys):
    X, y = data
    PSOSearchCV(
        Ridge(),
        {"alpha": (1e-3, 1e3, "log")},
        n_particles=3,
        n_iter=3,
        cv=2,
        verbose=1,
        random_state=seed,
    ).fit(X, y)
    out = capsys.readouterr().out
    lines = re.findall(r"\[PSOSearchCV\] iteration (\d)/3: (\d+) new candidates", out)
    assert [it for it, _ in lines] == ["1", "2", "3"]
    # each with the candidates scored, the best so far, the time taken and the time left
    assert re.search(r"iteration 1/3: .* best score so far -?[\d.]+; 3/9 candidates, "
                     r"[\d.]+ s elapsed, at most about \d+ s left", out)
    assert re.search(r"\[PSOSearchCV\] done: 9 candidates, best score -?[\d.]+, ", out)
    assert "Fitting 2 folds" not in out  # scikit-learn's per-call line left out


def test_verbose_reports_within_an_iteration_and_scores_the_same(data, seed, capsys,
                                                                 monkeypatch):
    from sktactile.utils import _progress

    monkeypatch.setattr(_progress, "LINE_EVERY_S", 0.0)  # every batch gets its line
    X, y = data
    kw = dict(n_particles=4, n_iter=2, cv=2, random_state=seed)
    quiet = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, **kw).fit(X, y)
    capsys.readouterr()
    loud = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, verbose=1, **kw).fit(X, y)
    out = capsys.readouterr().out
    within = re.findall(r"\[PSOSearchCV\] (\d)/8 candidates, iteration 1/2, best score "
                        r"(-?[\d.]+), [\d.]+ s elapsed", out)
    assert [int(n) for n, _ in within] == [1, 2, 3, 4]  # one candidate a batch (1 job)
    best = [float(b) for _, b in within]
    assert best == sorted(best)  # the best so far only rises
    for key in ("mean_test_score", "iteration", "particle"):
        assert_equal = np.testing.assert_array_equal
        assert_equal(loud.cv_results_[key], quiet.cv_results_[key])
    assert loud.verbose == 1 and loud.best_params_ == quiet.best_params_


def test_pipeline_search(data, seed):
    X, y = data
    pipe = Pipeline([("scale", StandardScaler()), ("pca", PCA()), ("ridge", Ridge())])
    space = {"pca__n_components": (1, 6), "ridge__alpha": (1e-3, 1e3, "log")}
    search = PSOSearchCV(pipe, space, n_particles=4, n_iter=3, cv=3, random_state=seed).fit(X, y)
    assert set(search.best_params_) == set(space)
    assert isinstance(search.best_params_["pca__n_components"], int)
    assert (
        search.best_estimator_.named_steps["pca"].n_components_
        == search.best_params_["pca__n_components"]
    )


def test_vector_parameters_are_assembled(seed):
    rng = np.random.RandomState(seed)
    X = rng.uniform(-1, 1, size=(60, 1))
    y = 0.5 + 2.0 * X[:, 0]
    search = PSOSearchCV(
        _VectorParam(),
        {"w[0]": (-1.0, 1.0), "w[1]": (0.0, 4.0)},
        n_particles=10,
        n_iter=30,
        cv=3,
        random_state=seed,
    ).fit(X, y)
    w = search.best_params_["w"]
    assert isinstance(w, tuple) and len(w) == 2
    assert w[0] == pytest.approx(0.5, abs=0.05) and w[1] == pytest.approx(2.0, abs=0.05)


def test_early_stop_with_patience(data, seed):
    X, y = data
    # DummyRegressor(strategy="mean") ignores `constant`: every candidate scores the same
    search = PSOSearchCV(
        DummyRegressor(),
        {"constant": (0.0, 1.0)},
        n_particles=3,
        n_iter=20,
        patience=2,
        cv=2,
        random_state=seed,
    ).fit(X, y)
    assert search.n_iterations_ == 3  # 1 improving iteration + 2 stale ones
    assert search.swarm_.stop_


def test_init_swarm_continues_a_swarm(data, seed):
    X, y = data
    space = {"alpha": (1e-3, 1e3, "log")}
    first = PSOSearchCV(Ridge(), space, n_particles=4, n_iter=2, cv=3, random_state=seed).fit(X, y)
    swarm_before = first.swarm_.positions_.copy()
    second = PSOSearchCV(
        Ridge(), space, n_particles=4, n_iter=2, cv=3, init_swarm=first.swarm_
    ).fit(X, y)
    np.testing.assert_array_equal(first.swarm_.positions_, swarm_before)  # not modified
    assert second.swarm_.n_iter_ == 4
    whole = PSOSearchCV(Ridge(), space, n_particles=4, n_iter=4, cv=3, random_state=seed).fit(X, y)
    np.testing.assert_array_equal(second.swarm_.positions_, whole.swarm_.positions_)
    with pytest.raises(ValueError, match="n_particles=5"):
        PSOSearchCV(Ridge(), space, n_particles=5, init_swarm=first.swarm_).fit(X, y)
    with pytest.raises(ValueError, match="different search space"):
        PSOSearchCV(Ridge(), {"alpha": (1.0, 2.0)}, n_particles=4, init_swarm=first.swarm_).fit(
            X, y
        )


def test_n_jobs_gives_the_sequential_result(data, seed):
    X, y = data
    kw = dict(n_particles=4, n_iter=2, cv=3, random_state=seed)
    seq = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, **kw).fit(X, y)
    par = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, n_jobs=2, **kw).fit(X, y)
    assert seq.cv_results_["params"] == par.cv_results_["params"]
    np.testing.assert_allclose(
        seq.cv_results_["mean_test_score"], par.cv_results_["mean_test_score"]
    )


def test_dask_backend_gives_the_sequential_result(data, seed):
    distributed = pytest.importorskip("dask.distributed")
    X, y = data
    kw = dict(n_particles=4, n_iter=3, cv=GroupKFold(3), random_state=seed)
    groups = np.arange(len(X)) % 6
    space = {"alpha": (1e-3, 1e3, "log")}
    seq = PSOSearchCV(Ridge(), space, **kw).fit(X, y, groups=groups)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:  # in-process
        with distributed.Client(cluster):
            with joblib.parallel_backend("dask"):
                dsk = PSOSearchCV(Ridge(), space, n_jobs=-1, **kw).fit(X, y, groups=groups)
    assert dsk.cv_results_["params"] == seq.cv_results_["params"]
    np.testing.assert_allclose(
        dsk.cv_results_["mean_test_score"], seq.cv_results_["mean_test_score"]
    )
    assert dsk.best_params_ == seq.best_params_


def test_three_d_windows_with_group_kfold(seed):
    rng = np.random.RandomState(seed)
    n_trials, per_trial = 4, 6
    # windows of a decaying signal: the best damping is the true decay 0.9
    level = rng.uniform(1, 2, size=(n_trials * per_trial, 1, 2))
    X = level * 0.9 ** np.arange(-9, 1)[None, :, None]
    y = level * 0.9 ** np.arange(1, 6)[None, :, None]
    groups = np.repeat(np.arange(n_trials), per_trial)
    search = PSOSearchCV(
        _DampedLast(),
        {"damping": (0.5, 1.5)},
        n_particles=6,
        n_iter=10,
        cv=GroupKFold(4),
        random_state=seed,
    ).fit(X, y, groups=groups)
    assert search.n_splits_ == 4
    assert search.best_params_["damping"] == pytest.approx(0.9, abs=0.01)
    assert search.predict(X[:2]).shape == (2, 5, 2)


def _pso_vs_random(seeds):
    X, y = load_diabetes(return_X_y=True)
    X, y = X[:200], y[:200]
    est = make_pipeline(StandardScaler(), SVR())
    space = {
        "svr__C": loguniform(1e-1, 1e4),
        "svr__gamma": loguniform(1e-4, 1e1),
        "svr__epsilon": loguniform(1e-2, 1e2),
    }
    cv = KFold(3, shuffle=True, random_state=0)
    pso, rnd = [], []
    for s in seeds:  # same budget: 6 particles x 5 iterations = 30 candidates
        p = PSOSearchCV(est, space, n_particles=6, n_iter=5, cv=cv, random_state=s, refit=False)
        r = RandomizedSearchCV(est, space, n_iter=30, cv=cv, random_state=s, refit=False)
        pso.append(np.max(p.fit(X, y).cv_results_["mean_test_score"]))
        rnd.append(np.max(r.fit(X, y).cv_results_["mean_test_score"]))
    return np.median(pso), np.median(rnd)


def test_at_least_as_good_as_randomized_search():
    pso, rnd = _pso_vs_random(range(5))
    assert pso >= rnd


@pytest.mark.slow
def test_dask_processes_cluster_gives_the_sequential_result(data, seed):
    distributed = pytest.importorskip("dask.distributed")
    X, y = data
    kw = dict(n_particles=3, n_iter=2, cv=3, random_state=seed)
    seq = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, **kw).fit(X, y)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:
        with distributed.Client(cluster):
            with joblib.parallel_backend("dask"):
                dsk = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, n_jobs=-1, **kw).fit(X, y)
    assert dsk.cv_results_["params"] == seq.cv_results_["params"]
    np.testing.assert_allclose(
        dsk.cv_results_["mean_test_score"], seq.cv_results_["mean_test_score"]
    )


@pytest.mark.slow
def test_at_least_as_good_as_randomized_search_many_seeds():
    pso, rnd = _pso_vs_random(range(25))
    assert pso >= rnd


def _esn_module():
    import sktactile.esn as esn
    if not hasattr(esn, "ESNRegressor"):
        pytest.skip("sktactile.esn.ESNRegressor is not written yet (the lead will unskip)")
    return esn


def test_esn_windows_group_kfold():
    esn = _esn_module()
    rng = np.random.RandomState(0)
    n_trials, per_trial, horizon = 3, 4, 5
    t = np.arange(150 + horizon) * 0.05
    phase = rng.uniform(0, 2 * np.pi, size=(n_trials * per_trial, 1, 1))
    series = np.concatenate([np.sin(t[None, :, None] + phase), np.cos(t[None, :, None] + phase)], 2)
    X, y = series[:, :150], series[:, 150:]
    groups = np.repeat(np.arange(n_trials), per_trial)
    wanted = (
        "spectral_radius",
        "leak_rate",
        "input_scaling",
        "time_constants[0]",
        "time_constants[1]",
    )
    space = {k: v for k, v in tactile_esn_space(n_time_constant_groups=2).items() if k in wanted}
    est = esn.ESNRegressor(n_reservoir=30, horizon=horizon, random_state=0)
    search = PSOSearchCV(est, space, n_particles=3, n_iter=2, cv=GroupKFold(3), random_state=0).fit(
        X, y, groups=groups
    )
    assert search.predict(X[:2]).shape == (2, horizon, 2)
    assert np.isfinite(search.best_score_)
    assert len(search.best_estimator_.time_constants) == 2


@pytest.mark.parametrize("strategy", [None, "direct", "recursive"])
def test_tactile_space_follows_the_strategy_of_its_estimator(strategy):
    """The space of a strategy names parameters of the ESN of that strategy, and the
    default space is the space of ESNRegressor's default strategy."""
    from sktactile.esn import ESNRegressor
    from sktactile.model_selection import check_search_space

    kw = {} if strategy is None else {"strategy": strategy}
    est = ESNRegressor(**kw)
    space = tactile_esn_space(n_time_constant_groups=2, **kw)
    assert set(check_search_space(space).estimator_param_names()) <= set(est.get_params())
    if strategy is None:
        assert space == tactile_esn_space(strategy=est.strategy, n_time_constant_groups=2)
    # the direct readout chooses its alpha itself; the recursive closed loop searches it
    assert ("alpha" in space) == (est.strategy == "recursive")
    assert ("n_readout_frames" in space) == (est.strategy == "direct")


# each candidate chooses its alpha on the windows of one trial, which all overlap: the
# search silences that (its scores are its own folds'); the refit on both trials purges
@pytest.mark.filterwarnings("error")
def test_default_space_search_keeps_alpha_auto():
    """PSOSearchCV(ESNRegressor(horizon=H), tactile_esn_space()) tunes the estimator as it
    is: its best estimator still chooses alpha from the data."""
    from sktactile.datasets._synthetic import make_quasi_periodic
    from sktactile.esn import ESNRegressor

    trials = make_quasi_periodic(2, 120, n_channels=2, rate=50, period=1.0, random_state=0)
    windows = np.stack([tr[s : s + 40] for tr in trials for s in range(0, 80, 8)])
    X, y = windows[:, :30], windows[:, 30:]
    groups = np.repeat([0, 1], len(windows) // 2)
    est = ESNRegressor(10, horizon=10, random_state=0)
    search = PSOSearchCV(est, tactile_esn_space(), n_particles=2, n_iter=1, cv=GroupKFold(2),
                         random_state=0).fit(X, y, groups=groups)
    best = search.best_estimator_
    assert best.strategy == "direct" and best.alpha == "auto"
    assert "alpha" not in search.best_params_ and np.isfinite(best.alpha_)
    assert "alpha_errors_" in vars(best)  # alpha_ was chosen by held-out error
    assert set(search.best_params_) == set(tactile_esn_space())


class _MeanFrameRidge(RegressorMixin, BaseEstimator):
    """Ridge on the time-averaged Mel frames (a stand-in for the audio ESN)."""

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        self.model_ = Ridge(alpha=self.alpha).fit(np.asarray(X).mean(axis=1), y)
        return self

    def predict(self, X):
        return self.model_.predict(np.asarray(X).mean(axis=1))


def _tone_clips(n_clips, rng):
    freqs = rng.uniform(300, 3000, size=n_clips)
    t = np.arange(24000) / 16000  # 1.5 s at 16 kHz
    return np.sin(2 * np.pi * freqs[:, None] * t[None, :]), freqs / 1000


def test_pipeline_searches_mel_parameters(seed):
    pytest.importorskip("librosa")
    from sktactile.model_selection import audio_esn_space
    from sktactile.preprocessing import MelSpectrogram

    rng = np.random.RandomState(seed)
    X, y = _tone_clips(12, rng)
    full = audio_esn_space(mel_prefix="mel__")
    space = {k: full[k] for k in ("mel__window_length", "mel__overlap")}
    space["reg__alpha"] = (1e-3, 1e2, "log")
    pipe = Pipeline(
        [("mel", MelSpectrogram(sample_rate=16000, n_mels=16)), ("reg", _MeanFrameRidge())]
    )
    search = PSOSearchCV(
        pipe, space, n_particles=3, n_iter=2, cv=GroupKFold(3), random_state=seed
    ).fit(X, y, groups=np.arange(12) % 3)
    assert 0.15 <= search.best_params_["mel__window_length"] <= 1.35
    assert (
        search.best_estimator_.named_steps["mel"].window_length
        == search.best_params_["mel__window_length"]
    )
    assert len(search.cv_results_["params"]) <= 6


def test_pipeline_searches_mel_and_audio_esn_together(seed):
    pytest.importorskip("librosa")
    esn = _esn_module()
    if not hasattr(esn, "AudioESNForecaster"):
        pytest.skip("sktactile.esn.AudioESNForecaster is not written yet (the lead will unskip)")
    from sktactile.model_selection import audio_esn_space
    from sktactile.preprocessing import MelSpectrogram

    rng = np.random.RandomState(seed)
    X, _ = _tone_clips(6, rng)
    y = rng.normal(size=(6, 10, 3))
    full = audio_esn_space(n_fusion_weights=0)
    space = {
        k: full[k]
        for k in ("mel__window_length", "mel__overlap", "esn__spectral_radius", "esn__leak_rate")
    }
    pipe = Pipeline(
        [
            ("mel", MelSpectrogram(sample_rate=16000)),
            ("esn", esn.AudioESNForecaster(random_state=0)),
        ]
    )
    search = PSOSearchCV(
        pipe, space, n_particles=2, n_iter=2, cv=GroupKFold(3), random_state=seed
    ).fit(X, y, groups=np.arange(6) % 3)
    assert set(search.best_params_) == set(space)


def test_search_warns_when_its_folds_hold_out_overlapping_windows():
    import warnings

    from sklearn.model_selection import GroupKFold, TimeSeriesSplit

    from sktactile.baselines import LaggedRidgeForecaster
    from sktactile.model_selection import PSOSearchCV

    rng = np.random.default_rng(0)
    series = rng.normal(size=(400, 2))
    W = np.stack([series[i : i + 30] for i in range(0, 370, 5)])  # stride 5: 5 neighbours
    X, y = W[:, :20], W[:, 20:]

    def search(cv):
        return PSOSearchCV(LaggedRidgeForecaster(lags=(1, 2), horizon=10, cv=2),
                           {"forgetting_factor": (0.5, 1.0)}, n_particles=2, n_iter=1,
                           cv=cv, random_state=0)

    with pytest.warns(UserWarning, match=r"overlap \(each shares samples with 5"):
        search(3).fit(X, y)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        search(TimeSeriesSplit(3, gap=5)).fit(X, y)  # a gap wide enough
        search(GroupKFold(2)).fit(X, y, groups=np.arange(len(X)) // 37)
        search(3).fit(rng.normal(size=X.shape), rng.normal(size=y.shape))  # no overlap


def test_no_candidate_computes_the_interval_calibration_only_the_refit(monkeypatch):
    from sklearn.model_selection import GroupKFold

    from sktactile.esn import ESNRegressor
    from sktactile.esn._direct import DirectStrategy
    from sktactile.metrics import get_scorer

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(40, 20, 2)), rng.normal(size=(40, 10, 2))
    groups = np.repeat(np.arange(4), 10)
    calls = []
    original = DirectStrategy._direct_calibration
    monkeypatch.setattr(DirectStrategy, "_direct_calibration",
                        lambda self, *a: calls.append(1) or original(self, *a))

    def search(scoring):
        return PSOSearchCV(ESNRegressor(10, horizon=10, random_state=0),
                           {"spectral_radius": (0.1, 1.0)}, n_particles=3, n_iter=2,
                           cv=GroupKFold(2), scoring=scoring, random_state=0).fit(
                               X, y, groups=groups)

    for scoring in (None, get_scorer("neg_forecast_mse")):
        calls.clear()
        best = search(scoring).best_estimator_
        assert len(calls) == 1 and best.calibration_ is not None  # the refit's
        assert best.predict_interval(X[:2]).shape == (2, 10, 2, 2)

    def interval_width(est, X_, y_):  # a scorer of the intervals: the candidates need them
        return -float(np.diff(est.predict_interval(X_), axis=-1).mean())

    calls.clear()
    search(interval_width)
    assert len(calls) == 3 * 2 * 2 + 1


def _lagged_ridge_reporting_calibration():
    from sktactile.baselines import LaggedRidgeForecaster

    class CalibrationReporter(LaggedRidgeForecaster):
        """Scores 1.0 where its fit computed the interval calibration."""

        def score(self, X, y, sample_weight=None):
            return float(self.calibration_ is not None)

    return CalibrationReporter


def test_candidates_in_worker_processes_skip_the_calibration_too():
    """With n_jobs=2 (joblib's loky processes), the candidates pickled to the workers
    carry the skipped calibration in their state, and the refit calibrates."""
    import pickle

    from sklearn.model_selection import GroupKFold

    from sktactile.baselines import LaggedRidgeForecaster
    from sktactile.utils._conformal import calibration_skipped

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(40, 20, 2)), rng.normal(size=(40, 10, 2))
    groups = np.repeat(np.arange(4), 10)
    # the mechanism: pickled within the block, the next fit (once) skips the calibration
    with calibration_skipped():
        blob = pickle.dumps(LaggedRidgeForecaster((1, 2), horizon=10))
    loaded = pickle.loads(blob)
    assert loaded.fit(X, y).calibration_ is None
    assert loaded.fit(X, y).calibration_ is not None
    assert pickle.loads(pickle.dumps(loaded)).fit(X, y).calibration_ is not None

    reporter = _lagged_ridge_reporting_calibration()
    for n_jobs in (1, 2):
        search = PSOSearchCV(reporter((1, 2), horizon=10), {"lags": [1, 2, 4]},
                             n_particles=3, n_iter=2, cv=GroupKFold(2), n_jobs=n_jobs,
                             random_state=0).fit(X, y, groups=groups)
        np.testing.assert_array_equal(search.cv_results_["mean_test_score"], 0.0)
        assert search.best_estimator_.calibration_ is not None


# ------------------------------------------------------- a list of spaces: model families


class _CountFits(RegressorMixin, BaseEstimator):
    """Ridge that counts its fits (class-level, sequential searches only)."""

    n_fits = 0

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        type(self).n_fits += 1
        self.model_ = Ridge(alpha=self.alpha).fit(X, y)
        return self

    def predict(self, X):
        return self.model_.predict(X)


def _blocks(series, n_primer, horizon):
    """Windows ``(primer, future)`` cut from a 1-channel series without overlap."""
    n = n_primer + horizon
    m = len(series) // n
    W = np.asarray(series[: m * n], dtype=float).reshape(m, n, 1)
    return W[:, :n_primer], W[:, n_primer:]


@pytest.fixture(scope="module")
def logistic_windows():
    """The logistic map, x' = 3.8 x (1 - x): its next value is a quadratic of this one,
    which NVAR's monomials learn and a linear ridge of lags cannot."""
    x = np.empty(2400)
    x[0] = 0.4
    for k in range(2399):
        x[k + 1] = 3.8 * x[k] * (1 - x[k])
    return _blocks(x, 20, 1)


@pytest.fixture(scope="module")
def two_sines_windows():
    """Two incommensurate sines: linear, with four lags needed, which the lagged ridge
    has and NVAR with at most two frames has not."""
    t = np.arange(1650)
    return _blocks(np.sin(2 * np.pi * t / 23) + 0.7 * np.sin(2 * np.pi * t / 7.3 + 1), 20, 10)


def _family_search(**kwargs):
    from sktactile.baselines import LaggedRidgeForecaster

    kw = dict(n_particles=4, n_iter=2, cv=KFold(3))
    return PSOSearchCV(Pipeline([("model", LaggedRidgeForecaster())]), **{**kw, **kwargs})


@pytest.mark.parametrize("dataset, winner, loser", [
    ("logistic_windows", "NVARForecaster", "LaggedRidgeForecaster"),
    ("two_sines_windows", "LaggedRidgeForecaster", "NVARForecaster"),
])
def test_a_list_of_family_spaces_finds_the_family_that_wins(dataset, winner, loser, request,
                                                            seed):
    from sktactile.model_selection import model_family_spaces

    X, y = request.getfixturevalue(dataset)
    spaces = model_family_spaces(horizon=y.shape[1], families=("lagged_ridge", "nvar"))
    search = _family_search(param_distributions=spaces, random_state=seed).fit(X, y)
    assert type(search.best_params_["model"]).__name__ == winner
    assert type(search.best_estimator_.named_steps["model"]).__name__ == winner
    res = search.cv_results_
    family = np.array([type(m).__name__ for m in res["param_model"]])
    best = {name: res["mean_test_score"][family == name].max() for name in (winner, loser)}
    assert best[winner] > 0.99 and best[loser] < 0.6  # a clear win, found by the search
    assert search.best_score_ == best[winner]


def test_a_list_of_spaces_gives_masked_columns_and_the_space_of_each_candidate(
        logistic_windows, seed):
    from sktactile.baselines import LaggedRidgeForecaster
    from sktactile.nvar import NVARForecaster

    X, y = logistic_windows
    ridge, nvar = LaggedRidgeForecaster(horizon=1), NVARForecaster(horizon=1)
    spaces = [{"model": [ridge]},
              {"model": [nvar], "model__delay": (1, 2), "model__strides": [1, 2, 3]}]
    search = _family_search(param_distributions=spaces, random_state=seed).fit(X, y)
    res = search.cv_results_
    n = len(res["params"])
    assert 2 <= n <= 1 + 4 * 2
    for key in ("mean_test_score", "std_test_score", "rank_test_score", "iteration",
                "particle", "space", "param_model", "param_model__delay",
                "param_model__strides"):
        assert len(res[key]) == n, key
    assert res["space"].dtype == np.int64 and set(res["space"]) == {0, 1}
    # one entry per candidate scored: the fixed space once, no candidate twice
    assert np.sum(res["space"] == 0) == 1
    assert res["iteration"][res["space"] == 0].tolist() == [0]
    assert len({repr(sorted(p.items())) for p in res["params"]}) == n
    # param columns as GridSearchCV's for a list of grids: masked where the space lacks it
    for key in ("param_model__delay", "param_model__strides"):
        assert isinstance(res[key], np.ma.MaskedArray)
        np.testing.assert_array_equal(np.ma.getmaskarray(res[key]), res["space"] == 0)
    assert not np.ma.getmaskarray(res["param_model"]).any()
    assert set(res["param_model__strides"].compressed()) <= {1, 2, 3}
    # the forecaster of each candidate, readable: the space's own object, never fitted
    for model, space in zip(res["param_model"], res["space"], strict=True):
        assert model is (ridge, nvar)[space]
    assert [repr(m) for m in res["param_model"][:2]] == [
        "LaggedRidgeForecaster(horizon=1)", "NVARForecaster(horizon=1)"]
    assert not hasattr(ridge, "n_features_in_") and not hasattr(nvar, "n_features_in_")
    fitted = search.best_estimator_.named_steps["model"]
    assert fitted is not nvar and fitted.n_features_in_ == 1
    assert fitted.delay == search.best_params_["model__delay"]
    # ranked together, the best over all spaces
    i = int(np.argmax(res["mean_test_score"]))
    assert search.best_index_ == i and res["rank_test_score"][i] == 1
    assert search.best_params_ == res["params"][i]
    assert search.swarms_[0] is None and search.swarms_[1].n_iter_ == 2
    assert not hasattr(search, "swarm_")  # several spaces: see swarms_
    np.testing.assert_allclose(search.predict(X[:3]), fitted.predict(X[:3]))


@pytest.mark.parametrize("space", [{"alpha": [0.5]}, {}, {"alpha": (0.5, 0.5)}],
                         ids=["one-choice", "empty", "equal-bounds"])
def test_a_space_without_searchable_dimension_is_evaluated_once(data, space, seed):
    X, y = data
    _CountFits.n_fits = 0
    search = PSOSearchCV(_CountFits(), space, n_particles=5, n_iter=4, cv=3,
                         random_state=seed).fit(X, y)
    assert _CountFits.n_fits == 3 + 1  # one candidate's 3 folds, then the refit
    assert search.cv_results_["params"] == [{"alpha": 0.5} if space else {}]
    assert search.n_iterations_ == 1 and search.swarm_ is None
    # beside a searched space: once, while the other swarm runs its n_iter iterations
    _CountFits.n_fits = 0
    both = PSOSearchCV(_CountFits(), [space, {"alpha": (1e-3, 1e3, "log")}], n_particles=5,
                       n_iter=4, cv=3, refit=False, random_state=seed).fit(X, y)
    res = both.cv_results_
    assert np.sum(res["space"] == 0) == 1
    assert _CountFits.n_fits == 3 * len(res["params"])
    assert both.n_iterations_ == 4 and both.swarms_[1].n_iter_ == 4


def test_a_one_element_list_is_the_search_of_its_dict(data, seed):
    X, y = data
    space = {"alpha": (1e-3, 1e3, "log"), "fit_intercept": [True, False]}
    kw = dict(n_particles=4, n_iter=3, cv=KFold(3), random_state=seed, patience=2)
    alone = PSOSearchCV(Ridge(), space, **kw).fit(X, y)
    listed = PSOSearchCV(Ridge(), [space], **kw).fit(X, y)
    assert listed.cv_results_["params"] == alone.cv_results_["params"]
    for key in ("mean_test_score", "rank_test_score", "iteration", "particle", "space"):
        np.testing.assert_array_equal(listed.cv_results_[key], alone.cv_results_[key])
    assert set(alone.cv_results_["space"]) == {0}
    assert listed.best_params_ == alone.best_params_
    assert listed.n_iterations_ == alone.n_iterations_
    np.testing.assert_array_equal(listed.swarm_.positions_, alone.swarm_.positions_)
    assert listed.swarms_[0] is listed.swarm_


def test_a_list_of_spaces_is_reproducible_and_parallel(data, seed):
    X, y = data
    # spaces 0 and 2 alike but for a fixed value: swarms with one seed each would agree
    spaces = [{"alpha": (1e-3, 1e3, "log")}, {"alpha": [1.0]},
              {"alpha": (1e-3, 1e3, "log"), "fit_intercept": [False]}]
    kw = dict(n_particles=3, n_iter=2, cv=KFold(3))
    a = PSOSearchCV(Ridge(), spaces, random_state=seed, **kw).fit(X, y)
    b = PSOSearchCV(Ridge(), spaces, random_state=seed, n_jobs=2, **kw).fit(X, y)
    assert a.cv_results_["params"] == b.cv_results_["params"]
    for key in ("mean_test_score", "iteration", "particle", "space"):
        np.testing.assert_array_equal(a.cv_results_[key], b.cv_results_[key])
    assert a.best_params_ == b.best_params_
    # one generator for the swarms, drawn in turn: not the same positions in spaces 0, 2
    first = a.cv_results_["iteration"] == 0
    alphas = {k: [p["alpha"] for p, s in zip(np.array(a.cv_results_["params"])[first],
                                             a.cv_results_["space"][first], strict=True)
                  if s == k] for k in (0, 2)}
    assert alphas[0] and alphas[2] and not set(alphas[0]) & set(alphas[2])
    c = PSOSearchCV(Ridge(), spaces, random_state=seed + 1, **kw).fit(X, y)
    assert c.cv_results_["params"] != a.cv_results_["params"]


def test_a_list_of_spaces_reports_its_progress(data, seed, capsys):
    X, y = data
    PSOSearchCV(Ridge(), [{"alpha": [1.0]}, {"alpha": (1e-3, 1e3, "log")},
                          {"alpha": (1e-3, 1e3, "log"), "fit_intercept": [True, False]}],
                n_particles=3, n_iter=2, cv=2, verbose=1, random_state=seed).fit(X, y)
    out = capsys.readouterr().out
    # 1 candidate of the fixed space, then 3 per swarm and iteration: 13 at most
    assert re.search(r"\[PSOSearchCV\] iteration 1/2: 7 new candidates, 0 already scored; "
                     r"best score so far -?[\d.]+; 7/13 candidates", out)
    assert re.search(r"\[PSOSearchCV\] iteration 2/2: \d+ new candidates, \d+ already scored;"
                     r" .* 13/13 candidates", out)
    assert re.search(r"\[PSOSearchCV\] done: 13 candidates, best score -?[\d.]+, ", out)


def test_a_list_of_swarms_continues_a_list_of_spaces(data, seed):
    X, y = data
    spaces = [{"alpha": [1.0]}, {"alpha": (1e-3, 1e3, "log")},
              {"alpha": (1e-3, 1e3, "log"), "fit_intercept": [True, False]}]
    kw = dict(n_particles=3, cv=KFold(3))
    first = PSOSearchCV(Ridge(), spaces, n_iter=1, random_state=seed, **kw).fit(X, y)
    second = PSOSearchCV(Ridge(), spaces, n_iter=2, init_swarm=first.swarms_, **kw).fit(X, y)
    whole = PSOSearchCV(Ridge(), spaces, n_iter=3, random_state=seed, **kw).fit(X, y)
    assert first.swarms_[1].n_iter_ == 1  # copied, not moved on
    for k in (1, 2):
        np.testing.assert_array_equal(second.swarms_[k].positions_, whole.swarms_[k].positions_)
    with pytest.raises(ValueError, match="init_swarm: one swarm for 3 spaces"):
        PSOSearchCV(Ridge(), spaces, init_swarm=first.swarms_[1], **kw).fit(X, y)
    with pytest.raises(ValueError, match="init_swarm: 2 swarms for 3 spaces"):
        PSOSearchCV(Ridge(), spaces, init_swarm=first.swarms_[1:], **kw).fit(X, y)
    with pytest.raises(ValueError, match=r"init_swarm\[0\]: param_distributions\[0\] has no "
                                         "searchable dimension"):
        PSOSearchCV(Ridge(), spaces, init_swarm=[first.swarms_[1]] * 3, **kw).fit(X, y)


@pytest.mark.parametrize("spaces, error, message", [
    ([], ValueError, "param_distributions is an empty list: give at least one space"),
    ([{"alpha": (0.1, 1.0)}, [("alpha", (0.1, 1.0))]], TypeError,
     r"param_distributions\[1\] must be a dict .* got list"),
    ([{"alpha": (0.1, 1.0)}, "alpha"], TypeError,
     r"param_distributions\[1\] must be a dict .* got str"),
    ([{"alpha": (0.1, 1.0)}, {"alpha": (2.0, 1.0)}], ValueError,
     r"param_distributions\[1\]: parameter 'alpha': inverted bounds"),
    ([{"alpha": (0.1, 1.0)}, {"alhpa": (0.1, 1.0)}], ValueError,
     r"Invalid parameter 'alhpa' in param_distributions\[1\] for estimator"),
    (({"alpha": (0.1, 1.0)},), ValueError, "'param_distributions' parameter of PSOSearchCV"),
])
def test_malformed_lists_of_spaces_fail_before_any_fit(data, spaces, error, message):
    X, y = data
    with pytest.raises(error, match=message):
        PSOSearchCV(_NeverFit(), spaces).fit(X, y)


def test_parameters_of_an_estimator_set_by_the_space_are_checked_before_any_fit(data):
    X, y = data
    pipe = Pipeline([("model", _NeverFit())])
    # every estimator the space may set must have the parameter: DummyRegressor has no alpha
    with pytest.raises(ValueError, match=r"Invalid parameter 'model__alpha' in "
                                         r"param_distributions\[1\]: 'alpha' is not a "
                                         r"parameter of model=DummyRegressor\(\)"):
        PSOSearchCV(pipe, [{"model": [_NeverFit(), Ridge()], "model__alpha": (0.1, 1.0)},
                           {"model": [_NeverFit(), DummyRegressor()],
                            "model__alpha": (0.1, 1.0)}]).fit(X, y)
    with pytest.raises(ValueError, match=r"'model__alpha' in param_distributions: 'alpha' is "
                                         r"not a parameter of model=0.5 \(it is not an "
                                         r"estimator\)"):
        PSOSearchCV(pipe, {"model": [0.5], "model__alpha": (0.1, 1.0)}).fit(X, y)


def test_model_family_spaces_and_the_family_spaces():
    from sktactile.baselines import LaggedRidgeForecaster
    from sktactile.esn import ESNRegressor
    from sktactile.model_selection import (
        lagged_ridge_space,
        model_family_spaces,
        nvar_space,
    )
    from sktactile.nvar import NVARForecaster

    esn, deep, ensemble, nvar, ridge = model_family_spaces(
        horizon=40, step="forecaster", n_reservoir=20, known_future=[2], random_state=3)
    members = ensemble["forecaster"][0].estimator
    assert ensemble == {"forecaster": ensemble["forecaster"]}  # nothing searched
    assert (ensemble["forecaster"][0].n_estimators, ensemble["forecaster"][0].random_state,
            members.n_reservoir, members.horizon, members.known_future) == (5, 3, 20, 40, [2])
    models = [space["forecaster"] for space in (esn, deep, nvar, ridge)]
    assert all(isinstance(m, list) and len(m) == 1 for m in models)  # a fixed value each
    assert [type(m[0]) for m in models] == [ESNRegressor, ESNRegressor, NVARForecaster,
                                            LaggedRidgeForecaster]
    assert all(m[0].horizon == 40 and m[0].known_future == [2] for m in models)
    assert models[0][0].n_reservoir == 20 and models[0][0].random_state == 3
    assert {k for k in esn if k != "forecaster"} == {
        "forecaster__" + k for k in tactile_esn_space()}
    # the deep ESN: the same units in 4 layers, a time constant each, the layers' scale
    assert (models[1][0].n_layers, models[1][0].n_reservoir) == (4, 20)
    assert {k for k in deep if k != "forecaster"} == {
        "forecaster__" + k for k in tactile_esn_space(n_time_constant_groups=4)} | {
        "forecaster__layer_scaling"}
    assert model_family_spaces(horizon=5, n_reservoir=30)[1]["model"][0].n_layers == 3
    assert nvar == {"forecaster": models[2], **nvar_space(prefix="forecaster__")}
    assert ridge == {"forecaster": models[3]} and lagged_ridge_space(prefix="x__") == {}
    kept = model_family_spaces(horizon=5, families=("lagged_ridge", "nvar"))
    assert [type(s["model"][0]).__name__ for s in kept] == ["LaggedRidgeForecaster",
                                                           "NVARForecaster"]
    assert nvar_space() == {"delay": (1, 2), "strides": (1, 16)}
    assert nvar_space(max_delay=3, max_strides=4, max_order=3) == {
        "delay": (1, 3), "strides": (1, 4), "order": (2, 3)}
    assert nvar_space(max_delay=1) == {"delay": [1]}  # NVAR's own default delay is 2
    for kwargs, message in (({"families": ("esn", "deep")}, "families must be distinct"),
                            ({"families": ("nvar", "nvar")}, "families must be distinct"),
                            ({"families": ()}, "families must be distinct"),
                            ({"step": "model__"}, "step must be the name"),
                            ({"step": ""}, "step must be the name"),
                            ({"horizon": 0}, "horizon must be an integer >= 1")):
        with pytest.raises(ValueError, match=message):
            model_family_spaces(**{"horizon": 5, **kwargs})
    with pytest.raises(ValueError, match="max_order must be an integer >= 2"):
        nvar_space(max_order=1)
