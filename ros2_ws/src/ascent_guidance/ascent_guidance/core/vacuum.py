"""Closed-form state/costate propagation over the segmented intervals (Eqs. 26-38).

Nondimensional (omega = 1). Over an interval t_i .. t_i + tau (Fig. 2):

  S(t_i+tau) = phi S(t_i) + Gamma_I [I_c; I_s] + Gamma_p p_Vi          (Eqs. 27, 35)
  lambda(t_i+tau) = phi lambda(t_i) + Gamma_q [q_Vi; q_Ri]             (Eqs. 28, 36)

with S = [R; V], lambda = [P; -Q] (Eq. 26), phi, Gamma_I of Eq. 30 (T_vac/m replaced by
a_bar on the acceleration limit, Eq. 34), Gamma_p, Gamma_q of Eq. 38, and the thrust
integrals I_c, I_s of Eq. 32 by Simpson's rule (Eq. 33) on the interval's two ends and
midpoint; the integrand is 1_p f cos/sin with f = T_vac/m off the limit and a_bar on it.
The RL10-cutoff jump Q(t_co-) = Q(t_co+) - pi 1_R (Eq. 23) is applied at the node t_co.

Implementation note (same algebra, vectorised): with z_S = R + iV and z_lambda = P - iQ,
phi(tau) is multiplication by exp(-i tau), Gamma_I [I_c; I_s] = i exp(-i tau) T (I_c + i I_s),
Gamma_p p = (1 - exp(-i tau)) p and Gamma_q [q_V; q_R] = (q_V + i q_R)(1 - exp(-i tau))/i.
In the frame rotating with exp(i (t - t_ref)) the per-interval recursions of Eqs. 27/35 and
28/36 become cumulative sums, so the cost is linear in the node count with no per-node
Python loop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .segments import Segments

@dataclass
class Trajectory:
    """Nodal solution (nondimensional). W = -Q; W at node k_co is the post-jump value."""

    R: np.ndarray        # (N,3)
    V: np.ndarray        # (N,3)
    P: np.ndarray        # (N,3)
    W: np.ndarray        # (N,3)  = -Q
    P_mid: np.ndarray    # (n,3)
    W_co_minus: np.ndarray | None  # -Q(t_co-)
    pi: float            # jump multiplier used (0 if no cutoff ahead)

    @property
    def Q(self) -> np.ndarray:
        return -self.W


def propagate(seg: Segments, R0, V0, P0, W0, coll=None, jump=None) -> Trajectory:
    """Propagate S and lambda from t0 over all nodes.

    ``coll``: None (vacuum) or (p_V, q_V, q_R) per interval, each (n,3) piecewise constants
    (Eqs. 35-38), or (p_V_l, p_V_r, q_V_l, q_V_r, q_R_l, q_R_r): values at the left and right
    end of each interval, varying linearly in between (``collocation='linear'``; with equal
    ends this is exactly Eqs. 35-38).
    ``jump(R, V, P) -> pi``: the jump multiplier at t_co (Eq. 23 with the corrected pi).

    All nodes at once: the costates are first propagated without the jump (Eqs. 28/36), the
    states of phase 1 give R(t_co), V(t_co) and pi, the jump's closed-form effect
    -i pi 1_R exp(-i (t - t_co)) is added for t >= t_co, and then the Simpson increments of
    all intervals (Eq. 33) are accumulated in the rotating frame.
    """
    E, Em, Cn, Cm, cl, cm, cr, pv_inc, rot_co = _prepared(seg, coll)
    n = seg.tau.size
    zc0 = np.asarray(P0, dtype=float) + 1j * np.asarray(W0, dtype=float)
    zs0 = np.asarray(R0, dtype=float) + 1j * np.asarray(V0, dtype=float)
    # costates without the jump, nodes and midpoints (Eqs. 28/36)
    zc = zc0[None, :] / E[:, None]
    zm = zc0[None, :] / Em[:, None]
    if Cn is not None:
        zc += Cn
        zm += Cm

    def units(P):
        return P / np.sqrt(np.einsum("ij,ij->i", P, P))[:, None]

    Pn, Pm = zc.real, zm.real
    un, um = units(Pn), units(Pm)
    # Simpson increments of Eq. 33 (rotating frame), all intervals at once
    inc = 1j * (cl * un[:-1] + cm * um + cr * un[1:])
    if pv_inc is not None:
        inc += pv_inc
    W_minus, pi = None, 0.0
    k = seg.k_co
    if k is not None:
        zs_co = (zs0 + inc[:k].sum(axis=0)) / E[k]
        Rco, Vco = zs_co.real, zs_co.imag
        W_minus = zc[k].imag.copy()
        pi = float(jump(Rco, Vco, Pn[k]))
        # the jump -pi 1_R on Q (Eq. 23) is imaginary in z = P - iQ: P(t_co) is unchanged,
        # the intervals of phase 1 keep their increments
        dj = -1j * pi * Rco / np.sqrt(Rco @ Rco)
        zc[k:] += dj[None, :] * rot_co[0]
        zm[k:] += dj[None, :] * rot_co[1]
        Pn, Pm = zc.real, zm.real
        un[k + 1:] = units(Pn[k + 1:])
        um[k:] = units(Pm[k:])
        inc[k:] = 1j * (cl[k:] * un[k:-1] + cm[k:] * um[k:] + cr[k:] * un[k + 1:])
        if pv_inc is not None:
            inc[k:] += pv_inc[k:]
    y = np.empty((n + 1, 3), dtype=complex)
    y[0] = zs0
    np.cumsum(inc, axis=0, out=y[1:])
    y[1:] += zs0
    zs = y / E[:, None]
    return Trajectory(R=zs.real, V=zs.imag, P=Pn, W=zc.imag, P_mid=Pm, W_co_minus=W_minus,
                      pi=pi)


def _prepared(seg: Segments, coll):
    """The parts of :func:`propagate` that depend on the nodes and the collocation terms
    only (not on lambda_0): rotations, the forcing of Eq. 36 in closed form, the Simpson
    weights, Gamma_p p of Eq. 35 and the rotation of the jump at t_co. Cached on ``seg``
    for the ``coll`` object (the inner Newton re-propagates the same nodes and terms for
    every lambda_0)."""
    c = getattr(seg, "_prep", None)
    if c is not None and c[0] is coll:
        return c[1]
    t, tau = seg.t, seg.tau
    n = tau.size
    dt = t - t[0]
    E = np.exp(1j * dt)                                   # (N,)
    Em = np.exp(1j * (dt[:-1] + 0.5 * tau))               # (n,)
    Cn = Cm = pv_inc = None
    if coll is not None:
        pl, pr, ql, qr = _split_coll(coll)
        eh = np.exp(-0.5j * tau)[:, None]
        ef = np.exp(-1j * tau)[:, None]
        Kf = _K(tau)[:, None] / tau[:, None]
        Kh = _K(0.5 * tau)[:, None] / tau[:, None]
        dq = qr - ql
        # z(t_i + s) = e^{-is} z_i + q_l (1 - e^{-is})/i + (q_r - q_l)/tau K(s): the forcing
        # part, accumulated in the rotating frame
        y = np.zeros((n + 1, 3), dtype=complex)
        np.cumsum(E[1:, None] * (ql * ((1.0 - ef) / 1j) + dq * Kf), axis=0, out=y[1:])
        Cn = y / E[:, None]
        Cm = eh * Cn[:-1] + ql * ((1.0 - eh) / 1j) + dq * Kh
        # Gamma_p p (Eq. 38) for p linear in the interval: p_l (1 - e^{-i tau}) + i dp/tau K
        pv_inc = E[1:, None] * (pl * (1.0 - ef) + 1j * (pr - pl) * Kf)
    w = tau / 6.0
    cl = (w * seg.f[:-1] * E[:-1])[:, None]
    cm = (4.0 * w * seg.f_mid * Em)[:, None]
    cr = (w * seg.f_end * E[1:])[:, None]
    k = seg.k_co
    # the jump's rotation exp(-i (t - t_co)) at the nodes and midpoints from t_co on
    rot_co = None if k is None else ((E[k] / E[k:])[:, None], (E[k] / Em[k:])[:, None])
    out = (E, Em, Cn, Cm, cl, cm, cr, pv_inc, rot_co)
    seg._prep = (coll, out)
    return out


def _K(s, e=None):
    """K(s) = int_0^s exp(-i (s - u)) u du (linear forcing of the phi oscillator);
    ``e``: exp(-i s) if the caller has it already."""
    s = np.asarray(s, dtype=float)
    if e is None:
        e = np.exp(-1j * s)
    return s * (1.0 - e) / 1j - (1.0 + 1j * s) * e + 1.0


def _split_coll(coll):
    """(p_l, p_r, q_l, q_r) complex-free/complex forms of a constant or linear collocation."""
    if len(coll) == 3:
        pv, qv, qr = coll
        q = qv + 1j * qr
        return pv, pv, q, q
    pvl, pvr, qvl, qvr, qrl, qrr = coll
    return pvl, pvr, qvl + 1j * qrl, qvr + 1j * qrr


def _costate_forcing(coll_q, j, d, tau):
    """Forcing part of Eq. 36 a time d into interval j; coll_q = (q_V_l, q_V_r, q_R_l, q_R_r)."""
    ql = coll_q[0][j] + 1j * coll_q[2][j]
    qr = coll_q[1][j] + 1j * coll_q[3][j]
    d = np.asarray(d, dtype=float)[..., None]
    tau = np.asarray(tau, dtype=float)[..., None]
    return ql * ((1.0 - np.exp(-1j * d)) / 1j) + (qr - ql) * (_K(d) / tau)


def primer_at(t_nodes, P, W, coll_q, t):
    """Costate P(t) propagated in closed form from the nearest node at or before t
    (Eqs. 28/36); beyond the ends it extends the first/last interval. Vectorised over t.
    ``coll_q``: None or (q_V_l, q_V_r, q_R_l, q_R_r) per interval."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    j = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, t_nodes.size - 2)
    d = t - t_nodes[j]
    z = (P[j] + 1j * W[j]) * np.exp(-1j * d)[:, None]
    if coll_q is not None:
        tau = t_nodes[j + 1] - t_nodes[j]
        z = z + _costate_forcing(coll_q, j, d, tau)
    return z.real


