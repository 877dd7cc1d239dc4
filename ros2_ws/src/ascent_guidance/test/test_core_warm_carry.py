"""The warm start's carry-over of the interval values to the new intervals
(warmstart._carry): interpolation in time between the old midpoints within each thrust
phase, exact for an exponential of one sign (logarithmic) and for a line through zero
(linear), held beyond the ends, never across phases. (That warm re-solves still converge to
the cold solution from the same state: test_core_warm_consistency.)"""
import numpy as np
import pytest

from ascent_guidance.core.segments import PH_BOTH, PH_LIMIT, PH_SSME
from ascent_guidance.core.warmstart import _carry, _map_intervals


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
    return _carry(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new, idx)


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
    got = _carry(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new,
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
    got = _carry(_mid(tn_old), kind_old, old, _mid(tn_new), kind_new,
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
    got = _carry(_mid(tn_old), kind_old, old, tm, kind_new, idx)
    assert np.array_equal(got[1:, 0], old[idx[1:], 0])
    assert list(idx[1:]) == [1, 2, 3]
