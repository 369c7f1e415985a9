"""Next-generation reservoir computing: a nonlinear vector autoregression (NVAR) forecaster.

The NG-RC of Gauthier et al. (Nature Communications 12, 5564, 2021; reservoirpy's
``NVAR(delay, order, strides)``): no random reservoir, but a feature vector made of the
constant, the last ``delay`` frames taken every ``strides`` steps (the linear part) and
the unique monomials of order 2 to ``order`` of those values (the nonlinear part), read
out by ridge regression. :class:`NVARForecaster` is that feature map over the library's
multi-step ridge readout of the lagged ridge
(:class:`~sktactile.baselines.LaggedRidgeForecaster`, which it extends): one readout to
every step of the ``horizon`` at once (a direct forecast), the ridge strength chosen by
held-out error over blocks or groups (purged blocks of overlapping windows), interval
calibration, ``partial_fit``.
"""

import functools
import itertools
from numbers import Integral

import numpy as np

from sktactile.baselines import LaggedRidgeForecaster
from sktactile.esn._direct import plan_features
from sktactile.utils._sklearn_compat import Interval

__all__ = ["NVARForecaster", "nvar_features"]


@functools.cache
def _monomials(n_linear, order):
    """Column index tuples of the unique monomials of order 2 .. ``order`` of
    ``n_linear`` values, one (n_monomials, degree) array per degree."""
    return tuple(np.array(list(itertools.combinations_with_replacement(range(n_linear), d)),
                          dtype=np.intp).reshape(-1, d)
                 for d in range(2, order + 1))


def nvar_features(linear, order):
    """The constant, ``linear`` (n, d) and its unique monomials of order 2 .. ``order``.

    Parameters
    ----------
    linear : ndarray of shape (n_rows, n_linear)
        The linear part (the delayed frames, side by side).
    order : int
        Highest order of the monomials (1: the linear part only).

    Returns
    -------
    features : ndarray of shape (n_rows, 1 + n_linear + n_monomials)
        ``[1, linear, degree-2 monomials (combinations with replacement, in
        lexicographic order), degree-3 ones, ...]``.
    """
    parts = [np.ones((linear.shape[0], 1)), linear]
    for combos in _monomials(linear.shape[1], order):
        parts.append(np.prod(linear[:, combos], axis=2))
    return np.concatenate(parts, axis=1)


