"""Offline closed loop, all six cases, against the paper's Table 2 case by case.

Calise, Melamed & Lee 1998, Table 2 (``ascent_guidance.paper_data.TABLE2``, the printed
values): for every case our MECO terminal errors (altitude |R_f| - r_fs, lateral position
R_f . 1_f, lateral velocity V_f . 1_f, flight-path angle) must be no larger in magnitude than
the paper's for that case. Cases 4-6 fly the truth vehicle with thrust x 0.965 at nominal mass
flow; the guidance meets them by estimating the thrust efficiency in flight
(``fsw.engine_estimator``) and solving with the vehicle scaled to it; with the estimator off
the same flights miss the bounds (case 4: lateral velocity about -11 ft/s).
"""
import dataclasses
import math

import pytest

from ascent_guidance.fsw import GuidanceConfig
from ascent_guidance.paper_data import FT, TABLE2
from ascent_guidance.runner import fly
from vehicle_sim.vehicle import load_vehicle

_COLS = (("altitude", "altitude_ft", FT), ("lateral_position", "lateral_position_ft", FT),
         ("lateral_velocity", "lateral_velocity_ft_s", FT),
         ("flight_path_angle", "flight_path_angle_deg", math.pi / 180.0))


def _errors(log):
    assert log.meta["status"] == "meco"
    return log.terminal_errors(load_vehicle())


@pytest.mark.parametrize("case", [1, 2, 3, 4, 5, 6])
def test_closed_loop_within_table2(case):
    log = fly(case)
    e = _errors(log)
    over = {ours: (e[ours] / unit, TABLE2[case][paper])
            for ours, paper, unit in _COLS if abs(e[ours] / unit) > abs(TABLE2[case][paper])}
    assert over == {}, f"case {case}: (ours, paper) beyond Table 2: {over}"
    est = log.meta["engine_estimate"]
    assert est["available"] and est["held"]
    k_truth = 0.965 if case >= 4 else 1.0
    # the wind is not in the estimator's aerodynamic model: k is biased by a few 1e-4
    assert est["k"] == pytest.approx(k_truth, abs=1e-3)
    if case >= 4:          # every re-solve after the first samples used the scaled engines
        ks = [est["solve_k"][str(i)] for i in range(2, len(est["solve_k"]) + 1)]
        assert all(abs(k - k_truth) < 1e-3 for k in ks)
        assert est["solve_k"]["1"] == 1.0      # the launch solution: nominal engines


def test_case4_without_the_estimator_misses_table2():
    """The reason for the estimator: guidance that assumes the nominal engines misses."""
    log = fly(4, guidance=dataclasses.replace(GuidanceConfig(), engine_estimation=False))
    e = _errors(log)
    assert abs(e["lateral_velocity"] / FT) > abs(TABLE2[4]["lateral_velocity_ft_s"])
    assert abs(math.degrees(e["flight_path_angle"])) > abs(TABLE2[4]["flight_path_angle_deg"])
    est = log.meta["engine_estimate"]
    assert est["enabled"] is False and "k" not in est
    assert est["solve_k"] == {str(i): 1.0 for i in range(1, len(log.solution_messages) + 1)}
