"""fsw.navigation: the INS / fix blending Kalman filter (NavConfig.filter = 'kalman')."""
from types import SimpleNamespace

import numpy as np
import pytest

from ascent_guidance.fsw import FswConfigError, NavConfig, Navigator, TruthSample

PERIOD = 100_000_000  # 0.1 s
DT = PERIOD / 1e9
# a vehicle whose gravity (vehicle_sim.gravity, inverse-square) is exactly zero: mu = 0
NO_GRAVITY = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
R0 = np.array([120.0, -40.0, 15.0])
V0 = np.array([30.0, 2.0, -1.5])


def _const_accel(k, a):
    """Exact truth of R'' = a (constant specific force a, no gravity) at t = k DT."""
    t = k * DT
    return TruthSample(k * PERIOD, R0 + V0 * t + 0.5 * a * t * t, V0 + a * t,
                       1.0e5 - 10.0 * t, True, a)


def _kalman(**kw):
    base = dict(filter="kalman", position_sigma_m=5.0, velocity_sigma_m_s=0.2,
                filter_process_accel_sigma_m_s2=0.0, seed=11)
    base.update(kw)
    return NavConfig(**base)


def _wls_state(t, z_R, z_V, sp, sv, accel_pos, accel_vel, t_end):
    """Batch weighted least squares of the initial state (p0, v0) per axis from fixes
    z_R = p0 + v0 t + accel_pos(t), z_V = v0 + accel_vel(t); returns the state at t_end and
    its per-axis covariance."""
    n = len(t)
    H = np.zeros((2 * n, 2))
    H[:n, 0], H[:n, 1], H[n:, 1] = 1.0, t, 1.0
    w = np.concatenate([np.full(n, sp ** -2), np.full(n, sv ** -2)])
    y = np.vstack([z_R - accel_pos, z_V - accel_vel])           # (2n, 3)
    N = H.T @ (w[:, None] * H)
    x0 = np.linalg.solve(N, H.T @ (w[:, None] * y))            # rows p0, v0
    Phi = np.array([[1.0, t_end], [0.0, 1.0]])
    return Phi @ x0, Phi @ np.linalg.inv(N) @ Phi.T


def test_none_is_the_existing_formula_whatever_the_filter_tuning():
    cfg = NavConfig(position_sigma_m=3.0, velocity_sigma_m_s=0.2, mass_sigma_kg=1.0,
                    position_bias_m=(1.0, 0.0, -1.0), latency_s=0.2, seed=5,
                    filter_process_accel_sigma_m_s2=3.0, filter_initial_position_sigma_m=50.0,
                    filter_force_step_threshold_m_s2=0.5)
    assert cfg.filter == "none"
    nav = Navigator(cfg)
    assert nav.filter is None
    z = np.random.default_rng(5)
    a = np.array([1.0, 2.0, 3.0])
    for k in range(30):
        e = nav.update(_const_accel(k, a))
        d = z.standard_normal(7)
        if k < 2:
            assert not e.valid
            continue
        src = _const_accel(k - 2, a)
        np.testing.assert_array_equal(e.R, src.R + np.array(cfg.position_bias_m) + 3.0 * d[:3])
        np.testing.assert_array_equal(e.V, src.V + 0.2 * d[3:6])
        assert e.m == src.m + 1.0 * d[6] and e.position_sigma == 3.0 and e.velocity_sigma == 0.2


