"""Problem and result objects of the HG guidance core and :func:`solve` (Sec. II, Fig. 3).

    problem = GuidanceProblem(vehicle, t0, R0, V0, m0, rl10_on, Environment(...), nodes)
    result = solve(problem, warm_start=None, options=None)   # never raises on non-convergence
    result.body_axis(t)                                      # unit primer, Eq. 17 (1 s update)

SI units and the launch inertial frame at the interface; nondimensional inside (Eqs. 6-7,
:mod:`.nondim`). Inputs are validated here (:class:`GuidanceInputError`, one line naming the
field and the allowed range).

Observation (PAPER_NOTES 15), reported, not acted on: the paper assumes that maximum
available thrust is optimal at all times, and this core keeps that structure (full SSME +
RL10 thrust to t_co, full SSME to t_a, then the a_bar limit). The switching functions of the
converged solution, S_i = |P|/m - lambda_m/c_i (H is linear in T_i with this coefficient;
lambda_m back-propagated from H(t_f) = 0), say otherwise. X-33 launch solution, 33 nodes:
with the atmosphere, S_RL10 < 0 from about 60 s up to t_co (87 s) and S_SSME < 0 from about
105 s to 153 s (across t_a = 145 s); pure vacuum, S_RL10 < 0 from about 55 s to t_co (97 s)
and S_SSME < 0 from about 88 s to t_f. So "maximum thrust is optimal" is an assumption of
the formulation, not a result of it (the RL10s would rather be off before 90 kft).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from vehicle_sim.jit import njit

from .atmospheric import CollocationTerms
from .errors import GuidanceInputError
from .grid import sample_monitor as _sample_monitor
from .nondim import NondimVehicle, Scales
from .outer import OuterState, run_outer
from .segments import interval_counts
from .terminal import psi
from .vacuum import costates_at, primer_at
from . import warmstart as _ws

GRAVITY_OPTIONS = ("linear", "inverse-square")
WIND_OPTIONS = ("none", "ksc", "shear")
NODES_RANGE = (4, 200)
COLLOCATION_OPTIONS = ("constant", "simpson", "linear")
NODE_GRID_OPTIONS = ("equidistributed", "uniform")
AERO_SCALE_RANGE = (0.0, 5.0)        # (open, closed] as vehicle_sim.aero.ScaledAero


def _finite_vec(name, v):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise GuidanceInputError(f"{name}: expected 3 finite numbers") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise GuidanceInputError(f"{name}: expected 3 finite numbers")
    return a


def _finite(name, v, lo=-math.inf, hi=math.inf, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
        raise GuidanceInputError(f"{name}: expected a number, got {type(v).__name__}")
    v = float(v)
    bad_lo = v <= lo if lo_open else v < lo
    if not math.isfinite(v) or bad_lo or v > hi:
        br = "(" if lo_open else "["
        raise GuidanceInputError(f"{name}: {v!r} out of range {br}{lo:.12g}, {hi:.12g}]")
    return v


@dataclass(frozen=True)
class Environment:
    """Models used by guidance: atmosphere on/off (aero, pressure thrust), gravity
    'linear' (Eq. 2 only) or 'inverse-square' (adds the compensation term of Eq. 4), the
    day-of-launch wind used in the collocation terms ('none', 'ksc', 'shear'), and scale
    factors on the Eq. 46 coefficients C_A and C_N of guidance's aero model (1 = the nominal
    model; the flight software sets them from in-flight estimates, :mod:`..fsw.aero_estimator`;
    the model is :class:`vehicle_sim.aero.ScaledAero`, as the truth's aero dispersions)."""

    atmosphere: bool = True
    gravity: str = "inverse-square"
    wind: str = "none"
    ca_scale: float = 1.0
    cn_scale: float = 1.0

    def __post_init__(self):
        if not isinstance(self.atmosphere, (bool, np.bool_)):
            raise GuidanceInputError("environment.atmosphere: expected true or false")
        if self.gravity not in GRAVITY_OPTIONS:
            raise GuidanceInputError(f"environment.gravity: unknown option {self.gravity!r} "
                                     f"(allowed: {', '.join(GRAVITY_OPTIONS)})")
        if self.wind not in WIND_OPTIONS:
            raise GuidanceInputError(f"environment.wind: unknown option {self.wind!r} "
                                     f"(allowed: {', '.join(WIND_OPTIONS)})")
        for name in ("ca_scale", "cn_scale"):
            object.__setattr__(self, name, _finite(f"environment.{name}", getattr(self, name),
                                                   *AERO_SCALE_RANGE, lo_open=True))


