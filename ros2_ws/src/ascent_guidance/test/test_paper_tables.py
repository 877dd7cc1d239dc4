"""scripts/paper-tables (ascent_guidance.paper_tables): tables.json / tables.md layout for a
subset run (--cases 1), values against an independent recomputation from each flight's
saved MECO state, the paper's values as printed, and the per-iteration replay of Figs. 4/9.
"""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ascent_guidance import paper_data, paper_tables
from ascent_guidance.paper_replay import Iterations, solve_iterations, _from_history
from vehicle_sim.vehicle import load_vehicle

FT = 0.3048
KEYS = {"altitude_ft", "lateral_position_ft", "lateral_velocity_ft_s", "flight_path_angle_deg",
        "final_speed_ft_s"}
REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))


@pytest.fixture(scope="module")
def case1(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("tables") / "t")
    rc = paper_tables.main(["--cases", "1", "--out", out, "--no-figures", "-q"])
    assert rc == 0
    with open(os.path.join(out, "tables.json"), encoding="utf-8") as fh:
        doc = json.load(fh)
    with open(os.path.join(out, "tables.md"), encoding="utf-8") as fh:
        md = fh.read()
    return out, doc, md


def test_tables_json_layout(case1):
    _, doc, _ = case1
    for loop in ("open_loop", "closed_loop"):
        assert set(doc[loop]) == {"1"}
        row = doc[loop]["1"]
        assert set(row) == KEYS
        assert all(isinstance(v, float) and math.isfinite(v) for v in row.values())
        assert doc["paper"][loop]["1"] == (paper_data.TABLE1 if loop == "open_loop"
                                           else paper_data.TABLE2)[1]


def test_tables_values_recomputed_from_the_saved_meco_states(case1):
    out, doc, _ = case1
    v = load_vehicle()
    n = np.asarray(v.plane_normal, float)
    for loop, name in (("open_loop", "case1-open"), ("closed_loop", "case1-closed")):
        with open(os.path.join(out, "runs", name, "flight_log.json"), encoding="utf-8") as fh:
            meco = json.load(fh)["meco"]
        R, V = np.array(meco["R"], float), np.array(meco["V"], float)
        r, s = float(np.sqrt(R @ R)), float(np.sqrt(V @ V))
        row = doc[loop]["1"]
        assert row["altitude_ft"] == pytest.approx((r - v.r_e - v.h_f) / FT, abs=1e-5)
        assert row["lateral_position_ft"] == pytest.approx(float(R @ n) / FT, abs=1e-5)
        assert row["lateral_velocity_ft_s"] == pytest.approx(float(V @ n) / FT, abs=1e-8)
        assert row["flight_path_angle_deg"] == pytest.approx(
            math.degrees(math.asin(float(R @ V) / (r * s))), abs=1e-10)
        assert row["final_speed_ft_s"] == pytest.approx(s / FT, rel=1e-14)
    # open loop misses the targets by far more than the closed loop (Tables 1 vs 2)
    assert abs(doc["open_loop"]["1"]["altitude_ft"]) > 100 * abs(doc["closed_loop"]["1"]["altitude_ft"])


def test_tables_md_rows_in_the_papers_layout(case1):
    _, doc, md = case1
    assert "### Table 1: Terminal errors for the open-loop case" in md
    assert "### Table 2: Terminal errors for the closed-loop case" in md
    for loop, table in (("open_loop", paper_data.TABLE1), ("closed_loop", paper_data.TABLE2)):
        sect = md.split("### Table 1" if loop == "open_loop" else "### Table 2")[1]
        row = next(ln for ln in sect.splitlines() if ln.startswith("| Case 1 |"))
        cells = [c.strip() for c in row.strip("|").split("|")][1:]
        assert len(cells) == 10
        for j, k in enumerate(paper_data.KEYS):
            assert float(cells[2 * j]) == pytest.approx(doc[loop]["1"][k], rel=1e-4)
            assert float(cells[2 * j + 1]) == pytest.approx(table[1][k], rel=1e-4)
    head = next(ln for ln in md.splitlines() if ln.startswith("| Errors |"))
    for h in ("Altitude, ft", "Lat. pos., ft", "Lat. vel., ft/s", "Gamma, deg", "V_f, ft/s"):
        assert h in head


def test_subset_run_writes_the_reports(case1):
    out = case1[0]
    for name in ("case1-open", "case1-closed"):
        with open(os.path.join(out, "runs", name, "report.json"), encoding="utf-8") as fh:
            rep = json.load(fh)
        assert rep["closed_loop"] == (name == "case1-closed") and rep["case"] == 1
        assert os.path.exists(os.path.join(out, "runs", name, "plots", "altitude.png"))


def test_paper_values_as_printed():
    """Spot checks of the typed tables against the printed text (Sec. IV)."""
    assert paper_data.TABLE1[1]["altitude_ft"] == -1322.9
    assert paper_data.TABLE1[6]["lateral_position_ft"] == -30220.0
    assert paper_data.TABLE2[5]["lateral_position_ft"] == -2.3234
    assert paper_data.TABLE2[6]["flight_path_angle_deg"] == 1.3638e-4
    assert paper_data.TABLE2[1]["final_speed_ft_s"] == 14381.0
    assert paper_data.TABLE1[3]["lateral_velocity_ft_s"] == -25.557


@pytest.mark.parametrize("text,cases", [("1", [1]), ("6,1,1", [1, 6]), ("2-4", [2, 3, 4])])
def test_parse_cases(text, cases):
    assert paper_tables.parse_cases(text) == cases


