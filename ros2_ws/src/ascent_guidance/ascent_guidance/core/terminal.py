"""Terminal conditions (Eqs. 12, 22; A14-A17), the RL10-cutoff jump (Eqs. 23-25; A10-A11)
and the mass costate lambda_m (PAPER_NOTES 1), nondimensional.

Psi(S_f, lambda_f) = [ (R.R - r_fs^2)/2, R.1_f, V.1_f, V.R,
                       P.R - (r_fs/|V|)^2 Q.V,  P.1_V - 1 ]                  (Eqs. 12, 22)

The last row fixes the costate scale (P.1_V = 1, PAPER_NOTES 5). Partials as in A17 with
the corrections of PAPER_NOTES 6: Q_bar = Q - 2 (Q.1_V) 1_V, Psi_P^T = [0 0 0 0 R 1_V],
row 6 of Psi_V^T = H_V P with H_V = (I - 1_V 1_V^T)/|V|; Psi_lambda = [Psi_P, -Psi_Q].

Jump multiplier, from H continuity at t_co (Eq. 25) instead of the printed Eq. 24
(PAPER_NOTES 1): every Hamiltonian term that switches at cutoff enters,

    pi = [ (T2 - A_e2 p_a) |P| / m - lambda_m T2 / c2 ] / (1_R . V)     at t_co,

with A_e2 p_a = 0 in vacuum and lambda_m lagged (held fixed in the inner Newton, PAPER_NOTES
11). Its partials (A11, re-derived): pi_P = (T2 - A_e2 p_a) 1_P / (m 1_R.V),
pi_V = -pi 1_R / (1_R.V), pi_R = -pi H_R V / (1_R.V) - A_e2 p_a'(h) |P| 1_R / (m 1_R.V).
"""
from __future__ import annotations

import numpy as np

from vehicle_sim.jit import njit

from .segments import PH_BOTH, PH_LIMIT
from .slopes import MODEL, rl10_terms


@njit
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit
def psi(R, V, P, W, r_fs, one_f):
    """The six terminal residuals of Eqs. 12 and 22 (W = -Q)."""
    vv = _dot(V, V)
    k2 = r_fs * r_fs / vv
    out = np.empty(6)
    out[0] = 0.5 * (_dot(R, R) - r_fs * r_fs)
    out[1] = _dot(R, one_f)
    out[2] = _dot(V, one_f)
    out[3] = _dot(V, R)
    out[4] = _dot(P, R) + k2 * _dot(W, V)
    out[5] = _dot(P, V) / np.sqrt(vv) - 1.0
    return out


@njit
def psi_partials(R, V, P, W, r_fs, one_f):
    """d Psi / d S_f (6x6, S = [R; V]) and d Psi / d lambda_f (6x6, lambda = [P; W]) (A17)."""
    vv = _dot(V, V)
    vn = np.sqrt(vv)
    k2 = r_fs * r_fs / vv
    one_v = V / vn
    Q = -W
    Qbar = Q - 2.0 * _dot(Q, one_v) * one_v
    # the rows of A17 assembled in place (the same entries as stacking the row vectors)
    PS = np.zeros((6, 6))
    PL = np.zeros((6, 6))
    for j in range(3):
        PS[0, j] = R[j]
        PS[1, j] = one_f[j]
        PS[3, j] = V[j]
        PS[4, j] = P[j]
        PS[2, 3 + j] = one_f[j]
        PS[3, 3 + j] = R[j]
        PS[4, 3 + j] = -k2 * Qbar[j]
        # H_V P, H_V = (I - 1_V 1_V^T) / |V|
        PS[5, 3 + j] = (P[j] - one_v[j] * _dot(one_v, P)) / vn
        PL[4, j] = R[j]
        PL[5, j] = one_v[j]
        PL[4, 3 + j] = k2 * V[j]          # = -Psi_Q
    return PS, PL


