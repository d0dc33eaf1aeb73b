"""Threads for ray work: how many, and how the rays are split over them.

Work on many rays is split into chunks over :func:`ray_threads` threads
(:func:`map_ray_chunks`): Embree and our compiled kernels (``nogil``) release
the GIL, and a chunk never splits again, so there is no nested pool and no
OpenMP worker spinning between the two. Every ray is cast and shaded on its
own, so results do not depend on the thread count.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np

#: Below this many rays per chunk a call runs in the calling thread only.
_MIN_RAYS_PER_THREAD = 16384

_threads = [min(2, os.cpu_count() or 1)]
_local = threading.local()


def ray_threads() -> int:
    """Number of threads ray work splits over.

    Returns
    -------
    int
        As set by :func:`set_ray_threads`; default min(2, CPU cores).
    """
    return _threads[0]


def set_ray_threads(n: int) -> None:
    """Set the number of ray threads.

    Results do not depend on it: every ray is cast and shaded on its own.

    Parameters
    ----------
    n : int
        Threads, >= 1 (1 = the calling thread only).

    Raises
    ------
    ValueError
        ``n`` not a positive integer.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"thread count must be a positive integer, got {n!r}")
    _threads[0] = int(n)


@lru_cache(maxsize=8)
def _pool(n: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=n, thread_name_prefix="bumperlab-rays")


# A forked child (the demo's and the campaign's process pools) inherits the
# pools without their threads and would wait for them forever: it starts
# with none and makes its own.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_pool.cache_clear)


def _in_chunk(fn, sl):
    _local.busy = True
    try:
        return fn(sl)
    finally:
        _local.busy = False


def map_ray_chunks(fn, n: int) -> list:
    """Apply ``fn(slice)`` to contiguous chunks of ``n`` rays, in parallel.

    Parameters
    ----------
    fn : callable
        Takes a ``slice`` of the rays and returns that chunk's result.
    n : int
        Number of rays.

    Returns
    -------
    list
        The chunks' results in ray order (one item when the work is small,
        single-threaded, or already inside a chunk).
    """
    k = max(1, min(ray_threads(), n // _MIN_RAYS_PER_THREAD))
    if k == 1 or getattr(_local, "busy", False):
        return [fn(slice(0, n))]
    bounds = np.linspace(0, n, k + 1).astype(int)
    slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:])]
    return list(_pool(k).map(lambda sl: _in_chunk(fn, sl), slices))
