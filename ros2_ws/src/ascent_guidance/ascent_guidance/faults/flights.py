"""SIL flights with faults (case 1, 12 nodes, lockstep), on :func:`ascent_guidance.fly.fly_sil`.

Three flights, each a :class:`Hooks` of fly_sil:

* ``nav``: navigation remapped to /nav/raw, the :mod:`.injector` relay in between with the
  windows of :data:`NAV_SCHEDULE`; guidance ``nav_wait_timeout_s`` = 2 s (wall; default 5 s):
  each due time without nav costs 2 s of wall time (7 in this flight), far above the
  milliseconds nav(t) normally takes, so a loaded machine does not add a spurious hold; the recorder gets SIGTERM at
  t = 150 s (its bag must be complete and readable without recovery).
* ``restart``: guidance SIGKILLed once the simulator reaches t = 60 s and started again
  (``start_mode`` auto: it resumes in flight); the recorder SIGKILLed at t = 120 s (the bag
  is recovered with ``scripts/record --recover`` and must lose at most 1 s).
* ``newton``: every in-flight re-solve capped at 0 Newton iterations
  (``resolve_max_newton_iterations`` = 0): all re-solves fail and the launch solution is
  propagated to MECO; the recorder gets SIGINT at t = 100 s.
"""
from __future__ import annotations

import json
import os
import re
import signal
import sys
import time

import numpy as np

from .. import fly as flymod

CASE, NODES = 1, 12
#: /nav/state fault windows of the ``nav`` flight (sim time, s; see :mod:`.schedule`).
#: Re-solves are due at 10, 20, ... s, commands every 1 s.
NAV_SCHEDULE = [
    {"kind": "overspeed", "t0": 20.0, "t1": 21.0},      # re-solve at 20 skipped, at 21 at once
    {"kind": "nan_position", "t0": 30.0, "t1": 32.0},   # 30, 31 hold; re-solve at 32
    {"kind": "inf_velocity", "t0": 40.0, "t1": 41.0},   # 40 hold; re-solve at 41
    {"kind": "negative_mass", "t0": 44.0, "t1": 45.0},  # 44 hold (no re-solve due)
    {"kind": "below_ground", "t0": 46.0, "t1": 47.0},   # 46 hold
    {"kind": "duplicate", "t0": 52.0, "t1": 54.0},      # harmless (lockstep re-send kind)
    {"kind": "swap", "t0": 55.0, "t1": 57.0},           # out of order, harmless
    {"kind": "delay", "t0": 62.0, "t1": 64.0},          # 63 hold; backlog stale at 64
    {"kind": "silent", "t0": 96.0, "t1": 101.0},        # 5 s: 97..100 hold, 100 skipped, 101
]
RECORDER_SIGNAL_T = {"nav": (150.0, signal.SIGTERM), "restart": (120.0, signal.SIGKILL),
                     "newton": (100.0, signal.SIGINT)}
GUIDANCE_KILL_T = 60.0


class Hooks:
    """fly_sil hooks of one fault flight (see :func:`ascent_guidance.fly.fly_sil`)."""

    def __init__(self, name: str, out_dir: str) -> None:
        self.name, self.out_dir = name, out_dir
        self.overrides: dict = {}
        self.ros_args: dict = {}
        self.extra: list = []
        self.events: dict = {}          # what was done when (sim time, wall time)
        self.procs = None
        self._guidance_cmd = None
        sig_t, sig = RECORDER_SIGNAL_T[name]
        self.recorder_at, self.recorder_sig = sig_t, sig
        if name == "nav":
            self.ros_args["navigation"] = ["-r", "/nav/state:=/nav/raw"]
            self.overrides["guidance"] = {"nav_wait_timeout_s": 2.0}
            self.extra.append(("injector", [sys.executable, "-m", "ascent_guidance.faults.injector",
                                            json.dumps(NAV_SCHEDULE), "--ros-args",
                                            "-p", "use_sim_time:=true"]))
        elif name == "newton":
            self.overrides["guidance"] = {"resolve_max_newton_iterations": 0}
        elif name != "restart":
            raise ValueError(f"unknown fault flight {name!r}")

    def on_spin(self, mon, procs) -> None:
        self.procs = procs
        if mon.last_state is None:
            return
        t = mon.ns_to_s(mon.wire.header_ns(mon.last_state))
        if "recorder_signal" not in self.events and t >= self.recorder_at:
            procs.kill("record", self.recorder_sig)
            self.events["recorder_signal"] = {"t_sim": t, "wall_ns": time.time_ns(),
                                              "signal": signal.Signals(self.recorder_sig).name}
        if self.name == "restart" and "guidance_kill" not in self.events and t >= GUIDANCE_KILL_T:
            cmd = procs.get("guidance").args
            procs.kill("guidance", signal.SIGKILL)
            procs.get("guidance").wait(10)
            self.events["guidance_kill"] = {"t_sim": t, "wall_ns": time.time_ns()}
            procs.start("guidance_restarted", list(cmd))
            self.events["guidance_restart_wall_ns"] = time.time_ns()


