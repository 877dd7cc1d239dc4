"""Equidistribution of the node-placement monitor of :mod:`.grid` (not in the paper): the
node fractions of one thrust phase with equal integrals of the density
rho = (M + ALPHA_FLOOR <M>)^EXPONENT between nodes. The compiled node placement of
:func:`.segments.build_segments` calls :func:`_fractions`; :mod:`.grid` (which builds on
:mod:`.segments`, hence this module of its own) re-exports :func:`fractions` and the
constants.
"""
from __future__ import annotations

import numpy as np

from vehicle_sim.jit import njit

ALPHA_FLOOR = 0.3     # monitor floor relative to the phase mean of M
EXPONENT = 1.0 / 3.0  # rho ~ M^(1/3)


def fractions(grid, ta: float, tb: float, n: int):
    """Node fractions (n+1,) of [ta, tb] with equal integrals of rho between nodes (M
    extended as a constant outside its range); None (equal split) when degenerate."""
    if grid is None:
        return None
    fr = _fractions(grid[0], grid[1], float(ta), float(tb), n, ALPHA_FLOOR, EXPONENT)
    return fr if fr.size else None


@njit
def _fractions(edges, M, ta, tb, n, floor, exponent):
    """:func:`fractions` on the monitor (edges, M); an empty array when degenerate (fewer
    than 2 intervals, an empty phase, no monitor mass in it)."""
    if n < 2 or not tb > ta:
        return np.empty(0)
    # edges strictly increasing (sample_monitor): the edges inside (ta, tb) are a slice
    i0 = np.searchsorted(edges, ta, side="right")
    i1 = np.searchsorted(edges, tb, side="right")
    if i1 > i0 and edges[i1 - 1] == tb:
        i1 -= 1
    x = np.empty(i1 - i0 + 2)
    x[0], x[-1] = ta, tb
    x[1:-1] = edges[i0:i1]
    mid = 0.5 * (x[:-1] + x[1:])
    k = np.minimum(np.maximum(np.searchsorted(edges, mid, side="right") - 1, 0), M.size - 1)
    w = M[k]
    dx = x[1:] - x[:-1]
    mean = np.sum(w * dx) / (tb - ta)
    if not mean > 0.0:
        return np.empty(0)
    c = np.zeros(dx.size + 1)
    c[1:] = np.cumsum((w + floor * mean) ** exponent * dx)
    fr = (np.interp(np.linspace(0.0, c[-1], n + 1), c, x) - ta) / (tb - ta)
    fr[0], fr[-1] = 0.0, 1.0
    return fr
