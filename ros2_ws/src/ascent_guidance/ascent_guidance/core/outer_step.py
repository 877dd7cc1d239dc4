"""The outer update of Fig. 3 compiled: from one outer iterate's inner solution, the Eq. 41
step on t_co, lambda_m(t_co), the Eq. 42 filter of the collocation terms with the homotopy
gain x, the stationarity tests and the Anderson acceleration of :mod:`.outer`, on arrays.

:func:`_advance` is the outer loop's update, written once: :func:`.outer.run_outer` calls it
after each inner solve, and so does the compiled loop of :mod:`.outer_loop`, which runs the
whole iteration (segments, inner Newton, mass costate, collocation terms, update) in one call.

The loop state is held in arrays (all nondimensional):

* ``sv`` (float, slots below): t_co (NaN when no cutoff is ahead; whether one is:
  ``LoopState.cutoff``), lambda_m(t_co), the lagged D_a, D_f and P.p_V(t_f), the gain x_h,
  whether the homotopy has started and at which iteration (-1: a warm start, no ramp), the
  last outer change (for the inexact inner solves), the Anderson mode of the last step and
  whether there is a node-placement monitor (``edges``, ``M``);
* ``fv``: the filtered collocation data of Eq. 42 packed as atmospheric.pack packs them
  (no entries: none yet);
* ``mem``: the Anderson buffers of :func:`_anderson_mem` (the last iterate and residual,
  the differences, weighted differences, their Gram matrix, [iterates, Gram size, oldest
  row]) and ``w`` the least-squares weights they were formed with.
"""
from __future__ import annotations

import math

import numpy as np

from vehicle_sim.jit import njit

from .atmospheric import apply_filtered, pack, packed_layout, unpack
from .newton import _amax, _amax1

# slots of sv
T_CO, LAM_M, D_A, D_F, PPV_F, X_H, STARTED, K_START, OUTER_RES, MODE, HAS_GRID = range(11)
N_SLOTS = 11
# Anderson modes (outer.run_outer): none (plain Eq. 42 filter during the ramp), x = 0 (t_co
# and lambda_m only), full, full with the node monitor
MODE_NONE, MODE_TIMES, MODE_FULL, MODE_MONITOR = -1, 0, 1, 2
# outcomes of an update
GO_ON, CONVERGED, REGRID, NEWTON_FAILED = 0, 1, 2, 3
# the tolerance vector: tol_newton, tol_time, tol_lambda_m, tol_coll
# the homotopy vector: hold_tol, hold_max, ramp, x_max, x_warm

REGRID_LOOSENESS = 1e6     # the node re-placement waits for the outer tolerances x this
TRACK_LOOSENESS = 1e6      # monitor tracking starts at the outer tolerances x this
NODE_SHIFT_TOL = 1.0       # monitor tracking: nodes stationary to this x tol_time
ANDERSON_DEPTH = 10
# monitor tracking: weight of the node monitor M in the Anderson least squares (relative to
# the collocation terms). Measured (scripts in the issue-4 report: cold launch + the 17
# warm 10 s re-solves of a case 1 flight, 12 nodes): monitor not in the Anderson vector
# (taken as sampled every iterate) 50 / 338 outer iterations; weight 1: 47 / 307;
# 0.1: 47 / 301; 0.01: 47 / 294; 0.001: 47 / 298.
ANDERSON_MONITOR_WEIGHT = 0.01
# the weights of t_co (in units of 0.01, about 8 s) and lambda_m (units of 1)
W_T_CO, W_LAM_M = 100.0, 1.0


