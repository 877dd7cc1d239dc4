"""Offline closed-loop runner: Simulator + Navigator + GuidanceScheduler in one process.

The sequence of operations is exactly the SIL lockstep's (see ``ascent_guidance.lockstep``):
at every sync time t_k = k * sync_period (integer ns, converted by ``fsw.simtime.ns_to_s``):

    truth sample at t_k -> Navigator.update -> GuidanceScheduler.step(t_k) (re-solve if due,
    then command if due) -> Simulator.set_command -> Simulator.advance(t_{k+1})

preceded by the launch solution (``GuidanceScheduler.prelaunch``, cold solve at t = 0) whose
command is applied before lift-off. Stops at MECO (or impact / ``LoopConfig.max_time_s``).

    python -m ascent_guidance.runner --case 1 [--open-loop] [--nodes 12] [--out DIR]
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from .fsw import (FlightLog, FlightLogBuilder, FswConfigError, GuidanceConfig,
                  GuidanceScheduler, LoopConfig, NavConfig, Navigator, TruthSample, ns_to_s,
                  sync_time_ns)
from .cli import OneLineParser


def truth_row(state) -> dict:
    """A FlightLog truth row from a ``vehicle_sim.simulator.SimState``."""
    return {"t": float(state.t), "R": np.array(state.R, float), "V": np.array(state.V, float),
            "m": float(state.m), "altitude": float(state.altitude), "mach": float(state.mach),
            "dynamic_pressure": float(state.dynamic_pressure),
            "alpha": float(state.angle_of_attack),
            "axial_acceleration": float(state.axial_acceleration),
            "ssme_thrust": float(state.ssme_thrust), "rl10_thrust": float(state.rl10_thrust),
            "throttle": float(state.throttle), "body_axis": np.array(state.body_axis, float),
            "rl10_on": bool(state.rl10_on), "on_acceleration_limit": bool(state.on_accel_limit)}


def meco_dict(row: dict) -> dict:
    """The MECO entry of a FlightLog from the truth row at MECO."""
    d = dict(row)
    d["speed"] = float(np.linalg.norm(row["V"]))
    return d


def fly(case: int = 1, closed_loop: bool = True, nodes: int = 12, *,
        guidance: GuidanceConfig | None = None, nav: NavConfig | None = None,
        loop: LoopConfig | None = None, vehicle=None, case_config=None, solver=None,
        progress=None) -> FlightLog:
    """Fly case 1..6 offline to MECO and return the :class:`~.fsw.FlightLog`.

    ``guidance`` / ``nav`` / ``loop``: configs (defaults: the paper's loop, perfect nav,
    0.1 s sync, 0.02 s RK4); ``closed_loop`` and ``nodes`` override the guidance config.
    ``progress(t, state)`` is called after every sync if given.
    """
    from vehicle_sim.cases import case as make_case
    from vehicle_sim.sensors import specific_force
    from vehicle_sim.simulator import Simulator
    from vehicle_sim.vehicle import load_vehicle

    w0 = time.perf_counter()
    gcfg = dataclasses.replace(guidance or GuidanceConfig(), closed_loop=bool(closed_loop),
                               nodes=nodes)
    ncfg = nav or NavConfig()
    lcfg = loop or LoopConfig()
    lcfg.check_guidance(gcfg)
    lcfg.check_nav(ncfg, gcfg)
    vehicle = vehicle if vehicle is not None else load_vehicle()
    cc = case_config if case_config is not None else make_case(case)
    sim = Simulator(vehicle, cc, dt=lcfg.sim_dt_s, record=True)  # as the node
    navigator = Navigator(ncfg, vehicle=vehicle)
    sched = GuidanceScheduler(vehicle, gcfg, solver=solver)
    log = FlightLogBuilder(meta={
        "mode": "offline", "case": int(cc.number), "case_name": cc.name,
        "closed_loop": gcfg.closed_loop, "nodes": gcfg.nodes,
        "guidance_config": dataclasses.asdict(gcfg), "nav_config": dataclasses.asdict(ncfg),
        "loop_config": dataclasses.asdict(lcfg)})

    out = sched.prelaunch()
    log.add_solution(out.solution)
    log.add_command(out.command)
    sim.set_command(out.command.body_axis)
    st0 = sim.state
    log.add_event("liftoff", 0.0, altitude=float(st0.altitude), mass=float(st0.m))
    period = lcfg.sync_period_ns
    status = "t_max"
    k = 0
    while True:
        t_ns = sync_time_ns(k, period)
        st = sim.state
        row = truth_row(st)
        row["t"] = ns_to_s(t_ns)           # the sync stamp, as on the wire in SIL
        log.add_truth(row)
        if progress is not None:
            progress(ns_to_s(t_ns), st)
        # the accelerometer and attitude truth at the sample, as on /vehicle/state
        est = navigator.update(TruthSample(t_ns, st.R, st.V, st.m, st.rl10_on,
                                           specific_force(sim.dyn, st), st.body_axis))
        if est is not None:                # None: no estimate due (NavConfig.rate_hz)
            log.add_nav(est)
        out = sched.step(t_ns, est)
        if out.solution is not None:
            log.add_solution(out.solution)
        if out.command is not None:
            log.add_command(out.command)
            sim.set_command(out.command.body_axis)
        t_next = sync_time_ns(k + 1, period)
        if ns_to_s(t_next) > lcfg.max_time_s:
            break
        t_before = sim.t
        for ev in sim.advance(ns_to_s(t_next)):
            log.add_event(ev.name, ev.t, altitude=ev.altitude, mass=ev.mass)
        k += 1
        if sim.meco:
            status = "meco"
            row = truth_row(sim.state)
            log.add_truth(row)
            log.meco = meco_dict(row)
            break
        if sim.t <= t_before:  # stopped without MECO (impact)
            status = "impact"
            break
    log.meta["status"] = status
    log.meta["nav_gate_counts"] = dict(sched.gate.counts)
    log.meta["engine_estimate"] = sched.engine_summary()
    return log.build(wall_time_s=time.perf_counter() - w0)


def _main(argv=None) -> int:
    ap = OneLineParser(prog="python -m ascent_guidance.runner",
                                 description="offline closed-loop flight (no ROS)")
    ap.add_argument("--case", type=int, default=1)
    ap.add_argument("--open-loop", action="store_true")
    ap.add_argument("--nodes", type=int, default=12)
    ap.add_argument("--out", default=None, help="directory for flight_log.npz/.json")
    a = ap.parse_args(argv)
    try:
        log = fly(a.case, closed_loop=not a.open_loop, nodes=a.nodes)
    except (FswConfigError, ValueError) as exc:
        print(f"runner: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    from vehicle_sim.vehicle import load_vehicle
    if log.meco is not None:
        e = log.terminal_errors(load_vehicle())
        ft = 0.3048
        print(f"case {a.case} {'closed' if not a.open_loop else 'open'}-loop: MECO t="
              f"{log.meco['t']:.3f} s  dh={e['altitude'] / ft:+.4f} ft  R.1f="
              f"{e['lateral_position'] / ft:+.4f} ft  V.1f={e['lateral_velocity'] / ft:+.4f} "
              f"ft/s  gamma={math.degrees(e['flight_path_angle']):+.3e} deg  "
              f"Vf={e['speed'] / ft:.1f} ft/s  solves={len(log.solution_messages)}  "
              f"wall={log.wall_time_s:.2f} s")
    else:
        print(f"case {a.case}: no MECO ({log.meta['status']}), wall={log.wall_time_s:.2f} s")
    if a.out:
        log.save(a.out)
    return 0 if log.meco is not None else 1


if __name__ == "__main__":
    sys.exit(_main())
