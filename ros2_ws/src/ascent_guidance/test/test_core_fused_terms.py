"""The fused collocation-term call (CollocationTerms.raw_terms without a wind model or J2:
one compiled call for the monitor's points, the nodal models, the interval terms, their
packed vector and the node-placement monitor) against the separate calls it replaces
(``terms.fused = False``): the very same numbers, the same monitor and the same errors."""
import os
import sys
import types

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core.atmospheric import (KEYS, CollocationTerms, apply_filtered,  # noqa: E402
                                              pack)
from ascent_guidance.core.grid import sample_monitor  # noqa: E402
from ascent_guidance.core.newton import _amax  # noqa: E402
from ascent_guidance.core.segments import build_segments, node_times  # noqa: E402
from ascent_guidance.core.terminal import Jump, lambda_m_nodes  # noqa: E402
from ascent_guidance.core.vacuum import propagate  # noqa: E402


def _pair(atmosphere=True):
    """Two CollocationTerms of the launch problem: the fused path and the separate calls."""
    veh, sc, nv = fx.units()
    out = []
    for fused in (True, False):
        t = CollocationTerms(veh, sc, nv, atmosphere, "inverse-square", "none", 1e-4, 8, 10,
                             0.3)
        assert t.fused                     # (the default model: no wind, no J2)
        t.fused = fused
        out.append(t)
    return out


def _launch(coll_form="six"):
    """(seg, traj, lam, coll, st) along the 12-node launch solution (atmosphere on)."""
    veh, sc, nv = fx.units()
    sol = fx.launch_solution(True, 12)
    d = sol._data
    st = types.SimpleNamespace()
    apply_filtered(st, d["filt"])
    seg = build_segments(nv, 0.0, sol.m[0] / sc.m, True, False, sol.t_co / sc.t, d["counts"],
                         11, D_a=st.D_a, A_bar=st.A_bar, grid=d["grid"])
    p_rl10 = _pair()[0].p_rl10
    jump = Jump(nv, seg.m[seg.k_co], d["lam_m_co"], p_rl10)
    three = (st.coll[0], st.coll[2], st.coll[4])
    tr = propagate(seg, sol.R[0] / sc.r, sol.V[0] / sc.v, sol.P0, -sol.Q0,
                   coll=three if coll_form == "three" else st.coll, jump=jump)
    # the terms the monitor's points are interpolated with ("none": without their forcing)
    coll = {"six": st.coll, "three": three, "none": None}[coll_form]
    lam = lambda_m_nodes(nv, seg, tr, D_lr=st.D_lr, D_f=st.D_f, PpV_f=st.PpV_f)
    return nv, seg, tr, lam, coll


def _same_raw(a, b):
    assert list(a) == list(b) == list(KEYS)
    for k in KEYS:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("coll_form", ["six", "three", "none"])
@pytest.mark.parametrize("prefetch", [True, False])
def test_fused_terms_are_those_of_the_separate_calls(coll_form, prefetch):
    fused, plain = _pair()
    nv, seg, tr, lam, coll = _launch(coll_form)
    rf = fused.raw_terms(seg, tr, lam, coll, prefetch_monitor=prefetch)
    rp = plain.raw_terms(seg, tr, lam, coll, prefetch_monitor=prefetch)
    _same_raw(rf, rp)
    assert np.array_equal(fused.packed(rf), pack(rp))
    assert np.array_equal(plain.packed(rp), pack(rp))     # (no packed vector kept: packs)
    assert (fused.monitor_kept(seg, tr, coll) is not None) == prefetch
    mf = sample_monitor(fused, nv, seg, tr, coll)
    mp = sample_monitor(plain, nv, seg, tr, coll)
    assert mf is not None and mp is not None
    for x, y in zip(mf, mp):
        assert np.array_equal(x, y)
    # the kept monitor belongs to exactly those objects
    assert fused.monitor_kept(seg, tr, None if coll is not None else ()) is None
    # the node move computed with it: that of the node placement for those segments
    if prefetch:
        assert fused.kept_shift(seg, mf) == _amax(node_times(seg, mp), seg.t)
        assert fused.kept_shift(seg, mp) is None            # another monitor object
    assert plain.kept_shift(seg, mp) is None


