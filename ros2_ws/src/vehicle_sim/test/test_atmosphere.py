"""US76 atmosphere: published values, interpolant accuracy, analytic derivatives, extension."""
import math

import numpy as np
import pytest
from ambiance import Atmosphere as Ambiance

from vehicle_sim.atmosphere import (H_CEILING, AtmosphereError, us76, us76_reference,
                                    us76_scalar)

R0 = 6356766.0          # US76 effective Earth radius [m]
G0 = 9.80665
KR = 1.4 * 287.05287    # kappa R* / M0


def geometric(H):
    return R0 * H / (R0 - H)


# U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562 = NASA-TM-X-74335), Table I (geometric
# altitude Z, SI units), values as printed: T [K] to 3 decimals, p [Pa], rho [kg/m^3] and the
# speed of sound C_s [m/s] to 5 significant figures. Rows above 32 km: Z = 51 km (upper
# isothermal layer, H = 50.59 km), 60 and 70 km (the -2.8 K/km layer) and 80 km (the -2.0 K/km
# layer, H = 79.0 km), i.e. every layer the ascent flies through below the 86 km ceiling.
TABLE_I = [
    # Z [m], T, p, rho, a
    (0.0, 288.150, 1.01325e5, 1.2250e0, 340.29),
    (11000.0, 216.774, 2.2700e4, 3.6480e-1, 295.15),
    (20000.0, 216.650, 5.5293e3, 8.8910e-2, 295.07),
    (32000.0, 228.490, 8.8906e2, 1.3555e-2, 303.02),
    (51000.0, 270.650, 7.0458e1, 9.0690e-4, 329.80),
    (60000.0, 247.021, 2.1958e1, 3.0968e-4, 315.07),
    (70000.0, 219.585, 5.2209e0, 8.2829e-5, 297.06),
    (80000.0, 198.639, 1.0525e0, 1.8458e-5, 282.54),
]
# US76 defining layer bases (geopotential H_b [m], T_b [K], p_b [Pa]), Table 4 of the standard.
LAYER_BASES = [
    (0.0, 288.15, 101325.0),
    (11000.0, 216.65, 22632.06),
    (20000.0, 216.65, 5474.889),
    (32000.0, 228.65, 868.0187),
    (47000.0, 270.65, 110.9063),
    (51000.0, 270.65, 66.93887),
    (71000.0, 214.65, 3.956420),
]


@pytest.mark.parametrize("z,T,p,rho,a", TABLE_I)
def test_table_I_values(z, T, p, rho, a):
    # tolerance = the table's printed precision (half a unit in the last digit: 5e-4 K,
    # 0.005 m/s; 5 significant figures for p and rho)
    atm = us76(z)
    assert atm.p == pytest.approx(p, rel=0.5e-4)
    assert atm.a**2 / KR == pytest.approx(T, abs=0.5e-3)
    assert atm.rho == pytest.approx(rho, rel=0.5e-4)
    assert atm.a == pytest.approx(a, abs=0.005)
    # the scalar fast path (the RK4 right-hand side) gives the same table values
    rho_s, p_s, a_s = us76_scalar(z)[:3]
    assert (rho_s, p_s, a_s) == pytest.approx((atm.rho, atm.p, atm.a), rel=1e-13)


@pytest.mark.parametrize("H,T,p", LAYER_BASES)
def test_layer_base_values(H, T, p):
    # ambiance rounds the base pressures to 6 digits: agreement to 1e-5 is the table precision
    atm = us76(geometric(H))
    assert atm.p == pytest.approx(p, rel=1e-5)
    assert atm.a == pytest.approx(math.sqrt(KR * T), rel=1e-9)


def _away_from_boundaries(h):
    zb = np.array([geometric(H) for H, _, _ in LAYER_BASES])
    return h[np.min(np.abs(h[:, None] - zb[None, :]), axis=1) > 1.0]


def test_interpolant_matches_ambiance():
    h = np.random.default_rng(1).uniform(-5000.0, H_CEILING, 5000)
    got, ref = us76(h), us76_reference(h)
    for name in ("rho", "p", "a"):
        rel = np.abs(getattr(got, name) / getattr(ref, name) - 1.0)
        assert rel.max() < 1e-8, name
    for name in ("drho_dh", "dp_dh", "da_dh"):
        x, y = getattr(got, name), getattr(ref, name)
        scale = np.abs(y) + (1e-12 if name != "da_dh" else 1e-6)
        assert np.max(np.abs(x - y) / scale) < 1e-6, name


