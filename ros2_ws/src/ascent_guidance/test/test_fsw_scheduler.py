"""fsw.scheduler: the paper's loop timing (Sec. IV), hold on failure, terminal hold.

The solver is replaced by an analytic stand-in whose body axis is a known function of time,
so the expectations (which solves and commands happen when, and what they contain) are
independent of the HG core; the real core is flown in tests/closed_loop.
"""
import math

import numpy as np
import pytest

from ascent_guidance.fsw import (FswConfigError, GuidanceConfig, GuidanceMode,
                                 GuidanceScheduler, NavEstimate, shortest_arc_quaternion)
from vehicle_sim.vehicle import load_vehicle

S = 1_000_000_000


class _Result:
    def __init__(self, t0, t_f, ok=True):
        self.success, self.message, self.t0, self.t_f = ok, "ok" if ok else "no", t0, t_f
        self.t_co = self.t_a = None
        self.newton_iterations = self.outer_iterations = 3

    def body_axis(self, t):
        a = 0.01 * t + self.t0 * 1e-3          # a different profile per solve
        return np.array([math.cos(a), math.sin(a), 0.0])


class _Solver:
    def __init__(self, t_f=100.0, fail_at=()):
        self.calls, self.t_f, self.fail_at = [], t_f, set(fail_at)

    def __call__(self, t0, R0, V0, m0, rl10_on, warm):
        self.calls.append((t0, warm))
        return _Result(t0, self.t_f, ok=round(t0) not in self.fail_at)


def _same(a, b):
    """Equal up to the re-normalisation of a unit vector (a few ulp)."""
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)


def _nav(t_ns):
    return NavEstimate(t_ns, t_ns, np.array([6.4e6, 0, 0]), np.zeros(3), 1e5, True, True, 0, 0)


def _fly(sched, t_end_s, period_ns=S // 10):
    out = [sched.prelaunch()]
    for k in range(1, int(t_end_s * S // period_ns) + 1):
        out.append(sched.step(k * period_ns, _nav(k * period_ns)))
    return out


def test_launch_solution_resolves_every_10_s_commands_every_1_s():
    solver = _Solver()
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=solver)
    out = _fly(sched, 45.0)
    assert [c[0] for c in solver.calls] == [0.0, 10.0, 20.0, 30.0, 40.0]
    assert solver.calls[0][1] is None                          # cold launch solve
    assert all(w is not None for _, w in solver.calls[1:])     # warm starts
    cmds = [o.command for o in out if o.command is not None]
    assert [c.t_ns for c in cmds] == [k * S for k in range(46)]
    assert all(c.mode == GuidanceMode.CLOSED_LOOP for c in cmds)
    c = cmds[23]                                    # t = 23: solution of t0 = 20, id 3
    assert c.solution_id == 3 and c.solution_age == pytest.approx(3.0)
    _same(c.body_axis, _Result(20.0, 100.0).body_axis(23.5))


def test_step_is_idempotent_per_time():
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=_Solver())
    sched.prelaunch()
    a = sched.step(10 * S, _nav(10 * S))
    b = sched.step(10 * S, _nav(10 * S))
    assert a.solution is not None and a.command is not None
    assert b.solution is None and b.command is None


def test_open_loop_never_resolves():
    solver = _Solver()
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(closed_loop=False), solver=solver)
    out = _fly(sched, 30.0)
    assert len(solver.calls) == 1
    modes = {o.command.mode for o in out if o.command is not None}
    assert modes == {GuidanceMode.OPEN_LOOP}


