"""SIL fault flights (one shared campaign, tests/faults/conftest.py): each fault's effect,
read from the recorded flight logs, against what the scheduler's rules and the paper's
Table 2 require (case 1, 12 nodes, lockstep)."""
import math

import numpy as np
import pytest

from ascent_guidance.faults import flights as fl
from ascent_guidance.fsw import FlightLog
from ascent_guidance.paper_data import TABLE1, TABLE2
from ascent_guidance.runner import fly

pytestmark = [pytest.mark.ros, pytest.mark.slow]
MODES = {"C": "CLOSED_LOOP", "H": "HOLD_LAST_SOLUTION", "T": "TERMINAL_HOLD"}
ERR_KEYS = ("altitude_ft", "lateral_position_ft", "lateral_velocity_ft_s", "flight_path_angle_deg")


def _log(campaign, name):
    out, rows, p = campaign
    try:
        return FlightLog.load(str(out / name))
    except OSError:
        pytest.fail(f"flight {name} left no log: {p.stdout[-1500:]} {p.stderr[-1500:]}")


def _modes(log, times):
    return "".join(next(k for k, v in MODES.items() if v == fl.mode_at(log, float(t)))
                   for t in times)


def _sol_at(log, t0):
    return [s for s in fl.solutions(log) if abs(s["t0"] - t0) < 1e-6]


def _guidance_log(campaign, name, node="guidance"):
    return "\n".join(fl.log_lines(str(campaign[0] / name), node))


def _assert_within_table2(log):
    e = fl.terminal_errors_paper_units(log)
    for k in ERR_KEYS:
        assert abs(e[k]) <= abs(TABLE2[1][k]), (k, e[k], TABLE2[1][k])


# ---- /nav/state faults (injector windows of flights.NAV_SCHEDULE) -----------------------
@pytest.mark.parametrize("kind,times,modes,skip,recover", [
    ("overspeed", range(19, 23), "CHCC", 20, 21),
    ("nan_position", range(29, 34), "CHHCC", 30, 32),
    ("inf_velocity", range(39, 43), "CHCC", 40, 41),
    ("negative_mass", range(43, 46), "CHC", None, None),
    ("below_ground", range(45, 48), "CHC", None, None),
])
def test_bad_nav_content_held_logged_recovered(campaign, kind, times, modes, skip, recover):
    log = _log(campaign, "nav")
    assert _modes(log, times) == modes
    glog = _guidance_log(campaign, "nav")
    assert f"nav estimate rejected ({fl_kind(kind)})" in glog
    if skip is not None:
        s, r = _sol_at(log, skip), _sol_at(log, recover)
        assert len(s) == 1 and not s[0]["success"] and "navigation unusable" in s[0]["message"]
        assert len(r) == 1 and r[0]["success"]          # re-solve at once on recovery


def fl_kind(kind):
    return {"overspeed": "overspeed", "nan_position": "non_finite", "inf_velocity": "non_finite",
            "negative_mass": "mass", "below_ground": "below_ground"}[kind]


def test_duplicated_and_out_of_order_nav_change_nothing(campaign):
    log = _log(campaign, "nav")
    assert _modes(log, range(51, 58)) == "CCCCCCC"
    glog = _guidance_log(campaign, "nav")
    assert "nav estimate rejected (out_of_order)" in glog
    assert "rejected (duplicate)" not in glog           # lockstep re-send kind: not a warning


def test_stale_nav_backlog_rejected_and_hold_while_late(campaign):
    log = _log(campaign, "nav")
    # nav held back over [62, 64): at 62 the 61.9 estimate is 0.1 s old (usable), at 63 it
    # is 1.1 s old (> nav_max_age_s 1 s): hold; the backlog arriving at 64 is stale
    assert _modes(log, range(61, 66)) == "CCHCC"
    assert "nav estimate rejected (stale)" in _guidance_log(campaign, "nav")


def test_nav_silent_5s_holds_then_resolves_at_once(campaign):
    log = _log(campaign, "nav")
    assert _modes(log, range(95, 103)) == "CCHHHHCC"
    s, r = _sol_at(log, 100), _sol_at(log, 101)
    assert len(s) == 1 and not s[0]["success"] and "s old" in s[0]["message"]
    assert len(r) == 1 and r[0]["success"]
    assert "no /nav/state for t=" in _guidance_log(campaign, "nav")


def test_nav_faults_flight_meco_within_table2(campaign):
    _assert_within_table2(_log(campaign, "nav"))