class LoopState:
    """The arrays of the module docstring for one run of the outer loop (``sv``, ``fv``,
    the node monitor ``edges``, ``M``, the Anderson buffers ``mem`` and weights ``w``),
    from an :class:`.outer.OuterState` (:meth:`of`) and written back into it
    (:meth:`store`)."""

    __slots__ = ("sv", "fv", "edges", "M", "mem", "w", "cutoff")

    @classmethod
    def of(cls, st, terms):
        """The arrays of ``st`` (``terms``: the collocation terms or None)."""
        lp = cls()
        lp.sv = new_state(st.t_co, st.lam_m_co, st.D_a, st.D_f, st.PpV_f, st.x_h,
                          st.homotopy_started, None if terms is None else terms.k_start,
                          st.grid is not None)
        lp.fv = (np.ascontiguousarray(pack(st.filt), dtype=float)
                 if terms is not None and st.filt is not None else np.zeros(0))
        lp.edges, lp.M = ((np.zeros(0), np.zeros(0)) if st.grid is None else
                          tuple(np.ascontiguousarray(a, dtype=float) for a in st.grid))
        lp.mem = new_memory()
        lp.w = np.zeros(0)
        lp.cutoff = st.t_co is not None      # (a cutoff ahead: sv[T_CO] is its time)
        return lp

    def clear_memory(self):
        """The Anderson memory emptied (a node re-placement)."""
        self.mem[6][:] = 0
        self.sv[MODE] = MODE_NONE

    def store(self, st, terms):
        """Write t_co, lambda_m(t_co), the homotopy, the monitor and the filtered terms
        (``fv`` unpacked with atmospheric.packed_layout) into ``st``."""
        sv = self.sv
        st.t_co = float(sv[T_CO]) if self.cutoff else None
        st.lam_m_co = float(sv[LAM_M])
        st.x_h = float(sv[X_H])
        st.homotopy_started = bool(sv[STARTED])
        st.grid = (self.edges, self.M) if sv[HAS_GRID] != 0.0 else None
        if terms is not None:
            terms.k_start = None if sv[K_START] < 0.0 else int(sv[K_START])
            if self.fv.size:
                st.filt = unpack(self.fv, None, packed_layout(sum(st.counts), self.fv.size))
                apply_filtered(st, st.filt)


def tolerances(opts) -> np.ndarray:
    """The tolerance vector (tol_newton, tol_time, tol_lambda_m, tol_coll) of the loop's
    options."""
    return np.array([opts["tol_newton"], opts["tol_time"], opts["tol_lambda_m"],
                     opts["tol_coll"]], dtype=float)


def homotopy(terms) -> np.ndarray:
    """The homotopy vector (hold_tol, hold_max, ramp, x_max, x_warm) of the collocation
    terms (zeros: none)."""
    if terms is None:
        return np.zeros(5)
    return np.array([terms.hold_tol, terms.hold_max, terms.ramp, terms.x_max, terms.x_warm],
                    dtype=float)


def new_state(t_co, lam_m_co, D_a, D_f, PpV_f, x_h, started, k_start, has_grid):
    """``sv`` of the module docstring (``t_co`` None: NaN; ``k_start`` None: -1)."""
    sv = np.zeros(N_SLOTS)
    sv[T_CO] = math.nan if t_co is None else t_co
    sv[LAM_M], sv[D_A], sv[D_F], sv[PPV_F], sv[X_H] = lam_m_co, D_a, D_f, PpV_f, x_h
    sv[STARTED] = 1.0 if started else 0.0
    sv[K_START] = -1.0 if k_start is None else k_start
    sv[MODE] = MODE_NONE
    sv[HAS_GRID] = 1.0 if has_grid else 0.0
    return sv


def new_memory(depth: int = ANDERSON_DEPTH):
    """Empty Anderson buffers (``mem`` of the module docstring) for vectors of no entries."""
    return (np.empty((1, 0)), np.empty((1, 0)), np.empty((depth, 0)), np.empty((depth, 0)),
            np.empty((depth, 0)), np.empty((depth, depth)), np.zeros(3, dtype=np.int64))


@njit
def _gain(sv, k, dt_co, hp):
    """The homotopy gain x of Eq. 42 at outer iteration k: held at 0 until t_co has (nearly)
    converged for the vacuum problem (|dt_co| <= hold_tol, or hold_max iterations), then
    ramped linearly over ``ramp`` iterations up to x_max; a warm start (K_START < 0) takes
    x_warm at once (SolveOptions.warm_x_max). The filter's fixed point p_hat = p_bar does
    not depend on x: x only sets the relaxation of the outer iteration (x = 1 is unstable
    for this vehicle, see :mod:`.outer`). ``hp``: (hold_tol, hold_max, ramp, x_max,
    x_warm) of the collocation terms."""
    if sv[STARTED] == 0.0:
        if abs(dt_co) <= hp[0] or k >= hp[1]:
            sv[STARTED] = 1.0
            sv[K_START] = k
    if sv[STARTED] != 0.0:
        if sv[K_START] < 0.0:
            sv[X_H] = hp[4]
        else:
            sv[X_H] = min(hp[3], (k - sv[K_START] + 1.0) / hp[2])
    return sv[X_H]


