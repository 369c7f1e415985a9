"""PSOSearchCV: hyper-parameter search by particle swarm optimisation."""

import contextlib
import numbers
import warnings

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import is_classifier
from sklearn.exceptions import FitFailedWarning
from sklearn.model_selection import check_cv

from sktactile.exceptions import OverlappingWindowsWarning
from sktactile.model_selection._dimensions import check_search_space
from sktactile.model_selection._pso import (
    DEFAULT_COGNITIVE,
    DEFAULT_INERTIA,
    DEFAULT_SOCIAL,
    DEFAULT_VELOCITY_CLAMP,
    ParticleSwarm,
)
from sktactile.utils import _conformal as conformal
from sktactile.utils._persistence import VersionedStateMixin
from sktactile.utils._progress import Progress
from sktactile.utils._ridge import window_overlap
from sktactile.utils._sklearn_compat import (
    BaseSearchCV,
    HasMethods,
    Interval,
    _fit_context,
    all_fits_failed,
    checked_search_cv,
    deferred_fit_failure_check,
)

__all__ = ["PSOSearchCV"]


@contextlib.contextmanager
def _quiet(search):
    """``verbose`` 0 for the block: scikit-learn's "Fitting N folds for each of M
    candidates" line, printed at each ``evaluate_candidates`` call, left out where the
    search reports its own progress per batch."""
    verbose = search.verbose
    search.verbose = 0
    try:
        yield
    finally:
        search.verbose = verbose


class _RecordingSplitter:
    """Delegates to a splitter and remembers the splits of its first ``split`` call."""

    def __init__(self, cv):
        self.cv = cv
        self.splits = None

    def get_n_splits(self, X=None, y=None, **params):
        return self.cv.get_n_splits(X, y, **params)

    def split(self, X, y=None, **params):
        self.splits = [(np.asarray(tr), np.asarray(te)) for tr, te in self.cv.split(X, y, **params)]
        return iter(self.splits)


class _FixedSplits:
    """Replays recorded splits, so that every swarm iteration sees the same folds."""

    def __init__(self, splits):
        self.splits = splits

    def get_n_splits(self, X=None, y=None, **params):
        return len(self.splits)

    def split(self, X=None, y=None, **params):
        return iter(self.splits)


def _candidate_key(params):
    items = []
    for name in sorted(params):
        value = params[name]
        try:
            hash(value)
        except TypeError:
            value = repr(value)
        items.append((name, value))
    return tuple(items)


