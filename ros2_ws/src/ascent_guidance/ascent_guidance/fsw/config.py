"""Validated configuration dataclasses of the flight software (navigation, guidance, loop).

Each dataclass checks every field in ``__post_init__`` and raises :class:`FswConfigError`
with one line ``<Class>.<field>: <value> out of range [lo, hi]`` (or the allowed values).
The ROS nodes build these from their parameters, so a bad YAML value is refused with the
same one line. Times are given in seconds and also exposed as integer nanoseconds
(``*_ns``) for the scheduler, which works on the integer sim-time grid.
"""
from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Any

from functools import partial

from vehicle_sim import validate as _v

from .errors import FswConfigError
from .simtime import s_to_ns


_num = partial(_v.number, FswConfigError)
_vec3 = partial(_v.vec3, FswConfigError)
_choice = partial(_v.choice, FswConfigError)
_flag = partial(_v.flag, FswConfigError)


def _multiple(obj: Any, name: str, base_ns: int, base_name: str) -> None:
    v_ns = s_to_ns(getattr(obj, name))
    if v_ns % base_ns:
        raise FswConfigError(f"{type(obj).__name__}.{name}: {getattr(obj, name)!r} s must be a "
                             f"whole multiple of {base_name} ({base_ns / 1e9:g} s)")


NAV_FILTERS = ("none", "kalman")


