"""Variational sweep of the Appendix (A1-A13) and the Jacobian d Psi / d lambda_0 (A14-A16).

With nodes, collocation terms and lambda_m held fixed (PAPER_NOTES 11), a variation
d lambda_0 propagates as dU(t_i + tau) = Phi(tau) dU(t_i) (A1-A2) with

    d I_c / d lambda(t_i) = [K(0) + 4 K(tau/2) + K(tau)] tau / 6              (A8)
    d I_s / d lambda(t_i) = [4 K(tau/2) sin(tau/2) + K(tau) sin(tau)] tau / 6  (A9, sin
                                                                 form, PAPER_NOTES 13)
    K(sigma) = f(sigma) / |P| [I - 1_P 1_P^T] Lambda(sigma),  Lambda = [cos I, sin I] (A6-A7)

f = T_vac / m off the limit and a_bar on it (m deleted from A7 on the limit). At t_co the
jump matrix M_co of A10 acts on the -Q rows with d(pi 1_R)/dU of A11 (corrected pi).

Evaluated here in closed form: the product of Phi's over the nodes of a jump-free piece
(A13) is applied point by point, because Phi(a) Phi(b) = Phi(a + b) for the phi blocks, so
the contribution of the Simpson point sigma to dS at the end t_b of the piece is
[sin(t_b - sigma); cos(t_b - sigma)] w f/|P| (I - 1_P 1_P^T) dP(sigma), summed over the
points in one compiled loop (:func:`_sweep`, linear in the node count).
"""
from __future__ import annotations

import numpy as np

from vehicle_sim.jit import njit

from .slopes import MODEL
from .terminal import jump_partials_at, psi_partials
from .vacuum import jump_args


@njit
def _piece(t, tau, f_l, f_m, f_r, P, P_mid, a, b, G, dS):
    """dS(t_b) = Phi(t_b - t_a) dS(t_a) + the thrust integrals' part of the piece a..b (for
    dlambda(t_a) = G), and G = Phi(t_b - t_a) G at its end (A13); in place, (6, 6) each,
    rows [dR; dV] / [dP; dW], columns d lambda_0.

    Simpson point sig of interval i (t_i, midpoint, t_i+1; weight w f): dP(sig) = cos(sig -
    t_a) G_P + sin(sig - t_a) G_W, its part w f/|P| (I - 1_P 1_P^T) dP on dV at t_b is
    rotated by cos(t_b - sig) and on dR by sin(t_b - sig)."""
    ta, tb = t[a], t[b]
    acc = np.zeros((6, 6))
    dP = np.empty((3, 6))
    for i in range(a, b):
        for s in range(3):
            if s == 0:
                sig, w, p = t[i], tau[i] / 6.0 * f_l[i], P[i]
            elif s == 1:
                sig, w, p = t[i] + 0.5 * tau[i], 4.0 * tau[i] / 6.0 * f_m[i], P_mid[i]
            else:
                sig, w, p = t[i + 1], tau[i] / 6.0 * f_r[i], P[i + 1]
            cd, sd = np.cos(sig - ta), np.sin(sig - ta)
            sth, cth = np.sin(tb - sig), np.cos(tb - sig)
            pn = np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
            u0, u1, u2 = p[0] / pn, p[1] / pn, p[2] / pn
            for c in range(6):
                for r in range(3):
                    dP[r, c] = cd * G[r, c] + sd * G[r + 3, c]
                ud = u0 * dP[0, c] + u1 * dP[1, c] + u2 * dP[2, c]
                for r in range(3):
                    pr = (w / pn) * (dP[r, c] - p[r] / pn * ud)
                    acc[r, c] += sth * pr
                    acc[r + 3, c] += cth * pr
    c, s = np.cos(tb - ta), np.sin(tb - ta)
    for col in range(6):
        for r in range(3):
            x, y = dS[r, col], dS[r + 3, col]
            dS[r, col] = c * x + s * y + acc[r, col]
            dS[r + 3, col] = -s * x + c * y + acc[r + 3, col]
            x, y = G[r, col], G[r + 3, col]
            G[r, col] = c * x + s * y
            G[r + 3, col] = -s * x + c * y


@njit
def _sweep(t, tau, f_l, f_m, f_r, P, P_mid, k_co, DR, DV, DP):
    """dS_f / d lambda_0, d lambda_f / d lambda_0 (Theta blocks of A12) and dS(t_co-) /
    d lambda_0 (zeros without a cutoff ahead, k_co < 0); at t_co the jump of A10-A11,
    dW(t_co+) = dW(t_co-) - d(pi 1_R)/dU dU(t_co-), with its partials DR, DV, DP (3x3)."""
    N = t.size
    dS = np.zeros((6, 6))
    G = np.eye(6)
    dS_co = np.zeros((6, 6))
    if k_co < 0:
        _piece(t, tau, f_l, f_m, f_r, P, P_mid, 0, N - 1, G, dS)
        return dS, G, dS_co
    _piece(t, tau, f_l, f_m, f_r, P, P_mid, 0, k_co, G, dS)
    dS_co[:, :] = dS
    d = DR @ dS[:3] + DV @ dS[3:] + DP @ G[:3]
    G[3:] -= d
    _piece(t, tau, f_l, f_m, f_r, P, P_mid, k_co, N - 1, G, dS)
    return dS, G, dS_co


@njit
def _jacobian(t, tau, f, f_mid, f_end, R, V, P, W, P_mid, k, jump, model, r_fs, one_f):
    """(Jacob of A16, d h(t_co) / d lambda_0) for the nodal solution (R, V, P, W, P_mid);
    k = k_co (< 0: no cutoff ahead, then d h / d lambda_0 = 0); ``jump`` =
    :attr:`.terminal.Jump.args`, ``model`` = :data:`.slopes.MODEL`."""
    if k >= 0:
        DR, DV, DP = jump_partials_at(R[k], V[k], P[k], jump, model)
    else:
        DR = DV = DP = np.zeros((3, 3))
    dS, G, dS_co = _sweep(t, tau, f, f_mid, f_end, P, P_mid, k, DR, DV, DP)
    PS, PL = psi_partials(R[-1], V[-1], P[-1], W[-1], r_fs, one_f)
    J = PS @ dS + PL @ G
    dh = np.zeros(6)
    if k >= 0:
        r = np.sqrt(R[k, 0] ** 2 + R[k, 1] ** 2 + R[k, 2] ** 2)
        for c in range(6):
            dh[c] = (R[k, 0] * dS_co[0, c] + R[k, 1] * dS_co[1, c] + R[k, 2] * dS_co[2, c]) / r
    return J, dh


def jacobian(seg, traj, nv, jump=None, with_cutoff=False):
    """Jacob = Psi_S Theta_12 + Psi_lambda Theta_22 (A16), 6x6; ``with_cutoff`` also
    returns d h(t_co) / d lambda_0 = 1_R^T dR(t_co) / d lambda_0 (6,)."""
    out = _jacobian(seg.t, seg.tau, seg.f, seg.f_mid, seg.f_end, traj.R, traj.V, traj.P,
                    traj.W, traj.P_mid, -1 if seg.k_co is None else seg.k_co,
                    jump_args(seg, jump), MODEL, nv.r_fs, nv.plane_normal)
    if not with_cutoff:
        return out[0]
    return out[0], out[1]
