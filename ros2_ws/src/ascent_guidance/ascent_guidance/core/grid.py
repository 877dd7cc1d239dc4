"""Node placement inside the thrust phases (not in the paper; SolveOptions.node_grid =
'equidistributed', the default): equidistribution of the variation of p_V.

Eqs. 35-38 hold p_V constant over an interval (the mean of its two nodal values). Against
the true p_V(t) the terminal position error this leaves is, per interval of length tau,
about p_V' tau^3 / 12 (the first moment of the linear part: the position kernel
sin(t_f - s) of Eq. 27 weighs the two halves of the interval differently) and the terminal
velocity error about p_V'' tau^3 / 12 (the trapezoid error of the mean). With a monitor M
(here |dp_V/dt|) the node density rho minimising sum M tau^3 = int M / rho^2 dt at a given
node count is rho ~ M^(1/3), which also equalises M tau^3 over the intervals. A floor
keeps the intervals bounded where the air is thin: rho = (M + ALPHA_FLOOR <M>)^(1/3), <M>
the mean of M over the phase.

  M      |dp_V/dt| with p_V = -(A + A_e p_a) 1_b / m + N 1_n / m (the gravity compensation
         of Eq. 4 is smooth and left out), sampled SUBSTEPS times per interval of phases 1
         and 2 (where it places nodes; not on the limit arc) along a solution: state by cubic Hermite interpolation between the nodes (V' = -R + f 1_p
         + p_V of the interval), costate in closed form (Eq. 36), the forces by the compiled
         nodal models (with the nodes' own call when prefetched); M is piecewise constant
         on the sub-cells.
  where  phases 1 and 2 (linear mass: any node times); the acceleration-limit arc keeps
         equal intervals (its mass law, Eq. 40, solves for one interval length). The
         counts per phase stay in proportion to the phase durations (segments.py).
  when   a cold solve samples M once, when its outer loop is stationary to
         outer_step.REGRID_LOOSENESS x its tolerances (homotopy ramp complete, t_co within
         ~10 s, the collocation terms within ~10 %), then converges on the new nodes; from
         outer_step.TRACK_LOOSENESS on M is re-sampled along every iterate until the nodes it
         places are stationary (outer._node_shift), so the converged nodes are those of the
         converged solution; M travels with the solution into warm starts, which track it
         the same way (a warm and a cold solve from one state agree to ~1e-9). The figures
         below were measured before the tracking (M sampled once); with it the 12-node
         launch solution's predicted final speed is 5013.81 m/s (before 5011.12; IPOPT
         5015.5) and the closed-loop MECO errors of cases 1 and 6 are unchanged to 0.001 ft.

Measured (X-33 launch solution, atmosphere, inverse-square gravity, case 1 no wind, re-flown
open loop in the truth simulator, ``python /tmp/olnodes.py constant``; altitude m / lateral
position m / lateral velocity m/s):

  nodes   uniform (before)            equidistributed (after)
   12     -865   / +343   / +4.37     -241  / -3.58 / -0.559
   17     -37.7  / -11.9  / -0.64     +40.8 / -69.9 / -1.40
   25     -76.7  / +24.0  / +0.19     -18.5 / -10.2 / -0.271
   33     +7.9   / -10.9  / -0.24     -21.2 / -0.90 / -0.076
   41     -1.7   / -3.7   / -0.12     -10.7 / -2.03 / -0.084
   49     -7.0   / +0.06  / -0.04     -11.0 / +0.61 / -0.023
   65     -3.0   / -0.33  / -0.03     -8.0  / +1.26 / -0.001
  100     -0.15  / -0.6   / -0.02     -3.5  / +0.61 / +0.001

(tests/test_optimality.py tolerances: 40.3 m / 7.77 m / 0.208 m/s.) The lateral errors and
the small-count errors shrink; from 41 nodes on the altitude error is a few metres larger
than with equal intervals (the graded phase 1 has longer intervals away from max-q).
Sampling M later (REGRID_LOOSENESS 1e5: the loop nearly converged) gave 12 nodes -538 m /
+148 m / +1.62 m/s, 33 nodes -14.5 m / -4.19 m / -0.126 m/s, 100 nodes -1.26 / -0.50 /
-0.015, and 5 more outer iterations.

Variants measured and not taken (same harness): a |p_V''| monitor, monitors of only the
radial and out-of-plane parts of p_V, a per-interval (not per-sub-cell) monitor, a floor of
0.05 or 1 (1 with exponent 1), counts per phase in proportion to the integral of rho (moves
intervals into phase 1 and starves phases 2-3, where the lateral error is made: the
out-of-plane normal force grows steeply on the limit arc while early lateral errors are
damped by the aerodynamics), sampling M along the x = 0 vacuum pre-phase (wrong max-q
timing; with an earlier form of M, 12 nodes -1075 m / +391 m). 17 nodes is the one count that got worse: uniform 17
nodes was a favourable alignment of nodes with the transonic drag rise.
"""
from __future__ import annotations