def costates_at(t_nodes, P, W, coll_q, t, scale=1.0):
    """(P, W = -Q) at times t (vectorised), closed form from the node at or before t
    (Eqs. 28/36); beyond the ends the first/last interval is extended. With ``scale``
    (t_bar) the times t are in s and the node is found among ``t_nodes * scale``, the very
    node times a result reports, so that t = t_co selects the post-jump node exactly."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    tn = t_nodes * scale
    j = np.clip(np.searchsorted(tn, t, side="right") - 1, 0, t_nodes.size - 2)
    d = (t - tn[j]) / scale
    z = (P[j] + 1j * W[j]) * np.exp(-1j * d)[:, None]
    if coll_q is not None:
        z = z + _costate_forcing(coll_q, j, d, t_nodes[j + 1] - t_nodes[j])
    return z.real.copy(), z.imag.copy()


def costate_at(t_nodes, P, W, coll_q, t: float):
    """(P, W = -Q) at one time t, closed form from the nearest node at or before t."""
    j = int(np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, t_nodes.size - 2))
    d = t - t_nodes[j]
    z = (P[j] + 1j * W[j]) * np.exp(-1j * d)
    if coll_q is not None:
        z = z + _costate_forcing(coll_q, j, d, t_nodes[j + 1] - t_nodes[j])
    return z.real.copy(), z.imag.copy()
