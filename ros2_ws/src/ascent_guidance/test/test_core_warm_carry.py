"""The warm start's carry-over of the interval values to the new intervals
(warmstart._carry, remap_filtered): interpolation in time between the old midpoints (the
interval means) or nodes (the end values) within each thrust phase, exact for an exponential
of one sign (logarithmic) and for a line through zero (linear), held beyond the ends, never
across phases; the very same values on the very same intervals; the containing interval
without interpolation (inner-loop-only updates). (That warm re-solves still converge to the
cold solution from the same state: test_core_warm_consistency.)"""
import os
import sys
import types

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core.atmospheric import INTERVAL_KEYS, KEYS  # noqa: E402
from ascent_guidance.core.segments import PH_BOTH, PH_LIMIT, PH_SSME, build_segments  # noqa: E402
from ascent_guidance.core.warmstart import _carry, _map_intervals, remap_filtered  # noqa: E402


def _carry1(tm_old, kind_old, old, tm_new, kind_new, idx):
    """_carry with one row of times for every column."""
    return _carry(np.asarray(tm_old)[None], kind_old, old, np.asarray(tm_new)[None], kind_new,
                  idx, True, np.zeros(old.shape[1], dtype=np.int64))


def _case():
    # old: phase 1 on [0, 4] (4 intervals), phase 2 on [4, 10] (3 intervals)
    tn_old = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0])
    kind_old = np.array([PH_BOTH] * 4 + [PH_SSME] * 3)
    # new: t0 = 0.7, phase 1 up to 4.2 (3 intervals), phase 2 up to 10 (3 intervals)
    tn_new = np.array([0.7, 1.9, 3.0, 4.2, 6.1, 8.0, 10.0])
    kind_new = np.array([PH_BOTH] * 3 + [PH_SSME] * 3)
    return tn_old, kind_old, tn_new, kind_new


def _mid(tn):
    return 0.5 * (tn[:-1] + tn[1:])


def _carry_of(f, tn_old, kind_old, tn_new, kind_new):
    old = f(_mid(tn_old), kind_old)
    idx = _map_intervals(tn_old, kind_old, _mid(tn_new), kind_new)
    return _carry1(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new, idx)


def test_exponentials_of_one_sign_and_lines_are_carried_exactly():
    tn_old, kind_old, tn_new, kind_new = _case()

    def f(t, k):   # col 0: positive exponential; col 1: negative one; col 2: a line crossing 0
        return np.stack([3.0 * np.exp(-0.7 * t) * k, -2.0 * np.exp(0.3 * t),
                         0.5 * t - 1.0 - 2.5 * (k - 1)], axis=1)

    got = _carry_of(f, tn_old, kind_old, tn_new, kind_new)
    tm = _mid(tn_new)
    want = f(tm, kind_new)
    # inside the old midpoints of each phase: exact (to rounding)
    p1 = (kind_new == PH_BOTH) & (tm >= 0.5) & (tm <= 3.5)
    p2 = (kind_new == PH_SSME) & (tm >= 5.0) & (tm <= 9.0)
    inside = p1 | p2
    assert inside.sum() == 5
    np.testing.assert_allclose(got[inside], want[inside], rtol=1e-13, atol=1e-13)
    # beyond them: the end value of the phase (held), never the other phase's
    m_old = _mid(tn_old)
    old = f(m_old, kind_old)
    for i in np.nonzero(~inside)[0]:
        ks = np.nonzero(kind_old == kind_new[i])[0]
        end = ks[0] if tm[i] < m_old[ks[0]] else ks[-1]
        assert np.array_equal(got[i], old[end])


def test_a_phase_with_one_old_interval_and_a_new_phase():
    tn_old = np.array([0.0, 2.0, 5.0, 7.0])
    kind_old = np.array([PH_BOTH, PH_SSME, PH_SSME])
    tn_new = np.array([1.0, 1.5, 3.0, 6.0, 8.0])
    kind_new = np.array([PH_BOTH, PH_SSME, PH_SSME, PH_LIMIT])
    old = np.array([[4.0, -1.0], [1.0, 2.0], [3.0, 2.0]])
    got = _carry1(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new,
                 _map_intervals(tn_old, kind_old, _mid(tn_new), kind_new))
    assert np.array_equal(got[0], old[0])                  # the only interval of phase 1
    assert np.array_equal(got[3], [0.0, 0.0])              # no old interval of phase 3
    # phase 2: midpoints 3.5 and 6 of the old intervals; new midpoints 2.25 (held) and 4.5
    assert np.array_equal(got[1], old[1])
    w = (4.5 - 3.5) / (6.0 - 3.5)
    assert got[2, 0] == pytest.approx(np.exp((1 - w) * np.log(1.0) + w * np.log(3.0)), rel=1e-14)
    assert got[2, 1] == pytest.approx(2.0, rel=1e-14)


def test_a_component_that_changes_sign_is_interpolated_linearly():
    tn_old = np.array([0.0, 1.0, 2.0, 3.0])
    kind_old = np.array([PH_SSME] * 3)
    old = np.array([[-1.0], [0.0], [2.0]])
    tn_new = np.array([0.25, 1.25, 2.25, 3.0])
    kind_new = np.array([PH_SSME] * 3)
    got = _carry1(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new,
                 _map_intervals(tn_old, kind_old, _mid(tn_new), kind_new))
    # new midpoints 0.75, 1.75 (between 0 and 2), 2.625 (held)
    np.testing.assert_allclose(got[:, 0], [-0.75, 0.5, 2.0],
                               rtol=0, atol=1e-15)


