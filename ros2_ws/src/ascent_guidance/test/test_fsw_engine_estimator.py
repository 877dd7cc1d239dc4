"""fsw.engine_estimator: the thrust efficiency k from the sensed specific force.

Independent expectations: (1) an analytic case with no aerodynamics (V = omega_e x R, so the
air-relative velocity and q are zero) and no exit-area pressure term (A_e = 0), where the
specific force is k T_vac / m along 1_b by Eq. 1, so k must come back exactly; (2) the truth
simulator flying a case with a known thrust factor (the case's 0.965), whose accelerometer
truth (``vehicle_sim.sensors``) the estimator must invert to that factor.
"""
import dataclasses
import math

import numpy as np
import pytest

from ascent_guidance.fsw.engine_estimator import EngineEstimator, scaled_vehicle
from ascent_guidance.fsw.navigation import NavEstimate
from vehicle_sim.vehicle import load_vehicle

S = 1_000_000_000


def _vacuum_vehicle():
    return dataclasses.replace(load_vehicle(), Ae1=0.0, Ae2=0.0)


def _nav(t_ns, R, V, m, rl10_on, f):
    return NavEstimate(t_ns, t_ns, np.asarray(R, float), np.asarray(V, float), float(m),
                       rl10_on, True, 0.0, 0.0, np.asarray(f, float), 0.0)


def _corotating(veh, h, lat_deg=10.0):
    """A position at altitude h and the velocity of the rotating atmosphere there (V_r = 0)."""
    a = math.radians(lat_deg)
    R = (veh.r_e + h) * np.array([math.cos(a), 0.0, math.sin(a)])
    return R, np.cross(veh.omega_vec, R)