def test_fused_terms_without_atmosphere_and_on_the_limit_arc():
    # gravity-only terms (vacuum, inverse square) and a trajectory that is all limit arc
    fused, plain = _pair(atmosphere=False)
    nv, seg, tr, lam, coll = _launch()
    _same_raw(fused.raw_terms(seg, tr, lam, coll, prefetch_monitor=True),
              plain.raw_terms(seg, tr, lam, coll, prefetch_monitor=True))
    veh, sc, _ = fx.units()
    sol = fx.launch_solution(True, 12)
    k = int(np.searchsorted(sol.times, sol.t_a)) + 1          # a state on the limit arc
    seg2 = build_segments(nv, sol.times[k] / sc.t, sol.m[k] / sc.m, False, True, None, None,
                          11)
    assert all(p == 3 for p in seg2.phases)
    tr2 = propagate(seg2, sol.R[k] / sc.r, sol.V[k] / sc.v, sol.P[k], -sol.Q[k])
    lam2 = lambda_m_nodes(nv, seg2, tr2)
    fused, plain = _pair()
    rf = fused.raw_terms(seg2, tr2, lam2, None, prefetch_monitor=True)
    _same_raw(rf, plain.raw_terms(seg2, tr2, lam2, None, prefetch_monitor=True))
    assert fused.monitor_kept(seg2, tr2, None) is None        # no placed interval
    assert sample_monitor(fused, nv, seg2, tr2) is None


def _flight_layout(a):
    """A copy of ``a`` as the flight passes it: the real part of a complex array (strided),
    so that the tests run the compiled signature of the flight."""
    return (np.asarray(a, dtype=float) + 0j).real


def _errors(terms, seg, tr, lam, coll):
    try:
        terms.raw_terms(seg, tr, lam, coll, prefetch_monitor=True)
    except ValueError as exc:
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("what", ["below_floor", "nan_velocity", "zero_costate"])
def test_fused_terms_raise_the_errors_of_the_separate_calls(what):
    fused, plain = _pair()
    nv, seg, tr, lam, coll = _launch()
    tr = types.SimpleNamespace(**vars(tr))
    if what == "below_floor":
        tr.R = _flight_layout(tr.R)
        tr.R[4] *= 0.995                          # some 30 km below the surface
    elif what == "nan_velocity":
        tr.V = _flight_layout(tr.V)
        tr.V[2, 1] = np.nan
    else:
        tr.P = _flight_layout(tr.P)
        tr.P[3] = 0.0
    ef, ep = _errors(fused, seg, tr, lam, coll), _errors(plain, seg, tr, lam, coll)
    assert ef is not None and ef == ep
    assert {"below_floor": "altitude", "nan_velocity": "V:",
            "zero_costate": "body_axis"}[what] in ef[1]


def test_a_monitor_point_out_of_range_leaves_the_terms_and_drops_the_monitor():
    # a non-finite costate rate at one node spoils the monitor's points of its interval
    # only (the nodes are fine): the terms are those of the nodes, and the monitor meets
    # the error in its own call, as with the separate calls
    fused, plain = _pair()
    nv, seg, tr, lam, coll = _launch()
    tr = types.SimpleNamespace(**vars(tr))
    tr.W = _flight_layout(tr.W)
    tr.W[1, 0] = np.nan
    _same_raw(fused.raw_terms(seg, tr, lam, coll, prefetch_monitor=True),
              plain.raw_terms(seg, tr, lam, coll, prefetch_monitor=True))
    assert fused.monitor_kept(seg, tr, coll) is None
    for t in (fused, plain):
        with pytest.raises(ValueError, match="P: expected finite"):
            sample_monitor(t, nv, seg, tr, coll)
