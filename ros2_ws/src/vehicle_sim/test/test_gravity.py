"""Gravity: inverse-square, J2 against the gradient of the J2 potential, linear, none."""
import dataclasses
import math

import numpy as np
import pytest

from vehicle_sim.gravity import (GravityError, acceleration, central_point, make_scalar,
                                 spin_axis)
from vehicle_sim.vehicle import load_vehicle

VEH = load_vehicle()
PTS = np.array([[VEH.r_e, 0.0, 0.0], [VEH.r_e + 5e4, 1e5, -3e5], [-3e6, 4e6, 5e6]])


def test_inverse_square_magnitude_and_direction():
    g = acceleration(PTS, VEH)
    r = np.linalg.norm(PTS, axis=1)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), VEH.mu / r**2, rtol=1e-14)
    np.testing.assert_allclose(g / np.linalg.norm(g, axis=1)[:, None], -PTS / r[:, None],
                               atol=1e-15)
    assert acceleration(PTS[0], VEH)[0] == pytest.approx(-VEH.mu / VEH.r_e**2, rel=1e-15)


def _j2_potential(R, J2):
    k = spin_axis(VEH)
    r = np.linalg.norm(R)
    s = R @ k / r
    return -VEH.mu / r * (1.0 - J2 * (VEH.r_e / r) ** 2 * 0.5 * (3 * s * s - 1.0))


def test_j2_is_gradient_of_potential():
    J2 = 1.08263e-3
    for R in PTS:
        g = acceleration(R, VEH, j2=J2)
        d = 1.0
        grad = np.array([(_j2_potential(R + d * e, J2) - _j2_potential(R - d * e, J2)) / (2 * d)
                         for e in np.eye(3)])
        np.testing.assert_allclose(g, -grad, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("model,j2", [("inverse-square", None), ("inverse-square", 1.08e-3),
                                      ("linear", None), ("none", None)])
def test_scalar_matches_vectorised(model, j2):
    f = make_scalar(VEH, model, j2)
    for R in PTS:
        np.testing.assert_allclose(f(*map(float, R)), acceleration(R, VEH, model, j2),
                                   rtol=1e-14, atol=1e-300)


def test_compiled_central_point_is_the_vectorised_model_bit_for_bit():
    """gravity.central_point (the guidance's nodal kernels) = acceleration without J2."""
    g = acceleration(PTS, dataclasses.replace(VEH, j2=0.0))
    for R, gv in zip(PTS, g):
        assert central_point(*map(float, R), VEH.mu) == tuple(gv)


def test_linear_and_none():
    w2 = VEH.mu / VEH.r_e**3
    np.testing.assert_allclose(acceleration(PTS, VEH, "linear"), -w2 * PTS, rtol=1e-15)
    # the linear model equals inverse-square on the sphere r = r_e (Eq. 2)
    assert acceleration(PTS[0], VEH, "linear") == pytest.approx(acceleration(PTS[0], VEH))
    assert not acceleration(PTS, VEH, "none").any()


def test_bad_inputs():
    with pytest.raises(GravityError, match="unknown model 'j4'"):
        acceleration(PTS, VEH, "j4")
    with pytest.raises(GravityError, match="R: expected"):
        acceleration([1.0, 2.0], VEH)
    with pytest.raises(GravityError, match="centre"):
        acceleration([0.0, 0.0, 0.0], VEH)
    assert math.isclose(np.linalg.norm(spin_axis(VEH)), 1.0)
