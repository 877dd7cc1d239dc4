"""Horizontal wind profiles, expressed in the launch inertial frame (paper Eq. 45).

The wind is steady and horizontal relative to the rotating Earth: at position R its
Earth-relative velocity is ``V_w = s(h) [d_e 1_east + d_n 1_north]`` with h = |R| - r_e, the
local unit vectors at R (1_up = R/r, 1_east = unit(k x 1_up) with k the Earth spin axis,
1_north = 1_up x 1_east) and (d_e, d_n) the unit vector the wind blows *toward*. Because east
and north are computed at the current R in the inertial frame, the Earth's rotation since t = 0
is accounted for; the air-relative velocity is V_r = V - omega_e x R - V_w (Eq. 45).
``direction_deg`` follows the meteorological convention: the direction the wind blows FROM,
clockwise from north (270 = a westerly, blowing toward the east).

Kinds (see docs/MODELS.md for the sources):
* ``none``  : no wind;
* ``ksc``   : an approximation of the annual mean scalar wind profile at Kennedy Space Center
              (westerly, jet-stream maximum about 26 m/s near 12 km), after the KSC upper-air
              wind statistics of NASA TM-4511 / NASA-HDBK-1001 (documented approximation, not
              the tabulated data);
* ``shear`` : a synthetic jet "invented for this study" like the paper's: 90 m/s at 12 km,
              Gaussian with 2.5 km width (peak shear about 29 m/s per km).
Profiles are monotone cubic (PCHIP) in altitude, so speed and d speed/dh are continuous.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import PchipInterpolator

from .jit import njit

__all__ = ["WindError", "WindModel", "make_wind", "KINDS"]

KINDS = ("none", "ksc", "shear")

# KSC annual-mean scalar wind [m/s] vs geometric altitude [km] (approximation, westerly).
_KSC_KM = (0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 25.0,
           30.0, 40.0, 50.0)
_KSC_MS = (3.0, 6.0, 8.0, 11.0, 15.0, 19.0, 23.0, 26.0, 24.0, 17.0, 10.0, 6.0, 4.0, 3.0,
           3.0, 1.5, 0.0)
_KSC_TOP = _KSC_MS[-1]       # held above the last altitude
# Synthetic shear jet: s(h) = V_JET exp(-((h - H_JET)/W_JET)^2).
V_JET, H_JET, W_JET = 90.0, 12000.0, 2500.0
_DEFAULT_DIR = {"none": 270.0, "ksc": 270.0, "shear": 270.0}


class WindError(ValueError):
    """Unknown wind kind or bad wind parameter."""


# kinds in the compiled point evaluations
_CALM, _SHEAR, _PCHIP = 0, 1, 2


class WindModel:
    """Steady horizontal wind: ``speed(h)``, ``dspeed_dh(h)``, ``velocity(R, t)`` and its
    position Jacobian ``jacobian(R, t)``; every path evaluates the compiled point functions
    :func:`speed_point` / :func:`velocity_point` (``args`` are their model arguments)."""

    def __init__(self, kind: str, scale: float, direction_deg: float, r_e: float,
                 spin_axis: np.ndarray):
        self.kind, self.scale, self.direction_deg = kind, scale, direction_deg
        self.r_e = float(r_e)
        k = np.asarray(spin_axis, dtype=float) / np.linalg.norm(spin_axis)
        self._k = (float(k[0]), float(k[1]), float(k[2]))
        d = math.radians(direction_deg)
        self._de, self._dn = -math.sin(d), -math.cos(d)  # blowing toward
        breaks, rows = np.zeros(2), np.zeros((1, 4))
        if kind == "ksc":
            pc = PchipInterpolator(np.array(_KSC_KM) * 1000.0, np.array(_KSC_MS))
            breaks = np.array(pc.x, dtype=float)
            rows = np.ascontiguousarray(np.asarray(pc.c, dtype=float).T)   # (c3, c2, c1, c0)
        self.calm = kind == "none" or scale == 0.0
        code = _CALM if self.calm else (_SHEAR if kind == "shear" else _PCHIP)
        self.args = (code, float(scale), self._de, self._dn) + self._k + (self.r_e, breaks, rows)

    def speed(self, h):
        """Wind speed [m/s] (already multiplied by ``scale``) at altitude h [m]; vectorised."""
        return self._speed(h)[0]

    def dspeed_dh(self, h):
        """d speed / dh [1/s]; vectorised."""
        return self._speed(h)[1]

    def _speed(self, h):
        harr = np.asarray(h, dtype=float)
        if harr.ndim == 0:
            return self.speed_scalar(float(harr))
        out = [self.speed_scalar(float(x)) for x in harr.ravel()]
        return (np.array([o[0] for o in out]).reshape(harr.shape),
                np.array([o[1] for o in out]).reshape(harr.shape))

    def speed_scalar(self, h: float) -> tuple[float, float]:
        """(speed, d speed/dh) at altitude h [m], floats."""
        a = self.args
        return speed_point(float(h), a[0], a[1], a[8], a[9])

    def velocity_scalar(self, x: float, y: float, z: float, t: float = 0.0):
        """Wind vector (3 floats) in the launch inertial frame at R = (x, y, z); see module doc.
        ``t`` is accepted for the interface; the profile is steady."""
        if self.calm:
            return 0.0, 0.0, 0.0
        return velocity_point(float(x), float(y), float(z), *self.args)

    def velocity(self, R, t: float = 0.0) -> np.ndarray:
        """Wind velocity V_w [m/s] in the launch inertial frame at R, shape (3,) or (n, 3)."""
        R = _positions(R)
        if R.ndim == 1:
            return np.array(self.velocity_scalar(*(float(c) for c in R), t))
        return _velocity_many(np.ascontiguousarray(R.reshape(-1, 3)), *self.args).reshape(R.shape)

    def jacobian(self, R, t: float = 0.0, h: float = 1.0) -> np.ndarray:
        """dV_w/dR at the positions R (n, 3) by central differences of :meth:`velocity` with
        step ``h`` [m] in each coordinate: (n, 3, 3), J[n, i, j] = dV_w,i / dR_j [1/s]."""
        R = _positions(R).reshape(-1, 3)
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not 0.0 < h < 1e6:
            raise WindError(f"h: {h!r} out of range (0, 1e6) m")
        return _velocity_jacobian(np.ascontiguousarray(R), float(h), *self.args)


def _positions(R) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape[-1:] != (3,) or not np.all(np.isfinite(R)):
        raise WindError("R: expected finite position vector(s) of shape (3,) or (n, 3)")
    return R


@njit
def speed_point(h, code, scale, breaks, rows):
    """(speed [m/s], d speed / dh [1/s]) at altitude h [m]: the jet of the shear kind, the
    PCHIP rows (c3, c2, c1, c0) on ``breaks`` of the KSC profile (held at its ends)."""
    if code == _CALM:
        return 0.0, 0.0
    if not h == h:             # NaN: no table row (the jet gives NaN by itself)
        return math.nan, math.nan
    if code == _SHEAR:
        u = (h - H_JET) / W_JET
        s = scale * V_JET * math.exp(-u * u)
        return s, -2.0 * u / W_JET * s
    if h <= breaks[0]:
        h = breaks[0]
    if h >= breaks[-1]:
        return scale * _KSC_TOP, 0.0
    i = np.searchsorted(breaks, h, side="right") - 1
    c3, c2, c1, c0 = rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3]
    x = h - breaks[i]
    return (scale * (c0 + x * (c1 + x * (c2 + x * c3))),
            scale * (c1 + x * (2.0 * c2 + 3.0 * x * c3)))


@njit
def velocity_point(x, y, z, code, scale, de, dn, kx, ky, kz, r_e, breaks, rows):
    """Wind vector (3 floats) in the launch inertial frame at R = (x, y, z) [m] (module
    docstring): speed s(|R| - r_e) toward (d_e, d_n) in the local east / north at R."""
    if code == _CALM:
        return 0.0, 0.0, 0.0
    r = math.sqrt(x * x + y * y + z * z)
    s = speed_point(r - r_e, code, scale, breaks, rows)[0]
    if s == 0.0:
        return 0.0, 0.0, 0.0
    ux, uy, uz = x / r, y / r, z / r
    ex, ey, ez = ky * uz - kz * uy, kz * ux - kx * uz, kx * uy - ky * ux
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    if en < 1e-12:  # at a pole east is undefined: no horizontal wind direction
        return 0.0, 0.0, 0.0
    ex, ey, ez = ex / en, ey / en, ez / en
    nx, ny, nz = uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex
    de, dn = de * s, dn * s
    return de * ex + dn * nx, de * ey + dn * ny, de * ez + dn * nz


@njit
def _velocity_many(R, code, scale, de, dn, kx, ky, kz, r_e, breaks, rows):
    out = np.empty(R.shape)
    for i in range(R.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = velocity_point(
            R[i, 0], R[i, 1], R[i, 2], code, scale, de, dn, kx, ky, kz, r_e, breaks, rows)
    return out


@njit
def _velocity_jacobian(R, h, code, scale, de, dn, kx, ky, kz, r_e, breaks, rows):
    J = np.zeros((R.shape[0], 3, 3))
    if code == _CALM:
        return J
    for i in range(R.shape[0]):
        for j in range(3):
            p = R[i].copy()
            m = R[i].copy()
            p[j] += h
            m[j] -= h
            vp = velocity_point(p[0], p[1], p[2], code, scale, de, dn, kx, ky, kz, r_e,
                                breaks, rows)
            vm = velocity_point(m[0], m[1], m[2], code, scale, de, dn, kx, ky, kz, r_e,
                                breaks, rows)
            for c in range(3):
                J[i, c, j] = (vp[c] - vm[c]) / (2 * h)
    return J


def make_wind(kind: str, scale: float = 1.0, direction_deg: float | None = None,
              vehicle=None) -> WindModel:
    """Build a wind model. ``kind`` in ``none|ksc|shear``; ``scale`` multiplies the speed
    (0..5); ``direction_deg`` = direction the wind comes from, clockwise from north
    (default 270, westerly). ``vehicle`` supplies r_e and the launch latitude (spin axis);
    default: the X-33 file."""
    if kind not in KINDS:
        raise WindError(f"wind: unknown kind {kind!r} (allowed: {', '.join(KINDS)})")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) \
            or not math.isfinite(scale) or not (0.0 <= scale <= 5.0):
        raise WindError(f"wind scale: {scale!r} out of range [0, 5]")
    if direction_deg is None:
        direction_deg = _DEFAULT_DIR[kind]
    if isinstance(direction_deg, bool) or not isinstance(direction_deg, (int, float)) \
            or not math.isfinite(direction_deg) or not (-360.0 <= direction_deg <= 360.0):
        raise WindError(f"wind direction_deg: {direction_deg!r} out of range [-360, 360]")
    if vehicle is None:
        from .vehicle import load_vehicle
        vehicle = load_vehicle()
    lat = vehicle.latitude
    return WindModel(kind, float(scale), float(direction_deg), vehicle.r_e,
                     np.array([math.sin(lat), 0.0, math.cos(lat)]))