def test_derivatives_against_finite_differences_of_ambiance():
    h = _away_from_boundaries(np.random.default_rng(2).uniform(-4000.0, 80000.0, 300))
    d = 0.5
    hi, lo = Ambiance(h + d), Ambiance(h - d)
    got = us76(h)
    fd_p = (hi.pressure - lo.pressure) / (2 * d)
    fd_rho = (hi.density - lo.density) / (2 * d)
    fd_a = (hi.speed_of_sound - lo.speed_of_sound) / (2 * d)
    np.testing.assert_allclose(got.dp_dh, fd_p, rtol=1e-6)
    np.testing.assert_allclose(got.drho_dh, fd_rho, rtol=1e-6)
    np.testing.assert_allclose(got.da_dh, fd_a, rtol=1e-5, atol=1e-10)


def test_derivatives_are_those_of_the_interpolant():
    h = _away_from_boundaries(np.random.default_rng(3).uniform(-4000.0, 120000.0, 300))
    h = h[np.abs(h - H_CEILING) > 1.0]
    d = 1e-2
    hi, lo, got = us76(h + d), us76(h - d), us76(h)
    for v, dv in (("p", "dp_dh"), ("rho", "drho_dh"), ("a", "da_dh")):
        fd = (getattr(hi, v) - getattr(lo, v)) / (2 * d)
        np.testing.assert_allclose(getattr(got, dv), fd, rtol=1e-6, atol=1e-11)


def test_hydrostatic_equilibrium():
    h = np.linspace(-4000.0, 80000.0, 200)
    atm = us76(h)
    g = G0 * (R0 / (R0 + h)) ** 2
    np.testing.assert_allclose(atm.dp_dh, -atm.rho * g, rtol=1e-8)


def test_extension_above_ceiling():
    top = Ambiance(H_CEILING)
    hs = 287.05287 * top.temperature[0] / top.grav_accel[0]
    below, at = us76(H_CEILING - 1e-6), us76(H_CEILING + 1e-6)
    assert at.p == pytest.approx(below.p, rel=1e-9)
    assert at.rho == pytest.approx(below.rho, rel=1e-9)
    assert at.a == pytest.approx(below.a, rel=1e-9)
    assert at.dp_dh == pytest.approx(below.dp_dh, rel=1e-6)   # hydrostatic on both sides
    up = us76(H_CEILING + 10000.0)
    assert up.p == pytest.approx(top.pressure[0] * math.exp(-10000.0 / hs), rel=1e-12)
    assert up.rho == pytest.approx(top.density[0] * math.exp(-10000.0 / hs), rel=1e-12)
    assert up.a == top.speed_of_sound[0] and up.da_dh == 0.0
    far = us76(np.array([2e5, 1e6, 1e8]))
    assert np.all(np.isfinite(far.p)) and np.all(far.p >= 0.0) and far.p[0] < 1e-3


def test_below_floor_and_nan_raise_one_line():
    for bad in (-5005.0, float("nan"), np.array([0.0, -6000.0]), np.array([np.nan])):
        with pytest.raises(AtmosphereError) as exc:
            us76(bad)
        assert "altitude" in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(AtmosphereError):
        us76_scalar(-1e4)


def test_vectorised_matches_scalar_and_keeps_shape():
    h = np.linspace(-1000.0, 100000.0, 24).reshape(4, 6)
    atm = us76(h)
    assert atm.p.shape == (4, 6)
    for i in np.ndindex(h.shape):
        s = us76_scalar(float(h[i]))
        for k in range(6):
            assert atm[k][i] == pytest.approx(s[k], rel=1e-13, abs=1e-300)
    assert isinstance(us76(1000.0).p, float)


def test_point_evaluation_is_nan_below_the_floor_and_for_nan():
    """The compiled point evaluation (called by kernels after their own validation) gives no
    made-up atmosphere below the floor: NaNs, as for a NaN altitude."""
    import math
    from vehicle_sim.atmosphere import TABLE, us76_point
    for h in (-5004.5, -6000.0, -1e9, math.nan):
        assert all(math.isnan(v) for v in us76_point(h, *TABLE))
    assert us76_point(-5004.0, *TABLE) == us76_scalar(-5004.0)
