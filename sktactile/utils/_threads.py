"""Thread control for small, latency-bound matrix products."""

import contextlib
import functools

from threadpoolctl import ThreadpoolController


@contextlib.contextmanager
def limit_blas_threads(n_threads=1):
    """Limit BLAS threads inside a block.

    The reservoir update multiplies small matrices step after step; there, extra
    BLAS threads cost more in synchronisation than they save (measured 5-7x slower
    with two threads than with one on a 2-core machine). The library wraps its hot
    loops in this context so that users need not set environment variables.

    Parameters
    ----------
    n_threads : int or None, default=1
        Threads allowed to the BLAS library inside the block; None: no limit (the
        current setting stays).

    Yields
    ------
    None
        The block runs with the limit; the previous limits come back after it.
    """
    # Inspecting the loaded libraries costs milliseconds: done once per process. The
    # limit is set and restored on the BLAS libraries' controllers themselves (a few
    # microseconds), not through ThreadpoolController.limit, which takes an inventory of
    # every library each time (28 us: a twentieth of a one-window partial_fit).
    if n_threads is None:  # no limit
        yield
        return
    libs = _blas_libraries()
    before = [lib.get_num_threads() for lib in libs]
    for lib, n in zip(libs, before, strict=True):
        if n != n_threads:
            lib.set_num_threads(n_threads)
    try:
        yield
    finally:
        for lib, n in zip(libs, before, strict=True):
            if n != n_threads:
                lib.set_num_threads(n)


@functools.cache
def _blas_libraries():
    return tuple(ThreadpoolController().select(user_api="blas").lib_controllers)
