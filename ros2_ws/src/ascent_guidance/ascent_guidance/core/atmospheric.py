"""Atmospheric collocation terms (Sec. II.D: Eqs. 4, 15, 20, 35-40, 42; PAPER_NOTES 8).

The piecewise-constant p_V, q_V, q_R of interval i are the averages of their values at the
interval's two end nodes, evaluated along the trajectory of the last outer iteration with
the phase of interval i (so t_co and t_a nodes carry two values). Option (not in the paper,
``collocation='linear'``): the terms vary linearly between the two nodal values instead;
the propagation stays closed form (:mod:`.vacuum`). Models are imported from
vehicle_sim (never re-implemented): US76 atmosphere (rho, p, a and d/dh), the Eq. 46 aero
coefficients with partials, the wind profile, the force assembly ``aero_state`` (Eqs.
43-45) and the gravity model.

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
(the profile has no analytic gradient API); everything else is analytic.
The homotopy of Eq. 42 filters every collocation quantity with the same gain x.
"""
from __future__ import annotations

import numpy as np

from vehicle_sim import gravity as vs_gravity
from vehicle_sim.aero import ScaledAero, default_aero
from vehicle_sim.dynamics import aero_state
from vehicle_sim.winds import make_wind

from vehicle_sim.jit import njit

from .grid import monitor_points
from .slopes import KINK_BLEND_M, _KINKS, continuous_slopes  # noqa: F401 (re-exported)
from .slopes import RL10Exit
from .segments import PH_BOTH, PH_LIMIT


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


class NodalAtmos:
    """Phase-independent atmospheric quantities at the nodes (nondimensional)."""

    def __init__(self, A, N1n, gradV_A, gradR_A, pa, dpa, gc, GP, one_r):
        self.A, self.N1n, self.gradV_A, self.gradR_A = A, N1n, gradV_A, gradR_A
        self.pa, self.dpa, self.gc, self.GP, self.one_r = pa, dpa, gc, GP, one_r


