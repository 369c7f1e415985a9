"""The particle swarm core: a vectorised ask/tell swarm in the unit hypercube.

The update kernels (:func:`_velocity_update`, :func:`_move`, :func:`_initial_positions`)
are shared by :class:`ParticleSwarm` (used by ``PSOSearchCV``) and by ``PSOSampler``.
"""

import copy
import numbers

import numpy as np
from sklearn.utils import check_random_state

from sktactile.model_selection._dimensions import check_search_space

__all__ = ["ParticleSwarm"]

# Clerc & Kennedy (2002) constriction coefficients (chi = 0.7298, chi * 2.05 = 1.49618).
DEFAULT_INERTIA = 0.7298
DEFAULT_COGNITIVE = 1.49618
DEFAULT_SOCIAL = 1.49618
DEFAULT_VELOCITY_CLAMP = 0.2


def _initial_positions(rng, n_particles, n_dims):
    """Latin hypercube sample of ``n_particles`` points in ``[0, 1]^n_dims``."""
    u = rng.random_sample((n_particles, n_dims))
    perms = np.argsort(rng.random_sample((n_particles, n_dims)), axis=0)
    return (perms + u) / n_particles


def _initial_velocities(rng, positions, velocity_clamp):
    """Half the way to a uniform random point, clamped (SPSO 2011 style)."""
    target = rng.random_sample(positions.shape)
    return np.clip(0.5 * (target - positions), -velocity_clamp, velocity_clamp)


def _velocity_update(x, v, pbest, gbest, r1, r2, inertia, cognitive, social, velocity_clamp):
    """``v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)``, clamped to +-velocity_clamp."""
    v = inertia * v + cognitive * r1 * (pbest - x) + social * r2 * (gbest - x)
    np.clip(v, -velocity_clamp, velocity_clamp, out=v)
    return v


def _move(x, v):
    """Move ``x`` by ``v`` and reflect at the walls of ``[0, 1]`` (velocity reversed).

    Reflection, unlike clipping, never leaves a particle sitting on a bound. With
    ``|v| <= 1`` one reflection is enough; the final clip only removes round-off.
    """
    x = x + v
    v = v.copy()
    low = x < 0.0
    x[low] = -x[low]
    v[low] = -v[low]
    high = x > 1.0
    x[high] = 2.0 - x[high]
    v[high] = -v[high]
    np.clip(x, 0.0, 1.0, out=x)
    return x, v


def _check_coefficients(inertia, cognitive, social, velocity_clamp):
    for name, value, low, high in (
        ("inertia", inertia, 0.0, 1.0),
        ("cognitive", cognitive, 0.0, 4.0),
        ("social", social, 0.0, 4.0),
        ("velocity_clamp", velocity_clamp, 0.0, 1.0),
    ):
        if not isinstance(value, numbers.Real) or isinstance(value, bool):
            raise TypeError(f"{name} must be a real number, got {value!r}.")
        if not (low <= value <= high) or (name == "velocity_clamp" and value == 0):
            raise ValueError(
                f"{name} must be in [{low}, {high}] (velocity_clamp > 0), got {value!r}."
            )


