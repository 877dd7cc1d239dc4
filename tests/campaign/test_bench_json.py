"""scripts/bench: one JSON with the documented keys and sane types (a smoke run on the tiny
configuration; the figures are benchmarks, never asserted), bad arguments exit 2."""
import json
import math
import os
import subprocess

import pytest

from ascent_guidance.bench import SPLIT_PARTS

BENCH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                     "bench")
KEYS = ("hg_cold_ms", "hg_warm_ms_median", "hg_warm_ms_p99", "nodes_scaling", "ipopt_ms",
        "speedup_vs_ipopt", "sil_realtime_factor", "offline_flight_s", "campaign_runs_per_s")


def _pos(x):
    return isinstance(x, float) and math.isfinite(x) and x > 0


@pytest.mark.slow
@pytest.mark.ros
def test_tiny_bench_writes_every_key(tmp_path, ros_env):
    f = tmp_path / "bench.json"
    p = subprocess.run([BENCH, "--tiny", "--out", str(f)], capture_output=True, text=True,
                       timeout=900, env=ros_env.env)
    assert p.returncode == 0, p.stderr
    out = json.loads(f.read_text())
    assert json.loads(p.stdout) == out
    for k in KEYS:
        assert k in out, k
    for k in ("hg_cold_ms", "hg_warm_ms_median", "hg_warm_ms_p99", "offline_flight_s",
              "sil_realtime_factor"):
        assert _pos(out[k]), (k, out[k], out.get("sil_error"))
    assert out["hg_warm_ms_p99"] >= out["hg_warm_ms_median"]
    assert sorted(out["nodes_scaling"], key=int) == ["10", "20", "33", "66", "100"]
    assert all(_pos(v) for v in out["nodes_scaling"].values())
    for k in ("ipopt_ms", "speedup_vs_ipopt"):
        assert set(out[k]) == {"vacuum", "atmosphere"} and all(map(_pos, out[k].values()))
    assert set(out["campaign_runs_per_s"]) == {"1", "2"}
    assert all(map(_pos, out["campaign_runs_per_s"].values()))
    # the warm re-solve and cold solve splits: every part timed, a part's sub-parts inside
    # it, the top-level parts inside the total
    for key in ("hg_warm_split_ms", "hg_cold_split_ms"):
        sp = out[key]
        assert all(sp[p[0]] >= 0.0 for p in SPLIT_PARTS) and sp["other"] >= 0.0
        for label, _, _, parent in SPLIT_PARTS:
            if parent is not None:
                assert sp[label] <= sp[parent], (label, sp)
        top = sum(sp[p[0]] for p in SPLIT_PARTS if p[3] is None)
        assert top + sp["other"] == pytest.approx(sp["total"])
        assert sp["ms_per_outer_iteration"] * sp["outer_iterations"] == pytest.approx(
            sp["total"])


@pytest.mark.parametrize("args,word", [(["--campaign-runs", "0"], "--campaign-runs"),
                                       (["--out", "/nonexistent/dir/b.json"], "--out"),
                                       (["--quick", "--tiny"], "not allowed"),
                                       (["--bogus"], "unrecognized arguments")])
def test_bad_arguments_exit_2_with_one_line(args, word):
    p = subprocess.run([BENCH, *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stdout == ""
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("bench: error:") and word in err[0], p.stderr