class CollocationTerms:
    """Computes, filters (Eq. 42) and stores the collocation terms of the outer loop."""

    def __init__(self, vehicle, sc, nv, atmosphere: bool, gravity: str, wind: str,
                 hold_tol: float, hold_max: int, ramp: int, x_max: float = 1.0,
                 linear: bool = False, simpson: bool = False, aero_scale=(1.0, 1.0)):
        self.vehicle, self.sc, self.nv = vehicle, sc, nv
        self.atmosphere, self.gravity = atmosphere, gravity
        self.aero = default_aero() if atmosphere else None
        if atmosphere and tuple(aero_scale) != (1.0, 1.0):   # (C_A, C_N) factors
            self.aero = ScaledAero(self.aero, *aero_scale)
        self.wind = make_wind(wind, vehicle=vehicle) if (atmosphere and wind != "none") else None
        self.hold_tol, self.hold_max, self.ramp, self.x_max = hold_tol, hold_max, ramp, x_max
        self.linear = linear
        self.simpson = simpson
        self.k_start = None
        self._prefetched = None      # monitor forces evaluated with the nodes (nodal)
        self._monitor_pts = None     # (seg, traj, coll, points) of monitor_points
        # the RL10 exit-pressure term of the jump (PAPER_NOTES 1)
        self.p_rl10 = RL10Exit(vehicle.Ae2 / sc.W, sc.r) if atmosphere else None

    # --- nodal values ---------------------------------------------------------------------
    def nodal(self, t_nd, R_nd, V_nd, P_nd, extra=None) -> NodalAtmos:
        """Nodal atmospheric quantities at the points (R_nd, V_nd, P_nd) at time t_nd[0].

        ``extra``: None or (t, R, V, P) of more points (those of the node-placement monitor,
        :func:`.grid.monitor_points`) whose :meth:`forces` are evaluated in the same
        vectorised model calls (one call of the vehicle_sim models instead of two; the
        models are elementwise, so the numbers are those of separate calls) and kept for
        the next :meth:`forces` call on exactly those points."""
        sc, veh = self.sc, self.vehicle
        self._prefetched = None
        n = R_nd.shape[0]
        R = R_nd * sc.r

        V = V_nd * sc.v
        r = np.linalg.norm(R, axis=1)
        one_r = R / r[:, None]
        z3 = np.zeros((n, 3))
        if self.gravity == "inverse-square":
            gc = (vs_gravity.acceleration(R, veh) + (veh.mu / veh.r_e ** 3) * R) / sc.g
            GP = self._grav_grad_P(R_nd, P_nd)
        else:
            gc, GP = z3, z3
        if not self.atmosphere:
            zn = np.zeros(n)
            return NodalAtmos(zn, z3, z3, z3, zn, zn, gc, GP, one_r)
        b = P_nd / np.linalg.norm(P_nd, axis=1, keepdims=True)
        t_si = float(t_nd[0] * sc.t)
        both = None
        if extra is not None and float(extra[0][0] * sc.t) == t_si:
            both = self._with_extra(R, V, b, t_si, extra)
        if both is None:
            af, co, atm = aero_state(R, V, b, t_si, veh, self.aero, self.wind)
        else:
            af, co, atm = both
        h = r - veh.r_e
        drho_dh, dp_dh, da_dh = continuous_slopes(h, atm)
        g_u, g_R = _drag_gradients(af.V_r, b, one_r, af.alpha, af.q, af.mach, co.CA,
                                   co.dCA_dM, co.dCA_dalpha, co.dCA_dh, atm.rho, atm.a,
                                   drho_dh, da_dh, veh.omega_vec, veh.S)
        if self.wind is not None and not self.wind.calm:
            g_R -= np.einsum("nij,ni->nj", self._wind_jac(R, t_si), g_u)
        W = sc.W
        # pressure in units such that (A_e / r_bar^2) p is a force / W_bar (nondim.Scales)
        A, N1n, pa = self._force_fields(af.A, af.N, af.one_n, atm.p)
        return NodalAtmos(A, N1n, g_u * sc.v / W, g_R * sc.r / W, pa,
                          sc.pressure(dp_dh) * sc.r, gc, GP, one_r)

    def monitor_points(self, seg, traj, coll):
        """:func:`.grid.monitor_points`, kept for the last (seg, traj, coll) (the same
        objects: the prefetch in :meth:`raw_terms` and the monitor's own call)."""
        last = self._monitor_pts
        if last is not None and last[0] is seg and last[1] is traj and last[2] is coll:
            return last[3]
        pts = monitor_points(seg, traj, coll)
        self._monitor_pts = (seg, traj, coll, pts)
        return pts

    def _with_extra(self, R, V, b, t_si, extra):
        """The model calls of :meth:`nodal` on its n points and the ``extra`` points at
        once: (forces, coefficients, atmosphere) of the n points, the forces of the extra
        points kept in ``_prefetched``; None if a model rejects an extra point (then the
        monitor meets the same error in its own call, as without the prefetch)."""
        sc, veh = self.sc, self.vehicle
        n = R.shape[0]
        _, Rx_nd, Vx_nd, Px_nd = extra
        bx = Px_nd / np.linalg.norm(Px_nd, axis=1, keepdims=True)
        try:
            af, co, atm = aero_state(np.concatenate([R, Rx_nd * sc.r]),
                                     np.concatenate([V, Vx_nd * sc.v]),
                                     np.concatenate([b, bx]), t_si, veh, self.aero, self.wind)
        except ValueError:
            return None
        self._prefetched = (t_si, Rx_nd, Vx_nd, Px_nd,
                            self._force_fields(af.A[n:], af.N[n:], af.one_n[n:], atm.p[n:]))
        return (type(af)(*(x[:n] for x in af)), type(co)(*(x[:n] for x in co)),
                type(atm)(*(x[:n] for x in atm)))

    def forces(self, t_nd, R_nd, V_nd, P_nd):
        """(A, N 1_n, p_a) of :meth:`nodal` alone (atmosphere on), without the gradients and
        gravity terms: the same operations on the same inputs, so bit-identical to those
        fields of :meth:`nodal`, at about half its cost (the node-placement monitor of
        :mod:`.grid`, sampled on every outer iterate, needs only these)."""
        sc, veh = self.sc, self.vehicle
        pre, self._prefetched = self._prefetched, None
        t_si = float(t_nd[0] * sc.t)
        if (pre is not None and pre[0] == t_si and np.array_equal(pre[1], R_nd)
                and np.array_equal(pre[2], V_nd) and np.array_equal(pre[3], P_nd)):
            return pre[4]      # evaluated with the nodes (nodal, ``extra``)
        R = R_nd * sc.r
        V = V_nd * sc.v
        b = P_nd / np.linalg.norm(P_nd, axis=1, keepdims=True)
        af, _, atm = aero_state(R, V, b, t_si, veh, self.aero, self.wind)
        return self._force_fields(af.A, af.N, af.one_n, atm.p)

    def _force_fields(self, A, N, one_n, p):
        """(A, N 1_n, p_a) nondimensional from the SI axial and normal forces [N], the
        normal direction and the ambient pressure [Pa] (:meth:`forces`' result)."""
        W = self.sc.W
        return A / W, (N / W)[:, None] * one_n, self.sc.pressure(p)

    def _wind_jac(self, R, t_si, h=1.0):
        """dV_w/dR (n,3,3) by central differences of the wind model (J[n, i, j] = dVw_i/dR_j)."""
        J = np.empty((R.shape[0], 3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            J[:, :, j] = (self.wind.velocity(R + e, t_si) - self.wind.velocity(R - e, t_si)) / (2 * h)
        return J

    def _grav_grad_P(self, R_nd, P_nd):
        """(dg_c/dR)^T P, nondimensional: inverse square analytic, J2 by central differences."""
        veh, sc = self.vehicle, self.sc
        r = np.linalg.norm(R_nd, axis=1)
        one_r = R_nd / r[:, None]
        if not veh.j2:
            rp = np.einsum("ij,ij->i", one_r, P_nd)
            return (3.0 * rp[:, None] * one_r - P_nd) / (r ** 3)[:, None] + P_nd
        out = np.empty_like(P_nd)
        h = 1e-6
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            gp = vs_gravity.acceleration((R_nd + e) * sc.r, veh) / sc.g
            gm = vs_gravity.acceleration((R_nd - e) * sc.r, veh) / sc.g
            out[:, j] = np.einsum("ij,ij->i", (gp - gm) / (2 * h), P_nd)
        return out + P_nd

    # --- interval values (raw, unfiltered) -----------------------------------------------------
    def raw_terms(self, seg, traj, lam_nodes, coll=None, prefetch_monitor=False):
        """Per-interval averages and the lagged mass-law data, as one dict of arrays.

        ``simpson`` (collocation='simpson'): the constant of interval i is the Simpson mean
        (p_l + 4 p_m + p_r) / 6 of the terms along the trajectory instead of the two-node
        average; the midpoint state comes from the cubic Hermite interpolant of the nodal
        R, V and V' = -R + f 1_p + p_V (``coll``: the terms the trajectory was propagated
        with), the midpoint costate P_mid from the propagation itself, and all nodes and
        midpoints go through one vectorised call of the vehicle_sim models.

        ``prefetch_monitor``: the node-placement monitor will be sampled along this
        trajectory (:func:`.grid.sample_monitor`, same ``coll``): its points go through
        the same model calls as the nodes (:meth:`nodal`, ``extra``)."""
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

        def end(idx, k=kind):
            return phase_terms(nv, na, idx, k, m_all[idx], Pall, lam_all)

        # both ends of every interval in one evaluation (elementwise: the same numbers as
        # two calls), split into left (nodes 0..n-1) and right (1..n) ends
        both = end(np.concatenate([np.arange(n), np.arange(1, n + 1)]),
                   np.concatenate([kind, kind]))
        (pl, vl, rl, Dl), (pr, vr, rr, Dr) = zip(*((x[:n], x[n:]) for x in both))
        if self.linear:
            ends = {"pV_l": pl, "pV_r": pr, "qV_l": vl, "qV_r": vr, "qR_l": rl, "qR_r": rr}
        elif simpson:
            pm, vm, rm, _ = end(np.arange(N, N + n))
            a_p, a_v, a_r = ((pl + 4.0 * pm + pr) / 6.0, (vl + 4.0 * vm + vr) / 6.0,
                             (rl + 4.0 * rm + rr) / 6.0)
            ends = {"pV_l": a_p, "pV_r": a_p, "qV_l": a_v, "qV_r": a_v, "qR_l": a_r, "qR_r": a_r}
        else:      # the paper: piecewise constant, the average of the two nodal values
            a_p, a_v, a_r = 0.5 * (pl + pr), 0.5 * (vl + vr), 0.5 * (rl + rr)
            ends = {"pV_l": a_p, "pV_r": a_p, "qV_l": a_v, "qV_r": a_v, "qR_l": a_r, "qR_r": a_r}
        out = dict(ends, **{
               "D_l": np.where(lim, 0.0, Dl), "D_r": np.where(lim, 0.0, Dr)})
        DA = na.A[:N] + nv.Ae1 * na.pa[:N]
        if simpson:
            DAm = na.A[N:] + nv.Ae1 * na.pa[N:]
            out["A_bar"] = ((DA[:-1] + 4.0 * DAm + DA[1:]) / 6.0)[lim]
        else:
            out["A_bar"] = 0.5 * (DA[:-1] + DA[1:])[lim]
        out["D_a"] = np.array([DA[seg.k_a]]) if seg.k_a is not None else np.zeros(1)
        out["D_f"] = np.array([DA[-1]])
        out["PpV_f"] = np.array([traj.P[-1] @ na.gc[N - 1]])
        return out

    # --- homotopy gain of Eq. 42 ---------------------------------------------------------
    def gain(self, st, k, dt_co):
        """x held at 0 until t_co has (nearly) converged for the vacuum problem, then ramped
        linearly over ``ramp`` outer iterations up to ``x_max`` (warm starts: x_max at once).
        The filter's fixed point p_hat = p_bar does not depend on x: x only sets the
        relaxation of the outer iteration (x = 1 is unstable for this vehicle, see
        :func:`ascent_guidance.core.outer.run_outer`)."""
        if not st.homotopy_started:
            if abs(dt_co) <= self.hold_tol or k >= self.hold_max:
                st.homotopy_started = True
                self.k_start = k
        if st.homotopy_started:
            if self.k_start is None:       # warm start: no ramp
                st.x_h = self.x_max
            else:
                st.x_h = min(self.x_max, (k - self.k_start + 1) / self.ramp)
        return st.x_h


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
        lim = kind[r] == PH_LIMIT
        Ae = Ae1 + Ae2 if kind[r] == PH_BOTH else Ae1
        pn = np.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2)
        D[r] = A[i] + Ae * pa[i]
        kap = lam[i] / c1 if lim else pn / m[r]
        axial = 0.0 if lim else D[r] / m[r]
        for c in range(3):
            pV[r, c] = -axial * (P[i, c] / pn) + N1n[i, c] / m[r] + gc[i, c]
            qV[r, c] = kap * gV[i, c]
            qR[r, c] = -kap * (gR[i, c] + (Ae * dpa[i]) * one_r[i, c]) + GP[i, c]
    return pV, qV, qR, D


KEYS = ("pV_l", "pV_r", "qV_l", "qV_r", "qR_l", "qR_r", "D_l", "D_r", "A_bar", "D_a",
        "D_f", "PpV_f")
INTERVAL_KEYS = ("pV_l", "pV_r", "qV_l", "qV_r", "qR_l", "qR_r", "D_l", "D_r")


def pack(d) -> np.ndarray:
    return np.concatenate([np.ravel(d[k]) for k in KEYS])


def unpack(x: np.ndarray, like) -> dict:
    out, i = {}, 0
    for k in KEYS:
        n = np.size(like[k])
        out[k] = x[i:i + n].reshape(np.shape(like[k]))
        i += n
    return out


def apply_filtered(st, f):
    """Copy the filtered collocation dictionary into the outer-loop state fields."""
    st.coll = (f["pV_l"], f["pV_r"], f["qV_l"], f["qV_r"], f["qR_l"], f["qR_r"])
    st.D_lr = (f["D_l"], f["D_r"])
    st.A_bar = f["A_bar"] if f["A_bar"].size else None
    st.D_a = float(f["D_a"][0])
    st.D_f = float(f["D_f"][0])
    st.PpV_f = float(f["PpV_f"][0])
