"""Atmospheric collocation terms (Sec. II.D: Eqs. 4, 15, 20, 35-40, 42; PAPER_NOTES 8).

The piecewise-constant p_V, q_V, q_R of interval i are the averages of their values at the
interval's two end nodes, evaluated along the trajectory of the last outer iteration with
the phase of interval i (so t_co and t_a nodes carry two values). Option (not in the paper,
``collocation='linear'``): the terms vary linearly between the two nodal values instead;
the propagation stays closed form (:mod:`.vacuum`). Models are imported from
vehicle_sim (never re-implemented): US76 atmosphere (rho, p, a and d/dh), the Eq. 46 aero
coefficients with partials, the wind profile, the force assembly of Eqs. 43-45 and the
gravity model; at the nodes they run as their compiled point evaluations in one loop
(:func:`_nodal_fields`: ``dynamics._aero_many``, the loop of ``aero_state``, and
``gravity.central_point``), the wind velocity and its Jacobian by the compiled wind model
before it, the J2 term by the Python gravity model.

With 1_b = 1_p (Eq. 17), P.N 1_n = 0 identically (1_n is normal to 1_b), so

  off the limit (phases 1, 2):   H_atmos = -|P| (A + A_e p_a) / m + P.g_c
  on the limit (Eq. 39):          H_atmos = P.g_c - lambda_m (A + A_e1 p_a) / c1
                                  (the axial force moves into the throttle, so it enters the
                                  mass flow (a_bar m + A + A_e1 p_a)/c1, not p_V; Eq. 40)

with g_c = g(R) + omega^2 R the gravity compensation of Eq. 4 (zero for 'linear' gravity),
A_e = A_e1 + A_e2 before RL10 cutoff and A_e1 after. Hence (Eq. 20)

  p_V = [-(A + A_e p_a) 1_b + N 1_n] / m + g_c     (axial terms deleted on the limit)
  q_V = -dH_atmos/dV = kappa dA/dV
  q_R =  dH_atmos/dR = -kappa (dA/dR + A_e p_a'(h) 1_R) + (dg_c/dR)^T P
  kappa = |P| / m off the limit, lambda_m / c1 on it,

with A = q S C_A(alpha, M, h), q = rho |V_r|^2 / 2, M = |V_r| / a(h), cos(alpha) = 1_b.1_Vr,
V_r = V - omega_e x R - V_w(R):
  dA/dV_r = S [C_A rho V_r + q (C_A,alpha dalpha/dV_r + C_A,M 1_Vr / a)],
  dalpha/dV_r = -(1_b - cos(alpha) 1_Vr) / (|V_r| sin(alpha)),
  dA/dR = omega_e x dA/dV_r - (dV_w/dR)^T dA/dV_r
          + S [rho'(h) |V_r|^2 C_A / 2 + q (C_A,h - C_A,M M a'(h)/a)] 1_R.
The wind's position Jacobian dV_w/dR is taken by central differences of the wind model
(``WindModel.jacobian``, compiled with the profile); everything else is analytic.
The homotopy of Eq. 42 filters every collocation quantity with the same gain x.
"""
from __future__ import annotations

import functools

import numpy as np

from vehicle_sim import gravity as vs_gravity
from vehicle_sim.aero import ScaledAero, default_aero
from vehicle_sim.atmosphere import H_FLOOR, AtmosphereError
from vehicle_sim.gravity import central_point
from vehicle_sim.dynamics import (ROW_A_SOUND, ROW_ALPHA, ROW_AXIAL, ROW_CA, ROW_DA_DH,
                                  ROW_DCA_DALPHA, ROW_DCA_DH, ROW_DCA_DM, ROW_DP_DH,
                                  ROW_DRHO_DH, ROW_H, ROW_MACH, ROW_N1N, ROW_NORMAL, ROW_P,
                                  ROW_Q, ROW_RHO, ROW_VR, DynamicsError, _aero_many)
from vehicle_sim.winds import make_wind

from vehicle_sim.jit import njit

from .grid import SUBSTEPS, _monitor_points, _monitor_values, monitor_points
from .slopes import KINK_BLEND_M, _KINKS, continuous_slopes  # noqa: F401 (re-exported)
from .slopes import MODEL, RL10Exit, _blend_many
from .equidistribution import ALPHA_FLOOR, EXPONENT
from .segments import PH_LIMIT, _node_move, aero_pv, phase_drag
from .terminal import _dot
from .vacuum import coll_arrays


@njit
def _drag_gradients(Vr, b, one_r, alpha, q, mach, CA, dCA_dM, dCA_da, dCA_dh, rho, a, drho,
                    da, om, S):
    """(dA/dV_r, dA/dR without the wind term) at each point, SI (module docstring):
    dA/dV_r = S [C_A rho V_r + q (C_A,M 1_Vr / a - C_A,alpha (1_b - cos(alpha) 1_Vr) /
    (|V_r| sin(alpha)))] (zero at rest; the alpha term only where sin(alpha) > 1e-12),
    dA/dR = omega_e x dA/dV_r + S [rho' |V_r|^2 C_A / 2 + q (C_A,h - C_A,M M a'/a)] 1_R."""
    n = Vr.shape[0]
    g_u = np.zeros((n, 3))
    g_R = np.empty((n, 3))
    for i in range(n):
        s = np.sqrt(Vr[i, 0] ** 2 + Vr[i, 1] ** 2 + Vr[i, 2] ** 2)
        moving = s > 1e-9
        ss = s if moving else 1.0
        ca, sa = np.cos(alpha[i]), np.sin(alpha[i])
        ok_a = moving and sa > 1e-12
        fac = q[i] * dCA_da[i] / (ss * sa) if ok_a else 0.0
        if moving:
            for j in range(3):
                u = Vr[i, j] / ss
                g_u[i, j] = S * ((CA[i] * rho[i]) * Vr[i, j] + (q[i] * dCA_dM[i] / a[i]) * u
                                 - fac * (b[i, j] - ca * u))
        dA_dh = S * (0.5 * drho[i] * s * s * CA[i]
                     + q[i] * (dCA_dh[i] - dCA_dM[i] * mach[i] * da[i] / a[i]))
        g_R[i, 0] = om[1] * g_u[i, 2] - om[2] * g_u[i, 1] + dA_dh * one_r[i, 0]
        g_R[i, 1] = om[2] * g_u[i, 0] - om[0] * g_u[i, 2] + dA_dh * one_r[i, 1]
        g_R[i, 2] = om[0] * g_u[i, 1] - om[1] * g_u[i, 0] + dA_dh * one_r[i, 2]
    return g_u, g_R