@dataclass(frozen=True)
class SolveOptions:
    """Iteration caps and tolerances (times in s).

    The outer-loop tolerances stop when t_co moves by < 1e-5 s and the collocation terms
    change by < 1e-7 of their largest magnitude per iteration: tightening them to 1e-8 s and
    1e-11 changed the launch solution's final speed by < 1e-4 ft/s, far below the
    discretisation error of the collocation terms (about 0.3 ft/s at 33 nodes). The inner
    Newton always converges to max |Psi| <= tol_newton.

    (*) ``collocation='linear'`` (not in the paper) lets p_V, q_V, q_R vary linearly between
    the two nodal values of an interval. Measured on the X-33 launch solution re-flown open
    loop in the truth simulator it is no more accurate than the paper's averages (terminal
    errors of the same size at 12, 33, 65 and 100 nodes), so the default stays 'constant'.
    ``collocation='simpson'`` (not in the paper) takes the Simpson mean (p_l + 4 p_m + p_r)/6
    of each term over the interval (midpoint state by Hermite interpolation, nodes and
    midpoints in one compiled call of the nodal models). Re-flown open loop (case 1, 33 nodes) it moves
    the errors to the other side rather than shrinking them (altitude -19.7 m, lateral
    +10.2 m, +0.18 m/s against +7.9 m, -10.9 m, -0.24 m/s with 'constant'; 12 nodes +319 m /
    -179 m against -866 m / +343 m): the error is the piecewise-constant representation
    itself, not the choice of the interval value. Hence not the default.

    ``warm_inner_only`` (the paper's Sec. IV suggestion): a warm start solves one Newton on
    [lambda_0, t_co] with lambda_m(t_co), D_a and the collocation terms lagged, then
    recomputes these lagged data along the new solution for the *next* update (one Eq. 42
    step with x = 1), so they follow the flight. Closed loop (runner.fly, 12 nodes, the
    default flight software, MECO errors altitude / lateral position / lateral velocity,
    final speed; measured 2026-12-15): case 1 -0.68 ft / -3.7 ft / -0.18 ft/s, 16427.6 ft/s,
    case 6 -0.76 ft / +7.5 ft / +0.95 ft/s, 15586.2 ft/s, against -0.26 ft / +0.27 ft /
    -0.008 ft/s, 16434.9 ft/s and -0.27 ft / +0.35 ft / +0.008 ft/s, 15672.1 ft/s with full
    outer convergence (case 6's lateral error is outside the paper's Table 2 bound, and
    86 ft/s of final speed are lost); without the refresh case 6 ended -51 ft / +34 ft (an
    earlier version). Off by default: every case is more accurate converged.

    (**) ``node_grid`` (not in the paper): 'uniform' splits each thrust phase into equal
    intervals (the paper's Fig. 2); 'equidistributed' (default) places the nodes of phases 1
    and 2 by equidistributing |dp_V/dt|^(1/3) sampled along the solution itself, counts per
    phase and the limit arc unchanged (:mod:`.grid`; once the outer loop is nearly stationary
    the monitor is re-sampled along every iterate, cold and warm alike, and convergence
    requires the nodes to stop moving). Measured (before that tracking; :mod:`.grid`) with
    the X-33 launch solution re-flown open loop in the truth simulator (case 1, altitude /
    lateral position / lateral velocity; full table in :mod:`.grid`): 12 nodes -865 m /
    +343 m / +4.37 m/s uniform, -241 m / -3.6 m / -0.56 m/s equidistributed; 33 nodes
    +7.9 m / -10.9 m / -0.24 m/s against -21.2 m / -0.90 m / -0.076 m/s (inside the
    tolerances of tests/test_optimality.py, which uniform misses); 41 nodes -1.7 / -3.7 /
    -0.12 against -10.7 / -2.0 / -0.084. Runner open loop, 12 nodes: -2855 ft / +1136 ft /
    +14.4 ft/s against -804 ft / -2.1 ft / -1.76 ft/s. Closed loop (runner, case 1, 12
    nodes, MECO errors) unchanged: -0.263 ft / +0.267 ft / -0.0081 ft/s, V_f 16435.2 ft/s
    uniform against -0.264 ft / +0.267 ft / -0.0084 ft/s, V_f 16435.1 ft/s. With the
    tracking (final code): launch solve 47 outer iterations at 12 nodes (uniform 33), 50 at
    33 nodes (uniform 35); re-flown open loop, 12 nodes -407 m / +81 m / +0.64 m/s, 33 nodes
    -12.3 m / -5.2 m / -0.14 m/s; closed loop case 1 -0.264 ft / +0.267 ft / -0.0081 ft/s.
    Vacuum problems are not graded.

    (***) ``warm_x_max`` (not in the paper): a warm start skips the homotopy ramp and filters
    with this gain from its first outer iteration. The fixed point does not depend on x
    (outer.py), so neither does the solution (final speeds within 3e-5 m/s of x = 0.3,
    inside the outer tolerances). The cold ramp stays at 0.3: the plain filter step
    multiplies the oscillating mode of the collocation iteration (eigenvalue about -2.3 of
    the map, outer.py) by 1 - 3.3 x, which stays inside (-1, 1) for x < 0.6; Anderson
    extrapolates the rest. Measured on the 17 warm 10 s re-solves of the case 1, 3 and 6
    flights (12 nodes): median outer iterations 14 / 14 / 15 at 0.3, 11 / 11 / 11 at 0.6,
    10 / 10 / 9 at 0.7, all converged; at 1.0 one re-solve needed 100 iterations and one
    reached another solution (690 m/s off); cold launch solves with x_max >= 0.5 fail.
    """

    max_newton_iterations: int = 30     # per outer iteration; 0 forces a failure (ends the solve)
    max_outer_iterations: int = 150
    tol_newton: float = 1e-12           # max |Psi| (nondimensional, Eqs. 12, 22)
    tol_time_s: float = 1e-5            # |dt_co| of Eq. 41
    tol_lambda_m: float = 1e-8
    tol_coll: float = 1e-7              # relative change of the collocation terms
    homotopy_hold_s: float = 0.1        # x = 0 until |dt_co| < this ...
    homotopy_hold_max: int = 8          # ... or this many outer iterations
    homotopy_ramp: int = 10             # then x rises linearly over this many iterations
    homotopy_x_max: float = 0.3         # up to this gain (Eq. 42)
    warm_x_max: float = 0.6             # warm starts: this gain (or homotopy_x_max if larger) (***)
    accelerate: bool = True             # Anderson acceleration of the outer loop
    warm_inner_only: bool = False       # warm starts: one Newton on [lambda_0, t_co] only
    collocation: str = "constant"       # 'constant' (paper, Eqs. 35-38), 'simpson' or 'linear' (*)
    node_grid: str = "equidistributed"  # nodes inside phases 1, 2: see :mod:`.grid` (**)

    def __post_init__(self):
        for name, lo, hi in (("max_newton_iterations", 0, 10000),
                             ("max_outer_iterations", 1, 100000),
                             ("homotopy_hold_max", 1, 10000), ("homotopy_ramp", 1, 10000)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise GuidanceInputError(f"options.{name}: {v!r} not an integer in [{lo}, {hi}]")
        for name, lo, hi in (("tol_newton", 0.0, 1.0), ("tol_time_s", 0.0, 100.0),
                             ("tol_lambda_m", 0.0, 1.0), ("tol_coll", 0.0, 1.0),
                             ("homotopy_hold_s", 0.0, 1e3), ("homotopy_x_max", 0.0, 1.0),
                             ("warm_x_max", 0.0, 1.0)):
            _finite(f"options.{name}", getattr(self, name), lo, hi, lo_open=True)
        if self.collocation not in COLLOCATION_OPTIONS:
            raise GuidanceInputError(f"options.collocation: unknown option {self.collocation!r} "
                                     f"(allowed: {', '.join(COLLOCATION_OPTIONS)})")
        if self.node_grid not in NODE_GRID_OPTIONS:
            raise GuidanceInputError(f"options.node_grid: unknown option {self.node_grid!r} "
                                     f"(allowed: {', '.join(NODE_GRID_OPTIONS)})")
        for name in ("accelerate", "warm_inner_only"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise GuidanceInputError(f"options.{name}: expected true or false")

    @classmethod
    def from_any(cls, options) -> "SolveOptions":
        if options is None:
            return _DEFAULT_OPTIONS if cls is SolveOptions else cls()
        if isinstance(options, SolveOptions):
            return options
        if not isinstance(options, dict):
            raise GuidanceInputError("options: expected a SolveOptions or a dict")
        names = {f.name for f in fields(cls)}
        for k in options:
            if k not in names:
                raise GuidanceInputError(f"options.{k}: unknown option (allowed: {', '.join(sorted(names))})")
        return cls(**options)


@dataclass
class GuidanceProblem:
    """Guidance problem from the state (t0, R0, V0, m0, rl10_on) to MECO (Eqs. 11-12)."""

    vehicle: object
    t0: float
    R0: np.ndarray
    V0: np.ndarray
    m0: float
    rl10_on: bool
    environment: Environment = field(default_factory=Environment)
    nodes: int = 12

    def __post_init__(self):
        veh = self.vehicle
        for attr in ("T1", "T2", "mf", "m0", "r_e", "mu", "plane_normal"):
            if not hasattr(veh, attr):
                raise GuidanceInputError(f"vehicle: not a Vehicle (missing {attr})")
        self.t0 = _finite("t0", self.t0, -1e6, 1e6)
        self.R0 = _finite_vec("R0", self.R0)
        self.V0 = _finite_vec("V0", self.V0)
        h = float(np.linalg.norm(self.R0)) - veh.r_e
        if h < -1e-3:
            raise GuidanceInputError(f"R0: altitude {h:.3f} m below ground (allowed: >= 0 m)")
        if h > veh.r_fs - veh.r_e + 1e5:
            raise GuidanceInputError(f"R0: altitude {h:.0f} m out of range [0, {veh.r_fs - veh.r_e + 1e5:.0f}] m")
        vmax = 2.0e4
        if float(np.linalg.norm(self.V0)) > vmax:
            raise GuidanceInputError(f"V0: speed out of range [0, {vmax:g}] m/s")
        self.m0 = _finite("m0", self.m0, veh.mf, 2.0 * veh.m0, lo_open=True)
        if not isinstance(self.rl10_on, (bool, np.bool_)):
            raise GuidanceInputError("rl10_on: expected true or false")
        self.rl10_on = bool(self.rl10_on)
        if not isinstance(self.environment, Environment):
            raise GuidanceInputError("environment: expected an Environment")
        n = self.nodes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) \
                or not NODES_RANGE[0] <= n <= NODES_RANGE[1]:
            raise GuidanceInputError(f"nodes: {n!r} not an integer in [{NODES_RANGE[0]}, {NODES_RANGE[1]}]")
        self.nodes = int(n)


_DEFAULT_OPTIONS = SolveOptions()     # (frozen: one validated instance for options=None)


INEXACT = 1e-3   # inner tolerance relative to the outer-loop change (inexact Newton)

STATUS_CONVERGED, STATUS_ITERATIONS, STATUS_NUMERICAL, STATUS_STRUCTURE = 0, 1, 2, 3


@dataclass
class GuidanceResult:
    """Outcome of :func:`solve` (SI, absolute times in s; costates nondimensional with the
    scale P.1_V(t_f) = 1). ``status``: 0 converged, 1 iteration cap, 2 numerical failure,
    3 thrust-phase structure broke. Node arrays: ``times`` (N,), ``R``, ``V`` (N,3), ``m``,
    ``P``, ``Q`` (N,3; Q at t_co is the post-jump value), ``primer`` (N,3) = 1_p,
    ``lambda_m`` (N,).

    ``outer_history`` (the paper's Figs. 4 and 9): one dict per outer iteration of Fig. 3 in
    order, the x = 0 vacuum pre-phase of a cold solve included, with ``phase`` ("vacuum":
    no collocation terms, "atmosphere": collocation terms active), ``x`` (homotopy gain of
    Eq. 42 used for the next iterate), ``t_co``, ``t_a`` (None when absent), ``t_f`` (absolute
    s), ``newton_iterations`` and ``residual_norm`` (max |Psi| of that inner solve), ``times``
    (N,) s and ``primer`` (N,3) the unit primer 1_p at the nodes. Not part of
    :meth:`warm_start_data`."""

    success: bool
    status: int
    message: str
    outer_iterations: int
    newton_iterations: int
    residual_norm: float
    t0: float
    t_co: float | None
    t_a: float | None
    t_f: float
    P0: np.ndarray
    Q0: np.ndarray
    R_f: np.ndarray
    V_f: np.ndarray
    m_f: float
    final_speed: float
    terminal_residuals: np.ndarray
    times: np.ndarray
    R: np.ndarray
    V: np.ndarray
    m: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    primer: np.ndarray
    lambda_m: np.ndarray
    solve_time_s: float = 0.0
    history: list = field(default_factory=list, repr=False)
    outer_history: list = field(default_factory=list, repr=False)
    _data: dict = field(default_factory=dict, repr=False)

    def body_axis(self, t):
        """Unit primer 1_p(t) (Eq. 17) propagated in closed form from the nearest node
        (Eqs. 28 / 36). ``t`` scalar -> (3,), array -> (n,3); outside [t0, t_f] the first /
        last interval is extended."""
        ta = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(ta)):
            raise GuidanceInputError("t: expected finite time(s) [s]")
        d = self._data
        if not d:
            raise GuidanceInputError("body_axis: this result has no trajectory (solve failed)")
        tn = d["t_nodes"]
        P = primer_at(tn, d["P"], d["W"], d["coll_q"], ta.ravel() / d["t_scale"])
        u = P / np.linalg.norm(P, axis=1, keepdims=True)
        return u[0] if ta.ndim == 0 else u.reshape(ta.shape + (3,))

    def costates(self, t):
        """(P(t), Q(t)) in closed form from the node at or before t (Eqs. 28 / 36, with the
        collocation terms q_V, q_R of the solution), nondimensional like the node arrays
        ``P``, ``Q``. Q jumps at t_co (Eq. 23): at t >= t_co the post-jump value. ``t``
        scalar -> two (3,) arrays, array -> two (n,3); outside [t0, t_f] the first / last
        interval is extended (as :meth:`body_axis`)."""
        ta = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(ta)):
            raise GuidanceInputError("t: expected finite time(s) [s]")
        d = self._data
        if not d:
            raise GuidanceInputError("costates: this result has no trajectory (solve failed)")
        P, W = costates_at(d["t_nodes"], d["P"], d["W"], d["coll_q"], ta.ravel(), d["t_scale"])
        Q = -W
        if ta.ndim == 0:
            return P[0], Q[0]
        return P.reshape(ta.shape + (3,)), Q.reshape(ta.shape + (3,))

    def warm_start_data(self) -> dict:
        """JSON-serialisable data for a warm start (:func:`solve` accepts it as well)."""
        return _ws.to_dict(self._data)


