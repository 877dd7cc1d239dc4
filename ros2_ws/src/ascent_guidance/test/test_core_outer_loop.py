"""core.outer_loop: the outer iterations run as one compiled call are those of the loop's
Python iteration (outer.run_outer with the compiled loop switched off), bit for bit: the
solutions, the outer history (every iterate's nodes and primer), the iteration counts, the
messages and statuses, for cold solves (vacuum and atmosphere: the x = 0 pre-phase, the
homotopy ramp, the node re-placement and the monitor tracking), warm re-solves, and the
ends of the loop (converged, the iteration cap, a failed inner Newton, a model error)."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core import Environment, GuidanceProblem, outer_loop, solve  # noqa: E402

ATM = Environment(atmosphere=True, gravity="inverse-square", wind="none")
VAC = Environment(atmosphere=False, gravity="inverse-square", wind="none")
FIELDS = ("times", "R", "V", "m", "P", "Q", "primer", "lambda_m", "terminal_residuals")


def _solve_both(monkeypatch, problem, warm=None, options=None):
    """(compiled loop, Python iteration) results and the number of compiled runs."""
    calls = []
    real = outer_loop.run

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(outer_loop, "run", counted)
    fast = solve(problem, warm_start=warm, options=options)
    n = len(calls)
    monkeypatch.setattr(outer_loop, "eligible", lambda *a: False)
    slow = solve(problem, warm_start=warm, options=options)
    assert len(calls) == n
    monkeypatch.undo()
    return fast, slow, n


def _same(a, b):
    assert (a.success, a.status, a.message) == (b.success, b.status, b.message)
    assert (a.outer_iterations, a.newton_iterations) == (b.outer_iterations,
                                                         b.newton_iterations)
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f
    assert (a.t_co, a.t_a, a.t_f, a.final_speed) == (b.t_co, b.t_a, b.t_f, b.final_speed)
    assert a.history == b.history
    assert len(a.outer_history) == len(b.outer_history)
    for x, y in zip(a.outer_history, b.outer_history):
        assert x.keys() == y.keys()
        for k in x:
            if isinstance(x[k], np.ndarray):
                assert np.array_equal(x[k], y[k]), k
            else:
                assert x[k] == y[k], k


def _problem(env, R0=None, V0=None, nodes=12):
    veh = fx.vehicle()
    r0, v0, m0 = veh.initial_state()
    return GuidanceProblem(veh, 0.0, r0 if R0 is None else R0, v0 if V0 is None else V0, m0,
                           True, env, nodes)


@pytest.mark.parametrize("env", [ATM, VAC], ids=["atmosphere", "vacuum"])
def test_cold_and_warm_solves_are_those_of_the_python_iteration(monkeypatch, env):
    p = _problem(env)
    fast, slow, n = _solve_both(monkeypatch, p)
    assert fast.success and n >= 2          # the x = 0 pre-phase and the main phase
    _same(fast, slow)
    # a warm re-solve from a nearby state: every iteration compiled from the first
    wf, ws, n = _solve_both(monkeypatch, _nearby(env), warm=fast)
    assert wf.success and n >= 1
    _same(wf, ws)


def _nearby(env):
    R0, V0, _ = fx.vehicle().initial_state()
    u = R0 / np.linalg.norm(R0)
    return _problem(env, R0 + 30.0 * u, V0 + 2.0 * u)


@pytest.mark.parametrize("options,end", [
    ({"max_outer_iterations": 12}, "outer loop not stationary after"),
    ({"max_newton_iterations": 1}, "Newton: iteration cap 1 reached"),
    # (the plain Eq. 42 filter at the warm gain diverges: an iterate below the US76 floor)
    ({"accelerate": False, "max_outer_iterations": 30}, "model evaluation failed (altitude:")],
    ids=["iteration-cap", "newton-cap", "model-error"])
def test_the_ends_of_the_loop_are_those_of_the_python_iteration(monkeypatch, options, end):
    # cold from the launch state and warm from a nearby one (compiled from its first
    # iteration): the loop ends at the cap, at the failed inner Newton or at the model
    # error inside the compiled loop as in the Python iteration
    warm = fx.launch_solution(True, 12)
    fast, slow, n = _solve_both(monkeypatch, _nearby(ATM), warm=warm, options=options)
    assert n >= 1 and not fast.success and end in fast.message
    _same(fast, slow)
    fast, slow, n = _solve_both(monkeypatch, _problem(ATM), options=options)
    _same(fast, slow)


def test_a_non_finite_residual_ends_the_loop_as_in_the_python_iteration(monkeypatch):
    # falling at 1 km/s from the ground, no Newton step (max_newton_iterations 0): the first
    # compiled iteration's residual is not finite (no iterate: the solve reports a failure
    # without a solution)
    R0, V0, _ = fx.vehicle().initial_state()
    u = R0 / np.linalg.norm(R0)
    p = _problem(ATM, R0, V0 - 1000.0 * u)
    warm = fx.launch_solution(True, 12)
    fast, slow, n = _solve_both(monkeypatch, p, warm=warm,
                                options={"max_newton_iterations": 0})
    assert n >= 1 and not fast.success
    assert fast.message.startswith("outer iteration 1: Newton: iteration cap 0 reached, "
                                   "residual inf")
    _same(fast, slow)


def test_models_with_python_steps_do_not_run_compiled(monkeypatch):
    # a wind model's terms need Python around the nodal kernel: every iteration of the
    # main phase runs in Python (the x = 0 pre-phase has no terms: compiled)
    env = Environment(atmosphere=True, gravity="inverse-square", wind="ksc")
    calls = []
    real = outer_loop.run
    monkeypatch.setattr(outer_loop, "run", lambda *a, **k: calls.append(a[6]) or real(*a, **k))
    r = solve(_problem(env))
    assert r.success and calls == [None]
