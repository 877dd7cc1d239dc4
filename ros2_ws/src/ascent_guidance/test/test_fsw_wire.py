"""fsw.wire: the accelerometer truth crosses /vehicle/state and /nav/state bit for bit."""
import math

import numpy as np
import pytest

from ascent_guidance.fsw import NavConfig, Navigator
from ascent_guidance.fsw.wire import (fill_nav_state, fill_vehicle_state, nav_from_msg,
                                      truth_sample_from_msg)

msgs = pytest.importorskip("ascent_msgs.msg")


def _sim_state():
    from vehicle_sim.cases import case
    from vehicle_sim.simulator import Simulator
    from vehicle_sim.vehicle import load_vehicle
    sim = Simulator(load_vehicle(), case(4), dt=0.02)
    sim.set_command([0.99, 0.0, 0.141])
    sim.advance(12.3)
    return sim


def test_specific_force_round_trips_through_both_messages():
    from vehicle_sim.sensors import specific_force
    sim = _sim_state()
    st = sim.state
    f = specific_force(sim.dyn, st)
    vs = msgs.VehicleState()
    fill_vehicle_state(vs, st, 12_300_000_000, "launch_inertial", f)
    truth = truth_sample_from_msg(vs)
    assert np.array_equal(truth.specific_force, f) and np.array_equal(truth.R, st.R)
    assert np.array_equal(truth.body_axis, st.body_axis)           # the INS attitude
    est = Navigator(NavConfig(specific_force_sigma_m_s2=0.01, seed=3)).update(truth)
    ns = msgs.NavState()
    fill_nav_state(ns, est, "launch_inertial")
    back = nav_from_msg(ns)
    assert np.array_equal(back.specific_force, est.specific_force)
    assert back.specific_force_sigma == est.specific_force_sigma == 0.01
    assert not np.array_equal(est.specific_force, f)          # the noise was applied


def test_no_sensor_is_nan_on_the_wire():
    sim = _sim_state()
    vs = msgs.VehicleState()
    fill_vehicle_state(vs, sim.state, 0, "launch_inertial")
    truth = truth_sample_from_msg(vs)
    assert all(math.isnan(v) for v in truth.specific_force)