def _initial_on_limit(problem, nv, sc, terms) -> bool:
    """On the acceleration limit already (RL10s off)? (T1 - A - A_e1 p_a)/m >= a_bar at t0,
    A evaluated with the body axis along the air-relative velocity."""
    m = problem.m0 / sc.m
    D = 0.0
    if problem.environment.atmosphere:
        R, V = problem.R0 / sc.r, problem.V0 / sc.v
        w = nv.omega_e                    # u = V - omega_e x R (np.cross, its operations)
        u = V - np.array([w[1] * R[2] - w[2] * R[1], w[2] * R[0] - w[0] * R[2],
                          w[0] * R[1] - w[1] * R[0]])
        b = u if np.linalg.norm(u) > 1e-9 else R
        # (the forces alone: those of CollocationTerms.nodal, without its gradients)
        A, _, pa = terms.forces(np.array([problem.t0 / sc.t]), R[None], V[None], b[None])
        D = float(A[0] + nv.Ae1 * pa[0])
    return (nv.T1 - D) / m >= nv.a_bar * (1.0 - 1e-12)


def _cold_state(problem, nv, sc, rl10_ahead, on_limit) -> OuterState:
    """Crude start: primer pitched up from the target-plane direction of motion, Q0 = 0."""
    R = problem.R0 / sc.r
    V = problem.V0 / sc.v
    rn = math.sqrt(R.dot(R))                         # (= np.linalg.norm; d = np.cross)
    one_r = R / rn
    n_ = nv.plane_normal
    d = np.array([one_r[1] * n_[2] - one_r[2] * n_[1], one_r[2] * n_[0] - one_r[0] * n_[2],
                  one_r[0] * n_[1] - one_r[1] * n_[0]])
    d /= math.sqrt(d.dot(d))
    h = rn - 1.0
    frac = min(max(h / (nv.r_fs - 1.0), 0.0), 1.0)
    th = math.radians(70.0 * (1.0 - frac) + 5.0 * frac)
    P0 = math.sin(th) * one_r + math.cos(th) * d
    m = problem.m0 / sc.m
    t_co = None
    if rl10_ahead:
        f = (nv.T1 + nv.T2) / m
        av = max(0.9 * f - 1.0, 0.3)
        vr = V @ one_r
        dh = max(nv.h_rl10 - h, 1e-6)
        t_co = problem.t0 / sc.t + (-vr + math.sqrt(vr * vr + 2 * av * dh)) / av
    # lambda_m from H = 0 at t0 with Q0 = 0 (vacuum): lambda_m mdot = -P.R + f |P|
    mdot = nv.T1 / nv.c1 + nv.T2 / nv.c2
    lam_m = max((-(P0 @ R) + (nv.T1 + nv.T2) / m) / mdot, 1e-3)
    return OuterState(lam0=np.concatenate([P0, np.zeros(3)]), t_co=t_co, lam_m_co=lam_m,
                      counts=None)


