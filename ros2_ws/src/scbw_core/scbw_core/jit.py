"""numba compilation of the per-step body equations (the only implementation of each).

Compiled once per machine and cached next to the sources (or in $NUMBA_CACHE_DIR).
Floating-point semantics are IEEE (no fastmath), so runs are bit-for-bit repeatable.
"""
from numba import njit as _njit


def njit(fn):
    return _njit(cache=True, nogil=True)(fn)
