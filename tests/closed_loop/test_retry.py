"""The retry of a failed guidance update (fsw.scheduler: cold, nodes + 1, 3 x Newton cap).

Campaign seed 0, run 153 (default dispersions, navigation filter): at the 20 s update the warm
12-node re-solve fails (outer loop not stationary at the iteration cap); the cold 13-node
retry converges. (Run 107 was this case, a Newton cap at the 10 s update, until the warm start
carried the collocation terms to the new intervals by time interpolation: its first attempt
now converges; run 626 before it, until warm re-solves filtered with
SolveOptions.warm_x_max = 0.6.) Expectation: with the retry every update of the flight
converges and MECO is inside the paper's Table 2 bounds; without it the 20 s update fails
(the flight then holds the 10 s solution for 10 s). If a core change makes the first attempt converge, the second half of the test says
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
    cc, nav = m.flight_inputs(m.draw(0, 153), case(1))
    g = dataclasses.replace(GuidanceConfig(), retry_failed_solve=retry)
    return fly(1, nav=nav, case_config=cc, guidance=g)


def test_retry_converges_every_update_and_meets_table2():
    log = _fly(True)
    assert all(log.solutions["success"])
    assert log.meta["engine_estimate"]["retries"] == {"3": 13}
    assert log.solution_messages[2].startswith("retry cold with 13 nodes: converged")
    e = log.terminal_errors(load_vehicle())
    assert abs(e["altitude"] / FT) < 2.9725 and abs(e["lateral_position"] / FT) < 6.0564
    assert abs(e["lateral_velocity"] / FT) < 2.998


def test_without_the_retry_the_20_s_update_fails():
    log = _fly(False)
    assert not bool(log.solutions["success"][2])
    assert log.solutions["t0"][2] == pytest.approx(20.0)