class PSOSearchCV(VersionedStateMixin, BaseSearchCV):
    """Search over hyper-parameters by particle swarm optimisation with cross-validation.

    A drop-in alternative to :class:`~sklearn.model_selection.RandomizedSearchCV`: the
    same ``param_distributions`` (bounded scipy.stats distributions or tuples), the same
    ``cv_results_``, ``best_params_``, ``best_estimator_``, ``refit``, multi-metric
    ``scoring``, ``error_score``, ``return_train_score`` and ``n_jobs`` semantics. Each of
    the ``n_iter`` swarm iterations evaluates the ``n_particles`` particle positions with
    one call to ``evaluate_candidates``; the swarm then moves towards the best scores.

    Parameters
    ----------
    estimator : estimator object
        The estimator (or Pipeline) to tune.
    param_distributions : dict
        Parameter name -> ``(low, high)`` (integers if both bounds are ``int``),
        ``(low, high, "log")``, frozen ``scipy.stats.uniform`` / ``loguniform`` /
        ``randint``, or a list of choices (searched in the order given, see Notes).
        Names ``"p[0]"``, ``"p[1]"``, ... are assembled into one tuple parameter ``p``.
    n_particles : int, default=10
        Swarm size; at most ``n_particles * n_iter`` candidates are evaluated.
    n_iter : int, default=10
        Number of swarm iterations (generations).
    scoring : str, callable, list, tuple or dict, default=None
        As in :class:`~sklearn.model_selection.GridSearchCV`.
    objective : str, default=None
        With several metrics, the one the swarm maximises. Defaults to ``refit`` when
        it is a metric name; required otherwise.
    n_jobs : int, default=None
        Parallel fits within an iteration (joblib; ``parallel_backend("dask")`` works).
    refit : bool, str or callable, default=True
        As in :class:`~sklearn.model_selection.GridSearchCV`.
    cv : int, cross-validation generator or iterable, default=None
        As in :class:`~sklearn.model_selection.GridSearchCV`. The folds of the first
        iteration are recorded and replayed at every later iteration, so a shuffling
        splitter without a seed still gives all particles the same folds.
    verbose : int, default=0
        ``1`` reports the progress within and across iterations: on a terminal a bar
        (:mod:`tqdm`) with the best score so far, the time taken and the time left;
        elsewhere a line at most every 10 s within an iteration and one at its end
        (candidates scored, best so far, elapsed, time left at most), then a last line.
        To report within an iteration, the candidates are scored in batches of as many
        as there are workers (``n_jobs``): the same fits and scores, and the failed
        fits still checked once per iteration; ``cv_results_`` then also holds the
        candidates of an iteration whose fits all failed (their scores NaN). ``> 1``
        also prints scikit-learn's own messages, one batch per iteration.
    pre_dispatch : int or str, default="2*n_jobs"
        As in :class:`~sklearn.model_selection.GridSearchCV`.
    random_state : int, RandomState instance or None, default=None
        Seeds the swarm (initial Latin hypercube and random coefficients).
    error_score : "raise" or float, default=np.nan
        Score of a failed fit. A particle whose score is NaN counts as the worst.
    return_train_score : bool, default=False
        Include training scores in ``cv_results_``.
    inertia, cognitive, social : float, default=0.7298, 1.49618, 1.49618
        Velocity update weights (Clerc's constriction coefficients).
    velocity_clamp : float, default=0.2
        Largest step per iteration as a fraction of each dimension's range.
    patience : int, default=None
        Stop early when the best score has not improved for ``patience`` iterations.
    init_swarm : ParticleSwarm, default=None
        Resume from a previous swarm (e.g. ``previous_search.swarm_``) instead of a new
        random one; it is copied, never modified. Its space and size must match.

    Attributes
    ----------
    cv_results_ : dict of numpy arrays
        As in ``GridSearchCV``, plus ``iteration`` and ``particle`` columns (the swarm
        iteration and the first particle that proposed each candidate).
    best_estimator_, best_score_, best_params_, best_index_, scorer_, n_splits_,
    refit_time_, multimetric_ :
        As in ``GridSearchCV``.
    swarm_ : ParticleSwarm
        The swarm after the last iteration (pass it as ``init_swarm`` to continue).
    n_iterations_ : int
        Number of iterations run (fewer than ``n_iter`` after an early stop).

    See Also
    --------
    sklearn.model_selection.RandomizedSearchCV : Random search with the same interface.
    ParticleSwarm : The ask/tell core.

    Notes
    -----
    * Integer parameters are rounded; candidates that several particles (or earlier
      iterations) propose again are scored once and appear once in ``cv_results_``.
    * Categorical parameters (lists) are encoded as one coordinate split into equal cells
      in the order given. PSO treats them as ordered, which is meaningful for ordered
      choices only.
    * When every fit of one iteration fails, scikit-learn's search machinery raises. In
      the first iteration this error is re-raised (the model is misconfigured); in a later
      iteration a :class:`~sklearn.exceptions.FitFailedWarning` is emitted, the particles
      get the worst score, and the search continues (their candidates are then absent
      from ``cv_results_``).

    Examples
    --------
    >>> from sklearn.datasets import make_regression
    >>> from sklearn.linear_model import Ridge
    >>> from sktactile.model_selection import PSOSearchCV
    >>> X, y = make_regression(n_samples=60, n_features=5, noise=5.0, random_state=0)
    >>> search = PSOSearchCV(Ridge(), {"alpha": (1e-3, 1e3, "log")}, n_particles=4,
    ...                      n_iter=3, cv=3, random_state=0).fit(X, y)
    >>> len(search.cv_results_["params"]) <= 12
    True
    >>> sorted(search.best_params_)
    ['alpha']
    """

    _parameter_constraints: dict = {
        **BaseSearchCV._parameter_constraints,
        "param_distributions": [dict],
        "n_particles": [Interval(numbers.Integral, 1, None, closed="left")],
        "n_iter": [Interval(numbers.Integral, 1, None, closed="left")],
        "objective": [str, None],
        "random_state": ["random_state"],
        "inertia": [Interval(numbers.Real, 0, 1, closed="both")],
        "cognitive": [Interval(numbers.Real, 0, 4, closed="both")],
        "social": [Interval(numbers.Real, 0, 4, closed="both")],
        "velocity_clamp": [Interval(numbers.Real, 0, 1, closed="right")],
        "patience": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "init_swarm": [HasMethods(["ask", "tell"]), None],
    }

    def __init__(
        self,
        estimator,
        param_distributions,
        *,
        n_particles=10,
        n_iter=10,
        scoring=None,
        objective=None,
        n_jobs=None,
        refit=True,
        cv=None,
        verbose=0,
        pre_dispatch="2*n_jobs",
        random_state=None,
        error_score=np.nan,
        return_train_score=False,
        inertia=DEFAULT_INERTIA,
        cognitive=DEFAULT_COGNITIVE,
        social=DEFAULT_SOCIAL,
        velocity_clamp=DEFAULT_VELOCITY_CLAMP,
        patience=None,
        init_swarm=None,
    ):
        super().__init__(
            estimator=estimator,
            scoring=scoring,
            n_jobs=n_jobs,
            refit=refit,
            cv=cv,
            verbose=verbose,
            pre_dispatch=pre_dispatch,
            error_score=error_score,
            return_train_score=return_train_score,
        )
        self.param_distributions = param_distributions
        self.n_particles = n_particles
        self.n_iter = n_iter
        self.objective = objective
        self.random_state = random_state
        self.inertia = inertia
        self.cognitive = cognitive
        self.social = social
        self.velocity_clamp = velocity_clamp
        self.patience = patience
        self.init_swarm = init_swarm

    def _objective_key(self):
        multi = not (
            self.scoring is None or isinstance(self.scoring, str) or callable(self.scoring)
        )
        if not multi:
            if self.objective not in (None, "score"):
                raise ValueError(
                    f"objective={self.objective!r} is only meaningful with several metrics in "
                    "scoring; with a single metric the objective is that metric."
                )
            return "score"
        names = list(self.scoring)  # metric names (list / tuple / set) or dict keys
        if self.objective is not None:
            if self.objective not in names:
                raise ValueError(f"objective={self.objective!r} is not one of the metrics {names}.")
            return self.objective
        if isinstance(self.refit, str):
            return self.refit
        raise ValueError(
            "With several metrics in scoring the swarm needs one to maximise: set "
            "objective='<metric name>' (or refit='<metric name>')."
        )

    def _check_space(self):
        space = check_search_space(self.param_distributions)
        valid = self.estimator.get_params(deep=True)
        for name in space.estimator_param_names():
            if name not in valid:
                raise ValueError(
                    f"Invalid parameter {name!r} in param_distributions for estimator "
                    f"{self.estimator!r}. Valid parameters are: {sorted(valid)!r}."
                )
        if self.init_swarm is not None:
            ws = self.init_swarm
            same = (
                getattr(ws, "space_", None) is not None
                and ws.space_.names == space.names
                and [repr(d) for d in ws.space_.dimensions] == [repr(d) for d in space.dimensions]
            )
            if not same:
                raise ValueError(
                    "init_swarm: the swarm was built on a different search space than "
                    "param_distributions."
                )
            if ws.n_particles != self.n_particles:
                raise ValueError(
                    f"init_swarm: the swarm has {ws.n_particles} particles, but "
                    f"n_particles={self.n_particles}."
                )
        return space

    @_fit_context(
        # PSOSearchCV.estimator is not validated yet
        prefer_skip_nested_validation=False
    )
    def fit(self, X, y=None, **params):
        """Run the swarm search, then refit the best candidate.

        Parameters
        ----------
        X : array-like of shape (n_samples, ...)
            Training data; 3-D windows are fine for estimators that take them
            (cross-validation splits along axis 0).
        y : array-like of shape (n_samples, ...), default=None
            Targets.
        **params : dict
            Passed to the estimator's ``fit``, the scorer and the splitter (e.g.
            ``groups`` for :class:`~sklearn.model_selection.GroupKFold`).

        Returns
        -------
        self : PSOSearchCV
            The fitted search (``best_params_``, ``cv_results_``, ``best_estimator_``).
        """
        # Everything that can be checked without fitting is checked first.
        self._check_space()
        self._objective_key_ = self._objective_key()
        # the splitter BaseSearchCV.fit checks (kept by scikit-learn >= 1.7 itself)
        self._checked_cv = check_cv(self.cv, y, classifier=is_classifier(self.estimator))
        self._warn_overlapping_folds(X, y, params.get("groups"))
        super().fit(X, y, **params)
        for key in ("iteration", "particle"):
            self.cv_results_[key] = np.asarray(self.cv_results_[key], dtype=np.int64)
        return self

    def _warn_overlapping_folds(self, X, y, groups):
        """Warn when the splitter holds out windows that overlap fitted ones.

        Windows cut from one recording every few frames share samples with their
        neighbours (``utils._ridge.purge_width`` finds how many, from the data); a
        splitter without ``groups`` and without a gap that wide scores each held-out
        window against fitted neighbours that share its samples.
        """
        if groups is not None or not isinstance(X, np.ndarray) or X.ndim != 3:
            return
        width = window_overlap(X, y)
        if not width or getattr(self._checked_cv, "gap", 0) >= width:
            return
        warnings.warn(
            f"The windows of X overlap (each shares samples with {width} neighbours on "
            f"either side) and the splitter {self._checked_cv!r} holds them out without "
            "groups or a gap: each held-out window is scored against fitted neighbours "
            "that share its samples, so the cross-validated scores are optimistic. Pass "
            "groups (the trial or recording of each window) with GroupKFold, or a "
            f"splitter with gap >= {width} (TimeSeriesSplit(gap=...)).",
            UserWarning, stacklevel=3)

    def _scores_forecasts_only(self):
        """Whether every scorer reads ``predict`` or ``score`` only (None, a name, or a
        scorer of ``make_scorer`` that calls ``predict``): the candidates then need no
        interval calibration."""
        scoring = self.scoring
        if scoring is None or isinstance(scoring, str):
            return True
        values = (scoring.values() if isinstance(scoring, dict)
                  else scoring if isinstance(scoring, (list, tuple, set)) else [scoring])
        return all(isinstance(v, str)
                   or getattr(v, "_response_method", None) in ("predict", ("predict",))
                   for v in values)

    def _run_search(self, evaluate_candidates):
        # the candidates are scored by their forecasts: no candidate computes the interval
        # calibration, which the refit of the best one (after this) does
        skip = self._scores_forecasts_only()
        with (conformal.calibration_skipped() if skip else contextlib.nullcontext(),
              warnings.catch_warnings()):
            # a candidate's own held-out choice on overlapping windows: its score is this
            # search's held-out error all the same (the refit says it, if it applies)
            warnings.simplefilter("ignore", OverlappingWindowsWarning)
            self._run_swarm(evaluate_candidates)

    def _score_candidates(self, evaluate_candidates, params, cv, more, objective, progress,
                          best, iteration):
        """The objective's mean test score of each candidate of one iteration.

        Without progress to report, one ``evaluate_candidates`` call (one parallel batch);
        with ``verbose=1``, batches of as many candidates as there are workers, each
        reported as it ends (scikit-learn's per-batch message is left out, and its check
        of failed fits made once on the whole iteration, as in the single call).
        """
        column = f"mean_test_{objective}"

        def scores_of(results, n):
            if column not in results:
                raise ValueError(
                    f"the search cannot find {column!r} in the results: with a callable "
                    "scoring that returns several metrics, set objective."
                )
            return np.asarray(results[column][-n:], dtype=float)

        if progress is None or self.verbose > 1:
            out = scores_of(evaluate_candidates(params, cv=cv, more_results=more),
                            len(params))
            if progress is not None:
                progress.update(len(params))
            return out
        size = max(1, effective_n_jobs(self.n_jobs))
        out, caught = [], []
        with deferred_fit_failure_check() as fits, _quiet(self):
            for start in range(0, len(params), size):
                part = params[start : start + size]
                part_more = {k: v[start : start + size] for k, v in more.items()}
                last = start + size >= len(params)
                with warnings.catch_warnings(record=True) as record:
                    warnings.filterwarnings("always", ".*test scores are non-finite",
                                            UserWarning)
                    results = evaluate_candidates(part, cv=cv, more_results=part_more)
                # scikit-learn's "non-finite test scores" warning of the results so far:
                # once per iteration, from its last batch, as from one call
                caught += [w for w in record if last or not (
                    issubclass(w.category, UserWarning)
                    and "test scores are non-finite" in str(w.message))]
                scores = scores_of(results, len(part))
                out.append(scores)
                best = max([best] + scores[np.isfinite(scores)].tolist())
                progress.update(len(part), f"iteration {iteration + 1}/{self.n_iter}, "
                                f"best {objective} {best:.6g}")
            fits.check(self.error_score)  # raises (all failed) or warns, as one call would
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return np.concatenate(out)

    def _run_swarm(self, evaluate_candidates):
        if self.init_swarm is not None:
            swarm = self.init_swarm.copy()
        else:
            swarm = ParticleSwarm(
                self.param_distributions,
                n_particles=self.n_particles,
                inertia=self.inertia,
                cognitive=self.cognitive,
                social=self.social,
                velocity_clamp=self.velocity_clamp,
                patience=self.patience,
                random_state=self.random_state,
            )
        objective = self._objective_key_
        cache = {}
        recorder = None
        n_scored = 0
        best = -np.inf
        self.n_iterations_ = 0
        progress = None
        for iteration in range(self.n_iter):
            candidates = swarm.ask()
            if progress is None and self.verbose > 0:
                progress = Progress(len(candidates) * self.n_iter, "[PSOSearchCV]",
                                    "candidates")
            keys = [_candidate_key(c) for c in candidates]
            new_params, new_keys, particles = [], [], []
            for particle, (key, params) in enumerate(zip(keys, candidates, strict=True)):
                if key not in cache and key not in new_keys:
                    new_keys.append(key)
                    new_params.append(params)
                    particles.append(particle)
            if progress is not None:  # the candidates scored before count as done
                progress.update(len(candidates) - len(new_params))
            if new_params:
                if recorder is None:
                    recorder = _RecordingSplitter(checked_search_cv(self, self._checked_cv))
                    cv = recorder
                else:
                    cv = _FixedSplits(recorder.splits)
                more = {"iteration": [iteration] * len(new_params), "particle": particles}
                try:
                    scores = self._score_candidates(evaluate_candidates, new_params, cv,
                                                    more, objective, progress, best,
                                                    iteration)
                except ValueError as exc:
                    if n_scored == 0 or not all_fits_failed(exc):
                        raise
                    warnings.warn(
                        f"PSOSearchCV: all fits of iteration {iteration} failed; these "
                        f"{len(new_params)} particles get the worst score and the search "
                        f"continues.{exc}",
                        FitFailedWarning,
                        stacklevel=2,
                    )
                    scores = np.full(len(new_params), np.nan)
                else:
                    n_scored += len(new_params)
                for key, score in zip(new_keys, scores, strict=True):
                    cache[key] = score
            scores = np.array([cache[k] for k in keys], dtype=float)
            finite = scores[np.isfinite(scores)]
            if finite.size:
                best = max(best, float(finite.max()))
            swarm.tell(-scores)
            self.n_iterations_ = iteration + 1
            if progress is not None:
                progress.line(
                    f"iteration {iteration + 1}/{self.n_iter}: {len(new_params)} new "
                    f"candidates, {len(candidates) - len(new_params)} already scored; best "
                    f"{objective} so far {best:.6g}; {progress.done}/{progress.total} "
                    f"candidates, {progress.elapsed:.1f} s elapsed"
                    + ("" if iteration + 1 == self.n_iter
                       else f", at most about {progress.left():.0f} s left")
                )
            if swarm.stop_:
                if progress is not None:
                    progress.line(
                        f"early stop: no improvement for {self.patience} iterations"
                    )
                break
        if progress is not None:
            progress.close(f"best {objective} {best:.6g}")
        self.swarm_ = swarm
