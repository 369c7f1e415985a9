"""Reservoir core: weight initialisation and the state-update and rollout kernels.

Everything here is plain arrays in, arrays out, so that the estimators in
``sktactile.esn`` stay thin (the ridge readout's linear algebra is
:mod:`sktactile.utils._ridge`). Notation follows Lukoševičius (2012), "A practical guide
to applying echo state networks":

.. math::

    \\tilde x(n) = \\tanh(W^{in} u(n) + W x(n-1) + b), \\qquad
    x(n) = (1 - a) \\odot x(n-1) + a \\odot \\tilde x(n), \\qquad
    y(n) = W^{out} [1; x(n); u(n)].

Two kernel families compute the same recursion:

* batched NumPy (one matrix product per time step for all sequences at once), used for
  fitting and for large batches, where BLAS does the work;
* Numba per-sequence loops (imported lazily, compiled on first use and cached), used for
  small batches and for :meth:`ESNRegressor.stream`, where Python call overhead would
  otherwise dominate. ``predict`` on one window and ``stream`` go through the very same
  Numba functions, so they agree bit for bit.
"""

import functools

import numpy as np
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from sktactile.utils._threads import limit_blas_threads

# Below this many sequences the per-sequence Numba kernels beat batched NumPy.
_NUMBA_MAX_BATCH = 32
# Time steps of state features accumulated before each Gram-matrix update.
_CHUNK_ROWS = 65536
# Sequences primed and rolled out together by the batched NumPy kernels (keeps the
# rollout buffers in cache; measured best between 250 and 500).
_BATCH = 256


# ----------------------------------------------------------------------------- weights
def spectral_radius_of(W):
    """Largest absolute eigenvalue of a square matrix."""
    n = W.shape[0]
    if n <= 1500:
        return float(np.max(np.abs(np.linalg.eigvals(W))))
    try:
        vals = eigs(W, k=1, which="LM", return_eigenvectors=False, maxiter=10 * n)
    except ArpackNoConvergence:  # pragma: no cover - dense fallback
        vals = np.linalg.eigvals(W)
    return float(np.max(np.abs(vals)))


def init_reservoir(n_reservoir, connectivity, spectral_radius, rng, max_draws=20):
    """Sparse random recurrent matrix rescaled to a spectral radius.

    ``round(connectivity * n_reservoir**2)`` entries (at least one) are drawn uniformly
    in ``[-1, 1]`` at random positions. A draw whose spectral radius is zero (a nilpotent
    matrix, possible for tiny sparse reservoirs) is redrawn.
    """
    n = n_reservoir
    n_nonzero = max(1, int(round(connectivity * n * n)))
    for _ in range(max_draws):
        W = np.zeros((n, n))
        flat = rng.choice(n * n, size=n_nonzero, replace=False)
        W.flat[flat] = rng.uniform(-1.0, 1.0, size=n_nonzero)
        rho = spectral_radius_of(W)
        if rho > 1e-12:
            return W * (spectral_radius / rho)
    raise ValueError(
        f"Could not draw a reservoir with non-zero spectral radius for n_reservoir={n} and "
        f"connectivity={connectivity} in {max_draws} draws; increase connectivity or "
        "n_reservoir."
    )


def init_deep_reservoir(n_layers, n_reservoir, n_features, connectivity, spectral_radius,
                        input_scaling, layer_scaling, rng):
    """The weights of ``n_layers`` stacked reservoirs (DeepESN, Gallicchio et al. 2017)
    as one reservoir of ``n_reservoir`` units in ``n_layers`` equal layers.

    Returns ``(W, W_in, bounds)``: the ``(N, N)`` matrix whose diagonal blocks are the
    layers' recurrent weights (each drawn as :func:`init_reservoir`, rescaled to
    ``spectral_radius``) and whose blocks below the diagonal, ``W[l, l - 1]``, are the
    dense uniform weights from layer ``l - 1`` to layer ``l`` (scaled by
    ``layer_scaling``); the input weights ``(N, C)`` reach the first layer only (rows of
    the others zero); ``bounds`` the first unit of each layer and ``N``. Updated layer by
    layer within a step (:func:`run_states_numpy` with ``layers``), layer ``l`` reads
    layer ``l - 1``'s new state: the deep reservoir's update.
    """
    size = n_reservoir // n_layers
    bounds = np.arange(n_layers + 1) * size
    W = np.zeros((n_reservoir, n_reservoir))
    for a, c in zip(bounds[:-1], bounds[1:], strict=True):
        W[a:c, a:c] = init_reservoir(size, connectivity, spectral_radius, rng)
    W_in = np.zeros((n_reservoir, n_features))
    W_in[:size] = rng.uniform(-1.0, 1.0, size=(size, n_features)) * input_scaling
    for a, c in zip(bounds[1:-1], bounds[2:], strict=True):
        W[a:c, a - size : a] = rng.uniform(-1.0, 1.0, size=(size, size)) * layer_scaling
    return W, W_in, bounds


