"""The outer loop of Fig. 3 in one compiled call, for the models whose every step is
compiled: the pure vacuum x = 0 phase (no collocation terms) and the paper's constant
collocation terms without a wind model or J2 (:func:`.atmospheric._fused_terms`); the
interval split is allocated in it when not set (:func:`.segments._interval_counts`). Each
iteration is the one of :func:`.outer.run_outer`, made of the
same compiled functions: the segments and the inner Newton
(:func:`.inner._segments_newton`), lambda_m from H(t_f) = 0 (:func:`.terminal._lambda_m`),
the collocation terms with the node monitor (:func:`.atmospheric._fused_terms`) and the
outer update (:func:`.outer_step._advance`); only the last iterate and the history are
boxed. It returns to :func:`.outer.run_outer` when the loop ends, or when a node
re-placement (Python, :mod:`.grid`) is due. The same numbers as the loop's Python
iteration (tests/core: test_core_outer_loop.py).
"""
from __future__ import annotations

import math

import numpy as np

from vehicle_sim.jit import njit

from .atmospheric import _NO_AERO, _fused_terms, fused_args
from .equidistribution import ALPHA_FLOOR, EXPONENT
from .inner import _segments_newton
from .newton import CONVERGED as N_CONVERGED, MAX_HALVINGS, ROUNDING_FLOOR, STEP_CAP, _amax1
from .outer_step import D_A, D_F, GO_ON, HAS_GRID, LAM_M, OUTER_RES, PPV_F, T_CO, _advance, _pymax
from .segments import PH_BOTH, _interval_counts
from .slopes import MODEL
from .terminal import _dot, _lambda_m

# ends of the compiled loop besides those of outer_step (GO_ON .. NEWTON_FAILED)
NOT_STATIONARY, NONFINITE, MODEL_ERROR = 4, 5, 6


@njit
def _coll_views(fv, n, nab, n_limit):
    """The terms of a packed vector (atmospheric.packed_layout) as the iteration uses them:
    the six (n, 3) collocation arrays (pV_l, pV_r, qV_l, qV_r, qR_l, qR_r), whether there
    are any, (D_l, D_r), and the limit arc's A_bar (``nab`` entries; zeros for its
    ``n_limit`` intervals when there are none)."""
    if fv.size == 0:
        z = np.zeros(n)
        e = np.zeros((0, 3))
        return (e, e, e, e, e, e), False, z, z, np.zeros(n_limit)
    b = 3 * n
    c = (fv[0:b].copy().reshape((n, 3)), fv[b:2 * b].copy().reshape((n, 3)),
         fv[2 * b:3 * b].copy().reshape((n, 3)), fv[3 * b:4 * b].copy().reshape((n, 3)),
         fv[4 * b:5 * b].copy().reshape((n, 3)), fv[5 * b:6 * b].copy().reshape((n, 3)))
    j = 6 * b + 2 * n
    Ab = fv[j:j + nab].copy() if nab else np.zeros(n_limit)
    return c, True, fv[6 * b:6 * b + n].copy(), fv[6 * b + n:j].copy(), Ab


@njit
def _front(sv, cv, edges, M, lam0, counts, vc, sc, zs0, model, r_fs, one_f, max_newton,
           tol_newton, inexact):
    """The segments and the inner Newton of an iteration (:func:`.inner._segments_newton`
    with the state's t_co, D_a, monitor, lambda_m(t_co) and collocation terms ``cv`` of
    :func:`_coll_views`)."""
    T1, T2, c1, c2, a_bar, t0, m0, rl10_on, on_limit, m_f, jf, jrs = vc
    floor, exponent = sc
    tol_k = _pymax(tol_newton, inexact * sv[OUTER_RES])
    c, with_coll, Ab = cv[0], cv[1], cv[4]
    b, out = _segments_newton(T1, T2, c1, c2, a_bar, t0, m0, rl10_on, on_limit, sv[T_CO],
                              sv[D_A], counts, m_f, Ab, sv[HAS_GRID] != 0.0, edges, M, floor,
                              exponent, sv[LAM_M], jf, jrs, c[0], c[1], c[2], c[3], c[4], c[5],
                              with_coll, zs0, model, r_fs, one_f, lam0, max_newton, tol_k,
                              STEP_CAP, MAX_HALVINGS)
    return b, out, tol_k


@njit
def _grow(a, n):
    """``a`` with at least n rows (doubled, the first rows kept)."""
    if a.shape[0] >= n:
        return a
    shape = (max(2 * a.shape[0], n),) + a.shape[1:]
    b = np.zeros(shape, dtype=a.dtype)
    b[:a.shape[0]] = a
    return b


