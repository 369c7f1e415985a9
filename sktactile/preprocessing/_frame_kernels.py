"""Numba kernel of :class:`~sktactile.preprocessing.TekscanSectioner`'s one-frame form.

Imported only by :meth:`TekscanSectioner.stream`, so that ``import
sktactile.preprocessing`` does not import Numba; module-level so that Numba's on-disk
cache (``cache=True``) is reused across processes.
"""

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy")
def section_frame(frame, section, px, py, threshold, newtons_per_count, nan_zero, out):
    """Centre of pressure and force of each section of one frame of counts, into ``out``.

    ``frame`` (n_taxels,) counts; ``section`` (n_taxels,) the section of each taxel;
    ``px, py`` its position (mm); counts below ``threshold`` count as 0, NaN as 0 with
    ``nan_zero``. ``out`` (3 * n_sections,) gets ``cop_x, cop_y, force`` per section,
    section-major, with NaN CoPs where a section carries nothing (filled by the caller's
    ``empty`` rule). Returns the number of empty sections, or ``-1 - i`` for the first
    taxel ``i`` that is negative, infinite or (without ``nan_zero``) NaN: the caller
    raises. One pass over the taxels, no allocation.
    """
    out[:] = 0.0
    for i in range(frame.shape[0]):
        v = frame[i]
        if v != v:
            if nan_zero:
                continue
            return -1 - i
        if v < 0.0 or v == np.inf:
            return -1 - i
        if v < threshold or v == 0.0:
            continue
        j = 3 * section[i]
        out[j] += v * px[i]
        out[j + 1] += v * py[i]
        out[j + 2] += v
    n_empty = 0
    for s in range(out.shape[0] // 3):
        total = out[3 * s + 2]
        if total > 0.0:
            out[3 * s] /= total
            out[3 * s + 1] /= total
        else:
            out[3 * s] = np.nan
            out[3 * s + 1] = np.nan
            n_empty += 1
        out[3 * s + 2] = total * newtons_per_count
    return n_empty


@numba.njit(cache=True, nogil=True, error_model="numpy")
def slip_margins_convex(palm, lo, hi, has_interval, normals, offsets, poly, force, edge):
    """The slip rule's margins on a convex palm outline, one pass over the steps.

    ``palm`` (m, 3) ``cop_x, cop_y, force``; ``lo``, ``hi`` (m, 3) the interval's bounds
    (read with ``has_interval``); ``normals`` (E, 2), ``offsets`` (E,) the outline's
    inward half-planes, ``poly`` (E, 2) its vertices. Writes ``force`` (m,) and ``edge``
    (m,) as :func:`sktactile.control.slip_margins` computes them in NumPy: the distance
    of a CoP inside the outline is its least half-plane distance, outside the least
    distance to a segment (NaN for a NaN CoP); with an interval, the lower force bound
    (NaN propagating, as ``np.minimum``) and the least half-plane distance over the
    CoP box (0 where the box leaves the outline or is unbounded), no larger than the
    CoP's own.
    """
    n_edges = normals.shape[0]
    for i in range(palm.shape[0]):
        x, y = palm[i, 0], palm[i, 1]
        if x != x or y != y:
            d = np.nan
        else:
            d = np.inf
            for e in range(n_edges):
                s = normals[e, 0] * x + normals[e, 1] * y - offsets[e]
                d = min(d, s)
            if d < 0.0:  # outside: the nearest segment
                d = np.inf
                for e in range(n_edges):
                    ax, ay = poly[e, 0], poly[e, 1]
                    bx, by = poly[(e + 1) % n_edges, 0], poly[(e + 1) % n_edges, 1]
                    abx, aby = bx - ax, by - ay
                    t = ((x - ax) * abx + (y - ay) * aby) / (abx * abx + aby * aby)
                    t = min(max(t, 0.0), 1.0)
                    dx, dy = x - (ax + t * abx), y - (ay + t * aby)
                    d = min(d, np.sqrt(dx * dx + dy * dy))
        f = palm[i, 2]
        if has_interval:
            lf = lo[i, 2]
            f = np.nan if (f != f or lf != lf) else min(f, lf)
            lx, ly, hx, hy = lo[i, 0], lo[i, 1], hi[i, 0], hi[i, 1]
            bounded = (np.isfinite(lx) and np.isfinite(ly) and np.isfinite(hx)
                       and np.isfinite(hy))
            box = 0.0
            if bounded:
                box = np.inf
                for e in range(n_edges):
                    nx, ny = normals[e, 0], normals[e, 1]
                    sx = lx if nx > 0 else hx
                    sy = ly if ny > 0 else hy
                    box = min(box, sx * nx + sy * ny - offsets[e])
                if not box >= 0.0:
                    box = 0.0
            d = box if d != d else min(d, box)
        force[i] = f
        edge[i] = d
