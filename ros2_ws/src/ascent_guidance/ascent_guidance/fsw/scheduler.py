"""Guidance scheduler: the paper's closed loop (Calise, Melamed & Lee 1998, Sec. IV).

* Launch solution before lift-off (:meth:`GuidanceScheduler.prelaunch`): a cold HG solve at
  t = 0 from the pad state (``vehicle.initial_state()``), "this can be performed prior to
  launch"; it gives the command at t = 0.
* Closed loop (Table 2): every ``resolve_period_s`` (10 s) of sim time a re-solve from the
  latest navigation estimate, warm started from the solution in use; open loop (Table 1):
  the launch solution is flown with no re-solves.
* Every ``command_period_s`` (1 s) an attitude command, the unit primer 1_p propagated
  from the solution in use (``result.body_axis``, Eq. 17), held until the next command;
  sampled at the middle of the hold interval by default (``command_sample``).
* A failed solve keeps the last converged solution (mode HOLD_LAST_SOLUTION; the paper,
  Sec. V: "a full open-loop guidance solution ... is always available from the last update").
* Every navigation estimate passes the :class:`~.nav_gate.NavGate` (:meth:`offer_nav`, or
  the ``nav`` argument of :meth:`step`): NaN/inf/absurd, stale, duplicated and out-of-order
  estimates are rejected with a one-line reason. While no usable estimate is in hand
  (rejected, or the last good one older than ``nav_max_age_s``) the re-solves are skipped
  and the commands say HOLD_LAST_SOLUTION (closed loop); at the first usable estimate after
  a skipped re-solve guidance re-solves at once, off the 10 s grid, and goes back to
  CLOSED_LOOP when it converges.
* Restart in flight (:meth:`resume`, a guidance process restarted mid-ascent): no launch
  solution; the first usable estimate gets a cold solve (no warm start) at once; no command
  is issued before it (the vehicle keeps the last command it received).
* In-flight engine estimation (``engine_estimation``, :mod:`.engine_estimator`): every
  accepted navigation estimate (the gate's verdict ok) stamped after the first command is
  given, with the body axis of the last command (what the vehicle held while the sample was
  taken; at t = 0 the SIL simulator still holds the pad attitude), to the thrust-efficiency
  estimator; every solve after its estimate k is available (and differs from 1 by at least
  ``engine_min_deviation``, a dead band above the estimator's bias) uses the vehicle scaled by k
  (:func:`~.engine_estimator.scaled_vehicle`, same mass flow, thrust and Isp times k), the
  launch solution and earlier solves the nominal one. The offline runner and the guidance
  node offer the same estimates in the same order (before the step at their stamp), so k and
  the solves are the same floats in SIL and offline.
* In-flight normal-force estimation (``aero_estimation``, :mod:`.aero_estimator`): the same
  accepted estimates (and body axis) feed the normal-force scale s_N; every solve after it is
  available (outside the dead band ``aero_min_deviation``) uses C_N times s_N.
* A solve that fails is retried once at once, cold, with ``nodes + 1`` collocation nodes and
  a Newton cap 3 x the core's (``retry_failed_solve``, :func:`core_solver`; the message
  says so and keeps the first attempt's reason; a configured cap is kept): at
  some states the outer loop cycles for one node count and not for its neighbours (campaign
  seed 0 run 994, 40 s: 12 nodes not stationary after 145 outer iterations, 11 and 13
  converge in 30 and 33). The next re-solve is warm started from the retried solution at
  ``nodes`` again. A failed retry keeps the last solution, as any failure.
* Once the solution's time-to-go t_f - t falls below ``terminal_time_to_go_s`` re-solving
  stops (mode TERMINAL_HOLD, the primer is still propagated); after t_f the last axis
  (body_axis(t_f)) is held.

:meth:`step` is idempotent per sim time: calling it twice for the same t does nothing the
second time, so the ROS node may call it from both of its timers in any order and the
offline runner calls it once per sync; both see the same sequence of operations.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Callable

import numpy as np

from .attitude import shortest_arc_quaternion, unit
from .config import GuidanceConfig
from .aero_estimator import AeroEstimate, AeroEstimator
from .engine_estimator import EngineEstimate, EngineEstimator, scaled_vehicle
from .errors import FswConfigError
from .nav_gate import NavGate, NavGateConfig, NavVerdict
from .navigation import NavEstimate
from .simtime import ns_to_s


class GuidanceMode(IntEnum):
    """Values of ``ascent_msgs/AttitudeCommand.mode``."""

    CLOSED_LOOP = 0
    OPEN_LOOP = 1
    HOLD_LAST_SOLUTION = 2
    NO_SOLUTION = 3
    TERMINAL_HOLD = 4


@dataclass(frozen=True)
class CommandRecord:
    """One attitude command (fields of ``ascent_msgs/AttitudeCommand``)."""

    t_ns: int
    body_axis: np.ndarray                       # unit 1_b, launch inertial frame
    quaternion: tuple[float, float, float, float]  # (x, y, z, w), shortest arc from x axis
    mode: GuidanceMode
    solution_id: int                            # 0: none
    solution_age: float                         # t - t0 of the solution in use [s] (nan: none)


@dataclass(frozen=True)
class SolutionRecord:
    """One solve (fields of ``ascent_msgs/GuidanceSolution``); ``result`` is the core object."""

    solution_id: int
    t0_ns: int
    success: bool
    message: str
    newton_iterations: int
    outer_iterations: int
    residual_norm: float
    t_co: float
    t_a: float
    t_f: float
    final_speed: float
    R_f: np.ndarray
    V_f: np.ndarray
    m_f: float
    P0: np.ndarray
    Q0: np.ndarray
    terminal_residuals: np.ndarray            # (6,)
    solve_time: float                         # wall clock [s]; never used by the physics
    result: Any = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class StepOutput:
    command: CommandRecord | None = None
    solution: SolutionRecord | None = None


def _f(x, default=math.nan) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return default
    return v


def _v(x, n=3) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float).reshape(n)
    except (TypeError, ValueError):
        return np.full(n, np.nan)
    return a.copy()


RETRY_NEWTON_FACTOR = 3   # a retry's Newton cap: this times the core's default


def core_solver(vehicle, config: GuidanceConfig, cn_scale: float = 1.0,
                nodes: int | None = None, retry: bool = False) -> Callable:
    """The HG core as ``solve(t0, R0, V0, m0, rl10_on, warm_start) -> GuidanceResult``;
    ``solve.problem(t0, R0, V0, m0, rl10_on)`` the GuidanceProblem it solves;
    ``solve.for_vehicle(v, cn_scale=1.0, nodes=None, retry=False)`` is the same solver for
    another vehicle (the engine-scaled one), C_N scale of guidance's aero model
    (``Environment.cn_scale``) and node count (None: ``config.nodes``).
    In-flight solves (t0 > 0) get ``config.resolve_max_newton_iterations`` if it is >= 0;
    ``retry`` (the retry of a failed solve): otherwise RETRY_NEWTON_FACTOR times the core's
    default cap (campaign seed 0 run 626 at 10 s needed 31-60 iterations in the cold retry
    before warm re-solves filtered with SolveOptions.warm_x_max; kept as the margin)."""
    from ascent_guidance.core import Environment, GuidanceProblem, SolveOptions, solve  # lazy

    env = Environment(atmosphere=config.atmosphere, gravity=config.gravity, wind=config.wind,
                      cn_scale=cn_scale)
    cap = config.resolve_max_newton_iterations
    if cap < 0 and retry:
        cap = RETRY_NEWTON_FACTOR * SolveOptions().max_newton_iterations
    inflight = SolveOptions(max_newton_iterations=cap) if cap >= 0 else None

    def _problem(t0, R0, V0, m0, rl10_on):
        return GuidanceProblem(vehicle, t0, R0, V0, m0, rl10_on, env, n_nodes)

    def _solve(t0, R0, V0, m0, rl10_on, warm_start):
        return solve(_problem(t0, R0, V0, m0, rl10_on), warm_start=warm_start,
                     options=inflight if (t0 > 0.0 or retry) else None)

    n_nodes = config.nodes if nodes is None else int(nodes)
    _solve.problem = _problem          # the GuidanceProblem of a call (paper_replay)
    _solve.for_vehicle = _factory(config)
    return _solve


def _factory(config: GuidanceConfig) -> Callable:
    """``factory(vehicle, cn_scale=1.0, nodes=None, retry=False)`` -> :func:`core_solver`."""
    def factory(v, cn_scale=1.0, nodes=None, retry=False):
        return core_solver(v, config, cn_scale, nodes, retry)
    factory.accepts_model_options = True
    return factory


class GuidanceScheduler:
    """Launch solution, periodic re-solves and 1 s commands (see the module docstring).

    ``solver``: ``solve(t0, R0, V0, m0, rl10_on, warm_start)`` for the nominal vehicle
    (default: the HG core); ``solver_factory(vehicle) -> solver`` builds one for another
    vehicle (the engine-scaled one; a factory with ``accepts_model_options = True`` also takes
    ``cn_scale=`` and ``nodes=``: the aero estimate and the retry; without it guidance keeps
    the nominal aero model and never retries; default: ``solver.for_vehicle`` if it has one, as
    :func:`core_solver`'s do, the HG core when ``solver`` is not given; else none: then k is
    estimated and logged but every solve uses ``solver``).
    """

    def __init__(self, vehicle, config: GuidanceConfig | None = None,
                 solver: Callable | None = None,
                 solver_factory: Callable | None = None) -> None:
        self.vehicle = vehicle
        self.config = config if config is not None else GuidanceConfig()
        if not isinstance(self.config, GuidanceConfig):
            raise FswConfigError("GuidanceScheduler.config: expected a GuidanceConfig")
        cfg = self.config
        if solver_factory is None and solver is None:
            solver_factory = _factory(cfg)
        elif solver_factory is None:
            solver_factory = getattr(solver, "for_vehicle", None)
        self._solver_factory = solver_factory
        self._solve_fn = solver if solver is not None else solver_factory(vehicle)
        self.engine: EngineEstimator | None = None
        if cfg.engine_estimation:
            self.engine = EngineEstimator(
                vehicle, cfg.engine_max_dynamic_pressure_pa, cfg.engine_min_samples,
                cfg.engine_accel_margin, cfg.engine_max_deviation, wind=cfg.wind,
                min_mass_burnt_kg=cfg.engine_min_mass_burnt_kg)
        self._first_cmd_ns: int | None = None   # stamp of the first command issued
        self.solve_engine_k: dict[int, float] = {}   # solution_id -> k it was solved with
        self.aero: AeroEstimator | None = None
        if cfg.aero_estimation:
            self.aero = AeroEstimator(
                vehicle, cfg.aero_min_dynamic_pressure_pa, cfg.aero_min_normal_force_n,
                cfg.aero_memory_s, cfg.aero_min_samples, cfg.aero_max_deviation,
                cfg.aero_min_altitude_m, wind=cfg.wind)
        self.solve_cn_scale: dict[int, float] = {}   # solution_id -> C_N scale solved with
        self.solve_retries: dict[int, int] = {}      # solution_id -> nodes of its retry
        self.solve_mass_flow_factor: dict[int, float] = {}   # solution_id -> j solved with
        self._solution: SolutionRecord | None = None   # last converged solution (in use)
        self._last_failed = False
        self._terminal = False
        self._next_id = 1
        self._next_cmd_ns: int | None = None
        self._next_solve_ns: int | None = None
        self._done_ns: int | None = None
        self._last_axis = unit(vehicle.initial_state()[0])  # on the pad: body x axis up
        self._axis_history: deque = deque(maxlen=16)    # (t_ns, axis) of the last commands
        self.gate = NavGate(vehicle, NavGateConfig(max_age_s=self.config.nav_max_age_s))
        self._offered: NavEstimate | None = None
        self._nav_hold = False          # closed loop without a usable estimate
        self._solve_when_usable = False  # a re-solve was skipped (or resume): solve at once
        self._resumed = False           # started in flight: no command before a solution
        self.solutions: list[SolutionRecord] = []
        self.commands: list[CommandRecord] = []

    # ---- public -----------------------------------------------------------------------
    @property
    def solution(self) -> SolutionRecord | None:
        """The solution in use (last converged), or None."""
        return self._solution

    @property
    def started(self) -> bool:
        return self._done_ns is not None

    def prelaunch(self) -> StepOutput:
        """Cold launch solve at t = 0 from the pad state and the command for t = 0."""
        if self._done_ns is not None:
            raise FswConfigError("GuidanceScheduler.prelaunch: already called")
        R0, V0, m0 = self.vehicle.initial_state()
        sol = self._run_solve(0, R0, V0, m0, True, warm=None)
        cmd = self._command(0)
        cfg = self.config
        self._next_cmd_ns = cfg.command_period_ns
        self._next_solve_ns = cfg.resolve_period_ns if cfg.closed_loop else None
        self._done_ns = 0
        return StepOutput(cmd, sol)

    def resume(self, t_ns: int) -> None:
        """Start in flight at sim time t_ns (a restarted guidance process): no launch solve;
        the first usable navigation estimate gets a cold solve at once (see the module)."""
        if self._done_ns is not None:
            raise FswConfigError("GuidanceScheduler.resume: already started")
        t_ns = int(t_ns)
        if t_ns < 0:
            raise FswConfigError(f"GuidanceScheduler.resume: t_ns {t_ns} out of range [0, inf)")
        cfg = self.config
        k = t_ns // cfg.command_period_ns + 1
        self._next_cmd_ns = k * cfg.command_period_ns
        self._next_solve_ns = ((t_ns // cfg.resolve_period_ns + 1) * cfg.resolve_period_ns
                               if cfg.closed_loop else None)
        self._solve_when_usable = True
        self._resumed = True
        self._done_ns = t_ns

    def offer_nav(self, est: NavEstimate, now_ns: int) -> NavVerdict:
        """Screen one navigation estimate at sim time now_ns (see :class:`NavGate`)."""
        self._offered = est
        verdict = self.gate.offer(est, int(now_ns))
        if (verdict.accepted and self._first_cmd_ns is not None
                and est.source_t_ns > self._first_cmd_ns):
            # strictly after the first command (at the first command's own time the simulator
            # node may still hold the pad attitude): the sample was taken holding the last
            # command issued strictly before its source time (a command at t is applied
            # after the sample at t; with navigation latency that is not the last command)
            axis = self._axis_at(est.source_t_ns)
            if self.engine is not None:
                self.engine.update(est, axis)
            if self.aero is not None:
                self.aero.update(est, axis)
        return verdict

    def _axis_at(self, t_ns: int) -> np.ndarray:
        """Body axis commanded last strictly before t_ns (the last command if none newer)."""
        for t_cmd, axis in reversed(self._axis_history):
            if t_cmd < t_ns:
                return axis
        return self._axis_history[0][1] if self._axis_history else self._last_axis

    @property
    def engine_estimate(self) -> EngineEstimate | None:
        """The thrust-efficiency estimate now (None: estimation off)."""
        return self.engine.estimate if self.engine is not None else None

    @property
    def aero_estimate(self) -> AeroEstimate | None:
        """The normal-force scale estimate now (None: estimation off)."""
        return self.aero.estimate if self.aero is not None else None

    def engine_summary(self) -> dict:
        """JSON-able summary for the flight log: the estimates, the k and the C_N scale of
        every solve (``aero``)."""
        e = self.engine_estimate
        out = {"enabled": e is not None,
               "solve_k": {str(k): v for k, v in sorted(self.solve_engine_k.items())}}
        if e is not None:
            out.update(k=e.k, samples=e.samples, rejected=e.rejected, held=e.held,
                       available=e.available, mass_flow_factor=e.mass_flow_factor,
                       mass_flow_available=e.mass_flow_available,
                       solve_mass_flow_factor={str(i): v for i, v in
                                               sorted(self.solve_mass_flow_factor.items())})
        a = self.aero_estimate
        out["aero"] = {"enabled": a is not None,
                       "solve_cn_scale": {str(k): v for k, v in
                                          sorted(self.solve_cn_scale.items())}}
        if a is not None:
            out["aero"].update(s_n=a.s_n, samples=a.samples, rejected=a.rejected,
                               available=a.available)
        out["retries"] = {str(k): v for k, v in sorted(self.solve_retries.items())}
        return out

    def due(self, t_ns: int) -> bool:
        """True if :meth:`step` at t_ns would solve or command."""
        if self._done_ns is None or t_ns <= self._done_ns:
            return False
        return (t_ns >= self._next_cmd_ns
                or (self._next_solve_ns is not None and t_ns >= self._next_solve_ns))

    def step(self, t_ns: int, nav: NavEstimate | None) -> StepOutput:
        """Everything due at sim time t_ns (re-solve, then command); idempotent per t_ns."""
        if self._done_ns is None:
            raise FswConfigError("GuidanceScheduler.step: call prelaunch() first")
        t_ns = int(t_ns)
        if t_ns <= self._done_ns:
            return StepOutput()
        cfg = self.config
        if nav is not None and nav is not self._offered:
            self.offer_nav(nav, t_ns)
        usable = self.gate.usable(t_ns)
        self._nav_hold = bool(cfg.closed_loop and usable is None)
        sol = None
        periodic = self._next_solve_ns is not None and t_ns >= self._next_solve_ns
        if periodic:
            while self._next_solve_ns <= t_ns:
                self._next_solve_ns += cfg.resolve_period_ns
        if periodic or (self._solve_when_usable and usable is not None
                        and self._next_solve_ns is not None):
            t = ns_to_s(t_ns)
            if (self._solution is not None
                    and self._solution.t_f - t < cfg.terminal_time_to_go_s):
                self._terminal = True
                self._next_solve_ns = None      # near MECO: no more re-solves
            elif usable is None:
                why = self.gate.why_unusable(t_ns)
                sol = self._failed(t_ns, f"navigation unusable ({why}): solve skipped")
                self._solve_when_usable = True
            else:
                warm = self._solution.result if self._solution is not None else None
                sol = self._run_solve(usable.t_ns, usable.R, usable.V, usable.m,
                                      usable.rl10_on, warm)
                self._solve_when_usable = False
        cmd = None
        if t_ns >= self._next_cmd_ns:
            while self._next_cmd_ns <= t_ns:
                self._next_cmd_ns += cfg.command_period_ns
            if self._solution is not None or not self._resumed:
                cmd = self._command(t_ns)   # resumed without a solution: the vehicle holds
        self._done_ns = t_ns
        return StepOutput(cmd, sol)

    # ---- internals --------------------------------------------------------------------
    def _failed(self, t0_ns: int, message: str, result=None, solve_time=0.0) -> SolutionRecord:
        rec = _record(self._next_id, t0_ns, False, message, result, solve_time)
        self._next_id += 1
        self._last_failed = True
        self.solutions.append(rec)
        return rec

    def _model_now(self) -> tuple[Any, float, float, float]:
        """The vehicle of the next solve (engine-scaled by k and j), its k, its mass-flow
        factor j and its C_N scale (1.0 each: nominal)."""
        if self._solver_factory is None:
            return self.vehicle, 1.0, 1.0, 1.0
        cfg = self.config
        e, a = self.engine_estimate, self.aero_estimate
        k = j = 1.0
        if e is not None and e.available and abs(e.k - 1.0) >= cfg.engine_min_deviation:
            k = e.k
        if (e is not None and e.mass_flow_available
                and abs(e.mass_flow_factor - 1.0) >= cfg.engine_min_mass_flow_deviation):
            j = e.mass_flow_factor
        s = 1.0
        if (a is not None and a.available and abs(a.s_n - 1.0) >= cfg.aero_min_deviation
                and self._factory_takes_options):
            s = a.s_n           # (a factory without the keywords builds nominal-aero solvers)
        scaled = k != 1.0 or j != 1.0
        return (scaled_vehicle(self.vehicle, k, j) if scaled else self.vehicle), k, j, s

    @property
    def _factory_takes_options(self) -> bool:
        """The solver factory takes cn_scale=, nodes=, retry= (:func:`_factory`)."""
        return bool(getattr(self._solver_factory, "accepts_model_options", False))

    def _solver_for(self, veh, s: float, nodes: int | None = None) -> Callable:
        """The solver for vehicle ``veh`` and C_N scale ``s``; ``nodes``: the retry's."""
        if nodes is not None:
            return self._solver_factory(veh, cn_scale=s, nodes=nodes, retry=True)
        if veh is self.vehicle and s == 1.0:
            return self._solve_fn
        return self._solver_factory(veh) if s == 1.0 else self._solver_factory(veh, cn_scale=s)

    def _attempt(self, build, t0_ns, R0, V0, m0, rl10_on, warm) -> SolutionRecord:
        """Build the solver (``build()``) and solve -> the record (success False if either
        raised or t_f is not after t0)."""
        t0 = ns_to_s(t0_ns)
        w0 = time.perf_counter()
        try:
            result = build()(t0, np.asarray(R0, float), np.asarray(V0, float),
                             float(m0), bool(rl10_on), warm)
        except Exception as exc:  # noqa: BLE001 - flight software never dies on a solve
            msg = str(exc).splitlines()[0] if str(exc) else ""
            return _record(self._next_id, t0_ns, False,
                           f"solve raised {type(exc).__name__}: {msg}", None,
                           time.perf_counter() - w0)
        dt = time.perf_counter() - w0
        ok = bool(getattr(result, "success", False))
        rec = _record(self._next_id, t0_ns, ok, str(getattr(result, "message", "")), result, dt)
        if ok and not (math.isfinite(rec.t_f) and rec.t_f > t0):
            rec = _record(self._next_id, t0_ns, False,
                          f"rejected: t_f {rec.t_f!r} not after t0 {t0!r}", result, dt)
        return rec

    def _run_solve(self, t0_ns, R0, V0, m0, rl10_on, warm) -> SolutionRecord:
        veh, k, j, s = self._model_now()
        self.solve_engine_k[self._next_id] = k
        self.solve_mass_flow_factor[self._next_id] = j
        self.solve_cn_scale[self._next_id] = s
        rec = self._attempt(lambda: self._solver_for(veh, s), t0_ns, R0, V0, m0, rl10_on, warm)
        cfg = self.config
        if not rec.success and cfg.retry_failed_solve and self._factory_takes_options:
            # one retry, cold, on the next node count (see the module docstring; above the
            # core's node range the problem refuses it inside _attempt: a failed retry)
            n = cfg.nodes + 1
            again = self._attempt(lambda: self._solver_for(veh, s, nodes=n), t0_ns, R0, V0,
                                  m0, rl10_on, None)
            self.solve_retries[self._next_id] = n
            rec = dataclasses.replace(
                again, solve_time=rec.solve_time + again.solve_time,
                message=f"retry cold with {n} nodes: {again.message} (first attempt: "
                        f"{rec.message})")
        self._next_id += 1
        self.solutions.append(rec)
        if rec.success:
            self._solution = rec
            self._last_failed = False
        else:
            self._last_failed = True
        return rec

    def _command(self, t_ns: int) -> CommandRecord:
        t = ns_to_s(t_ns)
        sol = self._solution
        if sol is None:
            mode, axis, sid, age = GuidanceMode.NO_SOLUTION, self._last_axis, 0, math.nan
        else:
            sid, age = sol.solution_id, t - ns_to_s(sol.t0_ns)
            if t >= sol.t_f or self._terminal:
                mode = GuidanceMode.TERMINAL_HOLD
            elif self._last_failed or self._nav_hold:
                mode = GuidanceMode.HOLD_LAST_SOLUTION
            elif self.config.closed_loop:
                mode = GuidanceMode.CLOSED_LOOP
            else:
                mode = GuidanceMode.OPEN_LOOP
            try:
                ts = t + 0.5 * self.config.command_period_s \
                    if self.config.command_sample == "midpoint" else t
                axis = unit(sol.result.body_axis(min(ts, sol.t_f)))
            except Exception:  # noqa: BLE001 - keep flying the last axis
                axis = self._last_axis
        self._last_axis = axis
        self._axis_history.append((int(t_ns), axis))
        if self._first_cmd_ns is None:
            self._first_cmd_ns = int(t_ns)
        cmd = CommandRecord(t_ns, axis.copy(), shortest_arc_quaternion(axis), mode, sid, age)
        self.commands.append(cmd)
        return cmd


def _record(sid, t0_ns, success, message, result, solve_time) -> SolutionRecord:
    g = (lambda name: getattr(result, name, None)) if result is not None else (lambda name: None)
    return SolutionRecord(
        solution_id=sid, t0_ns=int(t0_ns), success=bool(success), message=message,
        newton_iterations=int(_f(g("newton_iterations"), 0)),
        outer_iterations=int(_f(g("outer_iterations"), 0)),
        residual_norm=_f(g("residual_norm")), t_co=_f(g("t_co")), t_a=_f(g("t_a")),
        t_f=_f(g("t_f")), final_speed=_f(g("final_speed")), R_f=_v(g("R_f")), V_f=_v(g("V_f")),
        m_f=_f(g("m_f")), P0=_v(g("P0")), Q0=_v(g("Q0")),
        terminal_residuals=_v(g("terminal_residuals"), 6), solve_time=float(solve_time),
        result=result)
