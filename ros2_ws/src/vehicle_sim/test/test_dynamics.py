"""Right-hand side of Eqs. 1, 3, 45: thrust, throttle, mass flow, aero force assembly."""
import math

import numpy as np
import pytest

from vehicle_sim.atmosphere import us76
from vehicle_sim.cases import case
from vehicle_sim.dynamics import Dynamics, DynamicsError, DynamicsOptions, aero_forces
from vehicle_sim.gravity import acceleration
from vehicle_sim.vehicle import G0, load_vehicle
from vehicle_sim.winds import make_wind

VEH = load_vehicle()


def _state(h=10000.0, v_rel=(0.0, 500.0, 0.0), m=90000.0):
    R = np.array([VEH.r_e + h, 0.0, 0.0])
    V = np.cross(VEH.omega_vec, R) + np.array(v_rel)
    return R, V, m


def _rhs(dyn, R, V, m, b, rl10=True, limited=False, t=0.0):
    d, aux = dyn.rhs(t, tuple(R) + tuple(V) + (m,), tuple(b), rl10, limited)
    return np.array(d), aux


def test_options_validation():
    for kw, needle in ((dict(gravity="flat"), "options.gravity"), (dict(aero=1), "options.aero"),
                       (dict(j2=0.5), "options.j2"), (dict(pressure="yes"), "options.pressure")):
        with pytest.raises(DynamicsError) as exc:
            DynamicsOptions(**kw)
        assert needle in str(exc.value)


def test_thrust_pressure_and_mass_flow_at_sea_level():
    dyn = Dynamics(VEH, case(1), options=DynamicsOptions(aero=False))
    R, V, m = _state(h=0.0, v_rel=(0, 0, 0), m=VEH.m0)
    b = R / np.linalg.norm(R)
    d, aux = _rhs(dyn, R, V, m, b)
    p0 = 101325.0
    assert aux.ssme_thrust == pytest.approx(VEH.T1 - VEH.Ae1 * p0, rel=1e-9)
    assert aux.rl10_thrust == pytest.approx(VEH.T2 - VEH.Ae2 * p0, rel=1e-9)
    assert d[6] == pytest.approx(-VEH.T1 / (G0 * VEH.isp1) - VEH.T2 / (G0 * VEH.isp2), rel=1e-14)
    acc = acceleration(R, VEH) + (aux.ssme_thrust + aux.rl10_thrust) / m * b
    np.testing.assert_allclose(d[3:6], acc, rtol=1e-13)
    np.testing.assert_array_equal(d[0:3], V)
    # RL10 off: no RL10 thrust, no RL10 mass flow
    d2, aux2 = _rhs(dyn, R, V, m, b, rl10=False)
    assert aux2.rl10_thrust == 0.0 and d2[6] == pytest.approx(-VEH.T1 / VEH.c1, rel=1e-14)


@pytest.mark.parametrize("mfs", [True, False])
def test_thrust_factor(mfs):
    dyn = Dynamics(VEH, case(4, mass_flow_scales=mfs),
                   options=DynamicsOptions(aero=False, pressure=False))
    R, V, m = _state()
    d, aux = _rhs(dyn, R, V, m, R / np.linalg.norm(R))
    assert aux.ssme_thrust == pytest.approx(0.965 * VEH.T1, rel=1e-15)
    assert aux.rl10_thrust == pytest.approx(0.965 * VEH.T2, rel=1e-15)
    k = 0.965 if mfs else 1.0
    assert d[6] == pytest.approx(-k * (VEH.T1 / VEH.c1 + VEH.T2 / VEH.c2), rel=1e-14)


