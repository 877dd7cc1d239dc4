"""The compiled kernels (numba) are the Python source they are compiled from: with
NUMBA_DISABLE_JIT=1 the same functions run as plain Python, and the launch solves (vacuum,
atmosphere calm and with a wind, cold and warm) give the same solutions (iteration counts,
final speeds, cutoff time, steering) to rounding. The kernel cache is keyed by the sources."""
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
for atm, wind in ((False, "none"), (True, "none"), (True, "ksc")):
    env = Environment(atmosphere=atm, gravity="inverse-square", wind=wind)
    p = GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12 if atm else 8)
    r = solve(p)
    w = solve(p, warm_start=r)
    out[f"{atm}-{wind}"] = [r.success and w.success, r.outer_iterations, r.newton_iterations,
                            w.outer_iterations, r.final_speed, r.t_co, w.final_speed,
                            [float(x) for x in r.body_axis(20.0)]]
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
    assert jit.keys() == py.keys() and len(jit) == 3
    for key in jit:
        a, b = jit[key], py[key]
        assert a[0] and b[0]
        assert a[1:4] == b[1:4]                           # the same iterations, cold and warm
        assert b[4:7] == pytest.approx(a[4:7], rel=1e-12)  # final speeds [m/s], t_co [s]
        # body axis at 20 s: rounding moves the converged iterate within the outer
        # tolerances (tol_coll 1e-7 relative); measured 2e-12
        assert b[7] == pytest.approx(a[7], abs=1e-9)


def test_cache_key_follows_every_kernel_source(tmp_path, monkeypatch):
    """A kernel inlines kernels of other files (numba checks only its own file): the cache
    directory is keyed by all kernel sources, so an edit to any of them compiles afresh."""
    from vehicle_sim import jit
    srcs = jit._kernel_sources()
    names = {os.path.basename(f) for f in srcs}
    assert {"aero.py", "atmosphere.py", "dynamics.py", "vacuum.py", "terminal.py",
            "variational.py", "slopes.py"} <= names
    files = []
    for i in range(3):
        f = tmp_path / f"m{i}.py"
        f.write_text(f"x = {i}\n")
        files.append(str(f))
    monkeypatch.setattr(jit, "_kernel_sources", lambda: files)
    k0 = jit.source_key()
    (tmp_path / "m1.py").write_text("x = 10\n")
    assert jit.source_key() != k0
    (tmp_path / "m1.py").write_text("x = 1\n")
    assert jit.source_key() == k0