@dataclass(frozen=True)
class NavConfig:
    """Navigation error model: perfect by default.

    Estimate = truth(t - latency) + bias + sigma * N(0, 1), the normal draws taken from a
    seeded ``numpy.random.Generator`` in a fixed order (3 position, 3 velocity, 1 mass) for
    every estimate, whatever the sigmas, so a run is reproducible bit for bit. The sensed
    specific force (accelerometer, m/s^2) has its own bias and white noise, drawn (3 per
    estimate) from a second generator seeded with (seed, 1), so enabling it leaves the
    position / velocity / mass draws unchanged.

    rate_hz: estimates per second of sim time; an estimate is made for a truth sample whose
    stamp is a whole multiple of 1/rate_hz (so the period must be a multiple of the sync
    period, and the guidance command period a multiple of it; :meth:`LoopConfig.check_nav`);
    0 = one estimate per truth sample (the sync rate, 10 Hz by default). Noise is drawn only
    for the estimates made; the latency buffer sees every sample.

    filter: 'none' (default) = the estimate is the noisy sample above, bit for bit as before;
    'kalman' = that noisy sample (same draws, same order) is a position / velocity *fix*
    z = (R, V) with noise position_sigma_m / velocity_sigma_m_s, blended with the sensed
    specific force (the noisy accelerometer above) by a linear Kalman filter
    (:class:`~.navigation.NavFilter`): the state is propagated from estimate to estimate with
    the specific force plus the truth model's gravity (``vehicle_sim.gravity``), then updated
    with the fix. The filter runs on the delayed samples (latency as above); the estimate's
    position_sigma / velocity_sigma are its 1-sigma.
    filter_process_accel_sigma_m_s2: unmodelled acceleration, 1-sigma per axis [m/s^2], white,
    held over each propagation step (Bar-Shalom's discrete white-noise acceleration model);
    the filter adds specific_force_sigma_m_s2 to it in quadrature (the accelerometer noise it
    integrates). 0 = trust the propagation fully (pure batch averaging of the fixes).
    Default 0.001 (with the sensed attitude, filter_attitude_step_threshold_rad > 0): the
    propagation's own error over a dispersed flight is 0.1-0.6 m / 1-5 mm/s after 180 s
    (campaign seed 0, 23 runs), so little process noise is needed; closed loop, campaign
    seed 0 runs 0-199, MECO altitude error 1-sigma 1.24 / 1.14 / 1.04 / 1.01 ft with
    0.01 / 0.003 / 0.001 / 0. Without the attitude (turns inferred from f) 0.001 trusted the
    propagation too much in some flights (a turn just after an engine event missed, a turn
    at the RL10 cutoff: 0.02-0.04 m/s) and 0.01 was needed: with the attitude off (0 below),
    set 0.01.
    filter_initial_position_sigma_m / filter_initial_velocity_sigma_m_s: 1-sigma per axis of
    the initial state, which is the first valid fix [m, m/s]; 0 (default) = the fix's own
    sigma (position_sigma_m / velocity_sigma_m_s), otherwise at least that sigma.
    filter_force_step_threshold_m_s2: a specific force step above its trend larger than this
    is an engine event inside the interval (magnitude jump) or, without the sensed attitude,
    an attitude step at the sample (turn) [m/s^2] (:class:`~.navigation.NavFilter`);
    0 = plain trapezoid. Keep it
    well above the accelerometer noise (~ 5 sqrt(18) specific_force_sigma_m_s2).
    filter_attitude_step_threshold_rad: the sensed body axis (the truth sample's 1_b, an INS's
    attitude) changing by more than this between two samples is an attitude step at the
    first of them [rad]; the filter then knows its turns instead of inferring them from the
    specific force (a turn right after an engine event is no longer missed). 0 = attitude
    not used (turns inferred from f as before; then raise filter_process_accel_sigma_m_s2
    to 0.01). Keep it above the attitude noise (noise above it reads as a turn at every
    sample: still flown, by rotating the force with the body).
    """

    position_sigma_m: float = 0.0
    velocity_sigma_m_s: float = 0.0
    mass_sigma_kg: float = 0.0
    position_bias_m: tuple = (0.0, 0.0, 0.0)
    velocity_bias_m_s: tuple = (0.0, 0.0, 0.0)
    mass_bias_kg: float = 0.0
    latency_s: float = 0.0
    seed: int = 0
    specific_force_sigma_m_s2: float = 0.0
    specific_force_bias_m_s2: tuple = (0.0, 0.0, 0.0)
    rate_hz: float = 0.0
    filter: str = "none"
    filter_process_accel_sigma_m_s2: float = 0.001
    filter_initial_position_sigma_m: float = 0.0
    filter_initial_velocity_sigma_m_s: float = 0.0
    filter_force_step_threshold_m_s2: float = 0.02
    filter_attitude_step_threshold_rad: float = 1e-6

    def __post_init__(self) -> None:
        _num(self, "rate_hz", 0.0, 1000.0)
        if self.rate_hz:
            p_ns = 1e9 / self.rate_hz
            if abs(p_ns - round(p_ns)) > 1e-3 or round(p_ns) % 1_000_000:
                raise FswConfigError(f"NavConfig.rate_hz: {self.rate_hz!r} Hz: the period "
                                     "1/rate must be a whole number of milliseconds (0 = every "
                                     "truth sample)")
        _num(self, "position_sigma_m", 0.0, 1e5)
        _num(self, "velocity_sigma_m_s", 0.0, 1e3)
        _num(self, "mass_sigma_kg", 0.0, 1e5)
        _vec3(self, "position_bias_m", 1e5)
        _vec3(self, "velocity_bias_m_s", 1e3)
        _num(self, "mass_bias_kg", -1e5, 1e5)
        _num(self, "latency_s", 0.0, 10.0)
        _num(self, "seed", 0, 2**63 - 1, integer=True)
        _num(self, "specific_force_sigma_m_s2", 0.0, 100.0)
        _vec3(self, "specific_force_bias_m_s2", 100.0)
        _choice(self, "filter", NAV_FILTERS)
        _num(self, "filter_process_accel_sigma_m_s2", 0.0, 100.0)
        _num(self, "filter_initial_position_sigma_m", 0.0, 1e5)
        _num(self, "filter_initial_velocity_sigma_m_s", 0.0, 1e3)
        _num(self, "filter_force_step_threshold_m_s2", 0.0, 100.0)
        _num(self, "filter_attitude_step_threshold_rad", 0.0, 0.1)
        thr, sf = self.filter_force_step_threshold_m_s2, self.specific_force_sigma_m_s2
        if self.filter == "kalman" and 0.0 < thr < 5.0 * math.sqrt(18.0) * sf:
            raise FswConfigError(
                f"NavConfig.filter_force_step_threshold_m_s2: {thr!r} must be 0 (off) or >= "
                f"5 sqrt(18) specific_force_sigma_m_s2 = {5.0 * math.sqrt(18.0) * sf:.6g} "
                "(below it accelerometer noise reads as steps)")
        for name, fix in (("filter_initial_position_sigma_m", "position_sigma_m"),
                          ("filter_initial_velocity_sigma_m_s", "velocity_sigma_m_s")):
            v = getattr(self, name)
            if 0.0 < v < getattr(self, fix):
                raise FswConfigError(f"NavConfig.{name}: {v!r} must be 0 (the fix sigma) or "
                                     f">= {fix} ({getattr(self, fix)!r})")

    @property
    def latency_ns(self) -> int:
        return s_to_ns(self.latency_s)

    @property
    def period_ns(self) -> int:
        """Estimate period [ns]; 0 = every truth sample."""
        return int(round(1e9 / self.rate_hz)) if self.rate_hz else 0

    @property
    def initial_sigmas(self) -> tuple[float, float]:
        """The filter's initial (position [m], velocity [m/s]) 1-sigma per axis."""
        return (self.filter_initial_position_sigma_m or self.position_sigma_m,
                self.filter_initial_velocity_sigma_m_s or self.velocity_sigma_m_s)

    @property
    def perfect(self) -> bool:
        return (self.position_sigma_m == 0.0 and self.velocity_sigma_m_s == 0.0
                and self.mass_sigma_kg == 0.0 and self.mass_bias_kg == 0.0
                and not any(self.position_bias_m) and not any(self.velocity_bias_m_s)
                and self.latency_s == 0.0 and self.specific_force_sigma_m_s2 == 0.0
                and not any(self.specific_force_bias_m_s2))


