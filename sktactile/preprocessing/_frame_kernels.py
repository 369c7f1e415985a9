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
