"""The compiled nodal models of the collocation terms (atmospheric._nodal_fields) and of the
node-placement monitor (grid._monitor_values): gravity terms against the vehicle_sim gravity
model and central differences of it (central field and J2), the input and range errors
(naming the field, nothing made up), and the monitor against its plain numpy formula."""
import dataclasses
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
import test_core_monitor_forces as mf  # noqa: E402
import test_core_prefetch as tp  # noqa: E402
from vehicle_sim import gravity  # noqa: E402
from vehicle_sim.atmosphere import H_FLOOR, AtmosphereError  # noqa: E402
from vehicle_sim.dynamics import DynamicsError  # noqa: E402
from ascent_guidance.core import grid  # noqa: E402
from ascent_guidance.core.atmospheric import CollocationTerms  # noqa: E402
from ascent_guidance.core.nondim import NondimVehicle, Scales  # noqa: E402
from ascent_guidance.core.segments import PH_BOTH, PH_LIMIT  # noqa: E402


def _points(sc, n=7):
    """Points from 1 km to 90 km (those of test_core_monitor_forces)."""
    return mf._states(sc, n)


@pytest.mark.parametrize("j2", [0.0, 1.08263e-3])
@pytest.mark.parametrize("atmosphere", [True, False])
def test_gravity_terms_are_the_vehicle_sim_model_and_its_gradient(j2, atmosphere):
    veh = dataclasses.replace(fx.vehicle(), j2=j2)
    sc = Scales.from_vehicle(veh)
    nv = NondimVehicle.from_vehicle(veh, sc)
    terms = CollocationTerms(veh, sc, nv, atmosphere, "inverse-square", "none", 1e-4, 8, 10)
    R, V, P = _points(sc)
    na = terms.nodal(np.full(R.shape[0], 30.0 / sc.t), R, V, P)

    def g_nd(Rn):        # g_c = g + omega^2 R of Eq. 4, nondimensional (omega = 1)
        return gravity.acceleration(Rn * sc.r, veh) / sc.g + Rn

    gc = g_nd(R)
    assert np.all(np.abs(na.gc - gc) <= 1e-14 * np.abs(gc).max())
    # (dg_c/dR)^T P by central differences of the model
    h = 1e-6
    GP = np.empty_like(P)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        GP[:, j] = np.einsum("ij,ij->i", (g_nd(R + e) - g_nd(R - e)) / (2 * h), P)
    assert np.all(np.abs(na.GP - GP) <= 1e-8 * np.abs(GP).max())
    assert np.array_equal(na.one_r, (R * sc.r) / np.linalg.norm(R * sc.r, axis=1)[:, None])
    if not atmosphere:
        for name in ("A", "N1n", "gradV_A", "gradR_A", "pa", "dpa"):
            assert not np.any(getattr(na, name)), name


def _terms(wind="none"):
    veh, sc, nv = fx.units()
    return sc, CollocationTerms(veh, sc, nv, True, "inverse-square", wind, 1e-4, 8, 10)


def test_a_point_below_the_us76_floor_names_the_altitude():
    sc, terms = _terms()
    R, V, P = _points(sc)
    R[2] *= (fx.vehicle().r_e - 6000.0) / (np.linalg.norm(R[2]) * sc.r)
    t = np.full(R.shape[0], 30.0 / sc.t)
    floor = rf"out of range \[{H_FLOOR:g}, inf\)"
    with pytest.raises(AtmosphereError, match=r"altitude: -(5999\.99|6000\.00)\d* m " + floor):
        terms.nodal(t, R, V, P)
    with pytest.raises(AtmosphereError, match="altitude"):
        terms.forces(t, R, V, P)


@pytest.mark.parametrize("wind", ["none", "shear"])
@pytest.mark.parametrize("field,bad", [("R", np.nan), ("V", np.inf), ("P", np.nan)])
def test_non_finite_inputs_are_an_error_naming_the_field(field, bad, wind):
    sc, terms = _terms(wind)
    pts = dict(zip("RVP", _points(sc)))
    pts[field][1, 0] = bad
    with pytest.raises(ValueError, match=f"^{field}: expected finite"):
        terms.nodal(np.zeros(7), pts["R"], pts["V"], pts["P"])


