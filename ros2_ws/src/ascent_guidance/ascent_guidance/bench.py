"""``scripts/bench``: performance figures of the HG guidance, side by side on one machine
(a benchmark, never a test).

    scripts/bench [--out FILE] [--quick | --tiny] [--wall] [--campaign-runs N]

Prints one JSON object (and writes it to FILE with --out):
  hg_cold_ms            launch solve, atmosphere on (12 nodes), median of repeats
  hg_warm_ms_median     warm 10 s re-solves along a guided flight (truth simulator, case 1,
  hg_warm_ms_p99        each re-solve warm-started from the previous solution), full outer
                        convergence, every re-solve repeated for the statistics
  hg_warm_inner_only_ms_median / _p99   the same with ``warm_inner_only`` (paper Sec. IV.B:
                        no outer loop; Newton on [lambda_0, t_co], collocation terms lagged)
  hg_warm_split_ms      where a full warm re-solve spends its time: mean ms per re-solve
                        in the outer loop's calls of the core's parts (:func:`solve_split`):
                        ``compiled_loop``, the iterations that run as one compiled call
                        (core.outer_loop: segments, inner Newton, mass costate, the fused
                        collocation terms and the outer update, all inside, not split);
                        the parts of the iterations run in Python (those of a wind model,
                        J2, linear / Simpson terms, inner-loop-only updates): the inner
                        Newton, one compiled call with its propagations and Jacobians, or
                        the segments and the inner Newton in one call; the collocation
                        terms with the nodal models, node placement, the outer update, ...
                        (splits before the compiled loop are not comparable part by part;
                        timers around the parts add about 1 us per call), outer iterations
                        per re-solve and ms_per_outer_iteration
  hg_cold_split_ms      the same for the cold launch solve
  nodes_scaling         {nodes: cold launch solve ms} for 10, 20, 33, 66, 100 nodes
  nodes_scaling_newton_step_us  {nodes: one residual + analytic Jacobian, microseconds}
  ipopt_ms              {vacuum, atmosphere}: cold direct-collocation solve (casadi IPOPT,
                        tests/oracle, the problems of ``oracle.timing.PROBLEM_KINDS``:
                        vacuum inverse-square gravity and the atmosphere of case 1) from the
                        launch state, initial guess + transcription + IPOPT, as
                        ``oracle.timing.time_direct`` measures it (same clock as the HG rows)
  hg_ms                 {vacuum, atmosphere}: the HG cold solve of the same two problems
  speedup_vs_ipopt      {vacuum, atmosphere}: ipopt_ms / hg_ms
  ipopt_accuracy        per problem: final speed |V_f| of both, their difference, and the
                        terminal-constraint errors (Eq. 12: altitude, lateral position and
                        velocity, flight-path angle) of both solutions' own final states
  sil_realtime_factor   ``scripts/fly --no-bag`` (lockstep SIL, case 1): vehicle_sim's own
                        "lift-off to MECO" real-time factor; sil_total_s includes start-up
  offline_flight_s      ``runner.fly(1)`` closed loop, wall time, median (warm imports)
  campaign_runs_per_s   {"1", "2"}: LocalCluster campaign throughput with 1 and 2 workers
                        (``ascent_guidance.campaign.bench``; details in ``campaign``)
  plus the iteration counts, the clock, os.cpu_count() and the 1-min load average.
HG and IPOPT times are CPU time of this process (``time.process_time``, IPOPT's threads
included): the same as wall time on an idle machine and much less sensitive to other jobs on
a shared one (``--wall``: ``time.perf_counter``). Flights (offline, SIL, campaign) are wall
time. ``--quick``: fewer repeats; ``--tiny``: one repeat, three warm re-solves, a coarse
IPOPT mesh and 2 campaign runs (a smoke run for tests; its figures mean nothing).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

from .cli import OneLineParser as _Parser

CLOCK = time.process_time
REPO = os.environ.get("ASCENT_REPO") or os.path.abspath(
    os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "..", ".."))
PROG = "bench"


def _median_ms(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = CLOCK()
        fn()
        ts.append((CLOCK() - t) * 1e3)
    return float(np.median(ts)), ts


def _terminal(veh, R, V) -> dict:
    """Eq. 12 errors of a final state (``fsw.flightlog.terminal_errors``; angle in deg)."""
    from .fsw.flightlog import terminal_errors
    e = terminal_errors(R, V, veh)
    return {"altitude_m": e["altitude"], "lateral_position_m": e["lateral_position"],
            "lateral_velocity_m_s": e["lateral_velocity"],
            "flight_path_angle_deg": math.degrees(e["flight_path_angle"])}


def core_timings(rep: int, max_pairs: int | None) -> dict:
    """HG cold / warm / node-scaling rows (see the module docstring)."""
    from vehicle_sim.cases import case
    from vehicle_sim.simulator import Simulator
    from vehicle_sim.vehicle import load_vehicle
    from ascent_guidance.core import Environment, GuidanceProblem, solve
    from ascent_guidance.core.nondim import NondimVehicle, Scales
    from ascent_guidance.core.segments import build_segments
    from ascent_guidance.core.terminal import Jump, psi
    from ascent_guidance.core.vacuum import propagate
    from ascent_guidance.core.variational import jacobian

    veh = load_vehicle()
    R0, V0, m0 = veh.initial_state()
    env = Environment(atmosphere=True, gravity="inverse-square", wind="none")
    out: dict = {}
    launch = GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12)
    sol = solve(launch)
    out["hg_cold_ms"], _ = _median_ms(lambda: solve(launch), rep)
    out["launch_outer_iterations"] = sol.outer_iterations
    out["launch_newton_iterations"] = sol.newton_iterations

    # warm 10 s re-solves along a guided flight
    pairs = []
    cur = {"r": sol}

    def steer(t, s):
        r = cur["r"]
        if t > 0 and abs(t / 10 - round(t / 10)) < 1e-9 and t < r.t_f - 5:
            p = GuidanceProblem(veh, t, s.R, s.V, s.m, s.rl10_on, env, 12)
            pairs.append((p, r))
            r2 = solve(p, warm_start=r)
            if r2.success:
                cur["r"] = r2
        return cur["r"].body_axis(t)

    Simulator(veh, case(1), record=False).run(steer, 1.0)
    if max_pairs is not None:
        pairs = pairs[:max_pairs]
    for key, opts in (("hg_warm", None), ("hg_warm_inner_only", {"warm_inner_only": True})):
        times, outers, ok = [], [], 0
        for p, ws in pairs:
            r = solve(p, warm_start=ws, options=opts)
            ok += bool(r.success)
            outers.append(r.outer_iterations)
            times += _median_ms(lambda: solve(p, warm_start=ws, options=opts), rep)[1]
        out[key + "_ms_median"] = float(np.median(times))
        out[key + "_ms_p99"] = float(np.percentile(times, 99))
        out[key + "_outer_iterations_median"] = float(np.median(outers))
        out[key + "_success"] = f"{ok}/{len(pairs)}"
    out["hg_warm_split_ms"] = solve_split(pairs)
    out["hg_cold_split_ms"] = solve_split([(launch, None)] * rep)

    scal, step = {}, {}
    sc = Scales.from_vehicle(veh)
    nv = NondimVehicle.from_vehicle(veh, sc)
    for n in (10, 20, 33, 66, 100):
        p = GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, n)
        r = solve(p)
        scal[str(n)], _ = _median_ms(lambda: solve(p), max(1, rep // 2))
        seg = build_segments(nv, 0.0, m0 / sc.m, True, False, r.t_co / sc.t,
                             r._data["counts"], n - 1)
        jump = Jump(nv, seg.m[seg.k_co], r._data["lam_m_co"])
        x = np.concatenate([r.P0, -r.Q0])

        def one():
            tr = propagate(seg, R0 / sc.r, V0 / sc.v, x[:3], x[3:], jump=jump)
            psi(tr.R[-1], tr.V[-1], tr.P[-1], tr.W[-1], nv.r_fs, nv.plane_normal)
            jacobian(seg, tr, nv, jump)
        step[str(n)] = _median_ms(lambda: [one() for _ in range(20)], rep)[0] / 20 * 1e3
    out["nodes_scaling"] = scal
    out["nodes_scaling_newton_step_us"] = step
    return out


# the parts of a solve timed by solve_split: (label, owner, attribute, parent label); the
# owner is the module or class the caller looks the name up in (outer imports
# inner_newton, build_segments, ... by name)
SPLIT_PARTS = (
    ("compiled_loop", "outer_loop", "run", None),      # whole iterations, compiled
    ("inner_newton", "outer", "inner_newton", None),   # compiled: propagation, Psi, A16
    ("segments_and_newton", "outer", "segments_and_newton", None),  # both in one call
    ("collocation_terms", "CollocationTerms", "raw_terms", None),
    ("nodal_models", "CollocationTerms", "nodal", "collocation_terms"),   # wind, J2, ...
    ("fused_terms", "atmospheric", "_fused_terms", "collocation_terms"),  # compiled, default
    ("node_placement", "outer", "_node_shift", None),
    ("segments", "outer", "build_segments", None),
    ("outer_update", "outer", "_advance", None),      # compiled: Eqs. 41-42, Anderson
    ("mass_costate", "outer", "lambda_m_nodes", None),
)


def solve_split(pairs) -> dict:
    """Mean time per solve of ``pairs`` [(problem, warm start or None)] in the parts of
    SPLIT_PARTS, plus the outer iterations per solve and the time per outer iteration.

    The parts are the outer loop's calls: a top-level part counts only outside the other
    top-level parts (no time is counted twice), a sub-part only inside its parent
    (inside the collocation terms: ``fused_terms``, the one compiled call of the default
    model's terms, nodal models included, and ``nodal_models``, the gravity and
    aero/atmosphere models at the nodes where a wind model, J2 or the linear / Simpson
    terms need Python around them), so the parts and ``other`` (the rest: the outer loop's own work,
    set-up, warm start) add up to ``total``. The functions are wrapped in timers for the
    measurement only and put back afterwards; the first pass is a warm-up."""
    from ascent_guidance.core import atmospheric, outer, outer_loop, solve
    from ascent_guidance.core.atmospheric import CollocationTerms
    owners = {"outer": outer, "CollocationTerms": CollocationTerms, "atmospheric": atmospheric,
              "outer_loop": outer_loop}
    top_labels = {p[0] for p in SPLIT_PARTS if p[3] is None}
    acc = dict.fromkeys([p[0] for p in SPLIT_PARTS], 0.0)
    active: list = []          # labels of the timed calls in progress

    def timed(label, parent, fn):
        def wrapper(*a, **k):
            if label in active or (parent is None and top_labels.intersection(active)) or (
                    parent is not None and parent not in active):
                return fn(*a, **k)
            active.append(label)
            t = CLOCK()
            try:
                return fn(*a, **k)
            finally:
                acc[label] += CLOCK() - t
                active.remove(label)
        return wrapper

    saved = []
    try:
        for label, owner, name, parent in SPLIT_PARTS:
            obj = owners[owner]
            fn = obj.__dict__[name]
            saved.append((obj, name, fn))
            setattr(obj, name, timed(label, parent, fn))
        for p, ws in pairs:
            solve(p, warm_start=ws)
        acc = dict.fromkeys(acc, 0.0)
        total = outers = 0.0
        for p, ws in pairs:
            t = CLOCK()
            r = solve(p, warm_start=ws)
            total += CLOCK() - t
            outers += r.outer_iterations
    finally:
        for obj, name, fn in saved:
            setattr(obj, name, fn)
        active.clear()
    n = max(len(pairs), 1)
    top = sum(acc[k] for k in top_labels)
    out = {k: v / n * 1e3 for k, v in acc.items()}
    out.update(other=(total - top) / n * 1e3, total=total / n * 1e3,
               outer_iterations=outers / n,
               ms_per_outer_iteration=total * 1e3 / max(outers, 1.0))
    return out


def ipopt_comparison(rep: int, segments) -> dict:
    """HG vs the oracle's direct collocation (IPOPT) on the vacuum and atmospheric launch
    problems: times, speedups and accuracy (see the module docstring)."""
    tests_dir = os.path.join(REPO, "tests")
    if tests_dir not in sys.path:
        sys.path.insert(0, tests_dir)
    from oracle.direct import solve_direct
    from oracle.timing import PROBLEM_KINDS
    from vehicle_sim.vehicle import load_vehicle
    from ascent_guidance.core import Environment, GuidanceProblem, solve

    veh = load_vehicle()
    R0, V0, m0 = veh.initial_state()
    out = {"ipopt_ms": {}, "hg_ms": {}, "speedup_vs_ipopt": {}, "ipopt_accuracy": {},
           "ipopt_segments": segments if segments is not None else "oracle default"}
    for name, kind, atm in (("vacuum", "vacuum-inverse-square", False),
                            ("atmosphere", "atmosphere", True)):
        prob = GuidanceProblem(veh, 0.0, R0, V0, m0, True,
                               Environment(atmosphere=atm, gravity="inverse-square",
                                           wind="none"), 12)
        hg = solve(prob)
        hg_ms, _ = _median_ms(lambda: solve(prob), rep)
        t = CLOCK()                       # oracle.timing.time_direct, on this clock
        d = solve_direct(veh, R0, V0, m0, segments=segments, **PROBLEM_KINDS[kind])
        ip_ms = (CLOCK() - t) * 1e3
        out["ipopt_ms"][name] = ip_ms
        out["hg_ms"][name] = hg_ms
        out["speedup_vs_ipopt"][name] = ip_ms / hg_ms
        out["ipopt_accuracy"][name] = {
            "hg_success": bool(hg.success), "ipopt_status": str(d.status),
            "hg_final_speed_m_s": float(hg.final_speed),
            "ipopt_final_speed_m_s": float(d.final_speed),
            "final_speed_difference_m_s": float(hg.final_speed - d.final_speed),
            "hg_terminal": _terminal(veh, hg.R_f, hg.V_f),
            "ipopt_terminal": _terminal(veh, d.R_f, d.V_f),
            "ipopt_iterations": int(getattr(d, "iterations", -1))}
    return out


def sil_flight(timeout_s: float = 600.0) -> dict:
    """One lockstep SIL flight (``scripts/fly --no-bag -q``, case 1)."""
    with tempfile.TemporaryDirectory(prefix="bench-sil-") as d:
        w = time.perf_counter()
        # unless the caller chose one, a ROS domain of its own (not the default 0, which a
        # user's flight may share: lockstep SIL on a shared domain mixes two flights' topics)
        env = dict(os.environ, ROS_LOG_DIR=os.path.join(d, "ros_log"))
        if env.get("ROS_DOMAIN_ID", "0") in ("", "0"):
            env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 80)
        p = subprocess.run([os.path.join(REPO, "scripts", "fly"), "--no-bag", "-q",
                            "--out", os.path.join(d, "run")], capture_output=True, text=True,
                           timeout=timeout_s, env=env)
        total = time.perf_counter() - w
        if p.returncode:
            msg = (p.stderr.strip().splitlines() or ["?"])[-1]
            return {"sil_realtime_factor": None, "sil_error": msg, "sil_total_s": total}
        try:
            with open(os.path.join(d, "run", "logs", "vehicle_sim.log"), encoding="utf-8") as fh:
                txt = fh.read()
        except OSError as exc:
            return {"sil_realtime_factor": None, "sil_error": str(exc), "sil_total_s": total}
    m = re.search(r"lift-off to MECO ([0-9.]+) s wall \(([0-9.]+)x real time\)", txt)
    if m is None:
        return {"sil_realtime_factor": None, "sil_error": "no real-time line in the log",
                "sil_total_s": total}
    return {"sil_realtime_factor": float(m.group(2)), "sil_liftoff_to_meco_wall_s":
            float(m.group(1)), "sil_total_s": total}


def offline_flight(rep: int) -> dict:
    from ascent_guidance.runner import fly
    fly(1)                                 # imports and caches
    ts = []
    for _ in range(rep):
        w = time.perf_counter()
        log = fly(1)
        ts.append(time.perf_counter() - w)
    return {"offline_flight_s": float(np.median(ts)),
            "offline_flight_meco_t_s": float(log.meco["t"]) if log.meco else None}


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description="Performance figures of the HG guidance (JSON).")
    ap.add_argument("--out", metavar="FILE", help="also write the JSON to FILE")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="fewer repeats")
    g.add_argument("--tiny", action="store_true", help="smoke configuration (for tests)")
    ap.add_argument("--wall", action="store_true", help="wall clock for the HG/IPOPT rows")
    ap.add_argument("--campaign-runs", type=int, default=None, metavar="N",
                    help="runs per campaign throughput measurement (default 20; tiny 2)")
    return ap


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    runs = a.campaign_runs if a.campaign_runs is not None else (2 if a.tiny else 20)
    if not 1 <= runs <= 10000:
        print(f"{PROG}: error: --campaign-runs: {runs} out of range [1, 10000]",
              file=sys.stderr)
        return 2
    if a.out:
        parent = os.path.dirname(os.path.abspath(a.out))
        if not os.path.isdir(parent):
            print(f"{PROG}: error: --out: directory {parent} does not exist", file=sys.stderr)
            return 2
    global CLOCK
    CLOCK = time.perf_counter if a.wall else time.process_time
    rep = 1 if a.tiny else (3 if a.quick else 7)
    out: dict = {"clock": "perf_counter (wall)" if a.wall else "process_time (CPU)",
                 "configuration": "tiny" if a.tiny else ("quick" if a.quick else "full"),
                 "cpu_count": os.cpu_count(), "load_avg_1min_start": os.getloadavg()[0]}
    out.update(core_timings(rep, 3 if a.tiny else None))
    out.update(ipopt_comparison(rep, 3 if a.tiny else None))
    out.update(sil_flight())
    out.update(offline_flight(1 if a.tiny else 3))
    from ascent_guidance.campaign.bench import throughput
    camp = throughput(runs, (1, 2))
    out["campaign_runs_per_s"] = camp.pop("campaign_runs_per_s")
    out["campaign"] = camp
    out["load_avg_1min_end"] = os.getloadavg()[0]
    text = json.dumps(out, indent=1)
    if a.out:
        with open(a.out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
