"""Closed-form propagation (Eqs. 27-38) against an independent solve_ivp integration of
Eqs. 3 and 19 with the same primer steering; H continuity at t_co (Eq. 25) with the
corrected pi; the solved open-loop solution re-integrated in vacuum meets Eq. 12."""
import os
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core.segments import PH_BOTH, PH_LIMIT, build_segments  # noqa: E402
from ascent_guidance.core.terminal import Jump, lambda_m_nodes, psi  # noqa: E402
from ascent_guidance.core.vacuum import propagate  # noqa: E402


def _setup(n_intervals, coll_const=None):
    veh, sc, nv = fx.units()
    R0, V0, m0 = veh.initial_state()
    R0, V0, m0 = R0 / sc.r, V0 / sc.v, m0 / sc.m
    one_r, d = fx.up_downrange(nv, R0)
    P0 = 0.9 * one_r + 0.5 * d + np.array([0.0, 0.0, 0.1])
    W0 = np.array([-0.3, 0.4, 0.2])
    seg = build_segments(nv, 0.0, m0, True, False, 85.0 / sc.t, None, n_intervals)
    jump = Jump(nv, seg.m[seg.k_co], 0.42)
    coll = None
    if coll_const == "linear":
        # p_V, q_V, q_R linear in time: the piecewise-linear option reproduces them exactly
        f = _linear_forcing
        tl, tr_ = seg.t[:-1], seg.t[1:]
        coll = (f(tl, 0), f(tr_, 0), f(tl, 1), f(tr_, 1), f(tl, 2), f(tr_, 2))
    elif coll_const is not None:
        n = seg.tau.size
        coll = tuple(np.tile(c, (n, 1)) for c in coll_const)
    tr = propagate(seg, R0, V0, P0, W0, coll=coll, jump=jump)
    return nv, seg, jump, R0, V0, P0, W0, coll_const, tr


_C0 = (np.array([-0.05, 0.01, 0.002]), np.array([0.3, -0.1, 0.05]), np.array([-2.0, 0.4, 0.1]))
_C1 = (np.array([0.2, -0.1, 0.03]), np.array([-1.0, 0.5, 0.2]), np.array([8.0, -3.0, 1.0]))


def _linear_forcing(t, which):
    t = np.atleast_1d(t)
    return _C0[which][None, :] + t[:, None] * _C1[which][None, :]


def _ivp(nv, seg, jump, R0, V0, P0, W0, coll_const):
    """Eqs. 3 and 19 (omega = 1) integrated phase by phase, jump applied at t_co."""
    def forcing(t):
        if coll_const is None:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        if coll_const == "linear":
            return tuple(_linear_forcing(t, w)[0] for w in range(3))
        return coll_const
    y = np.concatenate([R0, V0, P0, W0])
    out = [y]
    for i in range(seg.tau.size):
        ta, tb = seg.t[i], seg.t[i + 1]
        kind, m_a = seg.kind[i], seg.m[i]
        if i == seg.k_co:
            R, V, P = y[:3], y[3:6], y[6:9]
            y = y.copy()
            y[9:] -= jump(R, V, P) * R / np.linalg.norm(R)
            out[-1] = y          # node values at t_co carry the post-jump Q

        def f_thrust(t):
            if kind == PH_LIMIT:
                return nv.a_bar
            T = nv.T1 + (nv.T2 if kind == PH_BOTH else 0.0)
            mdot = nv.T1 / nv.c1 + (nv.T2 / nv.c2 if kind == PH_BOTH else 0.0)
            return T / (m_a - mdot * (t - ta))

        def rhs(t, y):
            R, V, P, W = y[:3], y[3:6], y[6:9], y[9:]
            pv, qv, qr = forcing(t)
            return np.concatenate([V, -R + f_thrust(t) * P / np.linalg.norm(P) + pv,
                                   W + qv, -P + qr])

        sol = solve_ivp(rhs, (ta, tb), y, rtol=1e-12, atol=1e-14, method="DOP853")
        y = sol.y[:, -1]
        out.append(y)
    return np.array(out)