def test_failed_solve_holds_the_last_solution():
    solver = _Solver(fail_at={20})
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=solver)
    out = _fly(sched, 31.0)
    cmds = {o.command.t_ns // S: o.command for o in out if o.command is not None}
    sols = [o.solution for o in out if o.solution is not None]
    assert [s.success for s in sols] == [True, True, False, True]
    assert cmds[20].mode == GuidanceMode.HOLD_LAST_SOLUTION and cmds[20].solution_id == 2
    _same(cmds[25].body_axis, _Result(10.0, 100.0).body_axis(25.5))
    assert cmds[30].mode == GuidanceMode.CLOSED_LOOP and cmds[30].solution_id == 4


def test_exception_in_solver_is_a_failed_solve_not_a_crash():
    def boom(*a):
        raise ValueError("altitude out of range\nsecond line")
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=boom)
    out = sched.prelaunch()
    assert not out.solution.success and "altitude out of range" in out.solution.message
    assert "\n" not in out.solution.message
    assert out.command.mode == GuidanceMode.NO_SOLUTION
    np.testing.assert_allclose(out.command.body_axis, [1.0, 0.0, 0.0])   # up on the pad


def test_terminal_hold_near_meco_and_after_t_f():
    solver = _Solver(t_f=36.0)
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(terminal_time_to_go_s=8.0),
                              solver=solver)
    out = _fly(sched, 40.0)
    # t = 30: time-to-go 6 s < 8 s -> no re-solve
    assert [c[0] for c in solver.calls] == [0.0, 10.0, 20.0]
    cmds = {o.command.t_ns // S: o.command for o in out if o.command is not None}
    assert cmds[29].mode == GuidanceMode.CLOSED_LOOP
    assert all(cmds[t].mode == GuidanceMode.TERMINAL_HOLD for t in range(30, 41))
    r = _Result(20.0, 36.0)
    _same(cmds[33].body_axis, r.body_axis(33.5))
    for t in (36, 38, 40):                                   # after t_f: the axis at t_f
        _same(cmds[t].body_axis, r.body_axis(36.0))


def test_command_sample_start_is_the_literal_primer_at_t():
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(command_sample="start"),
                              solver=_Solver())
    out = _fly(sched, 5.0)
    c = [o.command for o in out if o.command is not None][3]
    _same(c.body_axis, _Result(0.0, 100.0).body_axis(3.0))


def test_quaternion_rotates_x_onto_the_body_axis():
    rng = np.random.default_rng(0)
    for b in list(rng.normal(size=(20, 3))) + [np.array([-1.0, 0, 0]), np.array([1.0, 0, 0])]:
        b = b / np.linalg.norm(b)
        x, y, z, w = shortest_arc_quaternion(b)
        # independent: rotation matrix of a unit quaternion, first column = R 1_x
        col = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
        np.testing.assert_allclose(col, b, atol=1e-12)
        assert math.isclose(x * x + y * y + z * z + w * w, 1.0, rel_tol=1e-12)


@pytest.mark.parametrize("kw,field", [({"nodes": 3}, "nodes"), ({"resolve_period_s": 10.5},
                                      "resolve_period_s"), ({"gravity": "flat"}, "gravity"),
                                      ({"closed_loop": 1}, "closed_loop"),
                                      ({"command_sample": "end"}, "command_sample")])
def test_bad_guidance_config_one_line(kw, field):
    with pytest.raises(FswConfigError) as ei:
        GuidanceConfig(**kw)
    assert f"GuidanceConfig.{field}" in str(ei.value) and "\n" not in str(ei.value)


# ---- in-flight engine estimation (fsw.engine_estimator wired into the scheduler) --------
def _engine_flight(k_truth, t_end_s, **cfg):
    """A stand-in vehicle (no exit-area pressure term, air at rest relative to it: A = 0)
    whose accelerometer reads k_truth T_vac / m along the last commanded axis (Eq. 1); the
    solver factory records the vehicle of every solve."""
    import dataclasses
    veh = dataclasses.replace(load_vehicle(), Ae1=0.0, Ae2=0.0)
    built = []

    def factory(v):
        solver = _Solver()
        built.append((v, solver))
        return solver

    sched = GuidanceScheduler(veh, GuidanceConfig(**cfg), solver_factory=factory)
    axis = sched.prelaunch().command.body_axis
    for k in range(1, int(t_end_s * 10) + 1):
        t_ns = k * S // 10
        R = (veh.r_e + 3000.0 + 10.0 * k) * np.array([1.0, 0.0, 0.0])
        V = np.cross(veh.omega_vec, R)
        m = veh.m0 - 100.0 * k
        f = (k_truth * (veh.T1 + veh.T2) / m) * axis
        out = sched.step(t_ns, NavEstimate(t_ns, t_ns, R, V, m, True, True, 0.0, 0.0, f, 0.0))
        if out.command is not None:
            axis = out.command.body_axis       # the vehicle holds it until the next one
    return veh, sched, built


