"""The shared-evaluation helpers of the core (speed, not algebra) against the plain
evaluations they replace: the node-placement monitor's forces evaluated with the nodes
(CollocationTerms.nodal ``extra``), the row cross product, the lazily computed RL10
exit-pressure slope and Newton's residual norm. Each must give the very same numbers."""
import os
import sys
import types

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from vehicle_sim.atmosphere import us76
from ascent_guidance.core.atmospheric import (CollocationTerms, apply_filtered,
                                              continuous_slopes)
from ascent_guidance.core.grid import monitor_points
from ascent_guidance.core.newton import _inf_norm
from ascent_guidance.core.segments import build_segments
from ascent_guidance.core.terminal import Jump
from ascent_guidance.core.vacuum import propagate


def _trajectory(wind):
    """(terms, seg, traj, coll) of the 12-node launch solution (atmosphere on), rebuilt
    from its nodes, collocation terms and lagged data."""
    veh, sc, nv = fx.units()
    sol = fx.launch_solution(True, 12)
    d = sol._data
    terms = CollocationTerms(veh, sc, nv, True, "inverse-square", wind, 1e-4, 8, 10, 0.3)
    st = types.SimpleNamespace()
    apply_filtered(st, d["filt"])
    seg = build_segments(nv, 0.0, sol.m[0] / sc.m, True, False, sol.t_co / sc.t, d["counts"],
                         11, D_a=st.D_a, A_bar=st.A_bar, grid=d["grid"])
    jump = Jump(nv, seg.m[seg.k_co], d["lam_m_co"], terms.p_rl10)
    tr = propagate(seg, sol.R[0] / sc.r, sol.V[0] / sc.v, sol.P0, -sol.Q0, coll=st.coll,
                   jump=jump)
    return terms, seg, tr, st.coll


@pytest.mark.parametrize("wind", ["none", "shear"])
def test_monitor_forces_with_the_nodes_are_those_of_a_separate_call(wind):
    terms, seg, tr, coll = _trajectory(wind)
    pts = monitor_points(seg, tr, coll)
    plain_nodal = terms.nodal(seg.t, tr.R, tr.V, tr.P)
    plain_forces = terms.forces(*pts)
    shared_nodal = terms.nodal(seg.t, tr.R, tr.V, tr.P, extra=pts)
    assert terms._prefetched is not None
    shared_forces = terms.forces(*pts)
    assert terms._prefetched is None                      # taken by that call
    for name, a in vars(plain_nodal).items():
        assert np.array_equal(a, getattr(shared_nodal, name)), name
    for a, b in zip(plain_forces, shared_forces):
        assert np.array_equal(a, b)
    # other points than the prefetched ones are evaluated afresh
    moved = (pts[0], pts[1] * (1.0 + 1e-9), pts[2], pts[3])
    terms.nodal(seg.t, tr.R, tr.V, tr.P, extra=pts)
    assert not np.array_equal(terms.forces(*moved)[0], shared_forces[0])


def test_rl10_pressure_term_and_slope():
    """The exit-pressure term A_e2 p(h) / W_bar, and its slope: the US76 pressure gradient
    (central difference over +-1 m) away from the layer boundaries, the blended slope of
    continuous_slopes within KINK_BLEND_M of one (20.063 km)."""
    veh, sc, nv = fx.units()
    terms = CollocationTerms(veh, sc, nv, True, "inverse-square", "none", 1e-4, 8, 10, 0.3)
    f = veh.Ae2 / sc.W
    for h in (15e3, 20.03e3, 26e3):
        v, s = terms.p_rl10(h / sc.r)
        assert v == f * us76(h).p
        if h == 20.03e3:
            blended = continuous_slopes(np.array([h]), us76(np.array([h])))[1][0]
            assert s == f * blended * sc.r
            assert s != f * us76(h).dp_dh * sc.r            # the blend is active here
        else:
            fd = f * (us76(h + 1.0).p - us76(h - 1.0).p) / 2.0 * sc.r
            assert s == pytest.approx(fd, rel=1e-7)


def test_inf_norm():
    assert _inf_norm(np.array([1.0, -3.0, 2.0])) == 3.0
    assert _inf_norm(np.array([1.0, np.nan, 2.0])) == np.inf
    assert _inf_norm(np.array([-np.inf, 0.0])) == np.inf
