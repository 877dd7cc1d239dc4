"""Compile the numba kernels of the guidance core and the vehicle models into their cache
(``python -m ascent_guidance.core.kernels [--force]``; ``scripts/setup`` runs it), so that no
flight, node or test process pays the first-call compilation (about 30 s of CPU).

Compiles by use, with the argument types the flights and nodes use: the launch solve of the
vacuum and of the atmospheric problem, calm and with a wind (the guidance default is calm),
each followed by a warm re-solve and the primer / costates of the solution at one and at
several times; the float paths of the truth model's atmosphere, aerodynamics and winds;
the vectorised model calls. The cache is that of :mod:`vehicle_sim.jit` (one
directory per version of the kernel sources); a file ``COMPLETE`` in it marks a finished
warm-up, so a second run only checks it.
"""
from __future__ import annotations

import argparse
import os
import sys
import time


class KernelWarmUpError(RuntimeError):
    """A warm-up solve did not converge (the kernels compiled, but the code is broken)."""


def compile_kernels() -> float:
    """Run the calls that compile every kernel; returns the seconds taken."""
    t = time.perf_counter()
    from vehicle_sim.aero import default_aero
    from vehicle_sim.atmosphere import us76, us76_scalar
    from vehicle_sim.dynamics import aero_forces
    from vehicle_sim.vehicle import load_vehicle
    from . import Environment, GuidanceProblem, solve

    veh = load_vehicle()
    R0, V0, m0 = veh.initial_state()
    us76_scalar(1000.0)
    us76([1000.0, 2000.0])
    aero = default_aero()
    aero.cn_ca_scalar(0.01, 1.5, 1000.0)
    aero.coefficients_scalar(0.01, 1.5, 1000.0)
    aero.coefficients([0.01, 0.02], [1.5, 2.5], [1000.0, 2000.0])
    aero_forces(R0, V0, R0, 0.0, veh)
    from vehicle_sim.winds import make_wind
    for kind in ("ksc", "shear"):          # the truth's float path and the vectorised ones
        w = make_wind(kind, vehicle=veh)
        w.velocity_scalar(*(float(c) for c in R0), 0.0)
        w.speed_scalar(1000.0)
        w.velocity(R0[None, :])
        w.jacobian(R0[None, :])
    for atm, wind in ((False, "none"), (True, "none"), (True, "ksc")):
        env = Environment(atmosphere=atm, gravity="inverse-square", wind=wind)
        p = GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, 12)
        r = solve(p)
        if not r.success or not solve(p, warm_start=r).success:
            raise KernelWarmUpError(f"warm-up solve failed (atmosphere={atm}, wind={wind}): "
                                    f"{r.message}")
        r.body_axis(5.0)                      # the primer of the 1 s steering updates
        r.body_axis([5.0, 6.0])
        r.costates(5.0)
        r.costates([5.0, 6.0])
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ascent_guidance.core.kernels",
                                 description="compile the numba kernels into their cache")
    ap.add_argument("--force", action="store_true", help="run the warm-up even if complete")
    args = ap.parse_args(argv)
    from vehicle_sim.jit import cache_dir
    d = cache_dir()
    if d is None:
        print("kernels: no writable cache directory (set ASCENT_NUMBA_CACHE): every process "
              "compiles its kernels", file=sys.stderr)
        return 0
    marker = os.path.join(d, "COMPLETE")
    if os.path.exists(marker) and not args.force:
        print(f"kernels: compiled ({d})")
        return 0
    try:
        s = compile_kernels()
    except KernelWarmUpError as exc:
        print(f"kernels: error: {exc}", file=sys.stderr)
        return 1
    with open(marker, "w", encoding="utf-8") as fh:
        fh.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {s:.1f} s\n")
    print(f"kernels: compiled in {s:.1f} s ({d})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
