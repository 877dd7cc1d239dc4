"""fsw.navigation.NavFilter with the sensed attitude (filter_attitude_step_threshold_rad).

Each case propagates the filter alone (no fixes after the first) through a specific-force
profile made of constant / linear pieces and compares it with the exact integral of that
profile (no gravity), with the attitude known and with the turns inferred from f.
"""
from types import SimpleNamespace

import numpy as np
import pytest

from ascent_guidance.fsw import FswConfigError, NavConfig, TruthSample
from ascent_guidance.fsw.navigation import NavFilter

PERIOD = 100_000_000  # 0.1 s
DT = PERIOD / 1e9
NAN = np.full(3, np.nan)


def _exact(pieces, t, R0, V0):
    """R, V at t under f(s) = a_j + b_j (s - s_j) on [s_j, s_j+1) (pieces: (s_j, a_j, b_j),
    ascending, s_0 = 0), integrated exactly piece by piece (no gravity)."""
    R, V = np.array(R0, dtype=float), np.array(V0, dtype=float)
    for j, (s, a, b) in enumerate(pieces):
        end = pieces[j + 1][0] if j + 1 < len(pieces) else np.inf
        u = min(t, end) - s
        if u <= 0.0:
            break
        R = R + V * u + a * (u * u / 2.0) + b * (u ** 3 / 6.0)
        V = V + a * u + b * (u * u / 2.0)
    return R, V


def _force(pieces, t):
    """The force held just before t (what a sample at t senses: the command at t is
    applied after the sample)."""
    s, a, b = [p for p in pieces if p[0] < t - 1e-12][-1] if t > 0 else pieces[0]
    return a + b * (t - s)


def _rot_y(v, th):
    c, s = np.cos(th), np.sin(th)
    return np.array([c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]])


def _fly(veh, pieces, axis, n, R0, V0, attitude, rl10=None):
    f = NavFilter(veh, (1e6, 1e4), (1e-3, 1e-3), 0.0, 0.0, 0.02, 1e-6 if attitude else 0.0)
    for k in range(n):
        t = k * DT
        f.step(k * PERIOD, _force(pieces, t), R0 if k == 0 else NAN, V0 if k == 0 else NAN,
               None if rl10 is None else rl10(t), axis(t))
    return f.X


def _kink_then_turn(dn):
    """|f| = 20 + t along b0 until a kink at 0.95 s (then constant), a 0.02 rad turn at the
    1.0 s sample with the force turning with the body plus a normal-force change dn."""
    b0, th = np.array([0.6, 0.0, 0.8]), 0.02
    f_k = 20.0 * b0 + 1.0 * b0 * 0.95
    pieces = [(0.0, 20.0 * b0, 1.0 * b0), (0.95, f_k, np.zeros(3)),
              (1.0, _rot_y(f_k, th) + dn, np.zeros(3))]
    return pieces, (lambda t: b0 if t <= 1.0 + 1e-12 else _rot_y(b0, th)), b0


@pytest.mark.parametrize("dn_size", [0.0, 0.01])
def test_turn_right_after_an_engine_event_is_seen_with_the_attitude(dn_size):
    """The magnitude trend stops inside (0.9, 1.0) s (a kink, like the acceleration-limit
    onset: read as an engine event, no trend after it), and the body turns by 0.02 rad at
    the 1.0 s sample. Inferring turns from f, the interval after an engine event has no
    trend to see the turn against and integrates across it with the old force (error
    ~ |f| 0.02 dt / 2 = 0.02 m/s); with the sensed body axis the turn is known and f_k is
    rotated with the body. Left: the kink's own trapezoid error, slope (dt / 2)^2 / 2 =
    1.25e-3 m/s along b0, plus dn dt / 2 (the rotation does not know the normal-force
    change; dn normal to b0, below the step threshold so no process noise is added)."""
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
    pieces, axis, b0 = _kink_then_turn(dn_size * np.array([0.0, 1.0, 0.0]))
    R0, V0 = np.array([6.4e6, 0.0, 0.0]), np.array([100.0, 20.0, 300.0])
    n = 21
    R_x, V_x = _exact(pieces, (n - 1) * DT, R0, V0)
    expected = np.hypot(1.0 * (DT / 2.0) ** 2 / 2.0, dn_size * DT / 2.0)
    X = _fly(veh, pieces, axis, n, R0, V0, attitude=True)
    assert np.linalg.norm(X[1] - V_x) == pytest.approx(expected, rel=1e-6)
    X = _fly(veh, pieces, axis, n, R0, V0, attitude=False)
    assert np.abs(X[1] - V_x).max() > 0.01