class ParticleSwarm:
    """A global-best particle swarm with an ask/tell interface (minimisation).

    Particles fly in the unit hypercube; each dimension of the search space maps it to
    parameter values (linear, log scale, integers, categories; see
    :func:`~sktactile.model_selection.check_search_space`). :meth:`ask` returns the current
    positions as parameter dicts; :meth:`tell` takes their objective values (lower is
    better, NaN counts as worst), updates personal and global bests and moves the swarm.

    Parameters
    ----------
    param_distributions : dict
        Parameter name -> ``(low, high)``, ``(low, high, "log")``, frozen
        ``scipy.stats.uniform`` / ``loguniform`` / ``randint``, a list of choices, or a
        :class:`Real` / :class:`Integer` / :class:`Categorical`.
    n_particles : int, default=10
        Swarm size (>= 1).
    inertia, cognitive, social : float, default=0.7298, 1.49618, 1.49618
        Velocity update weights: Clerc's constriction coefficients, which make the swarm
        converge without a velocity schedule.
    velocity_clamp : float, default=0.2
        Largest step per iteration, as a fraction of each dimension's range.
    patience : int, default=None
        If given, :attr:`stop_` becomes True once the best value has not improved by more
        than ``tol`` for ``patience`` consecutive iterations.
    tol : float, default=0.0
        Improvement threshold for ``patience``.
    random_state : int, RandomState instance or None, default=None
        Seeds the initial Latin hypercube and the random coefficients.

    Attributes
    ----------
    space_ : SearchSpace
        The validated dimensions.
    positions_, velocities_ : ndarray of shape (n_particles, n_dims)
        Current unit-cube positions (those :meth:`ask` returns) and velocities.
    pbest_positions_, pbest_values_ : ndarray
        Personal bests.
    best_position_ : ndarray of shape (n_dims,) or None
    best_value_ : float
        Global best (``inf`` before the first :meth:`tell`).
    best_params_ : dict or None
        The global best decoded.
    n_iter_ : int
        Number of :meth:`tell` calls so far.
    stop_ : bool
        Early-stop flag (see ``patience``).

    Notes
    -----
    The swarm object is picklable and holds its random generator, so a search can be
    resumed (warm-started) from a saved swarm: ``pickle`` it or ``copy.deepcopy`` it and
    keep calling :meth:`ask` / :meth:`tell`.

    Examples
    --------
    >>> from sktactile.model_selection import ParticleSwarm
    >>> swarm = ParticleSwarm({"x": (-5.0, 5.0), "y": (-5.0, 5.0)}, random_state=0)
    >>> for _ in range(60):
    ...     candidates = swarm.ask()
    ...     _ = swarm.tell([(p["x"] - 1) ** 2 + (p["y"] + 2) ** 2 for p in candidates])
    >>> round(swarm.best_params_["x"], 2), round(swarm.best_params_["y"], 2)
    (1.0, -2.0)
    """

    def __init__(
        self,
        param_distributions,
        *,
        n_particles=10,
        inertia=DEFAULT_INERTIA,
        cognitive=DEFAULT_COGNITIVE,
        social=DEFAULT_SOCIAL,
        velocity_clamp=DEFAULT_VELOCITY_CLAMP,
        patience=None,
        tol=0.0,
        random_state=None,
    ):
        if not isinstance(n_particles, numbers.Integral) or isinstance(n_particles, bool):
            raise TypeError(f"n_particles must be an integer, got {n_particles!r}.")
        if n_particles < 1:
            raise ValueError(f"n_particles must be >= 1, got {n_particles!r}.")
        if patience is not None and (not isinstance(patience, numbers.Integral) or patience < 1):
            raise ValueError(f"patience must be None or an integer >= 1, got {patience!r}.")
        _check_coefficients(inertia, cognitive, social, velocity_clamp)
        self.space_ = check_search_space(param_distributions)
        self.n_particles = int(n_particles)
        self.inertia, self.cognitive, self.social = inertia, cognitive, social
        self.velocity_clamp = velocity_clamp
        self.patience, self.tol = patience, tol
        self._rng = check_random_state(random_state)
        d = self.space_.n_dims
        self.positions_ = _initial_positions(self._rng, self.n_particles, d)
        self.velocities_ = _initial_velocities(self._rng, self.positions_, velocity_clamp)
        self.pbest_positions_ = self.positions_.copy()
        self.pbest_values_ = np.full(self.n_particles, np.inf)
        self.best_position_ = None
        self.best_value_ = np.inf
        self.n_iter_ = 0
        self.stop_ = False
        self._stale = 0

    @property
    def best_params_(self):
        """The parameters of the best position so far (dict; ``None`` before a tell)."""
        if self.best_position_ is None:
            return None
        return self.space_.decode(self.best_position_[None, :])[0]

    def ask(self):
        """Return the current positions as a list of ``n_particles`` parameter dicts."""
        return self.space_.decode(self.positions_)

    def tell(self, values):
        """Report the objective values of the last :meth:`ask` and move the swarm.

        Parameters
        ----------
        values : array-like of shape (n_particles,)
            Objective values, lower is better; NaN means failed (worst).

        Returns
        -------
        self : ParticleSwarm
            The swarm, moved one iteration.
        """
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.shape[0] != self.n_particles:
            raise ValueError(
                f"tell expects {self.n_particles} values (one per particle), got {values.shape[0]}."
            )
        values = np.where(np.isnan(values), np.inf, values)
        improved = values < self.pbest_values_
        self.pbest_values_[improved] = values[improved]
        self.pbest_positions_[improved] = self.positions_[improved]
        i = int(np.argmin(self.pbest_values_))
        previous = self.best_value_
        if self.pbest_values_[i] < self.best_value_ or self.best_position_ is None:
            if np.isfinite(self.pbest_values_[i]):
                self.best_value_ = float(self.pbest_values_[i])
                self.best_position_ = self.pbest_positions_[i].copy()
        gained = previous - self.best_value_ if np.isfinite(previous) else np.inf
        self._stale = 0 if gained > self.tol else self._stale + 1
        if self.patience is not None and self._stale >= self.patience:
            self.stop_ = True
        self.n_iter_ += 1
        gbest = self.best_position_ if self.best_position_ is not None else self.positions_
        shape = self.positions_.shape
        r1 = self._rng.random_sample(shape)
        r2 = self._rng.random_sample(shape)
        self.velocities_ = _velocity_update(
            self.positions_,
            self.velocities_,
            self.pbest_positions_,
            gbest,
            r1,
            r2,
            self.inertia,
            self.cognitive,
            self.social,
            self.velocity_clamp,
        )
        self.positions_, self.velocities_ = _move(self.positions_, self.velocities_)
        return self

    def copy(self):
        """A deep copy (to resume a search without touching the original)."""
        return copy.deepcopy(self)