def test_the_earth_centre_is_an_error_without_atmosphere_too():
    veh, sc, nv = fx.units()
    terms = CollocationTerms(veh, sc, nv, False, "inverse-square", "none", 1e-4, 8, 10)
    R, V, P = _points(sc)
    R[3] = 0.0
    with pytest.raises(DynamicsError, match="^R: .*Earth's centre"):
        terms.nodal(np.zeros(7), R, V, P)


def test_a_zero_costate_has_no_body_axis():
    sc, terms = _terms()
    R, V, P = _points(sc)
    P[4] = 0.0
    with pytest.raises(DynamicsError, match="body_axis"):
        terms.nodal(np.zeros(7), R, V, P)


@pytest.mark.parametrize("wind", ["none", "shear"])
@pytest.mark.parametrize("bad", ["below floor", "NaN position", "zero costate"])
def test_extra_points_the_models_reject_are_not_prefetched(bad, wind):
    """The nodes are evaluated (the same numbers as alone); the monitor's points meet the
    error in their own call (the monitor then falls back to equal intervals)."""
    sc, terms = _terms(wind)
    R, V, P = _points(sc)
    Rx, Vx, Px = (a.copy() for a in _points(sc, 4))
    if bad == "below floor":
        Rx[1] *= (fx.vehicle().r_e - 6000.0) / (np.linalg.norm(Rx[1]) * sc.r)
    elif bad == "NaN position":
        Rx[1, 0] = np.nan
    else:
        Px[1] = 0.0
    t = np.zeros(7)
    plain = terms.nodal(t, R, V, P)
    shared = terms.nodal(t, R, V, P, extra=(np.zeros(4), Rx, Vx, Px))
    assert terms._prefetched is None
    for name, a in vars(plain).items():
        assert np.array_equal(a, getattr(shared, name)), name
    with pytest.raises(ValueError):
        terms.forces(np.zeros(4), Rx, Vx, Px)


@pytest.mark.parametrize("wind", ["none", "shear"])
def test_monitor_is_its_plain_formula(wind):
    """sample_monitor's compiled tail against the numpy formula of p_V and M it replaced,
    on the intervals of phases 1 and 2 (the limit arc, where the monitor places no node,
    is not sampled)."""
    terms, seg, tr, coll = tp._trajectory(wind)
    veh, sc, nv = fx.units()
    edges, M = grid.sample_monitor(terms, nv, seg, tr, coll)
    ts, Rs, Vs, Ps = grid.monitor_points(seg, tr, coll)
    A, N1n, pa = terms.forces(ts, Rs, Vs, Ps)
    k = grid.SUBSTEPS
    n = grid.placed_intervals(seg)
    assert 0 < n < seg.tau.size and np.all(seg.kind[:n] != PH_LIMIT)
    assert np.all(seg.kind[n:] == PH_LIMIT) and ts.size == n * (k + 1)
    kind = np.repeat(seg.kind[:n], k + 1)
    ms = np.interp(ts, seg.t, seg.m)
    Ae = np.where(kind == PH_BOTH, nv.Ae1 + nv.Ae2, nv.Ae1)
    axial = np.where(kind == PH_LIMIT, 0.0, (A + Ae * pa) / ms)
    b = Ps / np.linalg.norm(Ps, axis=1, keepdims=True)
    pV = (-axial[:, None] * b + N1n / ms[:, None]).reshape(n, k + 1, 3)
    M_ref = (np.linalg.norm(np.diff(pV, axis=1), axis=2) / (seg.tau[:n, None] / k)).ravel()
    s = np.arange(k) / k
    edges_ref = np.append((seg.t[:n, None] + s[None, :] * seg.tau[:n, None]).ravel(), seg.t[n])
    assert np.array_equal(edges, edges_ref)
    assert np.array_equal(M, M_ref)
    assert np.all(M >= 0.0) and M.max() > 0.0