def test_unknown_body_axis_is_the_inferred_path_bit_for_bit():
    """A zero (an unfilled message field) or non-finite body axis is no attitude at all."""
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
    pieces, _, _ = _kink_then_turn(np.zeros(3))
    R0, V0 = np.array([6.4e6, 0.0, 0.0]), np.array([100.0, 20.0, 300.0])
    ref = _fly(veh, pieces, lambda t: None, 21, R0, V0, attitude=False)
    for axis in (lambda t: np.zeros(3), lambda t: np.full(3, np.nan), lambda t: None):
        assert np.array_equal(_fly(veh, pieces, axis, 21, R0, V0, attitude=True), ref)


def test_a_turn_at_every_sample():
    """The filter rate equals the command rate: the body turns by 0.01 rad at every sample
    from 0.2 s on, |f| = 20 + 0.5 t along the body axis held in each interval. A turn right
    after a turn is flown by rotating f_k with the body (exact here) and alternates with the
    trend method, whose error per turn is at most |trend| theta dt^2 / 2 = 2.5e-5 m/s; the
    inferred path integrates every other turn with the old force (0.2 m/s^2 x dt / 2)."""
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
    b0, th, n = np.array([0.6, 0.0, 0.8]), 0.01, 31
    axes = [_rot_y(b0, th * max(k - 1, 0)) if k else b0 for k in range(n + 1)]
    # axis of interval k, [k dt, (k + 1) dt): turned at every sample from k = 1 on
    pieces = [(k * DT, (20.0 + 0.5 * k * DT) * axes[k], 0.5 * axes[k]) for k in range(n)]
    axis = lambda t: axes[int(round(t / DT)) - 1] if t > 1e-12 else b0    # noqa: E731
    R0, V0 = np.array([6.4e6, 0.0, 0.0]), np.array([100.0, 20.0, 300.0])
    R_x, V_x = _exact(pieces, (n - 1) * DT, R0, V0)
    err_known = np.linalg.norm(_fly(veh, pieces, axis, n, R0, V0, attitude=True)[1] - V_x)
    err_inferred = np.linalg.norm(_fly(veh, pieces, axis, n, R0, V0, attitude=False)[1] - V_x)
    assert err_known < (n - 2) * 0.5 * th * DT ** 2 / 2.0
    assert err_inferred > 10.0 * err_known


