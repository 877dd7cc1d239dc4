"""SIL flights (scripts/fly: three node processes, lockstep sim time) vs the offline runner.

Lockstep makes the SIL flight the same sequence of floating-point operations as
runner.fly, so the MECO state must agree bit for bit (the brief asks 1e-6 relative at
least), and two SIL runs must be identical whatever the machine load.
"""
import os
import subprocess

import numpy as np
import pytest

from ascent_guidance.fsw import FlightLog
from ascent_guidance.runner import fly

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FLY = os.path.join(REPO, "scripts", "fly")

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _sil(ros_env, out, *extra, case=1):
    p = subprocess.run([FLY, "--case", str(case), "--out", str(out), "-q", "--timeout", "120",
                        *extra],
                       env=ros_env.env, capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    return FlightLog.load(str(out))


@pytest.fixture(scope="module")
def offline():
    return fly(1)


def _assert_same_flight(a, b):
    for k in ("R", "V", "m"):
        assert np.array_equal(np.asarray(a.meco[k]), np.asarray(b.meco[k])), k
    assert abs(a.meco["t"] - b.meco["t"]) < 1e-9        # stamps carry whole ns
    n = len(b.truth["t"]) - 1                             # sync rows (MECO row excluded)
    assert len(a.truth["t"]) == n + 1
    assert np.array_equal(a.truth["t"][:n], b.truth["t"][:n])
    assert np.array_equal(a.truth["R"], b.truth["R"])
    assert np.array_equal(a.nav["R"], b.nav["R"])
    assert np.array_equal(a.commands["body_axis"], b.commands["body_axis"])
    assert np.array_equal(a.commands["mode"], b.commands["mode"])
    assert np.array_equal(a.solutions["t_f"], b.solutions["t_f"])


def test_sil_flight_equals_offline_and_records_the_bag(ros_env, tmp_path, offline):
    sil = _sil(ros_env, tmp_path / "run")
    assert sil.meta["mode"] == "sil"
    _assert_same_flight(sil, offline)
    # the bag holds the six topics, every state sample of the flight among them
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / "run" / "bag"]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
    for t in ("/clock", "/vehicle/state", "/vehicle/events", "/nav/state",
              "/guidance/attitude_command", "/guidance/solution"):
        assert counts.get(t, 0) > 0, (t, counts)
    assert counts["/vehicle/state"] >= len(sil.truth["t"]) - 1
    assert counts["/guidance/solution"] == len(sil.solution_messages)


def test_two_sil_runs_are_identical(ros_env, tmp_path, offline):
    a = _sil(ros_env, tmp_path / "a", "--no-bag")
    _assert_same_flight(a, offline)           # and hence identical to the other SIL run


def test_sil_case4_engine_estimation_equals_offline(ros_env, tmp_path):
    """Case 4 (thrust x 0.965): the accelerometer truth crosses /vehicle/state and /nav/state,
    the guidance node estimates k and solves with the scaled engines, bit for bit as offline."""
    off = fly(4)
    assert off.meta["engine_estimate"]["available"]
    assert abs(off.meta["engine_estimate"]["k"] - 0.965) < 1e-3
    sil = _sil(ros_env, tmp_path / "c4", "--no-bag", case=4)
    _assert_same_flight(sil, off)
    assert np.array_equal(sil.nav["R"], off.nav["R"])


def test_fly_timeout_stops_everything_and_says_so_in_one_line(ros_env, tmp_path):
    p = subprocess.run([FLY, "--case", "1", "--out", str(tmp_path / "t"), "-q", "--no-bag",
                        "--timeout", "2"], env=ros_env.env, capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 1
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert lines == ["fly: error: no MECO within 2 s of wall time"]
    # the nodes were stopped with SIGTERM and shut down cleanly: guidance's close() ran
    assert (tmp_path / "t" / "logs" / "guidance_solutions.npz").exists() or \
        "guidance ready" not in (tmp_path / "t" / "logs" / "guidance.log").read_text()


def test_sil_navigation_filter_equals_offline(ros_env, tmp_path):
    """The campaign's navigation (10 m / 0.1 m/s fixes, Kalman filter with the accelerometer
    and the sensed attitude) run by the navigation node on /vehicle/state (specific force and
    body axis crossing the wire) gives the offline runner's flight bit for bit."""
    from types import SimpleNamespace

    from ascent_guidance.fly import fly_sil
    from ascent_guidance.fsw import NavConfig
    nav = dict(position_sigma_m=10.0, velocity_sigma_m_s=0.1, seed=7, filter="kalman")
    off = fly(1, nav=NavConfig(**nav))
    hooks = SimpleNamespace(overrides={"navigation": nav})
    sil, _ = fly_sil(1, True, 12, str(tmp_path / "nav"), False, 120.0, progress=lambda s: None,
                     hooks=hooks)
    _assert_same_flight(sil, off)
    assert np.array_equal(sil.nav["V"], off.nav["V"])
    assert not np.array_equal(off.nav["R"], off.truth["R"][:len(off.nav["R"])])   # noisy
