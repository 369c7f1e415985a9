"""PSOSearchCV: hyper-parameter search by particle swarm optimisation."""

import contextlib
import copy
import numbers
import warnings

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import is_classifier
from sklearn.exceptions import FitFailedWarning
from sklearn.model_selection import check_cv
from sklearn.utils import check_random_state

from sktactile.exceptions import OverlappingWindowsWarning
from sktactile.model_selection._dimensions import Categorical, check_search_spaces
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


def _estimator_valued_head(name, names):
    """The longest other name of the space of which ``name`` is a parameter (``"model"``
    for ``"model__order"`` where the space also sets ``"model"``), or None."""
    parts = name.split("__")
    for i in range(len(parts) - 1, 0, -1):
        head = "__".join(parts[:i])
        if head in names:
            return head
    return None


def _check_param_names(space, estimator, where):
    """Every name of ``space`` is a parameter of ``estimator``, or of every estimator
    that the space sets in its place (``"model__order"`` beside ``"model": [NVAR()]``)."""
    valid = estimator.get_params(deep=True)
    names = space.estimator_param_names()
    for name in names:
        head = _estimator_valued_head(name, names)
        if head is None:
            if name not in valid:
                raise ValueError(
                    f"Invalid parameter {name!r} in {where} for estimator {estimator!r}. "
                    f"Valid parameters are: {sorted(valid)!r}."
                )
            continue
        rest = name[len(head) + 2 :]
        dim = space.dimensions[space.names.index(head)] if head in space.names else None
        if not isinstance(dim, Categorical):
            raise ValueError(
                f"Invalid parameter {name!r} in {where}: {head!r} is searched over {dim!r}, "
                f"not over a list of estimators, so it has no parameter {rest!r}."
            )
        for choice in dim.choices:
            sub = choice.get_params(deep=True) if hasattr(choice, "get_params") else None
            if sub is None or rest not in sub:
                detail = ("it is not an estimator" if sub is None
                          else f"its parameters are: {sorted(sub)!r}")
                raise ValueError(
                    f"Invalid parameter {name!r} in {where}: {rest!r} is not a parameter of "
                    f"{head}={choice!r} ({detail})."
                )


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
    same ``param_distributions`` (bounded scipy.stats distributions or tuples, one dict or
    a list of dicts), the same ``cv_results_``, ``best_params_``, ``best_estimator_``,
    ``refit``, multi-metric ``scoring``, ``error_score``, ``return_train_score`` and
    ``n_jobs`` semantics. Each of the ``n_iter`` swarm iterations evaluates the
    ``n_particles`` particle positions with one call to ``evaluate_candidates``; the
    swarm then moves towards the best scores. A list of spaces gets one swarm per space
    (see Notes): with an estimator-valued parameter (a Pipeline step) set in each space,
    the search chooses between model families (:func:`model_family_spaces`).

    Read more in the :ref:`User Guide <model_selection>`.

    Parameters
    ----------
    estimator : estimator object
        The estimator (or Pipeline) to tune.
    param_distributions : dict or list of dict
        A space: parameter name -> ``(low, high)`` (integers if both bounds are
        ``int``), ``(low, high, "log")``, frozen ``scipy.stats.uniform`` /
        ``loguniform`` / ``randint``, or a list of choices (searched in the order given,
        see Notes); a list of one value fixes it (an estimator object too, cloned for
        every candidate). Names ``"p[0]"``, ``"p[1]"``, ... are assembled into one tuple
        parameter ``p``. A list of such dicts searches each space with its own swarm
        (see Notes); an empty dict is the estimator as it is.
    n_particles : int, default=10
        Swarm size (of each space's swarm); at most ``n_particles * n_iter`` candidates
        are evaluated per space.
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
        Seeds the swarm (initial Latin hypercube and random coefficients); with several
        spaces, their swarms draw from one generator, in the order of the list.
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
    init_swarm : ParticleSwarm or list, default=None
        Resume from a previous swarm (e.g. ``previous_search.swarm_``) instead of a new
        random one; it is copied, never modified. Its space and size must match. With a
        list of spaces, a list of one swarm or None (a new swarm; always None for a space
        without a searchable dimension) per space, e.g. ``previous_search.swarms_``.

    Attributes
    ----------
    cv_results_ : dict of numpy arrays
        As in ``GridSearchCV`` (with a list of spaces, a ``param_<name>`` column is
        masked where a candidate's space lacks ``name``), plus ``iteration``,
        ``particle`` and ``space`` columns: the swarm iteration, the first particle that
        proposed each candidate and the index of its space in ``param_distributions``
        (0 for a dict).
    best_estimator_, best_score_, best_params_, best_index_, scorer_, n_splits_,
    refit_time_, multimetric_ :
        As in ``GridSearchCV``.
    swarms_ : list of ParticleSwarm or None
        Each space's swarm after its last iteration; None for a space without a
        searchable dimension (pass the list as ``init_swarm`` to continue).
    swarm_ : ParticleSwarm or None
        With one space (a dict, or a list of one dict): ``swarms_[0]``. Not set with
        several spaces.
    n_iterations_ : int
        Number of iterations run (fewer than ``n_iter`` once every swarm has stopped
        early; 1 when no space has a searchable dimension).

    See Also
    --------
    sklearn.model_selection.RandomizedSearchCV : Random search with the same interface.
    ParticleSwarm : The ask/tell core.
    model_family_spaces : The spaces of the ESN, NVAR and the lagged ridge, as a list.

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
    * **A list of spaces** (the budget rule): each space with a searchable dimension gets
      its own swarm of ``n_particles``, for up to ``n_iter`` iterations (its own
      ``patience``); a space whose every parameter is fixed (lists of one value, or an
      empty dict) is one candidate, evaluated once, in the first iteration. At most
      ``n_particles * n_iter`` candidates per searchable space, plus one per fixed space.
      The swarms run side by side: iteration ``t`` asks every swarm still running and
      scores all their new candidates in one batch (one ``evaluate_candidates`` call, so
      ``n_jobs`` workers share the spaces), then tells each swarm its own scores. The
      results are concatenated in ``cv_results_`` and ranked together; ``best_params_``
      is the best over all spaces. A candidate that two spaces propose is scored once
      (its ``space`` is the first that proposed it). A one-element list gives the search
      of its dict.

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
        "param_distributions": [dict, list],
        "n_particles": [Interval(numbers.Integral, 1, None, closed="left")],
        "n_iter": [Interval(numbers.Integral, 1, None, closed="left")],
        "objective": [str, None],
        "random_state": ["random_state"],
        "inertia": [Interval(numbers.Real, 0, 1, closed="both")],
        "cognitive": [Interval(numbers.Real, 0, 4, closed="both")],
        "social": [Interval(numbers.Real, 0, 4, closed="both")],
        "velocity_clamp": [Interval(numbers.Real, 0, 1, closed="right")],
        "patience": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "init_swarm": [HasMethods(["ask", "tell"]), list, None],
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

    def _check_spaces(self):
        """The checked spaces, and the swarm given to resume for each (None: a new one)."""
        spaces = check_search_spaces(self.param_distributions)
        listed = isinstance(self.param_distributions, list)
        for k, space in enumerate(spaces):
            where = f"param_distributions[{k}]" if listed else "param_distributions"
            _check_param_names(space, self.estimator, where)
        return spaces, self._check_init_swarm(spaces, listed)

    def _check_init_swarm(self, spaces, listed):
        given = self.init_swarm
        if given is None:
            return [None] * len(spaces)
        single = not isinstance(given, list)
        if single:
            if len(spaces) != 1:
                raise ValueError(
                    f"init_swarm: one swarm for {len(spaces)} spaces; pass a list of one swarm "
                    "(or None) per space, e.g. the swarms_ of the previous search."
                )
            given = [given]
        elif len(given) != len(spaces):
            raise ValueError(
                f"init_swarm: {len(given)} swarms for {len(spaces)} spaces; pass one swarm "
                "(or None) per space, e.g. the swarms_ of the previous search."
            )
        for k, (ws, space) in enumerate(zip(given, spaces, strict=True)):
            if ws is None:
                continue
            name = "init_swarm" if single else f"init_swarm[{k}]"
            where = f"param_distributions[{k}]" if listed else "param_distributions"
            if not (hasattr(ws, "ask") and hasattr(ws, "tell")):
                raise TypeError(f"{name} must be a ParticleSwarm or None, got {ws!r}.")
            if space.n_searchable == 0:
                raise ValueError(
                    f"{name}: {where} has no searchable dimension (it is evaluated once, "
                    "without a swarm): give None for it."
                )
            same = (
                getattr(ws, "space_", None) is not None
                and ws.space_.names == space.names
                and [repr(d) for d in ws.space_.dimensions] == [repr(d) for d in space.dimensions]
            )
            if not same:
                raise ValueError(
                    f"{name}: the swarm was built on a different search space than {where}."
                )
            if ws.n_particles != self.n_particles:
                raise ValueError(
                    f"{name}: the swarm has {ws.n_particles} particles, but "
                    f"n_particles={self.n_particles}."
                )
        return given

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
        self._spaces, self._resumed = self._check_spaces()
        self._objective_key_ = self._objective_key()
        # the splitter BaseSearchCV.fit checks (kept by scikit-learn >= 1.7 itself)
        self._checked_cv = check_cv(self.cv, y, classifier=is_classifier(self.estimator))
        self._warn_overlapping_folds(X, y, params.get("groups"))
        self.__dict__.pop("swarm_", None)  # set again with one space only
        super().fit(X, y, **params)
        for key in ("iteration", "particle", "space"):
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

    def _new_swarms(self):
        """One swarm per space with a searchable dimension (None for the others): the
        resumed ones copied (at once, so that swarms sharing a generator still share
        one), the new ones drawing from one generator in the order of the spaces."""
        resumed = copy.deepcopy(self._resumed)
        rng = check_random_state(self.random_state)
        items = (self.param_distributions if isinstance(self.param_distributions, list)
                 else [self.param_distributions])
        swarms = []
        for item, space, swarm in zip(items, self._spaces, resumed, strict=True):
            if space.n_searchable == 0:
                swarm = None
            elif swarm is None:
                swarm = ParticleSwarm(
                    item,
                    n_particles=self.n_particles,
                    inertia=self.inertia,
                    cognitive=self.cognitive,
                    social=self.social,
                    velocity_clamp=self.velocity_clamp,
                    patience=self.patience,
                    random_state=rng,
                )
            swarms.append(swarm)
        return swarms

    def _run_swarm(self, evaluate_candidates):
        spaces = self._spaces
        swarms = self._new_swarms()
        running = [swarm is not None for swarm in swarms]
        objective = self._objective_key_
        cache = {}
        recorder = None
        n_scored = 0
        best = -np.inf
        self.n_iterations_ = 0
        progress = None
        if self.verbose > 0:
            total = sum(1 if swarm is None else self.n_particles * self.n_iter
                        for swarm in swarms)
            progress = Progress(total, "[PSOSearchCV]", "candidates")
        for iteration in range(self.n_iter):
            # (space, its candidates): every swarm still running, and in the first
            # iteration the one candidate of each space without a searchable dimension
            asked = [(k, swarm.ask() if swarm is not None else [spaces[k].fixed_params()])
                     for k, swarm in enumerate(swarms)
                     if running[k] or (swarm is None and iteration == 0)]
            keys = [[_candidate_key(c) for c in candidates] for _, candidates in asked]
            new_params, new_keys, particles, origins = [], [], [], []
            seen = set()
            for (k, candidates), space_keys in zip(asked, keys, strict=True):
                for particle, (key, params) in enumerate(zip(space_keys, candidates,
                                                             strict=True)):
                    if key not in cache and key not in seen:
                        seen.add(key)
                        new_keys.append(key)
                        new_params.append(params)
                        particles.append(particle)
                        origins.append(k)
            n_asked = sum(len(candidates) for _, candidates in asked)
            if progress is not None:  # the candidates scored before count as done
                progress.update(n_asked - len(new_params))
            if new_params:
                if recorder is None:
                    recorder = _RecordingSplitter(checked_search_cv(self, self._checked_cv))
                    cv = recorder
                else:
                    cv = _FixedSplits(recorder.splits)
                more = {"iteration": [iteration] * len(new_params), "particle": particles,
                        "space": origins}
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
            stopped = []
            for (k, _), space_keys in zip(asked, keys, strict=True):
                scores = np.array([cache[key] for key in space_keys], dtype=float)
                finite = scores[np.isfinite(scores)]
                if finite.size:
                    best = max(best, float(finite.max()))
                if swarms[k] is not None:
                    swarms[k].tell(-scores)
                    if swarms[k].stop_:
                        running[k] = False
                        stopped.append(k)
            self.n_iterations_ = iteration + 1
            last = iteration + 1 == self.n_iter or not any(running)
            if progress is not None:
                progress.line(
                    f"iteration {iteration + 1}/{self.n_iter}: {len(new_params)} new "
                    f"candidates, {n_asked - len(new_params)} already scored; best "
                    f"{objective} so far {best:.6g}; {progress.done}/{progress.total} "
                    f"candidates, {progress.elapsed:.1f} s elapsed"
                    + ("" if last else f", at most about {progress.left():.0f} s left")
                )
                for k in stopped:
                    of = "" if len(swarms) == 1 else f" of space {k}"
                    progress.line(
                        f"early stop{of}: no improvement for {self.patience} iterations"
                    )
            if not any(running):
                break
        if progress is not None:
            progress.close(f"best {objective} {best:.6g}")
        self.swarms_ = swarms
        if len(swarms) == 1:
            self.swarm_ = swarms[0]
