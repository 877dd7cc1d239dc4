"""Equations of motion of the truth simulation (paper Eqs. 1, 3, 9, 10, 43-45), launch
inertial frame, SI.

    R' = V
    V' = g(R) + (T - A) 1_b / m + N 1_n / m                                   (Eqs. 1, 3)
    m' = -throttle T1_vac / c1 - [RL10 on] T2_vac / c2

* thrust along the body axis 1_b, per engine: T = T_vac - A_e p_a(h) (Eq. 1): SSME
  T1 = throttle T1_vac - A_e1 p_a, RL10s (while on) T2 = T2_vac - A_e2 p_a;
* RL10s shut down for good when the altitude first reaches h_RL10 (Eq. 9, "off above");
* acceleration limit (Eq. 10): the SSME throttle is solved so that (T - A)/m = a_bar exactly,
  pressure term included: throttle = (a_bar m + A + A_e1 p_a - T2) / T1_vac, clamped to [0, 1];
  the simulator switches to that mode at the located onset event;
* aerodynamics (Eqs. 43-45): V_r = V - omega_e x R - V_w, q = rho |V_r|^2 / 2,
  M = |V_r| / a_s, alpha = angle between 1_b and V_r (total angle of attack, in [0, pi]),
  A = q S C_A along -1_b, N = q S C_N along 1_n = unit(1_b x (1_b x 1_Vr))
  = unit(cos(alpha) 1_b - 1_Vr). 1_n is minus the crossflow direction (the component of V_r
  normal to the body), so for alpha > 0 (C_N > 0) N pushes the body toward the side its nose
  points relative to V_r, i.e. it acts as lift; N = 0 for V_r = 0 or alpha = 0;
* altitude h = |R| - r_e (spherical Earth, as the paper).

The thrust dispersion factor of the case multiplies T1_vac and T2_vac (and the mass flow when
``case.mass_flow_scales``). The case's optional dispersion hooks (all 1 by default, see
:mod:`vehicle_sim.cases`): ``isp_factor`` divides the mass flows, ``ca_scale`` / ``cn_scale``
scale C_A / C_N (:class:`~vehicle_sim.aero.ScaledAero`), ``density_scale`` multiplies rho in q.
The force assembly (V_r, q, M, alpha, A, N, 1_n) is written once, :func:`eq45_air` and
:func:`eq45_forces`, run on floats by ``Dynamics.rhs`` and compiled over arrays by
``aero_state`` / ``aero_forces`` (vectorised; the loop ``_aero_many`` is also called by
the guidance core's compiled nodal models).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import gravity as _gravity
from .aero import AeroCoefficients, AeroModel, ScaledAero, aero_point, default_aero, scaled
from .atmosphere import (H_FLOOR, TABLE, Atmosphere, AtmosphereError, us76_point,
                         us76_scalar)
from .cases import CaseConfig, case as _case
from .jit import njit
from .winds import WindModel, make_wind

__all__ = ["DynamicsError", "DynamicsOptions", "Dynamics", "AeroForces", "aero_forces",
           "aero_state", "eq45_air", "eq45_forces", "Aux"]


class DynamicsError(ValueError):
    """Bad dynamics option or input (one line naming the field)."""


@dataclass(frozen=True)
class DynamicsOptions:
    """Model switches (defaults = the paper's truth model). For tests: gravity ``none`` or
    ``linear``, aero off, ambient pressure off (vacuum thrust), throttle limit or RL10 cutoff
    off."""

    gravity: str = "inverse-square"      # 'none' | 'inverse-square' | 'linear'
    j2: float | None = None              # None: vehicle.j2 (inverse-square only)
    aero: bool = True                    # aerodynamic forces A and N
    pressure: bool = True                # A_e p_a thrust loss
    accel_limit: bool = True             # Eq. 10 throttling
    rl10_cutoff: bool = True             # Eq. 9

    def __post_init__(self):
        if self.gravity not in _gravity.MODELS:
            raise DynamicsError(
                f"options.gravity: {self.gravity!r} not one of {', '.join(_gravity.MODELS)}")
        if self.j2 is not None and (isinstance(self.j2, bool)
                                    or not isinstance(self.j2, (int, float))
                                    or not (0.0 <= self.j2 <= 1e-2)):
            raise DynamicsError(f"options.j2: {self.j2!r} out of range [0, 0.01] (or None)")
        for name in ("aero", "pressure", "accel_limit", "rl10_cutoff"):
            if not isinstance(getattr(self, name), bool):
                raise DynamicsError(f"options.{name}: expected true or false")


class Aux(NamedTuple):
    """Derived quantities at one state (floats)."""

    altitude: float
    mach: float
    dynamic_pressure: float
    angle_of_attack: float
    axial_force: float          # A [N]
    normal_force: float         # N [N]
    ssme_thrust: float          # T1 [N]
    rl10_thrust: float          # T2 [N]
    throttle: float
    throttle_required: float    # throttle that gives (T - A)/m = a_bar exactly
    axial_acceleration: float   # (T - A)/m [m/s^2]


class AeroForces(NamedTuple):
    """Eqs. 43-45 at one or many states."""

    A: float | np.ndarray         # axial force [N] (acts along -1_b)
    N: float | np.ndarray         # normal force [N] (acts along +1_n)
    one_n: np.ndarray             # unit normal-force direction 1_n (zero where undefined)
    alpha: float | np.ndarray     # total angle of attack [rad]
    mach: float | np.ndarray
    q: float | np.ndarray         # dynamic pressure [Pa]
    V_r: np.ndarray               # air-relative velocity [m/s]


def eq45_air(x, y, z, vx, vy, vz, wx, wy, wz, ox, oy, oz, bx, by, bz, half_rho, a_s):
    """The air-relative part of Eqs. 43-45 at position (x, y, z), inertial velocity (vx, vy,
    vz), wind (wx, wy, wz), Earth rate (ox, oy, oz) and unit body axis (bx, by, bz), floats:
    V_r = V - omega_e x R - V_w, q = half_rho |V_r|^2 (``half_rho`` = rho/2 times any density
    factor), M = |V_r| / a_s and alpha = angle(1_b, V_r). No branches (masks are 0/1
    factors). Returns (cx, cy, cz, sin alpha, alpha, mach, q, rx, ry, rz): c = cos(alpha) 1_b
    - 1_Vr = 1_b x (1_b x 1_Vr), |c| = sin(alpha); V_r = (rx, ry, rz).

    The one implementation: the truth's RK4 right-hand side runs it as Python, the
    vectorised :func:`aero_state` compiled (the same IEEE operations, bit for bit)."""
    rx = vx - (oy * z - oz * y) - wx
    ry = vy - (oz * x - ox * z) - wy
    rz = vz - (ox * y - oy * x) - wz
    vr2 = rx * rx + ry * ry + rz * rz
    vr = math.sqrt(vr2)
    safe = vr + (vr2 <= 0.0)                      # vr, or 1 where V_r = 0 (then u = 0)
    ux, uy, uz = rx / safe, ry / safe, rz / safe
    c = bx * ux + by * uy + bz * uz               # cos(alpha)
    cx, cy, cz = c * bx - ux, c * by - uy, c * bz - uz   # 1_b x (1_b x 1_Vr)
    sa = math.sqrt(cx * cx + cy * cy + cz * cz)   # sin(alpha)
    alpha = math.atan2(sa, c) * (vr2 > 0.0)
    q = half_rho * vr2
    mach = vr / a_s
    return cx, cy, cz, sa, alpha, mach, q, rx, ry, rz


def eq45_forces(qS, CN, CA, cx, cy, cz, sa):
    """A = q S C_A, N = q S C_N and 1_n = c / |c| (zero where undefined: V_r = 0 or alpha = 0,
    where N is 0 too) from :func:`eq45_air`'s c and sin(alpha): (A, N, nx, ny, nz). The force
    on the vehicle is -A 1_b + N 1_n."""
    ok = sa > 1e-14
    inv = ok / (sa + (sa <= 1e-14))
    return qS * CA, qS * CN * ok, cx * inv, cy * inv, cz * inv


_eq45_air = njit(eq45_air)
_eq45_forces = njit(eq45_forces)


class Dynamics:
    """Scalar right-hand side of the truth model for one vehicle and case.

    ``rhs(t, y, b, rl10_on, limited)`` with y = (x, y, z, vx, vy, vz, m) floats and b the unit
    body axis (3 floats) returns (dy/dt as a 7-tuple, :class:`Aux`).
    """

    def __init__(self, vehicle, case_config: CaseConfig | None = None,
                 aero: AeroModel | None = None, wind: WindModel | None = None,
                 options: DynamicsOptions | None = None):
        self.vehicle = vehicle
        self.case = case_config if case_config is not None else _case(1)
        self.options = options if options is not None else DynamicsOptions()
        self.aero = aero if aero is not None else default_aero()
        cs = self.case
        if getattr(cs, "ca_scale", 1.0) != 1.0 or getattr(cs, "cn_scale", 1.0) != 1.0:
            self.aero = ScaledAero(self.aero, cs.ca_scale, cs.cn_scale)
        self._half_rho_k = 0.5 * getattr(cs, "density_scale", 1.0)   # q = (k rho) V_r^2 / 2
        if wind is None:
            wind = make_wind(self.case.wind_kind, self.case.wind_scale,
                             self.case.wind_direction_deg, vehicle=vehicle)
        self.wind = wind
        k, km = self.case.thrust_factor, self.case.mass_flow_factor
        self.T1 = k * vehicle.T1
        self.T2 = k * vehicle.T2
        ki = getattr(cs, "isp_factor", 1.0)
        self.mdot1 = km * vehicle.T1 / (vehicle.c1 * ki)
        self.mdot2 = km * vehicle.T2 / (vehicle.c2 * ki)
        self._g = _gravity.make_scalar(vehicle, self.options.gravity, self.options.j2)
        self._om = tuple(float(w) for w in vehicle.omega_vec)

    def rhs(self, t: float, s, b, rl10_on: bool, limited: bool):
        x, y, z, vx, vy, vz, m = s
        bx, by, bz = b
        veh = self.vehicle
        opt = self.options
        r = math.sqrt(x * x + y * y + z * z)
        h = r - veh.r_e
        gx, gy, gz = self._g(x, y, z)
        A = N = q = mach = alpha = 0.0
        nx = ny = nz = 0.0
        p = 0.0
        if opt.aero or opt.pressure:
            rho, p_a, a_s, _, _, _ = us76_scalar(h)
            if opt.pressure:
                p = p_a
            if opt.aero:
                wx, wy, wz = self.wind.velocity_scalar(x, y, z, t)
                ox, oy, oz = self._om
                cx, cy, cz, sa, alpha, mach, q, _, _, _ = eq45_air(
                    x, y, z, vx, vy, vz, wx, wy, wz, ox, oy, oz, bx, by, bz,
                    self._half_rho_k * rho, a_s)
                CN, CA = self.aero.cn_ca_scalar(alpha, mach, h)
                A, N, nx, ny, nz = eq45_forces(q * veh.S, CN, CA, cx, cy, cz, sa)
        if rl10_on:
            T2 = self.T2 - veh.Ae2 * p
            md2 = self.mdot2
        else:
            T2 = 0.0
            md2 = 0.0
        loss1 = veh.Ae1 * p                          # SSME pressure loss A_e1 p_a
        x_req = (veh.a_bar * m + A + loss1 - T2) / self.T1
        if limited:
            thr = 1.0 if x_req > 1.0 else (0.0 if x_req < 0.0 else x_req)
        else:
            thr = 1.0
        T1 = thr * self.T1 - loss1
        fa = (T1 + T2 - A) / m
        fn = N / m
        d = (vx, vy, vz,
             gx + fa * bx + fn * nx, gy + fa * by + fn * ny, gz + fa * bz + fn * nz,
             -thr * self.mdot1 - md2)
        return d, Aux(h, mach, q, alpha, A, N, T1, T2, thr, x_req, fa)


def aero_forces(R, V, body_axis, t, vehicle, aero: AeroModel | None = None,
                wind: WindModel | None = None) -> AeroForces:
    """Aerodynamic forces of Eqs. 43-45, vectorised over states (R, V, body_axis of shape (3,)
    or (n, 3), t scalar); the same model as :class:`Dynamics` (wind ``None`` = calm).

    Returns A, N, 1_n, alpha, mach, q, V_r (see :class:`AeroForces`); the force on the vehicle
    is -A 1_b + N 1_n.
    """
    return aero_state(R, V, body_axis, t, vehicle, aero, wind)[0]


def aero_state(R, V, body_axis, t, vehicle, aero: AeroModel | None = None,
               wind: WindModel | None = None):
    """(:class:`AeroForces`, :class:`~vehicle_sim.aero.AeroCoefficients`,
    :class:`~vehicle_sim.atmosphere.Atmosphere`) at the states: :func:`aero_forces` with the
    Eq. 46 coefficients and their partials and the US76 atmosphere it used (the guidance's
    collocation gradients need all three). One compiled loop over the states (US76, Eq. 45
    and Eq. 46 point evaluations, the same as the truth's RK4 right-hand side)."""
    aero = aero if aero is not None else default_aero()
    R = np.asarray(R, dtype=float)
    V = np.asarray(V, dtype=float)
    b = np.asarray(body_axis, dtype=float)
    for name, arr in (("R", R), ("V", V), ("body_axis", b)):
        if arr.shape[-1:] != (3,) or not np.all(np.isfinite(arr)):
            raise DynamicsError(f"{name}: expected finite vector(s) of shape (3,) or (n, 3)")
    R, V, b = np.broadcast_arrays(R, V, b)
    bn = np.linalg.norm(b, axis=-1, keepdims=True)
    if np.any(bn < 1e-9):
        raise DynamicsError("body_axis: expected a non-zero vector")
    b = b / bn
    Vw = wind.velocity(R, t) if wind is not None else np.zeros(3)
    Vw = np.broadcast_to(Vw, R.shape)
    shape = R.shape[:-1]
    # writable C-ordered copies: one compiled specialisation whatever the inputs' layout
    flat = [np.array(np.reshape(a, (-1, 3)), dtype=float, order="C") for a in (R, V, b, Vw)]
    out = _aero_many(*flat, np.asarray(vehicle.omega_vec, dtype=float), float(vehicle.r_e),
                     float(vehicle.S), *TABLE, *aero.tables())
    h_min = float(out[0].min()) if out.shape[1] else 0.0
    if not h_min >= H_FLOOR:
        raise AtmosphereError(
            f"altitude: {h_min!r} m out of range [{H_FLOOR:g}, inf) of the US76 model")
    cols = [c.reshape(shape) for c in out]
    atm = Atmosphere(*cols[ROW_ATM:ROW_COEF])
    co = AeroCoefficients(*cols[ROW_COEF:ROW_EQ45])
    A, N, nx, ny, nz, alpha, mach, q, rx, ry, rz = cols[ROW_EQ45:AERO_ROWS]
    Vr = np.stack((rx, ry, rz), axis=-1)
    one_n = np.stack((nx, ny, nz), axis=-1)
    if R.ndim == 1:
        return (AeroForces(float(A), float(N), one_n, float(alpha), float(mach), float(q), Vr),
                AeroCoefficients(*(float(c) for c in co)), Atmosphere(*(float(c) for c in atm)))
    return AeroForces(A, N, one_n, alpha, mach, q, Vr), co, atm


# The rows of _aero_many's output, by name (compiled callers read them by these constants):
# h, the US76 values (Atmosphere's fields in order), the Eq. 46 coefficients
# (AeroCoefficients' fields in order), the Eq. 45 quantities (EQ45_FIELDS in order)
EQ45_FIELDS = ("A", "N", "nx", "ny", "nz", "alpha", "mach", "q", "rx", "ry", "rz")
ROW_H, ROW_ATM, ROW_COEF, ROW_EQ45 = 0, 1, 7, 14
AERO_ROWS = ROW_EQ45 + len(EQ45_FIELDS)
ROW_RHO, ROW_P, ROW_A_SOUND, ROW_DRHO_DH, ROW_DP_DH, ROW_DA_DH = (
    ROW_ATM + Atmosphere._fields.index(f)
    for f in ("rho", "p", "a", "drho_dh", "dp_dh", "da_dh"))
ROW_CA, ROW_DCA_DALPHA, ROW_DCA_DM, ROW_DCA_DH = (
    ROW_COEF + AeroCoefficients._fields.index(f)
    for f in ("CA", "dCA_dalpha", "dCA_dM", "dCA_dh"))
ROW_AXIAL, ROW_NORMAL, ROW_N1N, ROW_ALPHA, ROW_MACH, ROW_Q, ROW_VR = (
    ROW_EQ45 + EQ45_FIELDS.index(f) for f in ("A", "N", "nx", "alpha", "mach", "q", "rx"))


@njit
def _aero_many(R, V, b, Vw, om, r_e, S, lefts, widths, coef, ceil, breaks, flat, h_min,
               h_max, cn_scale, ca_scale):
    """Per state (rows, named by the ROW_ constants above): h, the six US76 values, the
    seven Eq. 46 coefficients (scaled), and (A, N, nx, ny, nz, alpha, mach, q, rx, ry, rz)
    of Eq. 45: (AERO_ROWS, n). A state below the atmosphere's floor gets h only (the caller
    raises)."""
    n = R.shape[0]
    out = np.zeros((AERO_ROWS, n))
    for i in range(n):
        x, y, z = R[i, 0], R[i, 1], R[i, 2]
        h = np.sqrt(x * x + y * y + z * z) - r_e            # as Dynamics.rhs
        out[ROW_H, i] = h
        if not h >= H_FLOOR:
            continue
        atm = us76_point(h, lefts, widths, coef, ceil)
        air = _eq45_air(x, y, z, V[i, 0], V[i, 1], V[i, 2], Vw[i, 0], Vw[i, 1], Vw[i, 2],
                        om[0], om[1], om[2], b[i, 0], b[i, 1], b[i, 2], 0.5 * atm[0], atm[2])
        cx, cy, cz, sa, alpha, mach, q, rx, ry, rz = air
        c = scaled(aero_point(alpha, mach, h, breaks, flat, h_min, h_max), cn_scale, ca_scale)
        A, N, nx, ny, nz = _eq45_forces(q * S, c[0], c[1], cx, cy, cz, sa)
        for j in range(6):
            out[ROW_ATM + j, i] = atm[j]
        for j in range(7):
            out[ROW_COEF + j, i] = c[j]
        res = (A, N, nx, ny, nz, alpha, mach, q, rx, ry, rz)     # EQ45_FIELDS
        for j in range(11):
            out[ROW_EQ45 + j, i] = res[j]
    return out
