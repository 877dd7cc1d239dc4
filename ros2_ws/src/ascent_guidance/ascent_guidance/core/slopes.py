"""Continuous US76 slopes for the collocation terms and the RL10 exit-pressure term of the
jump (PAPER_NOTES 1), compiled point evaluations shared by the Python paths and the kernels
of the inner loop.

US76 layer boundaries with a lapse-rate change (geometric m) and the library ceiling: there
drho/dh, dp/dh and da/dh jump (da/dh by 100 %: 0 <-> -1.7e-3 1/s at 51.4 km). A node sitting
on such a boundary made the collocation terms a discontinuous function of the iterate and
the outer loop cycled (engine-out state at 50 s, case 1: a node at 51413 m, a 3-cycle in
q_R that never became stationary). Within KINK_BLEND_M of a boundary the slopes used by
q_R and the jump are blended towards the central secant over +-KINK_BLEND_M (weight
1 - d / KINK_BLEND_M, d the distance to the boundary), so they are continuous in h;
farther away they are the analytic US76 slopes, unchanged.
"""
from __future__ import annotations

import numpy as np

from vehicle_sim import atmosphere as vs_atmosphere
from vehicle_sim.atmosphere import us76_point
from vehicle_sim.jit import njit

KINK_BLEND_M = 100.0
_KINKS = np.array([vs_atmosphere._geometric(H) for H in vs_atmosphere._H_BASE[2:]]
                  + [vs_atmosphere.H_CEILING])
# the arguments of the compiled evaluations: boundaries, blend width, US76 tables
MODEL = (_KINKS, KINK_BLEND_M) + vs_atmosphere.TABLE


@njit
def blend_point(h, drho, dp, da, kinks, blend, lefts, widths, coef, ceil):
    """The slopes (drho, dp, da) of US76 at h [m], blended within ``blend`` of a boundary
    (module docstring); unchanged farther away."""
    d = np.abs(h - kinks[0])
    for j in range(1, kinks.size):
        d = min(d, np.abs(h - kinks[j]))
    if not d < blend:
        return drho, dp, da
    up = us76_point(h + blend, lefts, widths, coef, ceil)
    lo = us76_point(h - blend, lefts, widths, coef, ceil)
    w = 1.0 - d / blend
    two = 2.0 * blend
    return (w * (up[0] - lo[0]) / two + (1.0 - w) * drho,
            w * (up[1] - lo[1]) / two + (1.0 - w) * dp,
            w * (up[2] - lo[2]) / two + (1.0 - w) * da)


@njit
def _blend_many(h, drho, dp, da, kinks, blend, lefts, widths, coef, ceil):
    for i in range(h.size):
        drho[i], dp[i], da[i] = blend_point(h[i], drho[i], dp[i], da[i], kinks, blend,
                                            lefts, widths, coef, ceil)


def continuous_slopes(h, atm):
    """(drho/dh, dp/dh, da/dh) of ``atm = us76(h)``, blended near the layer boundaries
    (see KINK_BLEND_M); h geometric altitude [m], array."""
    h = np.asarray(h, dtype=float)
    drho, dp, da = (np.array(atm.drho_dh, dtype=float).ravel(),
                    np.array(atm.dp_dh, dtype=float).ravel(),
                    np.array(atm.da_dh, dtype=float).ravel())
    _blend_many(np.array(h, dtype=float).ravel(), drho, dp, da, *MODEL)
    return drho.reshape(h.shape), dp.reshape(h.shape), da.reshape(h.shape)


@njit
def rl10_terms(h_nd, f_rl10, r_scale, kinks, blend, lefts, widths, coef, ceil):
    """(A_e2 p_a, d(A_e2 p_a)/dh) at the nondimensional altitude h_nd (``f_rl10`` = A_e2 /
    W_bar, ``r_scale`` = r_bar [m]): the exit-pressure term of the jump multiplier (Eq. 25)
    and its slope (A11), with the continuous slope near a boundary."""
    h = h_nd * r_scale
    a = us76_point(h, lefts, widths, coef, ceil)
    dp = blend_point(h, a[3], a[4], a[5], kinks, blend, lefts, widths, coef, ceil)[1]
    return f_rl10 * a[1], f_rl10 * dp * r_scale


class RL10Exit:
    """The RL10 exit-pressure term of the jump, ``p_rl10(h_nd) -> (A_e2 p_a, d(A_e2 p_a)/dh)``
    nondimensional (:func:`rl10_terms`); ``args`` = (A_e2 / W_bar, r_bar) for the kernels
    (:attr:`.terminal.Jump.args`)."""

    def __init__(self, f_rl10: float, r_scale: float):
        self.args = (float(f_rl10), float(r_scale))

    def __call__(self, h_nd):
        return rl10_terms(float(h_nd), *self.args, *MODEL)
