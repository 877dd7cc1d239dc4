"""Closed-form state/costate propagation over the segmented intervals (Eqs. 26-38).

Nondimensional (omega = 1). Over an interval t_i .. t_i + tau (Fig. 2):

  S(t_i+tau) = phi S(t_i) + Gamma_I [I_c; I_s] + Gamma_p p_Vi          (Eqs. 27, 35)
  lambda(t_i+tau) = phi lambda(t_i) + Gamma_q [q_Vi; q_Ri]             (Eqs. 28, 36)

with S = [R; V], lambda = [P; -Q] (Eq. 26), phi, Gamma_I of Eq. 30 (T_vac/m replaced by
a_bar on the acceleration limit, Eq. 34), Gamma_p, Gamma_q of Eq. 38, and the thrust
integrals I_c, I_s of Eq. 32 by Simpson's rule (Eq. 33) on the interval's two ends and
midpoint; the integrand is 1_p f cos/sin with f = T_vac/m off the limit and a_bar on it.
The RL10-cutoff jump Q(t_co-) = Q(t_co+) - pi 1_R (Eq. 23) is applied at the node t_co.

Implementation note (same algebra, complex form): with z_S = R + iV and z_lambda = P - iQ,
phi(tau) is multiplication by exp(-i tau), Gamma_I [I_c; I_s] = i exp(-i tau) T (I_c + i I_s),
Gamma_p p = (1 - exp(-i tau)) p and Gamma_q [q_V; q_R] = (q_V + i q_R)(1 - exp(-i tau))/i.
In the frame rotating with exp(i (t - t_ref)) the per-interval recursions of Eqs. 27/35 and
28/36 become cumulative sums, so the cost is linear in the node count; the sums run in
compiled loops (:func:`_prepare`, :func:`sweep`; numba, :mod:`vehicle_sim.jit`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicle_sim.jit import njit

from .segments import Segments
from .slopes import MODEL
from .terminal import jump_at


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

    @classmethod
    def from_sweep(cls, zs, zc, zm, W_minus, pi, k) -> "Trajectory":
        """The trajectory of :func:`sweep`'s output (k = k_co, < 0: no cutoff ahead)."""
        return cls(R=zs.real, V=zs.imag, P=zc.real, W=zc.imag, P_mid=zm.real,
                   W_co_minus=W_minus if k >= 0 else None, pi=pi)


def propagate(seg: Segments, R0, V0, P0, W0, coll=None, jump=None) -> Trajectory:
    """Propagate S and lambda from t0 over all nodes.

    ``coll``: None (vacuum) or (p_V, q_V, q_R) per interval, each (n,3) piecewise constants
    (Eqs. 35-38), or (p_V_l, p_V_r, q_V_l, q_V_r, q_R_l, q_R_r): values at the left and right
    end of each interval, varying linearly in between (``collocation='linear'``; with equal
    ends this is exactly Eqs. 35-38).
    ``jump``: the :class:`.terminal.Jump` at t_co (Eq. 23 with the corrected pi; None when
    there is no cutoff ahead).

    All nodes at once: the costates are first propagated without the jump (Eqs. 28/36), the
    states of phase 1 give R(t_co), V(t_co) and pi, the jump's closed-form effect
    -i pi 1_R exp(-i (t - t_co)) is added for t >= t_co, and then the Simpson increments of
    all intervals (Eq. 33) are accumulated in the rotating frame (compiled: :func:`sweep`).
    """
    k = -1 if seg.k_co is None else seg.k_co
    jargs = jump_args(seg, jump)
    zc0 = np.asarray(P0, dtype=float) + 1j * np.asarray(W0, dtype=float)
    zs0 = np.asarray(R0, dtype=float) + 1j * np.asarray(V0, dtype=float)
    prep = _prepare(seg.t, seg.tau, seg.f, seg.f_mid, seg.f_end, *coll_arrays(coll))
    return Trajectory.from_sweep(*sweep(*prep, k, zs0, zc0, jargs, MODEL), k)


_NO_JUMP = (0.0, 1.0, 0.0, 1.0, 0.0, 1.0)


def jump_args(seg: Segments, jump) -> tuple:
    """The kernels' jump arguments (:attr:`.terminal.Jump.args`); a placeholder when there
    is no cutoff ahead. A cutoff ahead without a jump is a caller's error."""
    if jump is not None:
        return jump.args
    if seg.k_co is not None:
        raise ValueError("jump: the segments have an RL10 cutoff ahead (k_co) but no jump "
                         "multiplier was given")
    return _NO_JUMP