GRAVITY_MODELS = ("linear", "inverse-square")
WIND_MODELS = ("none", "ksc", "shear")
COMMAND_SAMPLES = ("midpoint", "start")


@dataclass(frozen=True)
class GuidanceConfig:
    """The closed loop of the paper, Sec. IV (Tables 1 and 2).

    closed_loop: re-solve every ``resolve_period_s`` from the latest nav estimate, warm
    started (Table 2); False = fly the launch solution with no re-solves (Table 1).
    command_period_s: attitude command update by propagating the primer (1.0 s in the paper).
    terminal_time_to_go_s: no re-solve once the current solution's t_f - t is below this.
    command_sample: where in its hold interval [t, t + command_period_s) the command samples
    the primer: 'start' = body_axis(t) literally; 'midpoint' (default) = body_axis(t + period/2),
    which compensates the zero-order hold to first order (the paper does not say which; with
    'start' the 1 s hold leaves a lateral MECO error of about 8.6 ft in case 1, see the report).
    nodes: collocation nodes of every solve (the paper: 10-12 give a high accuracy).
    atmosphere / gravity / wind: the guidance's Environment (what guidance *assumes*; the
    truth simulator has its own case); the launch solution uses the same environment.
    resolve_max_newton_iterations: Newton iteration cap of the in-flight re-solves (t0 > 0;
    the launch solution keeps the core's default); -1 = the core's default; 0 forces every
    re-solve to fail (fault campaign: the last solution is propagated, Sec. IV.B).
    nav_max_age_s: a navigation estimate older than this (vs the sim clock) is not used; the
    other plausibility limits are :class:`~.nav_gate.NavGateConfig`'s defaults.
    engine_estimation: estimate the thrust efficiency k in flight from the sensed specific
    force (:mod:`.engine_estimator`) and solve every re-solve after the estimate is available
    with the vehicle scaled to it (T1, T2, isp1, isp2 times k: same mass flow, lower thrust);
    False = always the nominal engines (the behaviour before the estimator).
    engine_max_dynamic_pressure_pa: samples with a larger model dynamic pressure are skipped;
    engine_min_samples: samples before k is used; engine_accel_margin: samples only while
    f . 1_b < (1 - margin) a_bar (full throttle), k is frozen once it is reached;
    engine_max_deviation: k is used only if |k - 1| <= this (and single samples farther
    from 1 are discarded); engine_min_deviation: k is used only if |k - 1| >= this, below it
    the nominal engines are kept (a dead band above the estimate's own bias: the unmodelled
    wind in the aerodynamic axial force A biases k by about 1.6e-4 in the KSC-wind case 2).
    engine_min_mass_burnt_kg: the mass-flow factor j (navigation mass vs the nominal mass flow,
    :mod:`.engine_estimator`) is used once the nominal model has burnt this much over the
    full-throttle samples; engine_min_mass_flow_deviation: its dead band (j is noise-free
    when the navigation mass is, so the band is small).
    aero_estimation: estimate the normal-force scale s_N = N_actual / N_model in flight from
    the sensed specific force (:mod:`.aero_estimator`; C_N and density errors) and solve with
    C_N times s_N once it is available; False = always the nominal aero model.
    aero_min_dynamic_pressure_pa / aero_min_normal_force_n / aero_min_altitude_m: samples only
    where the model's q and N and the altitude reach these (below about 20 km the unmodelled
    wind dominates the normal force, up to 30 km it still biases it by about 2 %); aero_memory_s: time constant of the exponential forgetting [s] (1e6:
    in effect plain least squares over every sample); aero_min_samples: samples before s_N is used;
    aero_max_deviation: s_N used only if |s_N - 1| <= this (single samples farther from 1
    discarded); aero_min_deviation: dead band, s_N used only if |s_N - 1| >= this.
    retry_failed_solve: a failed solve is retried once, cold, with nodes + 1 (the
    scheduler's docstring); False = a failure holds the last solution at once.
    """

    closed_loop: bool = True
    nodes: int = 12
    command_period_s: float = 1.0
    resolve_period_s: float = 10.0
    terminal_time_to_go_s: float = 8.0
    atmosphere: bool = True
    gravity: str = "inverse-square"
    wind: str = "none"
    command_sample: str = "midpoint"
    nav_max_age_s: float = 1.0
    resolve_max_newton_iterations: int = -1
    engine_estimation: bool = True
    engine_max_dynamic_pressure_pa: float = 10000.0
    engine_min_samples: int = 20
    engine_accel_margin: float = 0.005
    engine_max_deviation: float = 0.2
    engine_min_deviation: float = 0.002
    engine_min_mass_burnt_kg: float = 2000.0
    engine_min_mass_flow_deviation: float = 1e-4
    aero_estimation: bool = True
    aero_min_dynamic_pressure_pa: float = 1000.0
    aero_min_normal_force_n: float = 20000.0
    aero_memory_s: float = 30.0
    aero_min_samples: int = 20
    aero_min_altitude_m: float = 30000.0
    aero_max_deviation: float = 0.5
    aero_min_deviation: float = 0.002
    retry_failed_solve: bool = True

    def __post_init__(self) -> None:
        _flag(self, "closed_loop")
        _num(self, "nodes", 4, 200, integer=True)
        _num(self, "command_period_s", 0.001, 60.0)
        _num(self, "resolve_period_s", 0.001, 1000.0)
        _multiple(self, "command_period_s", 1_000_000, "1 ms")
        _multiple(self, "resolve_period_s", s_to_ns(self.command_period_s), "command_period_s")
        _num(self, "terminal_time_to_go_s", 0.0, 1000.0)
        _flag(self, "atmosphere")
        _choice(self, "gravity", GRAVITY_MODELS)
        _choice(self, "wind", WIND_MODELS)
        _choice(self, "command_sample", COMMAND_SAMPLES)
        _num(self, "nav_max_age_s", 0.001, 1000.0)
        _num(self, "resolve_max_newton_iterations", -1, 1000, integer=True)
        _flag(self, "engine_estimation")
        _num(self, "engine_max_dynamic_pressure_pa", 0.0, 1e6)
        _num(self, "engine_min_samples", 1, 10**6, integer=True)
        _num(self, "engine_accel_margin", 0.0, 0.5)
        _num(self, "engine_max_deviation", 0.0, 0.5)
        _num(self, "engine_min_deviation", 0.0, 0.5)
        _num(self, "engine_min_mass_burnt_kg", 0.0, 1e7)
        _num(self, "engine_min_mass_flow_deviation", 0.0, 0.5)
        _flag(self, "aero_estimation")
        _flag(self, "retry_failed_solve")
        _num(self, "aero_min_dynamic_pressure_pa", 0.0, 1e6)
        _num(self, "aero_min_normal_force_n", 1.0, 1e9)
        _num(self, "aero_memory_s", 0.1, 1e6)
        _num(self, "aero_min_samples", 1, 10**6, integer=True)
        _num(self, "aero_min_altitude_m", 0.0, 1e6)
        _num(self, "aero_max_deviation", 0.0, 0.9)
        _num(self, "aero_min_deviation", 0.0, 0.9)

    @property
    def command_period_ns(self) -> int:
        return s_to_ns(self.command_period_s)

    @property
    def resolve_period_ns(self) -> int:
        return s_to_ns(self.resolve_period_s)