_EMPTY3 = np.zeros((0, 3))
_EMPTY33 = np.zeros((0, 3, 3))
# aero tables for the gravity-only call (atmosphere off: never read)
_NO_AERO = (np.zeros(2), np.zeros((1, 2)), 0.0, 1.0, 1.0, 1.0)


@njit
def _nodal_fields(R_nd, V_nd, P_nd, Vw, Jw, g_in, gP_in, grav, atmos, n_req, n_grad, r_s,
                  v_s, W_s, g_s, mu, om, r_e, S, kinks, blend, lefts, widths, coef, ceil, breaks,
                  flat, h_min, h_max, cn_scale, ca_scale):
    """The nodal quantities of :meth:`CollocationTerms.nodal` (nondimensional; module
    docstring) at the points (rows), in one compiled loop:

    (A, N 1_n, dA/dV, dA/dR, p_a [Pa], dp_a/dh [Pa/m], g_c, (dg_c/dR)^T P, 1_R, status,
    bad value), nondimensional but for the two pressures (the caller scales them).

    The models are vehicle_sim's (``dynamics._aero_many``: US76, Eq. 45, Eq. 46 at each
    point, as ``aero_state``), the slopes blended near the US76 boundaries
    (:func:`.slopes.blend_point`; n_grad <= n_req), the drag gradients of
    :func:`_drag_gradients`.
    ``Vw`` the wind velocity at the points [m/s] (no rows: calm), ``Jw`` its position
    Jacobian at the first rows (no rows: none); ``grav`` 0 no gravity compensation
    ('linear'), 1 inverse square, 2 the given gravity ``g_in`` [m/s^2] and nondimensional
    (dg/dR)^T P ``gP_in`` (J2); both get the omega^2 R terms of Eq. 4 here; ``atmos`` False:
    gravity terms only. Only the first ``n_grad`` rows get the gravity terms, the
    pressure slope and the drag gradients (the others, the monitor's points, need the
    forces A, N 1_n, p_a alone: zeros there).
    status: 0 ok; 1 a non-finite input or R = 0 (bad = 0, 1, 2 for R, V, P); 2 a zero
    costate (no body axis); 3 a point below the US76 floor (bad = its altitude [m]); each
    among the first ``n_req`` rows; 4 one of these after them (those rows' fields are then
    not usable, the others are)."""
    n = R_nd.shape[0]
    A = np.zeros(n)
    N1n = np.zeros((n, 3))
    gV = np.zeros((n, 3))
    gR = np.zeros((n, 3))
    pa = np.zeros(n)
    dpa = np.zeros(n)
    gc = np.zeros((n, 3))
    GP = np.zeros((n, 3))
    one_r = np.empty((n, 3))
    R = R_nd * r_s
    V = V_nd * v_s
    status = 0
    for i in range(n):
        for f, X in enumerate((R, V, P_nd)):
            ok = np.isfinite(X[i, 0]) and np.isfinite(X[i, 1]) and np.isfinite(X[i, 2])
            if f == 0:
                ok = ok and R[i, 0] ** 2 + R[i, 1] ** 2 + R[i, 2] ** 2 > 0.0
            if not ok:
                if i < n_req:
                    return A, N1n, gV, gR, pa, dpa, gc, GP, one_r, 1, float(f)
                status = 4
    w2 = mu / r_e ** 3
    for i in range(n):
        r = np.sqrt(R[i, 0] * R[i, 0] + R[i, 1] * R[i, 1] + R[i, 2] * R[i, 2])
        for c in range(3):
            one_r[i, c] = R[i, c] / r
        if i >= n_grad:
            continue
        if grav == 0:
            continue
        if grav == 1:
            # the vehicle_sim gravity model (inverse square, no J2) and, nondimensional,
            # (dg/dR)^T P = (3 (1_R.P) 1_R - P) / r^3
            g = central_point(R[i, 0], R[i, 1], R[i, 2], mu)
            x, y, z = R_nd[i, 0], R_nd[i, 1], R_nd[i, 2]
            rn = np.sqrt(x * x + y * y + z * z)
            ux, uy, uz = x / rn, y / rn, z / rn
            rp = ux * P_nd[i, 0] + uy * P_nd[i, 1] + uz * P_nd[i, 2]
            u = (ux, uy, uz)
            gP = ((3.0 * rp * u[0] - P_nd[i, 0]) / rn ** 3,
                  (3.0 * rp * u[1] - P_nd[i, 1]) / rn ** 3,
                  (3.0 * rp * u[2] - P_nd[i, 2]) / rn ** 3)
        else:
            g = (g_in[i, 0], g_in[i, 1], g_in[i, 2])
            gP = (gP_in[i, 0], gP_in[i, 1], gP_in[i, 2])
        for c in range(3):
            # g_c = g + omega^2 R and (dg_c/dR)^T P = (dg/dR)^T P + P (Eq. 4, omega = 1)
            gc[i, c] = (g[c] + w2 * R[i, c]) / g_s
            GP[i, c] = gP[c] + P_nd[i, c]
    if not atmos:
        return A, N1n, gV, gR, pa, dpa, gc, GP, one_r, status, 0.0
    b = np.empty((n, 3))
    bu = np.empty((n, 3))
    for i in range(n):
        pn = np.sqrt(P_nd[i, 0] ** 2 + P_nd[i, 1] ** 2 + P_nd[i, 2] ** 2)
        if not pn > 0.0:
            if i < n_req:
                return A, N1n, gV, gR, pa, dpa, gc, GP, one_r, 2, 0.0
            status = 4
            b[i, 0] = bu[i, 0] = 1.0
            b[i, 1] = b[i, 2] = bu[i, 1] = bu[i, 2] = 0.0
            continue
        for c in range(3):
            b[i, c] = P_nd[i, c] / pn
        bn = np.sqrt(b[i, 0] ** 2 + b[i, 1] ** 2 + b[i, 2] ** 2)   # as aero_state
        for c in range(3):
            bu[i, c] = b[i, c] / bn
    wind = Vw if Vw.shape[0] else np.zeros((n, 3))
    out = _aero_many(R, V, bu, wind, om, r_e, S, lefts, widths, coef, ceil, breaks, flat,
                     h_min, h_max, cn_scale, ca_scale)
    for i in range(n):
        if not out[ROW_H, i] >= H_FLOOR:
            if i < n_req:
                return A, N1n, gV, gR, pa, dpa, gc, GP, one_r, 3, out[ROW_H, i]
            status = 4
    # the slopes and the drag gradients at the first n_grad rows only (the others need
    # the forces alone)
    ng = min(n_grad, n)
    drho = out[ROW_DRHO_DH, :ng].copy()
    dp = out[ROW_DP_DH, :ng].copy()
    da = out[ROW_DA_DH, :ng].copy()
    # (the first ng rows are required ones, n_grad <= n_req: above the floor here)
    _blend_many(out[ROW_H, :ng], drho, dp, da, kinks, blend, lefts, widths, coef, ceil)
    Vr = np.empty((ng, 3))
    for i in range(ng):
        for c in range(3):
            Vr[i, c] = out[ROW_VR + c, i]
    g_u, g_R = _drag_gradients(Vr, b[:ng], one_r[:ng], out[ROW_ALPHA, :ng], out[ROW_Q, :ng],
                               out[ROW_MACH, :ng], out[ROW_CA, :ng], out[ROW_DCA_DM, :ng],
                               out[ROW_DCA_DALPHA, :ng], out[ROW_DCA_DH, :ng],
                               out[ROW_RHO, :ng], out[ROW_A_SOUND, :ng], drho, da, om, S)
    if Jw.shape[0]:
        for i in range(Jw.shape[0]):
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += Jw[i, k, j] * g_u[i, k]
                g_R[i, j] -= s
    for i in range(n):
        A[i] = out[ROW_AXIAL, i] / W_s
        Nw = out[ROW_NORMAL, i] / W_s
        pa[i] = out[ROW_P, i]       # SI here, nondimensional in the caller (Scales.pressure)
        for c in range(3):
            N1n[i, c] = Nw * out[ROW_N1N + c, i]
        if i < ng:
            dpa[i] = dp[i]
            for c in range(3):
                gV[i, c] = g_u[i, c] * v_s / W_s
                gR[i, c] = g_R[i, c] * r_s / W_s
    return A, N1n, gV, gR, pa, dpa, gc, GP, one_r, status, 0.0


