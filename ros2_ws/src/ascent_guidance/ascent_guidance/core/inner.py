"""The inner loop of Fig. 3 compiled: Newton on lambda_0 = [P0; -Q0] with the nodes, the
collocation terms and lambda_m fixed (Sec. II.C), the residual Psi (Eqs. 12, 22) of the
closed-form propagation (:func:`.vacuum.sweep`) and the Appendix Jacobian (A16,
:func:`.variational._jacobian`), in one call: the iteration of :mod:`.newton` (the same code)
bound to these compiled functions.
"""
from __future__ import annotations

import math

import numpy as np

from vehicle_sim.jit import njit

from .equidistribution import ALPHA_FLOOR, EXPONENT
from .newton import MAX_HALVINGS, STEP_CAP, bind, result
from .segments import PH_BOTH, _NO_GRID, _build, _limit_data, _segments
from .slopes import MODEL
from .terminal import Jump, psi
from .vacuum import _NO_JUMP, Trajectory, _prepare, coll_arrays, jump_args, sweep
from .variational import _jacobian


@njit
def _residual(x, data):
    """(Psi, the sweep's nodal solution) for lambda_0 = x (:func:`.vacuum.propagate`)."""
    (E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0, jump, model, r_fs, one_f,
     t, tau, f, f_mid, f_end) = data
    zc0 = x[:3] + 1j * x[3:]
    zs, zc, zm, W_minus, pi = sweep(E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0, zc0, jump,
                                    model)
    F = psi(zs[-1].real, zs[-1].imag, zc[-1].real, zc[-1].imag, r_fs, one_f)
    return F, (zs, zc, zm, W_minus, pi)


@njit
def _jacobian_of(x, aux, data):
    """The Appendix Jacobian (A16) at the sweep's solution ``aux``."""
    (E, Em, Cn, Cm, cl, cm, cr, pv_inc, k, zs0, jump, model, r_fs, one_f,
     t, tau, f, f_mid, f_end) = data
    zs, zc, zm, W_minus, pi = aux
    return _jacobian(t, tau, f, f_mid, f_end, zs.real, zs.imag, zc.real, zc.imag, zm.real, k,
                     jump, model, r_fs, one_f)[0]


_inner_loop = njit(bind(_residual, _jacobian_of, "_inner_loop"))


@njit
def _inner_run(t, tau, f, f_mid, f_end, pl, pr, qvl, qvr, qrl, qrr, with_coll, k, zs0, jump,
               model, r_fs, one_f, x0, max_iter, tol, step_cap, max_halvings):
    """:func:`.vacuum._prepare` of the segments and terms, then :data:`_inner_loop` on it:
    the inner Newton in one compiled call."""
    data = _prepare(t, tau, f, f_mid, f_end, pl, pr, qvl, qvr, qrl, qrr, with_coll) + (
        k, zs0, jump, model, r_fs, one_f, t, tau, f, f_mid, f_end)
    return _inner_loop(data, x0, max_iter, tol, step_cap, max_halvings)


def start_state(R0, V0) -> np.ndarray:
    """The complex start state R0 + i V0 of the sweep."""
    return np.asarray(R0, dtype=float) + 1j * np.asarray(V0, dtype=float)


def inner_newton(nv, seg, R0, V0, lam0, coll, jump, max_iter, tol, step_cap=STEP_CAP,
                 max_halvings=MAX_HALVINGS, zs0=None):
    """:func:`.newton.newton` on Psi(lambda_0) = 0 for fixed segments ``seg``, collocation
    terms ``coll`` and jump, in one compiled call; ``aux`` of the result is the
    :class:`.vacuum.Trajectory` of the solution. A singular Jacobian ends it with "singular
    Jacobian" (the compiled solve's LinAlgError has no text here); a cutoff ahead without a
    jump raises ValueError (:func:`.vacuum.jump_args`) before the iteration. ``zs0``: R0 +
    i V0 when the caller keeps it (the outer loop: one per solve)."""
    k = -1 if seg.k_co is None else seg.k_co
    if zs0 is None:
        zs0 = start_state(R0, V0)
    out = _inner_run(seg.t, seg.tau, seg.f, seg.f_mid, seg.f_end, *coll_arrays(coll), k, zs0,
                     jump_args(seg, jump),
                     *_newton_args(nv, lam0, max_iter, tol, step_cap, max_halvings))
    return _newton_result(out, tol, max_iter, k)