@dataclass(frozen=True)
class LoopConfig:
    """The sync grid shared by runner and SIL: truth sample -> nav -> guidance -> advance.

    sync_period_s: nav / state period (0.1 s); the guidance periods must be multiples of it.
    sim_dt_s: the simulator's fixed RK4 step. max_time_s: give up if no MECO before this.
    """

    sync_period_s: float = 0.1
    sim_dt_s: float = 0.02
    max_time_s: float = 600.0

    def __post_init__(self) -> None:
        _num(self, "sync_period_s", 0.001, 10.0)
        _multiple(self, "sync_period_s", 1_000_000, "1 ms")
        _num(self, "sim_dt_s", 1e-4, 1.0)
        _num(self, "max_time_s", 1.0, 1e5)

    @property
    def sync_period_ns(self) -> int:
        return s_to_ns(self.sync_period_s)

    def check_nav(self, n: NavConfig, g: GuidanceConfig) -> None:
        """The nav period must fall on the sync grid and divide the command period."""
        if not n.period_ns:
            return
        if n.period_ns % self.sync_period_ns:
            raise FswConfigError(f"NavConfig.rate_hz: {n.rate_hz!r} Hz: the period must be a "
                                 f"whole multiple of LoopConfig.sync_period_s "
                                 f"({self.sync_period_s:g} s)")
        if s_to_ns(g.command_period_s) % n.period_ns:
            raise FswConfigError(f"NavConfig.rate_hz: {n.rate_hz!r} Hz: the period must divide "
                                 f"GuidanceConfig.command_period_s ({g.command_period_s:g} s)")

    def check_guidance(self, g: GuidanceConfig) -> None:
        """The guidance periods must fall on the sync grid (one line otherwise)."""
        for f in ("command_period_s", "resolve_period_s"):
            if s_to_ns(getattr(g, f)) % self.sync_period_ns:
                raise FswConfigError(f"GuidanceConfig.{f}: {getattr(g, f)!r} s must be a whole "
                                     f"multiple of LoopConfig.sync_period_s ({self.sync_period_s:g} s)")


def from_mapping(cls, values: dict, source: str = "parameters"):
    """Build a config dataclass from a mapping, refusing unknown keys with one line."""
    return _v.from_mapping(FswConfigError, cls, values, source)


# The vehicle_sim node's parameters live in vehicle_sim (no import of ascent_guidance there).
from vehicle_sim.node_config import SimNodeConfig  # noqa: E402,F401