def test_scheduler_feeds_the_estimator_and_solves_with_the_scaled_vehicle():
    veh, sched, built = _engine_flight(0.965, 30.0, engine_min_samples=20)
    e = sched.engine_estimate
    assert e.samples == 300 and e.available and e.k == pytest.approx(0.965, rel=1e-13)
    # factory(nominal) at construction, then one scaled solver per solve after t = 2 s
    assert built[0][0] is veh and [c[0] for c in built[0][1].calls] == [0.0]
    scaled = built[1:]
    assert [c[0] for _, s in scaled for c in s.calls] == [10.0, 20.0, 30.0]
    for v, _ in scaled:
        assert v.T1 == pytest.approx(0.965 * veh.T1, rel=1e-13)
        assert v.T1 / v.c1 == pytest.approx(veh.T1 / veh.c1, rel=1e-13)   # same mass flow
    assert sched.solve_engine_k[1] == 1.0
    assert sched.solve_engine_k[2] == pytest.approx(0.965, rel=1e-13)


def test_estimator_off_or_within_the_dead_band_keeps_the_nominal_engines():
    _, sched, built = _engine_flight(0.965, 25.0, engine_estimation=False)
    assert sched.engine_estimate is None and len(built) == 1
    assert len(built[0][1].calls) == 3                  # 0, 10, 20 s: all nominal
    _, sched, built = _engine_flight(0.999, 25.0)       # |k - 1| below engine_min_deviation
    assert sched.engine_estimate.k == pytest.approx(0.999, rel=1e-13)
    assert len(built) == 1 and set(sched.solve_engine_k.values()) == {1.0}


def test_a_solver_with_for_vehicle_is_its_own_factory():
    """As the guidance node passes core_solver(...): solver.for_vehicle builds the scaled one."""
    import dataclasses
    veh = dataclasses.replace(load_vehicle(), Ae1=0.0, Ae2=0.0)
    nominal, scaled = _Solver(), []

    def for_vehicle(v):
        scaled.append(v)
        return _Solver()

    nominal.for_vehicle = for_vehicle
    sched = GuidanceScheduler(veh, GuidanceConfig(engine_min_samples=5), solver=nominal)
    axis = sched.prelaunch().command.body_axis
    for k in range(1, 101):
        t_ns = k * S // 10
        R = (veh.r_e + 3000.0) * np.array([1.0, 0.0, 0.0])
        f = (0.97 * (veh.T1 + veh.T2) / veh.m0) * axis
        out = sched.step(t_ns, NavEstimate(t_ns, t_ns, R, np.cross(veh.omega_vec, R), veh.m0,
                                           True, True, 0.0, 0.0, f, 0.0))
        axis = out.command.body_axis if out.command is not None else axis
    assert len(nominal.calls) == 1 and len(scaled) == 1
    assert scaled[0].T2 == pytest.approx(0.97 * veh.T2, rel=1e-13)


# ---- retry of a failed solve (cold, nodes + 1) -----------------------------------------
def _retry_sched(fail_nodes, **cfg):
    built = []

    def factory(v, cn_scale=1.0, nodes=None, retry=False):
        n = 12 if nodes is None else nodes
        solver = _Solver(fail_at=range(1, 1000) if n in fail_nodes else ())
        built.append((n, solver))
        return solver

    factory.accepts_model_options = True
    return GuidanceScheduler(load_vehicle(), GuidanceConfig(**cfg), solver_factory=factory), built