def test_turn_at_the_start_of_the_rl10_cutoff_interval():
    """Vertical flight: thrust 20 m/s^2 along 1_b plus a normal force, the body turning by
    0.01 rad at the 1.0 s sample (the normal force changing with the angle of attack) and
    the RL10 cutoff (thrust 20 -> 14 m/s^2) at the h_RL10 crossing inside (1.0, 1.1) s.
    Without the attitude the pre-cutoff part of the interval is flown with the force before
    the turn (error ~ 0.3 m/s^2 x tau); with it, the force after the turn is the post-cutoff
    force plus the drop of |f| along the new body axis, exact up to the second-order effect
    of the normal force on |f|, (n0^2 / a1 - n1^2 / a2) / 2 ~ 0.01 m/s^2, over tau."""
    up = np.array([0.0, 0.0, 1.0])
    b0, th = up, 0.01
    b1 = _rot_y(b0, th)
    n0, n1 = 0.5 * np.array([1.0, 0.0, 0.0]), 0.6 * _rot_y(np.array([1.0, 0.0, 0.0]), th)
    r_e, t_c = 6.378e6, 1.047
    pieces = [(0.0, 20.0 * b0 + n0, np.zeros(3)), (1.0, 20.0 * b1 + n1, np.zeros(3)),
              (t_c, 14.0 * b1 + n1, np.zeros(3))]
    R0, V0 = (r_e + 900.0) * up, 100.0 * up
    Rc, _ = _exact(pieces, t_c, R0, V0)
    veh = SimpleNamespace(mu=0.0, r_e=r_e, j2=0.0, latitude=0.5,
                          h_rl10=float(np.linalg.norm(Rc)) - r_e)   # crossed at t_c
    axis = lambda t: b0 if t <= 1.0 + 1e-12 else b1    # noqa: E731
    rl10 = lambda t: t < t_c                            # noqa: E731
    n = 16
    R_x, V_x = _exact(pieces, (n - 1) * DT, R0, V0)
    tau = t_c - 1.0
    second_order = abs(0.5 * (0.5 ** 2 / 20.0 - 0.6 ** 2 / 14.0)) * tau
    X = _fly(veh, pieces, axis, n, R0, V0, attitude=True, rl10=rl10)
    err_known = np.abs(X[1] - V_x).max()
    assert err_known == pytest.approx(second_order, rel=0.01)   # 1 %: tau from the state's h''
    X = _fly(veh, pieces, axis, n, R0, V0, attitude=False, rl10=rl10)
    assert np.abs(X[1] - V_x).max() > 0.005 > 10.0 * err_known


def test_no_turn_no_attitude_effect():
    """A smooth profile with a constant body axis: the attitude changes nothing, bit for
    bit (the attitude path and the inferred path integrate the same trapezoids)."""
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
    b = np.array([0.6, 0.0, 0.8])
    pieces = [(0.0, 20.0 * b, np.array([0.3, 0.1, 0.2]))]
    R0, V0 = np.array([6.4e6, 0.0, 0.0]), np.array([100.0, 20.0, 300.0])
    Xa = _fly(veh, pieces, lambda t: b, 30, R0, V0, attitude=True)
    Xi = _fly(veh, pieces, lambda t: b, 30, R0, V0, attitude=False)
    assert np.array_equal(Xa, Xi)


def test_bad_body_axis_and_threshold_one_line_errors():
    with pytest.raises(FswConfigError, match=r"^TruthSample\.body_axis: expected shape \(3,\)"):
        TruthSample(0, np.zeros(3), np.zeros(3), 1.0, True, np.zeros(3), np.zeros(2))
    for bad in (-1e-3, 0.2, float("nan")):
        with pytest.raises(FswConfigError) as ei:
            NavConfig(filter_attitude_step_threshold_rad=bad)
        assert str(ei.value).startswith("NavConfig.filter_attitude_step_threshold_rad:")
        assert "\n" not in str(ei.value)


def test_navigator_hands_the_sensed_attitude_and_threshold_to_its_filter():
    """Through Navigator (the node's and the runner's path): the same noisy fixes give a
    different estimate after the turn when the samples carry the body axis, and the same one
    when the config turns the attitude off (threshold 0)."""
    from ascent_guidance.fsw import Navigator
    veh = SimpleNamespace(mu=0.0, r_e=6.378e6, j2=0.0, latitude=0.5)
    pieces, axis, _ = _kink_then_turn(np.zeros(3))
    R0, V0 = np.array([6.4e6, 0.0, 0.0]), np.array([100.0, 20.0, 300.0])

    def last(threshold, with_axis):
        nav = Navigator(NavConfig(position_sigma_m=5.0, velocity_sigma_m_s=0.1, seed=4,
                                  filter="kalman", filter_attitude_step_threshold_rad=threshold),
                        vehicle=veh)
        for k in range(21):
            t = k * DT
            R, V = _exact(pieces, t, R0, V0)
            e = nav.update(TruthSample(k * PERIOD, R, V, 1e5, True, _force(pieces, t),
                                       axis(t) if with_axis else None))
        return e.V

    on = NavConfig().filter_attitude_step_threshold_rad
    assert not np.array_equal(last(on, True), last(on, False))
    assert np.array_equal(last(0.0, True), last(on, False))
