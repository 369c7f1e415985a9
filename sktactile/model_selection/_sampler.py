"""PSOSampler: particle swarm optimisation as an optuna sampler.

This module imports optuna; ``sktactile.model_selection`` imports it only when the name
``PSOSampler`` is first accessed.

Design: the swarm lives in the study's storage
-----------------------------------------------
Trial number ``t`` belongs to particle ``t % n_particles`` (generation
``t // n_particles``). Its position and velocity (unit-cube coordinates, one pair per
parameter) are written to the trial's system attributes. To sample trial ``t`` the
sampler reads trial ``t - n_particles`` (the particle's previous position and velocity),
the particle's personal best and the study's global best among completed trials, and
applies one PSO step (the same kernels as :class:`ParticleSwarm`). Random coefficients
derive from ``(seed, trial number)``. Nothing lives in the sampler object, so any number
of processes or machines sharing an RDB or journal storage run one swarm together
(asynchronous PSO: each particle moves as soon as its previous position is known), and
a sequential study with a fixed seed is reproducible.
"""

import secrets
import zlib

import numpy as np

from sktactile.utils import import_optional_dependency

optuna = import_optional_dependency("optuna", purpose="PSOSampler")

from optuna.distributions import (  # noqa: E402
    CategoricalDistribution,
    FloatDistribution,
    IntDistribution,
)
from optuna.samplers import BaseSampler  # noqa: E402
from optuna.search_space import IntersectionSearchSpace  # noqa: E402
from optuna.study import StudyDirection  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from sktactile.model_selection._dimensions import Categorical, Integer, Real  # noqa: E402
from sktactile.model_selection._pso import (  # noqa: E402
    DEFAULT_COGNITIVE,
    DEFAULT_INERTIA,
    DEFAULT_SOCIAL,
    DEFAULT_VELOCITY_CLAMP,
    _check_coefficients,
    _move,
    _velocity_update,
)

__all__ = ["PSOSampler"]

_ATTR = "sktactile_pso:"  # + param name: [x, v] of an independently sampled parameter
_ATTR_RELATIVE = "sktactile_pso"  # {param name: [x, v]} of the relative parameters


def _name_hash(name):
    return zlib.crc32(name.encode("utf-8"))


def _dimension(distribution):
    if isinstance(distribution, FloatDistribution):
        return Real(
            distribution.low, distribution.high, log=distribution.log, step=distribution.step
        )
    if isinstance(distribution, IntDistribution):
        return Integer(
            distribution.low, distribution.high, log=distribution.log, step=distribution.step
        )
    if isinstance(distribution, CategoricalDistribution):
        return Categorical(distribution.choices)
    raise TypeError(f"PSOSampler cannot sample {distribution!r}.")


def _check_single_objective(study):
    if len(study.directions) > 1:
        raise ValueError(
            "PSOSampler supports single-objective studies only; this study has "
            f"{len(study.directions)} objectives."
        )


def _to_python(distribution, dim, u):
    if isinstance(distribution, CategoricalDistribution):
        return distribution.choices[int(dim.index(u))]
    value = dim.decode(u)
    if isinstance(distribution, IntDistribution):
        return int(value)
    return float(value)