@njit
def jump_pi(R, V, P, T2, D2, m, lam_m, c2):
    """pi of Eq. 25 (module docstring), D2 = A_e2 p_a at t_co."""
    r = np.sqrt(_dot(R, R))
    return ((T2 - D2) * np.sqrt(_dot(P, P)) / m - lam_m * T2 / c2) / (_dot(R, V) / r)


@njit
def jump_partials(R, V, P, T2, D2, dD2, m, lam_m, c2):
    """d(pi 1_R)/dR, /dV, /dP (3x3 each), A11 with the corrected pi; dD2 = d(A_e2 p_a)/dh."""
    r = np.sqrt(_dot(R, R))
    one_r = R / r
    den = _dot(one_r, V)
    pn = np.sqrt(_dot(P, P))
    pi = jump_pi(R, V, P, T2, D2, m, lam_m, c2)
    # H_R V, H_R = (I - 1_R 1_R^T) / r
    HRV = (V - one_r * _dot(one_r, V)) / r
    pi_P = (T2 - D2) * (P / pn) / (m * den)
    pi_V = -pi * one_r / den
    pi_R = -pi * HRV / den - dD2 * pn / (m * den) * one_r
    DR = np.empty((3, 3))
    DV = np.empty((3, 3))
    DP = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            HR = ((1.0 if i == j else 0.0) - one_r[i] * one_r[j]) / r
            DR[i, j] = one_r[i] * pi_R[j] + pi * HR
            DV[i, j] = one_r[i] * pi_V[j]
            DP[i, j] = one_r[i] * pi_P[j]
    return DR, DV, DP


@njit
def _rl10(R, jump, model):
    """(A_e2 p_a, its d/dh) at the altitude of R for ``jump`` = :attr:`Jump.args`
    (zeros in vacuum: A_e2 / W_bar given as 0)."""
    f, rs = jump[4], jump[5]
    if f == 0.0:
        return 0.0, 0.0
    kinks, blend, lefts, widths, coef, ceil = model
    return rl10_terms(np.sqrt(_dot(R, R)) - 1.0, f, rs, kinks, blend, lefts, widths, coef,
                      ceil)


@njit
def jump_at(R, V, P, jump, model):
    """pi at the state (R, V, P) of t_co; ``jump`` = :attr:`Jump.args`, ``model`` =
    :data:`.slopes.MODEL`."""
    return jump_pi(R, V, P, jump[0], _rl10(R, jump, model)[0], jump[1], jump[2], jump[3])


@njit
def jump_partials_at(R, V, P, jump, model):
    """:func:`jump_partials` at the state (R, V, P) of t_co (see :func:`jump_at`)."""
    D2, dD2 = _rl10(R, jump, model)
    return jump_partials(R, V, P, jump[0], D2, dD2, jump[1], jump[2], jump[3])


class Jump:
    """Jump multiplier at t_co with lagged lambda_m (and exit-pressure term in the atmosphere).

    ``p_rl10``: the exit-pressure term :class:`.slopes.RL10Exit` (``p_rl10(h) -> (A_e2 p_a,
    d(A_e2 p_a)/dh)`` nondimensional), or None in vacuum. ``args``: (T2, m_co, lambda_m, c2,
    A_e2 / W_bar, r_bar) for the compiled kernels (:func:`jump_at`, :func:`jump_partials_at`).
    """

    def __init__(self, nv, m_co: float, lam_m: float, p_rl10=None):
        self.nv, self.m, self.lam_m, self.p_rl10 = nv, m_co, lam_m, p_rl10
        f, rs = (0.0, 1.0) if p_rl10 is None else p_rl10.args
        self.args = (float(nv.T2), float(m_co), float(lam_m), float(nv.c2), f, rs)

    def __call__(self, R, V, P) -> float:
        return jump_at(_vec(R), _vec(V), _vec(P), self.args, MODEL)

    def partials(self, R, V, P):
        """d(pi 1_R)/dR, /dV, /dP (3x3 each), A11 with the corrected pi."""
        return jump_partials_at(_vec(R), _vec(V), _vec(P), self.args, MODEL)