def fly_fault(name: str, out_dir: str, timeout_s: float = 400.0, progress=None):
    """One fault flight; returns (FlightLog, Hooks). Raises flymod.FlyError on failure."""
    hooks = Hooks(name, out_dir)
    log, _ = flymod.fly_sil(CASE, True, NODES, out_dir, True, timeout_s,
                            progress=progress or (lambda s: None), hooks=hooks)
    return log, hooks


def commands(log) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], mode) of the commands, sorted by time."""
    t = np.asarray(log.commands["t"], float)
    order = np.argsort(t, kind="stable")
    return t[order], np.asarray(log.commands["mode"], int)[order]


def mode_at(log, t: float) -> str | None:
    tt, mm = commands(log)
    i = np.nonzero(np.abs(tt - t) < 1e-6)[0]
    return flymod.MODE_NAMES.get(int(mm[i[-1]])) if len(i) else None


def solutions(log) -> list[dict]:
    s = log.solutions
    return [{"id": int(s["solution_id"][i]), "t0": float(s["t0"][i]),
             "success": bool(s["success"][i]), "message": log.solution_messages[i]}
            for i in range(len(log.solution_messages))]


def solutions_after_restart(log) -> list[dict]:
    """The solutions of a guidance process restarted in flight: those after the last reset of
    the solution ids (a new process counts from 1 again). Not "t0 after the kill": the old
    process may publish its solve of the kill's very time step before the signal arrives,
    and under CPU load the monitor that triggers the kill sees /vehicle/state late (the old
    process then solves later steps too; measured: the signal sent at 61.1 s by the
    monitor's clock, the old process's last solve at t0 = 70 s)."""
    sols = solutions(log)
    k = max((i for i in range(1, len(sols)) if sols[i]["id"] <= sols[i - 1]["id"]), default=None)
    return [] if k is None else sols[k:]


RESUMED_RE = re.compile(r"guidance restarted in flight at t=([0-9.]+) s")


def resumed_at(lines) -> float | None:
    """The sim time [s] the restarted guidance process says it resumed at (its log line
    "guidance restarted in flight at t=... s"), None without one."""
    for ln in lines:
        m = RESUMED_RE.search(ln)
        if m:
            return float(m.group(1))
    return None


def terminal_errors_paper_units(log) -> dict:
    """The flight's Table 1-2 row (``report.paper_units``) and its MECO time."""
    from vehicle_sim.vehicle import load_vehicle

    from ..report import paper_units
    return {**paper_units(log.terminal_errors(load_vehicle())),
            "t_meco_s": float(log.meco["t"])}


def within_table2(errors: dict, case: int = CASE) -> tuple[bool, list[str]]:
    """|error| <= |the paper's Table 2 value| for the four error columns of ``case``."""
    from ..paper_data import TABLE2
    bad = [f"{k} {errors[k]:+.4g} beyond +-{abs(TABLE2[case][k]):.4g}"
           for k in ("altitude_ft", "lateral_position_ft", "lateral_velocity_ft_s",
                     "flight_path_angle_deg") if abs(errors[k]) > abs(TABLE2[case][k])]
    return not bad, bad


def log_lines(out_dir: str, name: str) -> list[str]:
    path = os.path.join(out_dir, "logs", f"{name}.log")
    try:
        with open(path, "rb") as fh:
            return fh.read().decode(errors="replace").splitlines()
    except OSError:
        return []
