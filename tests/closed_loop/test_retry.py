"""The retry of a failed guidance update (fsw.scheduler: cold, nodes + 1, 3 x Newton cap).

Campaign seed 0, run 107 (default dispersions, navigation filter): at the 10 s update the warm
12-node re-solve fails (Newton cap at outer iteration 5); the cold 13-node retry converges.
(Run 626 was this case, needing the retry's 3 x Newton cap, until warm re-solves filtered with
SolveOptions.warm_x_max = 0.6: its first attempt now converges.) Expectation:
with the retry every update of the flight converges and MECO is inside the paper's Table 2
bounds; without it the 10 s update fails (the flight then holds the launch solution for
10 s). If a core change makes the first attempt converge, the second half of the test says
so: the case is then no longer a retry case and must be replaced by one that is.
"""
import dataclasses

import pytest

from ascent_guidance.campaign.dispersion import DispersionModel
from ascent_guidance.fsw import GuidanceConfig
from ascent_guidance.paper_data import FT
from ascent_guidance.runner import fly
from vehicle_sim.cases import case
from vehicle_sim.vehicle import load_vehicle


def _fly(retry: bool):
    m = DispersionModel()
    cc, nav = m.flight_inputs(m.draw(0, 107), case(1))
    g = dataclasses.replace(GuidanceConfig(), retry_failed_solve=retry)
    return fly(1, nav=nav, case_config=cc, guidance=g)


def test_retry_converges_every_update_and_meets_table2():
    log = _fly(True)
    assert all(log.solutions["success"])
    assert log.meta["engine_estimate"]["retries"] == {"2": 13}
    assert log.solution_messages[1].startswith("retry cold with 13 nodes: converged")
    e = log.terminal_errors(load_vehicle())
    assert abs(e["altitude"] / FT) < 2.9725 and abs(e["lateral_position"] / FT) < 6.0564
    assert abs(e["lateral_velocity"] / FT) < 2.998


def test_without_the_retry_the_10_s_update_fails():
    log = _fly(False)
    assert not bool(log.solutions["success"][1])
    assert log.solutions["t0"][1] == pytest.approx(10.0)