@pytest.mark.parametrize("k", [0.965, 1.0, 1.04])
@pytest.mark.parametrize("rl10_on", [True, False])
def test_known_k_no_aero_is_recovered(k, rl10_on):
    veh = _vacuum_vehicle()
    est = EngineEstimator(veh, min_samples=5)
    b = np.array([0.6, 0.0, 0.8])
    t_vac = veh.T1 + (veh.T2 if rl10_on else 0.0)
    for i in range(8):
        R, V = _corotating(veh, 2000.0 + 500.0 * i)
        m = veh.m0 - 300.0 * i
        f = (k * t_vac / m) * b                   # Eq. 1 with A = N = 0, A_e = 0
        assert f @ b < veh.a_bar                  # full throttle
        e = est.update(_nav((i + 1) * S // 10, R, V, m, rl10_on, f), b)
    assert e.samples == 8 and e.available and not e.held
    assert e.k == pytest.approx(k, rel=1e-14)


def test_pressure_term_is_added_back():
    """With the real exit areas the sample adds A_e p_a(h): near the ground and at altitude the
    recovered k is the same (a wrong pressure term would make the two disagree)."""
    from vehicle_sim.atmosphere import us76
    veh = load_vehicle()
    b = np.array([1.0, 0.0, 0.0])
    ks = []
    for h in (50.0, 8000.0):
        R, V = _corotating(veh, h)
        p = float(us76(h).p)
        m = veh.m0
        f = ((0.97 * (veh.T1 + veh.T2) - (veh.Ae1 + veh.Ae2) * p) / m) * b
        e = EngineEstimator(veh, min_samples=1)
        ks.append(e.update(_nav(S, R, V, m, True, f), b).k)
    assert ks == pytest.approx([0.97, 0.97], rel=1e-13)


def test_truth_simulator_thrust_factor_is_recovered():
    """Fly the truth model of case 4 (thrust x 0.965, no wind) with a fixed attitude; the
    estimator, given the sensor truth and that attitude, returns the case's factor."""
    from vehicle_sim.cases import case
    from vehicle_sim.sensors import specific_force
    from vehicle_sim.simulator import Simulator
    veh = load_vehicle()
    sim = Simulator(veh, case(4), dt=0.02)
    b = np.array([0.995, 0.0, 0.0999])
    b /= np.linalg.norm(b)
    sim.set_command(b)
    est = EngineEstimator(veh, min_samples=20)
    for k in range(1, 301):                         # 30 s at 10 Hz
        sim.advance(k / 10)
        st = sim.state
        e = est.update(_nav(k * S // 10, st.R, st.V, st.m, st.rl10_on,
                            specific_force(sim.dyn, st)), b)
    assert e.samples >= 20 and e.available
    assert e.k == pytest.approx(0.965, abs=1e-12)


def test_acceleration_limit_freezes_and_implausible_samples_are_dropped():
    veh = _vacuum_vehicle()
    est = EngineEstimator(veh, min_samples=2, max_deviation=0.2)
    b = np.array([1.0, 0.0, 0.0])
    R, V = _corotating(veh, 5000.0)
    m = veh.m0
    good = (0.98 * (veh.T1 + veh.T2) / m) * b
    est.update(_nav(1 * S, R, V, m, True, good), b)
    e = est.update(_nav(2 * S, R, V, m, True, 0.01 * good), b)     # engines-off-like
    assert e.samples == 1 and e.rejected == 1 and not e.available
    est.update(_nav(2 * S, R, V, m, True, good), b)                  # not newer: ignored
    assert est.estimate.samples == 1
    e = est.update(_nav(3 * S, R, V, m, True, good), b)
    assert e.available and e.k == pytest.approx(0.98, rel=1e-14)
    e = est.update(_nav(4 * S, R, V, m, True, veh.a_bar * b), b)     # at the limit: freeze
    assert e.held
    e = est.update(_nav(5 * S, R, V, m, True, 0.9 * good), b)
    assert e.held and e.samples == 2 and e.k == pytest.approx(0.98, rel=1e-14)


def test_no_sensor_data_gives_no_sample():
    veh = _vacuum_vehicle()
    est = EngineEstimator(veh, min_samples=1)
    R, V = _corotating(veh, 5000.0)
    e = est.update(_nav(S, R, V, veh.m0, True, np.full(3, np.nan)), np.array([1.0, 0, 0]))
    assert e.samples == 0 and not e.available and math.isnan(e.k)


def test_scaled_vehicle_keeps_the_mass_flows():
    veh = load_vehicle()
    s = scaled_vehicle(veh, 0.965)
    assert s.T1 == pytest.approx(0.965 * veh.T1) and s.T2 == pytest.approx(0.965 * veh.T2)
    assert s.T1 / s.c1 == pytest.approx(veh.T1 / veh.c1, rel=1e-15)
    assert s.T2 / s.c2 == pytest.approx(veh.T2 / veh.c2, rel=1e-15)
    assert (s.Ae1, s.Ae2, s.m0, s.mf, s.a_bar) == (veh.Ae1, veh.Ae2, veh.m0, veh.mf, veh.a_bar)
    with pytest.raises(ValueError, match="k"):
        scaled_vehicle(veh, 0.0)


@pytest.mark.parametrize("isp_factor,thrust_factor", [(1.01, 1.0), (0.995, 0.965)])
def test_truth_simulator_mass_flow_factor_is_recovered(isp_factor, thrust_factor):
    """The truth simulator with an Isp dispersion (mass flows / isp_factor, ``vehicle_sim.
    cases``) and a thrust factor (same mass flow): j from the navigation mass is the Isp
    factor, k the thrust factor, each unaffected by the other."""
    from vehicle_sim.cases import case
    from vehicle_sim.sensors import specific_force
    from vehicle_sim.simulator import Simulator
    veh = load_vehicle()
    cc = dataclasses.replace(case(1), isp_factor=isp_factor, thrust_factor=thrust_factor)
    sim = Simulator(veh, cc, dt=0.02)
    b = np.array([0.995, 0.0, 0.0999])
    b /= np.linalg.norm(b)
    sim.set_command(b)
    est = EngineEstimator(veh, min_samples=20, min_mass_burnt_kg=2000.0)
    for k in range(1, 201):                         # 20 s at 10 Hz
        sim.advance(k / 10)
        st = sim.state
        e = est.update(_nav(k * S // 10, st.R, st.V, st.m, st.rl10_on,
                            specific_force(sim.dyn, st)), b)
    assert e.mass_flow_available and e.available
    assert e.mass_flow_factor == pytest.approx(isp_factor, rel=1e-10)
    assert e.k == pytest.approx(thrust_factor, abs=1e-12)


def test_mass_flow_factor_waits_for_enough_mass_and_skips_rl10_changes():
    veh = _vacuum_vehicle()
    est = EngineEstimator(veh, min_mass_burnt_kg=1e9)
    b = np.array([1.0, 0.0, 0.0])
    R, V = _corotating(veh, 5000.0)
    mdot_on = veh.T1 / veh.c1 + veh.T2 / veh.c2
    f = (0.9 * (veh.T1 + veh.T2) / veh.m0) * b
    m = veh.m0
    for i, on in enumerate([True, True, False, False]):
        e = est.update(NavEstimate((i + 1) * S, (i + 1) * S, R, V, m, on, True, 0.0, 0.0,
                                   f, 0.0), b)
        m -= 0.5 * mdot_on                 # half the nominal flow: j = 2 on the RL10 interval
    # intervals: 1-2 s (on, counted), 2-3 s (on -> off, skipped), 3-4 s (off, counted)
    mdot_off = veh.T1 / veh.c1
    assert e.mass_flow_factor == pytest.approx((mdot_on + mdot_off) / mdot_on, rel=1e-12)
    assert not e.mass_flow_available                # 1e9 kg not burnt yet


def test_scaled_vehicle_mass_flow_factor_divides_the_mass_flows():
    veh = load_vehicle()
    v = scaled_vehicle(veh, 0.97, 1.01)
    assert v.T1 == pytest.approx(0.97 * veh.T1, rel=1e-15)
    assert v.T1 / v.c1 == pytest.approx(veh.T1 / veh.c1 / 1.01, rel=1e-14)
    assert v.T2 / v.c2 == pytest.approx(veh.T2 / veh.c2 / 1.01, rel=1e-14)
    with pytest.raises(ValueError, match="j"):
        scaled_vehicle(veh, 1.0, 0.0)
