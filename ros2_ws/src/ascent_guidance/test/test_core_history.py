"""GuidanceResult.outer_history (Figs. 4, 9) and GuidanceResult.costates(t) (Figs. 7-8).

Independent expectations: the history's last entry is the returned solution itself (same
nodes, same primer, same event times); a solve capped at k outer iterations returns the
trajectory of its own k-th iterate (solve is deterministic), so entry k of the full solve's
history must equal that capped solve's final node times and primer; costates(t) at the node
times must equal the node arrays, its P direction must equal body_axis(t), between nodes it
must satisfy the costate equations P' = -Q, Q' = P - q (Eq. 19: checked by central
differences against the closed form with the collocation terms), and Q must jump along
1_R(t_co) at t_co (Eq. 23) while P is continuous.
"""
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_core_fixtures as fx  # noqa: E402
from ascent_guidance.core import GuidanceProblem, solve  # noqa: E402


def _launch(atmosphere, nodes, **opts):
    veh = fx.vehicle()
    R0, V0, m0 = veh.initial_state()
    env = fx.ATMOS if atmosphere else fx.VACUUM
    return solve(GuidanceProblem(veh, 0.0, R0, V0, m0, True, env, nodes), options=opts or None)


@pytest.mark.parametrize("atmosphere", [False, True])
def test_outer_history_one_entry_per_outer_iteration(atmosphere):
    r = fx.launch_solution(atmosphere, 12)
    h = r.outer_history
    assert r.success and len(h) == r.outer_iterations
    assert sum(e["newton_iterations"] for e in h) == r.newton_iterations
    last = h[-1]
    np.testing.assert_array_equal(last["times"], r.times)
    np.testing.assert_array_equal(last["primer"], r.primer)
    assert (last["t_co"], last["t_a"], last["t_f"]) == (r.t_co, r.t_a, r.t_f)
    assert last["residual_norm"] <= 1e-12
    for e in h:
        assert e["phase"] in ("vacuum", "atmosphere")
        assert e["times"].shape[0] == e["primer"].shape[0] == 12
        np.testing.assert_allclose(np.linalg.norm(e["primer"], axis=1), 1.0, rtol=1e-14)
        assert e["times"][0] == 0.0 and e["times"][-1] == e["t_f"]
        assert e["t_co"] in e["times"] and e["t_a"] in e["times"]     # adjustable nodes
    phases = [e["phase"] for e in h]
    if atmosphere:
        # Fig. 3: the x = 0 vacuum solution first, then the homotopy (Eq. 42)
        nvac = phases.count("vacuum")
        assert nvac >= 1 and phases == ["vacuum"] * nvac + ["atmosphere"] * (len(h) - nvac)
        assert all(e["x"] == 0.0 for e in h[:nvac]) and all(e["x"] > 0 for e in h[nvac:])
    else:
        assert set(phases) == {"vacuum"} and all(e["x"] == 0.0 for e in h)
    # large node arrays stay out of the warm-start JSON
    assert "outer_history" not in json.dumps(r.warm_start_data())


@pytest.mark.parametrize("k", [10, 14])
def test_outer_history_entry_equals_capped_solve(k):
    """Entry k of the history is the trajectory a solve capped at k outer iterations returns."""
    full = fx.launch_solution(True, 12)
    capped = _launch(True, 12, max_outer_iterations=k)
    # (caps from 10 on leave the 8-iteration vacuum pre-phase of Fig. 3 as it was)
    assert capped.outer_iterations == k
    e = full.outer_history[k - 1]
    np.testing.assert_array_equal(e["times"], capped.times)
    np.testing.assert_array_equal(e["primer"], capped.primer)
    assert e["t_f"] == capped.t_f


@pytest.mark.parametrize("atmosphere", [False, True])
def test_costates_at_nodes_equal_node_arrays_and_primer_direction(atmosphere):
    r = fx.launch_solution(atmosphere, 12)
    P, Q = r.costates(r.times)
    np.testing.assert_allclose(P, r.P, rtol=0, atol=1e-13)
    np.testing.assert_allclose(Q, r.Q, rtol=0, atol=1e-13)
    t = np.linspace(r.t0, r.t_f, 157)
    P, Q = r.costates(t)
    np.testing.assert_allclose(P / np.linalg.norm(P, axis=1, keepdims=True), r.body_axis(t),
                               rtol=0, atol=1e-14)
    p1, q1 = r.costates(float(t[5]))
    assert p1.shape == q1.shape == (3,)
    np.testing.assert_array_equal(p1, P[5])


def test_costates_satisfy_the_costate_equations_between_nodes():
    """Vacuum, linear gravity: the costate equations (Eq. 19 with lambda = [P; -Q],
    PAPER_NOTES 4) are P' = -Q and Q' = P; central differences of costates(t) inside
    intervals (nondimensional time t / t_bar)."""
    r = fx.launch_solution(False, 12)
    _, sc, _ = fx.units()
    ts = sc.t                       # costates are nondimensional, time in units of t_bar
    for i in (1, 6, 10):
        tm = 0.5 * (r.times[i] + r.times[i + 1])
        h = 1e-3 * (r.times[i + 1] - r.times[i])
        Pp, Qp = r.costates(tm + h)
        Pm, Qm = r.costates(tm - h)
        P, Q = r.costates(tm)
        dP = (Pp - Pm) / (2 * h) * ts
        dQ = (Qp - Qm) / (2 * h) * ts
        np.testing.assert_allclose(dP, -Q, rtol=0, atol=1e-7 * np.abs(Q).max())
        np.testing.assert_allclose(dQ, P, rtol=0, atol=1e-7 * np.abs(P).max())


@pytest.mark.parametrize("atmosphere", [False, True])
def test_costate_jump_at_cutoff_along_1R(atmosphere):
    r = fx.launch_solution(atmosphere, 12)
    k = int(np.nonzero(r.times == r.t_co)[0][0])
    eps = 1e-7
    Pm, Qm = r.costates(r.t_co - eps)
    Pp, Qp = r.costates(r.t_co)
    np.testing.assert_allclose(Pm, Pp, rtol=0, atol=1e-6 * np.abs(Pp).max())
    dq = Qm - Qp
    one_r = r.R[k] / np.linalg.norm(r.R[k])
    assert np.linalg.norm(dq) > 1e-3 * np.abs(Qp).max()         # a real jump
    np.testing.assert_allclose(dq / np.linalg.norm(dq) * np.sign(dq @ one_r), one_r,
                               rtol=0, atol=1e-6)


@pytest.mark.parametrize("atmosphere", [False, True])
def test_history_primers_are_those_of_einsum(atmosphere):
    # the primers of all iterates in one compiled call (problem._primers) against the formula
    # they replace, on the iterates of a solve (the sweep's strided costates, also those the
    # compiled outer loop records) and on
    # contiguous copies (einsum itself)
    from ascent_guidance.core import problem
    cap = []
    real = problem._outer_history

    def keep(iterates, sc):
        cap.extend(it["P"] for it in iterates)
        return real(iterates, sc)

    problem._outer_history = keep
    try:
        _launch(atmosphere, 12)
    finally:
        problem._outer_history = real
    assert len(cap) > 5 and all(P.strides[1] == 16 for P in cap)
    for Ps in (cap, [np.ascontiguousarray(P) for P in cap]):
        got = problem._primers(Ps)
        for P, g in zip(Ps, got):
            assert np.array_equal(g, P / np.sqrt(np.einsum("ij,ij->i", P, P))[:, None])
