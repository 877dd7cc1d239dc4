"""Compile the numba kernels of the guidance core and the vehicle models into their cache
(``python -m ascent_guidance.core.kernels``; ``scripts/setup`` runs it once per change of the
sources), so that no flight, node or test process pays the first-call compilation.

Compiles by use: the launch solve of the vacuum and the atmospheric problem (with winds, so
every kernel the flights call is typed as they call it), a warm re-solve, and the float
paths of the truth model's atmosphere and aerodynamics.
"""
from __future__ import annotations

import sys
import time


def compile_kernels() -> float:
    """Run the calls that compile every kernel; returns the seconds taken."""
    t = time.perf_counter()
    from vehicle_sim.atmosphere import us76, us76_scalar
    from vehicle_sim.aero import default_aero
    from vehicle_sim.vehicle import load_vehicle
    from . import Environment, GuidanceProblem, solve

    us76_scalar(1000.0)
    us76([1000.0, 2000.0])
    aero = default_aero()
    aero.cn_ca_scalar(0.01, 1.5, 1000.0)
    aero.coefficients_scalar(0.01, 1.5, 1000.0)
    veh = load_vehicle()
    R0, V0, m0 = veh.initial_state()
    for atm, wind in ((False, "none"), (True, "ksc")):
        env = Environment(atmosphere=atm, gravity="inverse-square", wind=wind)
        r = solve(GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12))
        if r.success:
            solve(GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12), warm_start=r)
    return time.perf_counter() - t


def main() -> int:
    print(f"kernels compiled (or loaded from the cache) in {compile_kernels():.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