@njit
def _near(dt_co, d_lam, d_coll, coll_scale, x, with_terms, x_max, tol, f):
    """Outer loop stationary to the tolerances x f (homotopy ramp complete)."""
    return (abs(dt_co) <= f * tol[1] and abs(d_lam) <= f * tol[2]
            and d_coll <= f * tol[3] * coll_scale and (not with_terms or x >= x_max))


@njit
def _pymax(a, b):
    """Python's max(a, b): a unless b > a."""
    return b if b > a else a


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


@njit
def _weights(n2, with_terms, packed, sizes, monitor):
    """Least-squares weights of the Anderson step: t_co in units of 0.01 (about 8 s),
    lambda_m in units of 1 (the first ``n2``), each collocation quantity in units of its
    largest magnitude (``packed``, blocks of ``sizes``), the node monitor M (``monitor``)
    in units of its largest value / ANDERSON_MONITOR_WEIGHT."""
    nc = packed.size if with_terms else 0
    w = np.empty(n2 + nc + monitor.size)
    if n2:
        w[0], w[1] = W_T_CO, W_LAM_M
    if with_terms:
        w[n2:n2 + nc] = _block_weights(packed, sizes)
    if monitor.size:
        w[n2 + nc:] = ANDERSON_MONITOR_WEIGHT / (np.max(np.abs(monitor)) + 1e-300)
    return w


@njit
def _anderson_step(mem, y, g, beta, w, depth):
    """:func:`_anderson_mem` on the buffers ``mem`` (new ones, empty, for vectors of
    another size): (the next iterate, the buffers)."""
    Y, F, dY, dF, A, G, state = mem
    d = y.size
    if Y.shape[1] != d or dY.shape[0] != depth or G.shape[0] != depth:
        Y, F = np.empty((1, d)), np.empty((1, d))
        dY, dF, A = np.empty((depth, d)), np.empty((depth, d)), np.empty((depth, d))
        G, state = np.empty((depth, depth)), np.zeros(3, dtype=np.int64)
    out = _anderson_mem(Y, F, dY, dF, A, G, state, y, g, beta, w, True, depth)
    return out, (Y, F, dY, dF, A, G, state)


