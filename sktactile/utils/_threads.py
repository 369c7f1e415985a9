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
    n_threads : int, default=1
        Threads allowed to the BLAS library inside the block.

    Yields
    ------
    None
        The block runs with the limit; the previous limits come back after it.
    """
    # Inspecting the loaded libraries costs milliseconds: do it once per process.
    with _controller().limit(limits=n_threads, user_api="blas"):
        yield


@functools.cache
def _controller():
    return ThreadpoolController()