def _monitor_or_none(terms, nv, seg, tr, coll):
    """The node-placement monitor of :mod:`.grid`, None (equal intervals) if the models
    cannot be evaluated along the solution."""
    try:
        return _sample_monitor(terms, nv, seg, tr, coll)
    except (ValueError, FloatingPointError):
        return None


def solve(problem: GuidanceProblem, warm_start=None, options=None) -> GuidanceResult:
    """Solve the HG guidance problem (Fig. 3). Never raises on non-convergence."""
    wall0 = time.perf_counter()
    if not isinstance(problem, GuidanceProblem):
        raise GuidanceInputError("problem: expected a GuidanceProblem")
    opt = SolveOptions.from_any(options)
    veh, env = problem.vehicle, problem.environment
    sc = Scales.from_vehicle(veh)
    nv = NondimVehicle.from_vehicle(veh, sc)
    need_terms = env.atmosphere or env.gravity == "inverse-square"
    terms = None
    if need_terms:
        terms = CollocationTerms(veh, sc, nv, env.atmosphere, env.gravity, env.wind,
                                 aero_scale=(env.ca_scale, env.cn_scale),
                                 hold_tol=opt.homotopy_hold_s / sc.t,
                                 hold_max=opt.homotopy_hold_max, ramp=opt.homotopy_ramp,
                                 x_max=opt.homotopy_x_max,
                                 x_warm=opt.warm_x_max,
                                 linear=opt.collocation == "linear",
                                 simpson=opt.collocation == "simpson")
    t0 = problem.t0 / sc.t
    R0, V0, m0 = problem.R0 / sc.r, problem.V0 / sc.v, problem.m0 / sc.m
    h0 = np.linalg.norm(R0) - 1.0
    # RL10s on at or above h_RL10: an immediate cutoff at t0 (Eq. 9). The jump of Eqs. 23-24
    # then falls at t0, where lambda_0 = [P0; -Q0] is free, so it changes no trajectory: the
    # problem is that of the RL10s off, t_co is reported null (behind) and the message says so
    rl10_ahead = problem.rl10_on and h0 < nv.h_rl10
    cutoff_now = problem.rl10_on and not rl10_ahead
    try:
        on_limit = False if rl10_ahead else _initial_on_limit(problem, nv, sc, terms)
    except ValueError as exc:
        return _failure(problem, STATUS_NUMERICAL, f"model evaluation failed at t0: {exc}", wall0)
    o = {"max_outer_iterations": opt.max_outer_iterations,
         "max_newton_iterations": opt.max_newton_iterations, "tol_newton": opt.tol_newton,
         "tol_time": opt.tol_time_s / sc.t, "tol_lambda_m": opt.tol_lambda_m,
         "tol_coll": opt.tol_coll, "accelerate": opt.accelerate, "inexact": INEXACT}
    n_int = problem.nodes - 1
    warm = warm_start is not None
    data = None
    if warm:
        data = _ws.from_any(warm_start, sc)
        if opt.node_grid == "uniform" and data.get("grid") is not None:
            data = dict(data, grid=None)
    st = _cold_state(problem, nv, sc, rl10_ahead, on_limit)
    pre_outer = pre_newton = 0
    pre_its: list = []
    pre_ran = False                 # st used (changed) by the x = 0 pre-phase
    equi = opt.node_grid == "equidistributed" and env.atmosphere
    monitor = (lambda seg, tr, coll: _monitor_or_none(terms, nv, seg, tr, coll)) if equi else None
    with np.errstate(all="ignore"):
        hold_cap = min(opt.homotopy_hold_max, opt.max_outer_iterations - 1)
        counts = None
        if (warm and not rl10_ahead and terms is not None and hold_cap >= 1
                and not opt.warm_inner_only):
            # no RL10 cutoff ahead: the x = 0 pre-phase has no adjustable node (t_a follows
            # from the mass with D_a = 0, the limit arc from the final mass), so the split
            # it ends with is that of the state alone; a warm re-solve takes it directly
            # (bit for bit the same counts, ~1.4 ms less; the outer counts and history of
            # the result then hold no vacuum entry)
            counts = interval_counts(nv, t0, m0, rl10_ahead, on_limit, None, n_int, D_a=0.0)
            terms.k_start = 0
        elif terms is not None and hold_cap >= 1 and not (warm and opt.warm_inner_only):
            # Fig. 3 with x = 0: the vacuum solution first (t_co, t_a near their vacuum
            # values), then the node split is re-allocated and the homotopy starts. The
            # split (counts per phase) is thus a function of the state alone: a warm
            # re-solve runs the same pre-phase from the same cold start for its counts, so
            # that it solves the same discrete problem as a cold solve from that state
            o0 = dict(o, tol_time=opt.homotopy_hold_s / sc.t, tol_lambda_m=1e-3,
                      max_outer_iterations=hold_cap)
            out0 = run_outer(nv, t0, R0, V0, m0, rl10_ahead, on_limit, n_int, st, None, o0)
            pre_ran = True
            pre_outer, pre_newton = out0.outer_iterations, out0.newton_iterations
            pre_its = out0.iterates
            if out0.newton_failed and not warm:
                # a failed inner Newton ends the solve at once
                if out0.traj is None:
                    return _failure(problem, STATUS_ITERATIONS, out0.message, wall0, out0)
                return _result(problem, sc, nv, out0, STATUS_ITERATIONS, wall0)
            if not out0.newton_failed:
                # (a warm start whose pre-phase failed keeps the previous solution's split)
                # (the split of build_segments for these phases; A_bar and the grid
                # place nodes only)
                counts = interval_counts(nv, t0, m0, rl10_ahead, on_limit, st.t_co, n_int,
                                         D_a=st.D_a)
            # (a cold solve goes on with this split: what its first iteration allocates)
            st.counts = counts
            st.homotopy_started = True
            terms.k_start = 0
            o = dict(o, max_outer_iterations=max(1, opt.max_outer_iterations - pre_outer))
            if not warm and equi:
                o["regrid"] = monitor
        if warm:
            st = _ws.warm_state(data, problem, nv, sc, t0, m0, rl10_ahead, on_limit, terms,
                                _cold_state(problem, nv, sc, rl10_ahead, on_limit)
                                if pre_ran else st, counts=counts,
                                interpolate=not opt.warm_inner_only)
            if equi and st.grid is None and not opt.warm_inner_only:
                o["regrid"] = monitor        # no monitor carried: place nodes as cold
        if monitor is not None and not opt.warm_inner_only:
            # nodes from the monitor of the converged solution itself (outer._node_shift)
            o["monitor"] = monitor
        if warm_start is not None and opt.warm_inner_only:
            # the paper's suggestion for in-flight updates (Sec. IV.B): drop the outer loop;
            # Newton on [lambda_0, t_co] (cutoff kept on h_RL10, PAPER_NOTES 12) with
            # lambda_m, D_a and the collocation terms of the previous solution (lagged)
            # (refresh: the lagged data for the next update is recomputed along this
            # solution, outer.py _refresh_lagged)
            o = dict(o, max_outer_iterations=1, inner_only=True, refresh=1.0)
        out = run_outer(nv, t0, R0, V0, m0, rl10_ahead, on_limit, n_int, st, terms, o)
        out.outer_iterations += pre_outer
        out.newton_iterations += pre_newton
        out.iterates = pre_its + out.iterates
    if out.traj is None:
        return _failure(problem, STATUS_NUMERICAL, out.message, wall0, out)
    status = STATUS_CONVERGED if out.ok else (
        STATUS_STRUCTURE if "structure" in out.message else
        STATUS_NUMERICAL if ("failed" in out.message or "singular" in out.message
                             or "non-finite" in out.message) else STATUS_ITERATIONS)
    res = _result(problem, sc, nv, out, status, wall0)
    if cutoff_now:
        res.message += (f" (rl10_on true at altitude {h0 * sc.r:.0f} m >= h_RL10 "
                        f"{nv.h_rl10 * sc.r:.0f} m: immediate RL10 cutoff at t0)")
    return res