@pytest.mark.parametrize("rl10", [True, False])
def test_throttle_holds_limit_exactly_with_pressure_and_drag(rl10):
    dyn = Dynamics(VEH, case(1))
    R, V, m = _state(h=35000.0, v_rel=(300.0, 900.0, 100.0), m=40000.0)
    b = np.array([0.5, 0.8, 0.1])
    b /= np.linalg.norm(b)
    d, aux = _rhs(dyn, R, V, m, b, rl10=rl10, limited=True)
    assert aux.axial_force > 0.0 and 0.0 < aux.throttle < 1.0
    assert (aux.ssme_thrust + aux.rl10_thrust - aux.axial_force) / m == pytest.approx(
        VEH.a_bar, rel=1e-13)
    p = us76(35000.0).p
    assert aux.ssme_thrust == pytest.approx(aux.throttle * VEH.T1 - VEH.Ae1 * p, rel=1e-13)
    md2 = VEH.T2 / VEH.c2 if rl10 else 0.0
    assert d[6] == pytest.approx(-aux.throttle * VEH.T1 / VEH.c1 - md2, rel=1e-13)


def test_full_thrust_mode_ignores_limit():
    dyn = Dynamics(VEH, case(1))
    R, V, m = _state(h=35000.0, v_rel=(300.0, 900.0, 100.0), m=40000.0)
    _, aux = _rhs(dyn, R, V, m, np.array([0.5, 0.8, 0.1]) / math.sqrt(0.9), limited=False)
    assert aux.throttle == 1.0 and aux.throttle_required < 1.0


def test_normal_force_acts_as_lift():
    """Body pitched 5 deg above the air-relative velocity (eastward): N along +up-ish 1_n."""
    R, V, m = _state(h=10000.0, v_rel=(0.0, 500.0, 0.0))
    a5 = math.radians(5.0)
    b = np.array([math.sin(a5), math.cos(a5), 0.0])
    f = aero_forces(R, V, b, 0.0, VEH)
    assert f.alpha == pytest.approx(a5, rel=1e-12)
    np.testing.assert_allclose(f.one_n, [math.cos(a5), -math.sin(a5), 0.0], atol=1e-12)
    assert f.N > 0.0 and f.A > 0.0
    atm = us76(10000.0)
    assert f.q == pytest.approx(0.5 * atm.rho * 500.0**2, rel=1e-12)
    assert f.mach == pytest.approx(500.0 / atm.a, rel=1e-12)
    # lift (perpendicular to V_r, upward) from -A 1_b + N 1_n is positive
    force = -f.A * b + f.N * f.one_n
    assert force[0] > 0.0
    # and the crossflow is opposed: 1_n . (V_r component normal to the body) < 0
    vr = f.V_r - (f.V_r @ b) * b
    assert f.one_n @ vr < 0.0
    # symmetric case: body pitched 5 deg below gives the mirror-image force
    f2 = aero_forces(R, V, np.array([-math.sin(a5), math.cos(a5), 0.0]), 0.0, VEH)
    assert f2.N == pytest.approx(f.N, rel=1e-14) and f2.one_n[0] == pytest.approx(-f.one_n[0])


def test_aero_forces_vectorised_matches_rhs():
    wind = make_wind("shear", vehicle=VEH)
    dyn = Dynamics(VEH, case(3), options=DynamicsOptions(gravity="none", pressure=False))
    rng = np.random.default_rng(7)
    Rs, Vs, bs = [], [], []
    for _ in range(20):
        R, V, m = _state(h=rng.uniform(0, 60000), v_rel=rng.normal(0, 400, 3))
        b = R / np.linalg.norm(R) + rng.normal(0, 0.3, 3)
        b /= np.linalg.norm(b)
        Rs.append(R), Vs.append(V), bs.append(b)
    f = aero_forces(np.array(Rs), np.array(Vs), np.array(bs), 0.0, VEH, wind=wind)
    for i in range(20):
        m = 90000.0
        d, aux = _rhs(dyn, Rs[i], Vs[i], m, bs[i])
        thrust = (aux.ssme_thrust + aux.rl10_thrust) / m * bs[i]
        aero_acc = (-f.A[i] * bs[i] + f.N[i] * f.one_n[i]) / m
        np.testing.assert_allclose(d[3:6] - thrust, aero_acc, rtol=1e-9, atol=1e-12)
        # both run the one force assembly (eq45_air / eq45_forces) with the same point models;
        # aero_forces normalises the body axis again (b / |b|, an ulp), so the outputs agree
        # to a few ulp here (the bit-for-bit test below gives both the same unit axis)
        for got, ref in ((aux.angle_of_attack, f.alpha[i]), (aux.axial_force, f.A[i]),
                         (aux.normal_force, f.N[i]), (aux.mach, f.mach[i]),
                         (aux.dynamic_pressure, f.q[i])):
            assert got == pytest.approx(ref, rel=2e-15, abs=1e-300)


