"""The navigation filter's propagation through dispersed closed-loop flights (fsw.navigation).

Campaign seed 0 (default dispersions, navigation filter): run 3 turns by 0.6 deg at the
87.0 s command, the RL10 cutoff following 0.07 s later, inside the same 0.1 s interval; run
883 reaches the acceleration-limit onset (a kink of |f|, read as an engine event) at
144.85 s and turns at the 145.0 s command right after it. The truth samples of each flight
are replayed into a NavFilter propagating alone (the first sample's state, no fixes after
it) and compared with the truth simulator's own state at the last sample (an independent
RK4 integration of the same flight). Expectation: the turn at the event is worth
|delta f| dt / 2 = 0.2-0.4 m/s^2 x 0.05 s = 0.01-0.02 m/s if flown with the pre-turn force
(inferring the turns from f: measured 0.040 / 0.024 m/s at MECO); with the sensed attitude
the error is the smooth-arc propagation floor of these flights (trapezoids between
samples, measured 1.2e-3 / 1.6e-3 m/s), asserted below 3e-3 m/s.
"""
import numpy as np
import pytest

import ascent_guidance.fsw.navigation as navigation
from ascent_guidance.campaign.dispersion import DispersionModel
from ascent_guidance.fsw import NavConfig
from ascent_guidance.runner import fly
from vehicle_sim.cases import case
from vehicle_sim.vehicle import load_vehicle


def _truth_samples(monkeypatch, run_id):
    samples = []
    update = navigation.Navigator.update

    def recording(self, sample, force=False):
        samples.append(sample)
        return update(self, sample, force)

    monkeypatch.setattr(navigation.Navigator, "update", recording)
    m = DispersionModel()
    cc, nav = m.flight_inputs(m.draw(0, run_id), case(1))
    assert nav.filter == "kalman"
    log = fly(1, nav=nav, case_config=cc)
    assert log.meco is not None
    monkeypatch.setattr(navigation.Navigator, "update", update)
    return samples, {e["name"]: e["t"] for e in log.events}


def _turned_at(samples, t):
    """Did the body axis step at the sample stamped t [s] (the command issued there)?"""
    k = next(i for i, s in enumerate(samples) if s.t_ns == round(t * 1e9))
    return not np.array_equal(samples[k].body_axis, samples[k + 1].body_axis)


def _propagate(samples, attitude: bool):
    d = NavConfig()
    f = navigation.NavFilter(load_vehicle(), (1e6, 1e4), (1e-3, 1e-3), 0.0, 0.0,
                             d.filter_force_step_threshold_m_s2,
                             d.filter_attitude_step_threshold_rad if attitude else 0.0)
    nan = np.full(3, np.nan)
    for k, s in enumerate(samples):
        f.step(s.t_ns, s.specific_force, s.R if k == 0 else nan, s.V if k == 0 else nan,
               s.rl10_on, s.body_axis)
    return float(np.linalg.norm(f.X[1] - samples[-1].V))


@pytest.mark.parametrize("run_id, event, t_event, t_turn", [
    (3, "rl10_cutoff", (87.0, 87.1), 87.0),
    (883, "accel_limit_onset", (144.8, 145.0), 145.0)])
def test_a_turn_at_an_engine_event(monkeypatch, run_id, event, t_event, t_turn):
    samples, events = _truth_samples(monkeypatch, run_id)
    assert t_event[0] < events[event] < t_event[1] and _turned_at(samples, t_turn)
    assert _propagate(samples, attitude=True) < 3e-3
    assert _propagate(samples, attitude=False) > 0.02