def _result(problem, sc, nv, out, status, wall0) -> GuidanceResult:
    seg, tr, st = out.seg, out.traj, out.state
    res = psi(tr.R[-1], tr.V[-1], tr.P[-1], tr.W[-1], nv.r_fs, nv.plane_normal)
    ok = bool(out.ok and np.all(np.isfinite(res)))
    pn = np.linalg.norm(tr.P, axis=1, keepdims=True)
    coll_q = None if out.coll is None else tuple(out.coll[2:6])
    lam_nodes = st.lam_m_nodes if st.lam_m_nodes is not None else np.full(seg.t.size, np.nan)
    data = {"t_scale": sc.t, "t_nodes": seg.t.copy(), "P": tr.P.copy(), "W": tr.W.copy(),
            "coll_q": coll_q, "kind": seg.kind.copy(), "t_co": seg.t_co, "t_a": seg.t_a,
            "t_f": seg.t_f, "lam_m_co": st.lam_m_co, "filt": st.filt,
            "x_h": st.x_h, "success": ok, "counts": list(seg.counts), "grid": st.grid}
    Vf = tr.V[-1] * sc.v
    return GuidanceResult(
        success=ok, status=STATUS_CONVERGED if ok else (status or STATUS_ITERATIONS),
        message=out.message, outer_iterations=out.outer_iterations,
        newton_iterations=out.newton_iterations,
        residual_norm=float(np.max(np.abs(res))), t0=problem.t0,
        t_co=None if seg.t_co is None else seg.t_co * sc.t,
        t_a=None if seg.t_a is None else seg.t_a * sc.t, t_f=seg.t_f * sc.t,
        P0=tr.P[0].copy(), Q0=-tr.W[0].copy(), R_f=tr.R[-1] * sc.r, V_f=Vf,
        m_f=seg.m[-1] * sc.m, final_speed=float(np.linalg.norm(Vf)), terminal_residuals=res,
        times=seg.t * sc.t, R=tr.R * sc.r, V=tr.V * sc.v, m=seg.m * sc.m, P=tr.P.copy(),
        Q=-tr.W, primer=tr.P / pn, lambda_m=np.asarray(lam_nodes, dtype=float),
        solve_time_s=time.perf_counter() - wall0, history=out.history,
        outer_history=_outer_history(out.iterates, sc), _data=data)


