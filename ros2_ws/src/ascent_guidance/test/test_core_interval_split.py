"""segments._allocate / interval_counts: the interval split over the thrust phases is the
largest-remainder apportionment of the node count by phase duration (each phase >= 1),
checked against an independent apportionment written here; non-finite durations are an
error, not a split."""
import itertools
import math

import numpy as np
import pytest

from ascent_guidance.core.segments import _allocate


def _reference(n, durations):
    # Hamilton's method with a floor of one interval per phase: quotas n d / sum(d), floors,
    # then (largest quota above its floor first) the remaining intervals; a sum over n
    # (floors raised to 1) is taken back from the largest counts
    k = len(durations)
    total = math.fsum(durations)
    quota = [n / k] * k if total <= 0 else [n * d / total for d in durations]
    counts = [max(1, math.floor(q)) for q in quota]
    while sum(counts) > n:
        counts[counts.index(max(counts))] -= 1
    order = sorted(range(k), key=lambda j: (-(quota[j] - counts[j]), j))
    for j in itertools.islice(itertools.cycle(order), max(0, n - sum(counts))):
        counts[j] += 1
    return counts


@pytest.mark.parametrize("seed", range(5))
def test_the_split_is_the_largest_remainder_apportionment(seed):
    rng = np.random.default_rng(seed)
    for _ in range(400):
        k = int(rng.integers(1, 4))
        n = int(rng.integers(k, 60))
        d = rng.uniform(0.0, 1.0, k) * 10.0 ** rng.uniform(-2, 2, k)
        got = _allocate(n, d).tolist()
        assert sum(got) == n and min(got) >= 1
        assert got == _reference(n, list(d)), (n, d)


def test_equal_durations_and_a_zero_total():
    assert _allocate(11, np.array([1.0, 1.0, 1.0])).tolist() == [4, 4, 3]
    assert _allocate(11, np.zeros(3)).tolist() == [4, 4, 3]


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_duration_is_an_error(bad):
    with pytest.raises(ValueError, match="not finite"):
        _allocate(11, np.array([1.0, bad, 2.0]))