def layer_slices(layers):
    """``(rows, columns read)`` of each layer of ``layers`` (bounds, or None: one layer):
    a layer reads the previous layer's units and its own."""
    if layers is None or len(layers) <= 2:
        return None
    b = [int(v) for v in layers]
    return [(slice(b[k], b[k + 1]), slice(b[max(k - 1, 0)], b[k + 1]))
            for k in range(len(b) - 1)]


def unit_leak_rates(n_reservoir, leak_rate, time_constants):
    """Per-unit leaking rates.

    Without ``time_constants`` every unit leaks at ``leak_rate``. With ``g`` relative time
    constants the units are split into ``g`` contiguous groups of (nearly) equal size and
    group ``k`` leaks at ``leak_rate * time_constants[k]``.
    """
    if time_constants is None:
        return np.full(n_reservoir, float(leak_rate))
    tc = np.asarray(time_constants, dtype=float)
    groups = np.array_split(np.arange(n_reservoir), tc.size)
    leak = np.empty(n_reservoir)
    for k, idx in enumerate(groups):
        leak[idx] = leak_rate * tc[k]
    return leak


def input_scaling_vector(input_scaling, n_features):
    """Per-input-channel scaling from a scalar, per-channel or per-group specification.

    ``g`` values for ``n_features`` channels (``g`` dividing ``n_features``) scale
    ``g`` contiguous equal groups of channels.
    """
    s = np.atleast_1d(np.asarray(input_scaling, dtype=float)).ravel()
    if s.size == 1:
        return np.full(n_features, s[0])
    if s.size == n_features:
        return s.copy()
    if n_features % s.size == 0:
        return np.repeat(s, n_features // s.size)
    raise ValueError(
        f"input_scaling has {s.size} values for {n_features} input channels: give one value, "
        f"one per channel ({n_features}), or one per group of channels with the number of "
        f"groups dividing {n_features}."
    )


# ----------------------------------------------------------------------------- numpy kernels
def run_states_numpy(U, W, W_in, b, leak, x0=None, noise=0.0, rng=None, last_only=False,
                     layers=None):
    """Teacher-forced states for a batch of input sequences.

    Parameters
    ----------
    U : ndarray of shape (n_sequences, n_steps, n_features)
    W, W_in, b, leak : reservoir weights (N, N), (N, C), (N,), (N,).
    x0 : ndarray of shape (n_sequences, N), default=None
        Initial states (zeros when None).
    noise : float
        Amplitude of uniform noise added to each state update (training only).
    rng : numpy.random.RandomState
        Source of the noise.
    last_only : bool
        Return only the final states ``(n_sequences, N)``.
    layers : ndarray of int, default=None
        Bounds of the layers of a deep reservoir (:func:`init_deep_reservoir`), updated
        one after the other within each step, each reading the new state of the one
        before; None: one layer.

    Returns
    -------
    states : ndarray of shape (n_sequences, n_steps, N), or (n_sequences, N)
    """
    n, T, _ = U.shape
    N = W.shape[0]
    with limit_blas_threads(1):
        # time-major drive W_in u(t) + b for all steps in one product
        drive = np.ascontiguousarray(U.transpose(1, 0, 2)) @ W_in.T
        drive += b
        x = np.zeros((n, N)) if x0 is None else np.array(x0, dtype=float)
        states = None if last_only else np.empty((T, n, N))
        WT = np.ascontiguousarray(W.T)
        keep = 1.0 - leak
        pre = np.empty((n, N))
        deep = layer_slices(layers)
        for t in range(T):
            if deep is not None:
                draw = (rng.uniform(-noise, noise, size=(n, N)) if noise > 0 else None)
                for rows, cols in deep:
                    p = x[:, cols] @ WT[cols, rows]
                    p += drive[t][:, rows]
                    np.tanh(p, out=p)
                    if draw is not None:
                        p += draw[:, rows]
                    p *= leak[rows]
                    x[:, rows] *= keep[rows]
                    x[:, rows] += p
                if states is not None:
                    states[t] = x
                continue
            np.matmul(x, WT, out=pre)
            pre += drive[t]
            np.tanh(pre, out=pre)
            if noise > 0:
                pre += rng.uniform(-noise, noise, size=pre.shape)
            pre *= leak
            x *= keep
            x += pre
            if states is not None:
                states[t] = x
    return x if last_only else states.transpose(1, 0, 2)


def closed_loop_matrix(W, W_in, b, readout):
    """Fold readout and reservoir into one map for the open-loop rollout.

    ``readout`` (1 + N [+ C], C) has rows for the bias, the state and, when it has more
    than ``1 + N`` rows, the last input (skip connections).

    With the rollout state ``s = [x; u]`` (state and last input), one product
    ``s @ F + f`` gives both the readout ``y = W_out [1; x; u]`` and the next
    pre-activation ``b + W_in y + W x``:

    ``F = [[Wo_x, W^T + Wo_x W_in^T], [Wo_u, Wo_u W_in^T]]``, ``f = [b_o, b + W_in b_o]``.

    Returns ``F`` of shape (N + C, C + N) and ``f`` of shape (C + N,).
    """
    N, C = W_in.shape
    b_o = readout[0]
    Wo_x = readout[1 : 1 + N]
    Wo_u = readout[1 + N :] if readout.shape[0] > 1 + N else np.zeros((C, readout.shape[1]))
    F = np.empty((N + C, C + N))
    F[:N, :C] = Wo_x
    F[:N, C:] = W.T + Wo_x @ W_in.T
    F[N:, :C] = Wo_u
    F[N:, C:] = Wo_u @ W_in.T
    f = np.concatenate([b_o, b + W_in @ b_o])
    return F, f


def rollout_numpy(x, u, F, f, leak, horizon, *, out=None, scale=None, center=None,
                  targets=None, weights=None, W_in=None):
    """Open-loop rollout of ``horizon`` steps for a batch of primed states.

    ``x`` (n, N) are the states after the last primer input ``u`` (n, C); ``F, f`` come
    from :func:`closed_loop_matrix`. Each step reads out ``y`` and feeds it back as the
    next input. Returns ``(n, horizon, C)`` (written into ``out`` when given), mapped to
    ``y * scale + center`` when ``scale`` and ``center`` are given.

    Blending: with ``targets`` (n, n_blend, C), ``weights`` (n_blend, C) in ``[0, 1]`` and
    the input weights ``W_in`` (N, C), the readout ``y`` of step ``h < n_blend`` is
    replaced by ``y + weights[h] * (targets[:, h] - y)`` before it is stored and fed back,
    so the correction propagates through the rest of the rollout; the folded map ``F``
    feeds back the unblended readout, so the pre-activation of a blended step is
    corrected by ``(y_blend - y) W_in^T``. A weight of 0 leaves a step untouched. The
    Numba kernel ``blend_rollout`` computes the same, one sequence at a time.

    The rollout state ``S = [x, u, 1]`` is one buffer, so each step is two BLAS products
    (readout into the fed-back input, pre-activations into a contiguous buffer) and a few
    in-place element-wise passes.
    """
    n, N = x.shape
    C = u.shape[1]
    if out is None:
        out = np.empty((n, horizon, C))
    n_blend = 0 if targets is None else min(targets.shape[1], horizon)
    Fb = np.vstack([F, f])
    Fy = np.ascontiguousarray(Fb[:, :C])
    Fp = np.ascontiguousarray(Fb[:, C:])
    W_inT = None if W_in is None else np.ascontiguousarray(W_in.T)
    S = np.empty((n, N + C + 1))
    S[:, :N] = x
    S[:, N : N + C] = u
    S[:, -1] = 1.0
    xs, us = S[:, :N], S[:, N : N + C]
    pre = np.empty((n, N))
    steps = np.empty((horizon, n, C))  # time-major: each step writes one contiguous block
    keep = 1.0 - leak
    with limit_blas_threads(1):
        for h in range(horizon):
            y = steps[h]
            np.matmul(S, Fy, out=y)
            delta = weights[h] * (targets[:, h] - y) if h < n_blend else None
            if delta is not None:
                y += delta
            if h + 1 < horizon:
                np.matmul(S, Fp, out=pre)
                if delta is not None:
                    pre += delta @ W_inT
                us[...] = y
                np.tanh(pre, out=pre)
                pre *= leak
                xs *= keep
                xs += pre
    if scale is None:
        out[...] = steps.transpose(1, 0, 2)
    else:
        np.multiply(steps.transpose(1, 0, 2), scale, out=out)
        out += center
    return out


# ----------------------------------------------------------------------------- numba kernels
_KERNEL_NAMES = ("advance", "readout", "prime", "rollout", "forecast_batch", "regress_batch",
                 "advance_layers", "prime_layers")
_BLEND_NAMES = ("blend_rollout", "blend_forecast_batch")


@functools.cache
def _kernels_module():
    try:
        from sktactile.esn import _kernels
    except ImportError:  # pragma: no cover - numba is a core dependency
        return None
    return _kernels


def numba_kernels():
    """The Numba kernels (:mod:`sktactile.esn._kernels`) by name, or None without Numba."""
    mod = _kernels_module()
    return None if mod is None else {name: getattr(mod, name) for name in _KERNEL_NAMES}


def blend_kernels():
    """Numba kernels of the blended rollout, or None without Numba.

    ``blend_rollout`` is the rollout with the blending of :func:`rollout_numpy`
    (the plain ``rollout`` is the same kernel with no target rows);
    ``blend_forecast_batch`` primes each sequence from a zero state and rolls out with
    blending.
    """
    mod = _kernels_module()
    return None if mod is None else {name: getattr(mod, name) for name in _BLEND_NAMES}