def _outer_history(iterates, sc) -> list:
    """``GuidanceResult.outer_history`` in SI from the nondimensional outer iterates."""
    out = []
    for it, primer in zip(iterates, _primers([it["P"] for it in iterates])):
        out.append({"phase": it["phase"], "x": it["x"],
                    "t_co": None if it["t_co"] is None else it["t_co"] * sc.t,
                    "t_a": None if it["t_a"] is None else it["t_a"] * sc.t,
                    "t_f": it["t_f"] * sc.t, "newton_iterations": it["newton_iterations"],
                    "residual_norm": it["residual_norm"], "times": it["t"] * sc.t,
                    "primer": primer})
    return out


def _primers(Ps) -> list:
    """P / |P| of each (n, 3) costate array with |P| = np.sqrt(np.einsum("ij,ij->i", P, P)).
    The outer iterates' P are the real parts of the sweep's complex costates (a row stride
    of 16 bytes per entry), for which einsum sums the squares in order, (x^2 + y^2) + z^2:
    all of them in one compiled call then (the same numbers, test_core_history); other
    layouts by einsum itself."""
    if Ps and all(P.ndim == 2 and P.shape == Ps[0].shape and P.strides[1] == 16 for P in Ps):
        return list(_unit_rows(np.stack(Ps)))
    return [P / np.sqrt(np.einsum("ij,ij->i", P, P))[:, None] for P in Ps]