class NodalAtmos:
    """Phase-independent atmospheric quantities at the nodes (nondimensional)."""

    def __init__(self, A, N1n, gradV_A, gradR_A, pa, dpa, gc, GP, one_r):
        self.A, self.N1n, self.gradV_A, self.gradR_A = A, N1n, gradV_A, gradR_A
        self.pa, self.dpa, self.gc, self.GP, self.one_r = pa, dpa, gc, GP, one_r


class CollocationTerms:
    """Computes, filters (Eq. 42) and stores the collocation terms of the outer loop."""

    def __init__(self, vehicle, sc, nv, atmosphere: bool, gravity: str, wind: str,
                 hold_tol: float, hold_max: int, ramp: int, x_max: float = 1.0,
                 linear: bool = False, simpson: bool = False, aero_scale=(1.0, 1.0),
                 x_warm: float | None = None):
        self.vehicle, self.sc, self.nv = vehicle, sc, nv
        self.atmosphere, self.gravity = atmosphere, gravity
        self.aero = default_aero() if atmosphere else None
        if atmosphere and tuple(aero_scale) != (1.0, 1.0):   # (C_A, C_N) factors
            self.aero = ScaledAero(self.aero, *aero_scale)
        self.wind = make_wind(wind, vehicle=vehicle) if (atmosphere and wind != "none") else None
        self.hold_tol, self.hold_max, self.ramp, self.x_max = hold_tol, hold_max, ramp, x_max
        # the gain of warm starts (no ramp; >= x_max, so that they can become stationary)
        self.x_warm = x_max if x_warm is None else max(float(x_warm), x_max)
        self.linear = linear
        self.simpson = simpson
        self.k_start = None
        self._prefetched = None      # monitor forces evaluated with the nodes (nodal)
        self._monitor_pts = None     # (seg, traj, coll, points) of monitor_points
        self._kept = None            # (seg, traj, coll, (monitor,), node move): fused path
        self._packed = None          # (raw, pack(raw)) of the fused path's last raw_terms
        # the paper's constant terms in one compiled call (:func:`_fused_terms`) unless a
        # model needs Python around the nodal kernel (a wind model, the J2 term)
        self.fused = self.wind is None and not (gravity == "inverse-square" and vehicle.j2)
        # the RL10 exit-pressure term of the jump (PAPER_NOTES 1)
        self.p_rl10 = RL10Exit(vehicle.Ae2 / sc.W, sc.r) if atmosphere else None
        # (mu, omega_e vector, r_e, S) for the compiled nodal models
        self._model = (float(vehicle.mu), np.array(vehicle.omega_vec, dtype=float),
                       float(vehicle.r_e), float(vehicle.S))

    # --- nodal values ---------------------------------------------------------------------
    def nodal(self, t_nd, R_nd, V_nd, P_nd, extra=None) -> NodalAtmos:
        """Nodal atmospheric quantities at the points (R_nd, V_nd, P_nd) at time t_nd[0].

        ``extra``: None or (t, R, V, P) of more points (those of the node-placement monitor,
        :func:`.grid.monitor_points`) evaluated in the same compiled call (the models are
        elementwise, so the numbers are those of separate calls) whose :meth:`forces` are
        kept for the next :meth:`forces` call on exactly those points (unless a model
        rejects one of them: then the nodes are evaluated alone and the monitor meets the
        error in its own call)."""
        self._prefetched = None
        n = R_nd.shape[0]
        t_si = float(t_nd[0] * self.sc.t)
        with_extra = (self.atmosphere and extra is not None
                      and float(extra[0][0] * self.sc.t) == t_si)
        pts = (R_nd, V_nd, P_nd)
        if with_extra:
            pts = [np.concatenate([a, b]) for a, b in zip(pts, extra[1:])]
        try:
            f = self._fields(t_si, *pts, n, n)
        except ValueError:
            if not with_extra:
                raise
            with_extra = False      # a model rejected an extra point (wind, J2 models)
            f = self._fields(t_si, R_nd, V_nd, P_nd, n, n)
        if with_extra:
            if f[-1]:
                self._prefetched = (t_si, extra[1], extra[2], extra[3],
                                    (f[0][n:], f[1][n:], f[4][n:]))
            f = tuple(x[:n] for x in f[:9])
        return NodalAtmos(*f[:9])

    def _fields(self, t_si, R_nd, V_nd, P_nd, n_req, n_grad):
        """The compiled nodal models (:func:`_nodal_fields`) at the points: (A, N 1_n,
        dA/dV, dA/dR, p_a, dp_a/dh, g_c, (dg_c/dR)^T P, 1_R, whether the points after the
        first ``n_req`` are inside the models' ranges too); raises a ValueError naming the
        field when one of the first ``n_req`` is not. The wind Jacobian, the gravity
        terms, dp_a/dh and the drag gradients only for the first ``n_grad`` points (zeros
        for the others)."""
        sc, veh = self.sc, self.vehicle
        R_nd, V_nd, P_nd = (np.ascontiguousarray(a, dtype=float) for a in (R_nd, V_nd, P_nd))
        Vw, Jw = _EMPTY3, _EMPTY33
        if self.wind is not None:
            R = R_nd * sc.r
            Vw = np.array(np.broadcast_to(self.wind.velocity(R, t_si), R.shape), dtype=float)
            if not self.wind.calm and n_grad:
                Jw = self.wind.jacobian(R[:n_grad], t_si)
        grav, g, gP = 0, _EMPTY3, _EMPTY3
        if self.gravity == "inverse-square":
            grav = 1
            if veh.j2 and n_grad:  # the J2 term by the vehicle_sim model (central differences)
                grav = 2
                Rg, Pg = R_nd[:n_grad], P_nd[:n_grad]
                g = vs_gravity.acceleration(Rg * sc.r, veh)
                gP = self._grav_grad_P(Rg, Pg)
        aero = self.aero.tables() if self.atmosphere else _NO_AERO
        out = _nodal_fields(R_nd, V_nd, P_nd, Vw, Jw, g, gP, grav, self.atmosphere, n_req,
                            n_grad, sc.r, sc.v, sc.W, sc.g, *self._model, *MODEL, *aero)
        status, bad = out[9], out[10]
        out = out[:4] + (sc.pressure(out[4]), sc.pressure(out[5]) * sc.r) + out[6:]
        _raise_status(status, bad)
        return out[:9] + (status == 0 and R_nd.shape[0] > n_req,)

    def monitor_points(self, seg, traj, coll):
        """:func:`.grid.monitor_points`, kept for the last (seg, traj, coll) (the same
        objects: the prefetch in :meth:`raw_terms` and the monitor's own call)."""
        last = self._monitor_pts
        if last is not None and last[0] is seg and last[1] is traj and last[2] is coll:
            return last[3]
        pts = monitor_points(seg, traj, coll)
        self._monitor_pts = (seg, traj, coll, pts)
        return pts

    def monitor_kept(self, seg, traj, coll):
        """(monitor,) of :func:`.grid.sample_monitor` computed by the last :meth:`raw_terms`
        for exactly these (seg, traj, coll) objects (the fused path), else None."""
        kept = self._kept
        if kept is not None and kept[0] is seg and kept[1] is traj and kept[2] is coll:
            return kept[3]
        return None

    def kept_shift(self, seg, monitor):
        """The largest node move max |node_times(seg, monitor) - seg.t| computed with the
        monitor by the fused path, if ``monitor`` is the one it kept for ``seg``, else
        None."""
        kept = self._kept
        if kept is not None and kept[0] is seg and monitor is not None and kept[3][0] is monitor:
            return kept[4]
        return None

    def packed(self, raw):
        """:func:`pack` of ``raw``: the vector the fused path assembled with it, if it is
        the last :meth:`raw_terms` result."""
        last = self._packed
        return last[1] if last is not None and last[0] is raw else pack(raw)

    def forces(self, t_nd, R_nd, V_nd, P_nd):
        """(A, N 1_n, p_a) of :meth:`nodal` (atmosphere on) for the node-placement monitor
        of :mod:`.grid`: those kept by the last :meth:`nodal` call if it had exactly these
        points (``extra``), else the same compiled call on them alone (bit-identical)."""
        pre, self._prefetched = self._prefetched, None
        t_si = float(t_nd[0] * self.sc.t)
        if pre is not None and pre[0] == t_si and (
                (pre[1] is R_nd and pre[2] is V_nd and pre[3] is P_nd)    # (the same arrays)
                or (np.array_equal(pre[1], R_nd) and np.array_equal(pre[2], V_nd)
                    and np.array_equal(pre[3], P_nd))):
            return pre[4]      # evaluated with the nodes (nodal, ``extra``)
        f = self._fields(t_si, R_nd, V_nd, P_nd, R_nd.shape[0], 0)
        return f[0], f[1], f[4]

    def _grav_grad_P(self, R_nd, P_nd):
        """(dg/dR)^T P with the J2 term, nondimensional, by central differences of the
        vehicle_sim model (the central field is analytic in :func:`_nodal_fields`, which
        adds the omega^2 R term's P for both)."""
        veh, sc = self.vehicle, self.sc
        out = np.empty_like(P_nd)
        h = 1e-6
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            gp = vs_gravity.acceleration((R_nd + e) * sc.r, veh) / sc.g
            gm = vs_gravity.acceleration((R_nd - e) * sc.r, veh) / sc.g
            out[:, j] = np.einsum("ij,ij->i", (gp - gm) / (2 * h), P_nd)
        return out

    # --- interval values (raw, unfiltered) -----------------------------------------------------
    def raw_terms(self, seg, traj, lam_nodes, coll=None, prefetch_monitor=False):
        """Per-interval averages and the lagged mass-law data, as one dict of arrays.

        ``simpson`` (collocation='simpson'): the constant of interval i is the Simpson mean
        (p_l + 4 p_m + p_r) / 6 of the terms along the trajectory instead of the two-node
        average; the midpoint state comes from the cubic Hermite interpolant of the nodal
        R, V and V' = -R + f 1_p + p_V (``coll``: the terms the trajectory was propagated
        with), the midpoint costate P_mid from the propagation itself, and all nodes and
        midpoints go through one compiled call of the nodal models (:func:`_nodal_fields`).

        ``prefetch_monitor``: the node-placement monitor will be sampled along this
        trajectory (:func:`.grid.sample_monitor`, same ``coll``): its points go through
        the same model calls as the nodes (:meth:`nodal`, ``extra``; on the fused path the
        monitor itself and its node move are computed too, :meth:`monitor_kept`,
        :meth:`kept_shift`).

        The paper's constant terms without a wind model or J2 take the fused path
        (:meth:`_fused_raw`: one compiled call, the same numbers)."""
        if self.fused and not (self.linear or self.simpson):
            return self._fused_raw(seg, traj, lam_nodes, coll, prefetch_monitor)
        nv = self.nv
        kind = seg.kind
        lim = kind == PH_LIMIT
        n = seg.tau.size
        N = n + 1
        simpson = self.simpson
        if simpson:
            R, V, P = traj.R, traj.V, traj.P
            un = P / np.linalg.norm(P, axis=1, keepdims=True)
            pv_l = pv_r = np.zeros((n, 3))
            if coll is not None:
                pv_l, pv_r = (coll[0], coll[0]) if len(coll) == 3 else (coll[0], coll[1])
            a_l = -R[:-1] + seg.f[:-1, None] * un[:-1] + pv_l
            a_r = -R[1:] + seg.f_end[:, None] * un[1:] + pv_r
            h8 = (seg.tau / 8.0)[:, None]
            Rm = 0.5 * (R[:-1] + R[1:]) + h8 * (V[:-1] - V[1:])
            Vm = 0.5 * (V[:-1] + V[1:]) + h8 * (a_l - a_r)
            na = self.nodal(seg.t, np.vstack([R, Rm]), np.vstack([V, Vm]),
                            np.vstack([P, traj.P_mid]))
            Pall = np.vstack([P, traj.P_mid])
            lam_mid = np.where(lim, np.sqrt(np.abs(lam_nodes[:-1] * lam_nodes[1:])),
                               0.5 * (lam_nodes[:-1] + lam_nodes[1:]))
            lam_all = np.concatenate([lam_nodes, lam_mid])
            m_all = np.concatenate([seg.m, seg.m_mid])
        else:
            extra = self.monitor_points(seg, traj, coll) if prefetch_monitor else None
            na = self.nodal(seg.t, traj.R, traj.V, traj.P, extra=extra)
            Pall, lam_all, m_all = traj.P, lam_nodes, seg.m

        if not (self.linear or simpson):
            # the paper: piecewise constant, the average of the two nodal values (compiled)
            a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f = _constant_terms(
                kind, m_all, Pall, np.asarray(lam_all, dtype=float), na.A, na.pa, na.N1n, na.gc,
                na.gradV_A, na.gradR_A, na.dpa, na.one_r, na.GP, nv.Ae1, nv.Ae2, nv.c1,
                -1 if seg.k_a is None else seg.k_a)
            return {"pV_l": a_p, "pV_r": a_p, "qV_l": a_v, "qV_r": a_v, "qR_l": a_r,
                    "qR_r": a_r, "D_l": D_l, "D_r": D_r, "A_bar": A_bar, "D_a": D_a,
                    "D_f": D_f, "PpV_f": np.array([traj.P[-1] @ na.gc[N - 1]])}

        def end(idx, k=kind):
            return phase_terms(nv, na, idx, k, m_all[idx], Pall, lam_all)

        # both ends of every interval in one evaluation (elementwise: the same numbers as
        # two calls), split into left (nodes 0..n-1) and right (1..n) ends
        both = end(np.concatenate([np.arange(n), np.arange(1, n + 1)]),
                   np.concatenate([kind, kind]))
        (pl, vl, rl, Dl), (pr, vr, rr, Dr) = zip(*((x[:n], x[n:]) for x in both))
        if self.linear:
            ends = {"pV_l": pl, "pV_r": pr, "qV_l": vl, "qV_r": vr, "qR_l": rl, "qR_r": rr}
        else:      # simpson
            pm, vm, rm, _ = end(np.arange(N, N + n))
            a_p, a_v, a_r = ((pl + 4.0 * pm + pr) / 6.0, (vl + 4.0 * vm + vr) / 6.0,
                             (rl + 4.0 * rm + rr) / 6.0)
            ends = {"pV_l": a_p, "pV_r": a_p, "qV_l": a_v, "qV_r": a_v, "qR_l": a_r, "qR_r": a_r}
        D_l, D_r, A_bar, D_a, D_f = _mass_law_data(kind, Dl, Dr, na.A, na.pa, nv.Ae1,
                                                   -1 if seg.k_a is None else seg.k_a, simpson)
        return dict(ends, D_l=D_l, D_r=D_r, A_bar=A_bar, D_a=D_a, D_f=D_f,
                    PpV_f=np.array([traj.P[-1] @ na.gc[N - 1]]))

    def fused_args(self) -> tuple:
        """The arguments of :func:`_fused_terms` after the collocation terms and before the
        phases (:func:`fused_args`) for these models."""
        sc, nv = self.sc, self.nv
        return fused_args(nv, 1 if self.gravity == "inverse-square" else 0, self.atmosphere,
                          (sc.r, sc.v, sc.W, sc.g), self._model,
                          self.aero.tables() if self.atmosphere else _NO_AERO)

    def _fused_raw(self, seg, traj, lam_nodes, coll, prefetch_monitor):
        """:meth:`raw_terms` of the paper's constant terms (no wind model, no J2) in one
        compiled call (:func:`_fused_terms`): the nodal models at the nodes and at the
        monitor's points (``prefetch_monitor``), the interval terms, their packed vector
        (:meth:`packed`) and the monitor (:meth:`monitor_kept`); the same numbers as the
        separate calls."""
        self._prefetched = self._kept = None
        if prefetch_monitor and not self.atmosphere:      # (no monitor without atmosphere)
            self.monitor_points(seg, traj, coll)
        with_mon = bool(prefetch_monitor and self.atmosphere)
        out = _fused_terms(seg.kind, seg.m, seg.t, seg.tau, seg.f, seg.f_end, traj.R, traj.V,
                           traj.P, traj.W, np.asarray(lam_nodes, dtype=float),
                           -1 if seg.k_a is None else seg.k_a, with_mon, *coll_arrays(coll),
                           *self.fused_args(), np.array(seg.phases, dtype=np.int64),
                           np.array(seg.counts, dtype=np.int64), ALPHA_FLOOR, EXPONENT)
        (go, a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f, gc_f, n_mon, pts, edges, M, mon_ok,
         shift, status, bad) = out
        if with_mon and n_mon and status == 4:
            # the monitor's points, as monitor_points keeps them (for the monitor's own call,
            # which meets the model error; otherwise the monitor itself is kept, below)
            self._monitor_pts = (seg, traj, coll, (pts[:, 0].copy(), pts[:, 1:4].copy(),
                                                   pts[:, 4:7].copy(), pts[:, 7:].copy()))
        _raise_status(status, bad)
        PpV_f = _dot(traj.P[-1], gc_f)
        go[-1] = PpV_f
        raw = {"pV_l": a_p, "pV_r": a_p, "qV_l": a_v, "qV_r": a_v, "qR_l": a_r, "qR_r": a_r,
               "D_l": D_l, "D_r": D_r, "A_bar": A_bar, "D_a": D_a, "D_f": D_f,
               "PpV_f": np.array([PpV_f])}
        self._packed = (raw, go)
        if n_mon and status == 0:
            mon = (edges, M) if mon_ok else None
            self._kept = (seg, traj, coll, (mon,), shift)
        return raw