@pytest.mark.parametrize("wind", ["none", "shear"])
def test_monitor_of_phases_1_2_places_the_nodes_of_the_monitor_over_all_intervals(wind):
    """The monitor samples only the intervals it places (phases 1 and 2): the node times
    are those placed by the same monitor sampled over every interval (the compiled
    kernels run on all intervals, limit arc included), bit for bit; on the limit arc
    alone there is nothing to place and no monitor."""
    from ascent_guidance.core.segments import node_times
    terms, seg, tr, coll = tp._trajectory(wind)
    veh, sc, nv = fx.units()
    k = grid.SUBSTEPS
    pts = grid._monitor_points(seg.t, seg.tau, seg.f, seg.f_end, tr.R, tr.V, tr.P, tr.W,
                               coll[0], coll[1], *coll[2:6], True, k)
    A, N1n, pa = terms.forces(*pts)
    e_all, M_all, ok = grid._monitor_values(seg.t, seg.tau, seg.m, seg.kind, pts[0], pts[3],
                                            A, N1n, pa, nv.Ae1, nv.Ae2, k)
    assert ok and M_all.size == seg.tau.size * k
    g = grid.sample_monitor(terms, nv, seg, tr, coll)
    n = grid.placed_intervals(seg)
    assert np.array_equal(g[0], e_all[:n * k + 1]) and np.array_equal(g[1], M_all[:n * k])
    placed = node_times(seg, g)
    assert np.array_equal(placed, node_times(seg, (e_all, M_all)))
    assert np.max(np.abs(placed - node_times(seg, None))) > 0.0     # it does grade them
    on_limit = dataclasses.replace(seg, kind=np.full(seg.tau.size, PH_LIMIT),
                                   phases=[PH_LIMIT], counts=[seg.tau.size])
    assert grid.placed_intervals(on_limit) == 0
    assert grid.monitor_points(on_limit, tr, coll) is None
    assert grid.sample_monitor(terms, nv, on_limit, tr, coll) is None


def _reference_nodal(terms, t_nd, R_nd, V_nd, P_nd):
    """The nodal fields assembled from the public vehicle_sim entry points (aero_state,
    the blended US76 slopes, WindModel.velocity and its 1 m central differences, gravity
    .acceleration), as the collocation terms computed them before the compiled loop."""
    from vehicle_sim.dynamics import aero_state
    from ascent_guidance.core.atmospheric import _drag_gradients, continuous_slopes
    veh, sc = terms.vehicle, terms.sc
    R, V = R_nd * sc.r, V_nd * sc.v
    r = np.linalg.norm(R, axis=1)
    one_r = R / r[:, None]
    t_si = float(t_nd[0] * sc.t)
    b = P_nd / np.linalg.norm(P_nd, axis=1, keepdims=True)
    af, co, atm = aero_state(R, V, b, t_si, veh, terms.aero, terms.wind)
    drho, dp, da = continuous_slopes(r - veh.r_e, atm)
    g_u, g_R = _drag_gradients(af.V_r, b, one_r, af.alpha, af.q, af.mach, co.CA, co.dCA_dM,
                               co.dCA_dalpha, co.dCA_dh, atm.rho, atm.a, drho, da,
                               veh.omega_vec, veh.S)
    J = np.empty((R.shape[0], 3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        J[:, :, j] = (terms.wind.velocity(R + e) - terms.wind.velocity(R - e)) / 2.0
    g_R = g_R - np.einsum("nij,ni->nj", J, g_u)
    W = sc.W
    gc = (gravity.acceleration(R, veh) + veh.mu / veh.r_e ** 3 * R) / sc.g
    return {"A": af.A / W, "N1n": (af.N / W)[:, None] * af.one_n, "gradV_A": g_u * sc.v / W,
            "gradR_A": g_R * sc.r / W, "pa": sc.pressure(atm.p),
            "dpa": sc.pressure(dp) * sc.r, "gc": gc, "one_r": one_r}


def test_nodal_fields_are_the_vehicle_sim_assembly_near_every_us76_boundary():
    """All fields at points 50 m below, 30 m above and on every US76 boundary with a
    lapse-rate change (where the slopes are blended), KSC wind: equal to the assembly from
    the public entry points (to the rounding of a few operations)."""
    from ascent_guidance.core.slopes import _KINKS
    veh, sc, nv = fx.units()
    terms = CollocationTerms(veh, sc, nv, True, "inverse-square", "ksc", 1e-4, 8, 10)
    h = np.concatenate([_KINKS - 50.0, _KINKS + 30.0, _KINKS])
    R, V, P = _points(sc, h.size)
    R = R / np.linalg.norm(R, axis=1)[:, None] * ((veh.r_e + h) / sc.r)[:, None]
    t = np.full(h.size, 30.0 / sc.t)
    na = terms.nodal(t, R, V, P)
    for name, ref in _reference_nodal(terms, t, R, V, P).items():
        got = getattr(na, name)
        assert np.all(np.abs(got - ref) <= 1e-14 * np.abs(ref).max()), name
