"""The compiled kernels (numba) are the Python source they are compiled from: with
NUMBA_DISABLE_JIT=1 the same functions run as plain Python, and a launch solve gives the
same solution (iteration counts, final speed, cutoff time) to rounding."""
import json
import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import json
from vehicle_sim.vehicle import load_vehicle
from ascent_guidance.core import Environment, GuidanceProblem, solve
veh = load_vehicle()
R0, V0, m0 = veh.initial_state()
out = {}
for atm in (False, True):
    env = Environment(atmosphere=atm, gravity="inverse-square", wind="none")
    r = solve(GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12 if atm else 8))
    out[str(atm)] = [r.success, r.outer_iterations, r.newton_iterations, r.final_speed, r.t_co]
print(json.dumps(out))
"""


def _run(disable: bool) -> dict:
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable:
        env["NUMBA_DISABLE_JIT"] = "1"
    p = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_plain_python_kernels_give_the_compiled_solution():
    jit, py = _run(False), _run(True)
    for key in ("False", "True"):
        a, b = jit[key], py[key]
        assert a[0] and b[0]
        assert a[1:3] == b[1:3]                           # the same iterations
        assert b[3] == pytest.approx(a[3], rel=1e-12)      # final speed [m/s]
        assert b[4] == pytest.approx(a[4], rel=1e-12)      # t_co [s]