def test_on_pad_air_relative_velocity_is_zero():
    R, V, _ = VEH.initial_state()
    f = aero_forces(R, V, R, 0.0, VEH)
    assert np.linalg.norm(f.V_r) < 1e-9 and f.q < 1e-15 and f.N == 0.0
    # a wind equal to the Earth-relative velocity cancels the aerodynamic force
    wind = make_wind("ksc", vehicle=VEH)
    R2 = np.array([VEH.r_e + 12000.0, 0.0, 0.0])
    V2 = np.cross(VEH.omega_vec, R2) + wind.velocity(R2)
    f2 = aero_forces(R2, V2, R2, 0.0, VEH, wind=wind)
    assert f2.q < 1e-20


def test_aero_forces_bad_input():
    with pytest.raises(DynamicsError, match="body_axis"):
        aero_forces([VEH.r_e, 0, 0], [0, 0, 0], [0, 0, 0], 0.0, VEH)
    with pytest.raises(DynamicsError, match="R: expected"):
        aero_forces([VEH.r_e, 0], [0, 0, 0], [1, 0, 0], 0.0, VEH)


def test_aero_state_is_the_truth_force_assembly_bit_for_bit():
    """aero_state (compiled loop over the states) and the truth's RK4 right-hand side
    (eq45_air / eq45_forces as Python, the same point models) give the same bits for A, N,
    alpha, Mach and q at random states, winds and dispersed coefficients; its coefficients
    and atmosphere are the models' own at the same alpha, Mach, h."""
    from vehicle_sim.aero import ScaledAero, default_aero
    from vehicle_sim.atmosphere import us76_scalar
    from vehicle_sim.dynamics import aero_state
    rng = np.random.default_rng(11)
    for kind, cs in (("none", case(1)), ("ksc", case(1)), ("shear", case(1))):
        wind = make_wind(kind, 1.4, 250.0, vehicle=VEH)
        aero = ScaledAero(default_aero(), 1.07, 0.93)
        dyn = Dynamics(VEH, cs, aero=aero, wind=wind)
        R0 = np.array([VEH.r_e, 0.0, 0.0])
        Rs = R0 + np.outer(rng.uniform(0.0, 85e3, 20), [1.0, 0.0, 0.0]) \
            + rng.normal(size=(20, 3)) * 2e3
        Vs = rng.normal(size=(20, 3)) * 900.0
        bs = rng.normal(size=(20, 3))
        bs /= np.linalg.norm(bs, axis=1, keepdims=True)
        af, co, atm = aero_state(Rs, Vs, bs, 0.0, VEH, aero, wind)
        b_used = bs / np.linalg.norm(bs, axis=-1, keepdims=True)    # as aero_state does
        for i in range(20):
            _, aux = _rhs(dyn, Rs[i], Vs[i], 80000.0, b_used[i])
            assert (aux.axial_force, aux.normal_force, aux.angle_of_attack, aux.mach,
                    aux.dynamic_pressure) == (af.A[i], af.N[i], af.alpha[i], af.mach[i],
                                              af.q[i])
            assert tuple(atm[j][i] for j in range(6)) == us76_scalar(aux.altitude)
            assert tuple(co[j][i] for j in range(7)) == aero.coefficients_scalar(
                af.alpha[i], af.mach[i], aux.altitude)


def test_aero_state_below_the_atmosphere_raises_one_line():
    from vehicle_sim.atmosphere import AtmosphereError
    from vehicle_sim.dynamics import aero_state
    R = np.array([[VEH.r_e + 1000.0, 0.0, 0.0], [VEH.r_e - 6000.0, 0.0, 0.0]])
    with pytest.raises(AtmosphereError) as exc:
        aero_state(R, np.zeros((2, 3)) + 100.0, R, 0.0, VEH)
    assert "altitude: -6000" in str(exc.value) and "[-5004, inf)" in str(exc.value)
    assert "\n" not in str(exc.value)