def test_the_limit_arc_takes_the_interval_containing_the_midpoint():
    # (its intervals follow from the final mass and the lagged A_bar, not yet known to the
    # warm start: no interpolation there)
    tn_old = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    kind_old = np.array([PH_SSME, PH_LIMIT, PH_LIMIT, PH_LIMIT])
    old = np.array([[1.0], [2.0], [4.0], [8.0]])
    tn_new = np.array([0.5, 1.2, 2.4, 3.6, 4.1])
    kind_new = np.array([PH_SSME, PH_LIMIT, PH_LIMIT, PH_LIMIT])
    tm = _mid(tn_new)
    idx = _map_intervals(tn_old, kind_old, tm, kind_new)
    got = _carry1(_mid(tn_old), kind_old, old, tm, kind_new, idx)
    assert np.array_equal(got[1:, 0], old[idx[1:], 0])
    assert list(idx[1:]) == [1, 2, 3]


def _launch_filt():
    """(nv, sc, launch solution, its data, the segments rebuilt on its very intervals)."""
    veh, sc, nv = fx.units()
    sol = fx.launch_solution(True, 12)
    d = sol._data
    f = d["filt"]
    seg = build_segments(nv, 0.0, sol.m[0] / sc.m, True, False, sol.t_co / sc.t, d["counts"],
                         11, D_a=float(f["D_a"][0]), A_bar=f["A_bar"], grid=d["grid"])
    assert np.array_equal(seg.t, d["t_nodes"])
    return sol, d, seg


@pytest.mark.parametrize("interpolate", [True, False])
@pytest.mark.parametrize("linear", [True, False])
def test_the_same_intervals_carry_the_very_same_values(interpolate, linear):
    sol, d, seg = _launch_filt()
    new = remap_filtered(d["filt"], d["t_nodes"], d["kind"], seg, interpolate, linear=linear)
    assert list(new) == list(KEYS)
    for k in KEYS:
        old = np.asarray(d["filt"][k])
        assert new[k].shape == old.shape and new[k].flags.c_contiguous, k
        assert np.array_equal(new[k], old), k


def test_without_interpolation_the_interval_containing_the_midpoint():
    sol, d, seg0 = _launch_filt()
    veh, sc, nv = fx.units()
    k = 2                                              # a later state, other intervals
    seg = build_segments(nv, sol.times[k] / sc.t, sol.m[k] / sc.m, True, False,
                         sol.t_co / sc.t, None, 11)
    idx = _map_intervals(d["t_nodes"], d["kind"], seg.t_mid, seg.kind)
    new = remap_filtered(d["filt"], d["t_nodes"], d["kind"], seg, interpolate=False)
    for key in INTERVAL_KEYS:
        old = np.asarray(d["filt"][key])
        want = np.zeros((seg.tau.size,) + old.shape[1:])
        want[idx >= 0] = old[idx[idx >= 0]]
        assert np.array_equal(new[key], want), key
        assert new[key].flags.c_contiguous


def test_end_values_are_carried_at_the_nodes():
    # D_l / D_r (and linear terms) are values at an interval's ends: interpolated between
    # the old nodes, at the new nodes (exact for an exponential of time in each phase)
    tn_old = np.array([0.0, 1.0, 2.5, 4.0, 5.0, 7.0, 9.0])
    kind_old = np.array([PH_BOTH] * 3 + [PH_SSME] * 3)
    tn_new = np.array([0.4, 1.6, 2.8, 4.0, 5.5, 7.5, 9.0])
    kind_new = np.array([PH_BOTH] * 3 + [PH_SSME] * 3)
    n_old, n_new = tn_old.size - 1, tn_new.size - 1

    def D(t):
        return 5.0 * np.exp(-0.4 * t)

    filt = {k: np.zeros((n_old, 3)) for k in INTERVAL_KEYS[:6]}
    filt.update(D_l=D(tn_old[:-1]), D_r=D(tn_old[1:]), A_bar=np.zeros(0), D_a=np.zeros(1),
                D_f=np.zeros(1), PpV_f=np.zeros(1))
    seg = types.SimpleNamespace(t=tn_new, tau=np.diff(tn_new), kind=kind_new,
                                t_mid=tn_new[:-1] + 0.5 * np.diff(tn_new))
    new = remap_filtered(filt, tn_old, kind_old, seg)
    # the new left nodes inside the old left nodes of the same phase: exact; the others held
    for i in range(n_new):
        lefts = tn_old[:-1][kind_old == kind_new[i]]
        rights = tn_old[1:][kind_old == kind_new[i]]
        if lefts[0] <= tn_new[i] <= lefts[-1]:
            assert new["D_l"][i] == pytest.approx(D(tn_new[i]), rel=1e-13)
        if rights[0] <= tn_new[i + 1] <= rights[-1]:
            assert new["D_r"][i] == pytest.approx(D(tn_new[i + 1]), rel=1e-13)