@njit
def _advance(k, kco, Rc, Vc, lam_co, h_rl10, with_terms, go, sizes, nr_ok, seg_ok, res_max,
             new_edges, new_M, has_new, shift, regrid, accelerate, sv, fv, edges, M, mem, w,
             tol, hp):
    """One outer update (:func:`.outer.run_outer`) from the inner solution of iteration
    ``k``: ``kco`` the node of t_co (< 0: none), ``Rc``, ``Vc`` the state there and
    ``lam_co`` lambda_m there (from H(t_f) = 0); ``go`` the packed raw collocation terms
    of this iterate (``with_terms``; blocks of ``sizes``); ``nr_ok``, ``seg_ok``,
    ``res_max`` the inner Newton's and the segments' outcome; (``new_edges``, ``new_M``) the
    node monitor sampled along this iterate and the largest node move ``shift`` it causes
    (``has_new``); ``regrid``: a node re-placement is pending. Updates ``sv`` in place.

    Returns (outcome, the history row (k, dt_co, d_lambda_m, d_coll, x), fv, edges, M,
    mem, w): GO_ON with the next iterate in them, CONVERGED, REGRID (nearly stationary: the
    caller re-places the nodes and clears the Anderson memory), NEWTON_FAILED (after the
    bookkeeping of the monitor and of the outer change)."""
    d_lam = dt_co = 0.0
    n2 = 0
    if kco >= 0:
        d_lam = lam_co - sv[LAM_M]
        # Eq. 41: dt_co = (h_RL10 - h_co) / (V_co . 1_R)
        rc = math.sqrt(Rc[0] * Rc[0] + Rc[1] * Rc[1] + Rc[2] * Rc[2])
        dt_co = (h_rl10 - (rc - 1.0)) / ((Vc[0] * Rc[0] + Vc[1] * Rc[1] + Vc[2] * Rc[2]) / rc)
        n2 = 2
    d_coll, coll_scale, x = 0.0, 1.0, 1.0
    nc = go.size if with_terms else 0
    yo = fv if fv.size else np.zeros(nc)
    if with_terms:
        x = _gain(sv, k, dt_co, hp)
        d_coll = _amax(go, yo)
        coll_scale = 1.0 + _amax1(go)
    row = np.array([float(k), dt_co, d_lam, d_coll, x])
    x_max = hp[3]
    if not (has_new and nr_ok and _near(dt_co, d_lam, d_coll, coll_scale, x, with_terms, x_max,
                                        tol, TRACK_LOOSENESS)):
        has_new, shift = False, 0.0
    stationary = (_near(dt_co, d_lam, d_coll, coll_scale, x, with_terms, x_max, tol, 1.0)
                  and shift <= NODE_SHIFT_TOL * tol[1])
    strict = res_max <= tol[0]
    if regrid and nr_ok and seg_ok and _near(dt_co, d_lam, d_coll, coll_scale, x, with_terms,
                                             x_max, tol, REGRID_LOOSENESS):
        return REGRID, row, fv, edges, M, mem, w
    if nr_ok and strict and seg_ok and stationary:
        return CONVERGED, row, fv, edges, M, mem, w
    # monitor tracking: the monitor M joins the Anderson vector when the sizes match;
    # otherwise (or outside the accelerated phase) it is taken as sampled
    track_M = has_new and sv[HAS_GRID] != 0.0 and new_M.size == M.size
    if has_new and not track_M:
        edges, M = new_edges, new_M
        sv[HAS_GRID] = 1.0
    sv[OUTER_RES] = _pymax(_pymax(_pymax(abs(dt_co), abs(d_lam)), d_coll / coll_scale), shift)
    if not nr_ok:
        return NEWTON_FAILED, row, fv, edges, M, mem, w
    # next iterate: Anderson on the whole outer vector (plain filter during the ramp)
    full = not with_terms or x >= x_max or x == 0.0
    mode = (MODE_FULL if x > 0 else MODE_TIMES) if full else MODE_NONE
    nM = 0
    if track_M and mode == MODE_FULL and accelerate:
        nM = new_M.size
        mode = MODE_MONITOR
    elif track_M:
        edges, M = new_edges, new_M
    d = n2 + nc + nM
    yv = np.empty(d)
    gv = np.empty(d)
    if n2:
        yv[0], yv[1] = sv[T_CO], sv[LAM_M]
        gv[0], gv[1] = sv[T_CO] + dt_co, lam_co
    yv[n2:n2 + nc] = yo
    gv[n2:n2 + nc] = go[:nc]
    if nM:
        yv[n2 + nc:] = M
        gv[n2 + nc:] = new_M
    # mixing: 1 for t_co, lambda_m (the full Eq. 41 step) and the monitor, x for the rest
    beta = np.full(d, x)
    beta[:n2] = 1.0
    if nM:
        beta[d - nM:] = 1.0
    state = mem[6]
    if not accelerate or mode == MODE_NONE or mode != sv[MODE]:
        state[0] = state[1] = 0
    sv[MODE] = mode
    if mode == MODE_TIMES:  # x = 0: collocation frozen, accelerate t_co, lambda_m
        yn = yv.copy()
        if accelerate:
            wt = _weights(n2, False, gv[:0], sizes, gv[:0])
            yn[:n2], mem = _anderson_step(mem, yv[:n2], gv[:n2], np.ones(n2), wt,
                                          ANDERSON_DEPTH)
        else:
            yn[:n2] = gv[:n2]
    elif mode >= MODE_FULL and accelerate:
        if state[0] == 0:
            w = _weights(n2, with_terms, gv[n2:n2 + nc], sizes, gv[d - nM:])
        yn, mem = _anderson_step(mem, yv, gv, beta, w, ANDERSON_DEPTH)
    else:
        yn = yv + beta * (gv - yv)          # Eq. 42 filter (and full Eq. 41 step)
    if nM:
        edges = new_edges
        M = np.maximum(yn[d - nM:], 0.0)
    if n2:
        sv[T_CO], sv[LAM_M] = yn[0], yn[1]
    if with_terms:
        fv = yn[n2:n2 + nc].copy()
        j = 0
        for s in sizes[:9]:
            j += s
        sv[D_A], sv[D_F], sv[PPV_F] = fv[j], fv[j + 1], fv[j + 2]
    return GO_ON, row, fv, edges, M, mem, w


