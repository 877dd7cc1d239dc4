"""Outer loop of Fig. 3: adjustable nodes t_co (Eq. 41) and t_a, final time from the final
mass, lagged mass costate, collocation terms with the homotopy filter (Eq. 42), and the
inner Newton on lambda_0 = [P0; -Q0] (Eqs. 12, 22) with the Appendix Jacobian.

All quantities nondimensional (Eqs. 6-7).

Convergence aids (measured, see the tests and scripts/bench):
* The plain outer loop is linear (PAPER_NOTES 12: about -0.27 per iteration on t_co). The
  outer fixed point y = (t_co, lambda_m(t_co) [, collocation terms]) -> g(y) is therefore
  extrapolated by Anderson (secant) acceleration from the last few iterates.
* Warm updates with ``inner_only`` (SolveOptions.warm_inner_only) skip the outer loop:
  one Newton on [lambda_0, t_co] (:func:`inner_solve_with_cutoff`) keeps the cutoff on
  h_RL10 while lambda_m and the collocation terms stay lagged; afterwards the lagged data
  are recomputed along the new solution for the next update (:func:`_refresh_lagged`).
* With the paper's gain x -> 1 the collocation fixed-point iteration of this vehicle
  diverges in an oscillation (an eigenvalue of the map near -2.3), so x is capped at
  ``x_max`` (default 0.3; warm starts, which skip the ramp, use SolveOptions.warm_x_max,
  default 0.6). Eq. 42's fixed point p_hat = p_bar is independent of x, so the converged
  solution is the same; x_max only relaxes the iteration.
* Inexact inner solves: while the outer loop still moves, the inner Newton stops at
  1e-3 x the last outer change (never below tol_newton at convergence).
* Node re-placement (``regrid``, cold solves with SolveOptions.node_grid =
  'equidistributed', :mod:`.grid`): once the loop is stationary to REGRID_LOOSENESS x its
  tolerances, the nodes of phases 1 and 2 are re-placed from that solution (same counts,
  Anderson memory cleared) and the loop goes on to full convergence on the new nodes.
* Monitor tracking (``monitor``, cold and warm solves with 'equidistributed' nodes): once
  the loop is stationary to TRACK_LOOSENESS x its tolerances, the monitor is re-sampled
  along every iterate and the loop is stationary only when the nodes it places move by
  <= NODE_SHIFT_TOL x tol_time (:func:`_node_shift`). The converged nodes are then those of
  the converged solution itself, not of an iterate on the way, so a warm re-solve from the
  same state solves the same discrete problem as a cold one (issue 4; before, a warm
  re-solve at the launch state moved 5011.12 -> 4994.15 m/s, 12 nodes). Together with the
  interval split taken from the x = 0 pre-phase in warm starts too (problem.solve).
  The monitor's sampled values M join the Anderson vector (weight ANDERSON_MONITOR_WEIGHT),
  so the node fixed point is extrapolated with t_co, lambda_m and the collocation terms
  instead of being iterated plainly (cold launch 50 -> 47 outer iterations, warm 10 s
  re-solves of a case 1 flight 338 -> 294 in all; the fixed point, and so the test of
  stationarity, is unchanged).
* A failed inner Newton (iteration cap, step-size regulation, non-finite residual) ends
  the loop at once with ``newton_failed`` and a message "Newton: ..." (an outer update
  from a trajectory that misses the terminal conditions only wanders off).

The update after each inner solve (Eqs. 41-42, the gain, the tests of stationarity, the
Anderson step; the constants named above) is :func:`.outer_step._advance`, and where every
step of an iteration is compiled the iterations run in :mod:`.outer_loop` (the same
numbers).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import outer_loop as _outer_loop
from .inner import boxed_segments, inner_newton, segments_and_newton, start_state
from .newton import _amax1, newton, result
from .outer_loop import MODEL_ERROR, NONFINITE
from .atmospheric import KEYS, _raise_status, coll_of, pack, packed_layout, unpack
from .outer_step import (CONVERGED, HAS_GRID, NEWTON_FAILED, OUTER_RES, REGRID, T_CO,
                         LoopState, _advance, homotopy, tolerances)
from .segments import _WHY, build_segments, interval_counts, node_move
from .terminal import Jump, lambda_m_nodes, psi
from .vacuum import Trajectory, propagate
from .variational import jacobian


@dataclass
class OuterState:
    """Everything the outer loop carries between iterations (and into a warm start)."""

    lam0: np.ndarray                 # [P0; W0], W = -Q
    t_co: float | None               # absolute (nondim) RL10 cutoff time, None if no cutoff ahead
    lam_m_co: float                  # lagged lambda_m(t_co)
    counts: list | None              # intervals per phase
    coll: tuple | None = None        # filtered (p_V, q_V, q_R) per interval, (n,3) each
    D_a: float = 0.0                 # lagged A + A_e1 p_a at t_a
    A_bar: np.ndarray | None = None  # lagged piecewise-constant A + A_e1 p_a on the limit arc
    D_lr: tuple | None = None        # lagged (D_left, D_right) per interval (lambda_m integrand)
    PpV_f: float = 0.0               # lagged P.p_V at t_f
    D_f: float = 0.0                 # lagged A + A_e1 p_a at t_f
    filt: dict | None = None         # filtered collocation data (Eq. 42)
    lam_m_nodes: np.ndarray | None = None
    x_h: float = 0.0                 # homotopy gain x of Eq. 42
    homotopy_started: bool = False
    grid: tuple | None = None        # node-placement monitor of .grid (None: equal intervals)


@dataclass
class OuterOutcome:
    ok: bool
    message: str
    state: OuterState
    seg: object
    traj: object
    jump: object
    residual: np.ndarray
    outer_iterations: int
    newton_iterations: int
    history: list = field(default_factory=list)
    coll: tuple | None = None        # collocation terms used for the returned trajectory
    iterates: list = field(default_factory=list)   # per outer iteration, see _iterate()
    newton_failed: bool = False      # ended by a failed inner Newton


def _iterate(phase, x, seg, tr, nr, res_max):
    """One outer iterate for ``GuidanceResult.outer_history`` (nondimensional; references
    to arrays the iteration created anyway, so recording costs no copies; ``res_max``:
    max |Psi| of ``nr``)."""
    return _record(phase, x, seg.t_co, seg.t_a, seg.t_f, nr.iterations, res_max, seg.t, tr.P)


def _record(phase, x, t_co, t_a, t_f, newton_iterations, res_max, t, P):
    """The entry of :func:`_iterate` (t_co, t_a None or NaN: absent)."""
    return {"phase": phase, "x": float(x),
            "t_co": None if t_co is None or t_co != t_co else float(t_co),
            "t_a": None if t_a is None or t_a != t_a else float(t_a), "t_f": float(t_f),
            "newton_iterations": int(newton_iterations), "residual_norm": float(res_max),
            "t": t, "P": P}


def inner_solve(nv, seg, R0, V0, st: OuterState, jump, max_iter, tol, zs0=None):
    """Newton on lambda_0 with nodes, collocation terms and lambda_m fixed (Sec. II.C),
    compiled (:func:`.inner.inner_newton`; ``zs0``: its start state, kept by the caller)."""
    return inner_newton(nv, seg, R0, V0, st.lam0, st.coll, jump, max_iter, tol, zs0=zs0)


def inner_solve_with_cutoff(nv, t0, R0, V0, m0, n_intervals, st: OuterState, p_rl10,
                            max_iter, tol):
    """Newton on [lambda_0, t_co] with the six conditions of Eqs. 12, 22 and the cutoff
    altitude h(t_co) = h_RL10 (PAPER_NOTES 12, with lambda_m and the collocation terms
    lagged): keeps the cutoff on h_RL10 in inner-loop-only updates. Jacobian: the Appendix
    block (A16) and d h_co / d lambda_0 from the same sweep; the t_co column by a forward
    difference of the closed-form residual."""
    coll = st.coll

    def fun(x):
        seg = build_segments(nv, t0, m0, True, False, x[6], st.counts, n_intervals,
                             D_a=st.D_a, A_bar=st.A_bar, grid=st.grid)
        jump = Jump(nv, seg.m[seg.k_co], st.lam_m_co, p_rl10)
        tr = propagate(seg, R0, V0, x[:3], x[3:6], coll=coll, jump=jump)
        Rc = tr.R[seg.k_co]
        F = np.append(psi(tr.R[-1], tr.V[-1], tr.P[-1], tr.W[-1], nv.r_fs, nv.plane_normal),
                      np.sqrt(Rc @ Rc) - 1.0 - nv.h_rl10)
        if not seg.ok:
            F = np.full(7, np.inf)
        return F, (seg, tr, jump, F)

    def jac(x, aux):
        seg, tr, jump, F = aux
        J6, dh = jacobian(seg, tr, nv, jump, with_cutoff=True)
        J = np.zeros((7, 7))
        J[:6, :6] = J6
        J[6, :6] = dh
        h = 1e-7
        xp = x.copy()
        xp[6] += h
        J[:, 6] = (fun(xp)[0] - F) / h
        return J

    x0 = np.append(st.lam0, st.t_co)
    return newton(fun, jac, x0, max_iter=max_iter, tol=tol)


def run_outer(nv, t0, R0, V0, m0, rl10_on, on_limit, n_intervals, st: OuterState, terms,
              opts) -> OuterOutcome:
    """Iterate Fig. 3 until t_co, lambda_m and the collocation terms are stationary.

    ``terms``: None (pure vacuum) or a :class:`.atmospheric.CollocationTerms`.
    Model errors (e.g. an iterate below the atmosphere table) end the loop with ok=False.
    Each iteration: the segments and the inner Newton, lambda_m from H(t_f) = 0, the
    collocation terms (with the node monitor) and the outer update
    (:func:`.outer_step._advance`). Where every step is compiled (:func:`.outer_loop.eligible`)
    the iterations run in one compiled call (:func:`.outer_loop.run`), else here.
    """
    n_newton = 0
    newton_failed = False
    hist: list = []
    last = None
    converged = False
    msg = ""
    its: list = []
    phase = "vacuum" if terms is None else "atmosphere"
    zs0 = start_state(R0, V0)        # (the inner Newton's start state, one per solve)
    p_rl10 = None if terms is None else terms.p_rl10
    lp = LoopState.of(st, terms)
    tol, hp = tolerances(opts), homotopy(terms)
    k_max = opts["max_outer_iterations"]
    k = 0

    while k < k_max:
        k += 1
        if _outer_loop.eligible(st, terms, opts):
            r = _outer_loop.run(nv, t0, m0, rl10_on, on_limit, n_intervals, terms, st, lp, zs0,
                                k, k_max, n_newton, opts, tol, hp)
            k, n_newton = r.k, r.n_newton
            counts = st.counts
            hist.extend((int(h[0]), int(h[1]), h[2], h[3], h[4], h[5], h[6])
                        for h in r.hist.tolist())
            its.extend(_record(phase, c[5], c[0], c[1], c[2], c[3], c[4], t, zc.real)
                       for c, t, zc in zip(r.rec.tolist(), r.rec_t, r.rec_zc))
            if r.last is not None:
                b, o, fv_used, lam_m_used = r.last
                seg, jump = boxed_segments(nv, b, list(counts), None, on_limit, lam_m_used,
                                           p_rl10)
                tr = Trajectory.from_sweep(*o[2], -1 if seg.k_co is None else seg.k_co)
                coll = (coll_of(unpack(fv_used, None, packed_layout(seg.tau.size,
                                                                    fv_used.size)))
                        if fv_used.size else None)
                last = (seg, tr, jump, o[1], coll)
                st.lam_m_nodes = r.lam
            lp.store(st, terms)
            if r.why_k:
                msg = f"outer iteration {r.why_k}: phase structure broke ({_WHY[r.why]})"
            if r.end == REGRID:
                opts = _regrid(st, lp, opts, last[0], last[1], last[4])
                continue
            if r.end == CONVERGED:
                converged = True
            elif r.end in (NONFINITE, NEWTON_FAILED):
                nr = result(r.out, r.tol_k, opts["max_newton_iterations"])
                msg = f"outer iteration {k}: Newton: {nr.message}"
                newton_failed = True
            elif r.end == MODEL_ERROR:
                try:
                    _raise_status(r.status, r.bad)
                except (ValueError, FloatingPointError) as exc:
                    msg = f"outer iteration {k}: model evaluation failed ({exc})"
            break
        # one iteration here: the models or the inner-loop-only Newton need Python
        tol_k = max(opts["tol_newton"], opts.get("inexact", 0.0) * float(lp.sv[OUTER_RES]))
        if not opts.get("inner_only"):
            # the segments and the inner Newton in one compiled call (the same numbers as
            # build_segments and inner_solve; the compiled iteration raises nothing); the
            # interval split build_segments would allocate when none is set
            if st.counts is None:
                st.counts = interval_counts(nv, t0, m0, rl10_on, on_limit, st.t_co,
                                            n_intervals, D_a=st.D_a)
            seg, jump, nr = segments_and_newton(nv, t0, m0, rl10_on, on_limit, st, p_rl10,
                                                zs0, opts["max_newton_iterations"], tol_k)
            _take_segments(st, seg)
        else:
            seg = build_segments(nv, t0, m0, rl10_on, on_limit, st.t_co, st.counts,
                                 n_intervals, D_a=st.D_a, A_bar=st.A_bar, grid=st.grid)
            _take_segments(st, seg)
            jump = None
            if seg.k_co is not None:
                jump = Jump(nv, seg.m[seg.k_co], st.lam_m_co, p_rl10)
            try:
                if opts.get("inner_only") and seg.k_co is not None:
                    nr = inner_solve_with_cutoff(nv, t0, R0, V0, m0, n_intervals, st, p_rl10,
                                                 opts["max_newton_iterations"], tol_k)
                    if nr.aux is not None:
                        st.t_co = float(nr.x[6])
                        seg, tr_, jump, F7 = nr.aux
                        nr.x, nr.aux, nr.residual = nr.x[:6], tr_, F7[:6]
                else:
                    nr = inner_solve(nv, seg, R0, V0, st, jump, opts["max_newton_iterations"],
                                     tol_k, zs0)
            except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
                msg = f"outer iteration {k}: model evaluation failed ({exc})"
                break
        lp.sv[T_CO] = math.nan if st.t_co is None else st.t_co
        lp.cutoff = st.t_co is not None
        n_newton += nr.iterations
        res_max = _amax1(nr.residual)
        if nr.aux is None or not math.isfinite(res_max):
            msg = f"outer iteration {k}: Newton: {nr.message}"
            newton_failed = True
            break
        st.lam0 = nr.x
        tr = nr.aux
        last = (seg, tr, jump, nr.residual, st.coll)
        if not seg.ok:
            msg = f"outer iteration {k}: phase structure broke ({seg.why})"
        # lambda_m from H(t_f) = 0, backwards (PAPER_NOTES 1)
        lam = lambda_m_nodes(nv, seg, tr, D_lr=st.D_lr, D_f=st.D_f, PpV_f=st.PpV_f)
        st.lam_m_nodes = lam
        if opts.get("inner_only"):
            converged = bool(nr.ok and seg.ok)
            if not nr.ok:
                newton_failed = True
                msg = msg or f"outer iteration {k}: Newton: {nr.message}"
            msg = msg or f"outer iteration {k}: {nr.message}"
            if terms is not None and converged and opts.get("refresh", 0.0) > 0.0:
                _refresh_lagged(st, terms, seg, tr, lam, opts["refresh"])
            hist.append((k, nr.iterations, res_max, 0.0, 0.0, 0.0, 0.0))
            # (the gain of this update's Eq. 42 step is the refresh's, for the next update)
            its.append(_iterate(phase, opts.get("refresh", 0.0), seg, tr, nr, res_max))
            break
        go, sizes = _EMPTY, _NO_SIZES
        if terms is not None:
            try:
                # the monitor's points with the nodes when _node_shift will sample it
                raw = terms.raw_terms(seg, tr, lam, st.coll, prefetch_monitor=(
                    nr.ok and seg.ok and st.grid is not None and opts.get("regrid") is None
                    and opts.get("monitor") is not None))
            except (ValueError, FloatingPointError) as exc:
                msg = f"outer iteration {k}: model evaluation failed ({exc})"
                break
            go = np.ascontiguousarray(terms.packed(raw), dtype=float)     # (= pack(raw))
            sizes = np.array([raw[kk].size for kk in KEYS], dtype=np.int64)
        # (sampled whenever the inner Newton converged; _advance takes it only once the loop
        # is stationary to TRACK_LOOSENESS x its tolerances, which after the ramp it almost
        # always is)
        g_new, shift = (_node_shift(nv, t0, m0, rl10_on, on_limit, n_intervals, st, seg, tr,
                                    opts, terms) if nr.ok else (None, 0.0))
        ne, nM = ((np.ascontiguousarray(g_new[0], dtype=float),
                   np.ascontiguousarray(g_new[1], dtype=float)) if g_new is not None
                  else (lp.edges, lp.M))
        kco = -1 if seg.k_co is None else seg.k_co
        code, row, lp.fv, lp.edges, lp.M, lp.mem, lp.w = _advance(
            k, kco, tr.R[max(kco, 0)], tr.V[max(kco, 0)], float(lam[kco]) if kco >= 0 else 0.0,
            float(nv.h_rl10), terms is not None, go, sizes, bool(nr.ok), bool(seg.ok),
            float(res_max), ne, nM, g_new is not None, float(shift),
            opts.get("regrid") is not None, bool(opts["accelerate"]), lp.sv, lp.fv, lp.edges,
            lp.M, lp.mem, lp.w, tol, hp)
        x = float(row[4])
        hist.append((k, nr.iterations, res_max, float(row[1]), float(row[2]), float(row[3]),
                     x))
        its.append(_iterate(phase, 0.0 if terms is None else x, seg, tr, nr, res_max))
        lp.store(st, terms)
        if code == REGRID:
            opts = _regrid(st, lp, opts, seg, tr, st.coll)
            continue
        if code == CONVERGED:
            converged = True
            break
        if code == NEWTON_FAILED:
            # a failed inner Newton ends the solve at once (the outer update would be
            # computed from a trajectory that does not meet the terminal conditions)
            msg = f"outer iteration {k}: Newton: {nr.message}"
            newton_failed = True
            break
    if last is None:
        return OuterOutcome(False, msg or "no iteration completed", st, None, None, None,
                            np.full(6, np.nan), k, n_newton, hist, None, its, newton_failed)
    seg, tr, jump, res, coll = last
    if converged:
        msg = ("converged (inner loop only: lambda_m and collocation terms lagged)"
               if opts.get("inner_only") else "converged")
        return OuterOutcome(True, msg, st, seg, tr, jump, res, k, n_newton, hist, coll, its)
    if not msg:
        msg = f"outer loop not stationary after {k} iterations"
    return OuterOutcome(False, msg, st, seg, tr, jump, res, k, n_newton, hist, coll, its,
                        newton_failed)


def _regrid(st, lp, opts, seg, tr, coll) -> dict:
    """Node placement (.grid) from the nearly converged solution (seg, tr, propagated with
    ``coll``), then on to convergence on the new nodes (same counts; the collocation terms
    of interval i start from those of the old interval i; the Anderson memory cleared):
    the loop's options without the pending re-placement."""
    st.grid = opts["regrid"](seg, tr, coll)
    lp.clear_memory()
    lp.sv[HAS_GRID] = 0.0 if st.grid is None else 1.0
    if st.grid is not None:
        lp.edges, lp.M = (np.ascontiguousarray(a, dtype=float) for a in st.grid)
    return dict(opts, regrid=None)