class NVARForecaster(LaggedRidgeForecaster):
    """Nonlinear vector autoregression (next-generation reservoir computing), direct.

    The features of a window ending at frame ``t`` are the constant, the linear part
    ``u(t), u(t - s), ..., u(t - (delay - 1) s)`` (``s`` = ``strides``; standardised
    channels, side by side, the newest first) and every unique monomial of order 2 to
    ``order`` of those ``delay * n_channels`` values; one ridge readout maps them to
    the change of every channel over the ``horizon`` steps after ``t`` (or their values,
    ``target="absolute"``). The ridge strength is chosen from ``alphas`` by the
    held-out error, as the lagged ridge chooses it (over ``cv`` contiguous blocks of the
    training windows, the windows that overlap a held-out block purged; with ``fit``'s
    ``groups``, whole groups), from the readout's rows or its Gram sums, whichever
    costs less. For ``C`` channels and order 2 there are ``1 + d + d (d + 1) / 2``
    features, ``d = delay * C``: keep ``delay`` small for many channels.

    Read more in the :ref:`User Guide <esn>`.

    Parameters
    ----------
    delay : int, default=2
        Frames in the linear part (reservoirpy's ``delay``).
    strides : int, default=1
        Steps between two of them (reservoirpy's ``strides``).
    order : int, default=2
        Highest order of the monomials (1: a linear autoregression on strided lags).
    alphas : array-like, default=None
        Candidate ridge strengths; None: ``numpy.logspace(-4, 6, 21)``.
    cv : int, default=5
        Contiguous blocks of training windows held out in turn to choose ``alpha``
        (with ``groups``: the most folds of whole groups).
    horizon : int, default=300
        Steps to forecast.
    target : {"delta", "absolute"}, default="delta"
        Learn the change from the last frame, or the values.
    known_future : array-like of int, default=None
        Channels whose future is known (a planned motion), as in
        :class:`~sktactile.esn.ESNRegressor`: ``X`` holds the primer followed by
        ``horizon`` steps of the plan, fed to the readout beside the NVAR features.
    known_future_degree : int, default=3
        Powers of the plan fed to the readout.
    forgetting_factor : float in (0, 1], default=1.0
        Weight of the earlier windows at each :meth:`partial_fit` call.

    Attributes
    ----------
    n_lags_ : int
        Frames each window reads: ``(delay - 1) * strides + 1``.
    n_nvar_features_ : int
        Features of a window (constant, linear part, monomials; the plan's excluded).
    alpha_ : float
        Ridge strength used.
    cv_errors_ : ndarray of shape (1, n_alphas)
        Held-out squared error (standardised units) of each candidate.
    coef_ : ndarray of shape (n_coef_rows, horizon * n_outputs)
        Readout: its rows follow the features, its columns step-major, standardised.
    center_, scale_ : ndarray of shape (n_features_in_,)
        Channel means and standard deviations of the training data.
    known_future_, output_channels_ : ndarray of int
        Channels read from the plan, and channels forecast.
    n_features_in_ : int
        Number of channels.
    n_weights_ : int
        Parameters fitted to data (``coef_.size``).
    calibration_ : object
        Interval calibration of :meth:`predict_interval` (see
        :class:`~sktactile.baselines.LaggedRidgeForecaster`).

    See Also
    --------
    sktactile.baselines.LaggedRidgeForecaster : The linear part alone, on the last frames.
    sktactile.esn.ESNRegressor : A random reservoir's states instead of monomials.

    References
    ----------
    D. J. Gauthier, E. Bollt, A. Griffith and W. A. S. Barbosa, "Next generation reservoir
    computing", Nature Communications 12, 5564 (2021).

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.nvar import NVARForecaster
    >>> t = np.arange(3000) * 0.1
    >>> s = np.c_[np.sin(t), np.cos(t)]
    >>> W = np.stack([s[i : i + 60] for i in range(0, 2900, 7)])
    >>> model = NVARForecaster(delay=2, order=2, horizon=20).fit(W[:, :40], W[:, 40:])
    >>> model.n_nvar_features_, bool(model.score(W[:, :40], W[:, 40:]) > 0.99)
    (15, True)
    """

    _parameter_constraints: dict = {
        **{k: v for k, v in LaggedRidgeForecaster._parameter_constraints.items()
           if k != "lags"},
        "delay": [Interval(Integral, 1, None, closed="left")],
        "strides": [Interval(Integral, 1, None, closed="left")],
        "order": [Interval(Integral, 1, None, closed="left")],
    }

    def __init__(self, delay=2, strides=1, order=2, *, alphas=None, cv=5, horizon=300,
                 target="delta", known_future=None, known_future_degree=3,
                 forgetting_factor=1.0):
        self.delay = delay
        self.strides = strides
        self.order = order
        self.alphas = alphas
        self.cv = cv
        self.horizon = horizon
        self.target = target
        self.known_future = known_future
        self.known_future_degree = known_future_degree
        self.forgetting_factor = forgetting_factor

    def _lag_candidates(self):
        return np.array([(self.delay - 1) * self.strides + 1])

    def _fit(self, X, y, groups, keep_sums=False):
        out = super()._fit(X, y, groups, keep_sums)
        d = self.delay * self.n_features_in_
        self.n_nvar_features_ = int(1 + d + sum(len(c) for c in _monomials(d, self.order)))
        return out

    def _features(self, U, t, k, plan):
        m = U.shape[0]
        frames = t - 1 - self.strides * np.arange(self.delay)  # the newest first
        parts = [nvar_features(U[:, frames].reshape(m, -1), self.order)]
        if plan is not None:
            parts.append(plan_features(plan, self.known_future_degree))
        return np.concatenate(parts, axis=1)