def phase_terms(nv, na: NodalAtmos, idx, kind, m, P, lam_nodes):
    """p_V, q_V, q_R (Eqs. 4, 20, 39) and D = A + A_e p_a at the nodes ``idx`` evaluated with
    the thrust phase ``kind`` (one per entry), masses ``m``, costates ``P`` (all nodes) and
    mass costates ``lam_nodes`` (all nodes)."""
    return _phase_terms(np.asarray(idx, dtype=np.int64), np.asarray(kind, dtype=np.int64),
                        np.asarray(m, dtype=float), P, np.asarray(lam_nodes, dtype=float),
                        na.A, na.pa, na.N1n, na.gc, na.gradV_A, na.gradR_A, na.dpa, na.one_r,
                        na.GP, nv.Ae1, nv.Ae2, nv.c1)


@njit
def _phase_terms(idx, kind, m, P, lam, A, pa, N1n, gc, gV, gR, dpa, one_r, GP, Ae1, Ae2, c1):
    """:func:`phase_terms` on arrays: kappa = |P|/m off the limit, lambda_m/c1 on it (where
    the axial terms leave p_V, Eq. 39); A_e = A_e1 + A_e2 before RL10 cutoff."""
    n = idx.size
    pV = np.empty((n, 3))
    qV = np.empty((n, 3))
    qR = np.empty((n, 3))
    D = np.empty(n)
    for r in range(n):
        i = idx[r]
        pn = np.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2)
        D[r], axial, Ae = phase_drag(kind[r], A[i], pa[i], m[r], Ae1, Ae2)
        kap = lam[i] / c1 if kind[r] == PH_LIMIT else pn / m[r]
        for c in range(3):
            pV[r, c] = aero_pv(axial, P[i, c], pn, N1n[i, c], m[r]) + gc[i, c]
            qV[r, c] = kap * gV[i, c]
            qR[r, c] = -kap * (gR[i, c] + (Ae * dpa[i]) * one_r[i, c]) + GP[i, c]
    return pV, qV, qR, D