@njit
def sweep(E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0, zc0, jump, model):
    """:func:`propagate` on the arrays of :func:`_prepare`: (z_S, z_lambda at the nodes,
    z_lambda at the midpoints, -Q(t_co-), pi); k = k_co (< 0: no cutoff ahead); ``jump`` =
    :attr:`.terminal.Jump.args`, ``model`` = :data:`.slopes.MODEL` (the exit-pressure term
    A_e2 p_a of pi at the altitude of t_co)."""
    zc, zm, un, um, inc, zs_co = _sweep_costates(E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0,
                                                 zc0)
    W_minus = np.zeros(3)
    pi = 0.0
    if k >= 0:
        R = zs_co.real.copy()
        P = zc[k].real.copy()
        for j in range(3):
            W_minus[j] = zc[k, j].imag
        pi = jump_at(R, zs_co.imag.copy(), P, jump, model)
    zs = _sweep_states(E, Em, cl, cm, cr, pv_inc, k, pi, zs0, zs_co, zc, zm, un, um, inc)
    return zs, zc, zm, W_minus, pi


@njit
def _unit_rows(z, out, i0):
    """out[i] = Re z[i] / |Re z[i]| for i >= i0 (the primer direction 1_p)."""
    for i in range(i0, z.shape[0]):
        a, b, c = z[i, 0].real, z[i, 1].real, z[i, 2].real
        nrm = np.sqrt(a * a + b * b + c * c)
        out[i, 0], out[i, 1], out[i, 2] = a / nrm, b / nrm, c / nrm


@njit
def _increments(cl, cm, cr, pv_inc, un, um, inc, i0):
    """Simpson increments of Eq. 33 in the rotating frame for the intervals i >= i0."""
    for i in range(i0, cl.size):
        for j in range(3):
            inc[i, j] = 1j * (cl[i] * un[i, j] + cm[i] * um[i, j] + cr[i] * un[i + 1, j])
            if pv_inc.shape[0]:
                inc[i, j] += pv_inc[i, j]


@njit
def _sweep_costates(E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0, zc0):
    """Costates without the jump at the nodes and midpoints (Eqs. 28/36), their primer
    directions, the Simpson increments (Eq. 33) and, with a cutoff ahead (k >= 0), the state
    z_S = R + iV at t_co."""
    N = E.size
    n = N - 1
    zc = np.empty((N, 3), dtype=np.complex128)
    zm = np.empty((n, 3), dtype=np.complex128)
    for i in range(N):
        for j in range(3):
            zc[i, j] = zc0[j] / E[i]
            if Cn.shape[0]:
                zc[i, j] += Cn[i, j]
    for i in range(n):
        for j in range(3):
            zm[i, j] = zc0[j] / Em[i]
            if Cm.shape[0]:
                zm[i, j] += Cm[i, j]
    un = np.empty((N, 3))
    um = np.empty((n, 3))
    _unit_rows(zc, un, 0)
    _unit_rows(zm, um, 0)
    inc = np.empty((n, 3), dtype=np.complex128)
    _increments(cl, cm, cr, pv_inc, un, um, inc, 0)
    zs_co = zs0.copy()
    if k >= 0:
        for i in range(k):
            for j in range(3):
                zs_co[j] += inc[i, j]
        for j in range(3):
            zs_co[j] = zs_co[j] / E[k]
    return zc, zm, un, um, inc, zs_co


@njit
def _sweep_states(E, Em, cl, cm, cr, pv_inc, k, pi, zs0, zs_co, zc, zm, un, um, inc):
    """The jump -pi 1_R on Q at t_co (Eq. 23; imaginary in z = P - iQ, so P(t_co) and the
    intervals of phase 1 keep their values), rotated by exp(-i (t - t_co)) to the later
    nodes and midpoints, their increments renewed, and the states at every node by the
    cumulative sum of the increments (Eqs. 27/35). Updates zc, zm, un, um, inc in place."""
    N = E.size
    n = N - 1
    if k >= 0:
        r = np.sqrt(zs_co[0].real ** 2 + zs_co[1].real ** 2 + zs_co[2].real ** 2)
        for j in range(3):
            dj = -1j * pi * zs_co[j].real / r
            for i in range(k, N):
                zc[i, j] += dj * (E[k] / E[i])
            for i in range(k, n):
                zm[i, j] += dj * (E[k] / Em[i])
        _unit_rows(zc, un, k + 1)
        _unit_rows(zm, um, k)
        _increments(cl, cm, cr, pv_inc, un, um, inc, k)
    zs = np.empty((N, 3), dtype=np.complex128)
    for j in range(3):
        acc = 0j
        zs[0, j] = zs0[j] / E[0]
        for i in range(n):
            acc += inc[i, j]
            zs[i + 1, j] = (acc + zs0[j]) / E[i + 1]
    return zs


_NONE_R = np.zeros((0, 3))


def coll_arrays(coll) -> tuple:
    """The arguments of :func:`_prepare` after the segment arrays for the collocation terms
    ``coll`` (None, (p_V, q_V, q_R) or their left / right ends): (p_V l, r, q_V l, r,
    q_R l, r, whether there are terms)."""
    if coll is None:
        return _NONE_R, _NONE_R, _NONE_R, _NONE_R, _NONE_R, _NONE_R, False
    if len(coll) == 3:
        pv, qv, qr = coll
        return pv, pv, qv, qv, qr, qr, True
    pl, pr, qvl, qvr, qrl, qrr = coll
    return pl, pr, qvl, qvr, qrl, qrr, True


