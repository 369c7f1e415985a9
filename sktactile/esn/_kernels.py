"""Numba kernels of the reservoir (one sequence at a time).

Imported only through :func:`sktactile.esn._reservoir.numba_kernels`, so that
``import sktactile.esn`` does not import Numba. The functions are module-level so that
Numba's on-disk cache (``cache=True``) is reused across processes: the first call in a
fresh installation compiles them (seconds), later processes load them.

Notation as in :mod:`sktactile.esn._reservoir`: state ``x`` (N,), input ``u`` (C,),
``W`` (N, N), ``W_in`` (N, C), bias ``b`` (N,), per-unit leak ``leak`` (N,); the open-loop
rollout uses the folded closed-loop map ``FT, f`` of ``closed_loop_matrix``.
"""

import numba
import numpy as np

jit = numba.njit(cache=True, fastmath=True, nogil=True)


@jit
def tanh(v):
    # libm's tanh is not vectorised and costs ~25 ns; through expm1 it is ~4x faster,
    # accurate to a few ulp, and exact at saturation (|v| >= 20 gives +-1.0).
    v = min(max(v, -20.0), 20.0)
    e = np.expm1(2.0 * v)
    return e / (e + 2.0)


@jit
def advance(x, u, W, W_in, b, leak, x_new):
    """One teacher-forced update: x_new = (1 - a) x + a tanh(W_in u + W x + b)."""
    N = x.shape[0]
    C = u.shape[0]
    for i in range(N):
        s = b[i]
        for j in range(C):
            s += W_in[i, j] * u[j]
        for j in range(N):
            s += W[i, j] * x[j]
        x_new[i] = (1.0 - leak[i]) * x[i] + leak[i] * tanh(s)


@jit
def readout(x, u, W_outT, skip, y):
    """y = W_out [1; x; u] (u only with skip connections)."""
    K = W_outT.shape[0]
    N = x.shape[0]
    C = u.shape[0]
    for k in range(K):
        s = W_outT[k, 0]
        for j in range(N):
            s += W_outT[k, 1 + j] * x[j]
        if skip:
            for j in range(C):
                s += W_outT[k, 1 + N + j] * u[j]
        y[k] = s


@jit
def prime(U, x, W, W_in, b, leak):
    """Advance state x in place through the inputs U (T, C)."""
    tmp = np.empty_like(x)
    for t in range(U.shape[0]):
        advance(x, U[t], W, W_in, b, leak, tmp)
        x[:] = tmp


@jit
def blend_rollout(x0, u0, FT, f, leak, W_in, targets, weights, out):
    """Roll out out.shape[0] steps from state x0 after input u0 (both left untouched).

    Steps ``h < targets.shape[0]`` are blended: the readout ``y`` becomes
    ``y + weights[h] * (targets[h] - y)`` before it is fed back (the pre-activation gets
    the matching ``W_in @ delta`` correction, so the folded map stays exact). With no
    target rows this is the plain open-loop rollout.
    """
    H, C = out.shape
    N = x0.shape[0]
    M = C + N
    n_blend = min(targets.shape[0], H)
    s = np.empty(N + C)
    s[:N] = x0
    s[N:] = u0
    acc = np.empty(M)
    delta = np.empty(C)
    for h in range(H):
        acc[:] = f
        for j in range(N + C):
            sj = s[j]
            for i in range(M):
                acc[i] += FT[j, i] * sj
        blended = h < n_blend
        if blended:
            for c in range(C):
                delta[c] = weights[h, c] * (targets[h, c] - acc[c])
                acc[c] += delta[c]
        out[h, :] = acc[:C]
        if h + 1 < H:
            for i in range(N):
                p = acc[C + i]
                if blended:
                    for c in range(C):
                        p += W_in[i, c] * delta[c]
                s[i] = (1.0 - leak[i]) * s[i] + leak[i] * tanh(p)
            s[N:] = acc[:C]


@jit
def rollout(x0, u0, FT, f, leak, out):
    """Plain open-loop rollout: :func:`blend_rollout` without targets."""
    C = out.shape[1]
    none = np.empty((0, C))
    blend_rollout(x0, u0, FT, f, leak, np.empty((x0.shape[0], C)), none, none, out)


@jit
def blend_forecast_batch(U, W, W_in, b, leak, FT, f, targets, weights, out):
    """Prime on each U[i] (T, C) from a zero state and roll out with targets[i] blended."""
    N = W.shape[0]
    for i in range(U.shape[0]):
        x = np.zeros(N)
        prime(U[i], x, W, W_in, b, leak)
        blend_rollout(x, U[i, U.shape[1] - 1], FT, f, leak, W_in, targets[i], weights, out[i])


@jit
def forecast_batch(U, W, W_in, b, leak, FT, f, out):
    """Prime on each U[i] (T, C) from a zero state and roll out out.shape[1] steps."""
    N = W.shape[0]
    C = U.shape[2]
    none = np.empty((0, C))
    for i in range(U.shape[0]):
        x = np.zeros(N)
        prime(U[i], x, W, W_in, b, leak)
        blend_rollout(x, U[i, U.shape[1] - 1], FT, f, leak, W_in, none, none, out[i])


@jit
def regress_batch(U, W, W_in, b, leak, W_outT, skip, out):
    """Teacher-forced readout at every step of each U[i] (T, C) -> out[i] (T, K)."""
    N = W.shape[0]
    tmp = np.empty(N)
    for i in range(U.shape[0]):
        x = np.zeros(N)
        for t in range(U.shape[1]):
            advance(x, U[i, t], W, W_in, b, leak, tmp)
            x[:] = tmp
            readout(x, U[i, t], W_outT, skip, out[i, t])
