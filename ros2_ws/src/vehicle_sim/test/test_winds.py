"""Wind profiles: values, horizontality, direction in the inertial frame, validation."""
import math

import numpy as np
import pytest

from vehicle_sim.vehicle import load_vehicle
from vehicle_sim.winds import (H_JET, V_JET, W_JET, _KSC_KM, _KSC_MS, WindError, make_wind)

VEH = load_vehicle()


def _R(h, lon=0.0, lat_off=0.0):
    """Point at altitude h, rotated about the spin axis by lon (as the Earth turns)."""
    k = np.array([math.sin(VEH.latitude), 0.0, math.cos(VEH.latitude)])
    R = np.array([VEH.r_e + h, 0.0, 0.0])
    c, s = math.cos(lon), math.sin(lon)
    return c * R + s * np.cross(k, R) + (1 - c) * (k @ R) * k


def test_none_is_zero():
    w = make_wind("none")
    assert not w.velocity(_R(10000.0), 5.0).any()


def test_ksc_profile_knots_and_westerly_at_site():
    w = make_wind("ksc", vehicle=VEH)
    for km, ms in zip(_KSC_KM, _KSC_MS):
        assert w.speed(km * 1000.0) == pytest.approx(ms, abs=1e-12)
    V = w.velocity(_R(12000.0), 0.0)        # at the launch site: x up, y east, z north
    np.testing.assert_allclose(V, [0.0, 26.0, 0.0], atol=1e-12)


def test_shear_profile_and_gradient():
    w = make_wind("shear", vehicle=VEH)
    assert w.speed(H_JET) == pytest.approx(V_JET)
    h = np.array([5000.0, 10500.0, 13000.0, 20000.0])
    np.testing.assert_allclose(w.speed(h), V_JET * np.exp(-((h - H_JET) / W_JET) ** 2),
                               rtol=1e-14)
    d = 1e-3
    np.testing.assert_allclose(w.dspeed_dh(h), (w.speed(h + d) - w.speed(h - d)) / (2 * d),
                               rtol=1e-6, atol=1e-12)
    # peak shear about 29 m/s per km
    hh = np.linspace(0, 25000, 2501)
    assert 25e-3 < np.abs(w.dspeed_dh(hh)).max() < 35e-3


