"""outer_step._anderson_step (the outer loop's Anderson step on its buffers): the Gram matrix
carried between calls (only its new row formed, the differences in a ring) gives the
iterates of a Gram matrix formed afresh every call, bit for bit, through the memory's
trimming at its depth, and those of the step written plainly here (rows shifted, the Gram
matrix and the least squares formed anew with numpy); and the iteration reaches the fixed
point of a linear map, which a linear solve gives independently."""
import numpy as np
import pytest

from ascent_guidance.core.outer_step import _anderson_mem, _anderson_step, new_memory


def _map(d=12, seed=4):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(d, d))
    M *= 0.9 / np.max(np.abs(np.linalg.eigvals(M)))      # contraction, oscillating modes
    c = rng.normal(size=d)
    return M, c


@pytest.mark.parametrize("depth", [1, 3, 10])
def test_carried_gram_matrix_gives_the_same_iterates_and_the_fixed_point(depth):
    M, c = _map()
    d = c.size
    beta = np.full(d, 0.6)
    w = np.linspace(0.5, 2.0, d)
    mem = new_memory(depth)
    fresh = (np.empty((1, d)), np.empty((1, d)), np.empty((depth, d)), np.empty((depth, d)),
             np.empty((depth, d)), np.empty((depth, depth)), np.zeros(3, dtype=np.int64))
    y1 = y2 = np.zeros(d)
    for k in range(200):
        y1, mem = _anderson_step(mem, y1, M @ y1 + c, beta, w, depth)       # carried
        y2 = _anderson_mem(*fresh, y2, M @ y2 + c, beta, w, False, depth)    # formed afresh
        assert np.array_equal(y1, y2), k
        assert mem[6][0] <= depth + 1
    y_star = np.linalg.solve(np.eye(d) - M, c)
    assert np.max(np.abs(y1 - y_star)) < 1e-8 * np.max(np.abs(y_star))


def _plain(hist, y, g, beta, w, depth):
    """The Anderson step from the iterates and residuals kept in ``hist`` (oldest first),
    numpy only: the same least squares through the regularised Gram matrix."""
    f = g - y
    hist.append((y.copy(), f.copy()))
    del hist[:-(depth + 1)]
    if len(hist) < 2:
        return y + beta * f
    dY = np.array([b[0] - a[0] for a, b in zip(hist, hist[1:])])
    dF = np.array([b[1] - a[1] for a, b in zip(hist, hist[1:])])
    A = dF * w
    G = A @ A.T
    G += 1e-14 * max(np.trace(G), 1e-300) * np.eye(len(G))
    gam = np.linalg.solve(G, A @ (w * f))
    return y + beta * f - (dY + beta * dF).T @ gam


@pytest.mark.parametrize("depth", [2, 10])
def test_the_step_is_the_plain_least_squares_step(depth):
    # both fed the same iterates: the ring and the carried Gram matrix against the step
    # written plainly (BLAS sums in another order: equal to rounding)
    M, c = _map(d=30, seed=7)
    beta = np.full(c.size, 0.4)
    w = np.linspace(0.5, 2.0, c.size)
    mem, hist = new_memory(depth), []
    y = np.zeros(c.size)
    for k in range(40):
        g = M @ y + c
        y_ring, mem = _anderson_step(mem, y, g, beta, w, depth)
        y_plain = _plain(hist, y, g, beta, w, depth)
        assert np.allclose(y_ring, y_plain, rtol=1e-8, atol=1e-10 * np.max(np.abs(y_plain))), k
        y = y_ring


def test_a_vector_of_another_size_starts_the_memory_afresh():
    M, c = _map()
    beta, w = np.ones(c.size), np.ones(c.size)
    mem = new_memory(5)
    y = np.zeros(c.size)
    for _ in range(3):
        y, mem = _anderson_step(mem, y, M @ y + c, beta, w, 5)
    assert mem[6][0] == 3
    z, mem = _anderson_step(mem, np.zeros(4), np.ones(4), np.ones(4), np.ones(4), 5)
    assert np.array_equal(z, np.ones(4))                       # the relaxed step
    assert mem[2].shape == (5, 4) and mem[6][0] == 1


def test_a_failed_step_empties_the_memory():
    # a non-finite residual makes the least squares fail: the relaxed step is returned and
    # the memory is emptied (as the outer loop's reset does), so the next call starts afresh
    M, c = _map()
    beta, w = np.full(c.size, 0.6), np.ones(c.size)
    mem = new_memory(5)
    y = np.zeros(c.size)
    for _ in range(3):
        y, mem = _anderson_step(mem, y, M @ y + c, beta, w, 5)
    assert mem[6][0] == 3
    g = M @ y + c
    g[2] = np.inf
    z, mem = _anderson_step(mem, y, g, beta, w, 5)
    assert mem[6][0] == 0 and mem[6][1] == 0
    assert np.array_equal(z, y + beta * (g - y))
    y2, mem = _anderson_step(mem, y, M @ y + c, beta, w, 5)
    assert np.array_equal(y2, y + beta * (M @ y + c - y)) and mem[6][0] == 1