import numpy as np

from vehicle_sim.jit import njit

from .equidistribution import ALPHA_FLOOR, EXPONENT, fractions  # noqa: F401 (API)
from .segments import PH_LIMIT, aero_pv, phase_drag
from .vacuum import _forcing_point, coll_arrays

SUBSTEPS = 8          # monitor samples per interval of the solution


def sample_monitor(terms, nv, seg, traj, coll=None):
    """Monitor (edges (K+1,), M (K,)) = |dp_V/dt| on sub-cells along a solution
    (nondimensional), or None (no atmosphere, or degenerate).

    ``terms``: :class:`.atmospheric.CollocationTerms`; ``coll``: the collocation terms
    (pV_l, pV_r, qV_l, qV_r, qR_l, qR_r) the solution was propagated with (None: vacuum).
    The monitor the fused collocation call computed along exactly these objects
    (``terms.monitor_kept``) is returned as it is (the same numbers)."""
    if terms is None or not terms.atmosphere:
        return None
    kept = terms.monitor_kept(seg, traj, coll)      # computed with the collocation terms
    if kept is not None:
        return kept[0]
    pts = terms.monitor_points(seg, traj, coll)     # = monitor_points (kept by terms)
    if pts is None:
        return None
    ts, Rs, Vs, Ps = pts
    A, N1n, pa = terms.forces(ts, Rs, Vs, Ps)     # = those fields of terms.nodal, cheaper
    n = placed_intervals(seg)
    edges, M, ok = _monitor_values(seg.t[:n + 1], seg.tau[:n], seg.m[:n + 1], seg.kind[:n], ts,
                                   Ps, A, N1n, pa, nv.Ae1, nv.Ae2, SUBSTEPS)
    return (edges, M) if ok else None


@njit
def _monitor_values(t, tau, m, kind, ts, Ps, A, N1n, pa, Ae1, Ae2, k):
    """:func:`sample_monitor` from the forces at the k + 1 points per interval of
    :func:`_monitor_points`: p_V = -(A + A_e p_a) 1_p / m + N 1_n / m (axial terms deleted on
    the limit arc; each interval with its own phase, the mass interpolated linearly between
    the nodes) and M = |p_V(s_j+1) - p_V(s_j)| / (tau / k) on the sub-cells; (edges, M,
    whether usable: M finite, not all zero, edges increasing)."""
    n = tau.size
    S1 = k + 1
    ms = np.interp(ts, t, m)
    pV = np.empty((n * S1, 3))
    for i in range(n):
        for jj in range(S1):
            r = i * S1 + jj
            pn = np.sqrt(Ps[r, 0] ** 2 + Ps[r, 1] ** 2 + Ps[r, 2] ** 2)
            axial = phase_drag(kind[i], A[r], pa[r], ms[r], Ae1, Ae2)[1]
            for c in range(3):
                pV[r, c] = aero_pv(axial, Ps[r, c], pn, N1n[r, c], ms[r])
    M = np.empty(n * k)
    edges = np.empty(n * k + 1)
    ok = True
    anyp = False
    for i in range(n):
        h = tau[i] / k
        for jj in range(k):
            r = i * S1 + jj
            d0 = pV[r + 1, 0] - pV[r, 0]
            d1 = pV[r + 1, 1] - pV[r, 1]
            d2 = pV[r + 1, 2] - pV[r, 2]
            v = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) / h
            M[i * k + jj] = v
            ok = ok and np.isfinite(v)
            anyp = anyp or v > 0.0
            edges[i * k + jj] = ts[r]          # = t[i] + (jj / k) tau[i]
    edges[n * k] = t[-1]
    for i in range(n * k):
        ok = ok and edges[i + 1] > edges[i]
    return edges, M, ok and anyp


