"""In-flight normal-force estimation from the sensed specific force (ROS-free).

The X-33 ascent of the paper stays in the atmosphere up to MECO (about 55 km, dynamic
pressure 4-6 kPa and angle of attack 7-11 deg over the last 40 s), so guidance's aero model
(Eq. 46, US76 density in q of Eq. 44) shapes every prediction, to the end. A normal-force
error is the one that matters: C_N 20 % high moved the case-1 MECO by +23.5 m lateral
position and +4.8 m/s lateral velocity (12 nodes; 18/18 re-solves converged, each one
predicting no error), against +0.07 m / -0.003 m/s when guidance solves with the true C_N.
C_N and the density enter N = q S C_N only through their product, so one factor is estimated:

    s_N = N_actual / N_model,   N_model = q S C_N(alpha, M, h) of the nominal model

from the accelerometer. The thrust and the axial force act along the body axis 1_b (the
commanded attitude the vehicle held), so the component of the sensed specific force f along
the model's normal direction 1_n (perpendicular to 1_b, Eq. 45) is N/m alone:

    y_i = m f . 1_n ,   x_i = N_model (navigation state, commanded axis, the wind guidance
                                       assumes: ``vehicle_sim.dynamics.aero_forces``)

and s_N is the least-squares slope of y on x, with exponential forgetting of time constant
``memory_s`` (the newest samples count most: they are the regime guidance predicts next, and
an unmodelled wind, largest low in the flight, drops out):

    S_xy <- w S_xy + x y,  S_xx <- w S_xx + x^2,  w = exp(-dt / memory_s),  s_N = S_xy / S_xx

Samples are taken above ``min_altitude_m`` (below it the unmodelled wind dominates: with
1.5 x the KSC mean profile from the north, y/x swings between -4.9 and +2.9 below 20 km and
reads 1.12-1.16 for a true 1.14 above 22 km; the paper's KSC-wind cases 2 and 5 read
s_N = 1.02 at 25-30 km, where alpha is still small, which moved their MECO lateral position
by 1.4 and 1.0 ft: hence 30 km), while the model's N is at least
``min_normal_force_n`` and q at least ``min_dynamic_pressure_pa``; a sample whose ratio y/x is further than ``max_deviation`` from
1 is discarded as implausible. The estimate is *available* after ``min_samples`` samples and
only if |s_N - 1| <= ``max_deviation``; guidance then solves with C_N times s_N
(``core.Environment.cn_scale``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicle_sim.validate import number

from .errors import FswConfigError
from .navigation import NavEstimate
from .simtime import ns_to_s


@dataclass(frozen=True)
class AeroEstimate:
    """State of the estimator (what a solve uses and the flight log records)."""

    s_n: float          # normal-force scale N_actual / N_model (nan before the first sample)
    samples: int        # samples taken
    available: bool     # enough samples and plausible: guidance may use s_n
    rejected: int = 0   # implausible single samples discarded


class AeroEstimator:
    """Exponentially weighted least-squares normal-force scale (see the module docstring).

    :meth:`update` once per navigation estimate with the body axis the vehicle held while
    that sample was taken (the last command).
    """

    def __init__(self, vehicle, min_dynamic_pressure_pa: float = 1000.0,
                 min_normal_force_n: float = 20000.0, memory_s: float = 30.0,
                 min_samples: int = 20, max_deviation: float = 0.5,
                 min_altitude_m: float = 30000.0, wind: str = "none") -> None:
        from vehicle_sim.aero import default_aero
        from vehicle_sim.winds import make_wind

        self.vehicle = vehicle
        self.min_dynamic_pressure_pa = min_dynamic_pressure_pa
        self.min_normal_force_n = min_normal_force_n
        self.memory_s = memory_s
        self.min_samples = min_samples
        self.max_deviation = max_deviation
        self.min_altitude_m = min_altitude_m
        for name, lo, hi, integer in (("min_dynamic_pressure_pa", 0.0, 1e6, False),
                                      ("min_normal_force_n", 1.0, 1e9, False),
                                      ("memory_s", 0.1, 1e6, False),
                                      ("min_samples", 1, 10**6, True),
                                      ("max_deviation", 0.0, 0.9, False),
                                      ("min_altitude_m", 0.0, 1e6, False)):
            number(FswConfigError, self, name, lo, hi, integer=integer)
        self._aero = default_aero()
        self._wind = make_wind(wind, vehicle=vehicle) if wind != "none" else None
        self._sxy = 0.0
        self._sxx = 0.0
        self._n = 0
        self._rejected = 0
        self._t_last_sample: float | None = None   # time of the last sample taken [s]
        self._last_t_ns: int | None = None

    @property
    def estimate(self) -> AeroEstimate:
        s = self._sxy / self._sxx if self._sxx > 0.0 else math.nan
        ok = (self._n >= self.min_samples and math.isfinite(s)
              and abs(s - 1.0) <= self.max_deviation)
        return AeroEstimate(s, self._n, ok, self._rejected)

    def sample(self, nav: NavEstimate, body_axis) -> tuple[float, float] | None:
        """(x, y) = (N_model, m f . 1_n) [N] of one estimate, or None if it gives none."""
        from vehicle_sim.dynamics import aero_forces

        f = getattr(nav, "specific_force", None)
        if not nav.valid or f is None:
            return None
        f = np.asarray(f, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            return None
        if float(np.linalg.norm(nav.R)) - self.vehicle.r_e < self.min_altitude_m:
            return None
        b = np.asarray(body_axis, dtype=float)
        af = aero_forces(nav.R, nav.V, b, ns_to_s(nav.source_t_ns), self.vehicle, self._aero,
                         self._wind)
        if not (af.q >= self.min_dynamic_pressure_pa and af.N >= self.min_normal_force_n):
            return None
        return af.N, nav.m * float(f @ af.one_n)

    def update(self, nav: NavEstimate, body_axis) -> AeroEstimate:
        """Add one estimate (ignored if its stamp is not newer than the last)."""
        if self._last_t_ns is not None and nav.t_ns <= self._last_t_ns:
            return self.estimate
        self._last_t_ns = nav.t_ns
        xy = self.sample(nav, body_axis)
        if xy is None:
            return self.estimate
        x, y = xy
        if not (math.isfinite(y) and abs(y / x - 1.0) <= self.max_deviation):
            self._rejected += 1
            return self.estimate
        t = ns_to_s(nav.source_t_ns)
        if self._t_last_sample is not None and math.isfinite(self.memory_s):
            w = math.exp(-(t - self._t_last_sample) / self.memory_s)
            self._sxy *= w
            self._sxx *= w
        self._t_last_sample = t
        self._sxy += x * y
        self._sxx += x * x
        self._n += 1
        return self.estimate
