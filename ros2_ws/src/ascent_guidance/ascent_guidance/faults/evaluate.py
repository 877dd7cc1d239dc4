"""Expected vs observed for the three fault flights of :mod:`.flights` (faults.json rows)."""
from __future__ import annotations

import math
import re

import numpy as np

from . import flights as fl
from .bagcheck import check_bag

#: nav flight: the command mode expected at each due time t (see flights.NAV_SCHEDULE)
NAV_EXPECTED_MODES = {
    19: "CLOSED_LOOP", 20: "HOLD_LAST_SOLUTION", 21: "CLOSED_LOOP",
    30: "HOLD_LAST_SOLUTION", 31: "HOLD_LAST_SOLUTION", 32: "CLOSED_LOOP",
    40: "HOLD_LAST_SOLUTION", 41: "CLOSED_LOOP", 44: "HOLD_LAST_SOLUTION", 45: "CLOSED_LOOP",
    46: "HOLD_LAST_SOLUTION", 47: "CLOSED_LOOP", 52: "CLOSED_LOOP", 53: "CLOSED_LOOP",
    55: "CLOSED_LOOP", 56: "CLOSED_LOOP", 62: "CLOSED_LOOP", 63: "HOLD_LAST_SOLUTION",
    64: "CLOSED_LOOP", 96: "CLOSED_LOOP", 97: "HOLD_LAST_SOLUTION", 98: "HOLD_LAST_SOLUTION",
    99: "HOLD_LAST_SOLUTION", 100: "HOLD_LAST_SOLUTION", 101: "CLOSED_LOOP",
}
#: nav flight: (t0 of the skipped re-solve, t0 of the recovery re-solve at once)
NAV_RESOLVES = {"overspeed": (20, 21), "nan_position": (30, 32), "inf_velocity": (40, 41),
                "silent": (100, 101)}
#: the rejection kind the guidance log must name for each injected fault
NAV_LOG_KINDS = {"overspeed": "overspeed", "nan_position": "non_finite",
                 "inf_velocity": "non_finite", "negative_mass": "mass",
                 "below_ground": "below_ground", "delay": "stale", "swap": "out_of_order"}
_STAMP = re.compile(r"^\[\w+\] \[(\d+)\.(\d+)\]")


def _row(fault, expected, observed, passed, terr):
    return {"fault": fault, "expected": expected, "observed": observed, "passed": bool(passed),
            "terminal_errors": terr}


def _window(kind):
    return next(w for w in fl.NAV_SCHEDULE if w["kind"] == kind)


def nav_rows(log, hooks, out_dir) -> list[dict]:
    terr = fl.terminal_errors_paper_units(log)
    in_t2, why = fl.within_table2(terr)
    sols = fl.solutions(log)
    glog = "\n".join(fl.log_lines(out_dir, "guidance"))
    rows = []
    kinds = [w["kind"] for w in fl.NAV_SCHEDULE]
    for kind in kinds:
        w = _window(kind)
        due = [t for t in NAV_EXPECTED_MODES if w["t0"] - 1 <= t <= w["t1"] + 1]
        if kind == "silent":
            due = [t for t in NAV_EXPECTED_MODES if 96 <= t <= 101]
        exp_modes = {t: NAV_EXPECTED_MODES[t] for t in due}
        got_modes = {t: fl.mode_at(log, float(t)) for t in due}
        ok = got_modes == exp_modes
        obs = {"modes": got_modes}
        exp = f"/nav/state {kind} in [{w['t0']:g}, {w['t1']:g}) s: command modes {exp_modes}"
        if kind in NAV_LOG_KINDS:
            needle = f"nav estimate rejected ({NAV_LOG_KINDS[kind]})"
            obs["logged"] = needle in glog
            ok = ok and obs["logged"]
            exp += f"; guidance logs '{needle}'"
        if kind == "silent":
            obs["logged"] = "no /nav/state for t=" in glog
            ok = ok and obs["logged"]
            exp += "; guidance logs 'no /nav/state for t=...'"
        if kind in NAV_RESOLVES:
            skip_t, rec_t = NAV_RESOLVES[kind]
            skipped = [s for s in sols if abs(s["t0"] - skip_t) < 1e-6]
            recov = [s for s in sols if abs(s["t0"] - rec_t) < 1e-6]
            obs["skipped"] = [s["message"] for s in skipped]
            obs["recovery"] = [(s["success"], s["message"]) for s in recov]
            ok = ok and (len(skipped) == 1 and not skipped[0]["success"]
                         and "navigation unusable" in skipped[0]["message"]
                         and len(recov) == 1 and recov[0]["success"])
            exp += (f"; re-solve at {skip_t} s skipped (navigation unusable), "
                    f"recovery re-solve at {rec_t} s converges")
        if kind == "duplicate":
            ok = ok and "rejected (duplicate)" not in glog    # not worth a warning line
        rows.append(_row(f"nav_{kind}", exp, obs, ok, terr))   # the shared flight's MECO
    rows.append(_row("nav_faults_meco", "MECO within |Table 2 case 1| after all /nav/state faults",
                     {"within_table2": in_t2, "beyond": why}, in_t2, terr))
    return rows