@njit
def _unit_rows(S):
    """S[k, i] / sqrt((S_x^2 + S_y^2) + S_z^2) for stacked (k, n, 3) rows."""
    out = np.empty_like(S)
    for k in range(S.shape[0]):
        for i in range(S.shape[1]):
            r = np.sqrt((S[k, i, 0] * S[k, i, 0] + S[k, i, 1] * S[k, i, 1])
                        + S[k, i, 2] * S[k, i, 2])
            for j in range(3):
                out[k, i, j] = S[k, i, j] / r
    return out


def _failure(problem, status, message, wall0, out=None) -> GuidanceResult:
    nan3 = np.full(3, np.nan)
    return GuidanceResult(
        success=False, status=status, message=message,
        outer_iterations=0 if out is None else out.outer_iterations,
        newton_iterations=0 if out is None else out.newton_iterations,
        residual_norm=math.nan, t0=problem.t0, t_co=None, t_a=None, t_f=math.nan,
        P0=nan3, Q0=nan3, R_f=nan3, V_f=nan3, m_f=math.nan, final_speed=math.nan,
        terminal_residuals=np.full(6, np.nan), times=np.zeros(0), R=np.zeros((0, 3)),
        V=np.zeros((0, 3)), m=np.zeros(0), P=np.zeros((0, 3)), Q=np.zeros((0, 3)),
        primer=np.zeros((0, 3)), lambda_m=np.zeros(0),
        solve_time_s=time.perf_counter() - wall0,
        outer_history=[] if out is None else _outer_history(out.iterates, Scales.from_vehicle(problem.vehicle)),
        _data={})
