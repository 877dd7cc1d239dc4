"""fsw.aero_estimator: the normal-force scale s_N from the sensed specific force.

Independent expectations: (1) the truth simulator (``vehicle_sim.dynamics`` through its own
force assembly and ``vehicle_sim.sensors``) flying a case with known C_N and density scales,
whose accelerometer the estimator must invert to their product; (2) the exponentially
weighted least-squares slope written out as a batch weighted fit (numpy ``lstsq``) over the
same samples; (3) the gates (altitude, q, N, plausibility, stamps) sample by sample.
"""
import dataclasses
import math

import numpy as np
import pytest

from ascent_guidance.fsw import FswConfigError, GuidanceConfig
from ascent_guidance.fsw.aero_estimator import AeroEstimator
from ascent_guidance.fsw.navigation import NavEstimate
from vehicle_sim.vehicle import load_vehicle

S = 1_000_000_000


def _nav(t_ns, R, V, m, f, valid=True):
    return NavEstimate(t_ns, t_ns, np.asarray(R, float), np.asarray(V, float), float(m),
                       False, valid, 0.0, 0.0, np.asarray(f, float), 0.0)


def _truth_samples(cn_scale, density_scale, n=60):
    """Truth states at 30-36 km (Mach 6, alpha about 6 deg) with the truth's specific force
    of a case with the given aero scales (the simulator's Dynamics, not the estimator's code)."""
    from types import SimpleNamespace
    from vehicle_sim.cases import case
    from vehicle_sim.dynamics import Dynamics
    from vehicle_sim.sensors import specific_force
    veh = load_vehicle()
    cc = dataclasses.replace(case(1), cn_scale=cn_scale, density_scale=density_scale)
    dyn = Dynamics(veh, cc)
    out = []
    for i in range(n):
        h = 30000.0 + 100.0 * i
        R = (veh.r_e + h) * np.array([1.0, 0.0, 0.0])
        a = math.radians(20.0)                               # flight path angle
        V = np.cross(veh.omega_vec, R) + 1800.0 * np.array([math.sin(a), math.cos(a), 0.0])
        b = np.array([math.sin(a + 0.1), math.cos(a + 0.1), 0.0])
        m = 0.7 * veh.m0
        st = SimpleNamespace(t=0.0, R=R, V=V, m=m, body_axis=b, rl10_on=False,
                             on_accel_limit=False, meco=False)
        out.append((R, V, m, b, specific_force(dyn, st)))
    return veh, out


@pytest.mark.parametrize("cn,rho", [(1.2, 1.0), (0.85, 1.05), (1.0, 1.0)])
def test_truth_normal_force_scale_is_recovered(cn, rho):
    veh, samples = _truth_samples(cn, rho)
    est = AeroEstimator(veh, min_samples=20)
    for i, (R, V, m, b, f) in enumerate(samples):
        e = est.update(_nav((i + 1) * S // 10, R, V, m, f), b)
    assert e.samples == len(samples) and e.available and e.rejected == 0
    assert e.s_n == pytest.approx(cn * rho, rel=1e-12)


def test_forgetting_is_the_weighted_least_squares_slope():
    """Samples whose ratio y/x changes over time: the estimate equals the batch fit of y on x
    with weights exp(-(t_last - t_i) / memory_s)."""
    veh, samples = _truth_samples(1.0, 1.0, n=40)
    memory = 2.0
    est = AeroEstimator(veh, memory_s=memory, min_samples=1)
    xs, ys, ts = [], [], []
    for i, (R, V, m, b, f) in enumerate(samples):
        scale = 1.1 if i < 20 else 1.3                  # the normal part of f scaled
        fb = (f @ b) * b
        f2 = fb + scale * (f - fb)
        t_ns = (i + 1) * S // 4
        x, y = est.sample(_nav(t_ns, R, V, m, f2), b)
        e = est.update(_nav(t_ns, R, V, m, f2), b)
        xs.append(x), ys.append(y), ts.append(t_ns / S)
    w = np.exp(-(ts[-1] - np.array(ts)) / memory)
    slope = np.linalg.lstsq(np.sqrt(w)[:, None] * np.array(xs)[:, None],
                            np.sqrt(w) * np.array(ys), rcond=None)[0][0]
    assert e.s_n == pytest.approx(slope, rel=1e-12)
    assert 1.25 < e.s_n < 1.3                           # dominated by the recent 1.3


def test_gates_altitude_q_plausibility_and_stamps():
    veh, samples = _truth_samples(1.2, 1.0, n=3)
    R, V, m, b, f = samples[0]
    est = AeroEstimator(veh, min_altitude_m=40000.0)
    assert est.sample(_nav(S, R, V, m, f), b) is None                     # below 40 km
    est = AeroEstimator(veh, min_dynamic_pressure_pa=1e6)
    assert est.sample(_nav(S, R, V, m, f), b) is None                     # q too small
    est = AeroEstimator(veh, min_normal_force_n=1e9)
    assert est.sample(_nav(S, R, V, m, f), b) is None                     # N too small
    est = AeroEstimator(veh)
    assert est.sample(_nav(S, R, V, m, np.full(3, np.nan)), b) is None    # no accelerometer
    assert est.sample(_nav(S, R, V, m, f, valid=False), b) is None
    est = AeroEstimator(veh, min_samples=2, max_deviation=0.5)
    fb = (f @ b) * b
    e = est.update(_nav(S, R, V, m, fb + 3.0 * (f - fb)), b)             # ratio 3.6: dropped
    assert e.rejected == 1 and e.samples == 0 and math.isnan(e.s_n)
    est.update(_nav(2 * S, R, V, m, f), b)
    e = est.update(_nav(2 * S, R, V, m, f), b)                            # not newer: ignored
    assert e.samples == 1 and not e.available
    e = est.update(_nav(3 * S, R, V, m, f), b)
    assert e.available and e.s_n == pytest.approx(1.2, rel=1e-12)


@pytest.mark.parametrize("kw,field", [({"aero_memory_s": 0.0}, "aero_memory_s"),
                                      ({"aero_min_samples": 0}, "aero_min_samples"),
                                      ({"aero_max_deviation": 1.0}, "aero_max_deviation"),
                                      ({"aero_min_altitude_m": -1.0}, "aero_min_altitude_m"),
                                      ({"aero_estimation": "yes"}, "aero_estimation"),
                                      ({"retry_failed_solve": 1}, "retry_failed_solve")])
def test_bad_aero_config_one_line(kw, field):
    with pytest.raises(FswConfigError) as ei:
        GuidanceConfig(**kw)
    assert f"GuidanceConfig.{field}" in str(ei.value) and "\n" not in str(ei.value)


@pytest.mark.parametrize("kw", [{"min_normal_force_n": 0.0}, {"memory_s": float("nan")},
                                {"max_deviation": 1.0}, {"min_samples": 0}])
def test_estimator_refuses_bad_arguments_in_one_line(kw):
    with pytest.raises(FswConfigError) as ei:
        AeroEstimator(load_vehicle(), **kw)
    assert f"AeroEstimator.{next(iter(kw))}" in str(ei.value) and "\n" not in str(ei.value)