@njit
def _constant_terms(kind, m, P, lam, A, pa, N1n, gc, gV, gR, dpa, one_r, GP, Ae1, Ae2, c1, k_a):
    """The paper's piecewise-constant collocation terms of :meth:`CollocationTerms.raw_terms`
    from the nodal models: p_V, q_V, q_R of every interval the mean of its two ends (each
    end with the interval's thrust phase, :func:`_phase_terms`) and the mass-law data of
    :func:`_mass_law_data`."""
    n = kind.size
    idx = np.empty(2 * n, dtype=np.int64)
    kk = np.empty(2 * n, dtype=np.int64)
    for i in range(n):
        idx[i], idx[n + i] = i, i + 1
        kk[i], kk[n + i] = kind[i], kind[i]
    pV, qV, qR, D = _phase_terms(idx, kk, m[idx], P, lam, A, pa, N1n, gc, gV, gR, dpa, one_r,
                                 GP, Ae1, Ae2, c1)
    a_p = 0.5 * (pV[:n] + pV[n:])
    a_v = 0.5 * (qV[:n] + qV[n:])
    a_r = 0.5 * (qR[:n] + qR[n:])
    D_l, D_r, A_bar, D_a, D_f = _mass_law_data(kind, D[:n], D[n:], A, pa, Ae1, k_a, False)
    return a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f