def _newton_args(nv, lam0, max_iter, tol, step_cap, max_halvings) -> tuple:
    """The arguments of :func:`_inner_run` after the jump's: the model, the target
    (r_fs, plane normal), the start and the iteration's limits."""
    return (MODEL, float(nv.r_fs), np.asarray(nv.plane_normal, dtype=float),
            np.array(lam0, dtype=float), int(max_iter), float(tol), float(step_cap),
            int(max_halvings))


def _newton_result(out, tol, max_iter, k):
    """The :class:`.newton.NewtonResult` of :func:`_inner_run`'s output, ``aux`` the
    :class:`.vacuum.Trajectory` (k = k_co, < 0: none)."""
    nr = result(out, tol, max_iter)
    if nr.aux is not None:
        nr.aux = Trajectory.from_sweep(*nr.aux, k)
    return nr


def segments_and_newton(nv, t0, m0, rl10_on, on_limit, st, p_rl10, zs0, max_iter, tol,
                        step_cap=STEP_CAP, max_halvings=MAX_HALVINGS):
    """:func:`.segments.build_segments` for the outer state ``st`` (its interval counts
    given) and :func:`inner_newton` on those segments with the jump of ``st`` (lagged
    lambda_m, the exit-pressure term ``p_rl10``), in one compiled call: (segments, jump or
    None, Newton result); the same numbers as the two calls."""
    counts, Ab, n_ab = _limit_data(st.counts, st.A_bar)
    edges, M = _NO_GRID if st.grid is None else st.grid
    jf, jrs = (0.0, 1.0) if p_rl10 is None else p_rl10.args
    b, out = _segments_newton(
        nv.T1, nv.T2, nv.c1, nv.c2, nv.a_bar, float(t0), float(m0), bool(rl10_on),
        bool(on_limit), math.nan if st.t_co is None else float(st.t_co), float(st.D_a),
        np.array(counts, dtype=np.int64), nv.m_f, Ab, st.grid is not None, edges, M,
        ALPHA_FLOOR, EXPONENT, float(st.lam_m_co), jf, jrs, *coll_arrays(st.coll), zs0,
        *_newton_args(nv, st.lam0, max_iter, tol, step_cap, max_halvings))
    seg, jump = boxed_segments(nv, b, counts, n_ab, on_limit, st.lam_m_co, p_rl10)
    return seg, jump, _newton_result(out, tol, max_iter, -1 if seg.k_co is None else seg.k_co)


def boxed_segments(nv, b, counts, n_ab, on_limit, lam_m_co, p_rl10):
    """(:class:`.segments.Segments`, :class:`.terminal.Jump` or None) of the compiled
    segments ``b`` (:func:`.segments._build`'s tuple) built with ``counts`` (``n_ab``: a
    misfit A_bar's size, :func:`.segments._limit_data`) and the jump's lambda_m(t_co)."""
    seg = _segments(b[0], b[1], counts, n_ab, b[2], b[3], on_limit, *b[4:])
    jump = None if seg.k_co is None else Jump(nv, seg.m[seg.k_co], lam_m_co, p_rl10)
    return seg, jump


@njit
def _segments_newton(T1, T2, c1, c2, a, t0, m0, rl10_on, on_limit, t_co, D_a, counts, m_f, Ab,
                     with_grid, edges, M, floor, exponent, lam_m, jf, jrs, pl, pr, qvl, qvr,
                     qrl, qrr, with_coll, zs0, model, r_fs, one_f, x0, max_iter, tol,
                     step_cap, max_halvings):
    """:func:`segments_and_newton` on arrays: :func:`.segments._build`, the jump's
    arguments (:attr:`.terminal.Jump.args`: T2, m(t_co), lambda_m, c2, the exit-pressure
    data; :data:`.vacuum._NO_JUMP` without a cutoff ahead) and :func:`_inner_run`."""
    b = _build(T1, T2, c1, c2, a, t0, m0, rl10_on, on_limit, t_co, D_a, counts, m_f, Ab,
               with_grid, edges, M, floor, exponent)
    phases, mn = b[1], b[8]
    k = counts[0] if phases[0] == PH_BOTH else -1
    jump = (T2, mn[k], lam_m, c2, jf, jrs) if k >= 0 else _NO_JUMP
    out = _inner_run(b[5], b[6], b[10], b[12], b[11], pl, pr, qvl, qvr, qrl, qrr, with_coll, k,
                     zs0, jump, model, r_fs, one_f, x0, max_iter, tol, step_cap, max_halvings)
    return b, out
