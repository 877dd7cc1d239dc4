"""fsw.attitude.rotate_shortest_arc against its geometric definition: b0 goes onto b1, the
rotation axis b0 x b1 stays, lengths and angles are kept; from the x axis it is the rotation
of shortest_arc_quaternion (an independent construction)."""
import numpy as np
import pytest

from ascent_guidance.fsw.attitude import rotate_shortest_arc, shortest_arc_quaternion


def _matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("seed", range(5))
def test_rotation_properties(seed):
    rng = np.random.default_rng(seed)
    b0, b1, v = rng.normal(size=(3, 3))
    u0, u1 = b0 / np.linalg.norm(b0), b1 / np.linalg.norm(b1)
    np.testing.assert_allclose(rotate_shortest_arc(u0, b0, b1), u1, atol=1e-15)
    k = np.cross(u0, u1)
    np.testing.assert_allclose(rotate_shortest_arc(k, b0, b1), k, atol=1e-15)
    w = rotate_shortest_arc(v, b0, b1)
    assert np.linalg.norm(w) == pytest.approx(np.linalg.norm(v), rel=1e-14)
    assert w @ u1 == pytest.approx(v @ u0, rel=1e-12, abs=1e-15)


def test_parallel_axes_leave_the_vector():
    v = np.array([0.3, -2.0, 1.5])
    assert rotate_shortest_arc(v, [1.0, 2.0, 3.0], [2.0, 4.0, 6.0]) is v


def test_equals_the_rotation_from_the_quaternions_of_a_body_axis_in_the_x_z_plane():
    # from the x axis the shortest arc is shortest_arc_quaternion's own rotation
    b1 = np.array([np.cos(0.4), 0.0, np.sin(0.4)])
    v = np.array([0.2, 1.0, -0.7])
    R = _matrix(shortest_arc_quaternion(b1))
    np.testing.assert_allclose(rotate_shortest_arc(v, [1.0, 0.0, 0.0], b1), R @ v, atol=1e-15)