def test_bad_arguments_give_one_line_and_status_2():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(REPO, "ros2_ws", "src", "ascent_guidance"),
         os.path.join(REPO, "ros2_ws", "src", "vehicle_sim")]))
    for args, msg in ((["--cases", "7"], "out of range [1, 6]"),
                      (["--nodes", "2"], "--nodes: 2 out of range [4, 200]")):
        p = subprocess.run([sys.executable, "-m", "ascent_guidance.paper_tables", *args],
                           capture_output=True, text=True, env=env, timeout=60)
        assert p.returncode == 2, p.stderr
        err = [ln for ln in p.stderr.splitlines() if ln.startswith("paper-tables: error")]
        assert len(err) == 1 and msg in err[0], p.stderr


def _launch_problem(v):
    from ascent_guidance.core import Environment, GuidanceProblem
    R0, V0, m0 = v.initial_state()
    return GuidanceProblem(v, 0.0, R0, V0, m0, True, Environment(True, "inverse-square", "none"),
                           12)


@pytest.fixture(scope="module")
def launch():
    from ascent_guidance.core import solve
    v = load_vehicle()
    p = _launch_problem(v)
    res = solve(p)
    return v, res, solve_iterations(p, result=res)


def test_replay_of_a_launch_solve_reproduces_the_solve(launch):
    """The replayed last iterate is the solve itself; the vacuum iterates obey the vacuum
    mass equations: t_f follows t_co with dt_f/dt_co = -T2 c1 / (T1 c2) (PAPER_NOTES 10).
    The core records ``outer_history`` itself; the replay (capped re-solves, which do not
    read it) is run here on a copy of the result without it, as an independent check."""
    import dataclasses
    v, res, hist = launch
    p = _launch_problem(v)
    its = solve_iterations(p, result=dataclasses.replace(res, outer_history=[]))
    assert its.source == "replay" and its.exact and its.total == res.outer_iterations
    # the core's own history agrees with the replay, iterate by iterate
    assert hist.source == "outer_history" and hist.total == res.outer_iterations
    by_index = {it.index: it for it in hist.iterates}
    for it in its.iterates:
        h = by_index[it.index]
        assert h.phase == it.phase
        for k in ("t_co", "t_a", "t_f"):
            a, b = getattr(h, k), getattr(it, k)
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12), \
                (it.index, k, a, b)
    last = its.iterates[-1]
    assert last.index == res.outer_iterations and last.t_f == res.t_f and last.t_co == res.t_co
    t = np.linspace(0.0, res.t_f, 7)
    assert np.array_equal(last.result.body_axis(t), res.body_axis(t))
    idx = [it.index for it in its.iterates]
    assert idx == sorted(set(idx)) and not set(idx) & set(its.missing)
    vac = [it for it in its.iterates if it.phase == "vacuum"]
    assert len(vac) >= 3, "a cold atmospheric solve starts with vacuum iterations"
    k = -v.T2 * v.c1 / (v.T1 * v.c2)
    for a, b in zip(vac[1:], vac[2:]):
        assert (b.t_f - a.t_f) / (b.t_co - a.t_co) == pytest.approx(k, rel=1e-6)


def test_fig4_and_fig9_from_the_replay(launch, tmp_path):
    import matplotlib.image as mpimg
    from ascent_guidance.paper_figures import fig4_pitch_iterations, fig9_outer_iterations
    _, res, its = launch
    for path in (fig4_pitch_iterations(its, str(tmp_path / "f4.png"), 12),
                 fig9_outer_iterations([its], str(tmp_path / "f9.png"), 1)):
        img = mpimg.imread(path)
        assert img.shape[0] > 300 and float(np.std(img[..., :3])) > 0.01
    # Fig. 4's pitch: the converged launch primer starts near the paper's ~82 deg
    t, th = its.iterates[-1].pitch_profile(n=3)
    assert abs(math.degrees(th[0]) - paper_data.LAUNCH_PITCH_DEG) < 3.0


def test_outer_history_is_used_when_the_core_provides_it():
    hist = [{"t_co": 80.0 + i, "t_a": 140.0 - i, "t_f": 180.0 + 0.1 * i,
             "times": np.linspace(0, 180, 5), "primer": np.tile([0.6, 0.8, 0.0], (5, 1)),
             "phase": "vacuum" if i < 2 else "atmospheric"} for i in range(4)]
    its = _from_history(hist)
    assert isinstance(its, Iterations) and its.source == "outer_history" and its.total == 4
    assert [it.t_co for it in its.iterates] == [80.0, 81.0, 82.0, 83.0]
    t, th = its.iterates[0].pitch_profile()
    assert np.allclose(th, math.asin(0.6))


def test_recording_solver_keeps_one_call_per_update():
    """A retried update (same t0, cold) replaces its first attempt; other calls are kept."""
    from types import SimpleNamespace
    from ascent_guidance.fsw import GuidanceConfig
    from ascent_guidance.paper_replay import RecordingSolver
    from vehicle_sim.vehicle import load_vehicle
    rec = RecordingSolver(load_vehicle(), GuidanceConfig())
    p = lambda t0: SimpleNamespace(t0=t0)                     # noqa: E731
    rec.calls[:] = [(p(0.0), None, "launch"), (p(10.0), "w", "first"), (p(10.0), None, "retry"),
                    (p(20.0), "w", "next"), (None, "w", SimpleNamespace(t0=30.0))]
    kept = [c[2] for c in rec.per_solution()]
    assert kept == ["launch", "retry", "next", rec.calls[4][2]]
