"""``scripts/solve [FILE]``: one HG guidance solve, JSON in (stdin or FILE), JSON out.

Input (SI, launch inertial frame: x up at the site at t = 0, y east, z north)::

  {"state": {"time_s": 0.0, "position_m": [x, y, z], "velocity_m_s": [vx, vy, vz],
             "mass_kg": m, "rl10_on": true},
   "environment": {"atmosphere": true, "gravity": "inverse-square", "wind": "none"},
   "nodes": 12,
   "warm_start": <a previous output (or its "warm_start_data")>,   (optional)
   "vehicle_file": "path/to/vehicle.yaml",                         (optional, default X-33)
   "options": {"max_newton_iterations": 30, ...}}                  (optional, SolveOptions)

Defaults: environment atmosphere true, gravity inverse-square, wind none, ca_scale and
cn_scale 1 (factors on guidance's C_A, C_N); nodes 12.
"gravity": "linear" with the atmosphere off is the pure vacuum solution.

Output keys: success, message, final_speed_m_s, t_co_s, t_a_s, t_f_s, final_position_m,
final_velocity_m_s, final_mass_kg, terminal_residuals (Eqs. 12 and 22, nondimensional),
newton_iterations, outer_iterations, solve_ms, p0, q0 (initial costates, nondimensional,
scale P.1_V(t_f) = 1), warm_start_data (pass the whole output back as "warm_start").
Times are absolute [s]; t_co_s / t_a_s are null when the event is already behind.

Exit status: 0 converged, 1 solved but not converged (JSON still printed), 2 bad input (one
line on stderr naming the field).
"""
from __future__ import annotations

import json
import math
import sys

USAGE = __doc__

_TOP = ("state", "environment", "nodes", "warm_start", "vehicle_file", "options")
_STATE = ("time_s", "position_m", "velocity_m_s", "mass_kg", "rl10_on")
_ENV = ("atmosphere", "gravity", "wind", "ca_scale", "cn_scale")


class InputError(Exception):
    pass


def _num(x):
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _vec(a):
    return [_num(v) for v in a]