def _vec(x):
    return np.asarray(x, dtype=float)


def lambda_m_nodes(nv, seg, traj, D_lr=None, D_f=0.0, PpV_f=0.0):
    """Mass costate at the nodes, propagated backwards from H(t_f) = 0 (PAPER_NOTES 1).

    On the limit arc lambda_m' = a_bar lambda_m / c1 (exact exponential); off it
    lambda_m' = (T_vac - D) |P| / m^2, the T_vac part by Simpson on the same nodes, the
    atmospheric part (D = A + A_e p_a at the interval ends ``D_lr = (D_left, D_right)``, None
    in vacuum) by the trapezoid rule. H(t_f) = 0 on the limit arc gives
    lambda_m(t_f) = c1 [P.(-R + a_bar 1_p + p_V) + Q.V] / (a_bar m_f + D_f),
    with ``PpV_f`` = P.p_V at t_f (axial terms deleted) and D_f = A + A_e1 p_a at t_f.
    """
    n = seg.tau.size
    Dl, Dr = (np.zeros(n), np.zeros(n)) if D_lr is None else D_lr
    return _lambda_m(nv.a_bar, nv.c1, nv.T1, nv.T2, seg.kind, seg.tau, seg.m, seg.m_mid,
                     traj.R[-1], traj.V[-1], traj.P, traj.W[-1], traj.P_mid,
                     np.asarray(Dl, dtype=float), np.asarray(Dr, dtype=float), float(D_f),
                     float(PpV_f))


@njit
def _lambda_m(a, c1, T1, T2, kind, tau, m, m_mid, R, V, P, W, P_mid, Dl, Dr, D_f, PpV_f):
    """:func:`lambda_m_nodes` on arrays (W = -Q at t_f; D = 0 in vacuum)."""
    n = tau.size
    N = n + 1
    pn = np.empty(N)
    for i in range(N):
        pn[i] = np.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2)
    Pf = P[N - 1]
    lam = np.empty(N)
    lam[N - 1] = c1 * (-_dot(Pf, R) + a * pn[N - 1] + PpV_f - _dot(W, V)) / (a * m[N - 1] + D_f)
    # backward sweep: additive off the limit, multiplicative on it
    for i in range(n - 1, -1, -1):
        if kind[i] == PH_LIMIT:
            lam[i] = lam[i + 1] * np.exp(-a * tau[i] / c1)
            continue
        thrust = T1 + T2 if kind[i] == PH_BOTH else T1
        pm = np.sqrt(P_mid[i, 0] ** 2 + P_mid[i, 1] ** 2 + P_mid[i, 2] ** 2)
        g_l = thrust * pn[i] / m[i] ** 2
        g_r = thrust * pn[i + 1] / m[i + 1] ** 2
        g_m = thrust * pm / m_mid[i] ** 2
        integ = (tau[i] * (g_l + 4 * g_m + g_r) / 6.0
                 - 0.5 * tau[i] * (Dl[i] * pn[i] / m[i] ** 2 + Dr[i] * pn[i + 1] / m[i + 1] ** 2))
        lam[i] = lam[i + 1] - integ
    return lam


def hamiltonian_vacuum(nv, seg, traj, lam_m):
    """H at every node (right-hand value; vacuum, linear gravity) for checks (Eq. 14)."""
    pn = np.linalg.norm(traj.P, axis=1)
    kind = np.append(seg.kind, seg.kind[-1])
    thrust = np.where(kind == PH_BOTH, nv.T1 + nv.T2, nv.T1)
    f = np.where(kind == PH_LIMIT, nv.a_bar, thrust / seg.m)
    mdot = np.where(kind == PH_LIMIT, nv.a_bar * seg.m / nv.c1,
                    np.where(kind == PH_BOTH, nv.T1 / nv.c1 + nv.T2 / nv.c2, nv.T1 / nv.c1))
    return (-np.einsum("ij,ij->i", traj.P, traj.R) + f * pn
            - np.einsum("ij,ij->i", traj.W, traj.V) - lam_m * mdot)