def test_zero_fix_noise_estimate_is_the_measurement_exactly():
    cfg = NavConfig(filter="kalman", position_bias_m=(2.0, 0.0, -3.0),
                    velocity_bias_m_s=(0.1, 0.0, 0.0), latency_s=0.1,
                    filter_process_accel_sigma_m_s2=0.5)
    nav, ref = Navigator(cfg, vehicle=NO_GRAVITY), Navigator(NavConfig(
        position_bias_m=(2.0, 0.0, -3.0), velocity_bias_m_s=(0.1, 0.0, 0.0), latency_s=0.1))
    a = np.array([5.0, -1.0, 0.3])
    for k in range(40):
        s = _const_accel(k, a * (1.0 + 0.1 * (k // 10)))      # f steps: must not matter
        e, r = nav.update(s), ref.update(s)
        assert e.valid == r.valid
        if r.valid:
            assert np.array_equal(e.R, r.R) and np.array_equal(e.V, r.V)
            assert e.position_sigma == 0.0 and e.velocity_sigma == 0.0


def _filter_run(cfg, truth, n, vehicle=NO_GRAVITY):
    nav = Navigator(cfg, vehicle=vehicle)
    rng = np.random.default_rng(cfg.seed)
    zR, zV, est = [], [], None
    for k in range(n):
        s = truth(k)
        d = rng.standard_normal(7)                   # the fix: the documented draw order
        zR.append(s.R + cfg.position_sigma_m * d[:3])
        zV.append(s.V + cfg.velocity_sigma_m_s * d[3:6])
        est = nav.update(s)
    return est, np.array(zR), np.array(zV), nav.filter.P


def test_constant_acceleration_no_process_noise_equals_batch_least_squares():
    a = np.array([12.0, -3.0, 0.5])
    n = 150
    cfg = _kalman()
    est, zR, zV, _ = _filter_run(cfg, lambda k: _const_accel(k, a), n)
    t = np.arange(n) * DT
    x, P = _wls_state(t, zR, zV, 5.0, 0.2, 0.5 * np.outer(t * t, a), np.outer(t, a), t[-1])
    # back to absolute state at t_end: add the known acceleration terms
    t_end = t[-1]
    R_exp = x[0] + 0.5 * a * t_end ** 2
    V_exp = x[1] + a * t_end
    np.testing.assert_allclose(est.R, R_exp, rtol=0, atol=1e-9 * np.abs(R_exp).max())
    np.testing.assert_allclose(est.V, V_exp, rtol=0, atol=1e-9 * np.abs(V_exp).max())
    assert est.position_sigma == pytest.approx(np.sqrt(P[0, 0]), rel=1e-9)
    assert est.velocity_sigma == pytest.approx(np.sqrt(P[1, 1]), rel=1e-9)


def test_attitude_steps_at_sample_times_are_integrated_exactly():
    """The body axis (direction of f) turns at every 8th sample, right after it is taken (as
    the runner applies the command after the sample): the filter's step handling must make
    the propagation exact, so it still equals batch least squares."""
    n, every = 120, 8
    mag = 20.0
    dirs = []
    for j in range(n // every + 1):
        th = 0.2 + 0.03 * j
        dirs.append(mag * np.array([np.cos(th), np.sin(th), 0.1]) / np.sqrt(1.01))

    def f_on(i):                    # specific force held over [t_i, t_i+1)
        return dirs[i // every]

    acc_p, acc_v = [np.zeros(3)], [np.zeros(3)]     # exact double integral of f
    for i in range(n - 1):
        acc_p.append(acc_p[-1] + acc_v[-1] * DT + 0.5 * f_on(i) * DT * DT)
        acc_v.append(acc_v[-1] + f_on(i) * DT)
    acc_p, acc_v = np.array(acc_p), np.array(acc_v)

    def truth(k):                   # the sample at t_k carries the force held before t_k
        t = k * DT
        return TruthSample(k * PERIOD, R0 + V0 * t + acc_p[k], V0 + acc_v[k], 1e5, True,
                           f_on(max(k - 1, 0)))

    est, zR, zV, _ = _filter_run(_kalman(), truth, n)
    t = np.arange(n) * DT
    x, _ = _wls_state(t, zR, zV, 5.0, 0.2, acc_p, acc_v, t[-1])
    R_exp, V_exp = x[0] + acc_p[-1], x[1] + acc_v[-1]
    np.testing.assert_allclose(est.R, R_exp, rtol=0, atol=1e-9 * np.abs(R_exp).max())
    np.testing.assert_allclose(est.V, V_exp, rtol=0, atol=1e-9 * np.abs(V_exp).max())


def test_covariance_consistency_nees_is_chi_square():
    """Truth driven by the filter's own process model (white acceleration held over each
    step, sigma_a); NEES of (R, V) at the end, 3 axes x 2 states: chi-square with 6 dof."""
    sa, n, runs = 0.5, 40, 300
    a = np.array([3.0, 0.0, -1.0])
    nees = []
    for seed in range(runs):
        w = np.random.default_rng((seed, 7)).standard_normal((n, 3)) * sa
        R, V = [R0.copy()], [V0.copy()]
        for k in range(n - 1):
            acc = a + w[k]
            R.append(R[-1] + V[-1] * DT + 0.5 * acc * DT * DT)
            V.append(V[-1] + acc * DT)
        cfg = _kalman(seed=seed, filter_process_accel_sigma_m_s2=sa)
        est, _, _, P = _filter_run(
            cfg, lambda k: TruthSample(k * PERIOD, R[k], V[k], 1e5, True, a), n)
        assert est.position_sigma == np.sqrt(P[0, 0])
        e = np.vstack([est.R - R[-1], est.V - V[-1]])          # (2, 3): rows R, V
        nees.append(float(np.sum(e * np.linalg.solve(P, e))))
    nees = np.array(nees)
    se = np.sqrt(2 * 6 / runs)
    assert abs(nees.mean() - 6.0) < 4 * se
    # tail: P(chi2_6 > 12.59) = 5 %; binomial 4-sigma band
    frac = np.mean(nees > 12.59)
    assert abs(frac - 0.05) < 4 * np.sqrt(0.05 * 0.95 / runs)


def test_deterministic_and_real_gravity_by_default():
    cfg = NavConfig(filter="kalman", position_sigma_m=10.0, velocity_sigma_m_s=0.1, seed=3,
                    specific_force_sigma_m_s2=0.01, latency_s=0.2,
                    filter_force_step_threshold_m_s2=0.5)
    mu = 3.986004418e14
    a, b = Navigator(cfg), Navigator(cfg)             # default vehicle: load_vehicle()
    Rk, Vk = np.array([6.378e6, 0.0, 0.0]), np.array([0.0, 400.0, 0.0])
    hist = []
    for k in range(60):
        g = -mu * Rk / np.linalg.norm(Rk) ** 3
        s = TruthSample(k * PERIOD, Rk, Vk, 1e5, True, np.array([20.0, 1.0, 0.0]))
        hist.append(s)
        ea, eb = a.update(s), b.update(s)
        assert np.array_equal(ea.R, eb.R, equal_nan=True)
        assert np.array_equal(ea.V, eb.V, equal_nan=True)
        assert ea.position_sigma == eb.position_sigma
        Vn = Vk + (s.specific_force + g) * DT       # 2nd-order truth, good to ~1 mm here
        Rk, Vk = Rk + 0.5 * (Vk + Vn) * DT, Vn
    assert ea.valid and ea.position_sigma < 10.0 and ea.velocity_sigma < 0.1
    src = hist[-3]                                      # 0.2 s latency
    assert ea.source_t_ns == src.t_ns
    assert np.all(np.abs(ea.R - src.R) < 5 * ea.position_sigma)
    assert np.all(np.abs(ea.V - src.V) < 5 * ea.velocity_sigma)


def test_invalid_fix_does_not_corrupt_the_filter():
    a = np.array([2.0, 0.0, 1.0])
    cfg = _kalman()
    nav = Navigator(cfg, vehicle=NO_GRAVITY)
    sig = []
    for k in range(50):
        s = _const_accel(k, a)
        if k == 20:
            s = TruthSample(s.t_ns, np.full(3, np.nan), s.V, s.m, True, a)
        e = nav.update(s)
        sig.append(e.position_sigma)
        assert e.valid == (k != 20)
        assert np.all(np.isfinite(e.R)) and np.all(np.isfinite(e.V))
    assert sig[20] > sig[19] and sig[21] < sig[20]    # coasted on the IMU, then updated
    assert np.all(np.abs(e.R - _const_accel(49, a).R) < 5.0)


@pytest.mark.parametrize("kw,field", [
    ({"filter": "ekf"}, "filter"),
    ({"filter_process_accel_sigma_m_s2": -1.0}, "filter_process_accel_sigma_m_s2"),
    ({"filter_process_accel_sigma_m_s2": 101.0}, "filter_process_accel_sigma_m_s2"),
    ({"filter_initial_position_sigma_m": -1.0}, "filter_initial_position_sigma_m"),
    ({"position_sigma_m": 10.0, "filter_initial_position_sigma_m": 5.0},
     "filter_initial_position_sigma_m"),
    ({"filter_initial_velocity_sigma_m_s": 2e3}, "filter_initial_velocity_sigma_m_s"),
    ({"filter_force_step_threshold_m_s2": float("nan")}, "filter_force_step_threshold_m_s2"),
    ({"filter": "kalman", "specific_force_sigma_m_s2": 0.01}, "filter_force_step_threshold_m_s2"),
])
def test_bad_filter_config_one_line_naming_the_field(kw, field):
    with pytest.raises(FswConfigError) as ei:
        NavConfig(**kw)
    msg = str(ei.value)
    assert msg.startswith(f"NavConfig.{field}:") and "\n" not in msg


def test_rl10_cutoff_is_integrated_at_its_altitude_crossing():
    """Vertical flight, no gravity, specific force a1 until the altitude reaches h_RL10 and a2
    after it (the truth's Eq. 9 event, between two samples): the filter, propagating alone
    (no fixes after the first), lands on the exact piecewise-constant-acceleration truth when
    it is told the RL10 state of each sample; told nothing it treats the drop as a step of
    unknown time (trapezoid) and is off by about |a1 - a2| dt / 2 x the offset from mid-step."""
    from ascent_guidance.fsw.navigation import NavFilter
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5, h_rl10=1000.0)
    h0, v0, a1, a2 = 900.0, 100.0, 20.0, 12.0
    t_c = (-v0 + np.sqrt(v0 * v0 + 2.0 * a1 * (veh.h_rl10 - h0))) / a1     # h(t_c) = h_RL10
    assert 0.9 < t_c < 1.0 and abs(t_c / DT - round(t_c / DT)) > 0.1       # inside a step
    up = np.array([0.0, 0.0, 1.0])

    def truth(t):
        if t <= t_c:
            return h0 + v0 * t + 0.5 * a1 * t * t, v0 + a1 * t, a1, True
        hc, vc = h0 + v0 * t_c + 0.5 * a1 * t_c ** 2, v0 + a1 * t_c
        u = t - t_c
        return hc + vc * u + 0.5 * a2 * u * u, vc + a2 * u, a2, False

    errs = {}
    for told in (True, False):
        f = NavFilter(veh, (1e6, 1e4), (1e-3, 1e-3), 0.0, 0.0, 0.02)
        for k in range(21):
            h, v, a, on = truth(k * DT)
            R, V = (veh.r_e + h) * up, v * up
            nan = np.full(3, np.nan)
            f.step(k * PERIOD, a * up, R if k == 0 else nan, V if k == 0 else nan,
                   on if told else None)
        h, v, _, _ = truth(20 * DT)
        errs[told] = (abs(f.X[1][2] - v), abs(f.X[0][2] - veh.r_e - h))
    assert errs[True][0] < 1e-9 and errs[True][1] < 1e-7      # |R| ~ 6.4e6 m: rounding
    assert errs[False][0] > 0.05                   # the trapezoid across the drop


def test_attitude_step_with_a_new_trend_is_corrected_one_sample_later(monkeypatch):
    """Specific force linear in time, turning at t = 1 s (right after that sample) to a
    profile with another trend: propagating alone, the filter is exact two samples after the
    turn (the delayed correction uses the trend of the interval after the step); without the
    correction the state keeps an error of (trend change) dt^2 / 2 in velocity."""
    from ascent_guidance.fsw.navigation import NavFilter

    c, s_ = np.cos(0.02), np.sin(0.02)
    f1 = np.array([20.5 * c - s_, 20.5 * s_ + c, 0.0])    # (20.5, 1, 0) turned by 0.02 rad

    def force(t):                   # held force profile: before / after the turn at 1 s
        if t < 1.0 - 1e-12:
            return np.array([20.0, 1.0, 0.0]) + np.array([0.5, 0.0, 0.0]) * t
        return f1 + np.array([0.4, 0.05, 0.0]) * (t - 1.0)

    def exact(t):                   # R, V from R0, V0 under force (no gravity), t > 1 s
        a, b, d = np.array([20.0, 1.0, 0.0]), np.array([0.5, 0.0, 0.0]), np.array([0.4, 0.05, 0.0])
        V1 = V0 + a + b / 2.0                       # piecewise-linear force, integrated
        R1 = R0 + V0 + a / 2.0 + b / 6.0
        u = t - 1.0
        return R1 + V1 * u + f1 * u * u / 2.0 + d * u ** 3 / 6.0, V1 + f1 * u + d * u * u / 2.0

    def run():
        f = NavFilter(NO_GRAVITY, (1e6, 1e4), (1e-3, 1e-3), 0.0, 0.0, 0.02)
        nan = np.full(3, np.nan)
        for k in range(16):         # the sample at t_k carries the force held before t_k
            t = k * DT
            fk = force(t - 1e-9) if k else force(0.0)
            f.step(k * PERIOD, fk, R0 if k == 0 else nan, V0 if k == 0 else nan)
        return f.X

    R_x, V_x = exact(15 * DT)
    X = run()
    assert np.abs(X[1] - V_x).max() < 1e-6 and np.abs(X[0] - R_x).max() < 1e-6
    monkeypatch.setattr(NavFilter, "_correct_turn", lambda self, turn, trend: None)
    X = run()
    assert np.abs(X[1] - V_x).max() > 3e-4         # 0.11 m/s^3 x 0.01 s^2 / 2 = 5.6e-4 m/s
