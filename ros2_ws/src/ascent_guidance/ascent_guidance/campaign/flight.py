"""One run of a campaign: draw the dispersions of (seed, run_id), fly the closed loop
offline (``ascent_guidance.runner.fly``) and reduce the FlightLog to one JSON-able record.

The record (one line of ``runs.jsonl``), SI units:

* ``run_id``, ``seed``, ``draw`` (the dispersed values), ``status`` ``ok`` | ``failed``
  (``error``: ``<Type>: <first line>``, the run raised; never raised further);
* ``flight_status`` ``meco`` | ``impact`` | ``t_max``, ``meco`` (bool), ``t_meco`` [s];
* ``terminal_errors``: altitude [m], lateral_position [m], lateral_velocity [m/s],
  flight_path_angle [rad], speed [m/s] (``fsw.flightlog.terminal_errors``; null without MECO);
* ``n_solves`` (launch solve + re-solves), ``n_failed_solves``, ``all_solves_converged``,
  ``n_retried_solves`` (solves whose first attempt failed and were retried cold with one
  more node, ``fsw.scheduler``; counted converged if the retry converged),
  ``converged`` (every guidance update converged and MECO reached), ``failed_solves``
  ([{"t0", "message"}] of the solves that did not converge);
* ``solve_times`` [s] and ``wall_time_s`` [s]: wall clock, the only non-deterministic fields;
* ``code``: :func:`code_fingerprint` of the worker (records of one campaign flown by different
  code versions are reported in campaign.json).
"""
from __future__ import annotations

import functools
import hashlib
import math
import os
import time
from dataclasses import dataclass, field

from .dispersion import DispersionModel

__all__ = ["RunSpec", "run_one", "failed_record", "code_fingerprint", "DETERMINISTIC_FIELDS"]

# fields that must be identical for the same (seed, run_id) (everything but wall clock)
DETERMINISTIC_FIELDS = ("run_id", "seed", "draw", "status", "error", "flight_status", "meco",
                        "t_meco", "terminal_errors", "n_solves", "n_failed_solves",
                        "all_solves_converged", "n_retried_solves", "converged")


@dataclass(frozen=True)
class RunSpec:
    """Everything a worker needs for one run (picklable)."""

    seed: int
    run_id: int
    case: int = 1
    nodes: int = 12
    model: DispersionModel = field(default_factory=DispersionModel)


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """sha256 (12 hex digits) of the source and config files of ascent_guidance and
    vehicle_sim that this process imports (the flight code)."""
    import vehicle_sim
    h = hashlib.sha256()
    roots = [os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
             os.path.dirname(os.path.abspath(vehicle_sim.__file__))]
    roots.append(os.path.join(os.path.dirname(roots[1]), "config"))
    for root in roots:
        for d, dirs, files in os.walk(root):
            dirs[:] = sorted(x for x in dirs if x != "__pycache__")   # fixed walk order
            for f in sorted(files):
                if f.endswith((".py", ".yaml")):
                    p = os.path.join(d, f)
                    with open(p, "rb") as fh:
                        h.update(os.path.relpath(p, root).encode() + b"\0" + fh.read())
    return h.hexdigest()[:12]


def failed_record(seed: int, run_id: int, exc: BaseException, draw=None,
                  wall_time_s: float = math.nan) -> dict:
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return {"run_id": int(run_id), "seed": int(seed), "draw": draw, "status": "failed",
            "error": f"{type(exc).__name__}: {msg}", "flight_status": None, "meco": False,
            "t_meco": None, "terminal_errors": None, "n_solves": 0, "n_failed_solves": 0,
            "n_retried_solves": 0,
            "all_solves_converged": False, "converged": False, "solve_times": [],
            "failed_solves": [], "code": None,
            "wall_time_s": wall_time_s}


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def run_one(spec: RunSpec, fly=None) -> dict:
    """Fly run ``spec.run_id``; returns its record (a failed record if anything raises).
    ``fly`` defaults to :func:`ascent_guidance.runner.fly` (injectable for tests)."""
    w0 = time.perf_counter()
    draw = None
    try:
        from vehicle_sim.cases import case as make_case
        from vehicle_sim.vehicle import load_vehicle
        if fly is None:
            from ..runner import fly
        d = spec.model.draw(spec.seed, spec.run_id)
        draw = d.values
        case_cfg, nav = spec.model.flight_inputs(d, make_case(spec.case))
        log = fly(spec.case, closed_loop=True, nodes=spec.nodes, nav=nav, case_config=case_cfg)
        sols = log.solutions
        ok = [bool(s) for s in sols.get("success", [])]
        rec = {"run_id": int(spec.run_id), "seed": int(spec.seed), "draw": draw,
               "status": "ok", "error": None, "flight_status": str(log.meta.get("status")),
               "meco": log.meco is not None, "t_meco": None, "terminal_errors": None,
               "n_solves": len(ok), "n_failed_solves": ok.count(False),
               "all_solves_converged": bool(ok) and all(ok),
               "n_retried_solves": len(log.meta.get("engine_estimate", {}).get("retries", {})),
               "solve_times": [float(t) for t in sols.get("solve_time", [])],
               "failed_solves": [{"t0": float(sols["t0"][j]),
                                  "message": str(log.solution_messages[j]).splitlines()[0]
                                  if log.solution_messages[j] else ""}
                                 for j, good in enumerate(ok) if not good]}
        if log.meco is not None:
            rec["t_meco"] = float(log.meco["t"])
            rec["terminal_errors"] = {k: _num(v) for k, v in
                                      log.terminal_errors(load_vehicle()).items()}
        rec["converged"] = rec["all_solves_converged"] and rec["meco"]
    except Exception as exc:  # noqa: BLE001 - a run that raises is a result, not a crash
        return failed_record(spec.seed, spec.run_id, exc, draw, time.perf_counter() - w0)
    rec["wall_time_s"] = time.perf_counter() - w0
    try:
        rec["code"] = code_fingerprint()
    except OSError:
        rec["code"] = None
    return rec