@njit
def _K(s, e):
    """K(s) = int_0^s exp(-i (s - u)) u du (linear forcing of the phi oscillator), with
    e = exp(-i s); floats or arrays of one shape."""
    return s * (1.0 - e) / 1j - (1.0 + 1j * s) * e + 1.0


@njit
def _prepare(t, tau, f, f_mid, f_end, pl, pr, qvl, qvr, qrl, qrr, with_coll):
    """Rotations E = exp(i (t - t0)) at the nodes and midpoints, the Simpson weights x f x E
    of the interval ends and midpoints (Eq. 33), and with collocation terms (``with_coll``;
    p_V, q_V, q_R at the left (l) and right (r) ends, constant or linear in the interval;
    q = q_V + i q_R formed here) the forcing of Eq. 36 in closed form at the nodes and
    midpoints, z(t_i + s) = e^{-is} z_i + q_l (1 - e^{-is})/i + (q_r - q_l)/tau K(s),
    accumulated in the rotating frame, and Gamma_p p of Eqs. 35, 38 for p linear in the
    interval,
    p_l (1 - e^{-i tau}) + i (p_r - p_l)/tau K(tau) (empty arrays without terms)."""
    N = t.size
    n = N - 1
    E = np.empty(N, dtype=np.complex128)
    Em = np.empty(n, dtype=np.complex128)
    for i in range(N):
        E[i] = np.exp(1j * (t[i] - t[0]))
    for i in range(n):
        Em[i] = np.exp(1j * ((t[i] - t[0]) + 0.5 * tau[i]))
    cl = np.empty(n, dtype=np.complex128)
    cm = np.empty(n, dtype=np.complex128)
    cr = np.empty(n, dtype=np.complex128)
    for i in range(n):
        w = tau[i] / 6.0
        cl[i] = w * f[i] * E[i]
        cm[i] = 4.0 * w * f_mid[i] * Em[i]
        cr[i] = w * f_end[i] * E[i + 1]
    if not with_coll:
        e = np.zeros((0, 3), dtype=np.complex128)
        return E, Em, e, e.copy(), cl, cm, cr, e.copy()
    Cn = np.zeros((N, 3), dtype=np.complex128)
    Cm = np.empty((n, 3), dtype=np.complex128)
    pv_inc = np.empty((n, 3), dtype=np.complex128)
    acc = np.zeros(3, dtype=np.complex128)
    for i in range(n):
        eh = np.exp(-0.5j * tau[i])
        ef = np.exp(-1j * tau[i])
        Kf = _K(tau[i], ef) / tau[i]
        Kh = _K(0.5 * tau[i], eh) / tau[i]
        for j in range(3):
            ql = qvl[i, j] + 1j * qrl[i, j]
            dq = (qvr[i, j] + 1j * qrr[i, j]) - ql
            acc[j] += E[i + 1] * (ql * ((1.0 - ef) / 1j) + dq * Kf)
            Cn[i + 1, j] = acc[j] / E[i + 1]
            Cm[i, j] = eh * Cn[i, j] + ql * ((1.0 - eh) / 1j) + dq * Kh
            pv_inc[i, j] = E[i + 1] * (pl[i, j] * (1.0 - ef) + 1j * (pr[i, j] - pl[i, j]) * Kf)
    return E, Em, Cn, Cm, cl, cm, cr, pv_inc


def forcing(ql, qr, d, tau, e):
    """The forcing part of Eq. 36 a time d into an interval of length tau, for terms q = q_V +
    i q_R varying linearly from q_l to q_r (constant: q_l = q_r), e = exp(-i d): q_l (1 -
    e)/i + (q_r - q_l) K(d) / tau. Floats or arrays."""
    return ql * ((1.0 - e) / 1j) + (qr - ql) * (_K(d, e) / tau)


_forcing_point = njit(forcing)


def _costate_forcing(coll_q, j, d, tau):
    """Forcing part of Eq. 36 a time d into interval j; coll_q = (q_V_l, q_V_r, q_R_l, q_R_r)."""
    ql = coll_q[0][j] + 1j * coll_q[2][j]
    qr = coll_q[1][j] + 1j * coll_q[3][j]
    d = np.asarray(d, dtype=float)[..., None]
    tau = np.asarray(tau, dtype=float)[..., None]
    return forcing(ql, qr, d, tau, np.exp(-1j * d))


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
    # (= np.clip of the index, on Python ints)
    j = min(max(int(np.searchsorted(t_nodes, t, side="right")) - 1, 0), t_nodes.size - 2)
    d = t - t_nodes[j]
    z = (P[j] + 1j * W[j]) * np.exp(-1j * d)
    if coll_q is not None:
        z = z + _costate_forcing(coll_q, j, d, t_nodes[j + 1] - t_nodes[j])
    return z.real.copy(), z.imag.copy()