_EMPTY = np.zeros(0)
_NO_SIZES = np.zeros(0, dtype=np.int64)


def _take_segments(st, seg):
    """The outer state takes the interval split and t_co the segments were built with."""
    st.counts = seg.counts
    if st.t_co is not None:
        st.t_co = seg.t_co


def _node_shift(nv, t0, m0, rl10_on, on_limit, n_intervals, st, seg, tr, opts, terms=None):
    """Monitor tracking (``opts["monitor"]``, after the first re-placement): the monitor of
    :mod:`.grid` sampled along this iterate and the largest move of a node it causes
    (same t_co, counts, lagged D_a and A_bar), or (None, 0.0). With it the converged node
    placement is that of the converged solution itself, not of an iterate along the way,
    so that a cold solve and a warm re-solve from the same state converge to the same
    discrete problem (and a warm re-solve from a converged solution's state reproduces it
    in one iteration)."""
    mon = opts.get("monitor")
    if mon is None or opts.get("regrid") is not None or st.grid is None or not seg.ok:
        return None, 0.0
    g = mon(seg, tr, st.coll)
    if g is None:
        return None, 0.0
    shift = None if terms is None else terms.kept_shift(seg, g)
    if shift is not None:           # computed with the collocation terms (the same numbers)
        return g, shift
    # the nodes build_segments would place with g for this iterate's phases (same t_co,
    # counts, lagged D_a and A_bar, so the same phase bounds)
    return g, node_move(seg, g)


def _refresh_lagged(st, terms, seg, tr, lam, x):
    """Inner-loop-only updates: the lagged data for the *next* update (one step of Eq. 42
    with gain x along the trajectory just solved; this solve itself used the old terms), so
    that the collocation terms and lambda_m(t_co) follow the flight instead of staying those
    of the launch solution."""
    try:
        raw = terms.raw_terms(seg, tr, lam, st.coll)
    except (ValueError, FloatingPointError):
        return
    old = st.filt if st.filt is not None else {kk: np.zeros_like(v) for kk, v in raw.items()}
    yo, go = pack(old), pack(raw)
    if yo.size != go.size:
        yo = np.zeros_like(go)
    st.filt = unpack(yo + x * (go - yo), raw)
    if seg.k_co is not None:
        st.lam_m_co = float(st.lam_m_co + x * (lam[seg.k_co] - st.lam_m_co))
