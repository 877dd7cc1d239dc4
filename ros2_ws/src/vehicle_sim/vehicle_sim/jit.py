"""The compiler of the numeric kernels (numba): the point evaluations of the vehicle models
here and the guidance core's inner-loop kernels (ascent_guidance.core), compiled from their
Python source on the first call and cached on disk.

``njit``: nopython compilation with numpy's floating-point error model (a division by zero
gives inf/NaN as in the numpy code around it, never a Python exception), no fast-math (IEEE
operations in source order: the same inputs give the same bits on every run, in the offline
runner and in SIL). ``NUMBA_DISABLE_JIT=1`` runs the very same functions as plain Python.

The cache. numba checks only the source file of the function it loads, but the kernels call
each other across files (``dynamics._aero_many`` inlines ``aero.aero_point`` and
``atmosphere.us76_point``, the core's residual inlines the jump, ...): an edit to one file
would leave the kernels of the others stale. So every kernel is cached under a directory
named by a hash of all kernel sources (:func:`source_key`: the ``*.py`` of vehicle_sim and of
ascent_guidance/core), in :func:`cache_root` (``ASCENT_NUMBA_CACHE`` or ``NUMBA_CACHE_DIR``, else
``$XDG_CACHE_HOME/ascent_guidance/numba`` or ``~/.cache/...``, else a per-user directory
under the system temp dir when those are not writable): a change of any of them compiles
afresh; each checkout has its own (numba keys entries by the file's path). ``scripts/setup``
fills it (``python -m ascent_guidance.core.kernels``).
"""
from __future__ import annotations

import glob
import hashlib
import importlib.util
import os
import tempfile

import numba
from numba.core import caching as _caching   # the locator API of the pinned numba

__all__ = ["njit", "cache_dir", "source_key"]


def _kernel_sources() -> list[str]:
    """The ``*.py`` files whose kernels call each other: vehicle_sim and ascent_guidance/core
    (found without importing ascent_guidance)."""
    dirs = [os.path.dirname(os.path.realpath(__file__))]
    spec = importlib.util.find_spec("ascent_guidance")
    if spec is not None and spec.submodule_search_locations:
        for loc in spec.submodule_search_locations:
            core = os.path.join(os.path.realpath(loc), "core")
            if os.path.isdir(core):
                dirs.append(core)
                break
    return sorted(f for d in dirs for f in glob.glob(os.path.join(d, "*.py")))


def source_key() -> str:
    """Hash of the kernel sources (real paths and contents) and of the numba version."""
    h = hashlib.sha256(numba.__version__.encode())
    for f in _kernel_sources():
        # the real path too: numba keys its entries by the source file's path, so a checkout
        # gets its own directory (and its own COMPLETE mark, core/kernels.py)
        h.update(f.encode() + b"\0")
        with open(f, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()[:16]


def _writable(d: str) -> bool:
    try:
        os.makedirs(d, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=d, prefix=".probe")
        probe.close()
        return True
    except OSError:
        return False


def cache_root() -> str:
    """The directory holding the per-source-key caches (module docstring)."""
    env = os.environ.get("ASCENT_NUMBA_CACHE") or os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return env
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    d = os.path.join(xdg, "ascent_guidance", "numba")
    if _writable(d):
        return d
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return os.path.join(tempfile.gettempdir(), f"ascent_guidance_numba_{uid}")


class _RealPathLocator(_caching.UserProvidedCacheLocator):
    """numba's locator of ``config.CACHE_DIR``, on the real path of the source file: the
    same kernels imported through src/, build/ or install/ (colcon's symlinks) share one
    cache entry."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, os.path.realpath(py_file))

    @classmethod
    def from_function(cls, py_func, py_file):
        return super().from_function(py_func, os.path.realpath(py_file))


_CACHE_DIR = os.path.join(cache_root(), source_key())
_CACHE = _writable(_CACHE_DIR)
if _CACHE:
    numba.config.CACHE_DIR = _CACHE_DIR
    if _RealPathLocator not in _caching.CacheImpl._locator_classes:
        _caching.CacheImpl._locator_classes.insert(0, _RealPathLocator)


def cache_dir() -> str | None:
    """This code's kernel cache (None if no directory could be written: compiled per process)."""
    return _CACHE_DIR if _CACHE else None


def njit(fn):
    """Compile ``fn`` (see the module docstring)."""
    return numba.njit(cache=_CACHE, error_model="numpy", fastmath=False, nogil=True)(fn)