def test_ksc_gradient_matches_fd():
    w = make_wind("ksc", vehicle=VEH)
    h = np.array([500.0, 3000.0, 11000.0, 15000.0, 33000.0])
    d = 1e-3
    np.testing.assert_allclose(w.dspeed_dh(h), (w.speed(h + d) - w.speed(h - d)) / (2 * d),
                               rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("lon", [0.0, 0.3, 2.0])
@pytest.mark.parametrize("direction", [270.0, 0.0, 45.0])
def test_horizontal_and_direction_anywhere(lon, direction):
    w = make_wind("shear", direction_deg=direction, vehicle=VEH)
    R = _R(12000.0, lon)
    V = w.velocity(R, 100.0)
    k = np.array([math.sin(VEH.latitude), 0.0, math.cos(VEH.latitude)])
    up = R / np.linalg.norm(R)
    east = np.cross(k, up)
    east /= np.linalg.norm(east)
    north = np.cross(up, east)
    assert abs(V @ up) < 1e-9
    assert np.linalg.norm(V) == pytest.approx(V_JET, rel=1e-12)
    d = math.radians(direction)        # blowing FROM direction: toward = -(sin d, cos d)
    assert V @ east == pytest.approx(-V_JET * math.sin(d), abs=1e-9)
    assert V @ north == pytest.approx(-V_JET * math.cos(d), abs=1e-9)


def test_scale_and_vectorised():
    w1, w2 = make_wind("ksc", vehicle=VEH), make_wind("ksc", 2.5, vehicle=VEH)
    Rs = np.array([_R(h, 0.1) for h in (0.0, 5000.0, 12000.0, 70000.0)])
    np.testing.assert_allclose(w2.velocity(Rs), 2.5 * w1.velocity(Rs), rtol=1e-14)
    np.testing.assert_array_equal(w1.velocity(Rs)[2], w1.velocity(Rs[2]))


@pytest.mark.parametrize("kwargs,needle", [
    (dict(kind="jet"), "unknown kind 'jet'"),
    (dict(kind="ksc", scale=-1.0), "wind scale"),
    (dict(kind="ksc", scale=True), "wind scale"),
    (dict(kind="ksc", direction_deg=400.0), "direction_deg"),
])
def test_bad_parameters(kwargs, needle):
    with pytest.raises(WindError) as exc:
        make_wind(**kwargs)
    assert needle in str(exc.value)


def test_ksc_profile_is_the_scipy_pchip_with_its_slope():
    """speed_point (compiled Horner on the PCHIP rows) against scipy's own evaluation."""
    from scipy.interpolate import PchipInterpolator
    pc = PchipInterpolator(np.array(_KSC_KM) * 1000.0, np.array(_KSC_MS))
    w = make_wind("ksc", 1.7, vehicle=VEH)
    h = np.linspace(1.0, 49999.0, 997)
    np.testing.assert_allclose(w.speed(h), 1.7 * pc(h), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(w.dspeed_dh(h), 1.7 * pc.derivative()(h), rtol=1e-12, atol=1e-15)
    assert w.speed_scalar(-100.0) == w.speed_scalar(0.0)           # held below the profile
    assert w.speed_scalar(6e4) == (0.0, 0.0)                      # and above (0 m/s at 50 km)


@pytest.mark.parametrize("kind", ["ksc", "shear"])
def test_position_jacobian(kind):
    """WindModel.jacobian: along 1_R the wind changes by d speed / dh only (the local east
    and north do not turn), and all of it as a Richardson extrapolation of wider differences
    (1 m central differences: truncation ~ (1 m / 2.5 km)^2 u^2 of the jet, < 1e-5)."""
    w = make_wind(kind, direction_deg=250.0, vehicle=VEH)
    Rs = np.array([_R(h, lon) for h, lon in ((3000.0, 0.0), (11000.0, 0.4), (14500.0, 2.0))])
    J = w.jacobian(Rs)
    for R, Ji in zip(Rs, J):
        up = R / np.linalg.norm(R)
        h = np.linalg.norm(R) - VEH.r_e
        s, ds = w.speed_scalar(h)
        np.testing.assert_allclose(Ji @ up, ds * w.velocity(R) / s, rtol=1e-5,
                                   atol=1e-9 * abs(ds))
        def cd(d):
            return np.column_stack([(w.velocity(R + d * e) - w.velocity(R - d * e)) / (2 * d)
                                    for e in np.eye(3)])
        ref = (4.0 * cd(4.0) - cd(8.0)) / 3.0          # Richardson: O(d^4)
        np.testing.assert_allclose(Ji, ref, rtol=0.0, atol=1e-5 * abs(ds) + 1e-11)
    assert not make_wind("none", vehicle=VEH).jacobian(Rs).any()
    with pytest.raises(WindError, match="R: expected finite"):
        w.jacobian(np.array([[np.nan, 0.0, 0.0]]))


def test_nan_altitude_and_bad_jacobian_step():
    """A NaN altitude gives NaN (no table row is read); the Jacobian's step is checked."""
    for kind in ("ksc", "shear"):
        s, ds = make_wind(kind, vehicle=VEH).speed_scalar(float("nan"))
        assert math.isnan(s) and math.isnan(ds)
    w = make_wind("ksc", vehicle=VEH)
    for h in (0.0, -1.0, float("nan"), True):
        with pytest.raises(WindError, match=r"h: .* out of range \(0, 1e6\) m"):
            w.jacobian(_R(1000.0)[None, :], h=h)
