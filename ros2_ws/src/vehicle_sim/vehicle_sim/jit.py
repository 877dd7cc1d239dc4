"""The compiler of the numeric kernels (numba): the point evaluations of the vehicle models
here and the guidance core's inner-loop kernels (ascent_guidance.core), compiled from their
Python source on the first call and cached on disk next to it (``__pycache__``;
``NUMBA_CACHE_DIR`` moves the cache).

``njit``: nopython compilation with numpy's floating-point error model (a division by zero
gives inf/NaN as in the numpy code around it, never a Python exception), no fast-math (IEEE
operations in source order: the same inputs give the same bits on every run, in the offline
runner and in SIL). ``NUMBA_DISABLE_JIT=1`` runs the very same functions as plain Python.
"""
from __future__ import annotations

import numba

__all__ = ["njit"]


def njit(fn):
    """Compile ``fn`` (see the module docstring)."""
    return numba.njit(cache=True, error_model="numpy", fastmath=False, nogil=True)(fn)
