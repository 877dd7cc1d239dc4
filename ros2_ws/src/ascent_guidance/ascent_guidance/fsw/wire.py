"""Field-by-field conversion between the FSW records and the ascent_msgs messages.

Duck typed (no rclpy / ascent_msgs import): ``fill_*`` write into a message object the
caller created, ``*_from_msg`` read one. Stamps are integer ns (``simtime``); floats are
copied unchanged, so a value crosses the wire bit for bit.
"""
from __future__ import annotations

import math

import numpy as np
# /vehicle/state is written by vehicle_sim (which must not import ascent_guidance): its
# phase / event codes and fill_vehicle_state live there and are re-exported here.
from vehicle_sim.wire import (EVENT_CODES, PHASE_ACCEL_LIMIT, PHASE_BOTH_ENGINES,  # noqa: F401
                              PHASE_MECO, PHASE_PRELAUNCH, PHASE_SSME_ONLY, _vec,
                              fill_vehicle_state)

from .navigation import NavEstimate, TruthSample
from .simtime import ns_to_stamp, stamp_to_ns

def _stamp(stamp, t_ns: int) -> None:
    stamp.sec, stamp.nanosec = ns_to_stamp(t_ns)


def _ns(stamp) -> int:
    return stamp_to_ns(stamp.sec, stamp.nanosec)


def _arr(v3) -> np.ndarray:
    return np.array([v3.x, v3.y, v3.z], dtype=float)


def header_ns(msg) -> int:
    return _ns(msg.header.stamp)


# ---- /vehicle/state ------------------------------------------------------------------------
def truth_sample_from_msg(msg) -> TruthSample:
    return TruthSample(_ns(msg.header.stamp), _arr(msg.position), _arr(msg.velocity),
                       msg.mass, msg.rl10_on, _arr(msg.specific_force), _arr(msg.body_axis))


def truth_row_from_msg(msg, t: float) -> dict:
    """A FlightLog truth row from a VehicleState (t: the float time, from ns_to_s)."""
    return {"t": t, "R": _arr(msg.position), "V": _arr(msg.velocity), "m": msg.mass,
            "altitude": msg.altitude, "mach": msg.mach,
            "dynamic_pressure": msg.dynamic_pressure, "alpha": msg.angle_of_attack,
            "axial_acceleration": msg.axial_acceleration, "ssme_thrust": msg.ssme_thrust,
            "rl10_thrust": msg.rl10_thrust, "throttle": msg.throttle,
            "body_axis": _arr(msg.body_axis), "rl10_on": bool(msg.rl10_on),
            "on_acceleration_limit": bool(msg.on_acceleration_limit)}


# ---- /nav/state ----------------------------------------------------------------------------
def fill_nav_state(msg, est: NavEstimate, frame_id: str) -> None:
    msg.header.frame_id = frame_id
    _stamp(msg.header.stamp, est.t_ns)
    _stamp(msg.source_stamp, est.source_t_ns)
    R = est.R if est.valid else np.zeros(3)
    V = est.V if est.valid else np.zeros(3)
    _vec(msg.position, R)
    _vec(msg.velocity, V)
    msg.mass = float(est.m) if est.valid else 0.0
    msg.rl10_on = bool(est.rl10_on)
    msg.valid = bool(est.valid)
    msg.position_sigma = float(est.position_sigma)
    msg.velocity_sigma = float(est.velocity_sigma)
    _vec(msg.specific_force, est.specific_force)
    msg.specific_force_sigma = float(est.specific_force_sigma)


def nav_from_msg(msg) -> NavEstimate:
    valid = bool(msg.valid)
    R, V, m = _arr(msg.position), _arr(msg.velocity), float(msg.mass)
    if not valid:
        R, V, m = np.full(3, np.nan), np.full(3, np.nan), math.nan
    return NavEstimate(_ns(msg.header.stamp), _ns(msg.source_stamp), R, V, m,
                       bool(msg.rl10_on), valid, float(msg.position_sigma),
                       float(msg.velocity_sigma), _arr(msg.specific_force),
                       float(msg.specific_force_sigma))


# ---- /guidance/attitude_command ------------------------------------------------------------
def fill_command(msg, cmd, frame_id: str) -> None:
    msg.header.frame_id = frame_id
    _stamp(msg.header.stamp, cmd.t_ns)
    _vec(msg.body_axis, cmd.body_axis)
    q = cmd.quaternion
    msg.attitude.x, msg.attitude.y, msg.attitude.z, msg.attitude.w = (float(v) for v in q)
    msg.mode = int(cmd.mode)
    msg.solution_id = int(cmd.solution_id)
    msg.solution_age = float(cmd.solution_age)


def command_row_from_msg(msg, t: float) -> dict:
    a = msg.attitude
    return {"t": t, "body_axis": _arr(msg.body_axis), "quaternion": (a.x, a.y, a.z, a.w),
            "mode": int(msg.mode), "solution_id": int(msg.solution_id),
            "solution_age": float(msg.solution_age)}


# ---- /guidance/solution --------------------------------------------------------------------
def fill_solution(msg, sol, frame_id: str) -> None:
    msg.header.frame_id = frame_id
    _stamp(msg.header.stamp, sol.t0_ns)
    msg.solution_id = int(sol.solution_id)
    msg.success = bool(sol.success)
    msg.message = str(sol.message)
    msg.newton_iterations = int(sol.newton_iterations)
    msg.outer_iterations = int(sol.outer_iterations)
    msg.residual_norm = float(sol.residual_norm)
    msg.t_co, msg.t_a, msg.t_f = float(sol.t_co), float(sol.t_a), float(sol.t_f)
    msg.final_speed = float(sol.final_speed)
    _vec(msg.final_position, sol.R_f)
    _vec(msg.final_velocity, sol.V_f)
    msg.final_mass = float(sol.m_f)
    _vec(msg.p0, sol.P0)
    _vec(msg.q0, sol.Q0)
    msg.terminal_residuals = [float(v) for v in np.asarray(sol.terminal_residuals, float)]
    msg.solve_time = float(sol.solve_time)


def solution_row_from_msg(msg, t0: float) -> dict:
    return {"solution_id": int(msg.solution_id), "t0": t0, "success": bool(msg.success),
            "newton_iterations": int(msg.newton_iterations),
            "outer_iterations": int(msg.outer_iterations),
            "residual_norm": msg.residual_norm, "t_co": msg.t_co, "t_a": msg.t_a,
            "t_f": msg.t_f, "final_speed": msg.final_speed, "R_f": _arr(msg.final_position),
            "V_f": _arr(msg.final_velocity), "m_f": msg.final_mass, "P0": _arr(msg.p0),
            "Q0": _arr(msg.q0),
            "terminal_residuals": np.array(list(msg.terminal_residuals), dtype=float),
            "solve_time": msg.solve_time}