def _raise_status(status, bad):
    """The error of a :func:`_nodal_fields` status at a required point (none for 0, 4)."""
    if status == 1:
        raise DynamicsError(f"{'RVP'[int(bad)]}: expected finite vectors of shape (n, 3)"
                            + (" away from the Earth's centre" if bad == 0 else ""))
    if status == 2:
        raise DynamicsError("body_axis: expected a non-zero vector")
    if status == 3:
        raise AtmosphereError(
            f"altitude: {bad!r} m out of range [{H_FLOOR:g}, inf) of the US76 model")


@njit
def _fused_terms(kind, m, t, tau, f, f_end, R, V, P, W, lam, k_a, with_mon, pl, pr, qvl, qvr,
                 qrl, qrr, with_q, Ae1, Ae2, c1, substeps, grav, atmos, r_s, v_s, W_s, g_s, r2,
                 mu, om, r_e, S, kinks, blend, lefts, widths, coef, ceil, breaks, flat, h_min,
                 h_max, cn_scale, ca_scale, phases, counts, floor, exponent):
    """The fused path of :meth:`CollocationTerms.raw_terms` (no wind model, gravity 0 or 1
    of :func:`_nodal_fields`): with ``with_mon`` the monitor's points
    (:func:`.grid._monitor_points` with the arguments :func:`.grid.monitor_points` gives
    it: the intervals of phases 1 and 2, which come first), the nodal models at the N nodes and
    those points, the pressures made nondimensional as Scales.pressure does (``r2`` =
    r_bar^2), :func:`_constant_terms`, the packed vector of atmospheric.pack (its last
    entry, P.p_V at t_f, left to the caller: the product of P(t_f) and the returned
    g_c(t_f) is numpy's), and the monitor of :func:`.grid._monitor_values` from the points'
    forces, with the largest move of a node it causes (:func:`.segments._node_move` for
    the phases and counts of the segments; 0 when the monitor is not usable). Returns
    (packed, a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f, g_c(t_f), the monitor's interval
    count, its points as the columns (t, R, V, P) of one array, edges, M, monitor usable,
    node move, status, bad)
    with the status and bad value of :func:`_nodal_fields`."""
    N = R.shape[0]
    n = N - 1
    n_mon = 0
    if with_mon:
        for i in range(n):
            n_mon += kind[i] != PH_LIMIT
    if n_mon > 0:
        z = np.zeros((n_mon, 3))
        ts, Rs, Vs, Ps = _monitor_points(
            t[:n_mon + 1], tau[:n_mon], f[:n_mon + 1], f_end[:n_mon], R[:n_mon + 1],
            V[:n_mon + 1], P[:n_mon + 1], W[:n_mon + 1], pl[:n_mon] if with_q else z,
            pr[:n_mon] if with_q else z, qvl[:n_mon], qvr[:n_mon], qrl[:n_mon], qrr[:n_mon],
            with_q, substeps)
    else:
        ts, Rs, Vs, Ps = np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
    K = ts.size
    pts = np.empty((K, 10))
    for i in range(K):
        pts[i, 0] = ts[i]
        for c in range(3):
            pts[i, 1 + c], pts[i, 4 + c], pts[i, 7 + c] = Rs[i, c], Vs[i, c], Ps[i, c]
    Ra = np.empty((N + K, 3))
    Va = np.empty((N + K, 3))
    Pa = np.empty((N + K, 3))
    for i in range(N):
        for c in range(3):
            Ra[i, c], Va[i, c], Pa[i, c] = R[i, c], V[i, c], P[i, c]
    for i in range(K):
        for c in range(3):
            Ra[N + i, c], Va[N + i, c], Pa[N + i, c] = Rs[i, c], Vs[i, c], Ps[i, c]
    A, N1n, gV, gR, pa, dpa, gc, GP, one_r, status, bad = _nodal_fields(
        Ra, Va, Pa, _EMPTY3, _EMPTY33, _EMPTY3, _EMPTY3, grav, atmos, N, N, r_s, v_s, W_s,
        g_s, mu, om, r_e, S, kinks, blend, lefts, widths, coef, ceil, breaks, flat, h_min,
        h_max, cn_scale, ca_scale)
    no = np.zeros(0)
    if status != 0 and status != 4:
        e3 = np.zeros((0, 3))
        return (no, e3, e3, e3, no, no, no, no, no, np.zeros(3), n_mon, pts, no, no, False,
                0.0, status, bad)
    for i in range(N + K):
        pa[i] = pa[i] * r2 / W_s
        dpa[i] = dpa[i] * r2 / W_s * r_s
    a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f = _constant_terms(
        kind, m, P, lam, A[:N], pa[:N], N1n[:N], gc[:N], gV[:N], gR[:N], dpa[:N], one_r[:N],
        GP[:N], Ae1, Ae2, c1, k_a)
    go = np.empty(20 * n + A_bar.size + 3)
    j = 0
    for blk in (a_p, a_p, a_v, a_v, a_r, a_r):
        for i in range(n):
            for c in range(3):
                go[j] = blk[i, c]
                j += 1
    for blk1 in (D_l, D_r, A_bar, D_a, D_f):
        for i in range(blk1.size):
            go[j] = blk1[i]
            j += 1
    edges, M, mon_ok, shift = no, no, False, 0.0
    if n_mon > 0 and status == 0:
        edges, M, mon_ok = _monitor_values(t[:n_mon + 1], tau[:n_mon], m[:n_mon + 1],
                                           kind[:n_mon], ts, Ps, A[N:], N1n[N:], pa[N:], Ae1,
                                           Ae2, substeps)
        if mon_ok:
            shift = _node_move(t, phases, counts, True, edges, M, floor, exponent)
    return (go, a_p, a_v, a_r, D_l, D_r, A_bar, D_a, D_f, gc[N - 1].copy(), n_mon, pts, edges,
            M, mon_ok, shift, status, bad)