@njit
def _loop(k0, k_max, n_newton, counts, n_intervals, nab0, vc, sc, zs0, model, r_fs, one_f,
          h_rl10, with_terms, fc, lam0, sv, cutoff, fv, edges, M, mem, w, tol, hp, inexact,
          max_newton, accelerate, regrid, monitor, atmos):
    """Iterations k0 .. k_max of :func:`.outer.run_outer` (module docstring); see
    :func:`run` for the arguments and the returned tuple."""
    T1, T2, c1, c2, a_bar, t0, m0, rl10_on, on_limit, m_f = vc[:10]
    if counts.size == 0:        # the split of the phases at the start (segments.interval_counts)
        counts = _interval_counts(T1, T2, c1, c2, a_bar, t0, m0, rl10_on, on_limit, sv[T_CO],
                                  sv[D_A], m_f, n_intervals)
    n = 0
    for c in counts:
        n += c
    N = n + 1
    k_a = -1 if on_limit else n - counts[-1]
    nab = nab0
    rows = max(min(k_max - k0 + 1, 64), 1)
    hist = np.zeros((rows, 7))
    rec = np.zeros((rows, 6))
    rec_t = np.zeros((rows, N))
    rec_zc = np.zeros((rows, N, 3), dtype=np.complex128)
    sizes = np.zeros(12, dtype=np.int64)
    k = k0
    cut = cutoff
    cv = _coll_views(fv, n, nab, counts[-1])
    b, out, tol_k = _front(sv, cv, edges, M, lam0, counts, vc, sc, zs0, model, r_fs, one_f,
                           max_newton, tol[0], inexact)
    # the last iteration with an inner solution (none yet in this run)
    have_last = False
    last_b, last_out, last_fv, last_lm, last_lam = b, out, fv, sv[LAM_M], np.zeros(N)
    status, bad, why, why_k = 0, 0.0, 0, 0
    i = 0
    while True:
        i = k - k0
        x_new, F, aux, its, nstat = out[0], out[1], out[2], out[3], out[4]
        n_newton += its
        phases = b[1]
        both = phases[0] == PH_BOTH
        if cut:          # the segments' t_co (clamped into its range; none: no cutoff)
            sv[T_CO] = b[2] if both else math.nan
            cut = both
        res_max = _amax1(F)
        if not math.isfinite(res_max):
            end = NONFINITE
            break
        lam0 = x_new
        w3 = b[4] if b[4] != 0 else b[0]
        seg_ok = w3 == 0
        if not seg_ok:
            why, why_k = w3, k
        nr_ok = nstat == N_CONVERGED or nstat == ROUNDING_FLOOR
        tn, tau, kind, mn, mmid, f, f_end = b[5], b[6], b[7], b[8], b[9], b[10], b[11]
        zs, zc, zm = aux[0], aux[1], aux[2]
        R, V, P, W = zs.real, zs.imag, zc.real, zc.imag
        c, with_coll, Dl, Dr = cv[0], cv[1], cv[2], cv[3]
        lam = _lambda_m(a_bar, c1, T1, T2, kind, tau, mn, mmid, R[N - 1], V[N - 1], P,
                        W[N - 1], zm.real, Dl, Dr, sv[D_F], sv[PPV_F])
        have_last = True
        last_b, last_out, last_fv, last_lm, last_lam = b, out, fv, sv[LAM_M], lam
        kco = counts[0] if both else -1
        go = np.zeros(0)
        has_new, shift = False, 0.0
        new_edges, new_M = edges, M
        if with_terms:
            with_mon = (nr_ok and seg_ok and sv[HAS_GRID] != 0.0 and not regrid and monitor
                        and atmos)
            o = _fused_terms(kind, mn, tn, tau, f, f_end, R, V, P, W, lam, k_a, with_mon,
                             c[0], c[1], c[2], c[3], c[4], c[5], with_coll, *fc, phases,
                             counts, sc[0], sc[1])
            go, Ab_raw, n_mon, mon_ok, status, bad = o[0], o[6], o[10], o[14], o[16], o[17]
            if status != 0 and status != 4:
                # the error of the nodal models (atmospheric._raise_status), by the caller
                end = MODEL_ERROR
                break
            go[go.size - 1] = _dot(P[N - 1], o[9])          # P.p_V at t_f (P.g_c(t_f))
            nab = Ab_raw.size
            if n_mon and status == 0 and mon_ok:
                has_new, new_edges, new_M, shift = True, o[12], o[13], o[15]
            for j in range(6):
                sizes[j] = 3 * n
            sizes[6], sizes[7], sizes[8] = n, n, nab
            sizes[9] = sizes[10] = sizes[11] = 1
        code, row, fv, edges, M, mem, w = _advance(
            k, kco, R[max(kco, 0)], V[max(kco, 0)], lam[kco] if kco >= 0 else 0.0, h_rl10,
            with_terms, go, sizes, nr_ok, seg_ok, res_max, new_edges, new_M, has_new, shift,
            regrid, accelerate, sv, fv, edges, M, mem, w, tol, hp)
        # the history of iteration k
        hist, rec, rec_t, rec_zc = (_grow(hist, i + 1), _grow(rec, i + 1),
                                    _grow(rec_t, i + 1), _grow(rec_zc, i + 1))
        hist[i, 0], hist[i, 1], hist[i, 2] = k, its, res_max
        hist[i, 3:] = row[1:]
        rec[i, 0] = b[2] if both else math.nan
        rec[i, 1] = math.nan if on_limit else b[3]
        rec[i, 2], rec[i, 3], rec[i, 4] = b[13], its, res_max
        rec[i, 5] = row[4] if with_terms else 0.0
        rec_t[i] = tn
        rec_zc[i] = zc
        i += 1
        if code != GO_ON or k >= k_max:
            end = code if code != GO_ON else NOT_STATIONARY
            break
        k += 1
        cv = _coll_views(fv, n, nab, counts[-1])
        b, out, tol_k = _front(sv, cv, edges, M, lam0, counts, vc, sc, zs0, model, r_fs,
                               one_f, max_newton, tol[0], inexact)
    return (end, k, n_newton, cut, have_last, last_b, last_out, last_fv, last_lm, last_lam,
            out, lam0, fv, edges, M, mem, w, hist[:i], rec[:i], rec_t[:i], rec_zc[:i],
            status, bad, why, why_k, tol_k, counts)


