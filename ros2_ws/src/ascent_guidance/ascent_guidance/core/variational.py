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
[sin(t_b - sigma); cos(t_b - sigma)] w f/|P| (I - 1_P 1_P^T) dP(sigma), summed over points
with one einsum (linear in the node count).
"""
from __future__ import annotations

import numpy as np

from .terminal import psi_partials


_I3 = np.eye(3)
_PHI_C = np.kron(np.eye(2), _I3)
_PHI_S = np.kron(np.array([[0.0, 1.0], [-1.0, 0.0]]), _I3)


def _phi(d):
    """phi(tau) of Eq. 30."""
    return np.cos(d) * _PHI_C + np.sin(d) * _PHI_S


def _piece_weights(t, tau, f_l, f_m, f_r):
    """The lambda_0-independent part of :func:`_piece_sensitivity` for one jump-free piece:
    (cos(sig - t_a), sin(sig - t_a), sin(t_b - sig), cos(t_b - sig), w) at the Simpson
    points sig (w: Simpson weight x f)."""
    ta, tb = t[0], t[-1]
    sig = np.concatenate([t[:-1], t[:-1] + 0.5 * tau, t[1:]])
    w = np.concatenate([tau / 6.0 * f_l, 4.0 * tau / 6.0 * f_m, tau / 6.0 * f_r])
    d = sig - ta
    th = tb - sig
    return (np.cos(d)[:, None, None], np.sin(d)[:, None, None], np.sin(th), np.cos(th), w,
            _phi(tb - ta))


def _piece_sensitivity(weights, P_l, P_m, P_r, G):
    """dS(t_b) contributed by the thrust integrals of one jump-free piece, for dlambda(t_a)=G;
    ``weights``: :func:`_piece_weights` of the piece.

    Returns (6, 6): rows [dR; dV] at the piece end, columns d lambda_0.
    """
    cd, sd, sth, cth, w = weights[:5]
    Pp = np.concatenate([P_l, P_m, P_r])
    pn = np.sqrt(np.einsum("ij,ij->i", Pp, Pp))
    u = Pp / pn[:, None]
    # w f / |P| (I - u u^T) dP,  dP = cos(sig - ta) G_top + sin(sig - ta) G_bot
    dP = cd * G[None, :3, :] + sd * G[None, 3:, :]
    proj = dP - u[:, :, None] * np.einsum("pk,pkj->pj", u, dP)[:, None, :]
    contrib = (w / pn)[:, None, None] * proj
    dR = np.einsum("p,pij->ij", sth, contrib)
    dV = np.einsum("p,pij->ij", cth, contrib)
    return np.vstack([dR, dV])


def _pieces(seg):
    """Jump-free pieces [(a, b, weights)] of ``seg`` (cached on it: the inner Newton
    evaluates the Jacobian on the same nodes for every lambda_0)."""
    c = getattr(seg, "_pieces", None)
    if c is not None:
        return c
    t, tau = seg.t, seg.tau
    N = t.size
    f_l, f_r, f_m = seg.f[:-1], seg.f_end, seg.f_mid
    bounds = [(0, N - 1)] if seg.k_co is None else [(0, seg.k_co), (seg.k_co, N - 1)]
    out = []
    for a, b in bounds:
        isl = slice(a, b)
        out.append((a, b, _piece_weights(t[a:b + 1], tau[isl], f_l[isl], f_m[isl],
                                         f_r[isl])))
    seg._pieces = out
    return out


def sensitivities(seg, traj, jump=None, want_co=False):
    """dS_f / d lambda_0 and d lambda_f / d lambda_0 (the Theta blocks of A12); with
    ``want_co`` also dS(t_co-) / d lambda_0 (None when there is no cutoff ahead)."""
    dS = np.zeros((6, 6))
    G = np.eye(6)
    dS_co = None
    for ip, (a, b, wts) in enumerate(_pieces(seg)):
        if ip == 1:
            dS_co = dS.copy()
            # A10-A11: dW(t_co+) = dW(t_co-) - d(pi 1_R)/dU dU(t_co-)
            k = seg.k_co
            DR, DV, DP = jump.partials(traj.R[k], traj.V[k], traj.P[k])
            dpi1r = DR @ dS[:3] + DV @ dS[3:] + DP @ G[:3]
            G = G.copy()
            G[3:] -= dpi1r
        isl = slice(a, b)
        Pn = traj.P[a:b + 1]
        sens = _piece_sensitivity(wts, Pn[:-1], traj.P_mid[isl], Pn[1:], G)
        ph = wts[5]
        dS = ph @ dS + sens
        G = ph @ G
    if want_co:
        return dS, G, dS_co
    return dS, G


def jacobian(seg, traj, nv, jump=None, with_cutoff=False):
    """Jacob = Psi_S Theta_12 + Psi_lambda Theta_22 (A16), 6x6; ``with_cutoff`` also
    returns d h(t_co) / d lambda_0 = 1_R^T dR(t_co) / d lambda_0 (6,)."""
    dS, dL, dS_co = sensitivities(seg, traj, jump, want_co=True)
    PS, PL = psi_partials(traj.R[-1], traj.V[-1], traj.P[-1], traj.W[-1], nv.r_fs,
                          nv.plane_normal)
    J = PS @ dS + PL @ dL
    if not with_cutoff:
        return J
    Rc = traj.R[seg.k_co]
    return J, (Rc / np.sqrt(Rc @ Rc)) @ dS_co[:3]