def parse(text: str):
    """Validate the JSON document; returns (problem, warm_start, options)."""
    from vehicle_sim.vehicle import VehicleConfigError, load_vehicle
    from ascent_guidance.core import Environment, GuidanceInputError, GuidanceProblem
    try:
        doc = json.loads(text)   # NaN/Infinity pass here and are rejected per field below
    except json.JSONDecodeError as exc:
        raise InputError(f"input: malformed JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    if not isinstance(doc, dict):
        raise InputError("input: expected a JSON object")
    for k in doc:
        if k not in _TOP:
            raise InputError(f"input.{k}: unknown key (allowed: {', '.join(_TOP)})")
    st = doc.get("state")
    if not isinstance(st, dict):
        raise InputError("state: missing or not an object")
    for k in _STATE:
        if k not in st:
            raise InputError(f"state.{k}: missing")
    for k in st:
        if k not in _STATE:
            raise InputError(f"state.{k}: unknown key (allowed: {', '.join(_STATE)})")
    env_doc = doc.get("environment", {})
    if not isinstance(env_doc, dict):
        raise InputError("environment: expected an object")
    for k in env_doc:
        if k not in _ENV:
            raise InputError(f"environment.{k}: unknown key (allowed: {', '.join(_ENV)})")
    try:
        vehicle = load_vehicle(doc.get("vehicle_file"))
    except VehicleConfigError as exc:
        raise InputError(f"vehicle_file: {exc}") from None
    if doc.get("vehicle_file") is not None and not isinstance(doc["vehicle_file"], str):
        raise InputError("vehicle_file: expected a path string")
    try:
        env = Environment(atmosphere=env_doc.get("atmosphere", True),
                          gravity=env_doc.get("gravity", "inverse-square"),
                          wind=env_doc.get("wind", "none"),
                          ca_scale=env_doc.get("ca_scale", 1.0),
                          cn_scale=env_doc.get("cn_scale", 1.0))
        for k, name in (("position_m", "state.position_m"), ("velocity_m_s", "state.velocity_m_s")):
            v = st[k]
            if not isinstance(v, list) or len(v) != 3 or any(
                    isinstance(x, bool) or not isinstance(x, (int, float)) for x in v):
                raise InputError(f"{name}: expected a list of 3 numbers")
        for k in ("time_s", "mass_kg"):
            if isinstance(st[k], bool) or not isinstance(st[k], (int, float)):
                raise InputError(f"state.{k}: expected a number")
            if not math.isfinite(st[k]):
                raise InputError(f"state.{k}: {st[k]!r} is not a finite number")
        if not isinstance(st["rl10_on"], bool):
            raise InputError("state.rl10_on: expected true or false")
        nodes = doc.get("nodes", 12)
        if isinstance(nodes, bool) or not isinstance(nodes, int):
            raise InputError(f"nodes: {nodes!r} not an integer in [4, 200]")
        prob = GuidanceProblem(vehicle, st["time_s"], st["position_m"], st["velocity_m_s"],
                               st["mass_kg"], st["rl10_on"], env, nodes)
    except GuidanceInputError as exc:
        msg = str(exc)
        for a, b in (("t0:", "state.time_s:"), ("R0:", "state.position_m:"),
                     ("V0:", "state.velocity_m_s:"), ("m0:", "state.mass_kg:"),
                     ("rl10_on:", "state.rl10_on:")):
            if msg.startswith(a):
                msg = b + msg[len(a):]
        raise InputError(msg) from None
    ws = doc.get("warm_start")
    if ws is not None:
        if not isinstance(ws, dict):
            raise InputError("warm_start: expected a previous output object")
        ws = ws.get("warm_start_data", ws)
        if not isinstance(ws, dict) or not ws:
            raise InputError("warm_start.warm_start_data: missing or empty (previous solve failed?)")
    opts = doc.get("options")
    if opts is not None and not isinstance(opts, dict):
        raise InputError("options: expected an object")
    return prob, ws, opts


def result_json(r) -> dict:
    return {
        "success": bool(r.success), "message": r.message,
        "final_speed_m_s": _num(r.final_speed),
        "t_co_s": _num(r.t_co), "t_a_s": _num(r.t_a), "t_f_s": _num(r.t_f),
        "final_position_m": _vec(r.R_f), "final_velocity_m_s": _vec(r.V_f),
        "final_mass_kg": _num(r.m_f), "terminal_residuals": _vec(r.terminal_residuals),
        "newton_iterations": int(r.newton_iterations),
        "outer_iterations": int(r.outer_iterations),
        "solve_ms": r.solve_time_s * 1e3, "p0": _vec(r.P0), "q0": _vec(r.Q0),
        "warm_start_data": r.warm_start_data(),
    }


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("-h", "--help"):
        sys.stdout.write(USAGE)
        return 0
    if len(argv) > 1:
        sys.stderr.write("solve: error: expected at most one FILE argument (see --help)\n")
        return 2
    try:
        if argv and argv[0] != "-":
            try:
                with open(argv[0], encoding="utf-8") as fh:
                    text = fh.read()
            except OSError as exc:
                raise InputError(f"FILE: cannot read {argv[0]} ({exc.strerror})") from None
        else:
            text = sys.stdin.read()
        prob, ws, opts = parse(text)
        from ascent_guidance.core import GuidanceInputError, solve
        try:
            r = solve(prob, warm_start=ws, options=opts)
        except GuidanceInputError as exc:
            raise InputError(str(exc)) from None
    except InputError as exc:
        sys.stderr.write(f"solve: error: {exc}\n")
        return 2
    json.dump(result_json(r), sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return 0 if r.success else 1


if __name__ == "__main__":
    sys.exit(main())
