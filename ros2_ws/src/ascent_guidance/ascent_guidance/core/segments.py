"""Segmented time intervals of Fig. 2 and the mass laws (Eqs. 29, 31, 34, 37, 40).

The burn from t0 to t_f has up to three thrust phases, each split into equal intervals:

  phase 1  t0   .. t_co  SSME + RL10 at full vacuum thrust, m linear (Eqs. 29, 31, 37)
  phase 2  t_co .. t_a   SSME alone at full vacuum thrust,  m linear
  phase 3  t_a  .. t_f   on the axial-acceleration limit (T - A)/m = a_bar (Eq. 10):
                         thrust acceleration a_bar, c_e = c1, m from Eq. 34 (vacuum)
                         or Eq. 40 (with the piecewise-constant axial drag A_i,
                         here A_i includes the exit-pressure term A_e1 p_a)

so that t_co and t_a are nodes and no Simpson interval spans a thrust switch (PAPER_NOTES
13). t_a follows from t_co through phase 2's mass law and the limit onset
(T1 - D_a)/m(t_a) = a_bar (D_a = A + A_e1 p_a at t_a, 0 in vacuum); t_f follows from the
final-mass constraint m(t_f) = m_fs (Eq. 11; PAPER_NOTES 10). An in-flight start after
cutoff drops phase 1 (no jump), a start on the limit drops phases 1 and 2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle_sim.jit import njit

from .equidistribution import ALPHA_FLOOR, EXPONENT, _fractions
from .newton import _amax

PH_BOTH, PH_SSME, PH_LIMIT = 1, 2, 3


@njit
def phase_drag(kind, A, pa, m, Ae1, Ae2):
    """(D = A + A_e p_a, the axial acceleration D / m of p_V, A_e) in thrust phase ``kind``:
    A_e = A_e1 + A_e2 before RL10 cutoff, A_e1 after; on the acceleration limit the axial
    force moves into the throttle, so the axial term is 0 there (Eqs. 4, 20, 39)."""
    Ae = Ae1 + Ae2 if kind == PH_BOTH else Ae1
    D = A + Ae * pa
    return D, (0.0 if kind == PH_LIMIT else D / m), Ae


@njit
def aero_pv(axial, p_c, pn, n_c, m):
    """One component of the aerodynamic part of p_V (Eqs. 4, 20): -axial 1_p + N 1_n / m,
    with ``axial`` of :func:`phase_drag`, p_c / pn the primer component, n_c = (N 1_n)_c."""
    return -axial * (p_c / pn) + n_c / m


@dataclass
class Segments:
    """Nodes, Simpson midpoints, masses and thrust accelerations of one trajectory."""

    phases: list[int]          # phase id of each present phase, in order
    counts: list[int]          # intervals per present phase
    t: np.ndarray              # (N,) node times
    kind: np.ndarray           # (n,) phase id of each interval
    tau: np.ndarray            # (n,) interval lengths
    m: np.ndarray              # (N,) node masses
    m_mid: np.ndarray          # (n,) midpoint masses
    f: np.ndarray              # (N,) thrust acceleration at nodes, from the right (interval i)
    f_end: np.ndarray          # (n,) thrust acceleration at the right end of interval i
    f_mid: np.ndarray          # (n,) thrust acceleration at midpoints
    k_co: int | None           # node index of t_co (None: no cutoff ahead)
    k_a: int | None            # node index of t_a (None: already on the limit)
    t_co: float | None
    t_a: float | None
    t_f: float
    ok: bool = True            # False when the phase structure broke (reported, not raised)
    why: str = ""

    @property
    def t_mid(self) -> np.ndarray:
        return self.t[:-1] + 0.5 * self.tau


_WHY = ("", "t_co undefined", "RL10 cutoff after the axial-acceleration limit onset",
        "RL10 cutoff before t0", "axial-acceleration limit reached at RL10 cutoff",
        "final mass not reachable on the acceleration-limit arc")
_NO_GRID = (np.zeros(0), np.zeros(0))


def build_segments(nv, t0: float, m0: float, rl10_on: bool, on_limit: bool,
                   t_co: float | None, counts: list[int] | None, n_intervals: int,
                   D_a: float = 0.0, A_bar: np.ndarray | None = None,
                   grid=None) -> Segments:
    """Place the nodes for given t_co and compute masses (nondimensional).

    ``counts`` fixes the interval split over the phases (kept during a solve); when None it
    is allocated from the phase durations. ``D_a`` is the lagged axial force + SSME exit
    pressure force at t_a; ``A_bar`` the lagged piecewise-constant values on the limit arc.
    ``grid``: None (equal intervals per phase) or the monitor of :mod:`.grid`, which then
    places the nodes of phases 1 and 2 (the limit arc keeps equal intervals). The phase
    bounds (:func:`_bounds`) and the nodes and masses (:func:`_place`) are compiled. An
    ``A_bar`` of another size than the limit arc's interval count is reported (ok False,
    ``why`` naming it; the arc then computed with A_bar = 0), not read past its end.
    """
    if counts is None:
        counts = interval_counts(nv, t0, m0, rl10_on, on_limit, t_co, n_intervals, D_a)
    counts, Ab, n_ab = _limit_data(counts, A_bar)
    edges, M = _NO_GRID if grid is None else grid
    b = _build(nv.T1, nv.T2, nv.c1, nv.c2, nv.a_bar, float(t0), float(m0), bool(rl10_on),
               bool(on_limit), math.nan if t_co is None else float(t_co), float(D_a),
               np.array(counts, dtype=np.int64), nv.m_f, Ab, grid is not None, edges, M,
               ALPHA_FLOOR, EXPONENT)
    return _segments(b[0], b[1], counts, n_ab, b[2], b[3], on_limit, *b[4:])


def interval_counts(nv, t0: float, m0: float, rl10_on: bool, on_limit: bool,
                    t_co: float | None, n_intervals: int, D_a: float = 0.0) -> list[int]:
    """The interval split :func:`build_segments` allocates (``counts`` None) for these
    phases, without placing the nodes (:func:`_interval_counts`)."""
    return _interval_counts(nv.T1, nv.T2, nv.c1, nv.c2, nv.a_bar, float(t0), float(m0),
                            bool(rl10_on), bool(on_limit),
                            math.nan if t_co is None else float(t_co), float(D_a), nv.m_f,
                            int(n_intervals)).tolist()


@njit
def _interval_counts(T1, T2, c1, c2, a, t0, m0, rl10_on, on_limit, t_co, D_a, m_f,
                     n_intervals):
    """:func:`interval_counts` on arrays: the phases of :func:`_bounds`, the limit arc's
    duration from its start mass to the final mass, :func:`_allocate`."""
    why, n_ph, phases, ta, tb, ms, t_co, t_a, t, m = _bounds(T1, T2, c1, c2, a, t0, m0,
                                                             rl10_on, on_limit, t_co, D_a)
    d = np.empty(n_ph)
    for i in range(n_ph - 1):
        d[i] = tb[i] - ta[i]
    mf = m_f * (1 + 1e-12)
    d[n_ph - 1] = c1 / a * math.log((mf if mf > m else m) / m_f)
    return _allocate(n_intervals, d)


@njit
def _allocate(n_intervals, durations):
    """Split n_intervals over the phases in proportion to their durations (>= 1 each; the
    largest rounding remainders get the rest)."""
    k = durations.size
    total = 0.0
    for x in durations:
        if not np.isfinite(x):
            raise ValueError("interval split: a phase duration is not finite")
        total += x
    raw = np.empty(k)
    for i in range(k):
        raw[i] = n_intervals / k if total <= 0.0 else n_intervals * durations[i] / total
    counts = np.empty(k, dtype=np.int64)
    for i in range(k):
        counts[i] = max(1, int(math.floor(raw[i])))
    while counts.sum() > n_intervals:
        counts[np.argmax(counts)] -= 1
    rem = raw - counts
    while counts.sum() < n_intervals:
        j = np.argmax(rem)
        counts[j] += 1
        rem[j] = -1e300
    return counts


def _limit_data(counts, A_bar):
    """(counts as a list, the limit arc's A_bar for the compiled mass law, the size of an
    A_bar that does not fit the arc's interval count, else None)."""
    counts = list(counts)
    Ab = np.zeros(counts[-1]) if A_bar is None else np.asarray(A_bar, dtype=float)
    if Ab.size != counts[-1]:        # (the compiled mass law would read past its end)
        return counts, np.zeros(counts[-1]), Ab.size
    return counts, Ab, None


def _segments(why, phases, counts, n_ab, t_co, t_a, on_limit, why3, tn, tau, kind, mn, mmid,
              f, f_end, f_mid, t_f) -> Segments:
    """The :class:`Segments` of :func:`_bounds` (why, phases, t_co, t_a) and :func:`_place`
    (why3 and the arrays); ``n_ab``: the size of a misfit A_bar (:func:`_limit_data`)."""
    why = why3 or why
    text = _WHY[why]
    if n_ab is not None:
        text = (f"A_bar: {n_ab} values for the {counts[-1]} intervals of the "
                "acceleration-limit arc")
    both = phases[0] == PH_BOTH
    return Segments(phases=phases.tolist(), counts=counts, t=tn, kind=kind, tau=tau,
                    m=mn, m_mid=mmid, f=f, f_end=f_end, f_mid=f_mid,
                    k_co=counts[0] if both else None,
                    k_a=None if on_limit else sum(counts[:-1]),
                    t_co=t_co if both else None, t_a=None if on_limit else t_a, t_f=t_f,
                    ok=why == 0 and n_ab is None, why=text)


@njit
def _build(T1, T2, c1, c2, a, t0, m0, rl10_on, on_limit, t_co, D_a, counts, m_f, Ab,
           with_grid, edges, M, floor, exponent):
    """:func:`build_segments` with the interval counts given, compiled in one: (why of
    :func:`_bounds`, the phases, t_co, t_a, then :func:`_place`'s outputs)."""
    why, n_ph, phases, ta, tb, ms, t_co, t_a, t, m = _bounds(T1, T2, c1, c2, a, t0, m0,
                                                             rl10_on, on_limit, t_co, D_a)
    phases, ta, tb, ms = phases[:n_ph], ta[:n_ph], tb[:n_ph], ms[:n_ph]
    return (why, phases, t_co, t_a) + _place(phases, ta, tb, ms, counts, t, m, m_f, T1, T2,
                                             c1, c2, a, Ab, with_grid, edges, M, floor,
                                             exponent)


@njit
def _bounds(T1, T2, c1, c2, a, t0, m0, rl10_on, on_limit, t_co, D_a):
    """The thrust phases of :func:`build_segments` for t_co (NaN: undefined): phase 1 up to
    t_co clamped into its range, phase 2 up to t_a from its mass law and the limit onset
    (T1 - D_a)/m(t_a) = a_bar, the limit arc (its end left to :func:`_place`); (why: the
    last structure check that failed, an index into _WHY, 0 for none; the number of phases;
    their ids, start and end times and start masses; t_co; t_a; the start time and mass
    of the limit arc)."""
    why = 0
    phases = np.zeros(3, dtype=np.int64)
    ta = np.zeros(3)
    tb = np.zeros(3)
    ms = np.zeros(3)
    n_ph = 0
    t, m = t0, m0
    if rl10_on and not on_limit:
        mdot = T1 / c1 + T2 / c2
        # phase 1 must end before (T1+T2)/m reaches a_bar (structure guard, PAPER_NOTES 10)
        t_max = t0 + (m0 - (T1 + T2) / a) / mdot
        if not np.isfinite(t_co):
            why, t_co = 1, t0
        if t_co > t_max:
            why = 2
        if t_co < t0:
            why = 3
        t_co = min(max(t_co, t0), t_max)
        phases[0], ta[0], tb[0], ms[0] = PH_BOTH, t0, t_co, m0
        n_ph = 1
        m = m0 - mdot * (t_co - t0)
        t = t_co
    t_a = math.nan
    if not on_limit:
        m_a = (T1 - D_a) / a
        t_a = t + (m - m_a) * c1 / T1
        if t_a <= t:
            why = 4
            t_a = t + 1e-6
            m_a = m - T1 / c1 * 1e-6
        phases[n_ph], ta[n_ph], tb[n_ph], ms[n_ph] = PH_SSME, t, t_a, m
        n_ph += 1
        t, m = t_a, m_a
    phases[n_ph], ta[n_ph], ms[n_ph] = PH_LIMIT, t, m
    n_ph += 1
    return why, n_ph, phases, ta, tb, ms, t_co, t_a, t, m


@njit
def _place(phases, ta, tb, ms, counts, t, m, m_f, T1, T2, c1, c2, a, Ab, with_grid, edges, M,
           floor, exponent):
    """The limit arc's equal interval length from the final mass (Eqs. 11, 40), the node
    fractions of every phase (:func:`_phase_fractions`) and :func:`_fill`; (why: 5 when the
    final mass is not reachable, else 0; _fill's arrays; t_f)."""
    n3 = counts[-1]
    tau3, ok3 = _limit_arc_duration(m, m_f, a, c1, Ab)
    t_f = t + tau3 * n3
    tb = tb.copy()
    tb[-1] = t_f
    fr = np.empty(np.sum(counts) + counts.size)
    j = 0
    for p in range(phases.size):
        n = counts[p]
        fr[j:j + n + 1] = _phase_fractions(phases[p], ta[p], tb[p], n, with_grid, edges, M,
                                           floor, exponent)
        j += n + 1
    tn, tau, kind, mn, mmid, f, f_end, f_mid = _fill(phases, ta, tb, ms, counts, fr, t_f,
                                                     T1, T2, c1, c2, a, Ab)
    return (0 if ok3 else 5), tn, tau, kind, mn, mmid, f, f_end, f_mid, t_f


@njit
def _phase_fractions(ph, ta, tb, n, with_grid, edges, M, floor, exponent):
    """Node fractions (n+1,) of one phase [ta, tb]: placed by the monitor (edges, M) in
    phases 1 and 2 when ``with_grid`` (:func:`.equidistribution.fractions`), equal
    intervals otherwise (and where that is degenerate)."""
    if with_grid and ph != PH_LIMIT:
        fr = _fractions(edges, M, ta, tb, n, floor, exponent)
        if fr.size:
            return fr
    return np.arange(n + 1) / n


@njit
def _times(ta, tb, fr):
    """ta + (tb - ta) fr, ending exactly at tb."""
    tt = ta + (tb - ta) * fr
    tt[-1] = tb
    return tt


@njit
def _fill(phases, ta, tb, ms, counts, fr, t_f, T1, T2, c1, c2, a, Ab):
    """Node times, interval lengths and phases, node and midpoint masses (Eqs. 29, 31, 37
    off the limit, 34 / 40 on it) and the thrust accelerations at the interval ends and
    midpoints (a_bar on the limit) of the phases (ids, bounds ta..tb, start masses ms,
    interval counts; node fractions fr of all phases, concatenated)."""
    N = np.sum(counts) + 1
    tn = np.empty(N)
    tau = np.empty(N - 1)
    kind = np.empty(N - 1, dtype=np.int64)
    mn = np.empty(N)
    mmid = np.empty(N - 1)
    j = 0
    jf = 0
    for p in range(phases.size):
        ph, n = phases[p], counts[p]
        tt = _times(ta[p], tb[p], fr[jf:jf + n + 1])
        jf += n + 1
        tn[j:j + n + 1] = tt
        tau[j:j + n] = tt[1:] - tt[:-1]
        kind[j:j + n] = ph
        mid = tt[:-1] + 0.5 * tau[j:j + n]
        if ph == PH_LIMIT:
            mn[j:j + n + 1], mmid[j:j + n] = _limit_masses(ms[p], a, c1, tau[j:j + n], Ab)
        else:
            mdot = T1 / c1 + (T2 / c2 if ph == PH_BOTH else 0.0)
            mn[j:j + n + 1] = ms[p] - mdot * (tt - ta[p])
            mmid[j:j + n] = ms[p] - mdot * (mid - ta[p])
        j += n
    tn[N - 1] = t_f
    f = np.empty(N)
    f_end = np.empty(N - 1)
    f_mid = np.empty(N - 1)
    for i in range(N - 1):
        if kind[i] == PH_LIMIT:
            f[i] = f_end[i] = f_mid[i] = a
        else:
            thrust = T1 + T2 if kind[i] == PH_BOTH else T1
            f[i] = thrust / mn[i]
            f_end[i] = thrust / mn[i + 1]
            f_mid[i] = thrust / mmid[i]
    f[N - 1] = f_end[N - 2]
    return tn, tau, kind, mn, mmid, f, f_end, f_mid


def node_times(seg: Segments, grid) -> np.ndarray:
    """The node times :func:`build_segments` would place with the monitor ``grid`` for the
    same phases, bounds and counts as ``seg`` (only the nodes of phases 1 and 2 depend on
    the grid; bit for bit those of a rebuilt Segments, without recomputing the rest)."""
    edges, M = _NO_GRID if grid is None else grid
    return _node_times(seg.t, np.array(seg.phases, dtype=np.int64),
                       np.array(seg.counts, dtype=np.int64), grid is not None, edges, M,
                       ALPHA_FLOOR, EXPONENT)


def node_move(seg: Segments, grid) -> float:
    """The largest move of a node max |node_times(seg, grid) - seg.t| (monitor tracking)."""
    edges, M = _NO_GRID if grid is None else grid
    return _node_move(seg.t, np.array(seg.phases, dtype=np.int64),
                      np.array(seg.counts, dtype=np.int64), grid is not None, edges, M,
                      ALPHA_FLOOR, EXPONENT)


@njit
def _node_move(t, phases, counts, with_grid, edges, M, floor, exponent):
    """:func:`node_move` on arrays."""
    return _amax(_node_times(t, phases, counts, with_grid, edges, M, floor, exponent), t)


@njit
def _node_times(t, phases, counts, with_grid, edges, M, floor, exponent):
    """:func:`node_times` on arrays."""
    tn = t.copy()
    j = 0
    for p in range(phases.size):
        n = counts[p]
        if phases[p] != PH_LIMIT:
            tn[j:j + n + 1] = _times(t[j], t[j + n], _phase_fractions(
                phases[p], t[j], t[j + n], n, with_grid, edges, M, floor, exponent))
        j += n
    return tn


@njit
def _limit_masses(m0, a, c1, tau, Ab):
    """Masses at nodes and midpoints on the limit arc: Eq. 40 (Eq. 34 when A_i = 0)."""
    n = tau.size
    mn = np.empty(n + 1)
    mm = np.empty(n)
    mn[0] = m0
    for i in range(n):
        e = np.exp(-a * tau[i] / c1)
        eh = np.exp(-0.5 * a * tau[i] / c1)
        mn[i + 1] = ((mn[i] * a + Ab[i]) * e - Ab[i]) / a
        mm[i] = ((mn[i] * a + Ab[i]) * eh - Ab[i]) / a
    return mn, mm


@njit
def _limit_arc_duration(m0, mf, a, c1, Ab):
    """Equal interval length tau on the limit arc such that m(t_f) = m_fs (Eqs. 11, 40)."""
    n = Ab.size
    if m0 <= mf:
        return 1e-9, False
    tau = c1 / (a * n) * np.log(m0 / mf)
    if not np.any(Ab):
        return tau, True
    for _ in range(30):
        m, dm = m0, 0.0
        e = np.exp(-a * tau / c1)             # the same for every interval (equal tau)
        for Ai in Ab:
            m, dm = ((m * a + Ai) * e - Ai) / a, e * (dm - (m * a + Ai) / c1)
        if dm == 0.0:                         # (a non-finite step)
            return 1e-9, False
        step = (m - mf) / dm
        tau -= step
        if not np.isfinite(tau) or tau <= 0:
            return 1e-9, False
        if abs(step) < 1e-15 * max(1.0, tau):
            break
    return tau, True