# ---- guidance SIGKILL at 60 s and restart ------------------------------------------------
def test_guidance_restart_in_flight(campaign):
    log = _log(campaign, "restart")
    out, rows, _ = campaign
    t_kill = rows["guidance_sigkill_restart"]["observed"]["killed_at_t_s"]
    assert 60.0 <= t_kill < 70.0
    assert "restarted in flight" in _guidance_log(campaign, "restart", "guidance_restarted")
    # the restarted process's solutions (its ids count from 1 again). t_kill is the sim time
    # the fly driver's monitor had seen when it sent the signal; under CPU load it sees
    # /vehicle/state late, so the old process may have solved later steps before the signal
    # arrived (measured in a full suite run: signal at 61.1 s by the monitor's clock, the old
    # process's last solve at t0 = 70 s, the restart resumed at 76 s). The bounds below
    # come from the lockstep protocol instead: the simulator waits at the first due time
    # (every 1 s) guidance has not acked, so the old process's last re-solve t_old (every
    # 10 s) is at most 10 s before the time t_res the new process resumes at, whatever the
    # load; and the monitor sees no state the old process has not let through
    after = fl.solutions_after_restart(log)
    before = fl.solutions(log)[:len(fl.solutions(log)) - len(after)]
    assert before and after
    t_res = fl.resumed_at(_guidance_log(campaign, "restart", "guidance_restarted").splitlines())
    t_old = max(s["t0"] for s in before)
    assert t_res is not None and t_old <= t_res + 1e-3      # old solves precede the resume
    assert t_res - t_old <= 10.0 + 1e-3                      # no re-solve cycle lost
    assert t_old >= t_kill - 10.0 - 1e-6                     # the old process lived to the signal
    assert t_res - 1e-3 <= after[0]["t0"] <= t_res + 1.0 + 1e-3   # cold solve at the resume
    assert after[0]["id"] == 1 and after[0]["success"]          # cold solve, converged
    assert all(s["success"] for s in after)
    t, m = fl.commands(log)
    assert set(m[t > after[0]["t0"] + 0.5].tolist()) <= {0, 4}  # CLOSED_LOOP / TERMINAL_HOLD
    _assert_within_table2(log)


# ---- Newton failure forced: the last (launch) solution propagated ---------------------------
def test_newton_failure_propagates_launch_solution(campaign):
    log = _log(campaign, "newton")
    sols = fl.solutions(log)
    assert sols[0]["success"] and len(sols) >= 15
    assert not any(s["success"] for s in sols[1:])
    assert all(s["message"] for s in sols[1:])          # each failure says why
    t, m = fl.commands(log)
    assert set(m[t >= 10.0].tolist()) <= {2, 4}                 # HOLD / TERMINAL_HOLD
    assert set(np.asarray(log.commands["solution_id"]).tolist()) == {1}
    # independent expectation: the offline runner flying the launch solution open loop
    ref = fly(1, closed_loop=False, nodes=12)
    for k in ("R", "V"):
        assert np.array_equal(np.asarray(log.meco[k]), np.asarray(ref.meco[k])), k
    e = fl.terminal_errors_paper_units(log)
    # same order as the paper's open-loop case 1 (Table 1: -1323 ft, -255 ft, 6.8 ft/s)
    assert abs(e["altitude_ft"]) > 10 * abs(TABLE2[1]["altitude_ft"])
    assert math.copysign(1, e["altitude_ft"]) == math.copysign(1, TABLE1[1]["altitude_ft"])


# ---- recorder faults ----------------------------------------------------------------------
def test_recorder_sigkill_bag_recoverable_at_most_1s_lost(campaign):
    obs = campaign[1]["recorder_sigkill"]["observed"]
    assert obs["signal"] == "SIGKILL" and obs["recorder_exit"] == -9
    assert not obs["opened_without_recovery"] and "--recover" in obs["open_error"]
    assert obs["recover_exit"] == 0
    assert 0.0 <= obs["lost_wall_s"] <= 1.0
    assert obs["state_grid_unbroken"]


@pytest.mark.parametrize("fault,sig", [("recorder_sigterm", "SIGTERM"), ("recorder_sigint", "SIGINT")])
def test_recorder_signal_complete_bag(campaign, fault, sig):
    obs = campaign[1][fault]["observed"]
    assert obs["signal"] == sig and obs["recorder_exit"] == 0
    assert obs["opened_without_recovery"] and obs["state_grid_unbroken"]
    assert obs["last_state_t_s"] > 50.0
