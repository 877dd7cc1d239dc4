"""lockstep.exit_if_teardown_hangs (armed by run_node once a node's own work is done): a
teardown that does not return within the timeout ends the process with the node's exit code
and a warning line; a cancelled timer leaves the process to exit as it would. Run in
subprocesses (the timer ends the process it runs in)."""
import os
import subprocess
import sys
import time

import pytest

PKG = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SCRIPT = r"""
import sys, time
sys.path.insert(0, {pkg!r})
from vehicle_sim.lockstep import exit_if_teardown_hangs
t = exit_if_teardown_hangs("sim", {rc}, 0.3)
if {cancel}:
    t.cancel()
    time.sleep(0.6)
    print("exited normally")
    sys.exit(7)
time.sleep(30)          # a teardown that hangs
"""


def _run(rc, cancel):
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-c", SCRIPT.format(pkg=PKG, rc=rc, cancel=cancel)],
                       capture_output=True, text=True, timeout=20)
    return p, time.monotonic() - t0


@pytest.mark.parametrize("rc", [0, 1, 2])
def test_a_hanging_teardown_exits_with_the_nodes_code(rc):
    p, wall = _run(rc, False)
    assert p.returncode == rc and wall < 10.0
    assert p.stderr.strip() == (f"sim: warning: middleware teardown did not finish within "
                                f"0.3 s; exiting with code {rc}")


def test_a_cancelled_timer_leaves_the_exit_alone():
    p, _ = _run(3, True)
    assert p.returncode == 7 and p.stdout.strip() == "exited normally" and p.stderr == ""