@njit
def _anderson_mem(Y, F, dY, dF, A, G, state, y, g, beta, w, same_w, depth):
    """Anderson (type II) acceleration of the fixed point y -> g(y) with mixing ``beta``:
    y+ = y + beta f - (dY + beta dF) gamma, gamma = argmin |w (f - dF gamma)|, f = g - y,
    over the last ``depth`` differences of successive iterates; with an empty memory the
    relaxed step y + beta f (the Eq. 42 filter).

    On its buffers (updated in place): Y[0], F[0] the last iterate and its residual; dY, dF
    and A = w dF the differences, a ring of ``depth`` rows (state[2]: the row of the
    oldest), G the Gram matrix of the rows of A by ring row; state[0]: the iterates in
    memory (at most depth + 1), state[1]: the differences whose Gram entries are formed
    (kept while the weights are the same, ``same_w``: only the new row's entries are
    formed). The least squares are taken in age order, so the numbers are those of a Gram
    matrix formed afresh from the rows oldest first. Lightly regularised; a failed solve or
    a non-finite step empties the memory and gives the relaxed step y + beta f."""
    d = y.size
    f = g - y
    m = state[0]
    kg = state[1] if same_w else 0
    h = state[2]
    nd = m - 1 if m > 0 else 0              # differences in memory
    s = 0
    p = 0
    if m >= 1:
        if nd == depth:                     # the oldest is dropped, its row reused
            p = h
            h = (h + 1) % depth
            s = 1
        else:
            p = (h + nd) % depth
            nd += 1
        for e in range(d):
            dY[p, e] = y[e] - Y[0, e]
            dF[p, e] = f[e] - F[0, e]
            A[p, e] = dF[p, e] * w[e]
    for e in range(d):
        Y[0, e] = y[e]
        F[0, e] = f[e]
    if not same_w:
        for i in range(nd):
            q = (h + i) % depth
            if m >= 1 and q == p:
                continue
            for e in range(d):
                A[q, e] = dF[q, e] * w[e]
    state[0] = nd + 1
    state[2] = h
    k = nd
    if k < 1:
        state[1] = 0
        return y + beta * f
    # the Gram matrix: the entries of the rows kept, then those of the new row (or all)
    fresh = kg - s != k - 1
    for i in range(k):
        qi = (h + i) % depth
        for j in range(i, k):
            qj = (h + j) % depth
            if fresh or qi == p or qj == p:
                acc = 0.0
                for e in range(d):
                    acc += A[qi, e] * A[qj, e]
                G[qi, qj] = acc
                G[qj, qi] = acc
    state[1] = k
    Gr = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            Gr[i, j] = G[(h + i) % depth, (h + j) % depth]
    tr = 0.0
    for i in range(k):
        tr += Gr[i, i]
    for i in range(k):
        Gr[i, i] += 1e-14 * max(tr, 1e-300)
    rhs = np.empty(k)
    for i in range(k):
        qi = (h + i) % depth
        acc = 0.0
        for e in range(d):
            acc += A[qi, e] * (w[e] * f[e])
        rhs[i] = acc
    out = y + beta * f
    try:
        gam = np.linalg.solve(Gr, rhs)
    except Exception:
        state[0] = state[1] = 0
        return out
    for i in range(k):
        qi = (h + i) % depth
        gi = gam[i]
        for e in range(d):
            out[e] -= (dY[qi, e] + beta[e] * dF[qi, e]) * gi
    if not np.all(np.isfinite(out)):
        state[0] = state[1] = 0
        return y + beta * f
    return out
