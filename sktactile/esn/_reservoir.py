"""Reservoir core: weight initialisation, state-update kernels and the ridge readout.

Everything here is plain arrays in, arrays out, so that the estimators in
``sktactile.esn`` stay thin. Notation follows Lukoševičius (2012), "A practical guide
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
import warnings

import numpy as np
import scipy.linalg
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
def run_states_numpy(U, W, W_in, b, leak, x0=None, noise=0.0, rng=None, last_only=False):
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
        for t in range(T):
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
_KERNEL_NAMES = ("advance", "readout", "prime", "rollout", "forecast_batch", "regress_batch")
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


# ----------------------------------------------------------------------------- readout
# Up to this many readout features the dense solves run on one BLAS thread: a few
# milliseconds each, where more threads gain nothing on an idle machine and, beside
# other busy processes, spin-wait: a 214 x 214 eigh took 1.3 s with two threads and
# 0.02 s with one on the 2-core machine with a benchmark running beside it.
_ONE_THREAD_MAX_FEATURES = 1024


def _solve_threads(n_features):
    return 1 if n_features <= _ONE_THREAD_MAX_FEATURES else None


def ridge_solve(G, ZtY, alpha, n_unpenalized=1, weights=None):
    """Solve ``(G + alpha P) W = ZtY`` for the ridge readout.

    ``G = Z^T Z`` is the Gram matrix of the features ``Z = [1, x, u]``; ``P`` is the
    diagonal of ``weights`` (None: ones) except for the first ``n_unpenalized`` entries,
    which are 0 (the bias is not penalised).
    Features are equilibrated (Jacobi scaling) and the system solved by Cholesky through
    :func:`scipy.linalg.solve`; when LAPACK reports the matrix singular or
    ill-conditioned, the minimum-norm least-squares solution (:func:`scipy.linalg.lstsq`,
    SVD based) is used instead.
    """
    D = G.shape[0]
    A = G.copy()
    pen = np.full(D, float(alpha))
    if weights is not None:
        pen *= weights
    pen[:n_unpenalized] = 0.0
    A[np.diag_indices(D)] += pen
    d = np.sqrt(np.clip(np.diag(A), np.finfo(float).tiny, None))
    A_s = A / d[:, None] / d[None, :]
    B_s = ZtY / d[:, None]
    with limit_blas_threads(_solve_threads(D)):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                W_s = scipy.linalg.solve(A_s, B_s, assume_a="pos", check_finite=False)
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgWarning):
            W_s = scipy.linalg.lstsq(A_s, B_s, check_finite=False, lapack_driver="gelsd")[0]
    return W_s / d[:, None]


def accumulate_gram(features, targets, G=None, ZtY=None):
    """Add ``features^T features`` and ``features^T targets`` to running sums."""
    with limit_blas_threads(None):
        g = features.T @ features
        zy = features.T @ targets
    if G is None:
        return g, zy
    G += g
    ZtY += zy
    return G, ZtY


def blend_kernels():
    """Numba kernels of the blended rollout, or None without Numba.

    ``blend_rollout`` is the rollout with the blending of :func:`rollout_numpy`
    (the plain ``rollout`` is the same kernel with no target rows);
    ``blend_forecast_batch`` primes each sequence from a zero state and rolls out with
    blending.
    """
    mod = _kernels_module()
    return None if mod is None else {name: getattr(mod, name) for name in _BLEND_NAMES}


# ----------------------------------------------------------------------------- alpha choice
def default_alphas():
    """The grid of ridge strengths searched by ``alpha="auto"``: 1e-4 ... 1e6."""
    return np.logspace(-4, 6, 21)


def ridge_cv_errors(folds, alphas, groups=None):
    """Held-out squared errors of the ridge readout for each alpha, from Gram matrices.

    ``folds`` holds, per block of training rows, ``(G_k, ZtY_k, yty_k)``: the Gram matrix
    ``Z_k^T Z_k`` of the features ``Z = [1, F]`` (first column the bias, unpenalised), the
    cross products ``Z_k^T Y_k`` and the sum of ``Y_k**2`` (a number, or one per target
    column). For each block ``k`` the readout is solved on all the other blocks
    (``G - G_k``) and its squared error on block ``k`` is computed from block ``k``'s
    sums alone: no row is touched again, and each alpha costs a few operations on
    ``D x D`` arrays after one eigendecomposition per block.

    With the bias unpenalised, the readout of the training rows is
    ``W_F = V diag(1 / (e + alpha)) V^T B`` (``V, e`` the eigenvectors and eigenvalues of
    the centred Gram matrix of ``F``, ``B`` the centred cross products) and
    ``b = ybar - mbar W_F``; the held-out error
    ``|Y_k - Z_k W|^2 = yty_k - 2 tr(W^T Z_k^T Y_k) + tr(W^T G_k W)`` is expanded in the
    eigenbasis. The error of a group of target columns is the same sum over its columns
    only (``yty_k`` must then be given per column).

    Parameters
    ----------
    folds : list of tuple
        ``(G_k, ZtY_k, yty_k)`` per block of rows.
    alphas : array-like of shape (n_alphas,)
        Ridge strengths.
    groups : list of array-like of int, default=None
        Column indices of the targets, one array per group whose error is wanted
        separately (each group can then take its own alpha); None: one error over all
        columns.

    Returns
    -------
    errors : ndarray of shape (n_alphas,) or (n_alphas, n_groups)
        Sum over blocks of the held-out squared error (of each group).
    """
    alphas = np.asarray(alphas, dtype=float)
    G_all = sum(f[0] for f in folds)
    Z_all = sum(f[1] for f in folds)
    if groups is not None and any(np.ndim(f[2]) == 0 for f in folds):
        raise ValueError("errors per group of columns need yty_k per column")
    cols = [slice(None)] if groups is None else [np.asarray(g, dtype=int) for g in groups]
    errors = np.zeros((alphas.size, len(cols)))
    with limit_blas_threads(_solve_threads(G_all.shape[0])):
        for G_k, Z_k, yty_k in folds:
            G = G_all - G_k
            Zy = Z_all - Z_k
            n = G[0, 0]
            if n <= 0:
                raise ValueError("every training fold needs at least one row")
            s, FtF = G[1:, 0], G[1:, 1:]
            z0, FtY = Zy[0], Zy[1:]
            mbar, ybar = s / n, z0 / n
            S = FtF - np.outer(s, s) / n
            B = FtY - np.outer(s, z0) / n
            e, V = np.linalg.eigh((S + S.T) / 2)
            e = np.clip(e, 0.0, None)
            Q = V.T @ B
            VF_k = V.T @ Z_k[1:]
            c = V.T @ mbar
            n_k, s_k, H_k = G_k[0, 0], G_k[1:, 0], G_k[1:, 1:]
            z0_k = Z_k[0]
            t_k = V.T @ s_k
            Hv = V.T @ H_k @ V
            yty_k = np.asarray(yty_k, dtype=float)
            for j, g in enumerate(cols):
                Q_g = Q[:, g]
                QQ = Q_g @ Q_g.T
                qy = Q_g @ ybar[g]
                u = np.einsum("ij,ij->i", Q_g, VF_k[:, g])
                qz0 = Q_g @ z0_k[g]
                yz = float(ybar[g] @ z0_k[g])
                yy = float(ybar[g] @ ybar[g])
                yty = float(np.sum(yty_k if yty_k.ndim == 0 else yty_k[g]))
                for i, a in enumerate(alphas):
                    r = 1.0 / (e + a) if a > 0 else np.where(e > 1e-12 * e.max(), 1.0 / e, 0.0)
                    cr = c * r
                    QQcr = QQ @ cr
                    cross = yz - cr @ qz0 + r @ u
                    bb = yy - 2.0 * cr @ qy + cr @ QQcr
                    bs = np.sum(r * t_k * (qy - QQcr))
                    quad = np.sum((r[:, None] * QQ * r[None, :]) * Hv)
                    errors[i, j] += yty - 2.0 * cross + n_k * bb + 2.0 * bs + quad
    return errors[:, 0] if groups is None else errors


def contiguous_blocks(n_rows, n_blocks):
    """Split ``range(n_rows)`` into ``min(n_blocks, n_rows)`` contiguous slices."""
    edges = np.linspace(0, n_rows, min(n_blocks, n_rows) + 1).round().astype(int)
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]