@njit
def _mass_law_data(kind, Dl, Dr, A, pa, Ae1, k_a, simpson):
    """The lagged data of the mass law (Eqs. 29-40, :func:`.terminal.lambda_m_nodes`) from
    the nodal models: D = A + A_e p_a at the interval ends ``Dl``, ``Dr`` (0 on the limit
    arc), the limit arc's A_bar = the mean of D_A = A + A_e1 p_a over each of its intervals
    (two-node mean; Simpson with the midpoint values at rows N.. of A, pa when ``simpson``),
    D_a = D_A at node ``k_a`` (< 0: none, 0) and D_f = D_A at t_f."""
    n = kind.size
    N = n + 1
    D_l = np.empty(n)
    D_r = np.empty(n)
    n_lim = 0
    for i in range(n):
        lim = kind[i] == PH_LIMIT
        D_l[i] = 0.0 if lim else Dl[i]
        D_r[i] = 0.0 if lim else Dr[i]
        n_lim += lim
    DA = A[:N] + Ae1 * pa[:N]
    A_bar = np.empty(n_lim)
    j = 0
    for i in range(n):
        if kind[i] == PH_LIMIT:
            if simpson:
                A_bar[j] = (DA[i] + 4.0 * (A[N + i] + Ae1 * pa[N + i]) + DA[i + 1]) / 6.0
            else:
                A_bar[j] = 0.5 * (DA[i] + DA[i + 1])
            j += 1
    D_a = np.zeros(1)
    if k_a >= 0:
        D_a[0] = DA[k_a]
    D_f = np.array([DA[N - 1]])
    return D_l, D_r, A_bar, D_a, D_f