def _wall_ns(line: str) -> int | None:
    m = _STAMP.match(line)
    return int(m.group(1)) * 10 ** 9 + int(m.group(2).ljust(9, "0")[:9]) if m else None


def restart_rows(log, hooks, out_dir) -> list[dict]:
    terr = fl.terminal_errors_paper_units(log)
    in_t2, why = fl.within_table2(terr)
    kill = hooks.events.get("guidance_kill", {})
    t_kill = kill.get("t_sim", math.nan)
    lines = fl.log_lines(out_dir, "guidance_restarted")
    resumed = [ln for ln in lines if "restarted in flight" in ln]
    sols = fl.solutions_after_restart(log)
    first = sols[0] if sols else None
    t_c, modes = fl.commands(log)
    after = modes[t_c > (first["t0"] if first else math.inf)]
    # killed_at_t_s: the sim time the fly driver's monitor had seen when it sent the signal
    # (late under CPU load); resumed_at_t_s: the restarted process's own (lockstep) time
    obs = {"killed_at_t_s": t_kill, "resumed_at_t_s": fl.resumed_at(resumed),
           "resumed_line": resumed[0][-120:] if resumed else None,
           "restart_wall_s": ((_wall_ns(resumed[0]) - kill["wall_ns"]) / 1e9
                              if resumed and kill else None),
           "first_solution_after_restart": first,
           "modes_after": sorted({fl.flymod.MODE_NAMES[int(m)] for m in after}),
           "within_table2": in_t2, "beyond": why}
    ok = (bool(resumed) and first is not None and first["id"] == 1 and first["success"]
          and first["t0"] >= t_kill - 1e-6 and in_t2)
    return [_row("guidance_sigkill_restart",
                 "guidance SIGKILLed at t = 60 s, restarted: resumes in flight, cold solve from "
                 "the current nav state converges, MECO within |Table 2 case 1|", obs, ok, terr)]


def newton_rows(log, hooks, out_dir, offline_open_loop=None) -> list[dict]:
    terr = fl.terminal_errors_paper_units(log)
    sols = fl.solutions(log)
    t_c, modes = fl.commands(log)
    sid = np.asarray(log.commands["solution_id"], int)[np.argsort(log.commands["t"], kind="stable")]
    names = [fl.flymod.MODE_NAMES[int(m)] for m in modes]
    in_flight = [n for t, n in zip(t_c, names) if 10.0 <= t]
    obs = {"solutions": len(sols), "failed_resolves": sum(not s["success"] for s in sols[1:]),
           "resolve_messages": sorted({s["message"] for s in sols[1:]}),
           "modes_from_10s": sorted(set(in_flight)), "solution_ids_used": sorted(set(sid.tolist()))}
    ok = (sols[0]["success"] and all(not s["success"] for s in sols[1:]) and len(sols) > 1
          and set(in_flight) <= {"HOLD_LAST_SOLUTION", "TERMINAL_HOLD"}
          and set(sid.tolist()) == {1})
    exp = ("every in-flight re-solve capped at 0 Newton iterations fails; commands hold the "
           "launch solution (HOLD_LAST_SOLUTION, solution 1) to MECO")
    if offline_open_loop is not None:
        dR = float(np.max(np.abs(np.asarray(log.meco["R"]) - np.asarray(offline_open_loop.meco["R"]))))
        dV = float(np.max(np.abs(np.asarray(log.meco["V"]) - np.asarray(offline_open_loop.meco["V"]))))
        obs["meco_vs_offline_open_loop"] = {"max_dR_m": dR, "max_dV_m_s": dV}
        ok = ok and dR == 0.0 and dV == 0.0
        exp += "; MECO bit-identical to the offline open-loop flight (the launch solution flown)"
    return [_row("newton_failure_forced", exp, obs, ok, terr)]


def recorder_row(name, hooks, out_dir) -> dict:
    ev = hooks.events.get("recorder_signal")
    rc = hooks.procs.get("record").returncode if getattr(hooks, "procs", None) else None
    if ev is None:
        return _row(f"recorder_{name}", "recorder signalled mid-flight", "no signal sent", False, None)
    sig = ev["signal"]
    obs = check_bag(f"{out_dir}/bag", sig, ev["wall_ns"], ev["t_sim"], rc)
    exp = ("recorder SIGKILLed mid-flight: bag recoverable (scripts/record --recover), <= 1 s "
           "(wall) lost, no gap in /vehicle/state" if sig == "SIGKILL" else
           f"recorder {sig} mid-flight: exit 0, complete bag (opens without recovery, CRCs and "
           "counts checked, no gap in /vehicle/state)")
    return _row(f"recorder_{sig.lower()}", exp, obs, obs["passed"], None)