def test_a_failed_resolve_is_retried_cold_with_one_more_node():
    sched, built = _retry_sched({12})
    _fly(sched, 10.0)
    rec = sched.solutions[1]
    assert rec.success and rec.solution_id == 2 and sched.solution is rec
    assert rec.message.startswith("retry cold with 13 nodes: ok (first attempt: no)")
    (n12, first), (n13, retry) = built[0], built[1]
    assert (n12, n13) == (12, 13)
    assert first.calls[1][1] is not None          # the first attempt was warm started
    assert retry.calls == [(10.0, None)]          # the retry is cold, at the same t0
    assert sched.solve_retries == {2: 13}
    assert sched.engine_summary()["retries"] == {"2": 13}


def test_a_failed_retry_holds_and_retry_off_does_not_retry():
    sched, built = _retry_sched({12, 13})
    _fly(sched, 10.0)
    assert not sched.solutions[1].success and sched.solution.solution_id == 1
    assert "(first attempt: no)" in sched.solutions[1].message
    sched, built = _retry_sched({12}, retry_failed_solve=False)
    _fly(sched, 10.0)
    assert not sched.solutions[1].success and len(built) == 1 and sched.solve_retries == {}


def test_a_factory_without_nodes_is_never_asked_for_a_retry():
    solver = _Solver(fail_at=[10])
    solver.for_vehicle = lambda v: _Solver()      # no accepts_model_options
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=solver)
    _fly(sched, 10.0)
    assert not sched.solutions[1].success and sched.solve_retries == {}


def _stub_estimates(sched, s_n=1.2, j=1.01):
    from types import SimpleNamespace
    from ascent_guidance.fsw.aero_estimator import AeroEstimate
    from ascent_guidance.fsw.engine_estimator import EngineEstimate
    sched.aero = SimpleNamespace(estimate=AeroEstimate(s_n, 50, True), update=lambda *a: None)
    sched.engine = SimpleNamespace(
        estimate=EngineEstimate(1.0, 50, False, True, 0, j, True), update=lambda *a: None)


def test_old_style_factory_gets_no_aero_scale_and_never_raises():
    """A factory(vehicle) without accepts_model_options: the aero estimate is not used (s = 1
    recorded), the mass-flow factor is (a scaled vehicle), and nothing escapes step()."""
    built = []

    def factory(v):
        built.append(v)
        return _Solver()

    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver_factory=factory)
    _stub_estimates(sched)
    _fly(sched, 20.0)
    assert set(sched.solve_cn_scale.values()) == {1.0}
    assert sched.solve_mass_flow_factor[2] == 1.01 and all(s.success for s in sched.solutions)
    assert built[-1].isp1 == pytest.approx(1.01 * load_vehicle().isp1, rel=1e-15)


def test_plain_solver_records_the_nominal_model():
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=_Solver())
    _stub_estimates(sched)
    _fly(sched, 10.0)
    assert sched.solve_mass_flow_factor == {1: 1.0, 2: 1.0}
    assert sched.solve_engine_k == {1: 1.0, 2: 1.0} and sched.solve_cn_scale == {1: 1.0, 2: 1.0}


def test_axis_of_a_delayed_sample_is_the_command_before_its_source_time():
    sched = GuidanceScheduler(load_vehicle(), GuidanceConfig(), solver=_Solver())
    _fly(sched, 3.0)
    cmds = {c.t_ns: c.body_axis for c in sched.commands}
    _same(sched._axis_at(int(1.5 * S)), cmds[S])       # commanded at 1 s, held to 2 s
    _same(sched._axis_at(2 * S), cmds[S])              # a command at t acts after the sample
    _same(sched._axis_at(int(2.1 * S)), cmds[2 * S])
