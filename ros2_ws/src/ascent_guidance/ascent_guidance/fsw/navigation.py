"""Navigation model: truth samples -> navigation estimates (the ``navigation`` node's logic).

Perfect by default. Optional error model (:class:`~.config.NavConfig`): latency (the estimate
at t is built from the newest truth sample with stamp <= t - latency, kept in a buffer),
constant bias, and white noise drawn from a seeded ``numpy.random.Generator`` in a fixed
order (3 position, 3 velocity, 1 mass) once per estimate, so a flight is reproducible bit
for bit. SI units, launch inertial frame.

Optional navigation filter (``NavConfig.filter = 'kalman'``, :class:`NavFilter`): the noisy
sample becomes a position / velocity fix blended with the sensed specific force.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from vehicle_sim import gravity as _gravity

from .attitude import rotate_shortest_arc
from .config import NavConfig
from .errors import FswConfigError


@dataclass(frozen=True)
class TruthSample:
    """One truth state sample (what ``/vehicle/state`` carries that navigation uses)."""

    t_ns: int            # sim time of the sample [ns]
    R: np.ndarray        # position, launch inertial frame [m]
    V: np.ndarray        # inertial velocity [m/s]
    m: float             # mass [kg]
    rl10_on: bool        # RL10 burning
    specific_force: np.ndarray | None = None  # sensed (T + aero)/m [m/s^2]; None: no sensor
    body_axis: np.ndarray | None = None       # sensed body x axis 1_b (INS attitude) [-]; None: none

    def __post_init__(self) -> None:
        if isinstance(self.t_ns, bool) or not isinstance(self.t_ns, (int, np.integer)) or self.t_ns < 0:
            raise FswConfigError(f"TruthSample.t_ns: {self.t_ns!r} must be an integer >= 0 [ns]")
        for name in ("R", "V"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,):
                raise FswConfigError(f"TruthSample.{name}: expected shape (3,), got {v.shape}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "t_ns", int(self.t_ns))
        object.__setattr__(self, "m", float(self.m))
        object.__setattr__(self, "rl10_on", bool(self.rl10_on))
        f = np.full(3, np.nan) if self.specific_force is None else \
            np.asarray(self.specific_force, dtype=float)
        if f.shape != (3,):
            raise FswConfigError(f"TruthSample.specific_force: expected shape (3,), got {f.shape}")
        object.__setattr__(self, "specific_force", f)
        b = np.full(3, np.nan) if self.body_axis is None else np.asarray(self.body_axis, dtype=float)
        if b.shape != (3,):
            raise FswConfigError(f"TruthSample.body_axis: expected shape (3,), got {b.shape}")
        object.__setattr__(self, "body_axis", b)


@dataclass(frozen=True)
class NavEstimate:
    """Navigation estimate valid at ``t_ns`` (fields of ``ascent_msgs/NavState``)."""

    t_ns: int                # sim time the estimate is valid for [ns] (header.stamp)
    source_t_ns: int         # stamp of the truth sample it was built from [ns]
    R: np.ndarray            # [m]
    V: np.ndarray            # [m/s]
    m: float                 # [kg]
    rl10_on: bool
    valid: bool              # false until initialised (latency buffer) / non-finite input
    position_sigma: float    # 1-sigma per axis [m]
    velocity_sigma: float    # 1-sigma per axis [m/s]
    # sensed specific force (non-gravitational acceleration (T + aero)/m, launch inertial
    # frame) of the same truth sample [m/s^2]; nan: no accelerometer data
    specific_force: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    specific_force_sigma: float = 0.0   # 1-sigma per axis [m/s^2]


class NavFilter:
    """INS / fix blending Kalman filter, state (R, V) in the launch inertial frame.

    Model: R' = V, V' = f + g(R) + w, with f the sensed specific force (accelerometer) and
    g the truth model's gravity (:func:`vehicle_sim.gravity.make_scalar` of the vehicle, the
    closure :class:`vehicle_sim.dynamics.Dynamics` integrates; paper Eqs. 1, 3). The fix
    measures z = (R, V) with per-axis noise (sigma_p, sigma_v). The three axes are
    decoupled: per axis a 2-state [p, v] filter, F = [[1, dt], [0, 1]], H = I; the
    gravity-gradient coupling it drops, |dg/dR| dt^2 ~ 3e-6 s^-2 x 0.01 s^2 per step, is far
    below the fix noise (the state itself is propagated with the full nonlinear g). As F, Q
    and R are the same on every axis, the three filters share one 2x2 covariance P (so the
    reported sigma is the same on every axis) and one gain.

    Propagation over [t_k, t_k+1] (dt): a(t) = f(t) + g(R(t)) is taken linear in t between
    a_L = f_L + g(R_k) and a_R = f_k+1 + g(R_k+1) (R_k+1 from a predictor step with g(R_k))
    and integrated exactly: V_k+1 = V_k + dt (a_L + a_R) / 2,
    R_k+1 = R_k + V_k dt + dt^2 (2 a_L + a_R) / 6. f_L is f just after t_k. The sample at t_k
    is taken before the attitude command issued at t_k is applied, so f jumps right after
    it: the step r = f_k+1 - f_k - dt (trend of f over the previous interval) is checked
    against ``step_threshold`` (0: never; the interval after a step has no trend): if
    |r| > threshold and | |f_k+1| - |f_k| | <= |r| / 2 (mostly a turn: an attitude step at
    t_k), f_L = f_k+1 - dt trend; if the magnitude jumped (an engine event, e.g. the RL10
    cutoff, at an unknown time inside the interval) f_L = f_k (trapezoid) and |r|^2 / 12 is
    added to the process noise (uniform event time); otherwise f_L = f_k (trapezoid).
    With the sensed attitude (the samples' body axis 1_b, an INS's gyro output) and
    ``attitude_step_threshold`` > 0, the attitude steps are not inferred from f: an interval
    whose end body axes differ by more than the threshold [rad] is a turn at t_k (the
    attitude command is held between commands, paper Sec. IV / the truth's zero-order hold),
    flown as above with the trend of the last interval without a turn (kept across the
    turn); an interval without a turn never reads as one, and only a step above
    ``step_threshold`` not explained by its trend is an engine event (no trend after it). A
    turn with no trend (right after an engine event, where inferring turns from f missed
    it) or right after another turn (a filter rate equal to the command rate, or attitude
    noise above the threshold) rotates f_k with the body: :meth:`_turn_force`. A turn at
    the start of the RL10 cutoff interval: see :meth:`_rl10_cutoff_forces`. A body axis
    that is not finite or shorter than 1e-9 (an unfilled message field) is unknown.
    Process noise: discrete white-noise acceleration, Q = s^2 G G^T, G = [dt^2 / 2, dt],
    s^2 = accel_sigma^2 (unmodelled) + accel_noise_sigma^2 (accelerometer white noise).
    Update: sequential scalar updates (position, then velocity; equal to the joint update as
    the measurement noise is diagonal); a zero-noise component is copied exactly, so with no
    fix noise the estimate is the fix bit for bit. If neither end of an interval has a finite
    specific force the filter re-initialises from the fix; a non-finite fix is skipped.
    """

    def __init__(self, vehicle, fix_sigmas: tuple[float, float],
                 initial_sigmas: tuple[float, float], accel_sigma: float,
                 accel_noise_sigma: float = 0.0, step_threshold: float = 0.0,
                 attitude_step_threshold: float = 0.0) -> None:
        self._g = _gravity.make_scalar(vehicle)
        self._r_e = float(getattr(vehicle, "r_e", 0.0))
        self._h_rl10 = float(getattr(vehicle, "h_rl10", math.inf))
        self._rl10: bool | None = None        # RL10 state of the sample at t_ns
        self._r = (float(fix_sigmas[0]) ** 2, float(fix_sigmas[1]) ** 2)
        self._p0 = np.diag([float(initial_sigmas[0]) ** 2, float(initial_sigmas[1]) ** 2])
        self._q = float(accel_sigma) ** 2 + float(accel_noise_sigma) ** 2
        self.X: np.ndarray | None = None      # rows R, V [m, m/s]
        self.P = np.full((2, 2), np.inf)      # per-axis covariance of [p, v]
        self.t_ns: int | None = None
        self._f = np.full(3, np.nan)          # specific force at t_ns [m/s^2]
        self._b = np.full(3, np.nan)          # sensed body axis at t_ns [-]
        self._att_step = float(attitude_step_threshold)   # [rad]; 0: attitude not used
        self._step = float(step_threshold)    # specific force step detection [m/s^2]
        self._rate: np.ndarray | None = None  # trend of f over the last interval [m/s^3]
        self._turn: tuple | None = None       # (dt, trend before) of an attitude step interval

    @property
    def sigmas(self) -> tuple[float, float]:
        """1-sigma per axis of (R [m], V [m/s]); inf before initialisation."""
        return math.sqrt(self.P[0, 0]), math.sqrt(self.P[1, 1])

    def _gravity(self, R: np.ndarray) -> np.ndarray:
        return np.array(self._g(float(R[0]), float(R[1]), float(R[2])))

    def _turned(self, b1: np.ndarray) -> bool | None:
        """Did the body axis step between the last sample and this one (None: unknown)?"""
        b0 = self._b
        if self._att_step <= 0.0 or not (np.all(np.isfinite(b0)) and np.all(np.isfinite(b1))):
            return None
        c = float(b0 @ b1) / math.sqrt(float(b0 @ b0) * float(b1 @ b1))
        return math.acos(min(1.0, max(-1.0, c))) > self._att_step

    def _turn_force(self, dt: float, f0: np.ndarray, f1: np.ndarray, b1: np.ndarray,
                    pending) -> np.ndarray:
        """Specific force just after a known attitude step at t_k (sensed body axis).
        After an interval without a turn, with its trend: f_k+1 - trend dt, corrected with the
        next trend (as an inferred turn). Otherwise (no trend: the start or an engine event
        just before; or the interval before was a turn too, its trend spoiled) the force
        turns with the body, f_k rotated by the shortest arc from 1_b(t_k) to 1_b(t_k+1)
        (this ignores the normal force's change with the angle of attack), and the trend is
        taken from this interval in the turned frame, (f_k+1 - rotated f_k) / dt, which also
        completes the pending correction of the turn before."""
        trend = self._rate
        if trend is not None and pending is None:
            self._turn = (dt, trend)
            return f1 - trend * dt
        fL = rotate_shortest_arc(f0, self._b, b1)
        self._rate = (f1 - fL) / dt
        if pending is not None:
            self._correct_turn(pending, self._rate)
        return fL

    def _left_force(self, dt: float, f0: np.ndarray, f1: np.ndarray,
                    turned: bool | None = None, b1: np.ndarray | None = None
                    ) -> tuple[np.ndarray, float]:
        """Specific force just after t_k and the variance [m^2/s^4] of a thrust step of
        unknown time in (t_k, t_k+1) (see the class docstring); updates the trend.
        ``turned``: whether the body axis stepped at t_k (None: unknown, turns inferred from
        f); ``b1``: the body axis at t_k+1 (used for a known turn)."""
        turn, self._turn = self._turn, None
        if turned:
            return self._turn_force(dt, f0, f1, b1, turn), 0.0
        trend, self._rate = self._rate, (f1 - f0) / dt
        if turn is not None:
            self._correct_turn(turn, self._rate)
        if self._step <= 0.0 or trend is None:
            return f0, 0.0
        r = f1 - f0 - trend * dt                      # step not explained by the trend
        nr = float(np.linalg.norm(r))
        if nr <= self._step:
            return f0, 0.0
        self._rate = None                             # the step spoils this interval's trend
        if turned is None and abs(float(np.linalg.norm(f1) - np.linalg.norm(f0))) <= 0.5 * nr:
            self._turn = (dt, trend)                  # corrected with the next trend
            return f1 - trend * dt, 0.0               # inferred attitude step at t_k
        return f0, nr * nr / 12.0                     # thrust step at an unknown time

    def _correct_turn(self, turn, trend_after) -> None:
        """Delayed correction of an attitude-step interval (dt, trend before it): its force
        just after the step was taken as f_k+1 - trend_before dt; the interval that follows
        gives the trend after the step, so the left-end force moves by
        delta = (trend_before - trend_after) dt, i.e. the state at t_k+1 by
        dV = delta dt / 2 and dR = delta dt^2 / 3 (a linear change of the force profile that
        vanishes at t_k+1). Skipped if delta exceeds the step threshold (not a smooth turn;
        never with a threshold of 0)."""
        dt, before = turn
        delta = (before - trend_after) * dt
        if self._step > 0.0 and float(np.linalg.norm(delta)) > self._step:
            return
        self.X = np.array([self.X[0] + delta * (dt * dt / 3.0), self.X[1] + delta * (0.5 * dt)])

    def _rl10_cutoff_forces(self, dt: float, f0: np.ndarray, f1: np.ndarray,
                            b1: np.ndarray | None = None):
        """End forces (fL, fR) of the linear profile with the same first and second integral
        over the interval as f0 + r t up to the RL10 cutoff and f1 - r (dt - t) after it (r
        the trend of the previous interval, kept for the next one); the cutoff time tau is where
        the altitude reaches h_RL10 (Eq. 9, the truth's event): the root in [0, dt] of
        h0 + h' tau + h'' tau^2 / 2 = h_RL10 with h' = V . 1_R and
        h'' = (f0 + g) . 1_R + (|V|^2 - h'^2) / |R| at the state (the middle of the interval
        if there is none).

        ``b1``: the body axis after an attitude step at t_k (None: no step). f0 is then the
        force before the turn; the force after it, before the cutoff, is the post-cutoff
        profile plus the RL10's specific thrust a 1_b (Eq. 1: thrust along the body axis),
        f0 <- f1 - r dt + a b1, with a the drop of |f| at tau,
        a = |f0 + r tau| - |f1 - r (dt - tau)| (the turn changes |f| only to second order in
        the small aerodynamic normal force; rotating f0 with the body instead would ignore
        the normal force's change with the angle of attack: 0.013 m/s left in a 0.6 deg turn
        at the cutoff, against 8e-4 m/s with this (campaign seed 0 run 3))."""
        R0, V0 = self.X
        r0 = float(np.linalg.norm(R0))
        u_r = R0 / r0
        hd = float(V0 @ u_r)
        hdd = float((f0 + self._gravity(R0)) @ u_r) + (float(V0 @ V0) - hd * hd) / r0
        c = r0 - self._r_e - self._h_rl10                 # h0 - h_RL10 (< 0 before the event)
        disc = hd * hd - 2.0 * hdd * c
        # first crossing while climbing, in the cancellation-free form of the smaller root
        tau = 2.0 * (-c) / (hd + math.sqrt(disc)) if hd > 0.0 and disc >= 0.0 else 0.5 * dt
        tau = min(max(tau, 0.0), dt) if math.isfinite(tau) else 0.5 * dt
        r = self._rate if self._rate is not None else np.zeros(3)
        u = dt - tau
        if b1 is not None:
            a = float(np.linalg.norm(f0 + r * tau) - np.linalg.norm(f1 - r * u))
            f0 = f1 - r * dt + (a / float(np.linalg.norm(b1))) * b1
        dv = f0 * tau + r * (0.5 * tau * tau) + f1 * u - r * (0.5 * u * u)        # int f
        dr = (f0 * (dt * tau - 0.5 * tau * tau) + r * (0.5 * dt * tau * tau - tau ** 3 / 3.0)
              + f1 * (0.5 * u * u) - r * (u ** 3 / 3.0))          # int (dt - s) f(s) ds
        fL = 6.0 * dr / (dt * dt) - 2.0 * dv / dt
        return fL, 2.0 * dv / dt - fL

    def _propagate(self, dt: float, f1: np.ndarray, rl10_on: bool | None,
                   b1: np.ndarray) -> bool:
        f0 = self._f
        ok0, ok1 = bool(np.all(np.isfinite(f0))), bool(np.all(np.isfinite(f1)))
        if not (ok0 or ok1):
            return False
        q = self._q
        turned = self._turned(b1)
        if ok0 and ok1 and self._rl10 is True and rl10_on is False:
            # the RL10 cutoff inside the interval, at the altitude crossing (not a step of
            # unknown time: no added uncertainty); a pending turn correction is applied
            # first with the trend of the interval before (the trend is kept)
            turn, self._turn = self._turn, None
            if turn is not None and self._rate is not None:
                self._correct_turn(turn, self._rate)
            fL, fR = self._rl10_cutoff_forces(dt, f0, f1, b1 if turned else None)
        elif ok0 and ok1:
            fL, q_step = self._left_force(dt, f0, f1, turned, b1)
            q += q_step
            fR = f1
        else:
            fL = fR = f0 if ok0 else f1
            self._rate = self._turn = None
        R0, V0 = self.X
        gL = self._gravity(R0)
        aL = fL + gL
        Rp = R0 + V0 * dt + (dt * dt / 6.0) * (2.0 * aL + fR + gL)   # predictor: g(R_k) held
        aR = fR + self._gravity(Rp)
        self.X = np.array([R0 + V0 * dt + (dt * dt / 6.0) * (2.0 * aL + aR),
                           V0 + (0.5 * dt) * (aL + aR)])
        F = np.array([[1.0, dt], [0.0, 1.0]])
        G = np.array([0.5 * dt * dt, dt])
        self.P = F @ self.P @ F.T + q * np.outer(G, G)
        return True

    def _fix(self, z: tuple[np.ndarray, np.ndarray]) -> None:
        for i in (0, 1):
            r = self._r[i]
            s = self.P[i, i] + r
            innov = z[i] - self.X[i]
            if s > 0.0:
                K = self.P[:, i] / s
                self.X = self.X + np.outer(K, innov)
                self.P = self.P - np.outer(K, self.P[i, :])
            if r == 0.0:                     # exact measurement: copy it, no uncertainty left
                self.X[i] = z[i]
                self.P[i, :] = 0.0
                self.P[:, i] = 0.0
            self.P = 0.5 * (self.P + self.P.T)

    def step(self, t_ns: int, f: np.ndarray, R: np.ndarray, V: np.ndarray,
             rl10_on: bool | None = None, body_axis: np.ndarray | None = None) -> bool:
        """Propagate to t_ns with the specific force f there, then update with the fix
        (R, V) if finite; returns True if the filter has a state. ``rl10_on``: the RL10
        state of the sample (None: unknown); a change from on to off between two samples
        is the cutoff at h_RL10, integrated at its altitude crossing. ``body_axis``: the
        sensed body axis of the sample (None / non-finite: unknown; see the class
        docstring)."""
        fix = (np.array(R, dtype=float), np.array(V, dtype=float))
        fix_ok = bool(np.all(np.isfinite(fix[0])) and np.all(np.isfinite(fix[1])))
        f = np.array(f, dtype=float)
        b = np.full(3, np.nan) if body_axis is None else np.array(body_axis, dtype=float)
        if not (np.all(np.isfinite(b)) and float(np.linalg.norm(b)) >= 1e-9):
            b = np.full(3, np.nan)              # unknown attitude (e.g. an unfilled field)
        if self.X is not None and t_ns > self.t_ns:
            if not self._propagate((t_ns - self.t_ns) / 1e9, f,
                                   None if rl10_on is None else bool(rl10_on), b):
                self.X = None                # no accelerometer: start again from the fix
                self._rate = self._turn = None
        if self.X is None:
            if fix_ok:
                self.X = np.array(fix)
                self.P = self._p0.copy()
        elif fix_ok:
            self._fix(fix)
        if self.X is not None:
            self.t_ns, self._f, self._b = int(t_ns), f, b
            self._rl10 = None if rl10_on is None else bool(rl10_on)
        return self.X is not None


class Navigator:
    """Truth samples in, :class:`NavEstimate` out; one call per sync, strictly increasing t."""

    def __init__(self, config: NavConfig | None = None, vehicle=None) -> None:
        """``vehicle``: for the filter's gravity model (default ``load_vehicle()``; only
        loaded with ``filter = 'kalman'``)."""
        self.config = config if config is not None else NavConfig()
        if not isinstance(self.config, NavConfig):
            raise FswConfigError("Navigator.config: expected a NavConfig")
        cfg = self.config
        self.filter: NavFilter | None = None
        if cfg.filter == "kalman":
            if vehicle is None:
                from vehicle_sim.vehicle import load_vehicle
                vehicle = load_vehicle()
            self.filter = NavFilter(vehicle, (cfg.position_sigma_m, cfg.velocity_sigma_m_s),
                                    cfg.initial_sigmas, cfg.filter_process_accel_sigma_m_s2,
                                    cfg.specific_force_sigma_m_s2,
                                    cfg.filter_force_step_threshold_m_s2,
                                    cfg.filter_attitude_step_threshold_rad)
        self._rng = np.random.default_rng(self.config.seed)
        self._rng_f = np.random.default_rng((self.config.seed, 1))   # accelerometer stream
        self._f_bias = np.array(self.config.specific_force_bias_m_s2, dtype=float)
        self._buffer: deque[TruthSample] = deque()
        self._last_t_ns: int | None = None
        self._pos_bias = np.array(self.config.position_bias_m, dtype=float)
        self._vel_bias = np.array(self.config.velocity_bias_m_s, dtype=float)

    @property
    def last_t_ns(self) -> int | None:
        """Stamp of the last sample processed (None before the first)."""
        return self._last_t_ns

    def due(self, t_ns: int) -> bool:
        """True if an estimate is made for a truth sample stamped t_ns (``rate_hz``)."""
        p = self.config.period_ns
        return p == 0 or int(t_ns) % p == 0

    def update(self, sample: TruthSample, force: bool = False) -> NavEstimate | None:
        """Process one truth sample and return the estimate valid at ``sample.t_ns``, or
        None if no estimate is due at that stamp (``NavConfig.rate_hz``; the sample still
        enters the latency buffer). ``force``: make one anyway (the MECO sample, which
        ends the stream)."""
        if self._last_t_ns is not None and sample.t_ns <= self._last_t_ns:
            raise FswConfigError(f"TruthSample.t_ns: {sample.t_ns} must be > the previous "
                                 f"sample's {self._last_t_ns} (strictly increasing)")
        self._last_t_ns = sample.t_ns
        cfg = self.config
        self._buffer.append(sample)
        cutoff = sample.t_ns - cfg.latency_ns
        # keep exactly one sample at or before the cutoff (the one in use) plus newer ones
        while len(self._buffer) >= 2 and self._buffer[1].t_ns <= cutoff:
            self._buffer.popleft()
        src = self._buffer[0] if self._buffer[0].t_ns <= cutoff else None
        if not (force or self.due(sample.t_ns)):
            return None
        z = self._rng.standard_normal(7)  # fixed draw order, one draw per estimate
        zf = self._rng_f.standard_normal(3)
        if src is None:
            return NavEstimate(sample.t_ns, sample.t_ns, np.full(3, np.nan), np.full(3, np.nan),
                               math.nan, sample.rl10_on, False, math.inf, math.inf,
                               np.full(3, np.nan), math.inf)
        R = src.R + self._pos_bias + cfg.position_sigma_m * z[0:3]
        V = src.V + self._vel_bias + cfg.velocity_sigma_m_s * z[3:6]
        m = src.m + cfg.mass_bias_kg + cfg.mass_sigma_kg * z[6]
        f = src.specific_force + self._f_bias + cfg.specific_force_sigma_m_s2 * zf
        valid = bool(np.all(np.isfinite(R)) and np.all(np.isfinite(V)) and math.isfinite(m))
        sig_p, sig_v = cfg.position_sigma_m, cfg.velocity_sigma_m_s
        if self.filter is not None:         # the noisy sample is the fix
            if self.filter.step(src.t_ns, f, R, V, src.rl10_on, src.body_axis):
                R, V = self.filter.X[0].copy(), self.filter.X[1].copy()
                sig_p, sig_v = self.filter.sigmas
            else:
                R, V, valid, sig_p, sig_v = np.full(3, np.nan), np.full(3, np.nan), \
                    False, math.inf, math.inf
        return NavEstimate(sample.t_ns, src.t_ns, R, V, float(m), src.rl10_on, valid,
                           sig_p, sig_v, f, cfg.specific_force_sigma_m_s2)
