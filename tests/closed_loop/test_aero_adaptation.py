"""Closed loop with a normal-force dispersion (C_N x 1.2, calm air, offline runner).

Expectation: with the in-flight normal-force estimate (fsw.aero_estimator) guidance recovers
the truth's scale exactly in calm air (the accelerometer's normal component is N/m of the
truth's own force assembly) and its MECO errors are those of the undispersed flight (Table 2
case 1 sizes); without it each re-solve predicts the wrong normal force over the next 10 s
and the MECO lateral errors are tens of metres.
"""
import dataclasses

import pytest

from ascent_guidance.fsw import GuidanceConfig
from ascent_guidance.runner import fly
from vehicle_sim.cases import case
from vehicle_sim.vehicle import load_vehicle


@pytest.fixture(scope="module")
def flights():
    cc = dataclasses.replace(case(1), cn_scale=1.2)
    veh = load_vehicle()
    on = fly(1, case_config=cc)
    off = fly(1, case_config=cc, guidance=GuidanceConfig(aero_estimation=False))
    nominal = fly(1)
    return {k: (log, log.terminal_errors(veh)) for k, log in
            (("on", on), ("off", off), ("nominal", nominal))}


def test_estimate_recovers_the_truth_scale(flights):
    log, _ = flights["on"]
    a = log.meta["engine_estimate"]["aero"]
    assert a["available"] and a["s_n"] == pytest.approx(1.2, rel=1e-9)
    used = [v for v in a["solve_cn_scale"].values() if v != 1.0]
    assert len(used) >= 8 and all(v == pytest.approx(1.2, rel=1e-9) for v in used)


def test_meco_errors_as_the_undispersed_flight(flights):
    _, on = flights["on"]
    _, nom = flights["nominal"]
    assert abs(on["altitude"] - nom["altitude"]) < 0.1            # m
    assert abs(on["lateral_position"] - nom["lateral_position"]) < 0.1
    assert abs(on["lateral_velocity"] - nom["lateral_velocity"]) < 0.01   # m/s
    _, off = flights["off"]
    assert abs(off["lateral_position"]) > 10.0 and abs(off["lateral_velocity"]) > 2.0