class PSOSampler(BaseSampler):
    """Particle swarm optimisation sampler for optuna, with its swarm in the storage.

    Relative sampling moves all parameters of the intersection search space together;
    parameters outside it (conditional ones) are sampled independently with the same
    swarm step on their own coordinate, against the bests of the trials that have them.
    Floats (linear, log, stepped), integers (linear, log, stepped) and categoricals (one
    coordinate split into cells, searched in the order of the choices) are supported.
    Single-objective studies only.

    Parameters
    ----------
    n_particles : int, default=10
        Swarm size: trial ``t`` is particle ``t % n_particles``.
    inertia, cognitive, social : float, default=0.7298, 1.49618, 1.49618
        Velocity update weights (Clerc's constriction coefficients).
    velocity_clamp : float, default=0.2
        Largest step per trial as a fraction of each parameter's range.
    seed : int, default=None
        Seeds the initial Latin hypercube and the random coefficients. Processes sharing a
        study should use the same seed. ``None`` draws one.

    Notes
    -----
    The first ``n_particles`` trials form a Latin hypercube (stratified per parameter).
    Trial ``t`` then takes one PSO step from trial ``t - n_particles``. Positions and
    velocities are stored as system attributes of each trial (``sktactile_pso``: a dict
    for the relative parameters, ``sktactile_pso:<param>`` for independent ones),
    so the swarm survives restarts and is shared by all workers of an RDB or journal
    storage. Random numbers come from generators seeded by ``(seed, trial number)``, so
    threads (``n_jobs > 1``) never share a stream and ``reseed_rng`` is a no-op.

    Examples
    --------
    >>> import optuna
    >>> from sktactile.model_selection import PSOSampler
    >>> optuna.logging.set_verbosity(optuna.logging.WARNING)
    >>> study = optuna.create_study(sampler=PSOSampler(n_particles=8, seed=0))
    >>> study.optimize(lambda t: (t.suggest_float("x", -5, 5) - 1) ** 2, n_trials=80)
    >>> abs(study.best_params["x"] - 1) < 0.05
    True
    """

    def __init__(
        self,
        n_particles=10,
        *,
        inertia=DEFAULT_INERTIA,
        cognitive=DEFAULT_COGNITIVE,
        social=DEFAULT_SOCIAL,
        velocity_clamp=DEFAULT_VELOCITY_CLAMP,
        seed=None,
    ):
        if not isinstance(n_particles, (int, np.integer)) or isinstance(n_particles, bool):
            raise TypeError(f"n_particles must be an integer, got {n_particles!r}.")
        if n_particles < 1:
            raise ValueError(f"n_particles must be >= 1, got {n_particles!r}.")
        _check_coefficients(inertia, cognitive, social, velocity_clamp)
        if seed is not None and not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2**32):
            raise ValueError(f"seed must be None or an integer in [0, 2**32), got {seed!r}.")
        self.n_particles = int(n_particles)
        self.inertia, self.cognitive, self.social = inertia, cognitive, social
        self.velocity_clamp = velocity_clamp
        self._seed = int(seed) if seed is not None else secrets.randbits(32)
        self._search_space = IntersectionSearchSpace(include_pruned=True)
        self._dims = {}

    def reseed_rng(self):
        """Do nothing: every trial draws from its own generator seeded by ``(seed, number)``.

        optuna calls this in each thread when ``n_jobs > 1`` so that threads do not share
        one random stream; this sampler has no shared stream, and keeping the seed keeps
        the first generation's Latin hypercube intact across threads and processes.
        """

    def _dim(self, distribution):
        dim = self._dims.get(distribution)
        if dim is None:
            dim = self._dims[distribution] = _dimension(distribution)
        return dim

    def infer_relative_search_space(self, study, trial):
        """The parameters the swarm samples jointly: those with more than one value.

        Parameters
        ----------
        study : optuna.study.Study
            The study (single objective).
        trial : optuna.trial.FrozenTrial
            The trial being sampled (unused: the space is the study's).

        Returns
        -------
        search_space : dict of str to optuna.distributions.BaseDistribution
            The intersection search space of the study's finished trials.
        """
        _check_single_objective(study)
        space = self._search_space.calculate(study)
        return {name: d for name, d in space.items() if not d.single()}

    def sample_relative(self, study, trial, search_space):
        """Place the trial at its particle's next position.

        Parameters
        ----------
        study : optuna.study.Study
            The study (single objective).
        trial : optuna.trial.FrozenTrial
            The trial being sampled; its number picks the particle.
        search_space : dict of str to optuna.distributions.BaseDistribution
            From :meth:`infer_relative_search_space`.

        Returns
        -------
        params : dict
            Parameter name -> value (Python scalars).
        """
        _check_single_objective(study)
        if not search_space:
            return {}
        names = sorted(search_space)
        u = self._step(study, trial, names, [search_space[n] for n in names], salt=0)
        return {
            name: _to_python(search_space[name], self._dim(search_space[name]), u[j])
            for j, name in enumerate(names)
        }

    def sample_independent(self, study, trial, param_name, param_distribution):
        """Sample a parameter outside the relative space (e.g. one seen for the first time).

        Parameters
        ----------
        study : optuna.study.Study
            The study (single objective).
        trial : optuna.trial.FrozenTrial
            The trial being sampled.
        param_name : str
            Name of the parameter.
        param_distribution : optuna.distributions.BaseDistribution
            Its distribution.

        Returns
        -------
        value : float, int or object
            The value: the single value of a fixed distribution, else a swarm coordinate of
            its own.
        """
        _check_single_objective(study)
        if param_distribution.single():
            if isinstance(param_distribution, CategoricalDistribution):
                return param_distribution.choices[0]
            value = param_distribution.low
            return int(value) if isinstance(param_distribution, IntDistribution) else float(value)
        u = self._step(
            study, trial, [param_name], [param_distribution], salt=_name_hash(param_name) or 1
        )
        return _to_python(param_distribution, self._dim(param_distribution), u[0])

    # -- the swarm step ---------------------------------------------------------------
    def _initial(self, name, particle):
        """Latin hypercube position (stratified per parameter) and velocity."""
        n = self.n_particles
        rng = np.random.RandomState([self._seed, _name_hash(name)])
        perm = rng.permutation(n)
        u = rng.random_sample(n)
        target = rng.random_sample(n)
        x = (perm[particle] + u[particle]) / n
        v = np.clip(0.5 * (target[particle] - x), -self.velocity_clamp, self.velocity_clamp)
        return x, v

    def _state(self, trial, names, distributions, with_velocity):
        """Unit position (and velocity) of a trial on these parameters, or None."""
        x = np.empty(len(names))
        v = np.zeros(len(names)) if with_velocity else None
        attrs = trial.system_attrs
        for j, (name, dist) in enumerate(zip(names, distributions, strict=True)):
            if trial.distributions.get(name) != dist:
                return None
            stored = attrs.get(_ATTR_RELATIVE, {}).get(name) or attrs.get(_ATTR + name)
            if stored is not None:
                x[j] = stored[0]
                if with_velocity:
                    v[j] = stored[1]
            else:  # sampled by another sampler, enqueued or added by hand
                try:
                    x[j] = self._dim(dist).encode(trial.params[name])
                except ValueError:
                    return None
        return x, v

    def _step(self, study, trial, names, distributions, salt):
        n = self.n_particles
        t = trial.number
        particle = t % n
        sign = 1.0 if study.direction == StudyDirection.MINIMIZE else -1.0
        trials = study.get_trials(deepcopy=False)

        previous = None
        if t >= n:
            k = t - n
            prev_trial = trials[k] if k < len(trials) and trials[k].number == k else None
            if prev_trial is None:
                prev_trial = next((tr for tr in trials if tr.number == k), None)
            if prev_trial is not None:
                previous = self._state(prev_trial, names, distributions, with_velocity=True)

        if previous is None:
            # First generation, or the previous trial of this particle did not use
            # these parameters: start from the particle's Latin hypercube position.
            init = [self._initial(name, particle) for name in names]
            x = np.array([a for a, _ in init])
            v = np.array([b for _, b in init])
            if t < n:
                self._store(study, trial, names, x, v, relative=salt == 0)
                return x
        else:
            x, v = previous

        done = [tr for tr in trials if tr.state == TrialState.COMPLETE and tr.number != t]
        gbest_x = pbest_x = x
        if done:
            values = sign * np.array([tr.value for tr in done], dtype=float)
            numbers = np.array([tr.number for tr in done])
            gbest_x = self._best_position(done, values, names, distributions, x)
            mine = np.flatnonzero(numbers % n == particle)
            if mine.size:
                pbest_x = self._best_position(
                    [done[i] for i in mine], values[mine], names, distributions, x
                )

        rng = np.random.RandomState([self._seed, t, salt])
        r = rng.random_sample((2, len(names)))
        v = _velocity_update(
            x,
            v,
            pbest_x,
            gbest_x,
            r[0],
            r[1],
            self.inertia,
            self.cognitive,
            self.social,
            self.velocity_clamp,
        )
        x, v = _move(x, v)
        self._store(study, trial, names, x, v, relative=salt == 0)
        return x

    def _best_position(self, trials, values, names, distributions, default):
        """Position of the best trial whose distributions match (``default`` if none)."""
        for i in np.argsort(values, kind="stable"):
            state = self._state(trials[i], names, distributions, with_velocity=False)
            if state is not None:
                return state[0]
        return default

    @staticmethod
    def _store(study, trial, names, x, v, relative):
        """One system attribute per trial for the relative parameters (one write)."""
        state = {name: [float(x[j]), float(v[j])] for j, name in enumerate(names)}
        if relative:
            study._storage.set_trial_system_attr(trial._trial_id, _ATTR_RELATIVE, state)
        else:
            for name, value in state.items():
                study._storage.set_trial_system_attr(trial._trial_id, _ATTR + name, value)