def _dummy_terms_args(nv):
    """:func:`.atmospheric.fused_args` of the types of a vacuum problem's, for a loop
    without collocation terms (never used in it)."""
    return fused_args(nv, 0, False, (1.0, 1.0, 1.0, 1.0), (1.0, np.zeros(3), 1.0, 1.0),
                      _NO_AERO)


def eligible(st, terms, opts) -> bool:
    """Whether the compiled loop runs the next iterations: a full outer loop (not
    inner-loop-only), no collocation terms or the fused ones (the paper's constant terms
    without a wind model or J2), a limit-arc A_bar that fits the interval split (when it
    is set; else no filtered terms at all, whose layout would follow from the split)."""
    if opts.get("inner_only"):
        return False
    if terms is not None and not (terms.fused and not (terms.linear or terms.simpson)):
        return False
    if st.counts is None:        # (the split allocated in the loop: no terms carried yet)
        return st.A_bar is None and st.filt is None
    return st.A_bar is None or np.size(st.A_bar) == st.counts[-1]


class Run:
    """The outcome of :func:`run`: ``end`` (an outer_step / module end code), the last
    iteration ``k``, the Newton iterations so far, ``last`` (the raw segments, Newton
    output and packed terms of the last iteration with an inner solution, or None: none in
    this run), the lambda_m nodes of that iteration, the history rows and records, the
    model status, the latest structure failure (why, iteration), the inner tolerance of the
    last inner solve and the last Newton output."""

    __slots__ = ("end", "k", "n_newton", "last", "lam", "hist", "rec", "rec_t",
                 "rec_zc", "status", "bad", "why", "why_k", "tol_k", "out")


def run(nv, t0, m0, rl10_on, on_limit, n_intervals, terms, st, lp, zs0, k0, k_max, n_newton,
        opts, tol, hp):
    """Iterations k0 .. k_max of the outer loop compiled (:func:`_loop`) from the state
    ``st`` and its arrays ``lp`` (:class:`.outer_step.LoopState`, updated); ``tol``, ``hp``:
    the tolerance and homotopy vectors (:func:`.outer_step.tolerances`, ``homotopy``).
    Returns a :class:`Run`."""
    counts = np.array(st.counts if st.counts is not None else [], dtype=np.int64)
    jf, jrs = (0.0, 1.0) if terms is None or terms.p_rl10 is None else terms.p_rl10.args
    vc = (nv.T1, nv.T2, nv.c1, nv.c2, nv.a_bar, float(t0), float(m0), bool(rl10_on),
          bool(on_limit), nv.m_f, float(jf), float(jrs))
    fc = _dummy_terms_args(nv) if terms is None else terms.fused_args()
    nab = 0 if st.A_bar is None else int(np.size(st.A_bar))
    out = _loop(int(k0), int(k_max), int(n_newton), counts, int(n_intervals), nab, vc,
                (ALPHA_FLOOR, EXPONENT), zs0, MODEL, float(nv.r_fs),
                np.asarray(nv.plane_normal, dtype=float), float(nv.h_rl10), terms is not None,
                fc, np.array(st.lam0, dtype=float), lp.sv, bool(lp.cutoff), lp.fv, lp.edges,
                lp.M, lp.mem, lp.w, tol, hp,
                float(opts.get("inexact", 0.0)), int(opts["max_newton_iterations"]),
                bool(opts["accelerate"]), opts.get("regrid") is not None,
                opts.get("monitor") is not None,
                terms is not None and terms.atmosphere)
    (end, k, n_new, lp.cutoff, have_last, lb, lo, lfv, llm, llam, o, lam0, lp.fv, lp.edges,
     lp.M, lp.mem, lp.w, hist, rec, rec_t, rec_zc, status, bad, why, why_k, tol_k,
     counts) = out
    st.lam0 = lam0
    st.counts = counts.tolist()
    r = Run()
    r.end, r.k, r.n_newton = int(end), int(k), int(n_new)
    r.last = (lb, lo, lfv, float(llm)) if have_last else None
    r.lam, r.hist, r.rec, r.rec_t, r.rec_zc = llam, hist, rec, rec_t, rec_zc
    r.status, r.bad, r.why, r.why_k, r.tol_k, r.out = status, bad, int(why), int(why_k), \
        float(tol_k), o
    return r
