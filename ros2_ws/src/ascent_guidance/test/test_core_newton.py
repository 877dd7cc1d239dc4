"""Inner Newton (Sec. II.C): quadratic convergence to |Psi| <= 1e-12 from a near start, and
step-size regulation from a crude start (Q0 = 0)."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core.newton import newton  # noqa: E402
from ascent_guidance.core.outer import OuterState, inner_solve  # noqa: E402
from ascent_guidance.core.segments import build_segments  # noqa: E402
from ascent_guidance.core.terminal import Jump  # noqa: E402


def _fixed_nodes_problem(nodes=20):
    veh, sc, nv = fx.units()
    sol = fx.launch_solution(False, nodes)
    R0, V0, m0 = veh.initial_state()
    seg = build_segments(nv, 0.0, m0 / sc.m, True, False, sol.t_co / sc.t,
                         sol._data["counts"], nodes - 1)
    jump = Jump(nv, seg.m[seg.k_co], sol._data["lam_m_co"])
    lam_star = np.concatenate([sol.P0, -sol.Q0])
    return nv, seg, R0 / sc.r, V0 / sc.v, jump, lam_star


def test_quadratic_convergence_from_a_near_start():
    nv, seg, R0, V0, jump, lam_star = _fixed_nodes_problem()
    rng = np.random.default_rng(7)
    start = lam_star * (1.0 + 1e-3 * rng.standard_normal(6))
    st = OuterState(lam0=start, t_co=seg.t_co, lam_m_co=jump.lam_m, counts=seg.counts)
    nr = inner_solve(nv, seg, R0, V0, st, jump, max_iter=20, tol=1e-12)
    assert nr.ok and nr.history[-1] <= 1e-12, nr.history
    h = nr.history
    assert len(h) <= 6, h
    # quadratic: e_{k+1} <= C e_k^2 with one constant C for every step above the floor
    steps = [(h[i], h[i + 1]) for i in range(len(h) - 1) if h[i + 1] > 1e-14]
    C = [b / a ** 2 for a, b in steps]
    assert len(steps) >= 2 and max(C) < 50.0 * min(C) + 1e-300 and max(C) < 1e3, (h, C)
    # the solution is the one the full solve found (nodes fixed, same lambda_m)
    assert np.max(np.abs(nr.x - lam_star)) < 1e-9


def test_step_regulation_from_crude_start():
    nv, seg, R0, V0, jump, lam_star = _fixed_nodes_problem()
    one_r, d = fx.up_downrange(nv, R0)
    start = np.concatenate([np.sin(1.2) * one_r + np.cos(1.2) * d, np.zeros(3)])
    st = OuterState(lam0=start, t_co=seg.t_co, lam_m_co=jump.lam_m, counts=seg.counts)
    nr = inner_solve(nv, seg, R0, V0, st, jump, max_iter=40, tol=1e-12)
    assert nr.ok, nr.message
    assert np.max(np.abs(nr.x - lam_star)) < 1e-8
    # the regulated steps decrease the residual monotonically
    assert all(b < a for a, b in zip(nr.history, nr.history[1:]))


def test_newton_on_a_scalar_problem_and_failure_paths():
    r = newton(lambda x: (np.array([x[0] ** 2 - 2.0]), None),
               lambda x, aux: np.array([[2.0 * x[0]]]), [1.0], tol=1e-15)
    assert r.ok and abs(r.x[0] - np.sqrt(2.0)) < 1e-15
    r = newton(lambda x: (np.array([x[0] ** 2 + 1.0]), None),
               lambda x, aux: np.array([[2.0 * x[0]]]), [1.0], max_iter=50)
    assert not r.ok and r.message
    r = newton(lambda x: (np.array([x[0] - 1.0]), None), lambda x, aux: np.array([[1.0]]),
               [0.0], max_iter=0)
    assert not r.ok and r.iterations == 0


def test_compiled_inner_newton_is_the_python_iteration_bit_for_bit():
    """inner_solve runs the iteration of core.newton compiled with the compiled residual
    and Jacobian (core.inner); newton() runs the same code as Python with the propagation,
    Psi and the Jacobian called from Python: the same iterates, bit for bit, from a crude
    start (step regulation) and from a near one."""
    from ascent_guidance.core.terminal import psi
    from ascent_guidance.core.vacuum import propagate
    from ascent_guidance.core.variational import jacobian
    nv, seg, R0, V0, jump, lam_star = _fixed_nodes_problem()
    one_r, d = fx.up_downrange(nv, R0)

    def fun(x):
        tr = propagate(seg, R0, V0, x[:3], x[3:], coll=None, jump=jump)
        return psi(tr.R[-1], tr.V[-1], tr.P[-1], tr.W[-1], nv.r_fs, nv.plane_normal), tr

    def jac(x, tr):
        return jacobian(seg, tr, nv, jump)

    for start in (np.concatenate([np.sin(1.2) * one_r + np.cos(1.2) * d, np.zeros(3)]),
                  lam_star * (1.0 + 1e-4)):
        st = OuterState(lam0=start, t_co=seg.t_co, lam_m_co=jump.lam_m, counts=seg.counts)
        compiled = inner_solve(nv, seg, R0, V0, st, jump, max_iter=40, tol=1e-12)
        python = newton(fun, jac, start, max_iter=40, tol=1e-12)
        assert compiled.ok and python.ok, (compiled.message, python.message)
        assert compiled.iterations == python.iterations
        assert compiled.history == python.history
        assert np.array_equal(compiled.x, python.x)
        assert np.array_equal(compiled.residual, python.residual)
        assert np.array_equal(compiled.aux.P, python.aux.P)
        assert np.array_equal(compiled.aux.R, python.aux.R)


def test_python_newton_failure_messages_and_foreign_exceptions():
    def ok_jac(x, aux):
        return np.array([[1.0]])

    def raising(x):
        raise ValueError("below the model floor")
    r = newton(raising, ok_jac, [0.0])
    assert not r.ok and r.message == "residual failed: below the model floor"
    assert r.aux is None and np.all(np.isnan(r.residual))

    def singular(x, aux):
        raise np.linalg.LinAlgError("Singular matrix")
    r = newton(lambda x: (np.array([x[0] - 1.0]), None), singular, [0.0])
    assert not r.ok and r.message == "singular Jacobian: Singular matrix"
    r = newton(lambda x: (np.array([x[0] - 1.0]), None), lambda x, aux: np.array([[0.0]]),
               [0.0])
    assert not r.ok and r.message == "singular Jacobian: Matrix is singular to machine precision."
    # a non-finite start residual that does not raise: the iteration runs (as before)
    r = newton(lambda x: (np.array([np.nan]), "start"), ok_jac, [0.0])
    assert not r.ok and r.message == "non-finite Newton step" and r.aux == "start"
    r = newton(lambda x: (np.array([np.inf]), "start"), ok_jac, [0.0], max_iter=0)
    assert not r.ok and r.message.startswith("iteration cap 0 reached, residual inf")
    r = newton(lambda x: (np.array([x[0] - 1.0]), None), ok_jac, [0.0], max_iter=-1)
    assert not r.ok and r.iterations == -1 and r.history == [1.0]
    assert all(type(h) is float for h in newton(lambda x: (np.array([x[0] ** 2 - 2.0]), None),
                                               lambda x, aux: np.array([[2.0 * x[0]]]),
                                               [1.0]).history)
    r = newton(lambda x: (np.array([x[0] - 1.0]), None), lambda x, aux: np.array([[np.nan]]),
               [0.0])
    assert not r.ok and r.message == "non-finite Newton step"

    def buggy(x, aux):
        raise TypeError("a programming error")
    with pytest.raises(TypeError, match="a programming error"):
        newton(lambda x: (np.array([x[0] - 1.0]), None), buggy, [0.0])
    # a Jacobian of the wrong shape is a programming error too (raised by the step)
    with pytest.raises(Exception) as exc:
        newton(lambda x: (np.array([x[0] - 1.0]), None), lambda x, aux: np.array([1.0]), [0.0])
    assert not isinstance(exc.value, (ValueError, FloatingPointError, np.linalg.LinAlgError))
