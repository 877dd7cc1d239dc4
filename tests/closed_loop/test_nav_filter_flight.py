"""The navigation filter's propagation through dispersed closed-loop flights (fsw.navigation).

Campaign seed 0 (default dispersions, navigation filter): run 3 turns by 0.6 deg at the
87.0 s command, the RL10 cutoff following 0.07 s later, inside the same 0.1 s interval; run
883 reaches the acceleration-limit onset (a kink of |f|, read as an engine event) at
144.85 s and turns at the 145.0 s command right after it. The truth samples of each flight
are replayed into a NavFilter propagating alone (the first sample's state, no fixes after
it) and compared with the truth simulator's own state at the last sample (an independent
RK4 integration of the same flight). Expectation: with the sensed attitude the velocity
error stays below the random walk the default process noise allows over the flight,
sigma_a sqrt(dt T) = 0.001 sqrt(0.1 x 180) = 4.2e-3 m/s; inferring the turns from the
specific force (the filter before the attitude was used) leaves 0.04 / 0.024 m/s.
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
    return samples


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


@pytest.mark.parametrize("run_id", [3, 883])
def test_turns_at_engine_events_stay_inside_the_process_noise(monkeypatch, run_id):
    samples = _truth_samples(monkeypatch, run_id)
    T = (samples[-1].t_ns - samples[0].t_ns) / 1e9
    budget = NavConfig().filter_process_accel_sigma_m_s2 * np.sqrt(0.1 * T)
    assert 175.0 < T < 190.0
    assert _propagate(samples, attitude=True) < budget
    assert _propagate(samples, attitude=False) > 5.0 * budget
