"""segments.node_times (the node move of the monitor tracking, outer._node_shift) against
the independent expectation: the node times of a Segments rebuilt by build_segments with the
new monitor for the same t_co, counts, D_a and A_bar, bit for bit, in every phase structure
(RL10s on; RL10s off; on the limit) and for a monitor that moves the nodes."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core.segments import PH_LIMIT, build_segments, node_times  # noqa: E402


def _monitor(t0, t1, n=60, seed=3):
    edges = np.linspace(t0, t1, n + 1)
    M = np.random.default_rng(seed).uniform(0.1, 5.0, n)
    return edges, M


@pytest.mark.parametrize("rl10_on, on_limit", [(True, False), (False, False), (False, True)])
def test_node_times_equal_rebuilt_segments(rl10_on, on_limit):
    veh, sc, nv = fx.units()
    _, _, m0 = veh.initial_state()
    m = m0 / sc.m if not on_limit else 0.5 * (m0 / sc.m + nv.m_f)
    t0 = 0.01
    t_co = t0 + 0.08 if rl10_on else None
    A_bar = np.linspace(0.0, 2e-3, 4)
    g1, g2 = _monitor(t0, t0 + 0.5), _monitor(t0, t0 + 0.5, seed=11)
    seg = build_segments(nv, t0, m, rl10_on, on_limit, t_co, None, 11, D_a=0.01, grid=g1)
    A_bar = A_bar[:seg.counts[-1]] if seg.counts[-1] <= 4 else np.zeros(seg.counts[-1])
    seg = build_segments(nv, t0, m, rl10_on, on_limit, t_co, seg.counts, 11, D_a=0.01,
                         A_bar=A_bar, grid=g1)
    ref = build_segments(nv, t0, m, rl10_on, on_limit, seg.t_co, seg.counts, 11, D_a=0.01,
                         A_bar=A_bar, grid=g2).t
    got = node_times(seg, g2)
    assert np.array_equal(got, ref)
    if any(p != PH_LIMIT for p in seg.phases):
        assert np.max(np.abs(got - seg.t)) > 0.0      # the new monitor does move nodes
    else:
        assert np.array_equal(got, seg.t)
    assert np.array_equal(node_times(seg, g1), seg.t)


@pytest.mark.parametrize("size", [0, 2, 9])
def test_a_bar_of_the_wrong_size_is_reported_not_read_past_its_end(size):
    """The limit arc's mass law (Eq. 40) takes one A_bar per interval: another size ends the
    phase structure (ok False, why naming A_bar) with finite nodes and masses, the arc
    computed as in vacuum (A_bar = 0), instead of reading memory past the array's end."""
    veh, sc, nv = fx.units()
    _, _, m0 = veh.initial_state()
    m = 0.5 * (m0 / sc.m + nv.m_f)
    ref = build_segments(nv, 0.01, m, False, True, None, None, 11)
    assert ref.ok and ref.counts == [11]
    seg = build_segments(nv, 0.01, m, False, True, None, None, 11, A_bar=np.full(size, 1e-3))
    assert not seg.ok and seg.why.startswith(f"A_bar: {size} values for the 11 intervals")
    assert np.array_equal(seg.t, ref.t) and np.array_equal(seg.m, ref.m)
    assert np.all(np.isfinite(seg.m_mid)) and np.array_equal(seg.m_mid, ref.m_mid)