def placed_intervals(seg) -> int:
    """The number of intervals the monitor places (those of phases 1 and 2, which come
    first; the limit arc keeps equal intervals)."""
    return sum(c for p, c in zip(seg.phases, seg.counts) if p != PH_LIMIT)


def monitor_points(seg, traj, coll=None):
    """The sample points of :func:`sample_monitor` along a solution: (ts, Rs, Vs, Ps),
    SUBSTEPS + 1 per interval of phases 1 and 2 (both ends), or None (no such interval)."""
    n = placed_intervals(seg)
    if n == 0:
        return None
    pl, pr, qvl, qvr, qrl, qrr, with_q = coll_arrays(coll)
    if with_q:
        pl, pr, qvl, qvr, qrl, qrr = (x[:n] for x in (pl, pr, qvl, qvr, qrl, qrr))
    else:
        pl = pr = np.zeros((n, 3))
    N = n + 1
    return _monitor_points(seg.t[:N], seg.tau[:n], seg.f[:N], seg.f_end[:n], traj.R[:N],
                           traj.V[:N], traj.P[:N], traj.W[:N], pl, pr, qvl, qvr, qrl, qrr,
                           with_q, SUBSTEPS)


@njit
def _monitor_points(t, tau, f, f_end, R, V, P, W, pv_l, pv_r, qvl, qvr, qrl, qrr, with_q, k):
    """:func:`monitor_points`: k + 1 points per interval at the fractions s = j / k; state
    by the cubic Hermite interpolant of the nodal R, V and V' = -R + f 1_p + p_V (Eqs. 2,
    35), costate in closed form from the interval's left node (Eqs. 28/36; the forcing of
    linear terms q_l, q_r when ``with_q``)."""
    n = tau.size
    S1 = k + 1
    ts = np.empty(n * S1)
    Rs = np.empty((n * S1, 3))
    Vs = np.empty((n * S1, 3))
    Ps = np.empty((n * S1, 3))
    for i in range(n):
        pl = np.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2)
        pr = np.sqrt(P[i + 1, 0] ** 2 + P[i + 1, 1] ** 2 + P[i + 1, 2] ** 2)
        for jj in range(S1):
            s = jj / k
            h00 = 2 * s ** 3 - 3 * s ** 2 + 1
            h10 = (s ** 3 - 2 * s ** 2 + s) * tau[i]
            h01 = -2 * s ** 3 + 3 * s ** 2
            h11 = (s ** 3 - s ** 2) * tau[i]
            r = i * S1 + jj
            ts[r] = t[i] + s * tau[i]
            d = ts[r] - t[i]
            e = np.exp(-1j * d)
            for c in range(3):
                acc_l = -R[i, c] + f[i] * (P[i, c] / pl) + pv_l[i, c]
                acc_r = -R[i + 1, c] + f_end[i] * (P[i + 1, c] / pr) + pv_r[i, c]
                Rs[r, c] = h00 * R[i, c] + h10 * V[i, c] + h01 * R[i + 1, c] + h11 * V[i + 1, c]
                Vs[r, c] = h00 * V[i, c] + h10 * acc_l + h01 * V[i + 1, c] + h11 * acc_r
                z = (P[i, c] + 1j * W[i, c]) * e
                if with_q:
                    z = z + _forcing_point(qvl[i, c] + 1j * qrl[i, c],
                                           qvr[i, c] + 1j * qrr[i, c], d, tau[i], e)
                Ps[r, c] = z.real
    return ts, Rs, Vs, Ps
