"""US Standard Atmosphere 1976 (geometric altitude) with analytic altitude derivatives.

Values come from the ``ambiance`` library (US76 layer equations, valid for geometric altitude
-5,004 m .. 81,020 m). ``ambiance`` costs about 36 us per call, far too slow for the RK4
right-hand side, so at import we tabulate it once and build a piecewise cubic *Hermite*
interpolant of ln p, ln rho and a, with nodes on every layer boundary (so no cell spans a kink)
and node slopes from the US76 layer equations (paper Sec. III: "spline fits were also used to
represent the functional dependence of rho and a_s on altitude"):

* hydrostatic equilibrium: dp/dh = -rho g(h), i.e. d ln p/dh = -g(h) / (R T);
* T linear in geopotential height H = r0 h / (r0 + h) within a layer, so
  dT/dh = L_b (r0 / (r0 + h))^2 and d ln rho/dh = d ln p/dh - (dT/dh)/T;
* a = sqrt(kappa R T), so da/dh = a (dT/dh) / (2 T).

T, g and rho at the nodes are ``ambiance``'s own outputs; the lapse rates L_b are the US76
defining values. The returned derivatives are the exact derivatives of the interpolant (so the
guidance core's collocation terms q_R, Eq. 20, are consistent with the values) and agree with
the layer equations to the interpolation accuracy (about 1e-10 relative, see the tests).

Above the library ceiling (h > 81,020 m) the atmosphere is continued isothermally: p and rho
decay as exp(-(h - h_c)/H_c) from their ceiling values with the ceiling pressure scale height
H_c = R T_c / g_c, and the speed of sound is held (da/dh = 0). p and dp/dh are continuous there;
drho/dh and da/dh jump (the mesosphere lapse rate stops). Below the library floor (-5,004 m) an
:class:`AtmosphereError` is raised (a vehicle that far below the sphere has crashed long before).
Note: ``ambiance`` rounds the layer base pressures to 6 digits, so its pressure is discontinuous
at layer boundaries by up to 4e-6 relative; the interpolant reproduces that (each side of a
boundary uses its own layer), which is harmless for integration.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from ambiance import Atmosphere as _Ambiance

from .jit import njit

__all__ = ["Atmosphere", "AtmosphereError", "TABLE", "us76", "us76_point", "us76_scalar",
           "us76_reference",
           "H_FLOOR", "H_CEILING", "R_AIR", "KAPPA"]


class AtmosphereError(ValueError):
    """Altitude outside the defined range of the atmosphere model (or not a finite number)."""


class Atmosphere(NamedTuple):
    """US76 state at geometric altitude h: density [kg/m^3], pressure [Pa], speed of sound
    [m/s] and their derivatives with respect to h [per m]."""

    rho: float | np.ndarray
    p: float | np.ndarray
    a: float | np.ndarray
    drho_dh: float | np.ndarray
    dp_dh: float | np.ndarray
    da_dh: float | np.ndarray


H_FLOOR = -5004.0            # m, ambiance lower limit
H_CEILING = 81020.0          # m, ambiance upper limit (geopotential 80 km)
_R0 = 6356766.0              # m, US76 effective Earth radius for geopotential height
R_AIR = 287.05287            # J/(kg K), US76 R*/M0
KAPPA = 1.4                  # ratio of specific heats
_CELL = 200.0                # m, target interpolation cell length
_EPS_Z = 1e-7                # m, offset used to evaluate a layer's own formula at its ends

# US76 defining geopotential layer bases [m] and lapse rates [K/m] (Table 4 of the standard;
# ambiance splits the first layer at 0 m with its own rounded base pressure, so we do too).
_H_BASE = (-5000.0, 0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0)
_LAPSE = (-6.5e-3, -6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3)


def _geometric(H: float) -> float:
    return _R0 * H / (_R0 - H)


def _build():
    """Tabulate ambiance and build per-cell cubic coefficients for (ln p, ln rho, a)."""
    z_b = [H_FLOOR] + [_geometric(H) for H in _H_BASE[1:]] + [H_CEILING]
    lefts, widths, coef = [], [], []
    for k in range(len(z_b) - 1):
        lo, hi = z_b[k], z_b[k + 1]
        n = max(1, int(math.ceil((hi - lo) / _CELL)))
        z = np.linspace(lo, hi, n + 1)
        ze = z.copy()
        ze[0] = lo + (_EPS_Z if k > 0 else 0.0)
        ze[-1] = hi - (_EPS_Z if k < len(z_b) - 2 else 0.0)
        amb = _Ambiance(ze)
        T, g, p, rho, a = amb.temperature, amb.grav_accel, amb.pressure, amb.density, \
            amb.speed_of_sound
        dT = _LAPSE[k] * (_R0 / (_R0 + ze)) ** 2
        dlnp = -g / (R_AIR * T)
        dlnrho = dlnp - dT / T
        da = a * dT / (2.0 * T)
        ys = (np.log(p), np.log(rho), a)
        ds = (dlnp, dlnrho, da)
        for i in range(n):
            dz = z[i + 1] - z[i]
            row = []
            for y, d in zip(ys, ds):
                y0, y1, m0, m1 = y[i], y[i + 1], d[i] * dz, d[i + 1] * dz
                # cubic Hermite in s in [0, 1]: c0 + c1 s + c2 s^2 + c3 s^3
                row += [y0, m0, 3.0 * (y1 - y0) - 2.0 * m0 - m1, 2.0 * (y0 - y1) + m0 + m1]
            lefts.append(float(z[i]))
            widths.append(float(dz))
            coef.append(row)
    top = _Ambiance(H_CEILING)
    ceiling = (float(top.pressure[0]), float(top.density[0]), float(top.speed_of_sound[0]),
               R_AIR * float(top.temperature[0]) / float(top.grav_accel[0]))
    return lefts, widths, np.array(coef), ceiling


_LEFTS, _WIDTHS, _COEF, _CEIL = _build()
_LEFTS_ARR = np.array(_LEFTS)
_WIDTHS_ARR = np.array(_WIDTHS)
_CEIL_ARR = np.array(_CEIL)
# the tables of us76_point (cell left edges and widths, cubic coefficients, ceiling values)
TABLE = (_LEFTS_ARR, _WIDTHS_ARR, _COEF, _CEIL_ARR)


def us76_scalar(h: float) -> tuple[float, float, float, float, float, float]:
    """Fast scalar path: (rho, p, a, drho_dh, dp_dh, da_dh) at geometric altitude h [m].

    Used in the RK4 right-hand side; same numbers as :func:`us76` (both evaluate
    :func:`us76_point`).
    """
    if not (h >= H_FLOOR):  # also catches NaN
        raise AtmosphereError(
            f"altitude: {h!r} m out of range [{H_FLOOR:g}, inf) of the US76 model")
    return us76_point(h, _LEFTS_ARR, _WIDTHS_ARR, _COEF, _CEIL_ARR)


@njit
def us76_point(h, lefts, widths, coef, ceil):
    """(rho, p, a, drho_dh, dp_dh, da_dh) at one geometric altitude h [m] (NaNs below H_FLOOR
    or for a NaN h: callers that accept input validate it first) from the cell table (``lefts``, ``widths``, ``coef`` of the Hermite cubics of ln p, ln rho, a) and
    the isothermal continuation above the ceiling (``ceil`` = p, rho, a, scale height there).
    The one evaluation of the model (compiled: the guidance core calls it from its kernels)."""
    if not h >= lefts[0]:                 # below the floor, or NaN: no atmosphere (NaNs)
        return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan
    if h > H_CEILING:
        e = math.exp(-(h - H_CEILING) / ceil[3])
        p = ceil[0] * e
        rho = ceil[1] * e
        return rho, p, ceil[2], -rho / ceil[3], -p / ceil[3], 0.0
    i = np.searchsorted(lefts, h, side="right") - 1
    if i >= lefts.size:
        i = lefts.size - 1
    w = widths[i]
    s = (h - lefts[i]) / w
    c = coef[i]
    lnp = c[0] + s * (c[1] + s * (c[2] + s * c[3]))
    dlnp = (c[1] + s * (2.0 * c[2] + 3.0 * s * c[3])) / w
    lnr = c[4] + s * (c[5] + s * (c[6] + s * c[7]))
    dlnr = (c[5] + s * (2.0 * c[6] + 3.0 * s * c[7])) / w
    a = c[8] + s * (c[9] + s * (c[10] + s * c[11]))
    da = (c[9] + s * (2.0 * c[10] + 3.0 * s * c[11])) / w
    p = math.exp(lnp)
    rho = math.exp(lnr)
    return rho, p, a, rho * dlnr, p * dlnp, da


@njit
def _us76_many(h, lefts, widths, coef, ceil):
    """:func:`us76_point` at every entry of the 1-D array h: six arrays."""
    n = h.size
    out = np.empty((6, n))
    for k in range(n):
        v = us76_point(h[k], lefts, widths, coef, ceil)
        for j in range(6):
            out[j, k] = v[j]
    return out


def us76(h) -> Atmosphere:
    """US76 density, pressure, speed of sound and their d/dh at geometric altitude h [m].

    Vectorised: ``h`` may be a float (floats returned) or an array of any shape (arrays of the
    same shape returned). Raises :class:`AtmosphereError` for h < -5,004 m or non-finite h.
    """
    arr = np.asarray(h, dtype=float)
    if arr.ndim == 0:
        return Atmosphere(*us76_scalar(float(arr)))
    bad = ~(arr >= H_FLOOR)
    if bad.any() or np.isinf(arr).any():
        v = arr[bad | np.isinf(arr)].flat[0]
        raise AtmosphereError(
            f"altitude: {v!r} m out of range [{H_FLOOR:g}, inf) of the US76 model")
    out = _us76_many(np.array(arr, dtype=float).ravel(), _LEFTS_ARR, _WIDTHS_ARR, _COEF,
                     _CEIL_ARR).reshape((6,) + arr.shape)
    return Atmosphere(*out)


def us76_reference(h) -> Atmosphere:
    """Direct (slow) ``ambiance`` evaluation inside its range, with the layer-equation
    derivatives (no interpolation); for tests and benchmarks only."""
    arr = np.atleast_1d(np.asarray(h, dtype=float))
    if (arr < H_FLOOR).any() or (arr > H_CEILING).any():
        raise AtmosphereError(
            f"altitude: reference only on [{H_FLOOR:g}, {H_CEILING:g}] m")
    amb = _Ambiance(arr)
    H = _R0 * arr / (_R0 + arr)
    k = np.clip(np.searchsorted(np.array(_H_BASE), H, side="right") - 1, 0, len(_LAPSE) - 1)
    dT = np.array(_LAPSE)[k] * (_R0 / (_R0 + arr)) ** 2
    T, g, rho, p, a = amb.temperature, amb.grav_accel, amb.density, amb.pressure, \
        amb.speed_of_sound
    dp = -rho * g
    drho = rho * (-g / (R_AIR * T) - dT / T)
    da = a * dT / (2.0 * T)
    return Atmosphere(rho, p, a, drho, dp, da)
