"""Numba kernels of the streams' intervals (:class:`sktactile.utils._conformal.StreamIntervals`).

Imported on a stream's first interval, so that ``import sktactile`` does not import
Numba; module-level so that Numba's disk cache (``cache=True``) is reused across
processes. No fast-math: the scores may be infinite (a level above 1), and the bounds
must equal NumPy's ``forecast - half`` / ``forecast + half`` to the bit (no fused
multiply-add), so that a static stream's intervals equal ``predict_interval``'s.

Notation: ``H`` lead times, ``C`` output channels.
"""

import math

import numba

jit = numba.njit(cache=True, nogil=True)


@jit
def aci_step(measured, observe, forecast, adapting, n_made, points, q, valid, offsets,
             scale, miscoverage, rate, target, table, n_windows, current_q):
    """One frame of adaptive conformal inference, lead by lead, in place.

    Lead ``k`` keeps the step ``k`` of its last ``k + 1`` forecasts in a ring of slots
    ``offsets[k] .. offsets[k] + k`` (``points`` (n_slots, C), the score ``q`` its
    interval had, whether it is ``valid`` to adapt): the forecast made at count ``m``
    in slot ``m % (k + 1)``. The frame that arrives after ``n_made`` forecasts meets,
    at lead ``k``, the forecast made at ``n_made - 1 - k``: slot ``n_made % (k + 1)``,
    the very slot the new forecast (made at ``n_made``) takes next.

    With ``observe``, a valid slot's forecast meets ``measured`` (C,): ``err`` the
    fraction of channels outside its interval (a zero ``scale``: a zero half width),
    ``miscoverage[k] += rate * (target - err)``. Then the score of lead ``k`` at its
    level: the conformal rank ``ceil((n + 1) (1 - alpha_k))`` clipped to ``0 .. n + 1``
    of ``table`` (``n_windows + 2`` scores per lead, the last infinite), into
    ``current_q`` (H,). The new ``forecast`` (H, C) goes into the slot with that score
    and ``adapting``.
    """
    H, C = forecast.shape
    n = n_windows
    for k in range(H):
        slot = offsets[k] + n_made % (k + 1)
        if observe and valid[slot]:
            qk = q[slot]
            miss = 0
            if qk < math.inf:  # a finite score: a zero scale gives a zero half width
                for c in range(C):
                    if abs(measured[c] - points[slot, c]) > qk * scale[k, c]:
                        miss += 1
            else:  # only the channels of zero scale (a zero width) can miss
                for c in range(C):
                    if scale[k, c] == 0.0 and measured[c] != points[slot, c]:
                        miss += 1
            miscoverage[k] += rate * (target - miss / C)
        j = math.ceil((n + 1) * (1.0 - miscoverage[k]) - 1e-9)
        qk = table[k * (n + 2) + min(max(j, 0), n + 1)]
        q[slot] = qk
        valid[slot] = adapting
        for c in range(C):
            points[slot, c] = forecast[k, c]
        current_q[k] = qk


@jit
def bounds_scaled(forecast, current_q, scale, out):
    """``out[0, k, c], out[1, k, c] = forecast[k, c] -/+ current_q[k] * scale[k, c]`` (a
    zero scale: a zero half width), ``out`` (2, H, C)."""
    H, C = forecast.shape
    for k in range(H):
        qk = current_q[k]
        if qk < math.inf:  # a finite score: a zero scale gives a zero half width
            for c in range(C):
                half = qk * scale[k, c]
                out[0, k, c] = forecast[k, c] - half
                out[1, k, c] = forecast[k, c] + half
        else:
            for c in range(C):
                half = math.inf if scale[k, c] != 0.0 else 0.0
                out[0, k, c] = forecast[k, c] - half
                out[1, k, c] = forecast[k, c] + half


@jit
def bounds(forecast, half, out):
    """``out[0], out[1] = forecast -/+ half``, ``out`` (2, H, C)."""
    H, C = forecast.shape
    for k in range(H):
        for c in range(C):
            out[0, k, c] = forecast[k, c] - half[k, c]
            out[1, k, c] = forecast[k, c] + half[k, c]