def _errors(n_intervals, coll_const=None):
    nv, seg, jump, R0, V0, P0, W0, cc, tr = _setup(n_intervals, coll_const)
    Y = _ivp(nv, seg, jump, R0, V0, P0, W0, cc)
    k = seg.k_co
    e_state = max(np.max(np.abs(tr.R - Y[:, :3])), np.max(np.abs(tr.V - Y[:, 3:6])))
    dP, dW = np.abs(tr.P - Y[:, 6:9]), np.abs(tr.W - Y[:, 9:])
    e_pre = max(np.max(dP[:k + 1]), np.max(dW[:k]))      # before the jump: no quadrature
    e_post = max(np.max(dP[k + 1:]), np.max(dW[k:]))     # after: via pi(R_co, V_co)
    return e_state, e_pre, e_post


@pytest.mark.parametrize("coll", [None, _C0, "linear"])
def test_closed_form_matches_solve_ivp_to_simpson_accuracy(coll):
    e16, pre16, post16 = _errors(16, coll)
    e32, pre32, post32 = _errors(32, coll)
    # states: Simpson's rule (Eq. 33), 4th order in the node spacing (ratio 16 ideally)
    assert e32 < 2e-8, e32
    assert e16 / e32 > 10.0, (e16, e32)
    # costates before t_co: closed form (Eqs. 28/36), exact up to the integrator tolerance
    assert pre16 < 1e-10 and pre32 < 1e-10, (pre16, pre32)
    # after t_co they inherit the Simpson error of R, V at t_co through pi (Eq. 23)
    assert post16 / post32 > 10.0, (post16, post32)
    assert post32 < 100 * e32, (post32, e32)


def test_corrected_pi_makes_H_continuous_at_cutoff():
    """Eq. 25: H(t_co-) with T1 + T2 and Q(t_co-) equals H(t_co+) with T1 and Q(t_co+)."""
    nv, seg, jump, R0, V0, P0, W0, _, tr = _setup(20)
    k = seg.k_co
    R, V, P = tr.R[k], tr.V[k], tr.P[k]
    m, lam = seg.m[k], jump.lam_m
    pn = np.linalg.norm(P)
    H_minus = (-(P @ R) + (nv.T1 + nv.T2) * pn / m - tr.W_co_minus @ V
               - lam * (nv.T1 / nv.c1 + nv.T2 / nv.c2))
    H_plus = -(P @ R) + nv.T1 * pn / m - tr.W[k] @ V - lam * nv.T1 / nv.c1
    assert abs(H_minus - H_plus) <= 1e-13 * max(1.0, abs(H_plus))
    # the printed Eq. 24 (no lambda_m) would leave a jump in H of lambda_m T2 / c2
    assert lam * nv.T2 / nv.c2 > 1e-3


def test_vacuum_solution_has_H_zero_along_the_trajectory():
    """Linear gravity in vacuum: H is constant (autonomous) and H(t_f) = 0, so the
    back-propagated lambda_m (PAPER_NOTES 1) and the corrected jump must give H ~ 0 at
    every node, to the Simpson accuracy, falling with the node count."""
    from ascent_guidance.core.terminal import hamiltonian_vacuum
    out = []
    for n in (12, 33):
        veh, sc, nv = fx.units()
        sol = fx.launch_solution(False, n)
        seg = build_segments(nv, 0.0, veh.m0 / sc.m, True, False, sol.t_co / sc.t,
                             sol._data["counts"], n - 1)
        t_nodes = seg.t * sc.t
        assert np.allclose(t_nodes, sol.times, atol=1e-9)
        tr = propagate(seg, sol.R[0] / sc.r, sol.V[0] / sc.v, sol.P[0], -sol.Q[0],
                       jump=Jump(nv, seg.m[seg.k_co], sol._data["lam_m_co"]))
        lam = lambda_m_nodes(nv, seg, tr)
        H = hamiltonian_vacuum(nv, seg, tr, lam)
        out.append(np.max(np.abs(H)))
    assert out[1] < 1e-5 and out[0] / out[1] > 5.0, out


