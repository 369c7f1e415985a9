"""Small synthetic sequences: Mackey-Glass and quasi-periodic multichannel signals.

They need no simulator and serve the ESN benchmarks, the doctests and the tests.
"""

from numbers import Integral, Real

import numpy as np
from sklearn.utils import check_random_state

from sktactile.utils._sklearn_compat import Interval, validate_params


@validate_params(
    {
        "n_steps": [Interval(Integral, 1, None, closed="left")],
        "tau": [Interval(Real, 0, None, closed="neither")],
        "beta": [Interval(Real, 0, None, closed="neither")],
        "gamma": [Interval(Real, 0, None, closed="neither")],
        "exponent": [Interval(Real, 0, None, closed="neither")],
        "x0": [Interval(Real, None, None, closed="neither")],
        "sample_step": [Interval(Real, 0, None, closed="neither")],
        "dt": [Interval(Real, 0, None, closed="neither")],
        "n_discard": [Interval(Integral, 0, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def make_mackey_glass(
    n_steps,
    *,
    tau=17.0,
    beta=0.2,
    gamma=0.1,
    exponent=10.0,
    x0=1.2,
    sample_step=1.0,
    dt=0.1,
    n_discard=0,
):
    """Mackey-Glass delay differential equation, sampled at a fixed step.

    .. math:: \\dot x(t) = \\beta \\frac{x(t - \\tau)}{1 + x(t - \\tau)^n} - \\gamma x(t)

    integrated with fourth-order Runge-Kutta at step ``dt`` (the delayed term is
    linearly interpolated on the integration grid), constant history ``x0``, and sampled
    every ``sample_step`` time units.

    Parameters
    ----------
    n_steps : int
        Number of samples returned.
    tau : float, default=17.0
        Delay; 17 gives the classic mildly chaotic series.
    beta, gamma, exponent : float, default=0.2, 0.1, 10.0
        Equation constants.
    x0 : float, default=1.2
        Constant initial history.
    sample_step : float, default=1.0
        Time between returned samples (a multiple of ``dt``).
    dt : float, default=0.1
        Integration step.
    n_discard : int, default=0
        Samples dropped at the start (transient).

    Returns
    -------
    x : ndarray of shape (n_steps, 1)
        The series, one channel.

    Examples
    --------
    >>> from sktactile.datasets import make_mackey_glass
    >>> x = make_mackey_glass(500)
    >>> x.shape
    (500, 1)
    >>> bool(0.2 < x.min() < x.max() < 1.5)
    True
    """
    sub = int(round(sample_step / dt))
    if sub < 1 or abs(sub * dt - sample_step) > 1e-9 * sample_step:
        raise ValueError(f"sample_step={sample_step} must be a multiple of dt={dt}.")
    lag = tau / dt
    n_total = (n_steps + n_discard) * sub + 1
    hist = int(np.ceil(lag)) + 2
    x = np.empty(hist + n_total)
    x[:hist] = x0

    def delayed(i, frac):
        # x at grid position (i + frac - lag), linear interpolation
        pos = i + frac - lag
        j = int(np.floor(pos))
        w = pos - j
        return (1 - w) * x[j] + w * x[j + 1]

    def f(xt, xd):
        return beta * xd / (1.0 + xd**exponent) - gamma * xt

    for i in range(hist - 1, hist - 1 + n_total - 1):
        xi = x[i]
        d0, dh, d1 = delayed(i, 0.0), delayed(i, 0.5), delayed(i, 1.0)
        k1 = f(xi, d0)
        k2 = f(xi + 0.5 * dt * k1, dh)
        k3 = f(xi + 0.5 * dt * k2, dh)
        k4 = f(xi + dt * k3, d1)
        x[i + 1] = xi + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    series = x[hist - 1 :: sub][n_discard : n_discard + n_steps]
    return series[:, None].copy()


@validate_params(
    {
        "n_sequences": [Interval(Integral, 1, None, closed="left")],
        "n_steps": [Interval(Integral, 1, None, closed="left")],
        "n_channels": [Interval(Integral, 1, None, closed="left")],
        "rate": [Interval(Real, 0, None, closed="neither")],
        "period": [Interval(Real, 0, None, closed="neither")],
        "n_harmonics": [Interval(Integral, 1, None, closed="left")],
        "noise": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_quasi_periodic(
    n_sequences,
    n_steps,
    n_channels=39,
    *,
    rate=100.0,
    period=3.0,
    n_harmonics=3,
    noise=0.01,
    random_state=None,
):
    """Quasi-periodic multichannel signals, a stand-in for tactile channels.

    Each channel is a sum of ``n_harmonics`` harmonics of a base frequency
    ``1 / period`` with random amplitudes and phases, a slow amplitude modulation and a
    slightly different period per sequence (as trials of a repeated motion), plus white
    noise.

    Parameters
    ----------
    n_sequences : int
        Number of sequences (trials).
    n_steps : int
        Steps per sequence.
    n_channels : int, default=39
        Channels per step.
    rate : float, default=100.0
        Sample rate in Hz.
    period : float, default=3.0
        Base period in seconds.
    n_harmonics : int, default=3
        Harmonics per channel.
    noise : float, default=0.01
        Standard deviation of the additive white noise.
    random_state : int, RandomState instance or None, default=None
        Seed.

    Returns
    -------
    X : ndarray of shape (n_sequences, n_steps, n_channels)
        The sequences.

    Examples
    --------
    >>> from sktactile.datasets import make_quasi_periodic
    >>> make_quasi_periodic(2, 450, random_state=0).shape
    (2, 450, 39)
    """
    rng = check_random_state(random_state)
    t = np.arange(n_steps) / rate
    k = np.arange(1, n_harmonics + 1)
    amp = rng.uniform(0.2, 1.0, size=(n_channels, n_harmonics)) / k
    phase = rng.uniform(0, 2 * np.pi, size=(n_channels, n_harmonics))
    offset = rng.normal(size=n_channels)
    out = np.empty((n_sequences, n_steps, n_channels))
    for s in range(n_sequences):
        f0 = 1.0 / (period * rng.uniform(0.97, 1.03))
        mod = 1.0 + 0.1 * np.sin(2 * np.pi * t / (period * 7.3) + rng.uniform(0, 2 * np.pi))
        arg = 2 * np.pi * f0 * t[:, None, None] * k + phase + rng.normal(0, 0.1, size=phase.shape)
        out[s] = offset + mod[:, None] * (amp * np.sin(arg)).sum(axis=2)
    out += rng.normal(0, noise, size=out.shape) if noise > 0 else 0.0
    return out
