"""In-flight engine-performance estimation from the sensed specific force (ROS-free).

Guidance (Calise, Melamed & Lee 1998, Sec. II) predicts the trajectory with the engine model of
Eq. 1, T = T_vac - A_e p_a(h). A thrust shortfall at nominal mass flow (an Isp loss, the
paper's cases 4-6: thrust x 0.965) makes the real MECO come earlier than predicted. The
estimator measures the *thrust efficiency*

    k = T_vac,actual / T_vac,nominal       (same mass flow: k scales thrust and Isp alike)

from the accelerometer: along the body axis 1_b the specific force is (Eqs. 1, 3, 45)

    f . 1_b = (k T_vac - A_e p_a(h) - A) / m,   T_vac = T1 + [RL10 on] T2,  A_e = A_e1 + [on] A_e2

(the normal force N 1_n is perpendicular to 1_b), so each sample gives

    k_i = (m f . 1_b + A + A_e p_a(h)) / T_vac

with A from the shared aero model at the navigation state and the commanded body axis
(``vehicle_sim.dynamics.aero_forces``, the wind the guidance assumes) and p_a from the
shared US76 model (``vehicle_sim.atmosphere.us76``). It is valid only while the SSME is at
full throttle, i.e. before the acceleration-limit onset (Eq. 10): samples are taken while
f . 1_b < (1 - accel_margin) a_bar and the model dynamic pressure is below
``max_dynamic_pressure_pa`` (where the unknown wind makes the modelled A least reliable);
a single sample with |k_i - 1| > ``max_deviation`` is discarded as implausible (e.g. a
sample taken with the engines off); the estimate is the running mean of the others. Once
f . 1_b reaches the limit the estimate is frozen (held) for the rest of the flight. It is
*available* after ``min_samples`` samples, and then only if |k - 1| <= ``max_deviation``.

:func:`scaled_vehicle` is the vehicle guidance then solves with: T1, T2, isp1, isp2 times k
(the mass flows T/c unchanged, the pressure term A_e p_a unchanged), i.e. the truth model
of an Isp loss at nominal mass flow (``vehicle_sim.cases``).

The *mass-flow factor* j = mdot_nominal / mdot_actual (an Isp dispersion at nominal thrust:
``vehicle_sim.cases`` ``isp_factor`` divides the mass flows) comes from the navigation mass
over the same full-throttle samples: between two consecutive samples with the same RL10
state the nominal model burns mdot_nom dt, mdot_nom = T1/c1 + [RL10 on] T2/c2, and the
estimate is j = sum(mdot_nom dt) / sum(m_prev - m) (the mass differences telescope, so
noise on the navigation mass enters only at the ends of each run of samples). An Isp 0.3 %
high (one sigma of the campaign) left the MECO lateral velocity 0.26 m/s off without it.
It is *available* once the model mass burnt reaches ``min_mass_burnt_kg`` and |j - 1| <=
``max_deviation``; :func:`scaled_vehicle` then also multiplies isp1, isp2 by j (same
thrust, mass flows divided by j).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .navigation import NavEstimate
from .simtime import ns_to_s


@dataclass(frozen=True)
class EngineEstimate:
    """State of the estimator (what a solve uses and the flight log records)."""

    k: float            # running-mean thrust efficiency (nan before the first sample)
    samples: int        # samples in the mean
    held: bool          # the acceleration limit was reached: k frozen
    available: bool     # enough samples and plausible: guidance may use k
    rejected: int = 0   # implausible single samples discarded (|k_i - 1| > max_deviation)
    mass_flow_factor: float = math.nan   # j = mdot_nominal / mdot_actual (nan: none yet)
    mass_flow_available: bool = False    # enough mass burnt and plausible: guidance may use j


def scaled_vehicle(vehicle, k: float, j: float = 1.0):
    """The vehicle with thrust efficiency k and mass-flow factor j: T1, T2 times k, isp1,
    isp2 times k j (mass flows divided by j; j = 1: the same mass flows)."""
    k, j = float(k), float(j)
    for name, v in (("k", k), ("j", j)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"scaled_vehicle: {name} {v!r} out of range (0, inf)")
    return dataclasses.replace(vehicle, T1=vehicle.T1 * k, T2=vehicle.T2 * k,
                               isp1=vehicle.isp1 * k * j, isp2=vehicle.isp2 * k * j)


class EngineEstimator:
    """Running-mean thrust efficiency k (see the module docstring).

    ``EngineEstimator(vehicle, max_dynamic_pressure_pa, min_samples, accel_margin,
    max_deviation, wind='none')``; :meth:`update` once per navigation estimate with the body
    axis the vehicle held while that sample was taken (the last command).
    """

    def __init__(self, vehicle, max_dynamic_pressure_pa: float = 10000.0, min_samples: int = 20,
                 accel_margin: float = 0.005, max_deviation: float = 0.2,
                 wind: str = "none", min_mass_burnt_kg: float = 2000.0) -> None:
        from vehicle_sim.aero import default_aero
        from vehicle_sim.winds import make_wind

        self.vehicle = vehicle
        self.max_q = float(max_dynamic_pressure_pa)
        self.min_samples = int(min_samples)
        self.accel_margin = float(accel_margin)
        self.max_deviation = float(max_deviation)
        self._aero = default_aero()
        self._wind = make_wind(wind, vehicle=vehicle) if wind != "none" else None
        self._sum = 0.0
        self._n = 0
        self._rejected = 0
        self._held = False
        self._last_t_ns: int | None = None
        self.min_mass_burnt = float(min_mass_burnt_kg)
        self._dm_model = 0.0     # nominal mass burnt over the full-throttle intervals [kg]
        self._dm_nav = 0.0       # navigation mass burnt over the same intervals [kg]
        self._prev: tuple | None = None   # (t [s], m [kg], rl10_on) of the last such sample

    @property
    def estimate(self) -> EngineEstimate:
        k = self._sum / self._n if self._n else math.nan
        ok = (self._n >= self.min_samples and math.isfinite(k)
              and abs(k - 1.0) <= self.max_deviation)
        j = self._dm_model / self._dm_nav if self._dm_nav > 0.0 else math.nan
        j_ok = (self._dm_model >= self.min_mass_burnt and math.isfinite(j)
                and abs(j - 1.0) <= self.max_deviation)
        return EngineEstimate(k, self._n, self._held, ok, self._rejected, j, j_ok)

    def sample(self, nav: NavEstimate, body_axis) -> tuple[float | None, bool]:
        """(k_i or None if this estimate gives none, at_limit) without updating the mean;
        at_limit: f . 1_b has reached (1 - accel_margin) a_bar (throttle no longer full)."""
        from vehicle_sim.atmosphere import us76
        from vehicle_sim.dynamics import aero_forces

        f = getattr(nav, "specific_force", None)
        if not nav.valid or f is None:
            return None, False
        f = np.asarray(f, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            return None, False
        veh = self.vehicle
        b = np.asarray(body_axis, dtype=float)
        fb = float(f @ b)
        if fb >= (1.0 - self.accel_margin) * veh.a_bar:
            return None, True
        af = aero_forces(nav.R, nav.V, b, ns_to_s(nav.source_t_ns), veh, self._aero, self._wind)
        if not af.q <= self.max_q:
            return None, False
        h = float(np.linalg.norm(nav.R)) - veh.r_e
        p = float(us76(h).p)
        on = bool(nav.rl10_on)
        t_vac = veh.T1 + (veh.T2 if on else 0.0)
        a_e = veh.Ae1 + (veh.Ae2 if on else 0.0)
        return (nav.m * fb + af.A + a_e * p) / t_vac, False

    def _mass_flow_sample(self, nav: NavEstimate) -> None:
        """Accumulate the nominal and the navigation mass burnt since the previous
        full-throttle sample (same RL10 state only)."""
        if not (nav.valid and math.isfinite(nav.m)):
            self._prev = None
            return
        t, on = ns_to_s(nav.source_t_ns), bool(nav.rl10_on)
        p = self._prev
        if p is not None and p[2] == on and t > p[0]:
            veh = self.vehicle
            mdot = veh.T1 / veh.c1 + (veh.T2 / veh.c2 if on else 0.0)
            self._dm_model += mdot * (t - p[0])
            self._dm_nav += p[1] - nav.m
        self._prev = (t, float(nav.m), on)

    def update(self, nav: NavEstimate, body_axis) -> EngineEstimate:
        """Add one estimate (ignored once held, or if its stamp is not newer than the last)."""
        if self._held or (self._last_t_ns is not None and nav.t_ns <= self._last_t_ns):
            return self.estimate
        self._last_t_ns = nav.t_ns
        k_i, at_limit = self.sample(nav, body_axis)
        if at_limit:
            self._held = True           # the acceleration limit is reached: freeze k
            return self.estimate
        self._mass_flow_sample(nav)
        if k_i is not None and math.isfinite(k_i):
            if abs(k_i - 1.0) <= self.max_deviation:
                self._sum += k_i
                self._n += 1
            else:
                self._rejected += 1     # implausible single sample (e.g. engines off)
        return self.estimate
