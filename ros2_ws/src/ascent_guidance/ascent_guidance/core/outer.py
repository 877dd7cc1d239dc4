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
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vehicle_sim.jit import njit

from .inner import inner_newton, segments_and_newton, start_state
from .newton import _amax, _amax1, newton
from .segments import build_segments, node_move
from .terminal import Jump, lambda_m_nodes, psi
from .vacuum import propagate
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
    raw: dict | None = None          # unfiltered collocation data of the last iteration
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
    return {"phase": phase, "x": float(x),
            "t_co": None if seg.t_co is None else float(seg.t_co),
            "t_a": None if seg.t_a is None else float(seg.t_a), "t_f": float(seg.t_f),
            "newton_iterations": int(nr.iterations), "residual_norm": res_max,
            "t": seg.t, "P": tr.P}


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
    """
    from .atmospheric import apply_filtered, pack, unpack, unpack_layout
    n_newton = 0
    newton_failed = False
    hist: list = []
    last = None
    converged = False
    msg = ""
    acc: list = []
    acc_mode = None
    wts = None
    outer_res = 0.0
    k = 0
    its: list = []
    filt_packed = (None, None)       # (st.filt, pack(st.filt)) when this loop set st.filt
    betas: dict = {}                 # Anderson mixing vectors by (size, x, n2, nM)
    layout = (None, None)            # (key, unpack layout of st.raw)
    phase = "vacuum" if terms is None else "atmosphere"
    zs0 = start_state(R0, V0)        # (the inner Newton's start state, one per solve)
    p_rl10 = None if terms is None else terms.p_rl10
    for k in range(1, opts["max_outer_iterations"] + 1):
        # inexact inner solves while the outer loop is far from stationary
        tol_k = max(opts["tol_newton"], opts.get("inexact", 0.0) * outer_res)
        if st.counts is not None and not opts.get("inner_only"):
            # the segments and the inner Newton in one compiled call (the same numbers as
            # build_segments and inner_solve; the compiled iteration raises nothing)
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
        d_lam = dt_co = 0.0
        y = [_EMPTY]
        g = [_EMPTY]
        if seg.k_co is not None:
            d_lam = lam[seg.k_co] - st.lam_m_co
            # Eq. 41: dt_co = (h_RL10 - h_co) / (V_co . 1_R)
            Rc, Vc = tr.R[seg.k_co], tr.V[seg.k_co]
            rc = math.sqrt(Rc.dot(Rc))          # (= np.linalg.norm)
            dt_co = (nv.h_rl10 - (rc - 1.0)) / (Vc @ Rc / rc)
            y = [np.array([st.t_co, st.lam_m_co])]
            g = [np.array([st.t_co + dt_co, lam[seg.k_co]])]
        d_coll, coll_scale, x = 0.0, 1.0, 1.0
        if terms is not None:
            try:
                # the monitor's points with the nodes when _node_shift will sample it
                raw = terms.raw_terms(seg, tr, lam, st.coll, prefetch_monitor=(
                    nr.ok and seg.ok and st.grid is not None and opts.get("regrid") is None
                    and opts.get("monitor") is not None))
            except (ValueError, FloatingPointError) as exc:
                msg = f"outer iteration {k}: model evaluation failed ({exc})"
                break
            x = terms.gain(st, k, dt_co)
            go = terms.packed(raw)      # (= pack(raw))
            # st.filt set by the last iteration: its packed vector is the one it came from
            yo = (np.zeros_like(go) if st.filt is None else
                  filt_packed[1] if filt_packed[0] is st.filt else pack(st.filt))
            d_coll = _amax(go, yo)
            coll_scale = 1.0 + _amax1(go)
            y.append(yo)
            g.append(go)
            st.raw = raw
        hist.append((k, nr.iterations, res_max, dt_co, d_lam, d_coll, x))
        its.append(_iterate(phase, 0.0 if terms is None else x, seg, tr, nr, res_max))
        g_new, shift = (_node_shift(nv, t0, m0, rl10_on, on_limit, n_intervals, st, seg, tr,
                                    opts, terms)
                        if nr.ok and _near(dt_co, d_lam, d_coll, coll_scale, x, terms, opts,
                                           TRACK_LOOSENESS) else (None, 0.0))
        stationary = (abs(dt_co) <= opts["tol_time"] and abs(d_lam) <= opts["tol_lambda_m"]
                      and d_coll <= opts["tol_coll"] * coll_scale
                      and (terms is None or x >= terms.x_max)
                      and shift <= NODE_SHIFT_TOL * opts["tol_time"])
        strict = res_max <= opts["tol_newton"]
        if opts.get("regrid") is not None and nr.ok and seg.ok and _near(
                dt_co, d_lam, d_coll, coll_scale, x, terms, opts, REGRID_LOOSENESS):
            # node placement (.grid) from the nearly converged solution, then on to
            # convergence on the new nodes (same counts; the collocation terms of interval
            # i start from those of the old interval i)
            st.grid = opts["regrid"](seg, tr, st.coll)
            opts = dict(opts, regrid=None)
            acc.clear()
            acc_mode = None
            continue
        if nr.ok and strict and seg.ok and stationary:
            converged = True
            break
        # monitor tracking: the monitor M joins the Anderson vector (below) when the sizes
        # match; otherwise (or outside the accelerated phase) it is taken as sampled
        track_M = (g_new is not None and st.grid is not None
                   and np.size(g_new[1]) == np.size(st.grid[1]))
        if not track_M and g_new is not None:
            st.grid = g_new
        outer_res = max(abs(dt_co), abs(d_lam), d_coll / coll_scale, shift)
        if not nr.ok:
            # a failed inner Newton ends the solve at once (the outer update would be
            # computed from a trajectory that does not meet the terminal conditions)
            msg = f"outer iteration {k}: Newton: {nr.message}"
            newton_failed = True
            break
        # next iterate: Anderson on the whole outer vector (plain filter during the ramp)
        n2 = y[0].size
        full = terms is None or x >= terms.x_max or x == 0.0
        mode = ("full" if x > 0 else "times") if full else None
        nM = 0
        if track_M and mode == "full" and opts["accelerate"]:
            # the node monitor extrapolated with the rest (ANDERSON_MONITOR_WEIGHT); the
            # edges are those of this iterate's sample
            nM = np.size(g_new[1])
            y.append(np.asarray(st.grid[1], dtype=float))
            g.append(np.asarray(g_new[1], dtype=float))
            mode = "full+monitor"
        elif track_M:
            st.grid = g_new
        yv, gv = np.concatenate(y), np.concatenate(g)
        # mixing: 1 for t_co, lambda_m (the full Eq. 41 step) and the monitor, x for the rest
        # (one array per layout and gain: the Anderson step only reads it)
        bkey = (yv.size, float(x), n2, nM)
        beta = betas.get(bkey)
        if beta is None:
            beta = betas[bkey] = np.full(yv.size, float(x))
            beta[:n2] = 1.0
            if nM:
                beta[yv.size - nM:] = 1.0
        if not opts["accelerate"] or mode is None or mode != acc_mode:
            acc.clear()
        acc_mode = mode
        if mode == "times":      # x = 0: collocation frozen at zero, accelerate t_co, lambda_m
            yn = yv.copy()
            yn[:n2] = (_anderson(acc, yv[:n2], gv[:n2], np.ones(n2), _W_TIMES[n2])
                       if opts["accelerate"] else gv[:n2])
        elif mode in ("full", "full+monitor") and opts["accelerate"]:
            if not acc:
                wts = _weights(n2, st.raw, gv[n2:gv.size - nM],
                               gv[gv.size - nM:] if nM else None)
            yn = _anderson(acc, yv, gv, beta, wts)
        else:
            yn = yv + beta * (gv - yv)          # Eq. 42 filter (and full Eq. 41 step)
        if nM:
            st.grid = (g_new[0], np.maximum(yn[-nM:], 0.0))
            yn = yn[:-nM]
        if n2:
            st.t_co, st.lam_m_co = float(yn[0]), float(yn[1])
        if terms is not None:
            # (the layout follows from the interval count and the limit arc's)
            lkey = (st.raw["pV_l"].shape, st.raw["A_bar"].size)
            if layout[0] != lkey:
                layout = (lkey, unpack_layout(st.raw))
            st.filt = unpack(yn[n2:], st.raw, layout[1])
            filt_packed = (st.filt, yn[n2:])
            apply_filtered(st, st.filt)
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


REGRID_LOOSENESS = 1e6     # the node re-placement waits for the outer tolerances x this
TRACK_LOOSENESS = 1e6      # monitor tracking starts at the outer tolerances x this
NODE_SHIFT_TOL = 1.0       # monitor tracking: nodes stationary to this x tol_time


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


def _near(dt_co, d_lam, d_coll, coll_scale, x, terms, opts, f):
    """Outer loop stationary to the tolerances x f (homotopy ramp complete)."""
    return (abs(dt_co) <= f * opts["tol_time"] and abs(d_lam) <= f * opts["tol_lambda_m"]
            and d_coll <= f * opts["tol_coll"] * coll_scale
            and (terms is None or x >= terms.x_max))


def _refresh_lagged(st, terms, seg, tr, lam, x):
    """Inner-loop-only updates: the lagged data for the *next* update (one step of Eq. 42
    with gain x along the trajectory just solved; this solve itself used the old terms), so
    that the collocation terms and lambda_m(t_co) follow the flight instead of staying those
    of the launch solution."""
    from .atmospheric import pack, unpack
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


def _weights(n2: int, raw: dict | None, packed=None, monitor=None) -> np.ndarray:
    """Least-squares weights of the Anderson step: t_co in units of 0.01 (about 8 s),
    lambda_m in units of 1, each collocation quantity in units of its largest magnitude
    (``packed``: ``raw`` packed, atmospheric.pack), the node monitor M (``monitor``,
    monitor tracking) in units of its largest value / ANDERSON_MONITOR_WEIGHT."""
    from .atmospheric import KEYS
    w = [_W_TIMES[2][:n2]]
    if raw is not None:
        w.append(_block_weights(packed, np.array([raw[k].size for k in KEYS], dtype=np.int64)))
    if monitor is not None and np.size(monitor):
        w.append(np.full(np.size(monitor), ANDERSON_MONITOR_WEIGHT
                         / (float(np.max(np.abs(monitor))) + 1e-300)))
    return np.concatenate(w)


# the weights of t_co and lambda_m, by their count (0: no cutoff ahead): one object each, so
# that the Anderson memory keeps its Gram matrix in the x = 0 phase too
_W_TIMES = {0: np.zeros(0), 2: np.array([100.0, 1.0])}


@njit
def _block_weights(v, sizes):
    """1 / (max |block| + 1e-12) over each block of v (consecutive, of the given sizes)."""
    w = np.empty(v.size)
    j = 0
    for s in sizes:
        m = _amax1(v[j:j + s])
        w[j:j + s] = 1.0 / (m + 1e-12)
        j += s
    return w


ANDERSON_DEPTH = 10
# monitor tracking: weight of the node monitor M in the Anderson least squares (relative to
# the collocation terms). Measured (scripts in the issue-4 report: cold launch + the 17
# warm 10 s re-solves of a case 1 flight, 12 nodes): monitor not in the Anderson vector
# (taken as sampled every iterate) 50 / 338 outer iterations; weight 1: 47 / 307;
# 0.1: 47 / 301; 0.01: 47 / 294; 0.001: 47 / 298.
ANDERSON_MONITOR_WEIGHT = 0.01
_EMPTY = np.zeros(0)


def _anderson(mem: list, y: np.ndarray, g: np.ndarray, beta: np.ndarray, w: np.ndarray,
              depth: int | None = None):
    """Anderson (type II) acceleration of the fixed point y -> g(y) with mixing ``beta``.

    y+ = y + beta f - (dY + beta dF) gamma, gamma = argmin |f - dF gamma|, f = g - y; with
    an empty memory this is the relaxed step y + beta f (the Eq. 42 filter). ``mem``: a
    list, empty or kept by the last calls: [iterates, residuals] (rows, oldest first, at
    most depth + 1; views of its buffers), the weights they were formed with, and the
    buffers of :func:`_anderson_mem` (the differences of successive rows and the Gram
    matrix of the weighted residual differences are carried, only their new rows formed;
    a vector of another size or another depth starts it afresh; a failed step empties
    the list, as the caller's ``clear()`` does).
    """
    depth = ANDERSON_DEPTH if depth is None else depth
    d = y.size
    if not mem or mem[2].shape != (depth + 1, d):
        bufs = (np.empty((depth + 1, d)), np.empty((depth + 1, d)), np.empty((depth, d)),
                np.empty((depth, d)), np.empty((depth, d)), np.empty((depth, depth)),
                np.zeros(2, dtype=np.int64))
        mem[:] = [None, None, bufs[0], w, bufs]
    same_w = mem[3] is w
    mem[3] = w
    Y, F, dY, dF, A, G, state = mem[4]
    out = _anderson_mem(Y, F, dY, dF, A, G, state, y, g, beta, w, same_w, depth)
    m = state[0]
    if m == 0:               # a failed step: the memory starts afresh (empty, as cleared)
        mem.clear()
        return out
    mem[0], mem[1] = Y[:m], F[:m]
    return out


@njit
def _anderson_mem(Y, F, dY, dF, A, G, state, y, g, beta, w, same_w, depth):
    """The Anderson step of :func:`_anderson` on its buffers (updated in place): rows of Y, F
    (iterates and their residuals f = g - y, oldest first; state[0] of them), of dY, dF
    (differences of successive rows) and A = w dF, the Gram matrix G of the rows of A
    (state[1]: its valid size; entries kept while the weights are the same object,
    ``same_w``, shifted with the rows, so only the new row is formed: the same numbers).
    Least squares through the Gram matrix, lightly regularised; a failed solve or a
    non-finite step empties the memory and gives the relaxed step y + beta f."""
    f = g - y
    m = state[0]
    kg = state[1] if same_w else 0
    s = 0
    if m + 1 > depth + 1:            # drop the oldest row
        s = 1
        for i in range(m - 1):
            Y[i] = Y[i + 1]
            F[i] = F[i + 1]
        for i in range(m - 2):
            dY[i] = dY[i + 1]
            dF[i] = dF[i + 1]
            A[i] = A[i + 1]
        m -= 1
    Y[m] = y
    F[m] = f
    if m >= 1:
        dY[m - 1] = y - Y[m - 1]
        dF[m - 1] = f - F[m - 1]
        A[m - 1] = dF[m - 1] * w
    if not same_w:
        for i in range(m - 1):
            A[i] = dF[i] * w
    m += 1
    state[0] = m
    k = m - 1
    if k < 1:
        state[1] = 0
        return y + beta * f
    # the Gram matrix: the entries of the rows kept (shifted), then the new ones
    kk = kg - s if kg - s == k - 1 else 0
    if s and kk:
        for i in range(kk):
            for j in range(kk):
                G[i, j] = G[i + 1, j + 1]
    for i in range(k):
        for j in range(max(i, kk), k):
            G[i, j] = np.sum(A[i] * A[j])
            G[j, i] = G[i, j]
    state[1] = k
    Gr = G[:k, :k].copy()
    tr = 0.0
    for i in range(k):
        tr += Gr[i, i]
    for i in range(k):
        Gr[i, i] += 1e-14 * max(tr, 1e-300)
    rhs = np.empty(k)
    wf = w * f
    for i in range(k):
        rhs[i] = np.sum(A[i] * wf)
    out = y + beta * f
    try:
        gam = np.linalg.solve(Gr, rhs)
    except Exception:
        state[0] = state[1] = 0
        return out
    for i in range(k):
        out -= (dY[i] + beta * dF[i]) * gam[i]
    if not np.all(np.isfinite(out)):
        state[0] = state[1] = 0
        return y + beta * f
    return out
