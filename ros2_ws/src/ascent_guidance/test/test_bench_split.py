"""bench.solve_split (the timing split of scripts/bench, figures never asserted): the parts
are timed around the very functions the solve calls and put back afterwards, also when a
solve raises; the iteration count is the solve's own."""
import dataclasses

import pytest

from ascent_guidance import bench
from ascent_guidance.core import Environment, GuidanceProblem, solve
from ascent_guidance.core import atmospheric, outer, outer_loop
from ascent_guidance.core.atmospheric import CollocationTerms
from ascent_guidance.core.errors import GuidanceInputError
from vehicle_sim.vehicle import load_vehicle

OWNERS = {"outer": outer, "CollocationTerms": CollocationTerms, "atmospheric": atmospheric,
          "outer_loop": outer_loop}


def originals():
    return {(o, n): OWNERS[o].__dict__[n] for _, o, n, _ in bench.SPLIT_PARTS}


@pytest.fixture(scope="module")
def vacuum_launch():
    veh = load_vehicle()
    R0, V0, m0 = veh.initial_state()
    env = Environment(atmosphere=False, gravity="inverse-square", wind="none")
    return GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12)


def test_split_of_a_solve(vacuum_launch):
    before = originals()
    sp = bench.solve_split([(vacuum_launch, None)] * 2)
    assert originals() == before
    ref = solve(vacuum_launch)
    assert sp["outer_iterations"] == ref.outer_iterations
    # every iteration of the vacuum solve (inverse-square gravity: the fused terms) runs in
    # the compiled loop; the parts of the Python iteration are not called
    assert sp["compiled_loop"] > 0.0
    for k in ("inner_newton", "segments_and_newton", "collocation_terms", "nodal_models",
              "fused_terms", "segments", "mass_costate", "outer_update"):
        assert sp[k] == 0.0, k


def test_split_of_a_solve_with_python_iterations(vacuum_launch):
    # a wind model: the main phase iterates in Python (the segments and the inner Newton in
    # one call), the x = 0 pre-phase compiled
    wind = dataclasses.replace(vacuum_launch, environment=Environment(
        atmosphere=True, gravity="inverse-square", wind="ksc"))
    sp = bench.solve_split([(wind, None)])
    assert sp["outer_iterations"] == solve(wind).outer_iterations
    for k in ("compiled_loop", "segments_and_newton", "collocation_terms", "nodal_models",
              "mass_costate", "outer_update", "node_placement"):
        assert sp[k] > 0.0, k
    assert sp["fused_terms"] == 0.0


def test_wrappers_are_put_back_when_a_solve_raises():
    before = originals()
    with pytest.raises(GuidanceInputError):
        bench.solve_split([("not a problem", None)])
    assert originals() == before