def test_open_loop_reintegration_meets_terminal_constraints():
    """The solved vacuum solution (33 nodes) flown with body_axis(t) through an independent
    solve_ivp integration of Eq. 3 (linear gravity, SI) meets Eq. 12 to Simpson accuracy."""
    veh, sc, nv = fx.units()
    sol = fx.launch_solution(False, 33)
    assert sol.success
    w2 = veh.mu / veh.r_e ** 3
    mdot12 = veh.T1 / veh.c1 + veh.T2 / veh.c2

    def rhs(t, y):
        R, V, m = y[:3], y[3:6], y[6]
        b = sol.body_axis(t)
        if t < sol.t_co:
            T, md = veh.T1 + veh.T2, mdot12
        elif t < sol.t_a:
            T, md = veh.T1, veh.T1 / veh.c1
        else:
            T = veh.a_bar * m
            md = T / veh.c1
        return np.concatenate([V, -w2 * R + T / m * b, [-md]])

    R0, V0, m0 = veh.initial_state()
    y = np.concatenate([R0, V0, [m0]])
    for ta, tb in ((0.0, sol.t_co), (sol.t_co, sol.t_a), (sol.t_a, sol.t_f)):
        y = solve_ivp(rhs, (ta, tb), y, rtol=1e-11, atol=1e-9, method="DOP853").y[:, -1]
    R, V, m = y[:3] / sc.r, y[3:6] / sc.v, y[6]
    res = psi(R, V, np.ones(3), np.zeros(3), nv.r_fs, nv.plane_normal)[:4]
    assert abs(m - veh.mf) < 1e-3
    assert np.max(np.abs(res)) < 1e-7, res
    # and the speed the solution predicted
    assert abs(np.linalg.norm(y[3:6]) - sol.final_speed) < 1e-3


def test_primer_between_nodes_is_the_closed_form_propagation():
    """body_axis / primer_at between nodes (Eq. 36) agrees with the propagated midpoints,
    for piecewise-constant and piecewise-linear collocation terms."""
    from ascent_guidance.core.vacuum import primer_at
    for coll_spec in (_C0, "linear"):
        nv, seg, jump, R0, V0, P0, W0, _, tr = _setup(16, coll_spec)
        if coll_spec == "linear":
            f = _linear_forcing
            tl, tr_ = seg.t[:-1], seg.t[1:]
            cq = (f(tl, 1), f(tr_, 1), f(tl, 2), f(tr_, 2))
        else:
            n = seg.tau.size
            cq = tuple(np.tile(coll_spec[w], (n, 1)) for w in (1, 1, 2, 2))
        Pm = primer_at(seg.t, tr.P, tr.W, cq, seg.t_mid)
        assert np.max(np.abs(Pm - tr.P_mid)) < 1e-13
        Pn = primer_at(seg.t, tr.P, tr.W, cq, seg.t[1:] - 1e-13)   # from the left node
        k = seg.k_co            # P is continuous through the jump
        assert np.max(np.abs(Pn - tr.P[1:])) < 1e-12, k


def test_a_cutoff_ahead_needs_its_jump():
    """Segments with an RL10 cutoff ahead propagated without a jump multiplier: an error
    naming the jump, not a silent pi = 0."""
    from ascent_guidance.core.variational import jacobian
    veh, sc, nv = fx.units()
    R0, V0, m0 = veh.initial_state()
    seg = build_segments(nv, 0.0, m0 / sc.m, True, False, 0.3, None, 11)
    assert seg.k_co is not None
    x = np.array([0.1, 0.9, 0.0, 0.2, 0.1, 0.0])
    with pytest.raises(ValueError, match="jump"):
        propagate(seg, R0 / sc.r, V0 / sc.v, x[:3], x[3:])
    tr = propagate(seg, R0 / sc.r, V0 / sc.v, x[:3], x[3:], jump=Jump(nv, seg.m[seg.k_co], 0.4))
    with pytest.raises(ValueError, match="jump"):
        jacobian(seg, tr, nv)


def test_exit_pressure_jump_below_the_atmosphere_is_nan():
    """The atmospheric jump at an altitude below the US76 floor: pi is NaN (the Newton step
    that produced such an iterate is rejected), never a made-up pressure."""
    from ascent_guidance.core.slopes import RL10Exit
    veh, sc, nv = fx.units()
    j = Jump(nv, 0.6, 0.35, RL10Exit(veh.Ae2 / sc.W, sc.r))
    low = np.array([1.0 - 6000.0 / sc.r, 0.0, 0.0])
    assert np.isnan(j(low, np.array([0.1, 0.9, 0.0]), np.array([0.3, 0.9, 0.1])))
    ok = np.array([1.0 + 20e3 / sc.r, 0.0, 0.0])
    assert np.isfinite(j(ok, np.array([0.1, 0.9, 0.0]), np.array([0.3, 0.9, 0.1])))
