"""Per-outer-iteration data of HG solves for the paper's Figs. 4 and 9 (Sec. IV.A).

Fig. 4 (pitch attitude at every loop of Fig. 3, launch solve) and Fig. 9 (t_f, t_co, t_a
against the outer-iteration count over the guidance updates) need every outer iterate of a
solve. Two sources:

1. ``GuidanceResult.outer_history``, which the core fills on every solve: a list, one entry
   per outer iteration in order (the vacuum pre-phase included), each a dict with ``t_co``,
   ``t_a``, ``t_f`` (s, None when absent), ``times`` (N,) s and ``primer`` (N,3) unit
   primers 1_p at the nodes of that iteration.
2. A result without it (an empty list): an exact *replay*, kept as an independent check of
   the history (tests/test_paper_tables.py compares the two for the launch solve): ``solve`` is deterministic and stops after
   ``SolveOptions.max_outer_iterations``, so a re-run with a smaller cap returns the
   trajectory of an earlier outer iteration; which one is read off the replay itself
   (``outer_iterations``). Warm-started solves have no pre-phase: every iterate is exact.
   A cold atmospheric solve first runs the vacuum problem for p = outer_iterations -
   len(history) iterations (x = 0): those iterates are replayed on the vacuum problem
   (atmosphere off, linear gravity: the same iteration, no pre-phase of its own); a capped
   replay of the atmospheric iterates counts only when its own pre-phase also ran p
   iterations (a cap that truncated it gives a different sequence), and iterates that no
   cap reproduces are listed in ``Iterations.missing``. The replay that reaches the solve's
   own count must reproduce its t_f, t_co and t_a bit for bit, else ``Iterations.exact`` is
   False.

:class:`RecordingSolver` wraps the scheduler's solver for ``runner.fly(..., solver=...)``
and keeps every call's inputs and result so a flight's updates can be replayed afterwards.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Iterate", "Iterations", "RecordingSolver", "solve_iterations"]


@dataclass
class Iterate:
    """One outer iteration (Fig. 3 loop) of a solve; times in s (nan when absent)."""

    index: int                   # 1-based outer-iteration count within its solve
    phase: str                   # "vacuum" (x = 0 pre-phase) or "atmospheric"
    t_co: float
    t_a: float
    t_f: float
    result: object = None        # replayed GuidanceResult (dense body_axis), or None
    times: np.ndarray | None = None
    primer: np.ndarray | None = None

    def pitch_profile(self, n: int = 200, t0: float = 0.0):
        """(t, pitch rad) of the unit primer: asin(1_p . x), the paper's Fig. 4 pitch."""
        if self.result is not None:
            t = np.linspace(t0, self.t_f, n)
            b = np.asarray(self.result.body_axis(t))
        else:
            t, b = np.asarray(self.times), np.asarray(self.primer)
        b = b / np.linalg.norm(b, axis=1, keepdims=True)
        return t, np.arcsin(np.clip(b[:, 0], -1.0, 1.0))


@dataclass
class Iterations:
    iterates: list = field(default_factory=list)
    source: str = "replay"       # "outer_history" | "replay"
    exact: bool = True
    missing: list = field(default_factory=list)   # iteration indices not available
    total: int = 0               # outer iterations of the solve


def _t(x) -> float:
    return math.nan if x is None else float(x)


def _from_history(hist) -> Iterations:
    its = []
    for i, h in enumerate(hist, start=1):
        phase = str(h.get("phase", "atmospheric"))
        phase = "atmospheric" if phase == "atmosphere" else phase     # the core's spelling
        its.append(Iterate(i, phase, _t(h.get("t_co")),
                           _t(h.get("t_a")), _t(h.get("t_f")),
                           times=np.asarray(h["times"], float) if "times" in h else None,
                           primer=np.asarray(h["primer"], float) if "primer" in h else None))
    return Iterations(its, "outer_history", True, [], len(its))


def _same(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a == b)


