"""One BLAS thread per episode process.

numpy, scipy and OpenCV each load their own OpenBLAS, and each starts a worker thread per core.
An episode makes tens of thousands of small matrix products (RANSAC scores, scan matching,
unprojection), which OpenBLAS splits across its workers; between products the workers spin
waiting for the next one. On the 2-core machine that spinning was 19 % of a hospital episode's CPU
(4.2 of 21.8 CPU s over 300 robot seconds of the closest baseline), time the simulator's own thread
could not use, and with two episodes running side by side it took the other episode's core.
:func:`limit_blas_threads` sets every loaded OpenBLAS to one thread (``threadpoolctl``): the same
products, computed on the calling thread (the same results: each output element is computed by
one thread either way).

It acts on the libraries loaded when it is called, so :func:`reasonnav.episode.run_episode` calls it
after the world and models are loaded. ``REASONNAV_BLAS_THREADS=default`` in the environment turns
it off; ``REASONNAV_BLAS_THREADS=N`` sets N threads instead.
"""

from __future__ import annotations

import os

#: Threads per BLAS library in an episode process.
DEFAULT_THREADS = 1


def limit_blas_threads(threads: int | None = None) -> str:
    """Set every OpenBLAS loaded in this process to ``threads`` threads (default 1, or the environment's).

    Args:
        threads: threads per library; None reads ``REASONNAV_BLAS_THREADS`` (``default``: leave them).

    Returns:
        What was done: ``"blas threads 1 (3 libraries)"``, ``"off (REASONNAV_BLAS_THREADS=default)"``
        or ``"unavailable (...)"``.
    """
    if threads is None:
        env = os.environ.get("REASONNAV_BLAS_THREADS", "").strip().lower()
        if env == "default":
            return "off (REASONNAV_BLAS_THREADS=default)"
        try:
            threads = int(env) if env else DEFAULT_THREADS
        except ValueError:
            return f"off (REASONNAV_BLAS_THREADS={env!r} is neither a number nor 'default')"
    threads = max(1, int(threads))
    try:
        from threadpoolctl import threadpool_info, threadpool_limits
    except ImportError as exc:
        return f"unavailable ({type(exc).__name__}: threadpoolctl)"
    threadpool_limits(limits=threads, user_api="blas")
    libs = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    return f"blas threads {threads} ({len(libs)} libraries)"


__all__ = ["limit_blas_threads", "DEFAULT_THREADS"]
