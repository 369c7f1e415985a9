"""Numba kernels of the reservoir (one sequence at a time).

Imported only through :func:`sktactile.esn._reservoir.numba_kernels`, so that
``import sktactile.esn`` does not import Numba. The functions are module-level so that
Numba's on-disk cache (``cache=True``) is reused across processes: the first call in a
fresh installation compiles them (seconds), later processes load them.

Notation as in :mod:`sktactile.esn._reservoir`: state ``x`` (N,), input ``u`` (C,),
``W`` (N, N), ``W_in`` (N, C), bias ``b`` (N,), per-unit leak ``leak`` (N,); the open-loop
rollout uses the folded closed-loop map ``FT, f`` of ``closed_loop_matrix``.
"""

import math

import numba
import numpy as np

# error_model="numpy": a division by zero gives inf (no per-division check, which would
# keep LLVM from vectorising the loops that divide, the tanh's among them).
jit = numba.njit(cache=True, fastmath=True, nogil=True, error_model="numpy")

# tanh through exp(2|v|) = 2**n exp(r), |r| <= ln2 / 2 (Cody-Waite reduction: ln 2 in two
# parts), exp(r) - 1 by its Taylor series to r**13 (error < 1e-17 there), and
# tanh = (e**y - 1) / (e**y + 1). Plain arithmetic, so LLVM vectorises it in a loop over
# the units (AVX2 / AVX-512: about 1.3 ns a value, against 20 ns for libm's expm1 or tanh);
# within 2 ulp of numpy.tanh, exact at 0 and at saturation (|v| >= 20 gives +-1.0). The
# reduction must not be reassociated: no "reassoc" among its fast-math flags.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e00
_C = tuple(1.0 / math.factorial(k) for k in range(1, 14))


@numba.njit(cache=True, nogil=True, error_model="numpy",
            fastmath={"nnan", "ninf", "nsz", "arcp", "contract", "afn"})
def tanh(v):
    y = 2.0 * min(abs(v), 20.0)
    k = np.int64(y * _INV_LN2 + 0.5)  # y >= 0: round to nearest
    n = np.float64(k)
    r = (y - n * _LN2_HI) - n * _LN2_LO
    c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13 = _C
    q = r * (c1 + r * (c2 + r * (c3 + r * (c4 + r * (c5 + r * (c6 + r * (c7 + r * (
        c8 + r * (c9 + r * (c10 + r * (c11 + r * (c12 + r * c13))))))))))))
    p = np.float64(np.int64(1) << k)  # 2**n, exact (n <= 58)
    em1 = p * q + (p - 1.0)  # exp(y) - 1, precise for small y too
    return math.copysign(em1 / (em1 + 2.0), v)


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
        x_new[i] = s
    # the leaky tanh in a loop of its own, so that it is vectorised over the units
    for i in range(N):
        x_new[i] = (1.0 - leak[i]) * x[i] + leak[i] * tanh(x_new[i])


@jit
def advance_layers(x, u, W, W_in, b, leak, bounds, x_new):
    """One update of a deep reservoir: its layers (units ``bounds[l] .. bounds[l + 1]``)
    one after the other, layer ``l`` reading the input (the first) or layer ``l - 1``'s
    new state, and its own previous state."""
    N = x.shape[0]
    C = u.shape[0]
    pre = np.empty(N)
    for i in range(N):
        x_new[i] = x[i]
    for layer in range(bounds.shape[0] - 1):
        a, c = bounds[layer], bounds[layer + 1]
        lo = bounds[layer - 1] if layer > 0 else a
        for i in range(a, c):
            s = b[i]
            if layer == 0:
                for j in range(C):
                    s += W_in[i, j] * u[j]
            for j in range(lo, c):  # the previous layer's new state, this layer's old
                s += W[i, j] * x_new[j]
            pre[i] = s
        for i in range(a, c):
            x_new[i] = (1.0 - leak[i]) * x[i] + leak[i] * tanh(pre[i])


@jit
def prime_layers(U, x, W, W_in, b, leak, bounds):
    """Advance the deep reservoir's state x in place through the inputs U (T, C)."""
    tmp = np.empty_like(x)
    for t in range(U.shape[0]):
        advance_layers(x, U[t], W, W_in, b, leak, bounds, tmp)
        x[:] = tmp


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
            if blended:
                for i in range(N):
                    for c in range(C):
                        acc[C + i] += W_in[i, c] * delta[c]
            for i in range(N):
                s[i] = (1.0 - leak[i]) * s[i] + leak[i] * tanh(acc[C + i])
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