def solve_iterations(problem, warm_start=None, result=None) -> Iterations:
    """Every outer iterate of ``solve(problem, warm_start)`` (see the module docstring).

    ``result``: the solve's own result if already computed (else it is solved here).
    """
    from .core import Environment, GuidanceProblem, solve
    if result is None:
        result = solve(problem, warm_start=warm_start)
    hist = getattr(result, "outer_history", None)
    if hist:
        return _from_history(hist)
    total = int(result.outer_iterations)
    pre = 0 if warm_start is not None else total - len(result.history)
    out = Iterations(total=total)
    env = problem.environment
    if pre > 0 and (env.atmosphere or env.gravity == "inverse-square"):
        vac = GuidanceProblem(problem.vehicle, problem.t0, problem.R0, problem.V0, problem.m0,
                              problem.rl10_on, Environment(False, "linear", "none"),
                              problem.nodes)
        for k in range(1, pre + 1):
            r = solve(vac, options={"max_outer_iterations": k})
            if r.outer_iterations == k == len(r.history):       # no pre-phase of its own
                out.iterates.append(Iterate(k, "vacuum", _t(r.t_co), _t(r.t_a), _t(r.t_f), r))
    # A capped replay is the iterate r.outer_iterations of the solve when its own pre-phase
    # ran the same `pre` iterations (the cap may or may not count the pre-phase).
    seen = {it.index for it in out.iterates}
    last = None
    for cap in range(1, total + 1):
        r = solve(problem, warm_start=warm_start, options={"max_outer_iterations": cap})
        idx = int(r.outer_iterations)
        if r.outer_iterations - len(r.history) != pre or idx in seen or idx > total:
            continue
        seen.add(idx)
        out.iterates.append(Iterate(idx, "atmospheric", _t(r.t_co), _t(r.t_a), _t(r.t_f), r))
        last = r
        if idx == total:
            break
    out.iterates.sort(key=lambda it: it.index)
    out.missing = [k for k in range(1, total + 1) if k not in seen]
    # the replay that reaches the solve's own count must reproduce the solve itself
    out.exact = bool(last is not None and int(last.outer_iterations) == total
                     and last.t_f == result.t_f and _same(last.t_co, result.t_co)
                     and _same(last.t_a, result.t_a) and last.success == result.success)
    return out


class RecordingSolver:
    """The scheduler's core solver, recording ``(problem, warm_start, result)`` per call.

    ``RecordingSolver(vehicle, guidance_config)`` is a drop-in ``solver=`` for
    ``runner.fly`` (same signature as ``fsw.scheduler.core_solver``); ``calls`` holds the
    records in call order (launch solve first).
    """

    def __init__(self, vehicle, config, calls: list | None = None, cn_scale: float = 1.0,
                 nodes: int | None = None, retry: bool = False) -> None:
        from .fsw.scheduler import core_solver
        self.vehicle, self.config = vehicle, config
        self._solve = core_solver(vehicle, config, cn_scale, nodes, retry)
        self.calls: list[tuple] = [] if calls is None else calls

    def for_vehicle(self, vehicle, cn_scale: float = 1.0, nodes: int | None = None,
                    retry: bool = False) -> "RecordingSolver":
        """The same recorder for another vehicle (the scheduler's engine-scaled one), C_N
        scale, node count and retry options, appending to the same ``calls``."""
        return RecordingSolver(vehicle, self.config, self.calls, cn_scale, nodes, retry)

    for_vehicle.accepts_model_options = True     # takes cn_scale=, nodes=, retry=

    def problem(self, t0, R0, V0, m0, rl10_on):
        """The GuidanceProblem of one call (``core_solver``'s own)."""
        return self._solve.problem(t0, R0, V0, m0, rl10_on)

    def per_solution(self) -> list[tuple]:
        """``calls`` with one entry per guidance update: the scheduler retries a failed
        solve at once at the same t0 (cold, nodes + 1), and only the retry's record is the
        update's (as ``FlightLog.solutions``)."""
        out: list[tuple] = []
        last_t0 = None
        for call in self.calls:
            prob, warm, res = call
            t0 = prob.t0 if prob is not None else getattr(res, "t0", None)
            if out and t0 is not None and t0 == last_t0 and warm is None:
                out[-1] = call
            else:
                out.append(call)
            last_t0 = t0
        return out

    def __call__(self, t0, R0, V0, m0, rl10_on, warm_start):
        res = self._solve(t0, R0, V0, m0, rl10_on, warm_start)
        try:
            prob = self.problem(t0, R0, V0, m0, rl10_on)
        except ValueError:           # never change the flight: the record is just not replayable
            prob = None
        self.calls.append((prob, warm_start, res))
        return res
