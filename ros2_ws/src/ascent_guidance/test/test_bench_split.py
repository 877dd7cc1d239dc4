"""bench.solve_split (the timing split of scripts/bench, figures never asserted): the parts
are timed around the very functions the solve calls and put back afterwards, also when a
solve raises; the iteration count is the solve's own."""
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
    # every part the vacuum solve runs was timed: the first iteration of each phase in
    # Python (its interval split not set yet: the segments and the inner Newton apart, the
    # fused terms of inverse-square gravity, the compiled outer update), then the compiled
    # loop; the separate nodal models only where a wind model or J2 needs them, the
    # segments and the inner Newton together only in those models' iterations
    for k in ("compiled_loop", "inner_newton", "collocation_terms", "fused_terms",
              "segments", "mass_costate", "outer_update"):
        assert sp[k] > 0.0, k
    assert sp["nodal_models"] == 0.0 and sp["segments_and_newton"] == 0.0
    assert sp["fused_terms"] <= sp["collocation_terms"]


def test_wrappers_are_put_back_when_a_solve_raises():
    before = originals()
    with pytest.raises(GuidanceInputError):
        bench.solve_split([("not a problem", None)])
    assert originals() == before