KEYS = ("pV_l", "pV_r", "qV_l", "qV_r", "qR_l", "qR_r", "D_l", "D_r", "A_bar", "D_a",
        "D_f", "PpV_f")
INTERVAL_KEYS = ("pV_l", "pV_r", "qV_l", "qV_r", "qR_l", "qR_r", "D_l", "D_r")


def pack(d) -> np.ndarray:
    """The collocation dictionary (arrays under KEYS) as one vector, in KEYS order."""
    return np.concatenate([d[k].ravel() for k in KEYS])


def unpack(x: np.ndarray, like, layout=None) -> dict:
    """:func:`pack` inverted: views of ``x`` shaped as the arrays of ``like`` (``layout``:
    :func:`unpack_layout` of ``like``, when the caller keeps it)."""
    out = {}
    for k, i, j, shape in (unpack_layout(like) if layout is None else layout):
        out[k] = x[i:j] if shape is None else x[i:j].reshape(shape)
    return out


def unpack_layout(like) -> list:
    """(key, start, stop, shape or None for a 1-D array) of each array of ``like`` in the
    packed vector (:func:`pack`)."""
    out, i = [], 0
    for k in KEYS:
        v = like[k]
        out.append((k, i, i + v.size, None if v.ndim == 1 else v.shape))
        i += v.size
    return out


def fused_args(nv, grav, atmosphere, scales, model, aero) -> tuple:
    """The arguments of :func:`_fused_terms` after the collocation terms and before the
    phases: the vehicle's exit-pressure areas and c1, the monitor's substeps, the gravity
    model (0 none, 1 inverse square), the atmosphere switch, the scales (r, v, W, g; and
    r^2), the compiled models' data (mu, omega_e vector, r_e, S; the US76 model; the aero
    tables)."""
    r, v, W, g = scales
    return (float(nv.Ae1), float(nv.Ae2), float(nv.c1), SUBSTEPS, int(grav), bool(atmosphere),
            float(r), float(v), float(W), float(g), float(r) ** 2, *model, *MODEL, *aero)


def coll_of(f) -> tuple:
    """The collocation terms (pV_l, pV_r, qV_l, qV_r, qR_l, qR_r) of a filtered dict."""
    return (f["pV_l"], f["pV_r"], f["qV_l"], f["qV_r"], f["qR_l"], f["qR_r"])


@functools.lru_cache(maxsize=64)
def packed_layout(n: int, size: int) -> tuple:
    """:func:`unpack_layout` of the packed terms of ``n`` intervals in ``size`` entries (the
    limit arc's A_bar takes what the others leave; kept per layout)."""
    shapes = [(n, 3)] * 6 + [(n,), (n,), (size - 20 * n - 3,), (1,), (1,), (1,)]
    out, i = [], 0
    for k, shape in zip(KEYS, shapes):
        j = i + int(np.prod(shape))
        out.append((k, i, j, None if len(shape) == 1 else shape))
        i = j
    return tuple(out)


def apply_filtered(st, f):
    """Copy the filtered collocation dictionary into the outer-loop state fields."""
    st.coll = coll_of(f)
    st.D_lr = (f["D_l"], f["D_r"])
    st.A_bar = f["A_bar"] if f["A_bar"].size else None
    st.D_a = float(f["D_a"][0])
    st.D_f = float(f["D_f"][0])
    st.PpV_f = float(f["PpV_f"][0])
